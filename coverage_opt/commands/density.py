"""``coverage-opt density``: the Theorem 1 experiment (density of the paper's pattern)."""

from __future__ import annotations

import argparse
from typing import Any

from coverage_opt.commands._util import print_json
from coverage_opt.fileio import prepare_output, write_text
from coverage_opt.jsonable import dumps_text
from coverage_opt.validate import integer_at_least, positive

__all__ = ["register", "run"]


def register(subparsers: Any) -> None:
    """Add the ``density`` subcommand."""
    p = subparsers.add_parser(
        "density",
        help="density of the paper's pattern on rectangles against the limit 1.2092",
        description=(
            "For rectangles y_w = SIZE R_c, x_w = ASPECT y_w: n, m (eq. 4/5), count n m, eq. (6) "
            "without rounding, density count pi R_c^2 / (x_w y_w) and the limit 2 pi sqrt(3)/9."
        ),
    )
    p.add_argument("--sizes", nargs="+", metavar="SIZE", help="heights y_w in units of R_c")
    p.add_argument("--aspects", nargs="+", metavar="ASPECT", help="ratios x_w / y_w")
    p.add_argument("--radius", default="1", metavar="RC", help="disk radius R_c [m]")
    p.add_argument("--check-limit", default="20000", metavar="N",
                   help="certify coverage of W for patterns with at most N disks (integer >= 0; "
                        "0: never)")
    p.add_argument("--json", action="store_true", help="print a JSON list of rows")
    p.add_argument("--output", metavar="FILE", help="also write the JSON rows to FILE")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``coverage-opt density``."""
    from coverage_opt.cover.density import DEFAULT_ASPECTS, DEFAULT_SIZES, density_table

    radius = positive(args.radius, "--radius", text=True)
    sizes = [positive(s, "--sizes", text=True) for s in args.sizes or ()] or DEFAULT_SIZES
    aspects = [positive(a, "--aspects", text=True) for a in args.aspects or ()] or DEFAULT_ASPECTS
    check_limit = integer_at_least(
        args.check_limit, "--check-limit", 0, text=True, note="0: never certify"
    )
    if args.output:
        prepare_output(args.output, "--output")
    rows = density_table(sizes, aspects, radius, check_limit=check_limit)
    if args.output:
        write_text(args.output, dumps_text(rows, indent=True) + "\n", "--output")
    if args.json:
        print_json(rows)
        return 0
    print(f"{'x_w':>9} {'y_w':>8} {'n':>5} {'m':>5} {'count':>9} {'eq.(6)':>11} "
          f"{'density':>8} {'excess':>8} {'trimmed':>9} {'cov.radius':>10}")
    for r in rows:
        cov = "-" if r["coverage_radius"] is None else f"{r['coverage_radius']:.6f}"
        print(f"{r['x_w']:9g} {r['y_w']:8g} {r['n']:5d} {r['m']:5d} {r['count']:9d} "
              f"{r['count_eq6']:11.2f} {r['density']:8.4f} {100 * r['excess']:7.2f}% "
              f"{r['count_trimmed']:9d} {cov:>10}")
    print(f"limit 2 pi sqrt(3)/9 = {rows[0]['density_limit']:.4f}")
    return 0
