"""Run kind ``lanes_compare``: hex spiral (paper and smooth states) against the lane patrol.

One run drives one patrol of one region in free space (no obstacles) with the closed-loop
simulation (:func:`coverage_opt.sim.simulation.simulate`) and records what the comparison of
issue 15 needs: planned length, executed length, time to certified 100 %
(:func:`coverage_opt.sim.metrics.certified_cover_time`), turns, peak steering rate, how far the
guide point left ``Omega``, and the planning times.

``params``:

* ``region``: a name of the built-in regions (``builtin:regions.toml``) or
  :data:`FIELD_NAME` (the 100 m x 60 m rectangle rotated 30 degrees of the issue);
* ``patrol``: ``"hex-paper"`` (the complete hex spiral with the seed's waypoint states),
  ``"hex-smooth"`` (the same with route-level smooth states) or ``"lanes"``;
* ``radius`` [m]; ``robot``: ``[robot]`` keys of a scenario (wheelbase, max_steer, ...);
* ``max_time`` [s], ``dt`` [s].

**Turns.** Hex: the waypoints whose heading directions differ by more than 45 degrees
(every lattice turn is 60 or 120 degrees; jump paths included). Lanes: the designed turns
(lane to lane, and every join of the ring), :attr:`~coverage_opt.patrol.lanes.LanePatrol.turns`.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from coverage_opt.errors import ScenarioError

__all__ = ["FIELD_NAME", "FIELD_POLYGON", "PATROLS", "run_lanes_compare", "turn_count"]

FIELD_NAME = "field-100x60-rot30"
"""The issue's reference field: 100 m x 60 m, rotated 30 degrees about its first corner."""


def _field() -> list[list[float]]:
    c, s = math.cos(math.radians(30.0)), math.sin(math.radians(30.0))
    return [[x * c - y * s, x * s + y * c] for x, y in ((0, 0), (100, 0), (100, 60), (0, 60))]


FIELD_POLYGON = _field()

PATROLS = {
    "hex-paper": ("complete", "paper"),
    "hex-smooth": ("complete", "smooth"),
    "lanes": ("lanes", "smooth"),
}
"""Compared patrols: name -> (``[patrol] mode``, ``waypoint_states``)."""


def turn_count(poses: Any, threshold: float = math.radians(45.0)) -> int:
    """Waypoints where the direction of travel turns by more than ``threshold`` [rad]."""
    p = np.asarray(poses, dtype=float)[:, :2]
    if p.shape[0] < 3:
        return 0
    d = np.diff(p, axis=0)
    d = d[np.hypot(d[:, 0], d[:, 1]) > 1e-9]
    h = np.arctan2(d[:, 1], d[:, 0])
    turn = np.abs((np.diff(h) + np.pi) % (2 * np.pi) - np.pi)
    return int(np.count_nonzero(turn > threshold))


def run_lanes_compare(scenario, *, solver=None, seed=None, params) -> dict[str, Any]:
    """One region, one patrol (module docstring)."""
    from coverage_opt.experiments.stage_runs import _params, load_named_regions
    from coverage_opt.scenario.spec import scenario_from_dict
    from coverage_opt.sim.simulation import patrol_config, simulate

    p = _params(
        params,
        {"region": FIELD_NAME, "patrol": "lanes", "radius": 2.5, "robot": {},
         "max_time": 6000.0, "dt": 0.05},
        "lanes_compare",
    )
    if p["patrol"] not in PATROLS:
        raise ScenarioError(f"lanes_compare: patrol must be one of {sorted(PATROLS)}, "
                            f"got {p['patrol']!r}")
    if p["region"] == FIELD_NAME:
        polygon, holes = FIELD_POLYGON, []
    else:
        region = load_named_regions([p["region"]])[p["region"]]
        poly = region.polygon
        polygon = [list(c) for c in poly.exterior.coords[:-1]]
        holes = [[list(c) for c in r.coords[:-1]] for r in poly.interiors]
    mode, states = PATROLS[p["patrol"]]
    doc = {
        "name": f"{p['region']}-{p['patrol']}",
        "robot": dict(p["robot"]),
        "region": {"polygon": polygon, "holes": holes},
        "coverage": {"radius": p["radius"], "mode": "certified"},
        "planner": {"index": "curvature", "solver": solver or "interval"},
        "patrol": {"mode": mode, "waypoint_states": states},
        "simulation": {"max_time": p["max_time"], "dt": p["dt"]},
    }
    config = patrol_config(scenario_from_dict(doc, default_name="lanes_compare"))
    t0 = time.perf_counter()
    run = simulate(config, solver=solver, seed=seed)
    m = run.metrics
    patrol = run.patrol
    witness = None
    if not m["coverage_complete"]:  # where the proof fails: the farthest point of the region
        from coverage_opt.cover.certificate import coverage_radius
        from coverage_opt.cover.path_certificate import path_samples

        pts, _ = path_samples(np.asarray(run.result.states)[:, :2])
        witness = [float(v) for v in coverage_radius(config.region, pts[::4])[1]]
    turns = int(patrol.turns) if mode == "lanes" else turn_count(patrol.poses)
    return {
        "region": p["region"],
        "patrol": p["patrol"],
        "radius": p["radius"],
        "robot": dict(p["robot"]),
        "min_turning_radius": config.vehicle.min_turning_radius,
        "planned_length": float(patrol.length),
        "route_length": m["route_length"],
        "executed_length": m["path_length"],
        "coverage_complete": m["coverage_complete"],
        "time_to_full_coverage": m["time_to_full_coverage"],
        "final_coverage": m["final_coverage"],
        "final_coverage_radius": m["final_coverage_radius"],
        "duration_s": m["duration_s"],
        "turns": turns,
        "waypoints": m["waypoints"],
        "peak_steer": m["peak_steer"],
        "max_steer": m["max_steer"],
        "peak_steer_rate": m["peak_steer_rate"],
        "max_steer_rate": m["max_steer_rate"],
        "max_outside": m["max_outside"],
        "route_feasible": m["route_feasible"],
        "route_vias": m["route_vias"],
        "route_seconds": m["route_seconds"],
        "plan_seconds": getattr(patrol, "seconds", None),
        "skipped": m["skipped"],
        "fallbacks": m["fallbacks"],
        "lanes": patrol.metrics() if mode == "lanes" else None,
        "uncovered_witness": witness,
        "elapsed_s": time.perf_counter() - t0,
    }
