"""Leg geometry of the simulation: mirror symmetry of model (12) and approach poses."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from coverage_opt.motion.vehicle import Vehicle, kinematics
from coverage_opt.sim.config import SimulationOptions
from coverage_opt.sim.legs import approach_poses, mirror_inputs, mirror_states
from coverage_opt.types import Pose

VEH = Vehicle(wheelbase=1.2, wheel_radius=0.2, radius=0.5, max_steer=0.6)


def _integrate(q0, u_of_t, t_end=6.0):
    sol = solve_ivp(
        lambda t, q: kinematics(q, u_of_t(t), VEH),
        (0.0, t_end),
        q0,
        rtol=1e-11,
        atol=1e-12,
        dense_output=True,
        method="DOP853",
    )
    return sol.sol(np.linspace(0.0, t_end, 61)).T


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_mirrored_car_drives_the_same_motion_backwards(seed):
    """Integrating the mirror with -u and mirroring back equals integrating the real car."""
    rng = np.random.default_rng(seed)
    q0 = np.array([*rng.normal(size=2), rng.uniform(-3, 3), rng.uniform(-0.4, 0.4)])
    a, w = rng.normal(size=2), rng.uniform(0.5, 2.0)

    def u(t):
        return np.array([-3.0 + a[0] * math.sin(w * t), 0.2 * a[1] * math.cos(w * t)])

    real = _integrate(q0, u)
    mirrored = _integrate(mirror_states(q0, VEH.wheelbase), lambda t: mirror_inputs(u(t)))
    back = mirror_states(mirrored, VEH.wheelbase)
    assert np.allclose(back[:, :2], real[:, :2], atol=1e-8)
    assert np.allclose(np.cos(back[:, 2] - real[:, 2]), 1.0, atol=1e-12)
    assert np.allclose(back[:, 3], real[:, 3], atol=1e-9)
    # the real car drives backwards (u1 < 0): its mirror drives forwards
    assert np.all(mirror_inputs(np.array([u(0.0)]))[:, 0] > 0)


def test_approach_direct_leg():
    opt = SimulationOptions()
    subs = approach_poses(np.array([0.0, 0.0, 0.3, 0.0]), Pose(4.0, 1.0, 0.2), VEH, opt)
    assert subs == [(Pose(4.0, 1.0, 0.2), False)]


def _check_drivable(q0, subs, opt):
    """Every sub-leg starts and ends within the offsets of its own direction."""
    x, y, th = q0
    for pose, rev in subs:
        d = math.atan2(pose.y - y, pose.x - x)
        flip = math.pi if rev else 0.0
        assert abs(math.remainder(d - th - flip, 2 * math.pi)) <= opt.max_start_offset + 1e-9
        assert abs(math.remainder(d - pose.theta - flip, 2 * math.pi)) <= opt.max_goal_offset + 1e-9
        x, y, th = pose.x, pose.y, pose.theta


@pytest.mark.parametrize("heading", [math.pi, 2.0, -2.5, math.pi / 2])
@pytest.mark.parametrize("goal_heading", [0.0, math.pi, -math.pi / 2])
def test_approach_follows_a_dubins_path_of_drivable_pieces(heading, goal_heading):
    opt = SimulationOptions()
    q = np.array([0.0, 0.0, heading, 0.0])
    goal = Pose(6.0, 0.0, goal_heading)
    subs = approach_poses(q, goal, VEH, opt)
    assert subs[-1] == (goal, False)  # the goal itself, with its own heading
    if len(subs) > 1:
        _check_drivable((0.0, 0.0, heading), subs, opt)
        # pieces of at most pi/3 of turn
        th = heading
        for pose, _ in subs:
            assert abs(math.remainder(pose.theta - th, 2 * math.pi)) <= math.pi / 3 + 1e-9
            th = pose.theta


def test_approach_close_goal_behind():
    """The start leg case: the first waypoint 1.5 m behind-right of the start pose."""
    opt = SimulationOptions()
    subs = approach_poses(np.array([1.5, 1.5, 0.0, 0.0]), Pose(1.5, 0.0, math.pi / 2), VEH, opt)
    _check_drivable((1.5, 1.5, 0.0), subs, opt)
    assert subs[-1][0] == Pose(1.5, 0.0, math.pi / 2)
    radius = opt.turn_radius_factor * VEH.min_turning_radius
    length = sum(
        math.hypot(b[0].x - a[0].x, b[0].y - a[0].y) for a, b in zip(subs, subs[1:], strict=False)
    )
    assert length < 4 * math.pi * radius  # at most about one loop, not circling


def test_reverse_kept_only_when_backing_out_makes_sense():
    opt = SimulationOptions()
    # facing +x at (5, 0), backing out to (0, 0) keeps facing +x
    subs = approach_poses(np.array([5.0, 0.0, 0.0, 0.0]), Pose(0.0, 0.0, 0.0), VEH, opt, True)
    assert subs == [(Pose(0.0, 0.0, 0.0), True)]
    # facing -x: backing out is impossible, so drive forwards to the goal pose
    subs = approach_poses(np.array([5.0, 0.0, math.pi, 0.0]), Pose(0.0, 0.0, 0.0), VEH, opt, True)
    assert all(not rev for _, rev in subs) and subs[-1][0] == Pose(0.0, 0.0, 0.0)
    _check_drivable((5.0, 0.0, math.pi), subs, opt)


def test_bad_options():
    with pytest.raises(ValueError, match="dt"):
        SimulationOptions(dt=0.0)
    with pytest.raises(ValueError, match="max_start_offset"):
        SimulationOptions(max_start_offset=2.0)
    with pytest.raises(ValueError, match="max_revisits"):
        SimulationOptions(max_revisits=-1)
