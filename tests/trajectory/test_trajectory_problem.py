"""Tests of coverage_opt.trajectory.problem: windows, clearance quadratics, steering data."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.polynomial import polynomial as P

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.chained import PolynomialFamily
from coverage_opt.motion.vehicle import Vehicle, chained_to_state
from coverage_opt.trajectory.problem import MeasuredObstacle, build_problem

# margin rho = r_i + r0 + l/2 = 0 + 0.5 + 0.5 = 1 (method notes §6)
UNIT = Vehicle(wheelbase=1.0, radius=0.5, max_steer=1.5)
STRAIGHT = ([0.0, 0.0, 0.0, 0.0], [10.0, 0.0, 0.0, 0.0])


def test_free_space_index_matches_family_and_closed_form() -> None:
    za, zb = [0.0, 0.0, 1.0, 0.0], [10.0, 0.0, 0.0, 0.0]  # theta0 = pi/4
    for index, a6_exact in (("length", 11 / 12 * 8 / 1e5), ("curvature", 0.75 * 2 / 1e5)):
        prob = build_problem(za, zb, 0.0, 10.0, UNIT, index=index)
        fam = PolynomialFamily.from_boundary(za, zb)
        np.testing.assert_allclose(
            (prob.q2, prob.q1, prob.q0), fam.index_quadratic(index), rtol=1e-12, atol=1e-14
        )
        assert prob.a6_from_alpha(prob.alpha_star) == pytest.approx(a6_exact, rel=1e-10)
        assert prob.n_obstacles == 0 and prob.g2.shape == (0, 200)


def test_static_obstacle_window_and_roots_match_method_notes() -> None:
    prob = build_problem(*STRAIGHT, 0.0, 10.0, UNIT, [MeasuredObstacle((5, 0), (0, 0), 0.0)])
    np.testing.assert_allclose(prob.window, [[4.0, 6.0]])  # |z1 - 5| <= 1, v1 = 1
    assert prob.margin.tolist() == [1.0]
    # at every sample: roots of g2 a^2 + g1 a + g0 are (Dy0 -+ w)/|d| and Dx^2 + w^2 = 1
    dx = prob.tau[0] - 5.0
    np.testing.assert_allclose(prob.half_width[0] ** 2 + dx**2, 1.0, atol=1e-12)
    disc = prob.g1**2 - 4 * prob.g2 * prob.g0
    np.testing.assert_allclose(disc, 4 * prob.g2 * (1.0 - dx**2), rtol=1e-9, atol=1e-30)
    # the widest chord is at the midpoint: forbidden (-64, 64) in alpha (a6 +- 6.4e-5)
    mag = -prob.lateral1[0]
    assert np.max(prob.half_width[0] / mag) <= 64.0 + 1e-12


def test_head_on_mover_window() -> None:
    prob = build_problem(*STRAIGHT, 0.0, 10.0, UNIT, [MeasuredObstacle((10, 0), (-1, 0), 0.0)])
    np.testing.assert_allclose(prob.window, [[4.5, 5.5]])
    # samples lie inside the window, are increasing and start/end at its ends
    tau = prob.tau[0]
    assert tau[0] == 4.5 and tau[-1] == 5.5 and np.all(np.diff(tau) > 0)


def test_clearance_quadratic_equals_direct_distance() -> None:
    obs = [
        MeasuredObstacle((4.0, 0.6), (0.3, -0.1), 0.4),
        MeasuredObstacle((7, -1), (-1, 0.2), 0.2),
    ]
    za, zb = [0.0, 0.05, 0.2, 0.0], [10.0, 0.0, -0.1, 1.0]
    prob = build_problem(za, zb, 2.0, 14.0, UNIT, obs, n_samples=31)
    fam = PolynomialFamily.from_boundary(za, zb)
    for alpha in (-80.0, 0.0, 35.0):
        for i, ob in enumerate(obs):
            tau = prob.tau[i]
            z1 = za[0] + prob.v1 * tau
            p = np.stack([z1, fam.evaluate(z1, alpha)], axis=1)
            o = np.asarray(ob.center) + np.asarray(ob.velocity) * tau[:, None]
            direct = np.sum((p - o) ** 2, axis=1) - prob.margin[i] ** 2
            np.testing.assert_allclose(prob.clearance_values(alpha)[i], direct, atol=1e-9)


def test_empty_window_gives_inactive_rows() -> None:
    far = MeasuredObstacle((50.0, 0.0), (0.0, 0.0), 0.5)  # never within rho in x
    prob = build_problem(*STRAIGHT, 0.0, 10.0, UNIT, [far], n_samples=7)
    assert not prob.window_active[0] and np.isnan(prob.window[0]).all()
    assert not prob.active.any()
    np.testing.assert_array_equal(prob.g0, np.ones((1, 7)))
    np.testing.assert_array_equal(prob.g2, np.zeros((1, 7)))


def test_steering_data_reproduces_phi() -> None:
    za, zb = [0.0, 0.02, 0.3, 0.0], [8.0, 0.0, -0.2, 1.5]
    prob = build_problem(za, zb, 0.0, 8.0, Vehicle(), n_steer=50)
    fam = prob.family
    alpha = 17.0
    q = chained_to_state(fam.chained_state(prob.steer_z1, alpha), 1.0)
    slope = prob.slope_base + alpha * prob.slope_dir
    curv = prob.curv_base + alpha * prob.curv_dir
    np.testing.assert_allclose(np.tan(q[:, 2]), slope, rtol=1e-12)
    np.testing.assert_allclose(np.tan(q[:, 3]), curv / (1 + slope**2) ** 1.5, rtol=1e-10)
    # the guard: tapered from phi_max at the start to phi_max - margin
    assert prob.steer_phi_limit[0] > Vehicle().max_steer - prob.steer_margin
    assert prob.steer_phi_limit[-1] == pytest.approx(Vehicle().max_steer - 1e-3)
    assert 0.0 < prob.steer_s[0] and prob.steer_s[-1] < 1.0


@settings(max_examples=60, deadline=None)
@given(
    cx=st.floats(-5.0, 20.0),
    cy=st.floats(-3.0, 3.0),
    vx=st.floats(-2.0, 2.0),
    vy=st.floats(-1.0, 1.0),
    r=st.floats(0.0, 1.5),
)
def test_window_is_exactly_where_x_separation_is_small(cx, cy, vx, vy, r) -> None:
    ob = MeasuredObstacle((cx, cy), (vx, vy), r)
    prob = build_problem(*STRAIGHT, 0.0, 10.0, UNIT, [ob], n_samples=9)
    rho = prob.margin[0]
    tau = np.linspace(0.0, 10.0, 2001)
    dx = prob.v1 * tau - (cx + vx * tau)
    inside = np.abs(dx) <= rho - 1e-9
    if prob.window_active[0]:
        lo, hi = prob.window[0]
        assert np.all((tau[inside] >= lo - 1e-9) & (tau[inside] <= hi + 1e-9))
        dx_s = prob.v1 * prob.tau[0] - (cx + vx * prob.tau[0])
        assert np.all(np.abs(dx_s) <= rho + 1e-9)
    else:
        assert not inside.any()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"t_arrival": 0.0}, "t_arrival > t_now"),
        ({"n_samples": 2}, "n_samples"),
        ({"index": "energy"}, "index must be one of"),
        ({"steer_margin": 2.0}, "steer_margin"),
        ({"max_heading": 2.0}, "max_heading"),
        ({"z_goal": [-1.0, 0, 0, 0]}, "z1 must increase"),
        ({"z_now": [0.0, 0.0, math.nan, 0.0]}, "finite chained state"),
        ({"obstacles": [(5.0, 0.0)]}, "MeasuredObstacle"),
    ],
)
def test_bad_input_is_rejected_with_a_clear_message(kwargs, match) -> None:
    args = {
        "z_now": STRAIGHT[0],
        "z_goal": STRAIGHT[1],
        "t_now": 0.0,
        "t_arrival": 10.0,
        "vehicle": UNIT,
        "obstacles": (),
    }
    args.update(kwargs)
    with pytest.raises(InvalidParameterError, match=match):
        build_problem(**args)


def test_measured_obstacle_validation() -> None:
    with pytest.raises(ValueError, match="radius"):
        MeasuredObstacle((0, 0), (0, 0), -1.0)
    with pytest.raises(ValueError, match="pair"):
        MeasuredObstacle((0, 0, 0), (0, 0), 1.0)


def test_small_inherited_deficit_lowers_the_margin_large_one_does_not() -> None:
    from coverage_opt.trajectory.solvers.interval import IntervalSolver

    # the rear axle is 0.9999 m from a static obstacle (margin 1): a sampled plan undercut it
    close = MeasuredObstacle((0.0, 0.9999), (0.0, 0.0), 0.0)
    prob = build_problem(*STRAIGHT, 0.0, 10.0, UNIT, [close])
    assert prob.margin[0] == pytest.approx(0.9999) and prob.margin_deficit[0] == pytest.approx(1e-4)
    res = IntervalSolver().solve(prob)
    assert res.ok  # the plan may continue, not getting closer than now
    strict = build_problem(*STRAIGHT, 0.0, 10.0, UNIT, [close], max_inherited_deficit=0.0)
    assert strict.margin[0] == 1.0 and not IntervalSolver().solve(strict).ok
    # an obstacle 0.5 m away is a real problem: not inherited, no plan
    near = MeasuredObstacle((0.0, 0.5), (0.0, 0.0), 0.0)
    prob = build_problem(*STRAIGHT, 0.0, 10.0, UNIT, [near])
    assert prob.margin[0] == 1.0 and not IntervalSolver().solve(prob).ok


# ---------------------------------------------------------------------- builder mechanics
def test_build_problem_copies_its_states_and_leaves_the_inputs_writable() -> None:
    za, zb = np.array([0.0, 0.01, 0.2, 0.0]), np.array([10.0, 0.0, 0.0, 0.5])
    before = (za.copy(), zb.copy())
    prob = build_problem(za, zb, 0.0, 10.0, UNIT, [MeasuredObstacle((5, 0), (0, 0), 0.0)])
    assert za.flags.writeable and zb.flags.writeable  # the caller's arrays, untouched
    np.testing.assert_array_equal(za, before[0])
    np.testing.assert_array_equal(zb, before[1])
    assert not np.shares_memory(prob.z_now, za) and not np.shares_memory(prob.z_goal, zb)
    za[3] = 9.0  # the caller may reuse its buffer: the problem keeps its own state
    assert prob.z_now[3] == 0.0
    for name in ("z_now", "z_goal", "q_matrix", "q_vector", "coef_star", "margin", "window",
                 "window_active", "tau", "active", "lateral0", "lateral1", "g0", "slope_dir"):
        assert not getattr(prob, name).flags.writeable, name
    assert prob.q_matrix.shape == (1, 1) and prob.q_vector.shape == prob.coef_star.shape == (1,)
    assert (prob.q_matrix[0, 0], prob.q_vector[0], prob.coef_star[0]) == (
        prob.q2, prob.q1, prob.alpha_star
    )


@settings(max_examples=40, deadline=None)
@given(
    z=st.lists(st.floats(-3.0, 3.0), min_size=6, max_size=6),
    length=st.floats(0.5, 30.0),
    p=st.integers(1, 3),
)
def test_builder_family_is_from_boundary_family(z, length, p) -> None:
    """The builder makes its family from the checked states without re-checking them: the
    same family (exact equality, hash, derivatives) as ``from_boundary``."""
    za = [z[0], z[1] * 0.1, z[2], z[3]]
    zb = [z[0] + length, z[4] * 0.1, z[5], 0.0]
    prob = build_problem(za, zb, 0.0, 10.0, UNIT, free_coefficients=p)
    fam = PolynomialFamily.from_boundary(za, zb, p)
    assert prob.family == fam and hash(prob.family) == hash(fam)
    plain = PolynomialFamily(x0=fam.x0, xf=fam.xf, base=fam.base, free_coefficients=p)
    z1 = np.array([z[0], z[0] + 0.3 * length, z[0] + length])
    for k in range(7):  # the base derivatives, computed on first use
        b_new, h_new = prob.family.base_and_direction(z1, k)
        b_old, h_old = plain.base_and_direction(z1, k)
        np.testing.assert_array_equal(b_new, b_old)
        np.testing.assert_array_equal(h_new, h_old)
        oracle = P.polyval((z1 - fam.x0) / fam.length, P.polyder(fam.base, k)) / fam.length**k
        np.testing.assert_allclose(b_new, oracle, rtol=1e-13, atol=1e-13 * np.abs(oracle).max())


def test_builder_rejects_a_goal_not_distinct_from_the_start() -> None:
    with pytest.raises(InvalidParameterError, match="z1 must differ"):
        build_problem([1e3, 0, 0, 0], [1e3 + 1e-10, 0, 0, 0], 0.0, 1.0, UNIT)
    with pytest.raises(InvalidParameterError, match="free_coefficients"):
        build_problem(*STRAIGHT, 0.0, 10.0, UNIT, free_coefficients=7)


def test_signed_zero_window_end_is_the_same_with_and_without_numba() -> None:
    """A window that starts exactly now with the obstacle moving towards the robot ends at
    ``tau = -0.0`` (``0 / rel`` with ``rel < 0``): the compiled windows give numpy's bits,
    signs of zeros included; with a window sampled in time and others in the chord angle."""
    from dataclasses import fields

    pytest.importorskip("numba")
    import unittest.mock as mock

    from coverage_opt.trajectory import clearance

    # rho = 1: an obstacle at x = z1_now + 1 moving at +3 m/s (rel = v1 - vx = -2 < 0)
    obs = [MeasuredObstacle((1.0, 0.0), (3.0, 0.0), 0.0),
           MeasuredObstacle((4.0, 2.0), (0.0, 0.0), 0.0),
           MeasuredObstacle((-30.0, 0.0), (-1.0, 0.0), 0.0),
           MeasuredObstacle((2.0, 1.5), (1.0, 0.0), 0.2)]
    args = (*STRAIGHT, 0.0, 10.0, UNIT, obs)
    compiled = build_problem(*args, n_samples=7)
    assert math.copysign(1.0, compiled.window[0, 1]) == -1.0  # the case under test
    clearance._numba_available.cache_clear()
    try:
        with mock.patch.object(clearance.importlib.util, "find_spec", return_value=None):
            plain = build_problem(*args, n_samples=7)
    finally:
        clearance._numba_available.cache_clear()
    assert clearance._numba_available()
    for f in fields(compiled):
        a, b = getattr(compiled, f.name), getattr(plain, f.name)
        if isinstance(a, np.ndarray):
            np.testing.assert_array_equal(a, b, err_msg=f.name)
            if a.dtype.kind == "f":
                assert np.array_equal(np.signbit(a), np.signbit(b)), f.name
