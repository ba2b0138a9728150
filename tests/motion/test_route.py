"""Waypoint states chosen over the route (motion/route.py, motion/route_eval.py).

Checked against the trajectory stage (plan_leg's own evaluation of the same members), against
brute force over the same candidates, and independently of the search's grid (dense
re-evaluation with plan_leg, exact inside tests with shapely).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import shapely

from coverage_opt.cover.region import Region
from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.leg import plan_leg
from coverage_opt.motion.route import (
    PENALTY,
    connect,
    route_states,
    viterbi,
)
from coverage_opt.motion.route_eval import (
    CHART_GUARD,
    DistanceGrid,
    RouteContext,
    check_legs,
    evaluate_legs,
)
from coverage_opt.motion.timing import RATE_FRACTION, rate_slowdown
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.sim.legs import leg_duration, mirror_states
from coverage_opt.types import Pose

CAR = Vehicle(wheelbase=0.6, radius=0.4, max_steer=0.7, max_steer_rate=1.5, speed=1.0)


def _plan_member(qa, qb, vehicle, index, reverse, n=2001):
    """plan_leg's alpha* member between two real states, at the patrol loop's time law."""
    if reverse:
        qa, qb = mirror_states(qa, vehicle.wheelbase), mirror_states(qb, vehicle.wheelbase)
    goal = Pose(float(qb[0]), float(qb[1]), float(qb[2]))
    plan = plan_leg(qa, goal, vehicle, goal_steer=float(qb[3]))
    alpha = plan.optimal_alpha(index)
    tt = np.linspace(plan.t_start, plan.t_arrival, n)
    length = float(np.sum(np.hypot(*np.diff(plan.guide_points(tt, alpha), axis=0).T)))
    nominal = length / vehicle.speed
    peak = np.abs(plan.inputs(tt, alpha)[:, 1]).max() * plan.duration / nominal
    slow = float(rate_slowdown(peak, vehicle.max_steer_rate))  # the time law's slow-down
    plan = plan_leg(qa, goal, vehicle, goal_steer=float(qb[3]), t_arrival=nominal * slow)
    tt = np.linspace(plan.t_start, plan.t_arrival, n)
    return plan, alpha, tt, length


@pytest.mark.parametrize("index", ["curvature", "length"])
@pytest.mark.parametrize("reverse", [False, True])
def test_leg_numbers_match_plan_leg(index, reverse):
    """The bulk evaluation is plan_leg's alpha* member: steering, steering rate, length."""
    rng = np.random.default_rng(7)
    ctx = RouteContext(CAR, index=index)
    for _ in range(8):
        pa = rng.uniform(-3.0, 3.0, 2)
        d = rng.uniform(-math.pi, math.pi)
        pb = pa + rng.uniform(1.5, 4.0) * np.array([math.cos(d), math.sin(d)])
        flip = math.pi if reverse else 0.0
        ta, tb = d + flip + rng.uniform(-0.6, 0.6), d + flip + rng.uniform(-0.6, 0.6)
        fa, fb = rng.uniform(-0.4, 0.4, 2)
        checks = check_legs(
            ctx, [pa, pb], [-1 if reverse else 1], [ta, tb], [fa, fb], samples=2001
        )
        qa, qb = np.array([*pa, ta, fa]), np.array([*pb, tb, fb])
        plan, alpha, tt, length = _plan_member(qa, qb, CAR, index, reverse)
        states = plan.states(tt, alpha)
        u2 = plan.inputs(tt, alpha)[:, 1]
        assert checks.peak_steer[0] == pytest.approx(np.abs(states[:, 3]).max(), rel=1e-9)
        assert checks.peak_steer_rate[0] == pytest.approx(np.abs(u2).max(), rel=1e-9)
        assert checks.length[0] == pytest.approx(length, rel=1e-9)
        assert checks.duration[0] == pytest.approx(plan.duration, rel=1e-9)


def test_alpha_is_the_familys_optimum():
    ctx = RouteContext(CAR)
    pa, pb = np.array([0.0, 0.0]), np.array([3.0, 1.0])
    ev = evaluate_legs(
        ctx, pa, np.array(0.3), np.array(0.1), pb, np.array(-0.2), np.array(-0.15), np.array(0.0)
    )
    plan = plan_leg(np.array([0.0, 0.0, 0.3, 0.1]), Pose(3.0, 1.0, -0.2), CAR, goal_steer=-0.15)
    assert float(ev["alpha"]) == pytest.approx(plan.optimal_alpha("curvature"), rel=1e-12)


def _zigzag(length: float):
    """Two 60 degree turns in opposite directions, legs of ``length``."""
    h = 0.5 * math.sqrt(3.0) * length
    pts = np.array([[0.0, 0.0], [length, 0.0], [1.5 * length, h], [2.5 * length, h]])
    return pts, np.array([0.0, math.pi / 6, math.pi / 6, 0.0])


def test_paper_states_infeasible_for_every_member_smooth_states_feasible():
    """Zero steering at the waypoints: no member of the middle leg meets the steering limit
    (the steering rate alone would be met by driving the leg slower, motion/timing.py; the
    steering angle of a path does not depend on the speed); the smooth states make every leg
    feasible through the same waypoints, without via poses."""
    pts, bisectors = _zigzag(2.0)
    ctx = RouteContext(CAR)
    paper = route_states(pts, [1, 1, 1], ctx, theta=bisectors, mode="paper")
    assert not paper.feasible and 1 in paper.infeasible_legs
    assert paper.legs.peak_steer[1] > CAR.max_steer
    # every member alpha of the middle leg (within the chart guard) breaks the steering limit
    qa = np.array([*pts[1], bisectors[1], 0.0])
    qb = np.array([*pts[2], bisectors[2], 0.0])
    plan, _, tt, _ = _plan_member(qa, qb, CAR, "curvature", False, n=401)
    admissible = 0
    for alpha in np.linspace(-60.0, 60.0, 6001):
        local = plan.states(tt, alpha, world=False)
        if np.max(np.abs(local[:, 2])) > CHART_GUARD:
            continue
        admissible += 1
        assert np.max(np.abs(local[:, 3])) > CAR.max_steer, alpha
    assert admissible > 1000
    smooth = route_states(pts, [1, 1, 1], ctx, theta=bisectors, start=(0.0, 0.0), end=(0.0, 0.0))
    assert smooth.feasible and smooth.vias == 0 and smooth.points.shape == pts.shape
    assert smooth.legs.peak_steer.max() <= CAR.max_steer
    assert smooth.legs.peak_steer_rate.max() <= CAR.max_steer_rate
    assert smooth.theta[0] == 0.0 and smooth.phi[0] == 0.0 and smooth.phi[-1] == 0.0
    assert np.any(np.abs(smooth.phi[1:-1]) > 0.1)  # curvature carried through the waypoints


def test_a_leg_over_the_rate_at_nominal_speed_is_slowed_not_infeasible():
    """The time law (motion/timing.py): u2 is proportional to the speed, so the route's check
    of a leg whose path needs more steering rate than the servo has at the nominal speed gives
    the slowed duration and the peak rate RATE_FRACTION of the limit, and the executor's
    leg_duration agrees."""
    pts, bisectors = _zigzag(2.5)  # paper states: steering met, rate over at nominal speed
    ctx = RouteContext(CAR)
    fast = Vehicle(wheelbase=0.6, radius=0.4, max_steer=0.7, max_steer_rate=math.inf, speed=1.0)
    nominal = check_legs(RouteContext(fast), pts, [1, 1, 1], bisectors, np.zeros(4))
    slowed = check_legs(ctx, pts, [1, 1, 1], bisectors, np.zeros(4))
    over = nominal.peak_steer_rate > RATE_FRACTION * CAR.max_steer_rate
    assert over[1] and slowed.feasible.all()
    assert np.allclose(slowed.peak_steer_rate[over], RATE_FRACTION * CAR.max_steer_rate)
    ratio = nominal.peak_steer_rate[over] / (RATE_FRACTION * CAR.max_steer_rate)
    assert np.allclose(slowed.duration[over], nominal.duration[over] * ratio)
    assert np.array_equal(slowed.peak_steer, nominal.peak_steer)  # the same paths
    assert np.array_equal(slowed.duration[~over], nominal.duration[~over])
    q1 = np.array([*pts[1], bisectors[1], 0.0])
    goal = Pose(float(pts[2][0]), float(pts[2][1]), float(bisectors[2]))
    assert leg_duration(q1, goal, CAR, "curvature") == pytest.approx(
        slowed.duration[1], rel=1e-3
    )
    assert leg_duration(q1, goal, fast, "curvature") == pytest.approx(
        nominal.duration[1], rel=1e-3
    )


def test_paper_mode_keeps_the_headings_and_zero_steering_exactly():
    pts, bisectors = _zigzag(3.0)
    theta = bisectors + np.array([0.0, 1e-3, -2e-3, 0.0])  # e.g. refined headings
    paper = route_states(pts, [1, 1, 1], RouteContext(CAR), theta=theta, mode="paper")
    assert np.array_equal(paper.theta, theta) and np.array_equal(paper.phi, np.zeros(4))
    assert np.array_equal(paper.points, pts) and paper.vias == 0 and paper.passes == 0


def test_viterbi_matches_brute_force():
    rng = np.random.default_rng(3)
    costs = [rng.uniform(0.0, 10.0, (4, 3)), rng.uniform(0, 10, (3, 5)), rng.uniform(0, 10, (5, 2))]
    choice, total = viterbi(costs)
    best = min(
        (sum(c[a, b] for c, a, b in zip(costs, path[:-1], path[1:], strict=True)), path)
        for path in itertools.product(range(4), range(3), range(5), range(2))
    )
    assert total == pytest.approx(best[0]) and tuple(choice) == best[1]


def test_route_dp_is_optimal_over_its_candidates():
    """The DP over candidate states of a small route equals brute force over the same
    candidates, each full assignment's legs evaluated on their own."""
    from coverage_opt.motion.route import _leg_costs, _penalised

    pts, bisectors = _zigzag(1.6)  # tight: some candidate legs break the steering limit
    rev = np.zeros(3)
    ctx = RouteContext(CAR)
    rng = np.random.default_rng(11)
    k = 4
    cand_t = bisectors[:, None] + rng.uniform(-0.4, 0.4, (4, k))
    cand_p = rng.uniform(-0.6, 0.6, (4, k))
    costs = _leg_costs(ctx, pts, rev, cand_t, cand_p, np.full(3, np.inf))
    choice, total = viterbi(list(costs))
    best = math.inf
    for path in itertools.product(range(k), repeat=4):
        idx = np.array(path)
        th, ph = cand_t[np.arange(4), idx], cand_p[np.arange(4), idx]
        ev = evaluate_legs(ctx, pts[:-1], th[:-1], ph[:-1], pts[1:], th[1:], ph[1:], rev)
        best = min(best, float(np.sum(_penalised(ev))))
    assert total == pytest.approx(best, rel=1e-9)
    assert best > PENALTY  # the candidates include infeasible legs: the penalty is exercised


def _field():
    return Region.from_vertices([[0, 0], [14, 0], [15, 7], [8, 11], [0, 9]])


def test_chosen_states_meet_the_limits_inside_the_region():
    """A patrol of a small field: every leg's sampled phi and u2 within the limits and the
    guide points inside the region, re-checked with plan_leg and shapely (not the grid)."""
    from coverage_opt.cover.modes import cover_region
    from coverage_opt.patrol.path import plan_patrol

    region = _field()
    cover = cover_region(region, 2.0, "certified", inset=0.6)
    patrol = plan_patrol(cover, wheelbase=CAR.wheelbase)
    ctx = RouteContext(CAR, region=region)
    st = route_states(patrol.poses[:, :2], patrol.gears, ctx, theta=patrol.poses[:, 2])
    assert st.feasible, st.summary()
    assert set(st.waypoint[st.waypoint >= 0].tolist()) == set(range(len(patrol.poses)))
    for i in range(len(st.points) - 1):
        qa = np.array([*st.points[i], st.theta[i], st.phi[i]])
        qb = np.array([*st.points[i + 1], st.theta[i + 1], st.phi[i + 1]])
        reverse = bool(st.gears[i] < 0)
        plan, alpha, tt, _ = _plan_member(qa, qb, CAR, "curvature", reverse, n=801)
        q = plan.states(tt, alpha)
        u2 = plan.inputs(tt, alpha)[:, 1]
        assert np.abs(q[:, 3]).max() <= CAR.max_steer + 1e-9
        assert np.abs(u2).max() <= CAR.max_steer_rate + 1e-9
        guide = mirror_states(q, CAR.wheelbase)[:, :2] if reverse else q[:, :2]
        assert np.all(shapely.contains_xy(region.polygon.buffer(1e-9), guide[:, 0], guide[:, 1]))


def test_fixed_start_and_end_states_are_kept():
    pts, bisectors = _zigzag(3.0)
    st = route_states(pts, [1, 1, 1], RouteContext(CAR), start=(0.2, 0.0), end=(None, 0.1))
    assert st.theta[0] == 0.2 and st.phi[0] == 0.0 and st.phi[-1] == 0.1


def test_connect_turns_the_robot_around_inside_the_region():
    region = Region.from_vertices([[0, 0], [12, 0], [12, 10], [0, 10]])
    ctx = RouteContext(CAR, region=region)
    state = np.array([6.0, 5.0, 0.0, 0.0])  # facing +x
    goal = np.array([3.0, 5.0, math.pi, 0.0])  # behind it, facing -x
    conn = connect(state, goal, ctx)
    assert conn.kind != "direct" and conn.feasible
    assert np.array_equal(conn.states[-1], goal)
    assert conn.legs.outside.max() == 0.0
    assert conn.legs.peak_steer.max() <= CAR.max_steer
    assert conn.legs.peak_steer_rate.max() <= CAR.max_steer_rate


def test_connect_direct_when_drivable():
    conn = connect([0.0, 0.0, 0.0, 0.0], [4.0, 0.3, 0.1, 0.0], RouteContext(CAR))
    assert conn.kind == "direct" and conn.feasible and conn.states.shape == (1, 4)


def test_distance_grid_is_within_its_tolerance():
    region = Region(shapely.Polygon([[0, 0], [10, 0], [10, 6], [0, 6]], [[[3, 2], [5, 2], [4, 4]]]))
    grid = DistanceGrid(region, 0.1, pad=1.0)
    rng = np.random.default_rng(0)
    pts = rng.uniform([-0.5, -0.5], [10.5, 6.5], (2000, 2))
    exact = region.distance_to_boundary(pts) * np.where(region.contains(pts), 1.0, -1.0)
    assert np.max(np.abs(grid(pts[:, 0], pts[:, 1]) - exact)) <= grid.tolerance


def test_no_rate_limit_means_no_rate_constraint():
    car = Vehicle(wheelbase=0.6, max_steer=0.7, max_steer_rate=None)
    pts, bisectors = _zigzag(2.5)
    st = route_states(pts, [1, 1, 1], RouteContext(car), theta=bisectors, mode="paper")
    assert st.infeasible_legs == ()  # the paper's states break only the rate limit here


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"mode": "bezier"}, "waypoint_states must be one of"),
        ({"mode": "paper"}, "needs the headings theta"),
        ({"theta": [0.0, 1.0]}, "one finite heading per waypoint"),
    ],
)
def test_bad_input_is_a_clear_error(kwargs, match):
    pts, _ = _zigzag(3.0)
    with pytest.raises(InvalidParameterError, match=match):
        route_states(pts, [1, 1, 1], RouteContext(CAR), **kwargs)


def test_bad_gears_and_context():
    pts, _ = _zigzag(3.0)
    with pytest.raises(InvalidParameterError, match="gears must hold one"):
        route_states(pts, [1, 0, 1], RouteContext(CAR))
    with pytest.raises(InvalidParameterError, match="reserve must lie in"):
        RouteContext(CAR, reserve=1.0)
    with pytest.raises(InvalidParameterError, match="context must be a RouteContext"):
        route_states(pts, [1, 1, 1], CAR)  # type: ignore[arg-type]


def test_fixed_states_are_kept_and_checked():
    """``fixed`` pins (theta, phi) per waypoint (NaN = free); a wrong shape is an error."""
    from coverage_opt.motion.route import route_states as _states
    from coverage_opt.motion.route_eval import RouteContext as _Ctx
    from coverage_opt.motion.vehicle import Vehicle as _Vehicle

    ctx = _Ctx(_Vehicle(wheelbase=0.6, max_steer=0.7, max_steer_rate=1.5))
    pts = [[0.0, 0.0], [4.0, 0.0], [8.0, 0.0], [10.0, 2.0]]
    fixed = np.full((4, 2), np.nan)
    fixed[1] = fixed[2] = (0.0, 0.0)
    st = _states(pts, [1, 1, 1], ctx, fixed=fixed)
    assert np.allclose(st.theta[1:3], 0.0) and np.allclose(st.phi[1:3], 0.0)
    assert st.legs.peak_steer[1] == 0.0  # the straight middle leg stays straight
    free = _states(pts, [1, 1, 1], ctx)
    assert abs(free.phi[2]) > 1e-6  # without it the search bends the straight towards the turn
    with pytest.raises(InvalidParameterError, match="fixed must have shape"):
        _states(pts, [1, 1, 1], ctx, fixed=np.zeros((3, 2)))


def test_adjacent_infeasible_legs_are_repaired_one_at_a_time():
    """Two infeasible legs in a row with their end states fixed (a 0.8 m lane change over 1 m,
    then a U-turn whose goal heading is 90 degrees off the leg: as at the small field's corner
    at R_c = 2 turning radii, where three legs in a row were left infeasible). A repair of one
    used to be refused because the other kept its window infeasible; now each leg gets via
    poses that make it feasible, checked again with plan_leg's member at 801 samples."""
    pts = np.array([[-1.0, -0.8], [0.0, 0.0], [0.0, 4.0]])
    fixed = np.array([[0.0, 0.0], [0.0, 0.0], [math.pi, 0.0]])
    st = route_states(pts, [1, 1], RouteContext(CAR, index="curvature"), fixed=fixed)
    assert st.feasible and st.infeasible_legs == () and st.vias > 0
    assert st.waypoint[st.waypoint >= 0].tolist() == [0, 1, 2]
    np.testing.assert_array_equal(st.theta[st.waypoint >= 0], fixed[:, 0])
    for i in range(len(st.points) - 1):
        qa = np.array([*st.points[i], st.theta[i], st.phi[i]])
        qb = np.array([*st.points[i + 1], st.theta[i + 1], st.phi[i + 1]])
        reverse = bool(st.gears[i] < 0)
        plan, alpha, tt, _ = _plan_member(qa, qb, CAR, "curvature", reverse, n=801)
        assert np.abs(plan.states(tt, alpha)[:, 3]).max() <= CAR.max_steer + 1e-9
        assert np.abs(plan.inputs(tt, alpha)[:, 1]).max() <= CAR.max_steer_rate + 1e-9
