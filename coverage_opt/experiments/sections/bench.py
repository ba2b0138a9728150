"""Report section of the benchmarks: the pages of the newest ``coverage-opt bench`` result.

:func:`section_bench` defers to :func:`coverage_opt.bench.report.section_bench`, imported only
when the report is built.
"""

from __future__ import annotations

from typing import Any

__all__ = ["section_bench"]


def section_bench(ctx: Any) -> list[Any] | None:
    """Benchmarks (issue 8) from the newest ``coverage-opt bench`` result, if there is one."""
    from coverage_opt.bench.report import section_bench as build

    return build(ctx)
