"""Benchmarks of coverage_opt: scaling, solver ratios, and the distance to the physical limits.

The benchmark suite is a *consumer* of the library (the library never imports it) and is not
part of the default test run. It is run as ``coverage-opt bench`` (see
:mod:`coverage_opt.commands.bench`) and writes its numbers to JSON (``reports/bench/``).

Modules
-------
timing
    Wall-clock timing (``time.perf_counter``, repeats, medians) and peak memory
    (``tracemalloc`` in process, ``resource.getrusage`` high-water mark in an isolated child).
machine
    Description of the machine a result was measured on.
dubins
    Dubins and Reeds--Shepp shortest-path distances through OMPL's Python bindings (optional
    ``bench`` extra), imported lazily.
baseline
    The baseline of *ratios* (never absolute times) and the regression check.
scaling, solvers, limits
    The three suites of issue 8.
report
    Tables and figures for the PDF report, built from a result JSON only.

Importing this package is light: the suites import the stages they measure inside functions.
"""

from __future__ import annotations

__all__: list[str] = []
