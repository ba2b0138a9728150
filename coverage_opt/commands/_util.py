"""Helpers shared by the subcommands."""

from __future__ import annotations

from typing import Any

from coverage_opt import jsonable


def print_json(obj: Any) -> None:
    """Print ``obj`` as one JSON document on stdout (:func:`coverage_opt.jsonable.print_json`)."""
    jsonable.print_json(obj)


def add_executor_arguments(parser: Any) -> None:
    """``--executor local|dask`` and ``--scheduler ADDRESS`` (run, report, compare)."""
    parser.add_argument(
        "--executor",
        choices=("local", "dask"),
        default=None,
        help="where the runs are computed: local (this machine's process pool, the default) or "
        "dask (an embedded LocalCluster of --jobs workers, or the cluster at --scheduler; "
        "needs pip install 'coverage-opt[dask]')",
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="Dask scheduler address (tcp://HOST:8786) or scheduler file; implies --executor "
        "dask. The workers need coverage-opt installed; records and artifacts are written here",
    )


def executor_options(args: Any) -> dict[str, Any]:
    """``executor`` and ``scheduler`` keyword arguments from :func:`add_executor_arguments`.

    ``--scheduler`` without ``--executor`` means ``dask``; ``--executor local --scheduler X`` is
    an error (raised by :func:`coverage_opt.experiments.executors.check_executor`).
    """
    from coverage_opt.experiments.executors import check_executor

    executor = args.executor or ("dask" if args.scheduler is not None else "local")
    return {"executor": check_executor(executor, args.scheduler), "scheduler": args.scheduler}
