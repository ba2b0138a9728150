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
    ``bench`` extra), imported lazily; an executed leg's rear-axle length against them
    (``leg_ratios``, used by the solvers and limits suites).
baseline
    The baseline of *ratios* (never absolute times) and the regression check.
targets
    The target records (``value op bound``, met or not) the suites return.
run
    Runs the suites (found by name, imported when run) and assembles one result document.
scaling, solvers, limits
    The three suites of issue 8.
throughput
    Issue 18: a sweep on Dask's ``LocalCluster`` against the local pool; ``patrol --json``
    against the library call.
report
    Tables and figures for the PDF report, built from a result JSON only.

Importing this package is light: the suites import the stages they measure inside functions,
and this ``__init__`` imports none of its modules (the memory measurements run in ``spawn``
children, whose baseline would grow with every module imported here).
"""

from __future__ import annotations

__all__: list[str] = []
