"""Export of a simulated patrol: the replayable JSON document, a trajectory CSV and GeoJSON.

Library functions build the documents (plain dicts / strings); the ``simulate`` command writes
them. The JSON document (:func:`run_to_dict`) is also what ``coverage-opt animate`` and the
report read.

JSON keys: ``trajectory`` (``t, x, y, theta, phi, u1, u2`` arrays of the executed guide-point
run, and ``steps``: the row where each re-planning step starts), ``obstacles`` (for each: its
``radius``, its true ``t, x, y`` samples, and its exact schedule ``center, velocity,
schedule``), ``waypoints`` (planned ``[x, y, theta]``), ``visits`` (``[route index, time]``),
``skipped``, ``coverage`` (``t, fraction``), ``collisions``, ``collision_intervals``,
``collision_events`` (the collision oracle's classes, :mod:`coverage_opt.sim.oracle`: ``t``,
``obstacle``, ``threat_t``, ``class``, ``witness``), ``min_clearance``, ``fallbacks``,
``replans``, ``legs``, ``region`` (exterior and holes), ``centers``, ``route``, ``robot``,
``sensing_radius``, ``coverage_radius``, ``metrics``, ``config`` and ``schema``.
"""

from __future__ import annotations

import io
import math
from typing import Any

import numpy as np

__all__ = ["EXPORT_SCHEMA", "run_to_dict", "trajectory_csv", "run_geojson", "obstacle_samples"]

EXPORT_SCHEMA = 1


def obstacle_samples(obstacles, t_end: float, dt: float) -> tuple[np.ndarray, list[np.ndarray]]:
    """True obstacle positions on a uniform grid ``0, dt, ..., t_end`` (plus ``t_end``)."""
    n = max(int(math.ceil(t_end / dt)), 1)
    t = np.linspace(0.0, t_end, n + 1) if t_end > 0 else np.array([0.0])
    return t, [np.asarray(ob.position(t)) for ob in obstacles]


def _config_dict(config: Any) -> dict[str, Any]:
    v = config.vehicle
    return {
        "name": config.name,
        "coverage_radius": config.coverage_radius,
        "cover_mode": config.cover_mode,
        "patrol_mode": config.patrol_mode,
        "closed": config.closed,
        "start": None
        if config.start is None
        else [config.start.x, config.start.y, config.start.theta],
        "sensing_radius": config.sensing_radius if math.isfinite(config.sensing_radius) else "inf",
        "index": config.index,
        "sample_period": config.sample_period,
        "samples": config.samples,
        "solver": config.solver,
        "seed": config.seed,
        "vehicle": {
            "wheelbase": v.wheelbase,
            "wheel_radius": v.wheel_radius,
            "radius": v.radius,
            "max_steer": v.max_steer,
            "max_steer_rate": v.max_steer_rate,
            "speed": v.speed,
        },
        "options": {
            name: getattr(config.options, name)
            for name in type(config.options).__dataclass_fields__
        },
    }


def run_to_dict(run: Any, *, obstacle_dt: float | None = None) -> dict[str, Any]:
    """The replayable JSON document of a :class:`~coverage_opt.sim.simulation.PatrolRun`."""
    res = run.result
    region = run.config.region
    t = np.asarray(res.t)
    duration = float(t[-1]) if t.size else 0.0
    if obstacle_dt is None:
        obstacle_dt = max(run.config.options.dt, duration / 4000.0)
    ob_t, ob_xy = obstacle_samples(run.obstacles, duration, obstacle_dt)
    return {
        "schema": EXPORT_SCHEMA,
        "name": run.config.name,
        "trajectory": {
            "t": t,
            "x": res.states[:, 0],
            "y": res.states[:, 1],
            "theta": res.states[:, 2],
            "phi": res.states[:, 3],
            "u1": res.inputs[:, 0],
            "u2": res.inputs[:, 1],
            "steps": res.steps,
        },
        "obstacles": [
            {
                "radius": ob.radius,
                "t": ob_t,
                "x": xy[:, 0],
                "y": xy[:, 1],
                "center": list(ob.center),
                "velocity": list(ob.velocity),
                "schedule": [list(s) for s in ob.schedule],
            }
            for ob, xy in zip(run.obstacles, ob_xy, strict=True)
        ],
        "waypoints": np.asarray(res.waypoints),
        "route": np.asarray(run.patrol.route),
        "centers": np.asarray(run.cover.centers),
        "visits": [[int(i), float(tt)] for i, tt in res.visits],
        "skipped": list(res.skipped),
        "coverage": {"t": run.coverage_t, "fraction": run.coverage_fraction},
        "collisions": int(run.clearance.collisions),
        "collision_intervals": [list(iv) for iv in run.clearance.collision_intervals],
        "collision_events": list(getattr(run, "collision_events", ())),
        "min_clearance": run.clearance.min_clearance if run.obstacles else None,
        "clearance": run.clearance.clearance if run.obstacles else None,
        "fallbacks": list(res.fallbacks),
        "replans": list(res.replans),
        "legs": [
            {
                "target": leg.target,
                "goal": list(leg.goal),
                "reverse": leg.reverse,
                "t_start": leg.t_start,
                "t_end": leg.t_end,
                "reached": leg.reached,
                "status": leg.status,
                "replans": leg.replans,
                "fallbacks": leg.fallbacks,
                "rows": list(leg.sample_range),
            }
            for leg in res.legs
        ],
        "region": {
            "exterior": np.asarray(region.vertices),
            "holes": [np.asarray(h) for h in region.holes],
        },
        "coverage_radius": run.config.coverage_radius,
        "sensing_radius": run.config.sensing_radius
        if math.isfinite(run.config.sensing_radius)
        else None,
        "robot": {
            "wheelbase": run.config.vehicle.wheelbase,
            "wheel_radius": run.config.vehicle.wheel_radius,
            "radius": run.config.vehicle.radius,
            "max_steer": run.config.vehicle.max_steer,
        },
        "start": np.asarray(run.start),
        "time_to_full_coverage": run.time_to_full,
        "metrics": run.metrics,
        "config": _config_dict(run.config),
    }


def trajectory_csv(doc: dict[str, Any]) -> str:
    """The executed trajectory as CSV text (``t,x,y,theta,phi,u1,u2``, one row per sample).

    At each re-planning instant the row appears twice (end of one step, start of the next):
    same time and state, inputs may differ.
    """
    tr = doc["trajectory"]
    cols = ["t", "x", "y", "theta", "phi", "u1", "u2"]
    data = np.column_stack([np.asarray(tr[c], dtype=float) for c in cols])
    buf = io.StringIO()
    buf.write(",".join(cols) + "\n")
    np.savetxt(buf, data, delimiter=",", fmt="%.10g")
    return buf.getvalue()


def _ring(points: Any) -> list[list[float]]:
    pts = [[float(x), float(y)] for x, y in np.asarray(points, dtype=float)]
    if pts and pts[0] != pts[-1]:
        pts.append(pts[0])
    return pts


def run_geojson(doc: dict[str, Any]) -> dict[str, Any]:
    """A GeoJSON FeatureCollection: the region, the disk centres, the waypoints and the path.

    Coordinates are the scenario's planar coordinates [m] (no CRS: GeoJSON readers treat them
    as given; set the CRS in the GIS tool).
    """
    region = doc["region"]
    tr = doc["trajectory"]
    path = [[float(x), float(y)] for x, y in zip(tr["x"], tr["y"], strict=True)]
    dedup = [p for i, p in enumerate(path) if i == 0 or p != path[i - 1]]
    features = [
        {
            "type": "Feature",
            "properties": {"kind": "region", "name": doc.get("name")},
            "geometry": {
                "type": "Polygon",
                "coordinates": [_ring(region["exterior"])] + [_ring(h) for h in region["holes"]],
            },
        },
        {
            "type": "Feature",
            "properties": {"kind": "centers", "coverage_radius": doc["coverage_radius"]},
            "geometry": {
                "type": "MultiPoint",
                "coordinates": [[float(x), float(y)] for x, y in np.asarray(doc["centers"])],
            },
        },
        {
            "type": "Feature",
            "properties": {"kind": "waypoints"},
            "geometry": {
                "type": "LineString",
                "coordinates": [[float(w[0]), float(w[1])] for w in np.asarray(doc["waypoints"])],
            },
        },
        {
            "type": "Feature",
            "properties": {"kind": "path", "duration_s": float(tr["t"][-1])},
            "geometry": {"type": "LineString", "coordinates": dedup},
        },
    ]
    return {"type": "FeatureCollection", "features": features}
