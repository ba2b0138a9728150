"""``coverage-opt compare``: run the solver comparison suite and summarise it (issue 6)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from coverage_opt.commands._util import print_json
from coverage_opt.errors import InvalidParameterError
from coverage_opt.experiments.records import COMPARE_RECORDS, RecordsWriter
from coverage_opt.fileio import check_outputs, prepare_dir, write_text
from coverage_opt.jsonable import to_jsonable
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
            "already recorded there are skipped (resume). Then OUT/summary.json and "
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
    p.set_defaults(func=run)


def read_records(path: str | Path) -> list[dict[str, Any]]:
    """Records of a comparison records file (the runner's reader: a torn last line from an
    interrupted run is ignored, any other bad line is a
    :class:`~coverage_opt.experiments.records.RecordsError`)."""
    from coverage_opt.experiments.records import COMPARE_RECORDS
    from coverage_opt.experiments.records import read_records as read

    return read(path, COMPARE_RECORDS)


def run(args: argparse.Namespace) -> int:
    """Run the command; return the exit status."""
    from coverage_opt.experiments.comparison import (
        format_summary,
        iter_records,
        load_suite,
        summarize,
    )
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
    # the runner's records file: locked, a torn tail cut off before appending, any other bad
    # line an error (never appended onto, never truncated)
    with RecordsWriter.open(path, COMPARE_RECORDS) as writer:
        done = {(r["scenario"], r["solver"]) for r in writer.records}
        count = len([k for k in done if k[1] in solvers and k[0] in names])
        for rec in iter_records(suite, solvers=solvers, done=done, dt=dt):
            writer.append(rec)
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
    write_text(
        out / SUMMARY_JSON, json.dumps(to_jsonable(summary), indent=2, allow_nan=False) + "\n",
        "summary",
    )
    table = format_summary(summary)
    write_text(out / SUMMARY_TXT, table + "\n", "summary text")
    if args.json:
        print_json(summary)
    else:
        print(table)
    return 0
