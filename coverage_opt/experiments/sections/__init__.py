"""Report sections of the pipeline stages (density, cover, patrol, trajectory, solvers, dynamic).

Each builder takes a :class:`~coverage_opt.experiments.report.ReportContext` and returns the
section's pages (matplotlib figures), or ``None`` when the records it needs are absent. Builders
read recorded results only; drawing reuses the stages' ``coverage_opt.plotting`` functions.
:data:`STAGE_SECTIONS` lists them in report order;
:func:`coverage_opt.experiments.report.sections` adds the always-present ones.

* :mod:`.cover` -- Theorem 1 density, cover modes, patrol path (kinds ``density``,
  ``cover_modes``, ``square_cover``, ``patrol``).
* :mod:`.trajectory` -- a leg among moving obstacles, the three-solver comparison (kinds
  ``segment``, ``compare``).
* :mod:`.dynamic` -- dynamic patrol runs (kind ``simulate``).
* :mod:`.safety` -- safety among movers: collision rates per cell by the oracle's class
  (kind ``simulate``).
* :mod:`.lanes` -- hex spiral against the lane patrol (kind ``lanes_compare``).
* :mod:`.bench` -- the benchmark pages (from ``coverage-opt bench`` results, not records).
"""

from __future__ import annotations

from typing import Any

from coverage_opt.experiments.sections.bench import section_bench
from coverage_opt.experiments.sections.cover import section_cover, section_density, section_patrol
from coverage_opt.experiments.sections.dynamic import section_dynamic
from coverage_opt.experiments.sections.lanes import section_lanes
from coverage_opt.experiments.sections.safety import section_safety
from coverage_opt.experiments.sections.trajectory import section_solvers, section_trajectory

__all__ = [
    "STAGE_SECTIONS",
    "section_density",
    "section_cover",
    "section_patrol",
    "section_trajectory",
    "section_solvers",
    "section_dynamic",
    "section_safety",
    "section_lanes",
    "section_bench",
]

STAGE_SECTIONS: list[tuple[str, str, Any]] = [
    ("density", "Theorem 1: density and the finite-size gap", section_density),
    ("cover", "Cover modes: paper, certified, min", section_cover),
    ("patrol", "Patrol path through the disk centres", section_patrol),
    ("trajectory", "Trajectories among moving obstacles", section_trajectory),
    ("solvers", "Three a6 solvers: comparison", section_solvers),
    ("dynamic", "Dynamic patrol in an uncertain world", section_dynamic),
    ("safety", "Safety among movers: collisions by oracle class", section_safety),
    ("lanes", "Lane patrol against the hex spiral", section_lanes),
    ("bench", "Benchmarks: scaling, solver ratios, distance to the limits", section_bench),
]
"""``(key, title, builder)`` in report order."""
