"""Limits suite (issue 8, item 3): how close the planner gets to what is possible.

Three ratios, each against a bound no planner can beat:

* **Kershner** -- ``N pi R_c^2 / area(Omega)`` for each cover mode and region size. The thinnest
  covering of the plane by equal disks has density ``2 pi / sqrt(27) = 2 pi sqrt(3) / 9 =
  1.2092`` (Kershner 1939), the limit of any cover of a region as ``R_c / size -> 0``. A
  ``paper`` cover with Step 4 can be *incomplete* (the certificate says so), so its density may
  fall below the limit; the ``complete`` column tells which rows are real covers.
* **Patrol length** -- ``length / ((N - 1) sqrt(3) R_c)``: any path through N centres of a
  hexagonal lattice with spacing ``sqrt(3) R_c`` has at least N - 1 steps of that length.
* **Leg length against the Dubins distance** -- every forward leg of a complete patrol is planned
  (obstacle-free, steering-limited: the ``interval`` solver on a :class:`TrajectoryProblem`
  without obstacles when the solver stage is present, else the index minimiser ``alpha*``),
  executed by integrating the kinematic model (12) under the planned inputs, and its executed
  **rear-axle** path length is compared with the Dubins distance (forward only) and the
  Reeds--Shepp distance (forward and reverse) between the executed leg's first and last
  **rear-axle** poses, with the car's minimum turning radius ``r = l / tan(phi_max)``. The rear
  axle is the point the Dubins model describes (it moves along its heading and turns on radius
  ``l / tan(phi)``); the guide point does not (see :mod:`coverage_opt.bench.dubins`). A
  chained-form leg has continuous curvature and the Dubins path does not, so the ratio is
  ``>= 1`` for every leg that respects the steering limit; a ratio below 1 would expose a
  steering violation (the suite records ``max |phi| / phi_max`` per leg). The headline
  distribution is over the **drivable** legs (``|phi| <= phi_max`` along the executed leg, to a
  relative 1e-3); legs without a steering-feasible polynomial (``interval`` reports
  INFEASIBLE, then ``alpha*`` is executed to show how far off it is) are counted and reported
  separately (``*_all_legs``). Reverse legs (at leaves of the patrol graph) are counted and left
  out.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from coverage_opt.bench.dubins import leg_ratios
from coverage_opt.bench.timing import summarize

__all__ = [
    "REQUIRES",
    "KERSHNER",
    "REGIONS",
    "run",
    "unit_region",
    "kershner_rows",
    "patrol_rows",
]

REQUIRES: tuple[str, ...] = (
    "coverage_opt.cover.region",
    "coverage_opt.cover.modes",
    "coverage_opt.patrol.path",
    "coverage_opt.motion.leg",
    "coverage_opt.motion.integrate",
)

KERSHNER = 2.0 * math.pi * math.sqrt(3.0) / 9.0
"""Density of the thinnest covering of the plane by equal disks, 2 pi / sqrt(27) = 1.2092."""

_OCT_ANG = np.radians([0.0, 40.0, 95.0, 150.0, 200.0, 240.0, 290.0, 330.0])
_OCT_RAD = np.array([1.0, 0.9, 1.1, 0.95, 1.05, 0.9, 1.0, 1.1])


def _rot(points: np.ndarray, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return points @ np.array([[c, s], [-s, c]])


REGIONS: dict[str, np.ndarray] = {
    "square": np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]),
    "rect3x1_rot25": _rot(np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 1.0], [0.0, 1.0]]), 0.4363),
    "octagon": np.column_stack([_OCT_RAD * np.cos(_OCT_ANG), _OCT_RAD * np.sin(_OCT_ANG)]),
    "L_shape": np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 2.0], [0.0, 2.0]]),
}
"""Unit shapes (scaled to the wanted area by :func:`unit_region`); ``L_shape`` is not convex."""

SIZES: dict[str, tuple[float, ...]] = {
    "quick": (30.0, 300.0, 3000.0, 30000.0),
    "full": (30.0, 100.0, 300.0, 1000.0, 3000.0, 10000.0, 30000.0, 300000.0),
}
"""Region areas in units of R_c^2."""

if TYPE_CHECKING:
    from coverage_opt.cover.modes import Mode

MODES: tuple[tuple[str, Mode, dict[str, Any]], ...] = (
    ("paper", "paper", {}),
    ("paper+vertices", "paper", {"augment_vertices": True}),
    ("certified", "certified", {}),
    ("min", "min", {}),
)
"""(label, cover mode, options) of the Kershner table."""

MODE_MAX_AREA: dict[str, dict[str, float]] = {
    "quick": {"certified": 3000.0, "min": 300.0},
    "full": {"certified": 30000.0, "min": 3000.0},
}
"""Largest area [R_c^2] per profile and mode (``min`` optimises: 1--9 s per region)."""

STEER_SLACK = 1e-3
"""Relative slack on |phi| <= phi_max for a leg to count as drivable."""

DUBINS_RADII: tuple[float, ...] = (2.0, 4.0)
"""Cover radii [m] of the patrols whose legs are compared with Dubins (spacing sqrt(3) R_c)."""

PATROL_SIZES: dict[str, tuple[float, ...]] = {
    "quick": (300.0, 3000.0),
    "full": (300.0, 3000.0, 30000.0),
}


def _polygon_area(p: np.ndarray) -> float:
    x, y = p[:, 0], p[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def unit_region(name: str, area: float) -> Any:
    """Region ``name`` of :data:`REGIONS` scaled to ``area`` [m^2]."""
    from coverage_opt.cover.region import Region

    shape = REGIONS[name]
    return Region.from_vertices(shape * math.sqrt(area / _polygon_area(shape)))


def _available_modes() -> set[str]:
    from coverage_opt.cover import modes as cover

    return set(getattr(cover, "MODES", ("paper",)))


def kershner_rows(profile: str, radius: float = 1.0, say: Callable[[str], None] = print) -> list:
    """One row per (mode, region, size): N, area, density ratio, completeness, time."""
    from coverage_opt.cover.modes import cover_region

    modes = _available_modes()
    rows = []
    for label, mode, options in MODES:
        if mode not in modes:
            continue
        for name in REGIONS:
            for size in SIZES[profile]:
                if size > MODE_MAX_AREA[profile].get(mode, math.inf):
                    continue
                region = unit_region(name, size * radius**2)
                start = time.perf_counter()
                cover = cover_region(region, radius, mode, **options)
                elapsed = time.perf_counter() - start
                n = cover.count
                rows.append(
                    {
                        "mode": label,
                        "region": name,
                        "area_rc2": size,
                        "radius": radius,
                        "count": n,
                        "density": n * math.pi * radius**2 / region.area,
                        "ratio_to_kershner": n * math.pi * radius**2 / region.area / KERSHNER,
                        "complete": bool(cover.complete),
                        "coverage_radius_rc": float(cover.certificate.coverage_radius) / radius,
                        "time_s": elapsed,
                    }
                )
            say(f"  limits: kershner {label} {name}")
    return rows


def patrol_rows(profile: str, radius: float = 1.0) -> list[dict[str, Any]]:
    """Complete-patrol length against (N - 1) sqrt(3) R_c, and the paper walk's visited fraction."""
    from coverage_opt.cover.modes import cover_region
    from coverage_opt.patrol.path import plan_patrol

    rows = []
    for name in REGIONS:
        for size in PATROL_SIZES[profile]:
            region = unit_region(name, size * radius**2)
            cover = cover_region(region, radius, "paper")
            start = time.perf_counter()
            path = plan_patrol(cover, mode="complete")
            elapsed = time.perf_counter() - start
            m = path.metrics()
            paper = plan_patrol(cover, mode="paper")
            rows.append(
                {
                    "region": name,
                    "area_rc2": size,
                    "count": cover.count,
                    "length": m["length"],
                    "lower_bound": m["lower_bound"],
                    "ratio": m["length_ratio"],
                    "jumps": m["jumps"],
                    "jump_length": m["jump_length"],
                    "visited_fraction": m["visited_fraction"],
                    "paper_visited_fraction": paper.visited_fraction,
                    "time_s": elapsed,
                }
            )
    return rows


def _choose_alpha(plan: Any, vehicle: Any) -> tuple[float, str]:
    """Steering-limited obstacle-free alpha (interval solver) if available, else alpha*."""
    try:
        from coverage_opt.bench.solvers import get_solver
        from coverage_opt.trajectory import build_problem

        problem = build_problem(
            plan.z_start, plan.z_goal, plan.t_start, plan.t_arrival, vehicle, ()
        )
        result = get_solver("interval").solve(problem)
    except Exception as exc:  # noqa: BLE001 - the solver stage may be absent: fall back, say so
        return float(plan.optimal_alpha()), f"alpha* ({type(exc).__name__})"
    if result.alpha is None:
        return float(plan.optimal_alpha()), f"alpha* (interval: {result.status})"
    return float(result.alpha), "interval"


def dubins_legs(profile: str, radius: float = 2.0, samples: int = 1001) -> dict[str, Any]:
    """Every forward leg of a complete patrol of the octagon: executed length vs Dubins."""
    from coverage_opt.cover.modes import cover_region
    from coverage_opt.motion.integrate import integrate_inputs
    from coverage_opt.motion.leg import plan_leg
    from coverage_opt.motion.vehicle import Vehicle
    from coverage_opt.patrol.path import plan_patrol
    from coverage_opt.types import Pose

    vehicle = Vehicle()
    r_min = vehicle.min_turning_radius
    area = {"quick": 400.0, "full": 1600.0}[profile] * radius**2
    region = unit_region("octagon", area)
    cover = cover_region(region, radius, "paper")
    # Headings refined for rear-axle leg frames, as the simulation plans them.
    path = plan_patrol(cover, mode="complete", wheelbase=vehicle.wheelbase)
    poses = np.asarray(path.poses, dtype=float)
    gears = np.asarray(path.gears)
    legs, failures, reverse = [], [], 0
    for i in range(len(poses) - 1):
        if gears[i] < 0:
            reverse += 1
            continue
        a, b = Pose(*poses[i]), Pose(*poses[i + 1])
        try:
            plan = plan_leg(a, b, vehicle)
        except Exception as exc:  # noqa: BLE001 - recorded: a leg the planner cannot join
            failures.append({"leg": i, "error": f"{type(exc).__name__}: {exc}"})
            continue
        alpha, how = _choose_alpha(plan, vehicle)
        t = np.linspace(plan.t_start, plan.t_arrival, samples)
        q0 = plan.states(t[:1], alpha)[0]
        executed = integrate_inputs(vehicle, q0, t, plan.input_function(alpha))
        rat: dict[str, Any] = dict(leg_ratios(executed, vehicle.wheelbase, r_min))
        rat.update(
            {
                "leg": i,
                "chord": float(np.hypot(*(poses[i + 1, :2] - poses[i, :2]))),
                "turn": float(abs(math.remainder(poses[i + 1, 2] - poses[i, 2], 2 * math.pi))),
                "max_steer_ratio": float(np.max(np.abs(executed[:, 3])) / vehicle.max_steer),
                "end_error": float(np.hypot(*(executed[-1, :2] - poses[i + 1, :2]))),
                "alpha_from": how,
            }
        )
        legs.append(rat)
    dub = [leg["ratio_dubins"] for leg in legs]
    rs = [leg["ratio_reeds_shepp"] for leg in legs]
    # Drivable legs: the executed steering angle stays within phi_max (1e-3 relative slack:
    # the solvers impose the limit at samples, the integration checks it everywhere).
    steer_ok = [leg for leg in legs if leg["max_steer_ratio"] <= 1.0 + STEER_SLACK]
    return {
        "region": "octagon",
        "area_rc2": area / radius**2,
        "radius": radius,
        "vehicle": {
            "wheelbase": vehicle.wheelbase,
            "max_steer": vehicle.max_steer,
            "min_turning_radius": r_min,
        },
        "waypoints": int(len(poses)),
        "forward_legs": len(legs),
        "reverse_legs_skipped": reverse,
        "planning_failures": failures,
        "alpha_from": sorted({leg["alpha_from"] for leg in legs}),
        "summary": {
            "dubins": summarize([leg["ratio_dubins"] for leg in steer_ok]),
            "reeds_shepp": summarize([leg["ratio_reeds_shepp"] for leg in steer_ok]),
            "dubins_all_legs": summarize(dub),
            "reeds_shepp_all_legs": summarize(rs),
            "max_steer_ratio": summarize([leg["max_steer_ratio"] for leg in legs]),
        },
        "solver_infeasible_legs": int(
            sum(1 for leg in legs if leg["alpha_from"].startswith("alpha* (interval"))
        ),
        "legs_over_steer_limit": len(legs) - len(steer_ok),
        "legs_below_dubins": int(sum(1 for x in dub if x < 1.0 - 1e-9)),
        "steer_slack": STEER_SLACK,
        "legs": legs,
    }


def run(profile: str, progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run the limits suite (Kershner table, patrol ratios, Dubins/Reeds--Shepp of legs)."""
    from coverage_opt.bench.dubins import ompl_available

    say = progress or (lambda _m: None)
    ratios: dict[str, float] = {}
    skipped: dict[str, str] = {}
    kershner = kershner_rows(profile, say=say)
    for row in kershner:
        ratios[f"limits.kershner.{row['mode']}.{row['region']}.a{row['area_rc2']:g}"] = row[
            "ratio_to_kershner"
        ]
    say("  limits: patrol")
    patrol = patrol_rows(profile)
    for row in patrol:
        ratios[f"limits.patrol.{row['region']}.a{row['area_rc2']:g}"] = row["ratio"]
    results: dict[str, Any] = {"kershner_limit": KERSHNER, "kershner": kershner, "patrol": patrol}
    if ompl_available():
        runs = []
        for rc in DUBINS_RADII:
            say(f"  limits: legs vs Dubins (R_c = {rc:g} m)")
            legs = dubins_legs(profile, radius=rc)
            runs.append(legs)
            for kind in ("dubins", "reeds_shepp"):
                s = legs["summary"][kind]
                for q in ("median", "p95"):
                    if q in s:
                        ratios[f"limits.{kind}.rc{rc:g}.{q}"] = s[q]
        results["dubins"] = runs[0]
        results["dubins_runs"] = runs
    else:
        skipped["limits.dubins"] = "ompl not installed (pip install 'coverage-opt[bench]')"
        skipped["limits.reeds_shepp"] = skipped["limits.dubins"]
    return {"results": results, "ratios": ratios, "targets": [], "skipped": skipped}
