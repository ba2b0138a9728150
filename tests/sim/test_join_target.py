"""Connections to a target stay inside Omega (issue 13 at R_c = 1.5 turning radii): other
headings when the planned state cannot be joined inside within the limits, unwinding first legs,
approaches that stop short of a target, and the planned patrol's arc length."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from coverage_opt.cover.region import Region
from coverage_opt.motion.route import _unwind_pose, connect
from coverage_opt.motion.route_eval import RouteContext, check_legs
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.sim.approach import REROUTE_HEADINGS, SubGoal, join_target, unstick_legs
from coverage_opt.sim.config import SimulationOptions
from coverage_opt.sim.patrol_loop import run_patrol
from coverage_opt.sim.world import Sensor
from coverage_opt.types import Pose
from tests.sim_helpers import free_space_executor

CAR = Vehicle(wheelbase=0.6, wheel_radius=0.15, radius=0.4, max_steer=0.7, max_steer_rate=1.5)
BOX = Region(shapely.Polygon([[0, 0], [6, 0], [6, 6], [0, 6]]))


def test_planned_heading_that_leaves_omega_is_replaced_by_one_inside():
    # 1 m from the west wall, facing north; the target 1.5 m ahead wants the robot facing
    # south (a U-turn within 1.4 turning radii of the wall): every connection to that state
    # leaves Omega or breaks a limit, another heading at the same position does not
    ctx = RouteContext(CAR, region=BOX, index="curvature")
    q = np.array([1.0, 2.5, math.pi / 2, 0.0])
    goal = np.array([1.0, 4.0, -math.pi / 2, 0.0])
    planned = connect(q, goal, ctx)
    assert not planned.feasible and planned.legs.outside.max() > 0.05
    conn = join_target(q, goal, ctx, headings=REROUTE_HEADINGS)
    assert conn.feasible and conn.legs.outside.max() == 0.0
    end = conn.states[-1]
    assert end[:2].tolist() == goal[:2].tolist()  # the target's position: what the cover needs
    assert end[2] != goal[2] and end[3] == 0.0
    # every leg, checked again on its own against the full limits and the exact region
    pts = np.vstack([q[:2], conn.states[:, :2]])
    gears = [-1 if r else 1 for r in conn.reverse]
    th = np.concatenate([[q[2]], conn.states[:, 2]])
    ph = np.concatenate([[q[3]], conn.states[:, 3]])
    legs = check_legs(ctx, pts, gears, th, ph, samples=401)
    assert legs.feasible.all() and legs.outside.max() == 0.0
    assert legs.peak_steer.max() <= CAR.max_steer and legs.peak_steer_rate.max() <= 1.5


def test_no_heading_change_when_the_planned_state_is_drivable():
    ctx = RouteContext(CAR, region=BOX, index="curvature")
    q = np.array([0.7, 1.5, math.pi / 2, 0.0])
    goal = np.array([0.7, 3.5, math.pi, 0.0])
    conn = join_target(q, goal, ctx, headings=REROUTE_HEADINGS)
    assert conn.feasible and conn.states[-1].tolist() == goal.tolist()


def test_inset_keeps_the_guide_point_that_far_inside():
    ctx = RouteContext(CAR, region=BOX, index="curvature")
    inner = ctx.with_inset(0.3)
    assert inner.grid is ctx.grid and ctx.inset == 0.0 and inner.inset == 0.3
    # a straight leg 0.2 m from the wall: inside Omega, not inside Omega shrunk by 0.3 m
    pts, gears = np.array([[0.2, 1.0], [0.2, 4.0]]), [1]
    th, ph = np.full(2, math.pi / 2), np.zeros(2)
    assert check_legs(ctx, pts, gears, th, ph).outside.max() == 0.0
    # 0.1 m, and a bound between the samples (half their spacing, <= 1 mm: check_legs)
    out = check_legs(inner, pts, gears, th, ph).outside.max()
    assert 0.1 <= out <= 0.1 + 0.001
    assert not check_legs(inner, pts, gears, th, ph).feasible[0]


@pytest.mark.parametrize("phi", [0.7, -0.6, 0.3, 0.1, -0.05])
@pytest.mark.parametrize("backwards", [False, True])
def test_unwinding_first_leg_is_within_the_limits(phi, backwards):
    ctx = RouteContext(CAR, index="curvature")
    q = np.array([2.0, 3.0, 0.4, phi])
    x, y, th = _unwind_pose(ctx, q, backwards)
    # the heading turned the way the wheels point (forwards) or against it (backwards)
    turn = math.remainder(th - q[2], 2 * math.pi)
    assert np.sign(turn) == np.sign(phi) * (-1 if backwards else 1)
    legs = check_legs(
        ctx, np.array([q[:2], [x, y]]), [-1 if backwards else 1], [q[2], th], [phi, 0.0],
        samples=401,
    )
    assert legs.feasible[0], (legs.peak_steer, legs.peak_steer_rate)


def test_target_whose_approach_stops_short_is_revisited_not_visited():
    wps = np.array([[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [8.0, 0.0, 0.0]])
    calls: list[int] = []

    def approach(state, target, reverse, reroute=False):
        calls.append(target)
        if target == 1 and calls.count(1) == 1:
            return []  # no drivable leg from here: the first attempt fails without motion
        # the revisit from the last waypoint: straight back
        return [SubGoal(Pose(*wps[target]), 0.0, target == 1)]

    res = run_patrol(
        wps, [1, 1], np.zeros(4), CAR, [], Sensor(5.0),
        free_space_executor(CAR, 0.5, 0.02, "curvature"),
        SimulationOptions(dt=0.02, max_revisits=1), index="curvature", approach=approach,
    )
    assert calls == [1, 2, 1]
    assert [v for v, _ in res.visits] == [0, 2, 1] and res.skipped == ()


def test_unstick_leg_moves_off_a_state_facing_the_wall_at_full_lock():
    ctx = RouteContext(CAR, region=BOX, index="curvature")
    q = np.array([0.45, 3.0, math.pi - 0.3, CAR.max_steer])  # 0.45 m from the west wall
    legs = unstick_legs(q, ctx)
    assert len(legs) == 1
    sub = legs[0]
    assert sub.steer == 0.0 and math.hypot(sub.pose.x - q[0], sub.pose.y - q[1]) > 0.1
    checked = check_legs(
        ctx, np.array([q[:2], [sub.pose.x, sub.pose.y]]), [-1 if sub.reverse else 1],
        [q[2], sub.pose.theta], [q[3], 0.0], samples=401,
    )
    assert checked.feasible[0] and checked.outside.max() == 0.0
