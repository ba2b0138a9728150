"""Benchmark (not a test): the solver suite of ``coverage-opt bench``, from a checkout.

A thin entry point over :mod:`coverage_opt.bench.solvers`; it runs

    coverage-opt bench --suite solvers --markdown [OPTIONS]

with any further options passed on (``--profile quick|full``, ``--out DIR``, ``--json``,
``--check``; see ``coverage-opt bench --help``). The suite times build + solve per re-plan of the
three a6 solvers on the same problems in one run (warm: ipopt's NLP built once per shape and
warm-started, socp through cvxpy DPP), the cold first call of each solver, and the speed-up ratios
of ``interval`` over ``ipopt`` and ``socp`` against the issue's targets (100x, 30x at 5 obstacles
x 200 samples).

Run: ``python benchmarks/bench_solvers.py [--profile full] [--out reports/bench]``.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from coverage_opt.cli import main  # noqa: E402


def run(argv: list[str] | None = None) -> int:
    """``coverage-opt bench --suite solvers --markdown`` plus ``argv``; the exit status."""
    extra = sys.argv[1:] if argv is None else argv
    return main(["bench", "--suite", "solvers", "--markdown", *extra])


if __name__ == "__main__":
    raise SystemExit(run())
