"""Closed loop: the world (random movers, sensor), the patrol simulation, metrics, export.

In: a :class:`PatrolConfig` (region, cover, patrol, robot, planner, movers). Out: a
:class:`PatrolRun` (executed trajectory, re-plans, legs, coverage over time) whose metrics are
measured independently of the planners (:mod:`.metrics`), exported to JSON/CSV/GeoJSON
(:mod:`.export`) and animated (:mod:`.animate`).
"""
