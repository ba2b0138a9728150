"""``coverage-opt bench``: run the benchmark suites, write JSON, check ratios against the baseline.

Examples::

    coverage-opt bench                         # quick profile, all suites -> reports/bench/
    coverage-opt bench --profile full --suite scaling --out reports/bench
    coverage-opt bench --check                 # quick run, compare ratios, exit 1 on regression
    coverage-opt bench --check --results reports/bench/bench-quick.json   # no re-run
    coverage-opt bench --update-baseline       # quick run, rewrite the packaged baseline

Exit status: 0 ok, 1 a ratio regressed beyond its tolerance (``--check``), 2 bad input.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["register", "run"]


def register(subparsers: argparse._SubParsersAction) -> None:
    from coverage_opt.bench.run import PROFILES, SUITES

    p = subparsers.add_parser(
        "bench",
        help="benchmarks: scaling, solver ratios, distance to the limits; --check for regressions",
        description=(
            "Run the benchmark suites (not part of the test run), write the numbers to JSON, "
            "and optionally compare the ratios with the stored baseline."
        ),
    )
    p.add_argument(
        "--suite",
        action="append",
        choices=SUITES,
        help="suite to run (repeatable; default: all)",
    )
    p.add_argument(
        "--profile",
        choices=PROFILES,
        default="quick",
        help="quick (what --check and the baseline use) or full (docs/benchmarks.md numbers)",
    )
    p.add_argument(
        "--out", type=Path, default=Path("reports/bench"), help="directory for the result JSON"
    )
    p.add_argument(
        "--results",
        type=Path,
        nargs="+",
        help="use these result JSON files instead of running (merged in order; for --check, "
        "--update-baseline, or to combine suites run separately into --out)",
    )
    p.add_argument("--json", action="store_true", help="print the result document on stdout")
    p.add_argument(
        "--markdown", action="store_true", help="print the machine and every table as Markdown"
    )
    p.add_argument(
        "--check", action="store_true", help="compare ratios with the baseline; exit 1 if worse"
    )
    p.add_argument("--baseline", type=Path, help="baseline file (default: the packaged one)")
    p.add_argument(
        "--update-baseline",
        action="store_true",
        help="write the ratios of this run to the baseline file",
    )
    p.add_argument(
        "--max-disks",
        help="scaling suite: largest decade of disk counts (e.g. 1e6; at most the cover's "
        "MAX_LATTICE_POINTS = 1e7)",
    )
    p.add_argument(
        "--profile-hotspots",
        action="store_true",
        help="scaling suite: cProfile the largest decade and record the top functions",
    )
    p.set_defaults(func=run)


_DOC_FIELDS = {"profile": str, "machine": dict, "suites": dict, "ratios": dict}


def _load_results(path: Path) -> dict:
    from coverage_opt.bench.run import SCHEMA
    from coverage_opt.errors import ScenarioError
    from coverage_opt.fileio import read_json

    doc = read_json(path, "bench results", error=ScenarioError)
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA:
        raise ScenarioError(f"{path} is not a bench result file (expected schema {SCHEMA!r})")
    for key, kind in _DOC_FIELDS.items():
        if not isinstance(doc.get(key), kind):
            raise ScenarioError(
                f"{path}: field {key!r} must be a JSON {'object' if kind is dict else 'string'}"
            )
    return doc


def _bad_results(exc: Exception) -> Exception:
    """A result document whose inner fields have the wrong type or shape: bad input."""
    from coverage_opt.errors import ScenarioError

    return ScenarioError(
        "the bench results do not have the fields expected "
        f"({type(exc).__name__}: {' '.join(str(exc).split())[:200]})"
    )


def _summary(doc: dict) -> str:
    from coverage_opt.bench.report import summary_text

    return summary_text(doc)


def run(args: argparse.Namespace) -> int:
    from coverage_opt.errors import CoverageOptError

    try:
        return _run(args)
    except CoverageOptError:
        raise
    except (KeyError, TypeError, ValueError, IndexError, AttributeError) as exc:
        if args.results is None:  # our own fresh results: not an input problem
            raise
        raise _bad_results(exc) from exc


def _run(args: argparse.Namespace) -> int:
    from coverage_opt.bench import baseline as bl
    from coverage_opt.bench.run import SUITES, run_suites
    from coverage_opt.cover.lattice import MAX_LATTICE_POINTS
    from coverage_opt.fileio import check_outputs, prepare_dir, write_text
    from coverage_opt.jsonable import dumps_text, print_json, to_jsonable
    from coverage_opt.validate import at_most, integer_at_least

    inputs = [*(args.results or ()), args.baseline]
    base = bl.load_baseline(args.baseline) if args.check else None  # bad baseline: fail first
    if args.results is not None:
        from coverage_opt.bench.run import merge_documents

        doc = merge_documents([_load_results(path) for path in args.results])
        if len(args.results) > 1:
            path = args.out / f"bench-{doc['profile']}.json"
            check_outputs({"merged results": path}, inputs)
            prepare_dir(args.out, "--out")
            write_text(path, dumps_text(doc, indent=True) + "\n", "--out")
            print(f"wrote {path} (merged {len(args.results)} files)", file=sys.stderr)
    else:
        options: dict[str, dict] = {}
        if args.max_disks is not None:
            max_disks = integer_at_least(args.max_disks, "--max-disks", 1, text=True)
            at_most(
                max_disks, MAX_LATTICE_POINTS, f"--max-disks {args.max_disks}",
                limit_name=f"MAX_LATTICE_POINTS = {MAX_LATTICE_POINTS:g} of the cover stage",
            )
            options.setdefault("scaling", {})["max_disks"] = max_disks
        if args.profile_hotspots:
            options.setdefault("scaling", {})["hotspots"] = True
        name = (
            f"bench-{args.profile}.json"
            if args.suite is None
            else (f"bench-{args.profile}-{'-'.join(args.suite)}.json")
        )
        path = args.out / name
        check_outputs({"results": path}, inputs)  # before the suites run, not after
        prepare_dir(args.out, "--out")
        doc = run_suites(
            args.suite or SUITES,
            profile=args.profile,
            options=options,
            progress=lambda msg: print(msg, file=sys.stderr, flush=True),
        )
        doc = to_jsonable(doc)  # plain values in memory too (the summary and --check read it)
        write_text(path, dumps_text(doc, indent=True) + "\n", "--out")
        print(f"wrote {path}", file=sys.stderr)

    if args.json:
        print_json(doc)
    elif args.markdown:
        from coverage_opt.bench.report import markdown_text

        print(markdown_text(doc))
    else:
        print(_summary(doc))

    status = 0
    if base is not None:
        made_from = base.get("source", {}).get("profile")
        if made_from is not None and made_from != doc.get("profile"):
            from coverage_opt.errors import InvalidParameterError

            raise InvalidParameterError(
                f"the baseline was made from the {made_from!r} profile but these results are "
                f"{doc.get('profile')!r}; run --check with --profile {made_from}"
            )
        checks = bl.check_ratios(doc["ratios"], base, skipped_prefixes=doc.get("skipped", {}))
        print(bl.format_checks(checks), file=sys.stderr if args.json else sys.stdout)
        if any(c.failed for c in checks):
            status = 1
    if args.update_baseline:
        from coverage_opt.bench.baseline import DEFAULT_BASELINE

        target = args.baseline or Path(__file__).resolve().parents[1] / "data" / DEFAULT_BASELINE
        source = {
            "profile": doc.get("profile"),
            "machine": {
                "cpu": doc["machine"]["cpu"].get("model"),
                "cores": doc["machine"]["cpu"].get("usable_cores"),
                "git_commit": doc["machine"].get("git_commit"),
                "timestamp": doc["machine"].get("timestamp"),
            },
        }
        bl.save_baseline(bl.make_baseline(doc["ratios"], source), target)
        print(f"wrote baseline {target} ({len(doc['ratios'])} ratios)", file=sys.stderr)
    return status
