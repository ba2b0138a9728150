"""``coverage-opt compare``: run the solver comparison suite and summarise it (issue 6)."""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Generator
from pathlib import Path
from typing import Any

from coverage_opt.commands._util import add_executor_arguments, executor_options, print_json
from coverage_opt.errors import InvalidParameterError
from coverage_opt.experiments.records import COMPARE_RECORDS, RecordsWriter
from coverage_opt.fileio import check_outputs, prepare_dir, write_text
from coverage_opt.jsonable import dumps_text
from coverage_opt.validate import integer_at_least, positive

__all__ = ["register", "run", "read_records"]

RECORDS = "records.jsonl"
SUMMARY_JSON = "summary.json"
SUMMARY_TXT = "summary.txt"


def register(subparsers: Any) -> None:
    """Add the ``compare`` subcommand."""
    p = subparsers.add_parser(
        "compare",
        help="run every scenario of a suite with every solver (re-planning) and summarise",
        description=(
            "Run each case of the suite through the re-planning loop with each solver. One "
            f"JSON record per (case, solver) is appended to OUT/{RECORDS} as it finishes; cases "
            "already recorded there are skipped (resume); --jobs / --executor / --scheduler "
            "run them in parallel (records in completion order). Then OUT/summary.json and "
            "OUT/summary.txt hold the per-solver table: verified-feasible rate, cost relative "
            "to the best, SOCP gap, re-plans, fallbacks, minimum clearance, solve time."
        ),
    )
    p.add_argument("--suite", required=True, metavar="FILE", help="suite TOML file")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--solvers", default=None, metavar="A,B", help="subset of the suite's solvers")
    p.add_argument("--limit", default=None, metavar="N", help="run only the first N cases")
    p.add_argument("--dt", default="0.05", help="executed-trajectory sample period [s]")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.add_argument(
        "--jobs", default="1",
        help="worker processes, local or of the embedded Dask cluster (default 1: in this "
        "process, in suite order; 0 = all usable CPUs; not used with --scheduler)",
    )
    add_executor_arguments(p)
    p.set_defaults(func=run)


def _iter_none() -> Generator[Any, None, None]:
    """An empty generator (closable like :func:`map_unordered`'s)."""
    yield from ()


def _run_task(item: tuple[Any, str, float]) -> dict[str, Any]:
    """Worker entry point: one (case, solver, dt) through the re-planning loop."""
    from coverage_opt.experiments.comparison import run_case

    case, solver, dt = item
    return run_case(case, solver, dt=dt)


def _check_samples(todo: list[tuple[Any, str, float]], dt: float, limit: int) -> None:
    """Refuse a ``dt`` that gives a leg more than ``limit`` samples, before any run starts (in a
    worker the re-planning loop's own check would only fail that run)."""
    from coverage_opt.errors import LimitError
    from coverage_opt.trajectory.segment import plan_segment

    for case in {id(c): c for c, _, _ in todo}.values():
        plan = plan_segment(case.scenario)
        horizon = 2.0 * (plan.t_arrival - plan.t_start)  # duration plus the default delay cap
        if horizon / dt > limit:
            raise LimitError(
                f"dt = {dt:g} s gives up to {horizon / dt:.3g} samples over the leg of case "
                f"{case.name!r} (duration and delay cap {horizon:.6g} s), more than "
                f"MAX_LEG_SAMPLES = {limit}; use a larger --dt"
            )


def read_records(path: str | Path) -> list[dict[str, Any]]:
    """Records of a comparison records file (the runner's reader: a torn last line from an
    interrupted run is ignored, any other bad line is a
    :class:`~coverage_opt.experiments.records.RecordsError`)."""
    from coverage_opt.experiments.records import read_records as read

    return read(path, COMPARE_RECORDS)


def run(args: argparse.Namespace) -> int:
    """Run the command; return the exit status."""
    from coverage_opt.experiments.comparison import format_summary, load_suite, summarize
    from coverage_opt.experiments.executors import map_unordered
    from coverage_opt.experiments.meta import environment, git_commit

    suite = load_suite(args.suite)
    solvers = suite.solvers
    if args.solvers:
        solvers = tuple(s.strip() for s in args.solvers.split(",") if s.strip())
        bad = [s for s in solvers if s not in suite.solvers]
        if bad:
            raise InvalidParameterError(
                f"--solvers: {bad} not in the suite's solvers {list(suite.solvers)}"
            )
    executor = executor_options(args)
    jobs = integer_at_least(args.jobs, "--jobs", 0, text=True, note="0: all usable CPUs")
    if args.limit is not None:
        limit = integer_at_least(args.limit, "--limit", 0, text=True)
        suite = type(suite)(suite.name, suite.solvers, suite.cases[:limit], suite.source)
    dt = positive(args.dt, "--dt", unit="s", text=True)
    out = prepare_dir(args.out, "--out")
    path = out / RECORDS
    outputs = {"records": path, "summary": out / SUMMARY_JSON, "summary text": out / SUMMARY_TXT}
    check_outputs(outputs, [suite.source, *(c.scenario.source for c in suite.cases)])
    names = {c.name for c in suite.cases}
    total = len(suite.cases) * len(solvers)
    lost = 0
    # the runner's records file: locked, a torn tail cut off before appending, any other bad
    # line an error (never appended onto, never truncated)
    with RecordsWriter.open(path, COMPARE_RECORDS) as writer:
        done = {(r["scenario"], r["solver"]) for r in writer.records}
        count = len([k for k in done if k[1] in solvers and k[0] in names])
        todo = [
            (case, solver, dt)
            for case in suite.cases
            for solver in solvers
            if (case.name, solver) not in done
        ]
        if todo:  # the check of the leg's sample count, before any pool or cluster starts
            from coverage_opt.trajectory.replan import MAX_LEG_SAMPLES

            _check_samples(todo, dt, MAX_LEG_SAMPLES)
        # (nothing left to run: no pool or cluster started)
        outcomes = map_unordered(_run_task, todo, jobs=jobs, **executor) if todo else _iter_none()
        with contextlib.closing(outcomes):
            for outcome in outcomes:
                if outcome.lost is not None:  # not recorded: run again by the next invocation
                    lost += 1
                    case, solver, _ = outcome.item
                    print(f"lost: {case.name} {solver}: {outcome.lost}", file=sys.stderr,
                          flush=True)
                    continue
                rec = outcome.value
                writer.append(rec)  # this process is the only writer (flush + fsync)
                count += 1
                if not args.quiet:
                    print(
                        f"[{count}/{total}] {rec['scenario']} {rec['solver']}: "
                        f"{rec['first_status']}, fallbacks {rec['n_fallbacks']}, "
                        f"min clearance {rec['min_clearance']:.3g} m, {rec['wall_time_s']:.1f} s",
                        file=sys.stderr,
                        flush=True,
                    )
    records = [r for r in read_records(path) if r["scenario"] in names and r["solver"] in solvers]
    summary = summarize(records)
    summary["suite"] = suite.name
    summary["suite_file"] = str(suite.source) if suite.source is not None else None
    summary["solvers_run"] = list(solvers)
    summary["commit"] = git_commit()
    summary["environment"] = environment()
    write_text(out / SUMMARY_JSON, dumps_text(summary, indent=True) + "\n", "summary")
    table = format_summary(summary)
    write_text(out / SUMMARY_TXT, table + "\n", "summary text")
    if args.json:
        print_json(summary)
    else:
        print(table)
    return 0 if lost == 0 else 1
