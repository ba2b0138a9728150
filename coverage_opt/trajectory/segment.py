"""Plan, sample and verify the single leg of a scenario (glue behind ``coverage-opt segment``).

:func:`run_segment` turns a :class:`~coverage_opt.scenario.spec.Scenario` with a ``[segment]`` table
into a plain result dict: the leg plan (:func:`coverage_opt.motion.leg.plan_leg`), the chosen free
coefficient, the trajectory sampled every ``dt`` and the verification by integrating model (12)
(:func:`coverage_opt.motion.integrate.verify_leg`).

Without a solver the coefficient is the unconstrained minimiser ``a6*`` of the scenario's
performance index. Obstacles are then **not** considered: the result says so
(``obstacles_ignored``, ``message``, ``status``).

With ``solver=...`` (a name of :data:`coverage_opt.trajectory.solvers.REGISTRY`) the leg is
driven by the re-planning loop :func:`coverage_opt.trajectory.replan.run_replanning` among the
scenario's obstacles (true schedules; the planner only sees current positions and velocities
every ``planner.sample_period``), and the result adds ``replans``, ``fallbacks``,
``min_clearance`` and ``collision``; ``trajectory`` is then the *executed* one (model (12)
integrated under the inputs that produced it).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from coverage_opt.errors import InvalidParameterError, ScenarioError, UnknownSolverError
from coverage_opt.motion.integrate import LegVerification, verify_leg
from coverage_opt.motion.leg import LegPlan, plan_leg
from coverage_opt.types import FloatArray
from coverage_opt.validate import positive

# annotations only: the trajectory stage does not import the scenario package at run time
if TYPE_CHECKING:  # pragma: no cover
    from coverage_opt.scenario.spec import Scenario, SegmentSpec

__all__ = [
    "MAX_TRAJECTORY_SAMPLES",
    "plan_segment",
    "sample_times",
    "sample_trajectory",
    "choose_coefficient",
    "run_segment",
    "run_solved_segment",
    "replan_segment",
    "replan_run_to_dict",
]

MAX_TRAJECTORY_SAMPLES = 1_000_000
"""Largest number of output samples :func:`sample_times` produces."""


def _segment_of(scenario: Scenario) -> SegmentSpec:
    """The scenario's ``[segment]`` table; a :class:`ScenarioError` if it has none."""
    if scenario.segment is None:
        raise ScenarioError(
            f"scenario {scenario.name!r} has no [segment] table; the segment command needs one"
        )
    return scenario.segment


def plan_segment(scenario: Scenario) -> LegPlan:
    """The :class:`~coverage_opt.motion.leg.LegPlan` of the scenario's ``[segment]`` (from ``t =
    0``).

    Raises
    ------
    ScenarioError
        If the scenario has no ``[segment]`` table.
    """
    seg = _segment_of(scenario)
    return plan_leg(
        seg.start,
        seg.goal,
        scenario.vehicle,
        t_start=0.0,
        t_arrival=seg.duration,
        start_steer=seg.start_steer,
        goal_steer=seg.goal_steer,
        free_coefficients=scenario.planner.free_coefficients,
    )


def sample_times(t_start: float, t_end: float, dt: float) -> FloatArray:
    """Times ``t_start + k dt`` up to ``t_end``, with ``t_end`` appended if it is off the grid.

    Examples
    --------
    >>> sample_times(0.0, 1.0, 0.25).tolist()
    [0.0, 0.25, 0.5, 0.75, 1.0]
    >>> sample_times(0.0, 1.0, 0.4).tolist()
    [0.0, 0.4, 0.8, 1.0]
    """
    dt = positive(dt, "dt", unit="s")
    span = t_end - t_start
    n = int(math.floor(span / dt + 1e-9))
    if n + 2 > MAX_TRAJECTORY_SAMPLES:
        raise InvalidParameterError(
            f"dt = {dt:g} s gives about {n + 1} samples over {span:g} s "
            f"(at most {MAX_TRAJECTORY_SAMPLES}); use a larger dt"
        )
    t = t_start + dt * np.arange(n + 1, dtype=float)
    if t_end - t[-1] > 1e-9 * max(1.0, abs(t_end)):
        t = np.append(t, t_end)
    else:
        t[-1] = min(t[-1], t_end)
    return t


def sample_trajectory(plan: LegPlan, alpha: Any, dt: float) -> dict[str, FloatArray]:
    """Guide-point trajectory every ``dt``: ``t, x, y, theta, phi, u1, u2`` (world frame)."""
    t = sample_times(plan.t_start, plan.t_arrival, dt)
    q = plan.states(t, alpha)
    u = plan.inputs(t, alpha)
    return {
        "t": t,
        "x": q[:, 0],
        "y": q[:, 1],
        "theta": q[:, 2],
        "phi": q[:, 3],
        "u1": u[:, 0],
        "u2": u[:, 1],
    }


def choose_coefficient(
    plan: LegPlan, scenario: Scenario, solver: str | None = None
) -> dict[str, Any]:
    """Choose the free coefficient of the leg.

    Parameters
    ----------
    plan : LegPlan
    scenario : Scenario
        Supplies the performance index (``planner.index``) and the obstacles.
    solver : str, optional
        Name of an a6 solver. ``None``: the unconstrained minimiser ``a6*`` of the index,
        obstacles ignored.

    Returns
    -------
    dict
        ``alpha``, ``a6``, ``solver`` and ``obstacles_ignored`` (number of obstacles the choice
        did not consider) plus ``solver_status`` / ``solver_message``.

    Raises
    ------
    UnknownSolverError
        For any ``solver`` name: with a solver the leg is re-planned among the obstacles,
        which :func:`run_segment` does through :func:`run_solved_segment`; this function only
        gives the obstacle-free choice.
    """
    index = scenario.planner.index
    if solver is not None:
        raise UnknownSolverError(
            f"choose_coefficient gives the obstacle-free a6*; solver {solver!r} runs through "
            "run_segment(..., solver=...) (re-planning among obstacles)"
        )
    coefficients = None
    if plan.free_coefficients == 1:
        alpha = plan.optimal_alpha(index) + 0.0  # type: ignore[arg-type]  # (+0.0: no "-0")
    else:
        best = plan.optimal_coefficients(index)  # type: ignore[arg-type]
        coefficients = [float(v) + 0.0 for v in best]
        alpha = coefficients[0]
    out: dict[str, Any] = {
        "alpha": alpha,
        "a6": plan.a6_from_alpha(alpha),
        "solver": None,
        "solver_status": "optimal",
        "solver_message": f"unconstrained minimiser of the {index!r} index (closed form)",
        "obstacles_ignored": len(scenario.obstacles),
    }
    if coefficients is not None:
        out["coefficients"] = coefficients
    return out


def _status(choice: dict[str, Any], check: LegVerification) -> tuple[str, str]:
    notes = [choice["solver_message"]]
    if not check.limits_ok:
        status = "violates_limits"
        if not check.steer_ok:
            notes.append(
                f"max |phi| = {check.max_abs_phi:.4g} rad exceeds max_steer = "
                f"{check.max_steer:.4g} rad"
            )
        if not check.steer_rate_ok:
            notes.append(
                f"max |u2| = {check.max_abs_u2:.4g} rad/s exceeds max_steer_rate = "
                f"{check.max_steer_rate:.4g} rad/s"
            )
    elif choice["obstacles_ignored"]:
        status = "obstacles_ignored"
    else:
        status = choice["solver_status"]
    if choice["obstacles_ignored"]:
        notes.append(
            f"{choice['obstacles_ignored']} obstacle(s) in the scenario were ignored: "
            "without a solver the segment command does not avoid obstacles"
        )
    return status, "; ".join(notes)


def run_segment(
    scenario: Scenario,
    *,
    solver: str | None = None,
    dt: float = 0.01,
    verify_samples: int = 2001,
) -> dict[str, Any]:
    """Plan the scenario's leg, choose its coefficient, sample and verify it.

    Parameters
    ----------
    scenario : Scenario
        Must have a ``[segment]``.
    solver : str, optional
        a6 solver (see :func:`choose_coefficient`); ``None`` = unconstrained minimiser.
    dt : float
        Output sample period [s].
    verify_samples : int
        Comparison times of the verification.

    Returns
    -------
    dict
        ``status`` (``"optimal"``, ``"obstacles_ignored"`` or ``"violates_limits"``),
        ``message``, ``scenario``, ``solver``, ``index``, ``a6`` [1/m^5] (leg frame), ``alpha``
        [m], ``objective`` (the index at ``a6``), ``obstacles_ignored``, ``frame``
        (``origin``, ``angle``, ``length``), ``t_start``, ``t_arrival``, ``v1``, ``trajectory``
        (``t, x, y, theta, phi, u1, u2`` arrays) and ``verification``
        (:meth:`LegVerification.as_dict`).
    """
    if solver is not None:
        return run_solved_segment(scenario, solver, dt=dt)
    plan = plan_segment(scenario)
    index = scenario.planner.index
    choice = choose_coefficient(plan, scenario, solver)
    alpha = float(choice["alpha"])
    member = choice.get("coefficients", alpha)
    check = verify_leg(plan, member, samples=verify_samples)
    status, message = _status(choice, check)
    out = {
        "status": status,
        "message": message,
        "scenario": scenario.name,
        "solver": choice["solver"],
        "index": index,
        "a6": choice["a6"],
        "alpha": alpha,
        "objective": plan.objective(member, index),  # type: ignore[arg-type]
        "obstacles_ignored": choice["obstacles_ignored"],
        "frame": {
            "origin": list(plan.frame.origin),
            "angle": plan.frame.angle,
            "length": plan.frame.length,
        },
        "t_start": plan.t_start,
        "t_arrival": plan.t_arrival,
        "v1": plan.v1,
        "trajectory": sample_trajectory(plan, member, dt),
        "verification": check.as_dict(),
    }
    if "coefficients" in choice:
        out["coefficients"] = choice["coefficients"]
    return out


def replan_run_to_dict(run: Any) -> dict[str, Any]:
    """The issue-6 fields of a :class:`~coverage_opt.trajectory.records.ReplanRun`."""
    return {
        "replans": [r.to_dict() for r in run.replans],
        "fallbacks": [f.to_dict() for f in run.fallbacks],
        "min_clearance": run.min_clearance,
        "clearance_by_obstacle": list(run.clearance_by_obstacle),
        "collision": run.collision,
        "arrived": run.arrived,
        "t_arrival_planned": run.t_arrival_planned,
        "verifier_disagreements": run.verifier_disagreements,
    }


def replan_segment(scenario: Scenario, solver: str, *, dt: float) -> Any:
    """Run the scenario's ``[segment]`` leg through the re-planning loop with ``solver``.

    The leg, the vehicle, the obstacles and the ``[planner]`` settings (index, sample period,
    samples, free coefficients, re-plan objective) all come from the scenario; ``dt`` is the
    output sampling period [s].

    Returns
    -------
    coverage_opt.trajectory.records.ReplanRun

    Raises
    ------
    ScenarioError
        If the scenario has no ``[segment]`` table.
    """
    from coverage_opt.trajectory.replan import run_replanning

    seg = _segment_of(scenario)
    planner = scenario.planner
    return run_replanning(
        seg.start,
        seg.goal,
        scenario.vehicle,
        scenario.obstacles,
        t_arrival=seg.duration,
        solver=solver,
        index=planner.index,  # type: ignore[arg-type]
        sample_period=planner.sample_period,
        n_samples=planner.samples,
        start_steer=seg.start_steer,
        goal_steer=seg.goal_steer,
        dt=dt,
        free_coefficients=planner.free_coefficients,
        replan_objective=planner.replan_objective,
    )


def run_solved_segment(scenario: Scenario, solver: str, *, dt: float = 0.01) -> dict[str, Any]:
    """Drive the scenario's leg with re-planning and the solver ``solver``.

    Returns
    -------
    dict
        As :func:`run_segment` (``a6``/``alpha``/``objective`` of the first plan), with
        ``status`` one of ``"optimal"``/``"feasible"`` (the first plan's status, no fallback),
        ``"fallback"`` (safe fallbacks used), ``"unsafe_fallback"``, ``"aborted"`` or
        ``"collision"``; plus ``replans``, ``fallbacks``, ``min_clearance``, ``collision``,
        ``arrived``; ``trajectory`` is the executed one and ``verification`` holds
        ``max_deviation`` (executed vs planned within each driven step), ``max_abs_phi``,
        ``max_abs_u2``, ``end_error`` and ``end_heading_error``.
    """
    run = replan_segment(scenario, solver, dt=dt)
    first = run.replans[0]
    status = run.problem or first.status
    kinds = sorted({f.kind for f in run.fallbacks})
    message = (
        f"{run.n_replans} re-plans with {solver!r}, {len(run.fallbacks)} fallbacks"
        + (f" ({', '.join(kinds)})" if kinds else "")
        + f"; min clearance {run.min_clearance:.3g} m"
    )
    v1 = None
    if first.alpha is not None:
        v1 = (run.frame.length) / (first.t_arrival - first.t)
    out = {
        "status": status,
        "message": message,
        "scenario": scenario.name,
        "solver": solver,
        "index": scenario.planner.index,
        "a6": first.a6,
        "alpha": first.alpha,
        "objective": first.objective,
        "obstacles_ignored": 0,
        "frame": {
            "origin": list(run.frame.origin),
            "angle": run.frame.angle,
            "length": run.frame.length,
        },
        "t_start": 0.0,
        "t_arrival": run.t_arrival,
        "v1": v1,
        "trajectory": run.trajectory,
        "verification": {
            "max_deviation": run.max_deviation,
            "max_abs_phi": run.max_abs_phi,
            "max_steer": scenario.vehicle.max_steer,
            "max_abs_u2": run.max_abs_u2,
            "max_steer_rate": scenario.vehicle.max_steer_rate,
            "end_error": run.end_error,
            "end_heading_error": run.end_heading_error,
        },
    }
    if first.coefficients is not None:
        out["coefficients"] = list(first.coefficients)
        out["free_coefficients"] = len(first.coefficients)
    out.update(replan_run_to_dict(run))
    return out
