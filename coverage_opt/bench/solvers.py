"""Solver suite (issue 8, item 2): per-re-plan time of interval, warm ipopt and DPP socp.

The same problems go to the three solvers in one run, so their time *ratios* are comparable even
on a noisy machine. A problem set for ``(K obstacles, S samples)`` is ``LEGS`` seeded legs, each
re-planned at ``REPLANS`` instants ``t_k = k Ts``: the leg runs 10 m along the leg frame's x axis
in ``T = 10 s`` (curved ends: start heading drawn in [-0.4, 0.4] rad, goal heading 0), the
re-plan states lie on the obstacle-free optimal plan (so every solver sees *identical* problems,
whatever it chose before), and ``K`` circular obstacles (radius 0.2--0.6 m) start around the leg
(x in [1, 14] m, y in [-3, 3] m) with speeds up to 1 m/s, measured at each ``t_k`` at their
constant-velocity position. ``build_problem`` makes one :class:`TrajectoryProblem` per re-plan.

Per re-plan, each solver is timed as it is used in the re-planning loop:

* ``interval``: stateless, closed form, with its default pass (``results["interval_kernel"]``:
  the compiled one with the ``fast`` extra, which ``bench`` installs, else numpy);
* ``ipopt``: one solver instance per problem shape, reused across the whole run (the NLP is built
  once, in a warm-up pass that is not timed), warm-started from its own previous ``a6`` on the
  same leg (``warm_a6``, as the re-planning loop passes it);
* ``socp``: one instance reused, so cvxpy's DPP re-solve skips canonicalisation after the first
  solve of a shape (warm-up pass not timed either); it gets ``warm_a6`` too (its restriction is
  linearised there first).

The recorded per-re-plan time is ``build_problem`` (shared, timed once per problem) plus the
solver's wall time around ``solve`` (``time.perf_counter``; the solvers' own ``solve_time_s`` is
recorded too). Ratios are of medians over the cell's re-plans: ``ipopt / interval`` and
``socp / interval`` (both for solve only and for build + solve); each cell also records the
median of the per-re-plan ratios (``per_replan_ratio_median``) and each solver's cold first call
on the cell's shape (``cold_first_call_s``: building ipopt's NLP, canonicalising socp's DPP
problem), which the per-re-plan times exclude. The issue's targets are
``interval >= 100x faster than warm ipopt`` and ``>= 30x faster than warm socp`` at 5 obstacles
x 200 samples.

The suite also measures the **whole-patrol planning time against its simulated duration** when
:mod:`coverage_opt.sim.simulation` is present (see :func:`patrol_planning`).

Issue 13 adds two comparisons on the reference cell's problems, each within one run
(:func:`measure_factors`): **p = 3 against p = 1** for ``ipopt`` and ``socp`` (the same re-plan
states and obstacles, families with 3 free coefficients; warm start: the previous answer as a
member of the new family, as ``warm_a6`` for ``p = 1``), target ``p3 / p1 <= 3`` per re-plan;
and the **closed form with the steering-rate rows against without** (the default vehicle's
1.5 rad/s limit against ``max_steer_rate = None``, the problem of the code before the limit),
target ``<= 1`` ("no slower than today"; the rate costs one vectorised check per re-plan when
the answer meets it, exact root sets only where it does not).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from coverage_opt.bench.targets import target
from coverage_opt.bench.timing import summarize

__all__ = ["REQUIRES", "GRIDS", "run", "problem_set", "measure_cell", "get_solver"]

REQUIRES: tuple[str, ...] = ("coverage_opt.trajectory", "coverage_opt.trajectory.solvers")

SOLVERS: tuple[str, ...] = ("interval", "ipopt", "socp")

GRIDS: dict[str, dict[str, tuple[int, ...]]] = {
    # quick (the --check profile): cells large enough that solver time, not call overhead and
    # scheduling noise, sets the ratio
    "quick": {"obstacles": (1, 5), "samples": (200, 400)},
    "full": {"obstacles": (1, 2, 5, 8, 16), "samples": (50, 100, 200, 400, 800)},
}
LEGS: dict[str, int] = {"quick": 4, "full": 8}
BUDGET_S: dict[str, float] = {"quick": 8.0, "full": 12.0}
"""Per-solver time budget of one cell [s]: a slow solver is measured on fewer legs."""
REPLANS = 5
TS = 1.0  # re-plan period [s]
LEG_LENGTH = 10.0  # [m]
LEG_TIME = 10.0  # [s]
REFERENCE_CELL = (5, 200)  # the benchmark cell: 5 obstacles x 200 samples
PATROL_TS = 0.5  # re-planning period of the packaged patrol scenario [s]


def get_solver(name: str) -> Any:
    """A solver instance from the registry of :mod:`coverage_opt.trajectory.solvers`."""
    from coverage_opt.trajectory import solvers as reg

    if hasattr(reg, "get_solver"):
        return reg.get_solver(name)
    return reg.REGISTRY[name]


def _new_solver(name: str) -> Any:
    """A fresh instance (so the per-shape caches of ipopt and socp belong to this run)."""
    solver = get_solver(name)
    try:
        return type(solver)()
    except TypeError:  # pragma: no cover - registry entries that need arguments are shared
        return solver


def problem_set(
    n_obstacles: int,
    n_samples: int,
    legs: int,
    seed: int,
    *,
    free_coefficients: int = 1,
    vehicle: Any = None,
) -> list[list[Any]]:
    """Re-plan sequences: ``legs`` lists of ``REPLANS`` :class:`TrajectoryProblem` each.

    Parameters
    ----------
    n_obstacles, n_samples : int
        Obstacles per problem; clearance samples per obstacle window.
    legs : int
    seed : int
        Seed of the :class:`numpy.random.Generator` drawing headings and obstacles.
    free_coefficients : int
        ``p`` of the problems' families (the states are those of the ``p = 1`` plan).
    vehicle : Vehicle, optional
        Default: ``Vehicle()`` (with its steering-rate limit).
    """
    from coverage_opt.motion.chained import PolynomialFamily
    from coverage_opt.motion.vehicle import Vehicle
    from coverage_opt.trajectory import MeasuredObstacle, build_problem

    vehicle = Vehicle() if vehicle is None else vehicle
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(legs):
        theta0 = float(rng.uniform(-0.4, 0.4))
        z_start = np.array([0.0, 0.0, math.tan(theta0), 0.0])
        z_goal = np.array([LEG_LENGTH, 0.0, 0.0, 0.0])
        family = PolynomialFamily.from_boundary(z_start, z_goal)
        alpha = family.optimal_alpha("length") if hasattr(family, "optimal_alpha") else 0.0
        centers, vel, radii = _draw_obstacles(rng, n_obstacles, vehicle)
        seq = []
        for k in range(REPLANS):
            t = k * TS
            z1 = LEG_LENGTH * t / LEG_TIME
            z_now = np.asarray(family.chained_state(z1, alpha), dtype=float) if k else z_start
            obstacles = [
                MeasuredObstacle(tuple(centers[i] + vel[i] * t), tuple(vel[i]), float(radii[i]))
                for i in range(n_obstacles)
            ]
            seq.append(
                build_problem(
                    z_now,
                    z_goal,
                    t,
                    LEG_TIME,
                    vehicle,
                    obstacles,
                    n_samples=n_samples,
                    free_coefficients=free_coefficients,
                )
            )
        out.append(seq)
    return out


def _draw_obstacles(
    rng: np.random.Generator, n: int, vehicle: Any
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``n`` obstacles around the leg that neither cover the start nor the goal.

    Centres uniform in x [-2, 16] m, y [-6, 6] m; speed uniform in [0, 1] m/s, uniform
    direction; radius uniform in [0.2, 0.6] m. A draw is rejected (and redrawn) when its
    inflated disk (margin ``r_i + r0 + l/2``, plus 0.5 m) would hold the start at t = 0 or the
    goal at the arrival time, the two cases no a6 can avoid (method notes §4): infeasible
    problems then come from the steering limit and from combinations of obstacles.
    """
    centers = np.empty((n, 2))
    vel = np.empty((n, 2))
    radii = np.empty(n)
    goal = np.array([LEG_LENGTH, 0.0])
    for i in range(n):
        for _ in range(1000):
            c = np.array([rng.uniform(-2.0, 16.0), rng.uniform(-6.0, 6.0)])
            speed, heading = rng.uniform(0.0, 1.0), rng.uniform(-math.pi, math.pi)
            v = speed * np.array([math.cos(heading), math.sin(heading)])
            r = rng.uniform(0.2, 0.6)
            margin = vehicle.clearance_margin(r) + 0.5
            if np.hypot(*c) > margin and np.hypot(*(c + v * LEG_TIME - goal)) > margin:
                break
        centers[i], vel[i], radii[i] = c, v, r
    return centers, vel, radii


def _solve(solver: Any, problem: Any, warm: Any) -> tuple[Any, float]:
    # As the re-planning loop does: every solver gets the previous a6 of the leg (ipopt starts
    # there, socp linearises its restriction there, interval ignores it); for p > 1 the
    # previous answer as a member of this problem's family (warm_alpha).
    if warm is None:
        options = None
    elif isinstance(warm, float):
        options = {"warm_a6": warm}
    else:
        options = {"warm_alpha": warm}
    start = time.perf_counter()
    result = solver.solve(problem, options=options)
    return result, time.perf_counter() - start


def measure_cell(
    n_obstacles: int,
    n_samples: int,
    legs: int,
    seed: int,
    solvers: dict[str, Any],
    budget_s: float = 30.0,
) -> dict[str, Any]:
    """Time the solvers on one cell's problems (see the module docstring).

    Returns
    -------
    dict
        ``obstacles``, ``samples``, ``replans``, ``build_s`` (summary of ``build_problem``
        times), per solver ``wall_s`` / ``replan_s`` summaries, status counts, objective gap to
        ``interval`` where both succeed, and the ratios.
    """
    from coverage_opt.trajectory import build_problem  # noqa: F401 - imported for timing below

    t0 = time.perf_counter()
    sets = problem_set(n_obstacles, n_samples, legs, seed)
    build_total = time.perf_counter() - t0
    build_each = [p.build_time_s for seq in sets for p in seq]
    # Warm-up pass: builds ipopt's NLP and socp's DPP problem for this shape; timed apart as the
    # cold first call, not part of the per-re-plan times. interval is stateless: its first
    # timed call is its cold call.
    cold: dict[str, float] = {}
    for name, solver in solvers.items():
        if name != "interval":
            cold[name] = _solve(solver, sets[0][0], None)[1]
    per: dict[str, dict[str, Any]] = {}
    timed: dict[str, list[tuple[Any, float]]] = {name: [] for name in solvers}
    # A slow solver stops after ``budget_s`` (whole legs only, at least one leg); all solvers
    # are then compared on the legs every one of them completed.
    done = len(sets)
    for name, solver in solvers.items():
        spent = 0.0
        for j, seq in enumerate(sets[:done]):
            warm: Any = None
            prev: Any = None  # (family, member) of the previous answer (p > 1)
            for problem in seq:
                if problem.free_coefficients > 1 and prev is not None:
                    warm = _project(prev, problem)
                res, wall = _solve(solver, problem, warm)
                spent += wall
                timed[name].append((res, wall))
                if res.a6 is not None and problem.free_coefficients == 1:
                    warm = res.a6
                elif res.alpha is not None:
                    prev = (problem.family, res.member)
            if spent > budget_s and j + 1 < done:
                done = j + 1
                break
    n_done = done * REPLANS
    build_each = build_each[:n_done]
    results: dict[str, list[Any]] = {}
    replans: dict[str, list[float]] = {}
    for name in solvers:
        results[name] = [r for r, _ in timed[name][:n_done]]
        walls = [w for _, w in timed[name][:n_done]]
        own = [float(r.solve_time_s) for r in results[name]]
        statuses: dict[str, int] = {}
        for res in results[name]:
            key = getattr(res.status, "value", str(res.status))
            statuses[str(key)] = statuses.get(str(key), 0) + 1
        replan = [w + b for w, b in zip(walls, build_each, strict=True)]
        per[name] = {
            "wall_s": summarize(walls),
            "solver_reported_s": summarize(own),
            "replan_s": summarize(replan),
            "cold_first_call_s": cold.get(name, walls[0] if walls else None),
            "statuses": statuses,
        }
        replans[name] = replan
    gaps: dict[str, dict[str, Any]] = {}
    ref = results.get("interval", [])
    for name in solvers:
        if name == "interval" or not ref:
            continue
        rel = []
        for a, b in zip(ref, results[name], strict=True):
            if a.objective is not None and b.objective is not None and _ok(a) and _ok(b):
                rel.append((b.objective - a.objective) / max(abs(a.objective), 1e-12))
        gaps[name] = summarize(rel)
    # The median over re-plans of each re-plan's own ratio (less sensitive than the ratio of
    # medians to a few slow re-plans of one solver).
    per_replan_ratio: dict[str, float] = {}
    if replans.get("interval"):
        base = np.asarray(replans["interval"])
        for name in solvers:
            if name != "interval":
                per_replan_ratio[name] = float(np.median(np.asarray(replans[name]) / base))
    ratios: dict[str, float] = {}
    if "interval" in per:
        base_wall = per["interval"]["wall_s"]["median"]
        base_replan = per["interval"]["replan_s"]["median"]
        for name in solvers:
            if name == "interval":
                continue
            ratios[f"{name}_over_interval.solve"] = per[name]["wall_s"]["median"] / base_wall
            ratios[f"{name}_over_interval.replan"] = per[name]["replan_s"]["median"] / base_replan
    return {
        "obstacles": n_obstacles,
        "samples": n_samples,
        "replans": len(build_each),
        "legs_measured": done,
        "budget_s": budget_s,
        "build_s": summarize(build_each),
        "problem_set_s": build_total,
        "solvers": per,
        "objective_gap_to_interval": gaps,
        "ratios": ratios,
        "per_replan_ratio_median": per_replan_ratio,
    }


def _project(prev: tuple[Any, Any], problem: Any) -> list[float]:
    """The previous answer's path as a member of ``problem``'s family (least deviation)."""
    from coverage_opt.trajectory.problem import ReferencePath

    ref = ReferencePath.from_member(*prev).in_family(problem.family)
    return [float(v) for v in problem.family.optimal_coefficients(problem.index, ref)]


def measure_factors(
    legs: int, seed: int, budget_s: float, available: dict[str, Any]
) -> dict[str, Any]:
    """p = 3 against p = 1 (ipopt, socp) and interval with against without the rate rows, on
    the reference cell (see the module docstring); ratios of median per-re-plan times."""
    from coverage_opt.motion.vehicle import Vehicle

    k, s = REFERENCE_CELL
    out: dict[str, Any] = {"cell": REFERENCE_CELL}
    ratios: dict[str, float] = {}
    multi = {n: available[n] for n in ("ipopt", "socp") if n in available}
    if multi:
        one = measure_cell(k, s, legs, seed, {n: _fresh(v) for n, v in multi.items()}, budget_s)
        three = _measure_p(k, s, legs, seed, multi, budget_s, 3)
        out["p1"], out["p3"] = one, three
        for name in multi:
            r1 = one["solvers"][name]["replan_s"]["median"]
            r3 = three["solvers"][name]["replan_s"]["median"]
            ratios[f"solvers.p3_over_p1.{name}.replan"] = r3 / r1
    if "interval" in available:
        free = Vehicle(max_steer_rate=None)
        rate = _measure_vehicle(k, s, legs, seed, available["interval"], None, budget_s)
        norate = _measure_vehicle(k, s, legs, seed, available["interval"], free, budget_s)
        out["interval_rate"], out["interval_no_rate"] = rate, norate
        ratios["solvers.interval_rate_over_no_rate.replan"] = (
            rate["replan_s"]["median"] / norate["replan_s"]["median"]
        )
    out["ratios"] = ratios
    return out


def _fresh(solver: Any) -> Any:
    try:
        return type(solver)()
    except TypeError:  # pragma: no cover - registry entries that need arguments are shared
        return solver


def _measure_p(k, s, legs, seed, solvers, budget_s, p):
    """:func:`measure_cell` with families of ``p`` free coefficients (fresh solvers)."""
    sets = problem_set(k, s, legs, seed, free_coefficients=p)
    per: dict[str, Any] = {}
    for name, solver in solvers.items():
        fresh = _fresh(solver)
        _solve(fresh, sets[0][0], None)  # cold call: builds the p = 3 NLP / DPP problems
        walls, builds, statuses = [], [], {}
        spent = 0.0
        for seq in sets:
            prev = None
            for problem in seq:
                warm = _project(prev, problem) if prev is not None else None
                res, wall = _solve(fresh, problem, warm)
                walls.append(wall)
                builds.append(problem.build_time_s)
                key = str(getattr(res.status, "value", res.status))
                statuses[key] = statuses.get(key, 0) + 1
                if res.alpha is not None:
                    prev = (problem.family, res.member)
                spent += wall
            if spent > budget_s:
                break
        per[name] = {
            "wall_s": summarize(walls),
            "replan_s": summarize([w + b for w, b in zip(walls, builds, strict=True)]),
            "statuses": statuses,
        }
    return {"obstacles": k, "samples": s, "free_coefficients": p, "solvers": per}


def _measure_vehicle(k, s, legs, seed, solver, vehicle, budget_s):
    """Per-re-plan time of the stateless ``solver`` on the cell built with ``vehicle``."""
    sets = problem_set(k, s, legs, seed, vehicle=vehicle)
    walls, builds = [], []
    for seq in sets:
        for problem in seq:
            _, wall = _solve(solver, problem, None)
            walls.append(wall)
            builds.append(problem.build_time_s)
    return {
        "wall_s": summarize(walls),
        "build_s": summarize(builds),
        "replan_s": summarize([w + b for w, b in zip(walls, builds, strict=True)]),
    }


def _interval_kernel() -> str | None:
    """The pass the ``interval`` solver uses by default here (``numba`` with the ``fast``
    extra, else ``numpy``); ``None`` without the solver stage."""
    try:
        from coverage_opt.trajectory.solvers.interval import numba_available
    except ImportError:  # pragma: no cover - the solver stage is optional for the bench
        return None
    return "numba" if numba_available() else "numpy"


def _ok(result: Any) -> bool:
    ok = getattr(result, "ok", None)
    if ok is not None:
        return bool(ok)
    return str(getattr(result.status, "value", result.status)).lower() in ("optimal", "feasible")


PATROL_SCENARIO = "patrol_small.toml"
"""The dynamic patrol run (the quick report's scenario), packaged in ``coverage_opt/data``."""


def _scenario_path() -> Any:
    from importlib import resources

    ref = resources.files("coverage_opt").joinpath("data", PATROL_SCENARIO)
    return ref if ref.is_file() else None


def patrol_planning(solvers: Sequence[str], seed: int = 0) -> dict[str, Any] | None:
    """Total planning time of a whole simulated patrol against its simulated duration.

    Runs :func:`coverage_opt.sim.simulation.simulate` on :data:`PATROL_SCENARIO` once per solver
    (same seed, so the same movers). ``None`` when the simulation stage or the scenario is
    missing.

    Returns
    -------
    dict or None
        Per solver: ``planning_time_s`` (sum of build + solve over all re-plans),
        ``duration_s`` (simulated), ``real_time_factor`` (their ratio: below 1 the planner keeps
        up with the robot), re-plan count and time quantiles, fallbacks, collisions, final
        coverage, wall time; and the executed legs for the Dubins comparison (``legs``).
    """
    try:
        from coverage_opt.scenario.spec import load_scenario
        from coverage_opt.sim.simulation import patrol_config, simulate
    except ImportError:
        return None
    path = _scenario_path()
    if path is None:
        return None
    config = patrol_config(load_scenario(str(path)))
    out: dict[str, Any] = {"scenario": PATROL_SCENARIO, "seed": seed, "runs": {}}
    keys = (
        "planning_time_s",
        "duration_s",
        "real_time_factor",
        "replans",
        "replan_time_median_s",
        "replan_time_p95_s",
        "replan_time_max_s",
        "max_replan_over_ts",
        "fallbacks",
        "collisions",
        "final_coverage",
        "coverage_complete",
        "skipped",
        "legs",
        "wall_s",
    )
    for name in solvers:
        run = simulate(config, solver=name, seed=seed)
        rec = {k: run.metrics.get(k) for k in keys}
        rec["legs_executed"] = _executed_legs(run)
        out["runs"][name] = rec
    return out


def _executed_legs(run: Any) -> list[dict[str, Any]]:
    """Rear-axle length of each executed forward leg against Dubins / Reeds--Shepp."""
    from coverage_opt.bench.dubins import leg_ratios, ompl_available

    if not ompl_available():
        return []
    vehicle = run.config.vehicle
    states = np.asarray(run.result.states)
    legs = []
    for leg in run.result.legs:
        first, last = leg.sample_range
        if leg.reverse or last - first < 3 or not leg.reached:
            continue
        rat = leg_ratios(states[first:last], vehicle.wheelbase, vehicle.min_turning_radius)
        rat["max_steer_ratio"] = float(np.max(np.abs(states[first:last, 3])) / vehicle.max_steer)
        rat["fallbacks"] = int(leg.fallbacks)
        legs.append(rat)
    return legs


def add_patrol(
    results: dict[str, Any], ratios: dict[str, float], skipped: dict[str, str], names: list[str]
) -> None:
    """Run :func:`patrol_planning` for ``names`` and record it in a suite's outputs (in place)."""
    try:
        patrol = patrol_planning(names)
    except Exception as exc:  # noqa: BLE001 - the closed loop is optional here: record why it failed
        patrol = None
        skipped["solvers.realtime_factor"] = f"simulate failed: {type(exc).__name__}: {exc}"
    if patrol is not None:
        results["patrol"] = patrol
        for name, rec in patrol["runs"].items():
            if rec.get("real_time_factor") is not None:
                ratios[f"solvers.realtime_factor.{name}"] = rec["real_time_factor"]
            legs = rec.get("legs_executed") or []
            if legs:
                rec["dubins_summary"] = {
                    "dubins": summarize([g["ratio_dubins"] for g in legs]),
                    "reeds_shepp": summarize([g["ratio_reeds_shepp"] for g in legs]),
                    "max_steer_ratio": summarize([g["max_steer_ratio"] for g in legs]),
                }
    elif "solvers.realtime_factor" not in skipped:
        skipped["solvers.realtime_factor"] = (
            "coverage_opt.sim.simulation or its scenario not available"
        )


def run(
    profile: str,
    progress: Callable[[str], None] | None = None,
    seed: int = 20240,
) -> dict[str, Any]:
    """Run the solver suite on the ``profile`` grid (see :data:`GRIDS`)."""
    say = progress or (lambda _m: None)
    available = {}
    skipped = {}
    for name in SOLVERS:
        try:
            solver = _new_solver(name)
        except Exception as exc:  # noqa: BLE001 - an unregistered solver is reported, not fatal
            skipped[f"solvers.speedup.{name}"] = f"{name} not available: {exc}"
            continue
        if hasattr(solver, "is_available") and not solver.is_available():
            skipped[f"solvers.speedup.{name}"] = f"{name} backend not installed"
            continue
        available[name] = solver
    grid = GRIDS[profile]
    cells = []
    ratios: dict[str, float] = {}
    for k in grid["obstacles"]:
        for s in grid["samples"]:
            say(f"  solvers: {k} obstacles x {s} samples")
            cell = measure_cell(
                k, s, LEGS[profile], seed + 1000 * k + s, available, BUDGET_S[profile]
            )
            cells.append(cell)
            for key, value in cell["ratios"].items():
                ratios[f"solvers.speedup.{key}.k{k}_s{s}"] = value
    # Speed-ups are stored as "how many times slower than interval" (higher = interval wins).
    targets = []
    ref = next((c for c in cells if (c["obstacles"], c["samples"]) == REFERENCE_CELL), None)
    if ref is not None:
        for name, label, goal in (("ipopt", "warm ipopt", 100.0), ("socp", "DPP socp", 30.0)):
            key = f"{name}_over_interval.replan"
            if key in ref["ratios"]:
                title = f"interval speed-up over {label} (5 x 200, per re-plan)"
                targets.append(target(title, ref["ratios"][key], ">=", goal))
    say("  solvers: p = 3 against p = 1, interval with against without the rate rows")
    factors = measure_factors(LEGS[profile], seed + 7, BUDGET_S[profile], available)
    ratios.update(factors["ratios"])
    for name in ("ipopt", "socp"):
        key = f"solvers.p3_over_p1.{name}.replan"
        if key in factors["ratios"]:
            targets.append(
                target(f"{name} re-plan with p = 3 over p = 1 (5 x 200)", ratios[key], "<=", 3.0)
            )
    key = "solvers.interval_rate_over_no_rate.replan"
    if key in factors["ratios"]:
        targets.append(
            target("interval re-plan with the rate rows over without (5 x 200)", ratios[key],
                   "<=", 1.0)
        )
    if ref is not None:
        # Without the closed-loop run: one re-plan per sampling period Ts, so the planning
        # time over simulated time is about (time per re-plan) / Ts.
        estimate = {
            name: ref["solvers"][name]["replan_s"]["median"] / PATROL_TS for name in ref["solvers"]
        }
    else:
        estimate = {}
    results: dict[str, Any] = {
        "realtime_factor_estimate": {"ts_s": PATROL_TS, "cell": REFERENCE_CELL, **estimate},
        "solvers": sorted(available),
        "interval_kernel": _interval_kernel(),
        "legs": LEGS[profile],
        "replans_per_leg": REPLANS,
        "seed": seed,
        "cells": cells,
        "factors": factors,
    }
    say("  solvers: whole patrol (simulate)")
    add_patrol(results, ratios, skipped, sorted(available))
    return {"results": results, "ratios": ratios, "targets": targets, "skipped": skipped}
