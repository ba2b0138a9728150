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

Each cell is timed twice, on the same problems. **Back to back** (the primary numbers and the
targets): each solver runs all of the cell's re-plans, one solver after another, caches warm;
``interval`` and ``build_problem`` repeat :data:`HOT_REPEATS` passes (median per re-plan), since
their whole block takes a few milliseconds and a single preemption would set the ratio.
**Interleaved** (``interleaved`` per solver, ratios ``*_interleaved``): at every re-plan the
problem is built once and each solver solves it in turn (order rotated by one solver per
re-plan), so a change of load hits every solver alike; every call then starts with caches
another method has filled, as in a loop with other work between re-plans, which costs the
sub-millisecond closed form proportionally far more than a 20 ms IPOPT solve (measured 2-3x on
its build + solve; see docs/benchmarks.md). The recorded per-re-plan time is ``build_problem``
(shared, timed once per problem) plus the solver's wall time around ``solve``
(``time.perf_counter``; the solvers' own ``solve_time_s`` is recorded too). Ratios are of
medians over the cell's re-plans: ``ipopt / interval`` and ``socp / interval`` (both for solve
only and for build + solve); each cell also records the median of the per-re-plan ratios
(``per_replan_ratio_median``) and each solver's cold first call on the cell's shape
(``cold_first_call_s``: building ipopt's NLP, canonicalising socp's DPP problem), which the
per-re-plan times exclude. The issue's targets are ``interval >= 100x faster than warm ipopt``
and ``>= 30x faster than warm socp`` at 5 obstacles x 200 samples.

The suite also measures the **whole-patrol planning time against its simulated duration** when
:mod:`coverage_opt.sim.simulation` is present (see :func:`patrol_planning`).

Issue 13 adds two comparisons on the reference cell's problems, each within one run
(:func:`measure_factors`, all arms interleaved as above): **p = 3 against p = 1** for ``ipopt`` and
``socp`` (the same re-plan states and obstacles, families with 3 free coefficients; warm start: the
previous answer as a member of the new family, as ``warm_a6`` for ``p = 1``), target ``p3 / p1 <=
3`` per re-plan; and the **closed form with the steering-rate rows against without** (the default
vehicle's 1.5 rad/s limit against ``max_steer_rate = None``, the problem of the code before the
limit), target ``<= 1`` ("no slower than today"; the rate costs one vectorised check per re-plan
when the answer meets it, exact root sets only where it does not).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from coverage_opt.bench.targets import target
from coverage_opt.bench.timing import summarize

__all__ = [
    "REQUIRES",
    "GRIDS",
    "run",
    "problem_specs",
    "problem_set",
    "build",
    "measure_cell",
    "get_solver",
]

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


def problem_specs(
    n_obstacles: int,
    n_samples: int,
    legs: int,
    seed: int,
    *,
    free_coefficients: int = 1,
    vehicle: Any = None,
) -> list[list[dict[str, Any]]]:
    """The arguments of ``build_problem`` for every re-plan: ``legs`` lists of ``REPLANS`` dicts.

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

    Notes
    -----
    The draws do not depend on ``free_coefficients`` or ``vehicle``: the same ``seed`` gives the
    same states and obstacles, so problem sets that differ only in ``p`` or in the vehicle's
    limits can be compared re-plan by re-plan.
    """
    from coverage_opt.motion.chained import PolynomialFamily
    from coverage_opt.motion.vehicle import Vehicle
    from coverage_opt.trajectory import MeasuredObstacle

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
                {
                    "z_now": z_now,
                    "z_goal": z_goal,
                    "t_now": t,
                    "vehicle": vehicle,
                    "obstacles": obstacles,
                    "n_samples": n_samples,
                    "free_coefficients": free_coefficients,
                }
            )
        out.append(seq)
    return out


def build(spec: dict[str, Any]) -> Any:
    """``build_problem`` on one entry of :func:`problem_specs`."""
    from coverage_opt.trajectory import build_problem

    return build_problem(
        spec["z_now"],
        spec["z_goal"],
        spec["t_now"],
        LEG_TIME,
        spec["vehicle"],
        spec["obstacles"],
        n_samples=spec["n_samples"],
        free_coefficients=spec["free_coefficients"],
    )


def problem_set(
    n_obstacles: int,
    n_samples: int,
    legs: int,
    seed: int,
    *,
    free_coefficients: int = 1,
    vehicle: Any = None,
) -> list[list[Any]]:
    """Re-plan sequences: ``legs`` lists of ``REPLANS`` :class:`TrajectoryProblem` each (the
    problems of :func:`problem_specs`, same arguments)."""
    specs = problem_specs(
        n_obstacles, n_samples, legs, seed, free_coefficients=free_coefficients, vehicle=vehicle
    )
    return [[build(spec) for spec in seq] for seq in specs]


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


class _WarmChain:
    """The warm start a solver carries along one leg, as the re-planning loop passes it: its
    previous ``a6`` for ``p = 1``, its previous answer as a member of the new family for
    ``p > 1``."""

    __slots__ = ("warm", "prev")

    def __init__(self) -> None:
        self.warm: Any = None
        self.prev: Any = None  # (family, member) of the previous answer (p > 1)

    def solve(self, solver: Any, problem: Any) -> tuple[Any, float]:
        """:func:`_solve` from this chain's warm start; the chain moves on to its answer."""
        if problem.free_coefficients > 1 and self.prev is not None:
            self.warm = _project(self.prev, problem)
        res, wall = _solve(solver, problem, self.warm)
        if res.a6 is not None and problem.free_coefficients == 1:
            self.warm = res.a6
        elif res.alpha is not None:
            self.prev = (problem.family, res.member)
        return res, wall


def _interleaved(
    arms: dict[str, tuple[Any, str]],
    specs: dict[str, list[list[dict[str, Any]]]],
    budget_s: float,
) -> dict[str, Any]:
    """Time every arm on its problems, re-plan by re-plan in turn.

    Parameters
    ----------
    arms : dict
        ``label -> (solver, set)``: the solver and the key of its problem set in ``specs``.
    specs : dict
        ``set -> problem_specs(...)``; all sets have the same legs and re-plans.
    budget_s : float
        After a leg, the run stops when one arm has spent more than this [s] (whole legs only,
        at least one): every arm is measured on the same legs.

    Notes
    -----
    At every re-plan each set's problem is built (its ``build_time_s`` is the build time of
    that re-plan) and every arm solves it, in an order rotated by one arm per re-plan, so that
    a change of the machine's load between re-plans hits every arm alike: the ratios between
    arms are of times taken side by side, not of blocks measured minutes apart. Each arm keeps
    its own warm start along a leg (its previous ``a6`` for ``p = 1``, its previous answer as a
    member of the new family for ``p > 1``), as the re-planning loop does.
    """
    labels = list(arms)
    first = {key: build(seq[0][0]) for key, seq in specs.items()}
    # Warm-up: builds ipopt's NLP and socp's DPP problem of each shape, timed apart as the
    # cold first call (interval is stateless: its first timed call is its cold call).
    cold: dict[str, float] = {}
    for label, (solver, key) in arms.items():
        if getattr(solver, "name", "") != "interval":
            cold[label] = _solve(solver, first[key], None)[1]
    n_legs = min(len(seq) for seq in specs.values())
    results: dict[str, list[Any]] = {label: [] for label in labels}
    walls: dict[str, list[float]] = {label: [] for label in labels}
    builds: dict[str, list[float]] = {key: [] for key in specs}
    spent = dict.fromkeys(labels, 0.0)
    turn = 0
    legs_done = 0
    for j in range(n_legs):
        chains = {label: _WarmChain() for label in labels}
        for k in range(REPLANS):
            problems = {key: build(seq[j][k]) for key, seq in specs.items()}
            for key, problem in problems.items():
                builds[key].append(float(problem.build_time_s))
            for label in labels[turn % len(labels) :] + labels[: turn % len(labels)]:
                solver, key = arms[label]
                res, wall = chains[label].solve(solver, problems[key])
                spent[label] += wall
                results[label].append(res)
                walls[label].append(wall)
            turn += 1
        legs_done = j + 1
        if max(spent.values()) > budget_s:
            break
    return {
        "legs": legs_done,
        "results": results,
        "walls": walls,
        "builds": builds,
        "cold": cold,
    }


def _arm_summary(run: dict[str, Any], label: str, key: str) -> dict[str, Any]:
    """Time summaries and status counts of one arm of :func:`_interleaved`."""
    results, walls = run["results"][label], run["walls"][label]
    statuses: dict[str, int] = {}
    for res in results:
        name = str(getattr(res.status, "value", res.status))
        statuses[name] = statuses.get(name, 0) + 1
    replan = [w + b for w, b in zip(walls, run["builds"][key], strict=True)]
    return {
        "wall_s": summarize(walls),
        "solver_reported_s": summarize([float(r.solve_time_s) for r in results]),
        "build_s": summarize(run["builds"][key]),
        "replan_s": summarize(replan),
        "cold_first_call_s": run["cold"].get(label, walls[0] if walls else None),
        "statuses": statuses,
    }


HOT_REPEATS = 5
"""Passes over a cell's problems for the stateless ``interval`` solver and for
``build_problem`` in the back-to-back measurement (per re-plan, the median of the passes)."""


def _blocks(
    solvers: dict[str, Any], specs: list[list[dict[str, Any]]], budget_s: float
) -> dict[str, Any]:
    """Time each solver on all of a cell's re-plans back to back (one solver after another).

    The cache-warm, best-case time of each method. The stateless ``interval`` solver and
    ``build_problem`` run :data:`HOT_REPEATS` passes over the problems (their whole block of 20
    re-plans takes a few milliseconds, so one scheduler preemption would otherwise set the
    ratio); the warm-started solvers run once, as their warm start chains along each leg.
    A slow solver stops after ``budget_s`` (whole legs only, at least one): all solvers are
    then compared on the legs every one of them completed.
    """
    problems = [[build(spec) for spec in seq] for seq in specs]
    passes = [[p.build_time_s for seq in problems for p in seq]]
    for _ in range(HOT_REPEATS - 1):
        passes.append([build(spec).build_time_s for seq in specs for spec in seq])
    builds = [float(v) for v in np.median(np.asarray(passes), axis=0)]
    cold: dict[str, float] = {}
    for name, solver in solvers.items():
        if name != "interval":
            cold[name] = _solve(solver, problems[0][0], None)[1]
    results: dict[str, list[Any]] = {}
    walls: dict[str, list[float]] = {}
    done = len(problems)
    for name, solver in solvers.items():
        spent = 0.0
        # the warm-started solvers chain their warm start along each leg: one pass
        repeats = HOT_REPEATS if name == "interval" else 1
        timed: list[list[float]] = []
        for r in range(repeats):
            row: list[float] = []
            res_row: list[Any] = []
            for j, seq in enumerate(problems[:done]):
                chain = _WarmChain()
                for problem in seq:
                    res, wall = chain.solve(solver, problem)
                    spent += wall
                    row.append(wall)
                    res_row.append(res)
                if r == 0 and spent > budget_s and j + 1 < done:
                    done = j + 1
                    break
            timed.append(row)
            if r == 0:
                results[name] = res_row
        # every pass of one solver covers the same legs; the end cuts all to the common legs
        walls[name] = [float(v) for v in np.median(np.asarray(timed), axis=0)]
    n = done * REPLANS
    return {
        "legs": done,
        "results": {k: v[:n] for k, v in results.items()},
        "walls": {k: v[:n] for k, v in walls.items()},
        "builds": {"cell": builds[:n]},
        "cold": cold,
    }


def measure_cell(
    n_obstacles: int,
    n_samples: int,
    legs: int,
    seed: int,
    solvers: dict[str, Any],
    budget_s: float = 30.0,
) -> dict[str, Any]:
    """Time the solvers on one cell's problems, back to back and interleaved (module docstring).

    Returns
    -------
    dict
        ``obstacles``, ``samples``, ``replans``, ``build_s`` (summary of ``build_problem``
        times), per solver ``wall_s`` / ``replan_s`` summaries of the back-to-back measurement
        and ``interleaved`` (the same of the interleaved one), status counts, objective gap to
        ``interval`` where both succeed, and the ratios (``*.replan`` back to back,
        ``*.replan_interleaved`` interleaved).
    """
    t0 = time.perf_counter()
    specs = problem_specs(n_obstacles, n_samples, legs, seed)
    block = _blocks(solvers, specs, budget_s)
    arms = {name: (solver, "cell") for name, solver in solvers.items()}
    inter = _interleaved(arms, {"cell": specs[: block["legs"]]}, math.inf)
    elapsed = time.perf_counter() - t0
    per = {name: _arm_summary(block, name, "cell") for name in solvers}
    for name in solvers:
        per[name]["interleaved"] = _arm_summary(inter, name, "cell")
    results = block["results"]
    build_each = block["builds"]["cell"]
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
    ratios: dict[str, float] = {}
    if "interval" in per:
        base = np.asarray(block["walls"]["interval"]) + np.asarray(build_each)
        for name in solvers:
            if name == "interval":
                continue
            mine = np.asarray(block["walls"][name]) + np.asarray(build_each)
            per_replan_ratio[name] = float(np.median(mine / base))
            for suffix, rec, own in (
                ("", per[name], per["interval"]),
                ("_interleaved", per[name]["interleaved"], per["interval"]["interleaved"]),
            ):
                ratios[f"{name}_over_interval.solve{suffix}"] = (
                    rec["wall_s"]["median"] / own["wall_s"]["median"]
                )
                ratios[f"{name}_over_interval.replan{suffix}"] = (
                    rec["replan_s"]["median"] / own["replan_s"]["median"]
                )
    return {
        "obstacles": n_obstacles,
        "samples": n_samples,
        "replans": len(build_each),
        "legs_measured": block["legs"],
        "budget_s": budget_s,
        "hot_repeats": HOT_REPEATS,
        "build_s": summarize(build_each),
        "cell_s": elapsed,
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
    the reference cell (see the module docstring); ratios of median per-re-plan times, all arms
    interleaved re-plan by re-plan (:func:`_interleaved`), each with a fresh solver."""
    from coverage_opt.motion.vehicle import Vehicle

    k, s = REFERENCE_CELL
    specs = {
        "p1": problem_specs(k, s, legs, seed),
        "p3": problem_specs(k, s, legs, seed, free_coefficients=3),
        "no_rate": problem_specs(k, s, legs, seed, vehicle=Vehicle(max_steer_rate=None)),
    }
    arms: dict[str, tuple[Any, str]] = {}
    for name in ("ipopt", "socp"):
        if name in available:
            arms[f"{name}.p1"] = (_fresh(available[name]), "p1")
            arms[f"{name}.p3"] = (_fresh(available[name]), "p3")
    if "interval" in available:
        arms["interval.rate"] = (available["interval"], "p1")
        arms["interval.no_rate"] = (available["interval"], "no_rate")
    used = {key for _, key in arms.values()}
    out: dict[str, Any] = {"cell": REFERENCE_CELL, "interleaved": True}
    ratios: dict[str, float] = {}
    if not arms:
        out["ratios"] = ratios
        return out
    run = _interleaved(arms, {key: v for key, v in specs.items() if key in used}, budget_s)
    out["legs_measured"] = run["legs"]
    out["arms"] = {label: _arm_summary(run, label, key) for label, (_, key) in arms.items()}
    med = {label: rec["replan_s"]["median"] for label, rec in out["arms"].items()}
    for name in ("ipopt", "socp"):
        if f"{name}.p1" in med:
            ratios[f"solvers.p3_over_p1.{name}.replan"] = med[f"{name}.p3"] / med[f"{name}.p1"]
    if "interval.rate" in med:
        ratios["solvers.interval_rate_over_no_rate.replan"] = (
            med["interval.rate"] / med["interval.no_rate"]
        )
    out["ratios"] = ratios
    return out


def _fresh(solver: Any) -> Any:
    try:
        return type(solver)()
    except TypeError:  # pragma: no cover - registry entries that need arguments are shared
        return solver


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
            for suffix, how in (("", "back to back"), ("_interleaved", "interleaved")):
                key = f"{name}_over_interval.replan{suffix}"
                if key in ref["ratios"]:
                    title = f"interval speed-up over {label} (5 x 200, per re-plan, {how})"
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
            target(
                "interval re-plan with the rate rows over without (5 x 200)", ratios[key], "<=", 1.0
            )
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
