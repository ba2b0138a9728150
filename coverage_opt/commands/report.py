"""``coverage-opt report [--quick] [--out reports/] [--rebuild-only]``: the product's main job.

Runs (or reuses the recorded results of) the built-in default experiment -- shipped as package
data, so this works on a fresh install from any directory -- and builds ``OUT/report.pdf`` from
the records only.
"""

from __future__ import annotations

import argparse
import sys
import time

from coverage_opt.commands._util import add_executor_arguments

__all__ = ["register", "run", "DEFAULT_FULL", "DEFAULT_QUICK"]

DEFAULT_QUICK = "builtin:report_quick.toml"
DEFAULT_FULL = "builtin:report_full.toml"


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "report",
        help="run the default experiments (resuming) and build reports/report.pdf",
        description=(
            "Run the built-in default experiment (or --experiment FILE), reusing every run already "
            "recorded under OUT/records/, then build OUT/report.pdf and OUT/report.json (the "
            "list of sections built) from the records alone."
        ),
    )
    p.add_argument(
        "--quick", action="store_true", help="the small default experiment (about a minute)"
    )
    p.add_argument("--out", default="reports", help="output folder (default: reports/)")
    p.add_argument(
        "--rebuild-only", action="store_true", help="do not run anything: rebuild from the records"
    )
    p.add_argument(
        "--experiment", default=None, help="experiment TOML to report on instead of the default"
    )
    p.add_argument(
        "--jobs", default="0", help="worker processes (default 0 = all usable CPUs)"
    )
    p.add_argument(
        "--max-total", default=None, metavar="N",
        help="largest number of runs the experiment may define (default 100000)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--json", action="store_true", help="print the report manifest as JSON")
    add_executor_arguments(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from coverage_opt.commands._util import executor_options, print_json
    from coverage_opt.experiments.records import records_path
    from coverage_opt.experiments.report import build_report
    from coverage_opt.experiments.runner import run_experiment, summary_line
    from coverage_opt.experiments.spec import MAX_RUNS, load_experiment
    from coverage_opt.fileio import check_outputs, prepare_dir
    from coverage_opt.validate import integer_at_least

    t0 = time.perf_counter()
    jobs = integer_at_least(args.jobs, "--jobs", 0, text=True, note="0: all usable CPUs")
    max_total = (
        MAX_RUNS if args.max_total is None
        else integer_at_least(args.max_total, "--max-total", 1, text=True)
    )
    spec = args.experiment or (DEFAULT_QUICK if args.quick else DEFAULT_FULL)
    experiment = load_experiment(spec, max_total=max_total)
    out = prepare_dir(args.out, "--out")
    rec_dir = out / "records"
    check_outputs(
        {"report": out / "report.pdf", "manifest": out / "report.json"}, experiment.sources
    )
    status = 0
    executor = executor_options(args)
    if not args.rebuild_only:
        summary = run_experiment(
            experiment, rec_dir, jobs=jobs, progress=not args.no_progress, **executor
        )
        print(summary_line(summary), file=sys.stderr)
        for run_id, error in summary.failures:
            print(f"failed: {run_id}: {error}", file=sys.stderr)
        status = 0 if summary.failed == 0 else 1
    result = build_report(
        records_path(rec_dir, experiment), out / "report.pdf", experiment=experiment.name
    )
    elapsed = time.perf_counter() - t0
    if args.json:
        print_json(result.as_dict() | {"total_s": elapsed})
    else:
        print(f"wrote {result.pdf} ({result.pages} pages) in {elapsed:.1f} s; sections:")
        for s in result.sections:
            print(f"  p.{s.first_page:<3d} {s.title} ({s.pages} page{'s' * (s.pages > 1)})")
    return status
