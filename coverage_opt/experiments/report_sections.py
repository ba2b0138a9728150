"""Report sections of the pipeline stages (density, cover, patrol, trajectory, solvers, dynamic).

Each builder takes a :class:`~coverage_opt.experiments.report.ReportContext` and returns the
section's pages (matplotlib figures), or ``None`` when the records it needs are absent.
"""

from __future__ import annotations

from typing import Any

__all__ = ["STAGE_SECTIONS"]

STAGE_SECTIONS: list[tuple[str, str, Any]] = []
"""``(key, title, builder)`` in report order."""
