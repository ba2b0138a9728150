"""``coverage-opt compare``: run the solver comparison suite and summarise it (issue 6)."""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from collections.abc import Generator
from pathlib import Path
from typing import Any

from coverage_opt.commands._util import add_executor_arguments, executor_options, print_json
from coverage_opt.errors import InvalidParameterError, ScenarioError
from coverage_opt.jsonable import dumps
from coverage_opt.validate import integer_at_least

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
    p.add_argument(
        "--limit", type=int, default=None, metavar="N", help="run only the first N cases"
    )
    p.add_argument("--dt", type=float, default=0.05, help="executed-trajectory sample period [s]")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.add_argument(
        "--jobs", type=int, default=1,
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


def read_records(path: str | Path) -> list[dict[str, Any]]:
    """Records of a JSON-lines file (a torn last line from an interrupted run is ignored)."""
    p = Path(path)
    if not p.exists():
        return []
    out = []
    lines = p.read_text(encoding="utf-8").splitlines()
    for k, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError as exc:
            if k == len(lines) - 1:
                break
            raise ScenarioError(f"{p}:{k + 1}: not a JSON record ({exc.msg})") from exc
    return out


def run(args: argparse.Namespace) -> int:
    """Run the command; return the exit status."""
    from coverage_opt.experiments.comparison import format_summary, load_suite, summarize
    from coverage_opt.experiments.executors import map_unordered
    from coverage_opt.experiments.meta import environment, git_commit
    from coverage_opt.experiments.records import append_line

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
    jobs = integer_at_least(args.jobs, "--jobs", 0)
    if args.limit is not None:
        limit = integer_at_least(args.limit, "--limit", 0)
        suite = type(suite)(suite.name, suite.solvers, suite.cases[:limit], suite.source)
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InvalidParameterError(f"--out {str(out)!r}: cannot create ({exc.strerror})") from exc
    path = out / RECORDS
    existing = read_records(path)
    done = {(r["scenario"], r["solver"]) for r in existing}
    total = len(suite.cases) * len(solvers)
    count = len([k for k in done if k[1] in solvers and k[0] in {c.name for c in suite.cases}])
    todo = [
        (case, solver, args.dt)
        for case in suite.cases
        for solver in solvers
        if (case.name, solver) not in done
    ]
    lost = 0
    # (nothing left to run: no pool or cluster started)
    outcomes = map_unordered(_run_task, todo, jobs=jobs, **executor) if todo else _iter_none()
    with path.open("a", encoding="utf-8") as fh, contextlib.closing(outcomes):
        for outcome in outcomes:
            if outcome.lost is not None:  # not recorded: run again by the next invocation
                lost += 1
                case, solver, _ = outcome.item
                print(f"lost: {case.name} {solver}: {outcome.lost}", file=sys.stderr, flush=True)
                continue
            rec = outcome.value
            append_line(fh, rec)  # this process is the only writer (flush + fsync)
            count += 1
            if not args.quiet:
                print(
                    f"[{count}/{total}] {rec['scenario']} {rec['solver']}: "
                    f"{rec['first_status']}, fallbacks {rec['n_fallbacks']}, "
                    f"min clearance {rec['min_clearance']:.3g} m, {rec['wall_time_s']:.1f} s",
                    file=sys.stderr,
                    flush=True,
                )
    names = {c.name for c in suite.cases}
    records = [r for r in read_records(path) if r["scenario"] in names and r["solver"] in solvers]
    summary = summarize(records)
    summary["suite"] = suite.name
    summary["suite_file"] = str(suite.source) if suite.source is not None else None
    summary["solvers_run"] = list(solvers)
    summary["commit"] = git_commit()
    summary["environment"] = environment()
    (out / SUMMARY_JSON).write_bytes(dumps(summary, indent=True) + b"\n")
    table = format_summary(summary)
    (out / SUMMARY_TXT).write_text(table + "\n", encoding="utf-8")
    if args.json:
        print_json(summary)
    else:
        print(table)
    return 0 if lost == 0 else 1
