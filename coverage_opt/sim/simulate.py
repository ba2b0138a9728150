"""Closed-loop patrol simulation: region -> cover -> patrol -> re-planned legs -> metrics.

The seed's patrolling control problem, put together from the stages:

1. cover the region with disks of radius ``R_c`` (:func:`coverage_opt.cover.modes.cover_region`);
2. order the centres into a patrol (:func:`coverage_opt.patrol.path.plan_patrol`): the waypoints;
3. drive one leg per consecutive pair of waypoints (from the robot's start pose to the first
   waypoint first). Each leg is executed by the issue-6 re-planning loop
   (:func:`coverage_opt.trajectory.replan.execute_leg`): every ``Ts`` the planner measures the
   obstacles it can sense, re-plans from the current state with the chosen ``a6`` solver and
   the robot executes the inputs through the integrated model (12);
4. measure the run independently (:mod:`coverage_opt.sim.metrics`): collisions (true constraint (2)
   on the guide point, densely), clearance, coverage over time (eq. (1) corrected), time to
   full coverage, lengths, planning time against simulated time.

**Sensing (Assumption 3).** An obstacle is known only while its centre is within ``R_m`` of the
guide point (:class:`coverage_opt.sim.world.Sensor`); the planner gets its current centre and
velocity (optionally noisy) and predicts at constant velocity. Obstacles move by their *true*
piecewise-constant schedules (explicit ``[[obstacles]]`` and seeded random movers).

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

**Fallback and skip policy.** Inside a leg the re-planning loop applies its own documented
fallback when no feasible ``a6`` exists (see :mod:`coverage_opt.trajectory.replan`), including
the escape manoeuvre (:mod:`coverage_opt.trajectory.escape`) when an obstacle would hit the
held robot; the escape stays inside the region ``Omega`` when it can. After an escape the leg
is re-planned from the new state (in a new leg frame if the robot left the old one's chart);
a leg that cannot be re-planned at all ends there, and the route continues from the current
pose (turning legs of :func:`approach_poses` as for any start). A leg that
ends without reaching its waypoint (blocked for longer than the loop allows) leaves the robot
where it stopped; the waypoint is **skipped** and queued for a **revisit** after the rest of
the route (at most ``max_revisits`` attempts per waypoint), and the robot continues with the
next waypoint from where it is. On a revisit the loop may hold up to ``revisit_delay`` seconds
(while holding is safe) for the blocking obstacle to move away. Skipped waypoints that are never
reached are reported. The run also stops at ``max_time``.

**Replay.** The result holds the scenario, the seed, every obstacle's schedule, the waypoints,
each re-plan (time, sensed obstacles, status, ``a6``, objective, times) and the executed states
and inputs. Within one re-planning step the inputs are smooth; at each step boundary the
trajectory holds the instant twice (end of one step, start of the next, with each side's
inputs) so that integrating the exported inputs step by step reproduces the exported states.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.sim.world import Measurement, Sensor
from coverage_opt.trajectory.obstacles import Obstacle
from coverage_opt.types import FloatArray, Pose

__all__ = [
    "SimulationOptions",
    "LegRequest",
    "LegRun",
    "LegRecord",
    "SimulationResult",
    "approach_poses",
    "mirror_states",
    "mirror_inputs",
    "run_patrol",
]

_TWO_PI = 2.0 * math.pi


def _wrap(a: float) -> float:
    return (a + math.pi) % _TWO_PI - math.pi


@dataclass(frozen=True, slots=True)
class SimulationOptions:
    """Knobs of the closed-loop simulation (the ``[simulation]`` scenario table).

    Attributes
    ----------
    dt : float
        Output sample period of the executed trajectory [s].
    max_time : float
        Stop the run at this simulated time [s].
    max_revisits : int
        Attempts to reach a skipped waypoint again after the route (0 = never revisit).
    max_start_offset : float
        Largest heading offset from the direction to the goal a leg may start with [rad];
        larger offsets get turning arcs first.
    max_goal_offset : float
        Largest goal-heading offset from the leg direction [rad]; larger ones are replaced by
        the leg direction.
    turn_radius_factor : float
        Radius of the turning arcs in units of the minimum turning radius.
    reach_tolerance : float
        A waypoint counts as reached when the guide point ends within this distance [m].
    revisit_delay : float
        On a revisit, how long the re-planning loop may hold (wait for the blocking obstacle
        to move away) before giving up [s]; first attempts use the loop's default (the leg's
        duration).
    position_noise, velocity_noise : float
        Standard deviations of the sensor's measurement noise [m], [m/s].
    """

    dt: float = 0.05
    max_time: float = 3600.0
    max_revisits: int = 3
    max_start_offset: float = 1.2
    max_goal_offset: float = 1.2
    turn_radius_factor: float = 3.0
    reach_tolerance: float = 0.05
    revisit_delay: float = 30.0
    position_noise: float = 0.0
    velocity_noise: float = 0.0

    def __post_init__(self) -> None:
        for name in ("dt", "max_time", "turn_radius_factor", "reach_tolerance", "revisit_delay"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v > 0.0):
                raise InvalidParameterError(f"simulation.{name} must be finite and > 0, got {v!r}")
        for name in ("max_start_offset", "max_goal_offset"):
            v = float(getattr(self, name))
            if not (0.0 < v < 0.5 * math.pi):
                raise InvalidParameterError(f"simulation.{name} must lie in (0, pi/2), got {v!r}")
        if isinstance(self.max_revisits, bool) or int(self.max_revisits) != self.max_revisits:
            raise InvalidParameterError(
                f"simulation.max_revisits must be an integer >= 0, got {self.max_revisits!r}"
            )
        if self.max_revisits < 0:
            raise InvalidParameterError(
                f"simulation.max_revisits must be >= 0, got {self.max_revisits}"
            )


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
        Goal guide-point pose (world); the steering angle at the goal is 0.
    reverse : bool
        Always ``False`` for an executor: :func:`run_patrol` mirrors reverse legs
        (:func:`mirror_states`) so that executors only drive forwards.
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
    """

    state: FloatArray
    t_start: float
    goal: Pose
    reverse: bool
    sense: Callable[[float, FloatArray], list[Measurement]]
    duration: float | None = None
    max_delay: float | None = None
    mirrored: bool = False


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
:func:`run_patrol` before they reach the executor)."""


def _mirror_pose(pose: Pose, wheelbase: float) -> Pose:
    m = mirror_states(np.array([pose.x, pose.y, pose.theta, 0.0]), wheelbase)
    return Pose(float(m[0]), float(m[1]), float(m[2]))


def leg_duration(state: FloatArray, goal: Pose, vehicle: Vehicle, index: str = "length") -> float:
    """Duration of a leg [s]: the length of its unconstrained (``a6*``) guide-point path at the
    nominal speed, so that curved legs are not driven faster than straight ones (the default of
    :func:`coverage_opt.motion.leg.plan_leg` divides the straight rear-axle distance by the speed).

    Examples
    --------
    >>> round(leg_duration(np.zeros(4), Pose(10.0, 0.0, 0.0), Vehicle(speed=2.0)), 9)
    5.0
    """
    from coverage_opt.motion.leg import plan_leg

    plan = plan_leg(np.asarray(state, dtype=float), goal, vehicle)
    alpha = plan.optimal_alpha(index)  # type: ignore[arg-type]
    t = np.linspace(plan.t_start, plan.t_arrival, 201)
    xy = plan.guide_points(t, alpha)
    length = float(np.sum(np.hypot(*np.diff(xy, axis=0).T)))
    return max(length, 1e-9) / vehicle.speed


def _execute(
    executor: LegExecutor,
    vehicle: Vehicle,
    q: FloatArray,
    now: float,
    goal: Pose,
    reverse: bool,
    sense: Callable[[float, FloatArray], list[Measurement]],
    index: str = "length",
    max_delay: float | None = None,
) -> LegRun:
    """Run one leg; a reverse leg is driven forwards by the mirrored car and mapped back.

    A leg the planner cannot even set up (a heading outside the chained-form chart, a goal
    behind the rear axle: :class:`~coverage_opt.errors.CoverageOptError` from the leg stage)
    is a failed leg (status ``"planning error: ..."``, no motion), handled by the skip policy.
    """
    from coverage_opt.errors import CoverageOptError

    try:
        return _execute_leg(executor, vehicle, q, now, goal, reverse, sense, index, max_delay)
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
) -> LegRun:
    if not reverse:
        duration = leg_duration(q, goal, vehicle, index)
        return executor(LegRequest(q.copy(), now, goal, False, sense, duration, max_delay))
    l = vehicle.wheelbase  # noqa: E741 - the paper's symbol
    mq, mgoal = mirror_states(q, l), _mirror_pose(goal, l)
    run = executor(
        LegRequest(
            mq,
            now,
            mgoal,
            False,
            lambda t, state: sense(t, mirror_states(state, l)),
            leg_duration(mq, mgoal, vehicle, index),
            max_delay,
            mirrored=True,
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


@dataclass(frozen=True, slots=True)
class LegRecord:
    """Bookkeeping of one executed leg of the patrol.

    Attributes
    ----------
    target : int
        Index into the route (the waypoint aimed at); ``-1`` for a turning sub-goal.
    goal : tuple (x, y, theta)
    reverse : bool
    t_start, t_end : float
    reached : bool
    status : str
    replans, fallbacks : int
    sample_range : (int, int)
        Rows of the run's trajectory that belong to the leg.
    """

    target: int
    goal: tuple[float, float, float]
    reverse: bool
    t_start: float
    t_end: float
    reached: bool
    status: str
    replans: int
    fallbacks: int
    sample_range: tuple[int, int]


@dataclass(frozen=True, slots=True, eq=False)  # arrays: compared by identity
class SimulationResult:
    """A finished closed-loop run (see :func:`run_patrol`). All arrays are read-only."""

    t: FloatArray
    states: FloatArray
    inputs: FloatArray
    steps: np.ndarray
    waypoints: FloatArray
    route: np.ndarray
    legs: tuple[LegRecord, ...]
    replans: tuple[dict[str, Any], ...]
    fallbacks: tuple[dict[str, Any], ...]
    visits: tuple[tuple[int, float], ...]
    skipped: tuple[int, ...]
    stopped: str
    wall_s: float
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def duration(self) -> float:
        """Simulated time [s]."""
        return float(self.t[-1] - self.t[0]) if self.t.size else 0.0

    @property
    def planning_time(self) -> float:
        """Total solver + problem-build time over every re-plan [s]."""
        return float(
            sum(r.get("solve_time_s", 0.0) + r.get("build_time_s", 0.0) for r in self.replans)
        )


def run_patrol(
    waypoints: FloatArray,
    gears: Sequence[int],
    start: FloatArray,
    vehicle: Vehicle,
    obstacles: Sequence[Obstacle],
    sensor: Sensor,
    executor: LegExecutor,
    options: SimulationOptions,
    rng: np.random.Generator | None = None,
    index: str = "length",
) -> SimulationResult:
    """Drive the patrol route with the given leg executor (the patrol-level loop).

    Parameters
    ----------
    waypoints : array_like, shape (M, 3)
        The route's poses ``x, y, theta`` [m, m, rad] (the patrol's driven sequence).
    gears : sequence of int, shape (M - 1,)
        ``+1`` forward, ``-1`` reverse for each route leg.
    start : array_like, shape (4,)
        Initial state ``(x, y, theta, phi)``.
    vehicle : Vehicle
    obstacles : sequence of Obstacle
        True obstacles.
    sensor : Sensor
    executor : callable
        Executes one :class:`LegRequest` (the issue-6 re-planning loop, see
        :func:`replan_executor`).
    options : SimulationOptions
    rng : numpy.random.Generator, optional
        Measurement noise source (needed when the options ask for noise).
    index : {"length", "curvature"}
        Performance index (for the leg durations, :func:`leg_duration`).

    Returns
    -------
    SimulationResult
    """
    t0_wall = time.perf_counter()
    wps = np.asarray(waypoints, dtype=float)
    if wps.ndim != 2 or wps.shape[1] != 3 or wps.shape[0] < 1:
        raise InvalidParameterError(f"waypoints must have shape (M, 3), got {wps.shape}")
    gears = [int(g) for g in gears]
    if len(gears) != wps.shape[0] - 1:
        raise InvalidParameterError(
            f"need one gear per route leg ({wps.shape[0] - 1}), got {len(gears)}"
        )
    q = np.asarray(start, dtype=float).copy()
    now = 0.0
    noisy_sensor = Sensor(sensor.radius, options.position_noise, options.velocity_noise)
    if (options.position_noise or options.velocity_noise) and rng is None:
        raise InvalidParameterError("measurement noise needs a numpy.random.Generator")

    def sense(t: float, state: FloatArray) -> list[Measurement]:
        return noisy_sensor.measure(t, (float(state[0]), float(state[1])), obstacles, rng)

    ts: list[FloatArray] = []
    qs: list[FloatArray] = []
    us: list[FloatArray] = []
    step_starts: list[int] = []
    n_rows = 0
    legs: list[LegRecord] = []
    replans: list[dict[str, Any]] = []
    fallbacks: list[dict[str, Any]] = []
    visits: list[tuple[int, float]] = []
    attempts: dict[int, int] = {}
    skipped: list[int] = []
    stopped = "route complete"
    # (route index, reverse) in driving order; revisits are appended at the end
    queue: deque[tuple[int, bool]] = deque(
        (i, i > 0 and gears[i - 1] < 0) for i in range(wps.shape[0])
    )
    while queue:
        if now >= options.max_time:
            stopped = "time limit"
            break
        target, reverse = queue.popleft()
        goal = Pose(*wps[target])
        if math.hypot(goal.x - q[0], goal.y - q[1]) <= options.reach_tolerance:
            visits.append((target, now))
            continue
        reached = True
        for sub_goal, sub_reverse in approach_poses(q, goal, vehicle, options, reverse):
            is_target = sub_goal.x == goal.x and sub_goal.y == goal.y
            delay = options.revisit_delay if attempts.get(target, 0) > 0 else None
            run = _execute(executor, vehicle, q, now, sub_goal, sub_reverse, sense, index, delay)
            first = n_rows
            if run.t.size:
                ts.append(run.t)
                qs.append(run.states)
                us.append(run.inputs)
                step_starts.extend(int(s) + n_rows for s in run.steps[:-1])
                n_rows += run.t.size
                q = run.states[-1].copy()
                now = float(run.t[-1])
            tag = target if is_target else -1
            replans.extend(dict(r, leg=len(legs), target=tag) for r in run.replans)
            fallbacks.extend(dict(f, leg=len(legs), target=tag) for f in run.fallbacks)
            ok = run.reached and (
                math.hypot(sub_goal.x - q[0], sub_goal.y - q[1]) <= options.reach_tolerance
            )
            legs.append(
                LegRecord(
                    target=tag,
                    goal=(sub_goal.x, sub_goal.y, sub_goal.theta),
                    reverse=sub_reverse,
                    t_start=float(run.t[0]) if run.t.size else now,
                    t_end=now,
                    reached=ok,
                    status=run.status,
                    replans=len(run.replans),
                    fallbacks=len(run.fallbacks),
                    sample_range=(first, n_rows),
                )
            )
            if not ok:
                reached = False
                break
            if now >= options.max_time:
                break
        if reached:
            visits.append((target, now))
        else:
            attempts[target] = attempts.get(target, 0) + 1
            if attempts[target] <= options.max_revisits:
                queue.append((target, False))
            else:
                skipped.append(target)
    if stopped == "time limit":
        skipped.extend(tq for tq, _ in queue if tq not in {v for v, _ in visits})
    visited_targets = {v for v, _ in visits}
    skipped = [s for s in dict.fromkeys(skipped) if s not in visited_targets]
    t_all = np.concatenate(ts) if ts else np.array([now])
    q_all = np.concatenate(qs) if qs else q[None, :]
    u_all = np.concatenate(us) if us else np.zeros((1, 2))
    steps = np.array((step_starts or [0]) + [t_all.size], dtype=int)
    for arr in (t_all, q_all, u_all, steps):
        arr.flags.writeable = False
    return SimulationResult(
        t=t_all,
        states=q_all,
        inputs=u_all,
        steps=steps,
        waypoints=wps,
        route=np.arange(wps.shape[0]),
        legs=tuple(legs),
        replans=tuple(replans),
        fallbacks=tuple(fallbacks),
        visits=tuple(visits),
        skipped=tuple(skipped),
        stopped=stopped,
        wall_s=time.perf_counter() - t0_wall,
    )


# --------------------------------------------------------------------------------------------
# the full simulation: region -> cover -> patrol -> legs -> metrics


@dataclass(frozen=True, slots=True)
class PatrolConfig:
    """Everything a closed-loop patrol run needs (built from a patrol scenario).

    Attributes
    ----------
    name : str
    region : Region
        The region ``Omega`` (:class:`coverage_opt.cover.region.Region`).
    coverage_radius : float
        ``R_c`` [m].
    cover_mode : {"paper", "certified", "min"}
    patrol_mode : {"complete", "paper"}
    closed : bool
        Return to the start at the end.
    vehicle : Vehicle
    start : Pose or None
        Robot start pose (guide point); ``None`` = the patrol's first waypoint.
    sensing_radius : float
        ``R_m`` [m] (``inf`` = every obstacle known).
    index : {"length", "curvature"}
        Performance index of ``a6``.
    sample_period : float
        Re-planning period ``Ts`` [s].
    samples : int
        Constraint samples per plan.
    solver : str
        ``"interval"``, ``"ipopt"`` or ``"socp"``.
    obstacles : tuple of Obstacle
        Explicit obstacles.
    random_obstacles : RandomObstacleSpec or None
        Random movers, drawn from the run's seed.
    seed : int
        Seed of the random movers and of the measurement noise.
    options : SimulationOptions
    """

    name: str
    region: Any
    coverage_radius: float
    vehicle: Vehicle = field(default_factory=Vehicle)
    cover_mode: str = "certified"
    patrol_mode: str = "complete"
    closed: bool = False
    start: Pose | None = None
    sensing_radius: float = math.inf
    index: str = "length"
    sample_period: float = 0.5
    samples: int = 200
    solver: str = "interval"
    obstacles: tuple[Obstacle, ...] = ()
    random_obstacles: Any = None
    seed: int = 0
    options: SimulationOptions = field(default_factory=SimulationOptions)


@dataclass(frozen=True, slots=True, eq=False)  # arrays: compared by identity
class PatrolRun:
    """A simulated patrol with its inputs, the executed run and its metrics.

    Attributes
    ----------
    config : PatrolConfig
        The configuration actually run (solver and seed overrides applied).
    cover : DiskCover
    patrol : PatrolPath
    obstacles : tuple of Obstacle
        Every obstacle of the world (explicit, then random), with its true schedule.
    start : numpy.ndarray, shape (4,)
        Initial state.
    result : SimulationResult
    clearance : ClearanceReport
    coverage_t, coverage_fraction : numpy.ndarray
        Covered fraction of the region against time (shapely buffers, see
        :func:`coverage_opt.sim.metrics.coverage_timeline`).
    time_to_full : float or None
        First time the executed path covers the region exactly (certificate), ``None`` if never.
    final_coverage_radius : float
        Exact coverage radius of the region by the whole executed path [m].
    metrics : dict
        Summary numbers (see :func:`simulate`).
    """

    config: PatrolConfig
    cover: Any
    patrol: Any
    obstacles: tuple[Obstacle, ...]
    start: FloatArray
    result: SimulationResult
    clearance: Any
    coverage_t: FloatArray
    coverage_fraction: FloatArray
    time_to_full: float | None
    final_coverage_radius: float
    metrics: dict[str, Any]


def _percentile(values: Sequence[float], q: float) -> float | None:
    return float(np.percentile(values, q)) if len(values) else None


def simulate(
    config: PatrolConfig,
    *,
    solver: str | None = None,
    seed: int | None = None,
    executor: LegExecutor | None = None,
) -> PatrolRun:
    """Run the closed-loop patrol of a configuration and measure it.

    Parameters
    ----------
    config : PatrolConfig
    solver : str, optional
        Overrides ``config.solver``.
    seed : int, optional
        Overrides ``config.seed`` (random movers and noise).
    executor : callable, optional
        Leg executor; default the issue-6 re-planning loop with the configured solver
        (:func:`replan_executor`).

    Returns
    -------
    PatrolRun
        ``metrics`` holds: ``collisions`` (number of intervals with constraint (2) violated),
        ``collision``, ``collision_time_s``, ``min_clearance`` [m] and its time,
        ``final_coverage`` (fraction, buffers), ``coverage_complete`` (exact certificate of the
        executed path), ``time_to_full_coverage`` [s], ``final_coverage_radius`` [m],
        ``patrol_length`` (planned) and ``path_length`` (executed guide point) [m],
        ``duration_s`` (simulated), ``waypoints``, ``visited``, ``skipped``, ``legs``,
        ``replans``, ``planning_time_s`` (total, build + solve), ``replan_time_median_s``,
        ``replan_time_p95_s``, ``replan_time_max_s``, ``real_time_factor`` (planning time /
        simulated time: below 1 the planner keeps up), ``max_replan_over_ts``, ``fallbacks``
        (count and by kind), ``unsafe_fallbacks`` (the loop drove or held without a verified
        safe plan: its ``unsafe`` flag, aborts not counted), ``statuses`` (re-plan statuses),
        ``wall_s``.
    """
    from coverage_opt.cover.certificate import coverage_radius
    from coverage_opt.cover.modes import cover_region
    from coverage_opt.patrol.path import plan_patrol
    from coverage_opt.sim.metrics import clearance_check, coverage_complete_time, coverage_timeline
    from coverage_opt.sim.metrics import path_length as polyline_length
    from coverage_opt.sim.world import random_obstacles

    t_wall = time.perf_counter()
    from dataclasses import replace

    config = replace(
        config,
        solver=config.solver if solver is None else solver,
        seed=config.seed if seed is None else int(seed),
    )
    opts = config.options
    region = config.region
    cover = cover_region(region, config.coverage_radius, config.cover_mode)
    patrol = plan_patrol(
        cover, config.start, config.patrol_mode, config.closed, wheelbase=config.vehicle.wheelbase
    )
    poses = np.asarray(patrol.poses, dtype=float)
    start_pose = config.start if config.start is not None else Pose(*poses[0])
    start = np.array([start_pose.x, start_pose.y, start_pose.theta, 0.0])

    world_rng, noise_rng = np.random.default_rng(config.seed).spawn(2)
    obstacles = tuple(config.obstacles)
    if config.random_obstacles is not None and config.random_obstacles.count > 0:
        estimate = 3.0 * float(patrol.length) / config.vehicle.speed + 120.0
        obstacles += random_obstacles(
            config.random_obstacles,
            region.bounds,
            min(opts.max_time, estimate),
            world_rng,
            start=(start_pose.x, start_pose.y),
        )
    sensor = Sensor(config.sensing_radius)
    if executor is None:
        executor = replan_executor(config, obstacles)
    result = run_patrol(
        poses,
        patrol.gears,
        start,
        config.vehicle,
        obstacles,
        sensor,
        executor,
        opts,
        rng=noise_rng,
        index=config.index,
    )
    xy = np.asarray(result.states[:, :2])
    clearance = clearance_check(result.t, xy, obstacles, config.vehicle.radius)
    cov_t, cov_f = coverage_timeline(region.polygon, result.t, xy, config.coverage_radius)
    full_t, final_r = coverage_complete_time(
        result.t, xy, config.coverage_radius, lambda pts: coverage_radius(region, pts)[0]
    )
    solve_times = [r.get("solve_time_s", 0.0) + r.get("build_time_s", 0.0) for r in result.replans]
    duration = result.duration
    fb_kinds: dict[str, int] = {}
    for f in result.fallbacks:
        fb_kinds[str(f.get("kind"))] = fb_kinds.get(str(f.get("kind")), 0) + 1
    statuses: dict[str, int] = {}
    for r in result.replans:
        statuses[str(r.get("status"))] = statuses.get(str(r.get("status")), 0) + 1
    visited = {v for v, _ in result.visits}
    metrics = {
        "name": config.name,
        "solver": config.solver,
        "seed": config.seed,
        "cover_mode": config.cover_mode,
        "patrol_mode": config.patrol_mode,
        "centers": int(cover.count),
        "obstacles": len(obstacles),
        "collisions": clearance.collisions,
        "collision": clearance.collision,
        "collision_time_s": clearance.collision_time,
        "min_clearance": clearance.min_clearance if obstacles else None,
        "min_clearance_time": clearance.min_time if obstacles else None,
        "final_coverage": float(cov_f[-1]),
        "coverage_complete": full_t is not None,
        "time_to_full_coverage": full_t,
        "final_coverage_radius": final_r,
        "patrol_length": float(patrol.length),
        "path_length": polyline_length(_unique_rows(xy)),
        "duration_s": duration,
        "waypoints": int(poses.shape[0]),
        "visited": len(visited),
        "skipped": len(result.skipped),
        "skipped_waypoints": list(result.skipped),
        "legs": len(result.legs),
        "replans": len(result.replans),
        "planning_time_s": float(sum(solve_times)),
        "replan_time_median_s": _percentile(solve_times, 50),
        "replan_time_p95_s": _percentile(solve_times, 95),
        "replan_time_max_s": max(solve_times) if solve_times else None,
        "real_time_factor": float(sum(solve_times)) / duration if duration > 0 else None,
        "max_replan_over_ts": (max(solve_times) / config.sample_period) if solve_times else None,
        "fallbacks": len(result.fallbacks),
        "unsafe_fallbacks": sum(
            1 for f in result.fallbacks if f.get("unsafe") and f.get("kind") != "abort"
        ),
        "fallback_kinds": fb_kinds,
        "statuses": statuses,
        "stopped": result.stopped,
        "wall_s": time.perf_counter() - t_wall,
    }
    return PatrolRun(
        config=config,
        cover=cover,
        patrol=patrol,
        obstacles=obstacles,
        start=start,
        result=result,
        clearance=clearance,
        coverage_t=cov_t,
        coverage_fraction=cov_f,
        time_to_full=full_t,
        final_coverage_radius=final_r,
        metrics=metrics,
    )


def _unique_rows(xy: FloatArray) -> FloatArray:
    """Drop consecutive duplicate rows (the doubled step-boundary instants)."""
    if xy.shape[0] < 2:
        return xy
    keep = np.ones(xy.shape[0], dtype=bool)
    keep[1:] = np.any(np.diff(xy, axis=0) != 0.0, axis=1)
    return xy[keep]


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


def patrol_config(scenario: Any) -> PatrolConfig:
    """Build the :class:`PatrolConfig` of a patrol scenario (a ``Scenario`` with ``[region]``).

    The region is built here (:class:`coverage_opt.cover.region.Region`), so its geometric
    validation
    errors (self-intersection, zero area, ...) name the scenario's ``[region]`` table.

    Raises
    ------
    ScenarioError
        The scenario has no ``[region]`` (not a patrol scenario), or its region is invalid.
    """
    from pathlib import Path

    from coverage_opt.errors import CoverageOptError, ScenarioError
    from coverage_opt.sim.world import RandomObstacleSpec

    if getattr(scenario, "region", None) is None:
        raise ScenarioError(
            f"scenario {scenario.name!r} has no [region] table: simulate needs a patrol scenario"
        )
    spec = scenario.region
    try:
        from coverage_opt.cover.region import Region, load_region

        if spec.geojson is not None:
            gpath = Path(spec.geojson)
            if not gpath.is_absolute() and scenario.source:
                gpath = Path(scenario.source).parent / gpath
            region = load_region(gpath)
        else:
            import shapely

            region = Region(shapely.Polygon(spec.polygon, [list(h) for h in spec.holes]))
    except ScenarioError:
        raise
    except CoverageOptError as exc:
        raise ScenarioError(f"region: {exc}") from exc
    random_spec = None
    seed = 0
    if scenario.random_obstacles is not None:
        r = dict(scenario.random_obstacles)
        seed = int(r.pop("seed"))
        try:
            random_spec = RandomObstacleSpec(**r)
        except CoverageOptError as exc:
            raise ScenarioError(f"obstacles.random: {exc}") from exc
    try:
        options = SimulationOptions(**scenario.simulation)
    except CoverageOptError as exc:
        raise ScenarioError(f"simulation: {exc}") from exc
    planner = scenario.planner
    return PatrolConfig(
        name=scenario.name,
        region=region,
        coverage_radius=scenario.coverage.radius,
        vehicle=scenario.vehicle,
        cover_mode=scenario.coverage.mode,
        patrol_mode=scenario.patrol.mode,
        closed=scenario.patrol.closed,
        start=scenario.start,
        sensing_radius=scenario.sensing_radius,
        index=planner.index,
        sample_period=planner.sample_period,
        samples=planner.samples,
        solver=planner.solver,
        obstacles=tuple(scenario.obstacles),
        random_obstacles=random_spec,
        seed=seed,
        options=options,
    )
