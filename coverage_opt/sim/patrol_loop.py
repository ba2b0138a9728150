"""The patrol-level loop: drive the route leg by leg, with the skip and revisit policy.

:func:`run_patrol` drives the patrol's waypoints in order, each leg through the leg executor
interface of :mod:`coverage_opt.sim.legs` (the legs into each target come from an
:data:`~coverage_opt.sim.approach.Approach`: the route's planned legs with their goal steering
angles, via poses and cusps, or the paper's turning arcs; reverse legs mirrored), with the
robot's sensor as the planner's view of the obstacles, and returns a
:class:`SimulationResult` (executed trajectory, re-plans, fallbacks, one :class:`LegRecord` per
executed leg, visits and skipped waypoints).

**Fallback and skip policy.** Inside a leg the re-planning loop applies its own documented
fallback when no feasible ``a6`` exists (see :mod:`coverage_opt.trajectory.replan`), including
the escape manoeuvre (:mod:`coverage_opt.trajectory.escape`) when an obstacle would hit the
held robot; the escape stays inside the region ``Omega`` when it can. After an escape the leg
is re-planned from the new state (in a new leg frame if the robot left the old one's chart);
a leg that cannot be re-planned at all ends there, and the route continues from the current
pose (the approach joins it to the next target, as for any start). A leg that
ends without reaching its waypoint (blocked for longer than the loop allows) leaves the robot
where it stopped; the waypoint is **skipped** and queued for a **revisit** after the rest of
the route (at most ``max_revisits`` attempts per waypoint), and the robot continues with the
next waypoint from where it is. On a revisit the loop may hold up to ``revisit_delay`` seconds
(while holding is safe) for the blocking obstacle to move away. Skipped waypoints that are never
reached are reported. The run also stops at ``max_time``. A leg counts as reached when it
ends with the guide point within ``reach_tolerance`` of its goal, whatever status its last
re-plan had (an infeasible re-plan at the arrival instant is not a failed leg).

**Re-route at once.** A leg whose plan fails on the limits alone (the re-planning loop's
``"abort"`` with reason ``"limits"``: nothing sensed close, no verified plan however long the
robot would stand) is not held: the loop asks the approach again at once, from where the robot
is, with ``reroute=True`` (the smooth approach then joins the target's planned state by
:func:`coverage_opt.motion.route.connect`), once per attempt at a target; if that fails too the
target is skipped and revisited as above.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.vehicle import Vehicle, guide_to_rear
from coverage_opt.sim.approach import Approach, paper_approach
from coverage_opt.sim.config import SimulationOptions
from coverage_opt.sim.legs import LegExecutor, execute
from coverage_opt.sim.world import Measurement, Sensor
from coverage_opt.trajectory.obstacles import Obstacle
from coverage_opt.types import FloatArray, Pose

__all__ = ["LegRecord", "SimulationResult", "run_patrol"]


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


def turn_guard(m: Measurement, state: FloatArray, vehicle: Vehicle, margin: float) -> float:
    """The turn guard added to a sensed obstacle's radius [m]: ``margin``, but never more than
    half of the robot's current spare distance to it.

    The spare distance is the smaller of the guide point's clearance
    ``|O - O_i| - (r0 + r_i)`` and the planner's rear-axle margin
    ``|p - O_i| - (r_i + r0 + l/2)`` (``p`` from ``state``'s heading, the car the loop plans:
    the mirrored one on a reverse leg). A guard that put the robot *inside* the grown disk
    would make every plan and every fallback motion start in violation (the loop's inherited
    deficit is 1 mm): found in the courtyard, 8 movers, seed 20, where a mover closing in on
    the robot left it inside the 0.1 m guard, no plan verified, the safe fallback ranked every
    motion as violating from the start, and the robot drove its previous plan into the mover.
    Halving the spare distance keeps room for the plan to move away; the guard comes back in
    full once the robot has twice the margin to spare.
    """
    cx, cy = m.center
    x, y = float(state[0]), float(state[1])
    px, py = guide_to_rear(x, y, float(state[2]), vehicle.wheelbase)
    guide = math.hypot(x - cx, y - cy) - (vehicle.radius + m.radius)
    rear = math.hypot(float(px) - cx, float(py) - cy) - vehicle.clearance_margin(m.radius)
    return min(margin, max(0.0, 0.5 * min(guide, rear)))


def _limits_abort(fallbacks: Sequence[dict[str, Any]]) -> bool:
    """Whether a leg ended with an abort on the limits alone
    (:data:`coverage_opt.trajectory.replan.LIMITS_ABORT`)."""
    from coverage_opt.trajectory.replan import LIMITS_ABORT

    return any(
        f.get("kind") == "abort" and (f.get("data") or {}).get("reason") == LIMITS_ABORT
        for f in fallbacks
    )


def _reaches(subs: Sequence[Any], goal: Pose) -> bool:
    """Whether a sub-goal list ends at the target's position (the approach keeps it exactly);
    an empty list does not."""
    return bool(subs) and subs[-1].pose.x == goal.x and subs[-1].pose.y == goal.y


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
    approach: Approach | None = None,
    t_start: float = 0.0,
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
        Executes one :class:`~coverage_opt.sim.legs.LegRequest` (the issue-6 re-planning loop,
        see :func:`~coverage_opt.sim.legs.replan_executor`).
    options : SimulationOptions
    rng : numpy.random.Generator, optional
        Measurement noise source (needed when the options ask for noise).
    index : {"length", "curvature"}
        Performance index (for the leg durations, :func:`~coverage_opt.sim.legs.leg_duration`).
    approach : callable, optional
        The legs into each target (:data:`~coverage_opt.sim.approach.Approach`): goal poses,
        goal steering angles, gears. Default: :func:`~coverage_opt.sim.approach.paper_approach`
        (zero steering at the waypoints, Dubins arcs when a heading is too far off).
    t_start : float
        Simulated time at ``start`` [s] (a continuation, e.g. the sweep-up after a route).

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
    now = float(t_start)
    if approach is None:
        approach = paper_approach(wps, vehicle, options)
    noisy_sensor = Sensor(sensor.radius, options.position_noise, options.velocity_noise)
    if (options.position_noise or options.velocity_noise) and rng is None:
        raise InvalidParameterError("measurement noise needs a numpy.random.Generator")

    grow = float(options.turn_margin)

    def sense(t: float, state: FloatArray) -> list[Measurement]:
        seen = noisy_sensor.measure(t, (float(state[0]), float(state[1])), obstacles, rng)
        if grow > 0.0:  # the turn guard: every sensed obstacle planned as larger
            seen = [replace(m, radius=m.radius + turn_guard(m, state, vehicle, grow)) for m in seen]
        return seen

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
        subs = deque(approach(q, target, reverse))
        # a sub-goal list that stops short of the target (the approach found no drivable legs
        # all the way, possibly none at all) is a failed attempt once its legs are driven
        reached = _reaches(subs, goal)
        rerouted = False
        while subs:
            sub = subs.popleft()
            sub_goal, sub_reverse = sub.pose, sub.reverse
            is_target = sub_goal.x == goal.x and sub_goal.y == goal.y
            delay = options.revisit_delay if attempts.get(target, 0) > 0 else None
            run = execute(
                executor, vehicle, q, now, sub_goal, sub_reverse, sense, index, delay, sub.steer
            )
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
            # a leg that ends at its goal is reached, whatever its last re-plan said (e.g. an
            # infeasible re-plan at the arrival instant, with the goal within rounding): the
            # next leg starts from the robot's state, as after any leg
            ok = math.hypot(sub_goal.x - q[0], sub_goal.y - q[1]) <= options.reach_tolerance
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
            if not ok and not rerouted and _limits_abort(run.fallbacks):
                # the leg failed on the limits alone (nothing close to wait for): re-route from
                # here at once, once per target, instead of holding or moving on
                rerouted = True
                subs = deque(approach(q, target, reverse, reroute=True))
                reached = _reaches(subs, goal)
                continue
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
