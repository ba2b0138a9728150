"""The sub-goals of every patrol target: the route's waypoint states and the approach policies.

The patrol loop (:func:`coverage_opt.sim.patrol_loop.run_patrol`) asks an :data:`Approach` for
the legs that take the robot from its current state to the next target; each :class:`SubGoal`
is one leg (goal pose, goal steering angle, gear).

* :func:`paper_approach` -- the seed's waypoints: zero steering at every waypoint, the direct
  leg when the headings allow it, else the Dubins arcs of
  :func:`coverage_opt.sim.legs.approach_poses` (``waypoint_states = "paper"``, exactly the
  behaviour before issue 13).
* :func:`plan_route` + :func:`smooth_approach` -- ``waypoint_states = "smooth"``: the whole
  route's states (heading and steering at every waypoint, via poses and cusps where a leg needs
  them) are chosen before driving by :func:`coverage_opt.motion.route.route_states`, from the
  robot's start state (fixed, ``phi = 0``) through every waypoint. While the robot is on the
  route (its state is the planned state where the next planned legs start), the planned legs
  are driven; otherwise (after a skipped waypoint, on a revisit, after an escape) the robot is
  joined to the target's planned state by :func:`coverage_opt.motion.route.connect`
  (continuous steering, within the limits, inside ``Omega``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Protocol

import numpy as np

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.route import Connection, RouteStates, connect, route_states
from coverage_opt.motion.route_eval import CHART_GUARD, RouteContext, signed_distance
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.sim.config import PatrolConfig, SimulationOptions
from coverage_opt.sim.legs import approach_poses
from coverage_opt.types import FloatArray, Pose

__all__ = [
    "SubGoal",
    "Approach",
    "paper_approach",
    "RoutePlan",
    "plan_route",
    "best_route_states",
    "smooth_approach",
    "ON_ROUTE_HEADING",
    "ON_ROUTE_STEER",
    "REROUTE_HEADINGS",
    "CONNECT_INSET",
    "join_target",
    "unstick_legs",
]

ON_ROUTE_HEADING = 0.05
"""Largest heading error [rad] at which the robot counts as on its planned route."""
ON_ROUTE_STEER = 0.05
"""Largest steering-angle error [rad] at which the robot counts as on its planned route."""
REROUTE_HEADINGS: tuple[float, ...] = tuple(
    math.radians(a) for a in (45.0, -45.0, 90.0, -90.0, 135.0, -135.0, 180.0)
)
"""Heading offsets [rad] from a target's planned heading tried by :func:`join_target` when its
planned state cannot be reached inside ``Omega`` within the limits (a connection with every
limit met is looked for)."""


@dataclass(frozen=True, slots=True)
class SubGoal:
    """One leg towards a target: goal pose, steering angle at the goal [rad], gear."""

    pose: Pose
    steer: float
    reverse: bool


class Approach(Protocol):
    """``approach(state, target, reverse, reroute=False) -> sub-goals``: the legs from the
    robot's state ``(x, y, theta, phi)`` to the route's waypoint ``target`` (``reverse``: the
    patrol's gear of the leg into it), the target's pose last. ``reroute``: a leg into the
    target just failed on the limits alone (the patrol loop asks again at once): do not return
    the same planned legs. A list that does not end at the target's position (possibly empty:
    no drivable leg from here) is a failed attempt after its legs are driven: the target is
    revisited like a blocked one."""

    def __call__(
        self, state: FloatArray, target: int, reverse: bool, reroute: bool = False
    ) -> list[SubGoal]: ...


def paper_approach(
    waypoints: FloatArray, vehicle: Vehicle, options: SimulationOptions
) -> Approach:
    """The seed's legs: zero steering at the goals, Dubins arcs when the headings are off
    (:func:`coverage_opt.sim.legs.approach_poses`)."""
    wps = np.asarray(waypoints, dtype=float)

    def approach(
        state: FloatArray, target: int, reverse: bool, reroute: bool = False
    ) -> list[SubGoal]:
        goal = Pose(*(float(v) for v in wps[target]))
        legs = approach_poses(state, goal, vehicle, options, reverse)
        return [SubGoal(pose, 0.0, rev) for pose, rev in legs]

    return approach


@dataclass(frozen=True, slots=True, eq=False)  # arrays: compared by identity
class RoutePlan:
    """The route's planned states and the legs into every target.

    Attributes
    ----------
    states : RouteStates
        The chosen states of the driven route: the start pose first when the robot does not
        start on the first waypoint, via poses included; ``states.waypoint`` indexes the
        patrol's waypoints (-1 for the start pose and via poses).
    context : RouteContext
        The limits, index and ``Omega`` the states were chosen with (reused by
        :func:`~coverage_opt.motion.route.connect`).
    waypoints : numpy.ndarray, shape (M, 3)
        The patrol's waypoints with the planned headings ``(x, y, theta)``.
    steer : numpy.ndarray, shape (M,)
        The planned steering angle at every waypoint [rad].
    legs_to : tuple of tuple of SubGoal
        Per waypoint: the planned legs into it (via poses, then the waypoint); empty for a first
        waypoint the robot starts on.
    leg_from : numpy.ndarray, shape (M, 4)
        Per waypoint: the planned state where its legs start (the previous point of the route).
    feasible_to : numpy.ndarray of bool, shape (M,)
        Per waypoint: every planned leg into it meets the limits (the route's dense check).
    start : numpy.ndarray, shape (4,)
        The robot's initial state ``(x, y, theta, phi)``.
    """

    states: RouteStates
    context: RouteContext
    waypoints: FloatArray
    steer: FloatArray
    legs_to: tuple[tuple[SubGoal, ...], ...]
    leg_from: FloatArray
    start: FloatArray
    feasible_to: np.ndarray | None = None


def plan_route(config: PatrolConfig, patrol: Any, start: Pose | None) -> RoutePlan:
    """Choose the states of the patrol's route for ``config`` (smooth or paper).

    Parameters
    ----------
    config : PatrolConfig
        ``vehicle``, ``index``, ``region``, ``margin``, ``waypoint_states``.
    patrol : PatrolPath or LanePatrol
        ``poses`` (the waypoints and their bisector headings) and ``gears``; an optional
        ``fixed_states`` (M, 2) (``(theta, phi)``, NaN = free) is passed to ``route_states``,
        and an optional ``route_headings(wheelbase)`` (M,) is a second first guess of the
        headings besides ``poses[:, 2]`` (``"smooth"``, :func:`best_route_states`).
    start : Pose or None
        The robot's start pose (``phi = 0``); ``None``: the first waypoint, whose heading is
        then chosen with the others (``"smooth"``). A start farther than the reach tolerance
        from the first waypoint is the route's first point (its state fixed; the legs from it
        are the first waypoint's planned legs); a start within it fixes the first waypoint's
        state.

    Returns
    -------
    RoutePlan
    """
    poses = np.asarray(patrol.poses, dtype=float)
    gears = np.asarray(patrol.gears, dtype=np.int64)
    ctx = RouteContext(
        config.vehicle, region=config.region, margin=config.margin, index=config.index,
        cc_vias=config.via_paths == "cc",
    )
    mode = config.waypoint_states
    tol = config.options.reach_tolerance
    away = start is not None and math.hypot(start.x - poses[0, 0], start.y - poses[0, 1]) > tol
    fixed_start: tuple[float | None, float | None] | None = None
    pts, theta, gg, first = poses[:, :2], poses[:, 2], gears, 0
    guess = getattr(patrol, "route_headings", None)  # lane patrols: headings on their arcs
    second = None
    if mode == "smooth" and guess is not None:
        second = np.asarray(guess(config.vehicle.wheelbase), dtype=float)
    if mode == "smooth":
        fixed_start = (None, 0.0) if start is None else (float(start.theta), 0.0)
        if away:  # the start pose is the route's first point (a fixed state)
            assert start is not None
            pts = np.vstack([[start.x, start.y], pts])
            theta = np.concatenate([[start.theta], theta])
            if second is not None:
                second = np.concatenate([[start.theta], second])
            gg = np.concatenate([[1], gears])
            first = 1
    fixed = getattr(patrol, "fixed_states", None)  # lane patrols: straight lanes stay straight
    if fixed is not None and first:
        fixed = np.vstack([[np.nan, np.nan], fixed])
    states = best_route_states(
        pts, gg, ctx, [theta] if second is None else [theta, second], mode=mode,
        start=fixed_start, fixed=fixed,
    )
    if first:  # index the patrol's waypoints (the start pose is not one: -1 like a via pose)
        route_wp = np.asarray(states.waypoint)
        shifted = np.where(route_wp >= first, route_wp - first, -1).astype(np.int64)
        shifted.flags.writeable = False
        states = replace(states, waypoint=shifted)
    m = poses.shape[0]
    at = np.full(m, -1)
    for k, w in enumerate(np.asarray(states.waypoint).tolist()):
        if w >= 0 and at[w] < 0:
            at[w] = k
    wp_theta = np.asarray(states.theta)[at]
    wp_steer = np.asarray(states.phi)[at]
    if start is None:
        s0 = np.array([poses[0, 0], poses[0, 1], wp_theta[0], 0.0])
    else:
        s0 = np.array([start.x, start.y, start.theta, 0.0])
    legs_to: list[tuple[SubGoal, ...]] = []
    leg_from = np.zeros((m, 4))
    leg_ok = np.asarray(states.legs.feasible, dtype=bool)
    feasible_to = np.ones(m, dtype=bool)
    for w in range(m):
        if w == 0 and first == 0:
            legs_to.append(())
            leg_from[0] = s0
            continue
        k0, k1 = (int(at[w - 1]) if w > 0 else 0), int(at[w])
        feasible_to[w] = bool(np.all(leg_ok[k0:k1]))
        subs: list[SubGoal] = []
        for k in range(k0 + 1, k1 + 1):
            pose = Pose(float(states.points[k, 0]), float(states.points[k, 1]),
                        float(states.theta[k]))
            subs.append(SubGoal(pose, float(states.phi[k]), bool(states.gears[k - 1] < 0)))
        legs_to.append(tuple(subs))
        leg_from[w] = [states.points[k0, 0], states.points[k0, 1], states.theta[k0],
                       states.phi[k0]]
    for arr in (wp_steer, leg_from, s0, feasible_to):
        arr.flags.writeable = False
    wps = np.column_stack([poses[:, :2], wp_theta])
    wps.flags.writeable = False
    return RoutePlan(
        states=states,
        context=ctx,
        waypoints=wps,
        steer=wp_steer,
        legs_to=tuple(legs_to),
        leg_from=leg_from,
        start=s0,
        feasible_to=feasible_to,
    )


def best_route_states(
    points: Any, gears: Any, context: RouteContext, guesses: list[Any], **kwargs: Any
) -> RouteStates:
    """:func:`~coverage_opt.motion.route.route_states` from each first guess of the headings
    in ``guesses`` (arrays of shape (M,) [rad]; ``kwargs`` passed on); the feasible result
    with the shortest planned duration, else the one with the fewest infeasible legs.

    The search is local and its bending-energy cost does not see the steering-rate slow-down:
    on lane patrols the designed tangents and the robot's headings on the arcs
    (:meth:`~coverage_opt.patrol.lanes.LanePatrol.route_headings`) lead to different optima.
    Measured: the 100 m x 60 m field feasible only from the arc headings (3 legs over the
    steering limit from the tangents); the 30 m x 20 m rectangle at R_c = 3 m, r_min = 0.71 m:
    148.3 s planned from the tangents, 159.0 s from the arc headings.
    """
    best: RouteStates | None = None
    for theta in guesses:
        got = route_states(points, gears, context, theta=theta, **kwargs)
        if best is None or _route_key(got) < _route_key(best):
            best = got
    if best is None:
        raise InvalidParameterError("best_route_states needs at least one guess of the headings")
    return best


def _route_key(states: RouteStates) -> tuple[int, float]:
    return (len(states.infeasible_legs), float(np.sum(states.legs.duration)))


CONNECT_INSET = 0.05
"""Distance a connection's guide point keeps inside ``Omega`` when it can, in wheelbases
(:func:`join_target`): slack for the closed loop, which re-plans from integrated states."""


def _inside_by(context: RouteContext, xy: FloatArray) -> float:
    """Smallest signed distance [m] of the points ``xy`` (n, 2) to ``∂Omega`` (inf: no region)."""
    region = context.region
    if region is None:
        return math.inf
    return float(np.min(signed_distance(region, xy)))


def join_target(
    state: FloatArray,
    goal: FloatArray,
    context: RouteContext,
    *,
    reverse: bool = False,
    headings: tuple[float, ...] = (),
    inset: float | None = None,
    onward: tuple[FloatArray, bool] | None = None,
) -> Connection:
    """A connection from the robot's state to a target, inside ``Omega`` and within the limits
    when one exists.

    Every candidate is joined by :func:`~coverage_opt.motion.route.connect` (direct, via poses,
    three-point turns, unwinding first legs) and checked densely on the exact leg polynomials
    (model (12) is flat in them: the check is the true model's ``alpha*`` member) against the
    full limits and ``Omega``. Tried in this order, the first feasible taken:

    1. the target's planned state ``goal`` with the guide point kept ``inset`` [m] inside
       ``Omega`` (default :data:`CONNECT_INSET` wheelbases; skipped when the robot or the
       target is not that far inside);
    2. the planned state in ``Omega``;
    3. the target's position with the planned heading turned by each of ``headings`` [rad] and
       zero steering (the cover needs the position; heading and steering are the route's
       choice). With ``onward`` (the next target's planned state and gear), an alternative
       from which that state cannot be joined within the limits is taken only when no
       alternative can (it would leave the robot in a dead end).

    When none is feasible (the check judges the ``alpha*`` member only; the closed loop's
    solver may still find another member), the candidate that leaves ``Omega`` least among
    those whose legs all lie in the chained-form chart (a leg outside it cannot be planned at
    all) is returned (``feasible`` False), among equals one whose first leg is within the
    limits (the robot moves on instead of standing where every leg fails), then the planned
    state's: a motion outside ``Omega`` is the last resort, never chosen when an inside one
    exists.

    Parameters
    ----------
    state, goal : numpy.ndarray, shape (4,)
        ``(x, y, theta, phi)`` of the robot and of the target's planned state.
    context : RouteContext
    reverse : bool
        Gear of the connection.
    headings : tuple of float
        Heading offsets [rad] tried after the planned state.
    inset : float, optional
        Slack inside ``Omega`` [m] of the first candidate (``0``: none).
    onward : (numpy.ndarray, bool), optional
        The next target's planned state ``(x, y, theta, phi)`` and the gear into it.

    Returns
    -------
    Connection
    """
    q = np.asarray(state, dtype=float)
    g = np.asarray(goal, dtype=float)
    slack = CONNECT_INSET * context.vehicle.wheelbase if inset is None else float(inset)
    if slack > 0.0 and context.region is not None:
        if _inside_by(context, np.array([q[:2], g[:2]])) >= 2.0 * slack:
            conn = connect(q, g, context.with_inset(slack), reverse=reverse)
            if conn.feasible:  # judged against the inset: report the legs in Omega itself
                return connect_checked(conn, q, context)
    planned = connect(q, g, context, reverse=reverse)
    if planned.feasible:
        return planned
    tried = [planned]
    dead_end: Connection | None = None
    for off in headings:
        alt_goal = np.array([g[0], g[1], g[2] + off, 0.0])
        alt = connect(q, alt_goal, context, reverse=reverse)
        tried.append(alt)
        if not alt.feasible:
            continue
        if onward is None or connect(alt_goal, onward[0], context, reverse=onward[1]).feasible:
            return alt
        if dead_end is None:
            dead_end = alt
    if dead_end is not None:
        return dead_end

    def badness(c: Connection) -> tuple[int, float, int, int]:
        # a leg outside the chained-form chart cannot even be planned (no motion at all)
        chart = bool(np.all(c.legs.peak_heading < CHART_GUARD))
        out = float(np.max(c.legs.outside, initial=0.0))
        first_ok = bool(c.legs.feasible[0])
        return (0 if chart else 1, round(out, 6), 0 if first_ok else 1, 0 if c is planned else 1)

    return min(tried, key=badness)


def connect_checked(conn: Connection, state: FloatArray, context: RouteContext) -> Connection:
    """``conn`` with its legs checked again in ``context`` (e.g. without the inset it was
    chosen with)."""
    from coverage_opt.motion.route_eval import check_legs

    st = np.asarray(conn.states, dtype=float)
    q = np.asarray(state, dtype=float)
    pts = np.vstack([q[:2], st[:, :2]])
    gears = [-1 if r else 1 for r in conn.reverse]
    th = np.concatenate([[q[2]], st[:, 2]])
    ph = np.concatenate([[q[3]], st[:, 3]])
    legs = check_legs(context, pts, gears, th, ph)
    return replace(conn, legs=legs, feasible=bool(np.all(legs.feasible)))


def unstick_legs(state: FloatArray, context: RouteContext) -> list[SubGoal]:
    """One leg that moves the robot off a state from which no connection is drivable: the
    first of the unwinding poses (:func:`coverage_opt.motion.route._unwind_pose`, backwards
    first, then forwards; zero steering at the end) whose leg meets the full limits inside
    ``Omega`` (dense check); none: ``[]``."""
    from coverage_opt.motion.route import _unwind_pose
    from coverage_opt.motion.route_eval import check_legs

    q = np.asarray(state, dtype=float)
    for backwards in (True, False):
        x, y, th = _unwind_pose(context, q, backwards)
        legs = check_legs(
            context, np.array([q[:2], [x, y]]), [-1 if backwards else 1], [q[2], th],
            [q[3], 0.0],
        )
        if bool(legs.feasible[0]) and math.hypot(x - q[0], y - q[1]) > 0.0:
            return [SubGoal(Pose(x, y, th), 0.0, backwards)]
    return []


def _same_state(a: FloatArray, b: FloatArray, tol: float) -> bool:
    """Whether two states ``(x, y, theta, phi)`` agree within ``tol`` [m] and the on-route
    angle tolerances."""
    return (
        math.hypot(a[0] - b[0], a[1] - b[1]) <= tol
        and abs(math.remainder(a[2] - b[2], 2.0 * math.pi)) <= ON_ROUTE_HEADING
        and abs(a[3] - b[3]) <= ON_ROUTE_STEER
    )


def smooth_approach(plan: RoutePlan, options: SimulationOptions) -> Approach:
    """Planned legs while the robot is on its route, :func:`connect` otherwise.

    The robot is on its route for a target when its state is the planned state where the
    target's legs start: within ``2 reach_tolerance`` [m], :data:`ON_ROUTE_HEADING` and
    :data:`ON_ROUTE_STEER` [rad]. A connection uses the gear of the last planned leg into the
    target. With ``reroute`` (a leg into the target just failed on the limits alone) the robot
    is joined by :func:`join_target` from where it is, also when it is on its route (the planned
    legs are what failed), and at once when the route's own check found a planned leg into the
    target over a limit (:attr:`RoutePlan.feasible_to`: driving it would only fail). Every
    connection (a first one or a re-route) is :func:`join_target`'s: the target's planned
    state when a connection to it stays inside ``Omega`` (with :data:`CONNECT_INSET` slack when
    it can) within every limit, else its position with the headings of
    :data:`REROUTE_HEADINGS` (relative to the planned one, zero steering), the first feasible
    taken (one that does not leave the robot in a dead end before the next target preferred).
    None feasible on a first attempt: the least bad (inside ``Omega`` first) is driven (the
    closed loop's solver may find a member within the limits). None feasible on a re-route, or
    from a state where a re-route already found none: only the legs before the first one over
    a limit are driven (the target is revisited later); when that is no leg at all, one leg
    that moves the robot off the state (:func:`unstick_legs`) instead of failing on the spot
    again.
    """
    tol = 2.0 * options.reach_tolerance
    stuck: list[FloatArray] = []  # states where a re-route found no feasible connection
    last: dict[tuple[Any, ...], Connection] = {}  # the last connection asked for

    def approach(
        state: FloatArray, target: int, reverse: bool, reroute: bool = False
    ) -> list[SubGoal]:
        q = np.asarray(state, dtype=float)
        planned = plan.legs_to[target]
        origin = plan.leg_from[target]
        on_route = (
            math.hypot(q[0] - origin[0], q[1] - origin[1]) <= tol
            and abs(math.remainder(q[2] - origin[2], 2.0 * math.pi)) <= ON_ROUTE_HEADING
            and abs(q[3] - origin[3]) <= ON_ROUTE_STEER
        )
        known_bad = plan.feasible_to is not None and not bool(plan.feasible_to[target])
        if planned and on_route and not reroute and not known_bad:
            return list(planned)
        goal = np.array([*plan.waypoints[target], plan.steer[target]])
        gear = planned[-1].reverse if planned else reverse
        onward = None
        if target + 1 < len(plan.legs_to) and plan.legs_to[target + 1]:
            nxt = target + 1
            onward = (
                np.array([*plan.waypoints[nxt], plan.steer[nxt]]),
                plan.legs_to[nxt][-1].reverse,
            )
        key = (target, gear, *q.tolist())
        if key in last:  # the same question again (a re-route after a leg that drove nothing)
            conn = last[key]
        else:
            conn = join_target(
                q, goal, plan.context, reverse=gear, headings=REROUTE_HEADINGS, onward=onward
            )
            last.clear()
            last[key] = conn
        subs = [
            SubGoal(Pose(float(s[0]), float(s[1]), float(s[2])), float(s[3]), rev)
            for s, rev in zip(conn.states, conn.reverse, strict=True)
        ]
        if conn.feasible:
            return subs
        at_stuck = any(_same_state(q, s, tol) for s in stuck)
        if reroute or at_stuck:
            # a leg into this target already failed on the limits from here (or from this
            # state for another target) and no connection is feasible: drive only the legs
            # before the first one over a limit (possibly none: the target waits for its
            # revisit), not a motion that would fail again after re-plans on the spot
            if not at_stuck:
                stuck.append(q.copy())
            ok = np.asarray(conn.legs.feasible, dtype=bool)
            first_bad = int(np.argmin(ok)) if not ok.all() else len(subs)
            if first_bad > 0:
                return subs[:first_bad]
            # not even the first leg: move off this state with a leg that only straightens
            # the wheels / drives straight (inside Omega, within the limits), so that the
            # next target (and this one's revisit) is joined from elsewhere
            return unstick_legs(q, plan.context)
        return subs

    return approach
