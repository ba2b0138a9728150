"""Tests of the independent verifier: it must catch collisions and steering violations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.trajectory.problem import MeasuredObstacle, build_problem
from coverage_opt.trajectory.verify import verify

UNIT = Vehicle(wheelbase=1.0, radius=0.5, max_steer=1.5)
STRAIGHT = ([0.0, 0.0, 0.0, 0.0], [10.0, 0.0, 0.0, 0.0])
S1 = build_problem(*STRAIGHT, 0.0, 10.0, UNIT, [MeasuredObstacle((5, 0), (0, 0), 0.0)])


def test_straight_path_through_the_obstacle_is_rejected() -> None:
    check = verify(S1, 0.0)
    # the guide point passes the centre: clearance = 0 - (r0 + r_i) = -0.5 exactly
    assert not check.ok and not check.clearance_ok and not check.margin_ok
    assert check.min_clearance == pytest.approx(-0.5, abs=1e-9)
    assert check.min_margin == pytest.approx(-1.0, abs=1e-9)
    assert check.worst_time == pytest.approx(4.5, abs=1e-6)  # guide point is l/2 ahead
    assert "clearance" in check.message


def test_grazing_answer_has_zero_rear_margin_exactly() -> None:
    check = verify(S1, -64.0)
    assert check.ok and check.margin_ok
    assert abs(check.min_margin) < 1e-12  # analytic closest approach of the rear axle
    assert check.min_clearance > 0.3  # the sufficient margin is conservative
    assert check.n_points >= 10 * S1.n_samples


def test_sufficient_margin_and_true_constraint_are_reported_separately() -> None:
    check = verify(S1, -60.0)  # inside the rear-axle forbidden interval, guide point clear
    assert check.ok and check.clearance_ok and not check.margin_ok
    assert check.min_margin == pytest.approx(60.0 / 64.0 - 1.0, abs=1e-6)
    assert "sufficient" in check.message


def test_steering_violation_is_caught() -> None:
    prob = build_problem(*STRAIGHT, 0.0, 10.0, Vehicle(max_steer=0.3))
    alpha = 600.0
    check = verify(prob, alpha)
    # independent estimate of max |phi| on a fine grid
    z1 = np.linspace(0.0, 10.0, 100001)
    f1 = prob.family.evaluate(z1, alpha, 1)
    f2 = prob.family.evaluate(z1, alpha, 2)
    phi = np.abs(np.arctan(f2 / (1.0 + f1**2) ** 1.5))
    assert check.max_abs_phi == pytest.approx(phi.max(), rel=1e-8)
    assert not check.steering_ok and not check.ok and "phi" in check.message


def test_moving_obstacle_closest_approach_between_samples() -> None:
    # a fast crossing obstacle: its closest approach falls between coarse grid points
    ob = MeasuredObstacle((5.0, -6.0), (0.0, 1.3), 0.3)
    prob = build_problem(*STRAIGHT, 0.0, 10.0, UNIT, [ob], n_samples=3)
    check = verify(prob, 0.0, density=10)
    t = np.linspace(0.0, 10.0, 200001)
    guide_x = t + 0.5  # straight path: guide point l/2 ahead of the rear axle
    d = np.hypot(guide_x - 5.0, -(-6.0 + 1.3 * t)) - (0.5 + 0.3)
    assert check.min_clearance == pytest.approx(d.min(), abs=1e-8)


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="alpha must be finite"):
        verify(S1, math.nan)
    with pytest.raises(ValueError, match="density"):
        verify(S1, 0.0, density=5)
