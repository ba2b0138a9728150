"""Closed loop: the world (random movers, sensor), the patrol simulation, metrics, export.

In: a :class:`PatrolConfig` (region, cover, patrol, robot, planner, movers). Out: a
:class:`PatrolRun` (executed trajectory, re-plans, legs, coverage over time) whose metrics are
measured independently of the planners (:mod:`.metrics`), exported to JSON/CSV/GeoJSON
(:mod:`.export`) and animated (:mod:`.animate`).

Modules, from the bottom up:

- :mod:`.world`: seeded random movers with piecewise-constant velocities, the range-limited noisy
  sensor (Assumption 3);
- :mod:`.config`: the configuration records :class:`SimulationOptions` (the ``[simulation]``
  table) and :class:`PatrolConfig`;
- :mod:`.legs`: leg geometry (mirror symmetry of model (12), Dubins approach arcs, leg
  durations) and the leg executor interface (:class:`LegRequest` -> :class:`LegRun`), with
  :func:`replan_executor`, the executor backed by the trajectory stage's re-planning loop;
- :mod:`.patrol_loop`: :func:`run_patrol`, the patrol-level loop with the skip and revisit
  policy -> :class:`SimulationResult`;
- :mod:`.simulation`: :func:`patrol_config` (scenario -> config) and :func:`simulate` (cover ->
  patrol -> :func:`run_patrol` -> metrics);
- :mod:`.metrics`: independent run metrics (constraint (2) checked densely, coverage over time,
  exact completeness);
- :mod:`.export`: the replayable JSON document, trajectory CSV and GeoJSON of a run;
- :mod:`.animate`: GIF animation of an exported run (matplotlib imported when called).

Importing this package imports neither casadi, cvxpy nor matplotlib.

The module is named ``simulation`` (not ``simulate``) so that the re-exported function
:func:`simulate` does not shadow it: ``mock.patch("coverage_opt.sim.simulation.X")`` reaches
the module.
"""

from __future__ import annotations

from coverage_opt.sim.animate import animate_run, frame_times
from coverage_opt.sim.config import PatrolConfig, SimulationOptions
from coverage_opt.sim.export import (
    EXPORT_SCHEMA,
    obstacle_samples,
    run_geojson,
    run_to_dict,
    trajectory_csv,
)
from coverage_opt.sim.legs import (
    LegExecutor,
    LegRequest,
    LegRun,
    approach_poses,
    leg_duration,
    mirror_inputs,
    mirror_states,
    replan_executor,
)
from coverage_opt.sim.metrics import (
    ClearanceReport,
    clearance_check,
    coverage_complete_time,
    coverage_timeline,
    path_length,
)
from coverage_opt.sim.patrol_loop import LegRecord, SimulationResult, run_patrol
from coverage_opt.sim.simulation import PatrolRun, patrol_config, simulate
from coverage_opt.sim.world import Measurement, RandomObstacleSpec, Sensor, random_obstacles

__all__ = [
    # world
    "RandomObstacleSpec",
    "random_obstacles",
    "Sensor",
    "Measurement",
    # configuration
    "SimulationOptions",
    "PatrolConfig",
    # legs
    "mirror_states",
    "mirror_inputs",
    "approach_poses",
    "LegRequest",
    "LegRun",
    "LegExecutor",
    "leg_duration",
    "replan_executor",
    # patrol loop
    "LegRecord",
    "SimulationResult",
    "run_patrol",
    # simulation
    "PatrolRun",
    "patrol_config",
    "simulate",
    # metrics
    "ClearanceReport",
    "clearance_check",
    "coverage_timeline",
    "coverage_complete_time",
    "path_length",
    # export and animation
    "EXPORT_SCHEMA",
    "run_to_dict",
    "trajectory_csv",
    "run_geojson",
    "obstacle_samples",
    "animate_run",
    "frame_times",
]
