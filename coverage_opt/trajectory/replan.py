"""The re-planning loop of one leg among moving obstacles (issue 6, item 7; seed Sec. III-C).

A leg from ``start`` to ``goal`` is executed in steps of ``Ts``:

1. at ``t_k`` the planner *measures* every obstacle (:meth:`Obstacle.measure`: true position and
   the velocity of the current schedule piece) and predicts it at constant velocity; velocity
   changes of the true schedule are not known in advance;
2. it re-plans from the robot's current (integrated) state with the same goal and arrival time
   (:func:`coverage_opt.motion.leg.plan_leg` in the first plan's leg frame), builds the
   :class:`~coverage_opt.trajectory.problem.TrajectoryProblem` and asks the chosen solver for
   ``a6`` (warm start: the previous ``a6``, which is invariant under re-planning in the same
   frame; tie-break: the previous side);
3. every answer goes through the independent verifier (:func:`~.verify.verify`) against the
   prediction; only a verified answer is driven;
4. the robot executes the plan's inputs ``(u1, u2)`` for ``Ts`` through the integrated model (12)
   (:func:`coverage_opt.motion.integrate.integrate_inputs`, open loop); the end state starts the
   next step,
   so position, heading and steering angle are continuous and each new plan starts on the
   executed state (the path stays C2).

**Objective of a re-plan** (``replan_objective``). The first plan of a leg minimises the plain
index. With ``"track"`` (the default) every later plan minimises the deviation from the plan
being driven, ``J_track = integral ((F - F_prev)^(m))^2 dz1`` over the remaining leg
(:class:`~coverage_opt.trajectory.problem.ReferencePath`; same quadratic part as the index, a new
linear part): re-planned from a state on ``F_prev`` with the same goal state and arrival time,
``F_prev - F0_new`` has triple roots at both ends, so ``F_prev`` is a member of the new family
(for any ``p``) and the unconstrained minimiser of ``J_track``. In free space every re-plan then
returns the plan being driven and the executed leg *is* the first plan (its peak ``|phi|`` and
``|u2|`` included); among obstacles the re-plan is the feasible member nearest to it in the
``J_track`` metric (``interval``: the point of the feasible set nearest the new minimiser, as
before). After an escape, a straighten step or a new frame (the robot left the plan) the next
plan minimises the plain index again. With ``"index"`` every re-plan re-optimises the index
over the *remaining* leg (the paper's recursive ``a6^k``): ``a6`` changes from plan to plan
even in free space and the greedy re-optimisation defers curvature towards the goal (in the
last steps ``|phi|`` approaches ``phi_max`` and, without a rate limit, ``u2`` reached
~20 rad/s); kept to reproduce the paper.

Every plan meets the steering-angle and the steering-rate limits at its samples (the problem's
rows, checked densely by the verifier), so the driven ``u2`` stays within
``Vehicle.max_steer_rate``; at the re-plan instants ``u2`` may jump (it is an input). With
``free_coefficients = p > 1`` the family has ``p`` coefficients (``ipopt``, ``socp``; ``interval``
is one-dimensional and refuses ``p > 1``).

**Fallback policy** (when the solver has no verified answer), in this order, each recorded.
First the stretch below. Then, with ``limits_abort`` (the default), a leg whose plan fails on the
limits alone ends at once (``"abort"``, not unsafe, ``arrived = False``) instead of holding:
when nothing is sensed (free space: standing cannot make the leg feasible, and before this rule
the robot stood re-planning until the delay cap, e.g. 30 s and 238 re-plans on one leg of the
small field at R_c = 2 turning radii), or when obstacles are sensed but the problem without them
has no verified answer either and the standing robot is predicted clear of each by ``l/2`` over
the fallback horizon (no mover close); not after an escape (the fallback straightens the
wheels first). The patrol loop then re-routes from where the robot is
(:mod:`coverage_opt.sim.patrol_loop`). A hold stays the answer when a mover is close.
With ``fallback = "tree"`` (the default, issue 14) the hold, straighten and escape steps below
are one decision of :func:`.fallback.choose_fallback`: a beam search over a tree of speed x
steering commands, ranked by the time to the first predicted violation of the clearance against
inflated constant-velocity predictions (``prediction``), inside ``Omega``; standing is one
candidate, chosen when it is predicted safe by ``l/2`` over the whole horizon. With
``fallback = "primitives"`` (before issue 14):

* ``"stretch"``: re-plan with a later arrival ``T + k dT`` (``dT = max(Ts, 0.25 (T - t))``,
  ``k = 1..max_stretch``); the first verified plan is driven and its arrival time kept;
* ``"hold"``: stop (``u1 = u2 = 0``) for ``Ts`` if the stationary robot disk stays clear of
  every predicted obstacle over the step (the true constraint (2), closest approach exact, with
  at least ``HOLD_CLEARANCE`` to spare: predicted exact contact is not safe); the arrival time
  moves by the held time;
* ``"escape"`` (``escape=True``, the default): drive for ``Ts`` the motion primitive
  (forward/reverse at constant steering targets, or stop) of :mod:`.escape` that maximises the
  predicted body-disk clearance over ``escape_horizon`` steps (inside the region ``Omega`` when
  ``region`` is given), then re-plan from the new state; the arrival time moves by ``Ts``.
  Flagged ``unsafe`` only when the best primitive's predicted clearance over the horizon is
  still negative; if so and the previous plan's predicted clearance over the step is larger
  than the escape's, ``"previous_plan"`` is driven instead. After an escape, a safe hold with
  the wheels turned straightens them in place (``"straighten"``: ``x, y, theta`` held,
  ``phidot = u2`` at the steering-rate limit, without one ``2 phi_max / Ts``), because from
  full lock no chained-form plan may keep ``|phi| <= phi_max``;
* without escape (``escape=False``) the less bad of the two, by the predicted clearance over the
  step (both flagged ``unsafe``): ``"previous_plan"`` keeps driving the last verified plan
  (verified against older predictions), ``"hold_unsafe"`` stops anyway (also when there is no
  plan at all).

When the robot has left the leg frame's chart (an escape turned it more than ``pi/2`` off the
leg direction, or backed it out), the leg is re-planned in a new frame from the current pose to
the same goal (``"reframe"``, like the start legs of :mod:`coverage_opt.sim.legs`); when even
that is impossible (the goal more than ``pi/2`` off the heading) the run stops (``"abort"``,
``arrived = False``) unless an obstacle is predicted to hit the held robot, in which case it
escapes first.

**Velocity-change trigger** (``sense_period``, off by default: the paper re-plans every
``Ts``). Assumption 4 of the seed lets an obstacle change its velocity only at the sampling
instants; a real mover (and the random movers of :mod:`coverage_opt.sim.world`) changes it at
any time, and the plan made before the change is then driven, blind, until the next multiple of
``Ts`` (the issue-14 collisions: a mover that turned 0.01-0.36 s before contact). With
``sense_period`` the sensor is read every ``sense_period`` while a verified plan is driven; when
an obstacle the plan was made with reports a velocity that differs from the plan's by more than
``change_threshold``, the step ends at that reading and the loop plans again from there
(``ReplanRecord.trigger == "change"``; the instants in ``extras["change_replans"]``). With the
tracking objective a re-plan whose previous plan still clears the new prediction returns that
plan, so a trigger changes the motion only when it must. The next step lasts ``Ts`` from the
trigger. The steps of the safe fallback (``fallback = "tree"``: hold, straighten, escape) and
the unsafe ``previous_plan`` / ``hold_unsafe`` steps are cut the same way (against the
obstacles the decision was made with); those of ``fallback = "primitives"`` are not.

The total delay is capped (``max_delay``); beyond it the run stops (``"abort"``,
``arrived = False``). Nothing is ever driven without a record saying why.

Afterwards the executed guide-point trajectory is checked against every obstacle's **true**
path: ``min_clearance = min_t |O(t) - O_i(t)| - (r0 + r_i)`` and ``collision`` (``< 0``).

The records of a run (:class:`~.records.ReplanRecord`, :class:`~.records.FallbackRecord`,
:class:`~.records.StepRecord`, :class:`~.records.ReplanRun`) are in :mod:`.records`; the
measurements and clearance predictions the fallbacks use are in :mod:`.measure`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.errors import (
    CoverageOptError,
    InvalidParameterError,
    LimitError,
    SingularityError,
)
from coverage_opt.motion.chained import MAX_FREE_COEFFICIENTS, Index
from coverage_opt.motion.frame import LegFrame, wrap_angle
from coverage_opt.motion.integrate import integrate_inputs
from coverage_opt.motion.leg import LegPlan, plan_leg
from coverage_opt.motion.vehicle import Vehicle, state_to_chained
from coverage_opt.trajectory.escape import PredictedObstacle, choose_escape, drive_primitive
from coverage_opt.trajectory.fallback import PredictionError, choose_fallback, drive_command
from coverage_opt.trajectory.measure import (
    clearance,
    hold_clearance,
    measure_obstacles,
    plan_clearance,
)
from coverage_opt.trajectory.obstacles import Obstacle
from coverage_opt.trajectory.problem import (
    MeasuredObstacle,
    ReferencePath,
    TrajectoryProblem,
    build_problem,
)
from coverage_opt.trajectory.records import FallbackRecord, ReplanRecord, ReplanRun, StepRecord
from coverage_opt.trajectory.result import SolverResult
from coverage_opt.trajectory.solvers import get_solver
from coverage_opt.trajectory.verify import Verification, verify
from coverage_opt.types import FloatArray, Pose
from coverage_opt.validate import integer_at_least, positive

__all__ = [
    "run_replanning",
    "execute_leg",
    "HOLD_CLEARANCE",
    "REPLAN_OBJECTIVES",
    "MAX_LEG_SAMPLES",
    "FALLBACKS",
    "LIMITS_ABORT",
    "CHANGE_THRESHOLD",
]

LIMITS_ABORT = "limits"
"""``data["reason"]`` of an ``"abort"`` fallback that ended a leg whose plan failed on the limits
alone (``limits_abort``): the patrol loop re-routes at once."""

FALLBACKS = ("tree", "primitives")
"""The fallback when no plan verifies (``escape=True``): the safe fallback's search over a tree of
input sequences with inflated predictions (:mod:`.fallback`, issue 14), or the fixed escape
library after a hold test (:mod:`.escape`, before issue 14)."""

REPLAN_OBJECTIVES = ("track", "index")
"""What a re-plan minimises: the deviation from the plan being driven, or the plain index."""

_EPS_T = 1e-9

MAX_LEG_SAMPLES = 2_000_000
"""Largest number of executed-trajectory samples one leg may produce (its duration plus the
delay cap, divided by ``dt``), checked before the leg starts."""

HOLD_CLEARANCE = 1e-6
"""Smallest predicted clearance [m] for which holding counts as safe: a hold predicted to end
in exact contact (clearance 0 up to rounding, which differs between machines) is not safe."""


CHANGE_THRESHOLD = 0.15
"""Default threshold [m/s] of the velocity-change trigger (``change_threshold``; also the
``[simulation]`` default): 5.3 standard deviations of the difference of two readings at a
velocity noise of 0.02 m/s per axis."""


def _times(t0: float, t1: float, dt: float) -> FloatArray:
    n = max(1, int(math.ceil((t1 - t0) / dt - 1e-9)))
    return np.linspace(t0, t1, n + 1)


def run_replanning(
    start: Pose | ArrayLike,
    goal: Pose,
    vehicle: Vehicle,
    obstacles: Sequence[Obstacle] = (),
    *,
    t_start: float = 0.0,
    t_arrival: float | None = None,
    sense: Callable[[float, FloatArray], Sequence[Any]] | None = None,
    measure: Callable[[float, FloatArray, LegFrame], Sequence[MeasuredObstacle]] | None = None,
    solver: str = "interval",
    index: Index = "length",
    sample_period: float = 0.5,
    n_samples: int = 200,
    start_steer: float = 0.0,
    goal_steer: float = 0.0,
    dt: float = 0.01,
    options: Mapping[str, Any] | None = None,
    max_stretch: int = 3,
    max_delay: float | None = None,
    escape: bool = True,
    escape_horizon: int = 4,
    fallback: str = "tree",
    fallback_horizon: int = 6,
    prediction: PredictionError | None = None,
    region: Any = None,
    mirrored: bool = False,
    free_coefficients: int = 1,
    replan_objective: str = "track",
    t_limit: float | None = None,
    limits_abort: bool = True,
    sense_period: float | None = None,
    change_threshold: float = CHANGE_THRESHOLD,
) -> ReplanRun:
    """Drive one leg with re-planning every ``sample_period`` (see the module docstring).

    Parameters
    ----------
    start : Pose or array_like (4,)
        World start: a guide-point pose (steering ``start_steer``) or a state
        ``(x, y, theta, phi)``.
    goal : Pose
        World goal guide-point pose.
    vehicle : Vehicle
    obstacles : sequence of Obstacle
        True obstacles (their schedules are *not* shown to the planner); the executed run is
        checked against them (``min_clearance``, ``collision``).
    t_start : float
        Start time [s].
    t_arrival : float, optional
        Planned arrival ``T`` [s] (absolute); default: ``t_start`` + rear-axle distance / speed.
    sense : callable, optional
        ``sense(t, state) -> measurements`` with ``center``, ``velocity`` (world), ``radius``
        and optionally ``index`` (e.g. :class:`coverage_opt.sim.world.Measurement`): what the
        planner knows at ``t`` (range-limited, noisy sensors). Default: every obstacle of
        ``obstacles`` measured exactly (:meth:`Obstacle.measure`).
    measure : callable, optional
        Lower-level hook instead of ``sense``: ``measure(t, state, frame)`` returns the
        :class:`MeasuredObstacle` list in the leg ``frame`` directly.
    solver : str
        Registry name of the ``a6`` solver.
    index : {"length", "curvature"}
    sample_period : float
        ``Ts`` [s].
    n_samples : int
        Clearance samples per obstacle window.
    start_steer, goal_steer : float
        Steering angles at the ends [rad].
    dt : float
        Output sample period of the executed trajectory [s].
    options : Mapping, optional
        Solver options other than ``warm_a6``/``prefer`` (which the loop sets).
    max_stretch : int
        Stretch attempts per fallback.
    max_delay : float, optional
        Largest total delay of the arrival [s]; default: the planned duration.
    escape : bool
        Use the escape fallback (:mod:`.escape`) before driving or holding unsafely.
    escape_horizon : int
        Escape scoring horizon in steps ``Ts`` (``fallback = "primitives"``).
    fallback : str
        With ``escape``: ``"tree"`` (default, issue 14) the safe fallback of :mod:`.fallback`
        (hold, straighten and motion scored together by inflated predicted clearance), or
        ``"primitives"`` the hold test then the escape library of :mod:`.escape` (before).
    fallback_horizon : int
        The tree fallback's horizon in steps ``Ts`` (>= 3).
    prediction : PredictionError, optional
        The tree fallback's inflation of the predictions (sensor noise, velocity changes).
    region : shapely Polygon or Region, optional
        ``Omega``: escape primitives leaving it are ranked last.
    mirrored : bool
        The states are those of the mirrored car of a reverse leg
        (:func:`coverage_opt.sim.legs.mirror_states`): the fallbacks' own clearance predictions
        (hold, escape) put the body disk on the real robot's guide point.
    free_coefficients : int
        ``p``, free coefficients of every plan (1 = the paper's ``a6``; ``interval`` needs 1).
    replan_objective : {"track", "index"}
        What a re-plan minimises (see the module docstring): the deviation from the plan being
        driven (default) or the plain index over the remaining leg (the paper).
    t_limit : float, optional
        Absolute time [s] at which the leg stops, arrived or not (the simulation's
        ``max_time``): the loop ends at the first step boundary at or after it (at most one
        ``sample_period`` later) with an ``abort`` fallback ``"time limit"``.
    limits_abort : bool
        When no plan verifies because of the limits alone (see the module docstring,
        ``"abort"`` in free space), end the leg at once instead of holding (default); ``False``
        keeps the fallback (hold while re-planning) as before.
    sense_period : float, optional
        Read the sensor every ``sense_period`` [s] while a step is driven (a verified plan, or
        one of the fallback steps the module docstring lists; default ``None``: only at the
        re-plan instants, the paper). A sensed obstacle whose measured velocity differs from
        the one the step was decided with by more than ``change_threshold`` [m/s] ends the step
        there: the loop decides again at once instead of at the next multiple of ``Ts`` (see
        the module docstring, *velocity-change trigger*).
    change_threshold : float
        The trigger's threshold on the change of an obstacle's measured velocity [m/s]
        (above the sensor's velocity noise, else noise alone triggers re-plans).

    Returns
    -------
    ReplanRun

    Raises
    ------
    InvalidParameterError, SingularityError
        Bad input (as :func:`coverage_opt.motion.leg.plan_leg`), unknown solver options.
    UnknownSolverError
        Unknown ``solver``.
    """
    for name, value in (("sample_period", sample_period), ("dt", dt)):
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0.0):
            raise InvalidParameterError(f"{name} must be a finite number > 0 [s], got {value!r}")
    if isinstance(max_stretch, bool) or not isinstance(max_stretch, int) or max_stretch < 0:
        raise InvalidParameterError(f"max_stretch must be an integer >= 0, got {max_stretch!r}")
    if sense_period is not None:
        sense_period = positive(sense_period, "sense_period", unit="s")
    change_threshold = positive(change_threshold, "change_threshold", unit="m/s")
    backend = get_solver(solver)
    extra = dict(options or {})
    for key in ("warm_a6", "warm_alpha", "prefer"):
        if key in extra:
            raise InvalidParameterError(f"option {key!r} is set by the re-planning loop")
    n_free = integer_at_least(free_coefficients, "free_coefficients", 1)
    if n_free > MAX_FREE_COEFFICIENTS:
        raise InvalidParameterError(
            f"free_coefficients must be at most {MAX_FREE_COEFFICIENTS}, got {n_free}"
        )
    if n_free > 1 and solver == "interval":
        raise InvalidParameterError(
            "solver 'interval' is the paper's one-parameter closed form and needs "
            f"free_coefficients = 1, got free_coefficients = {n_free}; use 'ipopt' or 'socp'"
        )
    if replan_objective not in REPLAN_OBJECTIVES:
        raise InvalidParameterError(
            f"replan_objective must be one of {list(REPLAN_OBJECTIVES)}, got {replan_objective!r}"
        )
    tracking = replan_objective == "track"
    plan0 = plan_leg(
        start,
        goal,
        vehicle,
        t_start=t_start,
        t_arrival=t_arrival,
        start_steer=start_steer,
        goal_steer=goal_steer,
        free_coefficients=n_free,
    )
    frame = plan0.frame
    frame0 = frame
    t_planned = plan0.t_arrival
    cap = (t_planned - plan0.t_start) if max_delay is None else float(max_delay)
    if t_limit is not None:
        t_limit = float(t_limit)
    horizon = min(t_planned + cap, t_limit if t_limit is not None else math.inf) - plan0.t_start
    if horizon / dt > MAX_LEG_SAMPLES:  # before the first step allocates its samples
        raise LimitError(
            f"dt = {dt:g} s gives up to {horizon / dt:.3g} samples over the leg (duration and "
            f"delay cap {horizon:.6g} s), more than MAX_LEG_SAMPLES = {MAX_LEG_SAMPLES}; use a "
            "larger dt"
        )
    t_end = t_planned
    t = plan0.t_start
    q = plan0.start_state
    if fallback not in FALLBACKS:
        raise InvalidParameterError(f"fallback must be one of {FALLBACKS}, got {fallback!r}")

    if sense is not None and measure is not None:
        raise InvalidParameterError("give at most one of sense= and measure=")
    hook = measure

    def measure_now(
        t_now: float, state: FloatArray
    ) -> tuple[list[MeasuredObstacle], tuple[int, ...]]:
        if hook is not None:
            local = list(hook(t_now, np.asarray(state, dtype=float), frame))
            for k, m in enumerate(local):
                if not isinstance(m, MeasuredObstacle):
                    raise InvalidParameterError(
                        f"measure() must return MeasuredObstacle items, got {type(m).__name__} "
                        f"at position {k}"
                    )
            return local, tuple(range(len(local)))
        if sense is None:
            return measure_obstacles(obstacles, t_now, frame), tuple(range(len(obstacles)))
        seen = list(sense(t_now, np.asarray(state, dtype=float)))
        local = [
            MeasuredObstacle(
                tuple(frame.points_to_local(m.center)),
                tuple(frame.vectors_to_local(m.velocity)),
                m.radius,
            )
            for m in seen
        ]
        return local, tuple(int(getattr(m, "index", k)) for k, m in enumerate(seen))

    prev_a6: float | None = None
    prev_side: str | None = None
    last: tuple[LegPlan, Any] | None = None  # last verified plan and its coefficient(s)
    # the path being driven (tracking objective); None after the robot left it
    reference: ReferencePath | None = None
    replans: list[ReplanRecord] = []
    fallbacks: list[FallbackRecord] = []
    pieces: list[tuple[FloatArray, FloatArray, FloatArray]] = []
    steps: list[StepRecord] = []

    def executed(
        kind: str,
        t0: float,
        t1: float,
        tt: FloatArray,
        qs: FloatArray,
        us: FloatArray,
        *,
        z_start: Z4 | None = None,
        z_planned_end: Z4 | None = None,
    ) -> FloatArray:
        """Record one executed step (its piece and :class:`StepRecord`); return its end state.

        ``z_start`` defaults to the chained state of ``qs[0]``, ``z_planned_end`` to the executed
        end (steps without a plan: hold, straighten).
        """
        pieces.append((tt, qs, us))
        z_end = _chained_local(qs[-1], frame, vehicle)
        steps.append(
            StepRecord(
                t0,
                t1,
                kind,
                _chained_local(qs[0], frame, vehicle) if z_start is None else z_start,
                z_end if z_planned_end is None else z_planned_end,
                z_end,
            )
        )
        return qs[-1]
    change_cuts: list[float] = []  # instants at which the velocity-change trigger ended a step

    def first_change(
        t0: float,
        tt: FloatArray,
        qs: FloatArray,
        known: Sequence[MeasuredObstacle],
        sensed: Sequence[int],
    ) -> int | None:
        """Index into ``tt`` of the first sensor reading (every ``sense_period`` after ``t0``,
        before the step's end) at which an obstacle the plan saw has changed its measured
        velocity by more than ``change_threshold``; ``None`` if none did."""
        if sense_period is None or not sensed:
            return None
        seen = {int(i): o.velocity for i, o in zip(sensed, known, strict=True)}
        due = t0 + sense_period
        for j in range(1, tt.size - 1):
            if tt[j] < due - _EPS_T:
                continue
            due += sense_period
            now, idx = measure_now(float(tt[j]), qs[j])
            for i, o in zip(idx, now, strict=True):
                v0 = seen.get(int(i))
                if v0 is not None and math.hypot(
                    o.velocity[0] - v0[0], o.velocity[1] - v0[1]
                ) > change_threshold:
                    return j
        return None

    def until_change(
        t0: float,
        known: Sequence[MeasuredObstacle],
        sensed: Sequence[int],
        tt: FloatArray,
        *arrays: FloatArray,
    ) -> tuple[FloatArray, ...]:
        """``tt`` and the step's sample ``arrays`` (the first one the states, for the sensor's
        position) up to the first velocity change (:func:`first_change`), which is recorded in
        ``change_cuts``; unchanged when there is none."""
        cut = first_change(t0, tt, arrays[0], known, sensed)
        if cut is None:
            return (tt, *arrays)
        change_cuts.append(float(tt[cut]))
        return tuple(a[: cut + 1] for a in (tt, *arrays))

    max_dev = 0.0
    arrived = True
    escaped = False  # an escape was driven since the last verified plan
    at_lock = 0.99 * vehicle.max_steer  # [rad]

    def attempt(t_now: float, arrival: float, purpose: str, free: bool = False):
        """Plan from the current state for ``arrival``; return (plan, alpha, record).

        ``free``: without the measured obstacles (is the leg infeasible by the limits alone?).
        """
        plan = plan_leg(
            q,
            goal,
            vehicle,
            t_start=t_now,
            t_arrival=arrival,
            goal_steer=goal_steer,
            frame=frame,
            coords="world",
            start_name="current",
            free_coefficients=n_free,
        )
        measured, sensed = ([], ()) if free else measure_now(t_now, q)
        problem = build_problem(
            plan.z_start,
            plan.z_goal,
            t_now,
            arrival,
            vehicle,
            measured,
            index=index,
            n_samples=n_samples,
            free_coefficients=n_free,
            reference=reference if tracking else None,
        )
        opts = dict(extra)
        opts["warm_a6"] = prev_a6
        opts["prefer"] = prev_side
        if n_free > 1 and reference is not None:
            # the path being driven as a member of this family (the tracking minimiser)
            opts["warm_alpha"] = (
                np.asarray(problem.coef_star).tolist()
                if tracking
                else plan.family.optimal_coefficients(index, reference.in_family(plan.family))
            )
        res = backend.solve(problem, options=opts)
        check = verify(problem, res.member) if res.ok and res.alpha is not None else None
        record = _record(t_now, arrival, res, problem, check, purpose, sensed)
        return plan, problem, res, check, record

    def _limits_only(
        measured: Sequence[MeasuredObstacle],
        t_now: float,
        state: FloatArray,
        arrival: float,
        frame_now: LegFrame,
        is_mirrored: bool,
        look: float,
    ) -> str | None:
        """Why holding cannot help (the abort's message), or None when it may.

        Nothing sensed: the plan failed on the limits (steering, rate, chart) alone and stays
        infeasible however long the robot stands. Obstacles sensed: the same when the problem
        without them has no verified answer either and standing is predicted clear of every
        sensed obstacle by ``l/2`` over ``look`` seconds (no mover close: a hold would only
        wait). Otherwise None (a mover is close, or the obstacles are the reason: the fallback
        decides).
        """
        if not measured:
            return (
                "no feasible plan in free space (nothing sensed): the limits alone, holding "
                "cannot help; re-route"
            )
        if hold_clearance(state, measured, frame_now, vehicle, look, is_mirrored) < (
            0.5 * vehicle.wheelbase
        ):
            return None
        *_, check_f, _rec = attempt(t_now, arrival, "limits", free=True)
        if check_f is not None and check_f.ok:
            return None
        return (
            "no feasible plan even without the sensed obstacles, none close: the limits alone, "
            "holding cannot help; re-route"
        )

    while t_end - t > _EPS_T:
        if t_limit is not None and t >= t_limit - _EPS_T:
            fallbacks.append(
                FallbackRecord(t, "abort", t_end, False, f"time limit {t_limit:g} s reached")
            )
            arrived = False
            break
        step_end = min(t + sample_period, t_end)
        if t_end - step_end < 1e-6:
            step_end = t_end
        chosen: tuple[LegPlan, float] | None = None
        chart_error: str | None = None
        trigger = "change" if change_cuts and change_cuts[-1] == t else "period"
        try:
            plan, problem, res, check, rec = attempt(t, t_end, "plan")
            rec = dataclasses.replace(rec, trigger=trigger) if trigger != "period" else rec
        except LimitError:  # a size limit (obstacles x samples) is bad input, not a chart exit
            raise
        except (SingularityError, InvalidParameterError) as exc:
            # the state left the leg frame's chart (after an escape): a new frame from here
            reason = " ".join(str(exc).split())
            try:
                frame = LegFrame.from_poses(
                    Pose(float(q[0]), float(q[1]), float(q[2])), goal, vehicle.wheelbase
                )
                fallbacks.append(
                    FallbackRecord(t, "reframe", t_end, False, f"new leg frame: {reason}")
                )
                prev_a6, prev_side, last, reference = None, None, None, None
                plan, problem, res, check, rec = attempt(t, t_end, "plan")
            except CoverageOptError as exc2:
                chart_error = f"{reason}; no new frame: {' '.join(str(exc2).split())}"
        seen_by = (problem.obstacles, rec.sensed) if chart_error is None else None
        if chart_error is None and check is not None and check.ok:
            chosen = (plan, res.member)
            replans.append(rec)
        elif chart_error is None:
            replans.append(rec)
            # ---- fallback 1: stretch the arrival time
            stretch = max(sample_period, 0.25 * (t_end - t))
            for k in range(1, max_stretch + 1):
                arrival = t_end + k * stretch
                if arrival - t_planned > cap + _EPS_T:
                    break
                plan_s, problem_s, res_s, check_s, rec_s = attempt(t, arrival, "stretch")
                replans.append(rec_s)
                if check_s is not None and check_s.ok:
                    chosen = (plan_s, res_s.member)
                    seen_by = (problem_s.obstacles, rec_s.sensed)
                    res = res_s
                    t_end = arrival
                    step_end = min(t + sample_period, t_end)
                    fallbacks.append(
                        FallbackRecord(t, "stretch", t_end, False, f"arrival +{k * stretch:.3g} s")
                    )
                    break
        if chosen is not None:
            replans[-1] = _driven(replans[-1])
            plan_c, alpha = chosen
            prev_a6 = plan_c.a6_from_alpha(alpha)
            side = replans[-1].side
            prev_side = side if side in ("low", "high") else prev_side
            last = chosen
            reference = ReferencePath.from_member(plan_c.family, alpha)
            escaped = False
            tt = _times(t, step_end, dt)
            q_int = integrate_inputs(
                vehicle, q, tt, plan_c.input_function(alpha), max_step=sample_period
            )
            if seen_by is not None:  # an obstacle that changed velocity: re-plan from there
                tt, q_int = until_change(t, *seen_by, tt, q_int)
                step_end = float(tt[-1])
            q_plan = plan_c.states(tt, alpha)
            max_dev = max(max_dev, float(np.max(np.hypot(*(q_int[:, :2] - q_plan[:, :2]).T))))
            q = executed(
                "plan", t, step_end, tt, q_int, plan_c.inputs(tt, alpha),
                z_start=_z4(plan_c.z_start), z_planned_end=_z4(plan_c.chained(step_end, alpha)),
            )
            t = step_end
            continue
        # ---- fallback 2: hold if safe, 3: escape, 4: previous plan or hold anyway
        measured, measured_idx = measure_now(t, q)
        span = sample_period
        if limits_abort and chart_error is None and not escaped and abs(q[3]) < at_lock:
            # (after an escape, or at a leg's start, the wheels may be at full lock, from where
            # no chained-form plan meets phi_max: the fallback straightens them first, that is
            # no failure of the leg; an abort there would drive nothing and hand the same state
            # to the next leg: a seeded run with fast movers skipped 68 waypoints that way)
            why = _limits_only(measured, t, q, t_end, frame, mirrored, span * fallback_horizon)
            if why is not None:
                fallbacks.append(
                    FallbackRecord(t, "abort", t_end, False, why, {"reason": LIMITS_ABORT})
                )
                arrived = False
                break
        delay = (t_end + span) - t_planned
        if delay > cap + _EPS_T:
            fallbacks.append(FallbackRecord(t, "abort", t_end, True, "delay cap reached"))
            arrived = False
            break
        prev_c = -math.inf
        if last is not None and last[0].t_arrival - t > _EPS_T:
            step_end = min(t + sample_period, last[0].t_arrival)
            prev_c = plan_clearance(last[0], last[1], t, step_end, measured, vehicle)
        if escape and fallback == "tree":
            # the safe fallback (issue 14): one search over hold, straighten and motion
            dec = choose_fallback(
                q,
                _world_obstacles(measured, frame),
                vehicle,
                span,
                goal=(goal.x, goal.y),
                region=region,
                prediction=prediction,
                horizon_steps=fallback_horizon,
                mirrored=mirrored,
                # standing on the plan being driven keeps its steering; off it (after an
                # escape, at a leg's start) the wheels straighten: from a turned wheel at rest
                # a chained-form plan rarely meets phi_max, and the robot would hold for ever
                stand_steer=None if (reference is not None and not escaped) else 0.0,
            )
            hold = dec.hold
            hold_safe = (
                hold["admissible"]
                and hold["t_safe"] >= dec.horizon - 1e-12
                and hold["clearance"] >= HOLD_CLEARANCE
            )
            if chart_error is not None and hold_safe:
                fallbacks.append(
                    FallbackRecord(t, "abort", t_end, False, f"cannot re-plan: {chart_error}")
                )
                arrived = False
                break
            if not dec.unsafe or dec.clearance_step >= prev_c:
                first = dec.sequence[0]
                detail = (
                    f"{first.name}: predicted clearance {dec.clearance:.3g} m (inflated), safe "
                    f"for {dec.t_safe:.3g} of {dec.horizon:.3g} s; holding "
                    f"{hold['clearance']:.3g} m for {hold['t_safe']:.3g} s"
                    + ("" if last is None else f", {prev_c:.3g} m on the previous plan")
                    + ("" if chart_error is None else f"; {chart_error}")
                )
                tt = _times(t, t + span, dt)
                if dec.kind == "hold":
                    q_int, u_int = np.tile(q, (tt.size, 1)), np.zeros((tt.size, 2))
                else:
                    q_int, u_int = drive_command(
                        vehicle, q, tt, first, dec.steer_rate, max_step=sample_period
                    )
                # an obstacle that changed velocity: decide again from there
                tt, q_int, u_int = until_change(t, measured, measured_idx, tt, q_int, u_int)
                t_end += float(tt[-1]) - t
                fallbacks.append(
                    FallbackRecord(t, dec.kind, t_end, dec.unsafe, detail, dec.to_dict())
                )
                q = executed(
                    dec.kind, t, float(tt[-1]), tt, q_int, u_int,
                    z_start=_chained_local(q, frame, vehicle),
                    z_planned_end=_chained_local(q_int[-1], frame, vehicle),
                )
                t = float(tt[-1])
                if dec.kind != "hold":  # the robot left the plan being driven
                    reference = None
                    escaped = escaped or dec.kind == "escape"
                continue
            hold_c = hold["clearance"]
            # falls through to previous_plan / hold_unsafe below
        else:  # the escape library after a hold test (before issue 14), or escape=False
            # with the escape fallback, holding counts as safe only over the escape horizon: a
            # hold that is safe for one step but not for the next wastes the step an escape needs
            look = span * (escape_horizon if escape else 1)
            hold_c = hold_clearance(q, measured, frame, vehicle, look, mirrored)
            hold_safe = hold_c >= HOLD_CLEARANCE
            if chart_error is not None and (hold_safe or not escape):
                fallbacks.append(
                    FallbackRecord(
                        t, "abort", t_end, not hold_safe, f"cannot re-plan: {chart_error}"
                    )
                )
                arrived = False
                break
            if hold_safe and escaped and q[3] != 0.0:
                # after an escape the wheels may be at full lock, from where no chained-form plan
                # keeps |phi| <= phi_max: straighten them in place (x, y, theta held; phidot = u2)
                rate = (
                    vehicle.max_steer_rate
                    if vehicle.max_steer_rate is not None
                    else 2.0 * vehicle.max_steer / sample_period
                )
                tt = _times(t, t + span, dt)
                phi = np.sign(q[3]) * np.maximum(abs(q[3]) - rate * (tt - t), 0.0)
                qs = np.tile(q, (tt.size, 1))
                qs[:, 3] = phi
                us = np.zeros((tt.size, 2))
                us[:, 1] = np.where(phi != 0.0, -np.sign(q[3]) * rate, 0.0)
                fallbacks.append(
                    FallbackRecord(
                        t,
                        "straighten",
                        t_end + span,
                        False,
                        f"hold {span:.3g} s, steering {q[3]:.3g} rad -> {phi[-1]:.3g} rad at "
                        f"{rate:.3g} rad/s",
                    )
                )
                q = executed(
                    "straighten", t, t + span, tt, qs, us,
                    z_start=_chained_local(q, frame, vehicle),
                )
                reference = None  # the steering moved off the plan: the next plan starts afresh
                t_end += span
                t = t + span
                continue
            if hold_safe:
                fallbacks.append(
                    FallbackRecord(t, "hold", t_end + span, False, f"hold {span:.3g} s")
                )
                t_end += span
                tt = _times(t, t + span, dt)
                q = executed(
                    "hold", t, t + span, tt, np.tile(q, (tt.size, 1)), np.zeros((tt.size, 2))
                )
                t = t + span
                continue
            if escape:
                world_obs = _world_obstacles(measured, frame)
                esc = choose_escape(
                    q,
                    world_obs,
                    vehicle,
                    span,
                    goal=(goal.x, goal.y),
                    region=region,
                    horizon_steps=escape_horizon,
                    mirrored=mirrored,
                )
                best = esc.chosen
                if not esc.unsafe or best.clearance_step >= prev_c:
                    detail = (
                        f"{best.primitive.name}: predicted clearance {best.clearance:.3g} m over "
                        f"{esc.horizon:.3g} s ({best.clearance_step:.3g} m over the step), "
                        f"{hold_c:.3g} m holding"
                        + ("" if last is None else f", {prev_c:.3g} m on the previous plan")
                        + ("" if chart_error is None else f"; {chart_error}")
                    )
                    fallbacks.append(
                        FallbackRecord(
                            t, "escape", t_end + span, esc.unsafe, detail, esc.to_dict()
                        )
                    )
                    t_end += span
                    tt = _times(t, t + span, dt)
                    q_int, u_int = drive_primitive(
                        vehicle, q, tt, best.primitive, esc.steer_rate, max_step=sample_period
                    )
                    q = executed(
                        "escape", t, t + span, tt, q_int, u_int,
                        z_start=_chained_local(q, frame, vehicle),
                        z_planned_end=_chained_local(
                            np.asarray(best.end_state), frame, vehicle
                        ),
                    )
                    t = t + span
                    escaped = True
                    reference = None  # off the plan being driven
                    continue
        if prev_c > hold_c:
            plan_p, alpha = last  # type: ignore[misc]
            fallbacks.append(
                FallbackRecord(
                    t,
                    "previous_plan",
                    t_end,
                    True,
                    f"no verified plan; predicted clearance {prev_c:.3g} m driving on, "
                    f"{hold_c:.3g} m holding",
                )
            )
            tt = _times(t, step_end, dt)
            q_int = integrate_inputs(
                vehicle, q, tt, plan_p.input_function(alpha), max_step=sample_period
            )
            tt, q_int = until_change(t, measured, measured_idx, tt, q_int)
            step_end = float(tt[-1])
            q = executed(
                "previous_plan", t, step_end, tt, q_int, plan_p.inputs(tt, alpha),
                z_start=_chained_local(q, frame, vehicle),
                z_planned_end=_z4(plan_p.chained(step_end, alpha)),
            )
            t = step_end
            continue
        detail = f"no verified plan; predicted clearance {hold_c:.3g} m holding" + (
            "" if last is None else f", {prev_c:.3g} m driving on the previous plan"
        )
        tt = _times(t, t + span, dt)
        tt, held = until_change(t, measured, measured_idx, tt, np.tile(q, (tt.size, 1)))
        t_end += float(tt[-1]) - t
        fallbacks.append(FallbackRecord(t, "hold_unsafe", t_end, True, detail))
        q = executed("hold_unsafe", t, float(tt[-1]), tt, held, np.zeros((tt.size, 2)))
        t = float(tt[-1])

    traj = _concat(pieces, q, t)
    clear = clearance(traj, obstacles, vehicle)
    min_clear = min(clear) if clear else math.inf
    end = np.array([traj["x"][-1], traj["y"][-1], traj["theta"][-1]])
    return ReplanRun(
        solver=solver,
        frame=frame0,
        replans=tuple(replans),
        fallbacks=tuple(fallbacks),
        trajectory=traj,
        min_clearance=float(min_clear),
        clearance_by_obstacle=tuple(clear),
        collision=bool(min_clear < 0.0),
        arrived=arrived,
        t_arrival_planned=t_planned,
        t_arrival=t_end,
        end_error=float(math.hypot(end[0] - goal.x, end[1] - goal.y)),
        end_heading_error=float(abs(wrap_angle(end[2] - goal.theta))),
        max_abs_phi=float(np.max(np.abs(traj["phi"]))),
        max_deviation=max_dev,
        max_abs_u2=float(np.max(np.abs(traj["u2"]))),
        verifier_disagreements=sum(1 for r in replans if r.verifier_disagrees),
        steps=tuple(steps),
        pieces=tuple(pieces),
        extras={
            "final_frame": frame,
            "escapes": sum(1 for f in fallbacks if f.kind == "escape"),
            "change_replans": tuple(change_cuts),
        },
    )


Z4 = tuple[float, float, float, float]


def _world_obstacles(measured: Sequence[MeasuredObstacle], frame: LegFrame) -> list:
    """The measured obstacles in world coordinates (the fallbacks work in the world)."""
    return [
        PredictedObstacle(
            tuple(float(v) for v in frame.points_to_world(m.center)),  # type: ignore[arg-type]
            tuple(float(v) for v in frame.vectors_to_world(m.velocity)),  # type: ignore[arg-type]
            m.radius,
        )
        for m in measured
    ]


def _z4(values: ArrayLike) -> Z4:
    """Four floats of a chained state as a plain tuple (for the records)."""
    a, b, c, d = (float(v) for v in np.asarray(values, dtype=float))
    return a, b, c, d


def _chained_local(q: FloatArray, frame: LegFrame, vehicle: Vehicle) -> Z4:
    """Chained state in the frame; NaN outside its chart (possible after an escape)."""
    try:
        z = state_to_chained(frame.states_to_local(q), vehicle.wheelbase)
    except SingularityError:
        return (math.nan,) * 4
    return _z4(z)


def _record(
    t: float,
    arrival: float,
    res: SolverResult,
    problem: TrajectoryProblem,
    check: Verification | None,
    purpose: str,
    sensed: tuple[int, ...] = (),
) -> ReplanRecord:
    side = res.details.get("side")
    if side is None and res.alpha is not None:
        side = "low" if res.alpha < problem.alpha_star else "high"
    return ReplanRecord(
        t=t,
        t_arrival=arrival,
        status=res.status.value,
        a6=res.a6,
        alpha=res.alpha,
        objective=res.objective,
        lower_bound=res.lower_bound,
        solve_time_s=res.solve_time_s,
        build_time_s=res.build_time_s,
        problem_time_s=problem.build_time_s,
        verified=None if check is None else check.ok,
        verifier_disagrees=bool(res.ok and check is not None and not check.ok),
        min_margin=None if check is None else check.min_margin,
        side=side if res.alpha is not None else None,
        driven=False,
        purpose=purpose,
        message=res.message,
        sensed=sensed,
        coefficients=res.coefficients,
    )


def _driven(rec: ReplanRecord) -> ReplanRecord:
    return dataclasses.replace(rec, driven=True)


def _concat(pieces, q_last: FloatArray, t_last: float) -> dict[str, FloatArray]:
    if not pieces:
        tt = np.array([t_last])
        qs = q_last[None, :]
        us = np.zeros((1, 2))
    else:
        ts, qs_, us_ = [], [], []
        for k, (tt, qq, uu) in enumerate(pieces):
            sl = slice(0, None) if k == 0 else slice(1, None)  # shared step ends once
            ts.append(tt[sl])
            qs_.append(qq[sl])
            us_.append(uu[sl])
        tt, qs, us = np.concatenate(ts), np.concatenate(qs_), np.concatenate(us_)
    return {
        "t": tt,
        "x": qs[:, 0],
        "y": qs[:, 1],
        "theta": qs[:, 2],
        "phi": qs[:, 3],
        "u1": us[:, 0],
        "u2": us[:, 1],
    }


def execute_leg(
    state: ArrayLike,
    t_start: float,
    goal: Pose,
    vehicle: Vehicle,
    *,
    sense: Callable[[float, FloatArray], Sequence[Any]] | None = None,
    duration: float | None = None,
    obstacles: Sequence[Obstacle] = (),
    **kwargs: Any,
) -> dict[str, Any]:
    """One forward leg from ``state`` at ``t_start`` for a patrol simulation (plain data).

    A thin wrapper of :func:`run_replanning` (``kwargs``: ``solver``, ``index``,
    ``sample_period``, ``n_samples``, ``dt``, ``options``, ``max_stretch``, ``max_delay``,
    ``escape``, ``escape_horizon``, ``fallback``, ``fallback_horizon``, ``prediction``,
    ``region``, ``mirrored``, ``goal_steer``,
    ``free_coefficients``, ``replan_objective``, ``t_limit``, ``limits_abort``,
    ``sense_period``, ``change_threshold``) for
    executors such as :func:`coverage_opt.sim.legs.replan_executor`.

    Returns
    -------
    dict
        ``t``, ``states`` (n, 4), ``inputs`` (n, 2) with every step's samples, both of its ends
        included (step boundaries appear twice; ``n = 0`` when the leg ended before its first
        step); ``steps`` (index where each step starts, last entry ``n``); ``reached`` (the
        leg ended at its arrival time, not aborted); ``status``; ``replans``
        (:meth:`ReplanRecord.to_dict` each, with ``sensed``); ``fallbacks`` (``t``, ``kind``,
        ``message``, ``unsafe``, ``t_arrival``, ``data``); ``run`` (the :class:`ReplanRun`).
    """
    t_start = float(t_start)
    run = run_replanning(
        state,
        goal,
        vehicle,
        obstacles,
        t_start=t_start,
        t_arrival=None if duration is None else t_start + float(duration),
        sense=sense,
        **kwargs,
    )
    if run.pieces:
        t = np.concatenate([p[0] for p in run.pieces])
        states = np.concatenate([p[1] for p in run.pieces])
        inputs = np.concatenate([p[2] for p in run.pieces])
        steps = np.cumsum([0] + [p[0].size for p in run.pieces])
    else:  # ended before its first step (an abort on the limits): nothing was driven
        t, states, inputs = np.empty((0,)), np.empty((0, 4)), np.empty((0, 2))
        steps = np.array([0])
    status = run.problem or "reached"
    return {
        "t": t,
        "states": states,
        "inputs": inputs,
        "steps": np.asarray(steps, dtype=np.int64),
        "reached": bool(run.arrived),
        "status": status,
        "replans": [r.to_dict() for r in run.replans],
        "fallbacks": [
            {
                "t": f.t,
                "kind": f.kind,
                "message": f.detail,
                "unsafe": f.unsafe,
                "t_arrival": f.t_arrival,
                "data": f.data,
            }
            for f in run.fallbacks
        ],
        "run": run,
    }
