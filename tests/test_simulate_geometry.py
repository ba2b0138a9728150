"""Leg geometry of the simulation: mirror symmetry of model (12) and approach poses."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from coverage_opt.simulate import SimulationOptions, approach_poses, mirror_inputs, mirror_states
from coverage_opt.types import Pose
from coverage_opt.vehicle import Vehicle, kinematics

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


@pytest.mark.parametrize("heading", [math.pi, 2.0, -2.5, math.pi / 2])
def test_approach_turns_until_the_goal_is_ahead(heading):
    opt = SimulationOptions()
    q = np.array([0.0, 0.0, heading, 0.0])
    goal = Pose(6.0, 0.0, 0.0)
    subs = approach_poses(q, goal, VEH, opt)
    assert subs[-1][0].x == 6.0 and len(subs) >= 2
    x, y, th = 0.0, 0.0, heading
    radius = opt.turn_radius_factor * VEH.min_turning_radius
    for pose, rev in subs:
        assert not rev
        d = math.atan2(pose.y - y, pose.x - x)
        # every sub-leg is drivable: both headings within the limits of its direction
        assert abs((d - th + math.pi) % (2 * math.pi) - math.pi) <= opt.max_start_offset + 1e-12
        assert abs((pose.theta - d + math.pi) % (2 * math.pi) - math.pi) <= max(
            opt.max_goal_offset, math.pi / 6 + 1e-12
        )
        if pose is not subs[-1][0]:
            assert math.hypot(pose.x - x, pose.y - y) <= 2 * radius + 1e-12
        x, y, th = pose.x, pose.y, pose.theta


def test_approach_replaces_a_goal_heading_facing_away():
    opt = SimulationOptions()
    subs = approach_poses(np.array([0.0, 0.0, 0.0, 0.0]), Pose(5.0, 0.0, math.pi), VEH, opt)
    assert subs == [(Pose(5.0, 0.0, 0.0), False)]


def test_reverse_kept_only_when_backing_out_makes_sense():
    opt = SimulationOptions()
    # facing +x at (5, 0), backing out to (0, 0) keeps facing +x
    subs = approach_poses(np.array([5.0, 0.0, 0.0, 0.0]), Pose(0.0, 0.0, 0.0), VEH, opt, True)
    assert subs == [(Pose(0.0, 0.0, 0.0), True)]
    # facing -x: the goal is ahead, so drive forwards instead
    subs = approach_poses(np.array([5.0, 0.0, math.pi, 0.0]), Pose(0.0, 0.0, 0.0), VEH, opt, True)
    assert subs[-1][1] is False and math.cos(subs[-1][0].theta) == pytest.approx(-1.0)


def test_bad_options():
    with pytest.raises(ValueError, match="dt"):
        SimulationOptions(dt=0.0)
    with pytest.raises(ValueError, match="max_start_offset"):
        SimulationOptions(max_start_offset=2.0)
    with pytest.raises(ValueError, match="max_revisits"):
        SimulationOptions(max_revisits=-1)
