"""Bench suite ``route``: the route-level waypoint states of a long patrol (issue 13).

:func:`coverage_opt.motion.route.route_states` chooses the heading and steering angle of every
waypoint of a patrol before driving (the ``"smooth"`` states: search, repairs of infeasible legs,
final dense check). The issue's target is a 400-waypoint patrol in under 2 s. The suite covers a
pentagonal field scaled so that the complete patrol at ``R_c = 2 m`` has about ``WAYPOINTS``
waypoints (the built-in small field's robot: ``l = 0.6 m``, ``max_steer = 0.7 rad``, servo
1.5 rad/s; the centres kept the simulation's default inset inside the field), plans the patrol
once, and times ``route_states`` alone (median of the repeats, wall
and process CPU time), with the paper states (checked, not searched) as the reference.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable
from typing import Any

from coverage_opt.bench.targets import target

__all__ = ["WAYPOINTS", "REPEATS", "run", "measure_route"]

WAYPOINTS: dict[str, int] = {"quick": 400, "full": 400}
"""Approximate waypoints of the timed patrol per profile."""

REPEATS: dict[str, int] = {"quick": 3, "full": 5}
"""Timed repeats per profile (medians reported)."""

_FIELD = ((0.0, 0.0), (29.0, 0.0), (32.0, 13.0), (19.0, 21.0), (0.0, 19.0))
"""The built-in small field's polygon [m]; scaled to reach the waypoint count."""


def measure_route(waypoints: int, repeats: int) -> dict[str, Any]:
    """Time ``route_states`` (smooth and paper) on a patrol of about ``waypoints`` waypoints.

    Parameters
    ----------
    waypoints : int
        Target number of waypoints (the field is scaled by ``sqrt(waypoints / n0)``, ``n0`` the
        disks of the unscaled field's cover, counted first with the same radius and inset).
    repeats : int
        Timed repeats of each mode.

    Returns
    -------
    dict
        ``waypoints`` (actual), ``states`` (route states incl. via poses), ``smooth_s`` /
        ``smooth_cpu_s`` / ``paper_s`` (medians [s]), ``feasible`` (the smooth route's dense
        check), ``infeasible_legs``, ``vias``.
    """
    import numpy as np
    import shapely

    from coverage_opt.cover.modes import cover_region
    from coverage_opt.cover.region import Region
    from coverage_opt.motion.route import route_states
    from coverage_opt.motion.route_eval import RouteContext
    from coverage_opt.motion.vehicle import Vehicle
    from coverage_opt.patrol import plan_patrol
    from coverage_opt.sim.config import default_inset

    vehicle = Vehicle(wheelbase=0.6, max_steer=0.7, max_steer_rate=1.5)
    inset = default_inset(vehicle, 2.0)
    n0 = len(cover_region(Region(shapely.Polygon(_FIELD)), 2.0, "certified", inset=inset).centers)
    scale = math.sqrt(waypoints / n0)
    region = Region(shapely.Polygon([(scale * x, scale * y) for x, y in _FIELD]))
    cover = cover_region(region, 2.0, "certified", inset=inset)
    patrol = plan_patrol(cover, None, "complete", False, wheelbase=vehicle.wheelbase)
    poses = np.asarray(patrol.poses, dtype=float)
    gears = np.asarray(patrol.gears)
    ctx = RouteContext(vehicle, region=region, margin=0.0, index="curvature")

    def timed(mode: str) -> tuple[float, float, Any]:
        w0, c0 = time.perf_counter(), time.process_time()
        states = route_states(poses[:, :2], gears, ctx, theta=poses[:, 2], mode=mode)
        return time.perf_counter() - w0, time.process_time() - c0, states

    smooth = [timed("smooth") for _ in range(repeats)]
    paper = [timed("paper") for _ in range(repeats)]
    states = smooth[-1][2]
    summary = states.summary()
    return {
        "waypoints": int(poses.shape[0]),
        "states": int(np.asarray(states.theta).size),
        "smooth_s": statistics.median(s[0] for s in smooth),
        "smooth_cpu_s": statistics.median(s[1] for s in smooth),
        "paper_s": statistics.median(s[0] for s in paper),
        "feasible": bool(summary["feasible"]),
        "infeasible_legs": int(summary["infeasible_legs"]),
        "vias": int(summary["vias"]),
    }


def run(
    profile: str = "quick", progress: Callable[[str], None] | None = None
) -> dict[str, Any]:
    """Run the suite; see the module docstring."""
    say = progress or (lambda _msg: None)
    n = WAYPOINTS[profile]
    say(f"  route: waypoint states of a ~{n}-waypoint patrol ({REPEATS[profile]} repeats)")
    res = measure_route(n, REPEATS[profile])
    ratios = {"route.smooth_over_paper": res["smooth_s"] / res["paper_s"]}
    targets = [
        target(f"route states, {res['waypoints']} waypoints (wall)", res["smooth_s"], "<=", 2.0,
               "s"),
    ]
    return {"results": {"route": res}, "ratios": ratios, "targets": targets, "skipped": {}}
