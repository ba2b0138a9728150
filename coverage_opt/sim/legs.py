"""The leg level of the patrol loop: leg geometry and the leg executor interface.

**Leg geometry.** A chained-form leg needs both end headings within ``(-pi/2, pi/2)`` of the leg
direction. Patrol legs satisfy this by construction (bisector headings). Legs that start
elsewhere (after a skip, or from the start pose) are prepared by :func:`approach_poses`: when
the direct leg's start or goal heading is more than ``max_start_offset`` / ``max_goal_offset``
off the leg direction, the robot follows the shortest Dubins path of radius
``turn_radius_factor * l / tan(phi_max)`` instead, cut into arcs of at most ``pi/3`` and straight
pieces (:mod:`coverage_opt.motion.dubins`). Each leg's duration is its ``a6*`` path length at the
nominal speed (:func:`leg_duration`). Patrol legs marked *reverse* (out of a leaf) are driven
backwards through the mirror symmetry of model (12) (:func:`mirror_states`): heading ``theta + pi``,
steering ``-phi``, inputs ``-u``, guide point reflected through the rear axle; the rear-axle
path, on which the planner's clearance margin is written, is the same.

**Executor interface.** The patrol loop (:func:`coverage_opt.sim.patrol_loop.run_patrol`) hands
each leg to a :data:`LegExecutor` as a :class:`LegRequest` and gets a :class:`LegRun` back;
:func:`execute` mirrors reverse legs so that executors only drive forwards and turns a leg the
planner cannot set up into a failed leg. :func:`replan_executor` is the executor backed by the
issue-6 re-planning loop (:func:`coverage_opt.trajectory.replan.execute_leg`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from coverage_opt.motion.timing import rate_slowdown
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.sim.config import PatrolConfig, SimulationOptions
from coverage_opt.sim.world import Measurement
from coverage_opt.trajectory.obstacles import Obstacle
from coverage_opt.types import FloatArray, Pose

__all__ = [
    "mirror_states",
    "mirror_inputs",
    "approach_poses",
    "LegRequest",
    "LegRun",
    "LegExecutor",
    "leg_duration",
    "execute",
    "replan_executor",
]

_TWO_PI = 2.0 * math.pi


def _wrap(a: float) -> float:
    return (a + math.pi) % _TWO_PI - math.pi


# --------------------------------------------------------------------------------------------
# leg geometry


def mirror_states(q: FloatArray, wheelbase: float) -> FloatArray:
    """Map guide-point states to the mirrored car that drives the same rear-axle path forwards.

    ``theta' = theta + pi``, ``phi' = -phi``, guide point ``G' = G - l (cos theta, sin theta)``
    (reflected through the rear axle). The map is an involution.

    Examples
    --------
    >>> q = np.array([1.0, 2.0, 0.3, 0.1])
    >>> np.allclose(mirror_states(mirror_states(q, 1.0), 1.0), q)
    True
    """
    q = np.asarray(q, dtype=float)
    out = q.copy()
    th = q[..., 2]
    out[..., 0] = q[..., 0] - wheelbase * np.cos(th)
    out[..., 1] = q[..., 1] - wheelbase * np.sin(th)
    out[..., 2] = (th + 2.0 * math.pi) % _TWO_PI - math.pi  # theta + pi, wrapped
    out[..., 3] = -q[..., 3]
    return out


def mirror_inputs(u: FloatArray) -> FloatArray:
    """Inputs of the mirrored car: ``u' = -u`` (an involution)."""
    return -np.asarray(u, dtype=float)


def approach_poses(
    state: FloatArray,
    goal: Pose,
    vehicle: Vehicle,
    options: SimulationOptions,
    reverse: bool = False,
) -> list[tuple[Pose, bool]]:
    """Sub-goals that take the robot from ``state`` to ``goal`` with drivable legs.

    Returns ``[(pose, reverse), ...]`` ending with the goal. A *direct* leg is used when the
    direction to the goal is within ``max_start_offset`` of the robot's heading and within
    ``max_goal_offset`` of the goal's heading (for a reverse leg, of the headings turned by pi).
    Otherwise the robot drives forwards along the shortest Dubins path
    (:func:`coverage_opt.motion.dubins.dubins_path`) of radius ``turn_radius_factor * l /
    tan(phi_max)``, cut into arcs of at most pi/3 and straight pieces (every sub-leg then starts
    and ends within pi/6 of its direction); pieces shorter than ``R/2`` are merged into the next
    one when the merged leg still meets the offsets.

    Examples
    --------
    >>> veh, opt = Vehicle(), SimulationOptions()
    >>> [(round(p.x, 3), round(p.y, 3), r) for p, r in approach_poses(
    ...     np.array([0.0, 0.0, 0.0, 0.0]), Pose(5.0, 0.0, 0.0), veh, opt)]
    [(5.0, 0.0, False)]
    >>> len(approach_poses(np.array([0.0, 0.0, math.pi, 0.0]), Pose(5.0, 0.0, 0.0), veh, opt)) > 1
    True
    """
    from coverage_opt.motion.dubins import dubins_path, dubins_waypoints

    x, y, th = float(state[0]), float(state[1]), float(state[2])
    d = math.atan2(goal.y - y, goal.x - x)
    flip = math.pi if reverse else 0.0
    if (
        abs(_wrap(d - th - flip)) <= options.max_start_offset
        and abs(_wrap(d - goal.theta - flip)) <= options.max_goal_offset
    ):
        return [(goal, reverse)]
    radius = options.turn_radius_factor * vehicle.min_turning_radius
    path = dubins_path(Pose(x, y, th), goal, radius)
    poses = dubins_waypoints(path) or [goal]
    poses[-1] = goal  # exactly the goal (the path ends there up to rounding)
    # drop intermediate poses closer than R/2 to the previous kept one when the merged leg is
    # still drivable: very short legs need very large curvature (zero steering at both ends)
    kept: list[Pose] = []
    prev = Pose(x, y, th)
    for i, p in enumerate(poses):
        last = i == len(poses) - 1
        if not last and math.hypot(p.x - prev.x, p.y - prev.y) < 0.5 * radius:
            nxt = poses[i + 1]
            dn = math.atan2(nxt.y - prev.y, nxt.x - prev.x)
            if (
                abs(_wrap(dn - prev.theta)) <= options.max_start_offset
                and abs(_wrap(dn - nxt.theta)) <= options.max_goal_offset
            ):
                continue
        kept.append(p)
        prev = p
    return [(p, False) for p in kept]


# --------------------------------------------------------------------------------------------
# the leg executor interface


@dataclass(frozen=True, slots=True, eq=False)  # arrays: compared by identity
class LegRequest:
    """One leg to execute.

    Attributes
    ----------
    state : numpy.ndarray, shape (4,)
        Current guide-point state ``(x, y, theta, phi)`` (world).
    t_start : float
        Current time [s].
    goal : Pose
        Goal guide-point pose (world).
    reverse : bool
        Always ``False`` for an executor: :func:`~coverage_opt.sim.patrol_loop.run_patrol`
        mirrors reverse legs (:func:`mirror_states`) so that executors only drive forwards.
    sense : callable
        ``sense(t, state) -> list[Measurement]``: what the robot knows at time ``t``.
    duration : float or None
        Leg duration ``T`` [s] (:func:`leg_duration`); ``None`` = the executor's default.
    max_delay : float or None
        Largest delay of the arrival the executor's fallbacks may add (holding while the leg
        is blocked) before giving up [s]; ``None`` = the executor's default.
    mirrored : bool
        ``state`` and ``goal`` are those of the mirrored car of a reverse leg
        (:func:`mirror_states`): the real body disk is centred on the reflection of the
        request's guide point through the rear axle (for the executor's own clearance
        predictions, e.g. the escape fallback).
    goal_steer : float
        Steering angle required at the goal [rad] (the waypoint state's; 0 with the paper's
        waypoints); already mirrored (``-phi``) for a mirrored request.
    """

    state: FloatArray
    t_start: float
    goal: Pose
    reverse: bool
    sense: Callable[[float, FloatArray], list[Measurement]]
    duration: float | None = None
    max_delay: float | None = None
    mirrored: bool = False
    goal_steer: float = 0.0


@dataclass(frozen=True, slots=True, eq=False)  # arrays: compared by identity
class LegRun:
    """An executed leg.

    Attributes
    ----------
    t : numpy.ndarray, shape (n,)
        Sample times [s]; each re-planning step's samples include both of its end instants,
        so a step boundary appears twice (end of one step, start of the next: same state, the
        inputs of each side).
    states : numpy.ndarray, shape (n, 4)
        Executed guide-point states (integrated model (12)).
    inputs : numpy.ndarray, shape (n, 2)
        Inputs ``(u1, u2)`` applied at those instants [rad/s].
    steps : numpy.ndarray of int, shape (S + 1,)
        Row where each re-planning step starts (last entry = n): step ``k`` is rows
        ``steps[k]:steps[k + 1]``.
    reached : bool
        Whether the leg ended at its goal.
    status : str
    replans : list of dict
        One per plan: ``t``, ``status``, ``a6``, ``objective``, ``lower_bound``,
        ``solve_time_s``, ``build_time_s``, ``sensed`` (obstacle indices).
    fallbacks : list of dict
        ``t``, ``kind``, ``message``.
    """

    t: FloatArray
    states: FloatArray
    inputs: FloatArray
    steps: np.ndarray
    reached: bool
    status: str
    replans: list[dict[str, Any]]
    fallbacks: list[dict[str, Any]]


LegExecutor = Callable[[LegRequest], LegRun]
"""Executes one forward leg (``request.reverse`` is always False: reverse legs are mirrored by
:func:`~coverage_opt.sim.patrol_loop.run_patrol` before they reach the executor)."""


def _mirror_pose(pose: Pose, wheelbase: float) -> Pose:
    m = mirror_states(np.array([pose.x, pose.y, pose.theta, 0.0]), wheelbase)
    return Pose(float(m[0]), float(m[1]), float(m[2]))


def leg_duration(
    state: FloatArray,
    goal: Pose,
    vehicle: Vehicle,
    index: str = "length",
    goal_steer: float = 0.0,
) -> float:
    """Duration of a leg [s]: the length of its unconstrained (``a6*``) guide-point path at the
    nominal speed, so that curved legs are not driven faster than straight ones (the default of
    :func:`coverage_opt.motion.leg.plan_leg` divides the straight rear-axle distance by the
    speed), **slowed down where the steering rate needs it**: ``u2`` of a given path is
    proportional to the speed (``u2 = v1 g(z1)`` in the chained form), so when the ``a6*``
    member's peak ``|u2|`` at the nominal speed exceeds ``RATE_FRACTION max_steer_rate``, the
    leg is driven slower by exactly that ratio (at most ``MAX_SLOWDOWN`` times;
    :mod:`coverage_opt.motion.timing`), as a car slows for a tight turn; its path, and so its
    steering angle, is unchanged. The leg starts at ``state`` (its steering angle included) and
    ends with ``goal_steer`` [rad].

    Examples
    --------
    >>> round(leg_duration(np.zeros(4), Pose(10.0, 0.0, 0.0), Vehicle(speed=2.0)), 9)
    5.0
    """
    from coverage_opt.motion.leg import plan_leg

    plan = plan_leg(np.asarray(state, dtype=float), goal, vehicle, goal_steer=goal_steer)
    alpha = plan.optimal_alpha(index)  # type: ignore[arg-type]
    t = np.linspace(plan.t_start, plan.t_arrival, 201)
    xy = plan.guide_points(t, alpha)
    length = float(np.sum(np.hypot(*np.diff(xy, axis=0).T)))
    nominal = max(length, 1e-9) / vehicle.speed
    limit = vehicle.max_steer_rate
    if limit is None or not math.isfinite(limit):
        return nominal
    # u2 of the default plan (v1 = speed on the rear-axle distance), scaled to the nominal time
    u2 = np.abs(plan.inputs(t, alpha)[:, 1])
    peak = float(np.max(u2)) * (plan.t_arrival - plan.t_start) / nominal
    return nominal * float(rate_slowdown(peak, limit))


def execute(
    executor: LegExecutor,
    vehicle: Vehicle,
    q: FloatArray,
    now: float,
    goal: Pose,
    reverse: bool,
    sense: Callable[[float, FloatArray], list[Measurement]],
    index: str = "length",
    max_delay: float | None = None,
    goal_steer: float = 0.0,
) -> LegRun:
    """Run one leg; a reverse leg is driven forwards by the mirrored car and mapped back.

    ``goal_steer`` is the real car's steering angle at the goal [rad] (the mirrored car's is
    ``-goal_steer``).

    A leg the planner cannot even set up (a heading outside the chained-form chart, a goal
    behind the rear axle: :class:`~coverage_opt.errors.CoverageOptError` from the leg stage)
    is a failed leg (status ``"planning error: ..."``, no motion), handled by the skip policy.
    """
    from coverage_opt.errors import CoverageOptError

    try:
        return _execute_leg(
            executor, vehicle, q, now, goal, reverse, sense, index, max_delay, goal_steer
        )
    except CoverageOptError as exc:
        empty = np.empty((0,))
        return LegRun(
            t=empty,
            states=np.empty((0, 4)),
            inputs=np.empty((0, 2)),
            steps=np.array([0]),
            reached=False,
            status=f"planning error: {' '.join(str(exc).split())}",
            replans=[],
            fallbacks=[
                {
                    "t": now,
                    "kind": "planning_error",
                    "unsafe": False,
                    "detail": " ".join(str(exc).split()),
                }
            ],
        )


def _execute_leg(
    executor: LegExecutor,
    vehicle: Vehicle,
    q: FloatArray,
    now: float,
    goal: Pose,
    reverse: bool,
    sense: Callable[[float, FloatArray], list[Measurement]],
    index: str,
    max_delay: float | None,
    goal_steer: float = 0.0,
) -> LegRun:
    if not reverse:
        duration = leg_duration(q, goal, vehicle, index, goal_steer)
        return executor(
            LegRequest(
                q.copy(), now, goal, False, sense, duration, max_delay, goal_steer=goal_steer
            )
        )
    l = vehicle.wheelbase  # noqa: E741 - the paper's symbol
    mq, mgoal = mirror_states(q, l), _mirror_pose(goal, l)
    run = executor(
        LegRequest(
            mq,
            now,
            mgoal,
            False,
            lambda t, state: sense(t, mirror_states(state, l)),
            leg_duration(mq, mgoal, vehicle, index, -goal_steer),
            max_delay,
            mirrored=True,
            goal_steer=-goal_steer,
        )
    )
    return LegRun(
        t=run.t,
        states=mirror_states(run.states, l),
        inputs=mirror_inputs(run.inputs),
        steps=run.steps,
        reached=run.reached,
        status=run.status,
        replans=[dict(r, reverse=True) for r in run.replans],
        fallbacks=run.fallbacks,
    )


# --------------------------------------------------------------------------------------------
# the executor of the issue-6 re-planning loop


def prediction_error(config: PatrolConfig) -> Any:
    """The safe fallback's prediction error of a configuration
    (:class:`coverage_opt.trajectory.fallback.PredictionError`): the sensor's noise and, from
    the random movers' specification, their rate of velocity changes ``1 / mean_change`` and
    their largest speed (explicit obstacles' schedules are not known to the robot)."""
    from coverage_opt.trajectory.fallback import PredictionError

    opts = config.options
    spec = config.random_obstacles
    rate, vmax = 0.0, 0.0
    if spec is not None and spec.count > 0:
        rate = 0.0 if not math.isfinite(spec.mean_change) else 1.0 / spec.mean_change
        vmax = float(spec.speed[1])
    return PredictionError(opts.position_noise, opts.velocity_noise, rate, vmax)


def replan_executor(config: PatrolConfig, obstacles: Sequence[Obstacle]) -> LegExecutor:
    """The leg executor backed by the issue-6 re-planning loop.

    Each leg is one call of :func:`coverage_opt.trajectory.replan.execute_leg` from the current
    state and time, with the configured solver, index, ``Ts`` and samples, the request's leg
    duration and delay cap, the true obstacles (for the loop's own clearance check) and the
    robot's sensor as the loop's ``sense`` callback (only sensed obstacles, with their noise).
    The loop's fallbacks (stretch, hold, escape, previous plan, abort) are reported as they
    are; the escape fallback keeps the robot inside the region ``Omega`` when it can
    (``region=config.region``) and knows whether the leg is mirrored (``req.mirrored``). The
    patrol loop counts a leg as reached when the loop arrived within the reach tolerance.
    The request's goal steering angle is the loop's ``goal_steer`` (re-plans keep the leg's end
    state); ``config.free_coefficients`` is passed as ``free_coefficients`` when it is not 1.
    """
    from coverage_opt.trajectory.replan import execute_leg
    from coverage_opt.trajectory.solvers import get_solver

    vehicle = config.vehicle
    opts = config.options
    # a solver with a one-time start-up (socp: the cvxpy import, ~0.5-2 s, and a DPP
    # canonicalisation) pays it here, before the first sampling period, not inside a re-plan
    prepare = getattr(get_solver(config.solver), "prepare", None)
    if prepare is not None:
        prepare((0, config.samples, config.samples))

    extra: dict[str, Any] = {}
    if config.free_coefficients != 1:
        extra["free_coefficients"] = config.free_coefficients
    extra["fallback"] = opts.fallback
    extra["prediction"] = prediction_error(config)
    if opts.sense_period > 0.0:
        extra["sense_period"] = float(opts.sense_period)
        extra["change_threshold"] = float(opts.change_threshold)

    def run(req: LegRequest) -> LegRun:
        out = execute_leg(
            np.asarray(req.state, dtype=float),
            float(req.t_start),
            req.goal,
            vehicle,
            sense=req.sense,
            duration=req.duration,
            obstacles=obstacles,
            solver=config.solver,
            index=config.index,
            sample_period=config.sample_period,
            n_samples=config.samples,
            dt=opts.dt,
            max_delay=req.max_delay,
            region=config.region,
            mirrored=req.mirrored,
            goal_steer=float(req.goal_steer),
            **extra,
            t_limit=opts.max_time,  # max_time holds inside a leg too, not only between legs
        )
        return LegRun(
            t=np.asarray(out["t"], dtype=float),
            states=np.asarray(out["states"], dtype=float),
            inputs=np.asarray(out["inputs"], dtype=float),
            steps=np.asarray(out["steps"], dtype=int),
            reached=bool(out["reached"]),
            status=str(out["status"]),
            replans=list(out["replans"]),
            fallbacks=list(out["fallbacks"]),
        )

    return run
