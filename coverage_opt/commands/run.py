"""``coverage-opt run FILE --out DIR [--jobs N]``: run an experiment (or one scenario)."""

from __future__ import annotations

import argparse
import sys

from coverage_opt.commands._util import add_executor_arguments

__all__ = ["register", "run"]


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "run",
        help="run an experiment TOML (sweep of scenarios x solvers x seeds) with resume",
        description=(
            "Run every not-yet-recorded run of an experiment (or of a single scenario file), in "
            "parallel over processes, appending one JSON line per finished run to "
            "OUT/<experiment>.jsonl. Re-running the same command resumes a killed sweep."
        ),
    )
    p.add_argument("file", help="experiment or scenario TOML file (or builtin:NAME)")
    p.add_argument("--out", default="reports/runs", help="output folder (default: reports/runs)")
    p.add_argument(
        "--jobs", default="1",
        help="worker processes, local or of the embedded Dask cluster (default 1; 0 = all "
        "usable CPUs; not used with --scheduler)",
    )
    p.add_argument("--max-runs", default=None, help="stop after N new runs")
    p.add_argument(
        "--max-total", default=None, metavar="N",
        help="largest number of runs the experiment may define (default 100000: a larger sweep "
        "is refused before anything runs)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--json", action="store_true", help="print the run summary as JSON")
    add_executor_arguments(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from coverage_opt.commands._util import executor_options, print_json
    from coverage_opt.experiments.runner import run_experiment, summary_line
    from coverage_opt.experiments.spec import MAX_RUNS
    from coverage_opt.validate import integer_at_least

    jobs = integer_at_least(args.jobs, "--jobs", 0, text=True, note="0: all usable CPUs")
    max_runs = None
    if args.max_runs is not None:
        max_runs = integer_at_least(args.max_runs, "--max-runs", 0, text=True)
    max_total = (
        MAX_RUNS if args.max_total is None
        else integer_at_least(args.max_total, "--max-total", 1, text=True)
    )
    summary = run_experiment(
        args.file,
        args.out,
        jobs=jobs,
        progress=not args.no_progress,
        max_runs=max_runs,
        max_total=max_total,
        **executor_options(args),
    )
    if args.json:
        print_json(
            {
                "experiment": summary.experiment,
                "records": str(summary.records),
                "total": summary.total,
                "resumed": summary.resumed,
                "completed": summary.completed,
                "failed": summary.failed,
                "wall_s": summary.wall_s,
                "failures": [{"run_id": r, "error": e} for r, e in summary.failures],
            }
        )
    else:
        print(summary_line(summary))
    for run_id, error in summary.failures:
        print(f"failed: {run_id}: {error}", file=sys.stderr)
    return 0 if summary.failed == 0 else 1
