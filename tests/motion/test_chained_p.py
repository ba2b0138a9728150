"""The family with p free coefficients (method notes §8b): boundary conditions, exact index
forms, the tracking form, and p = 1 unchanged."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.polynomial import polynomial as P
from scipy.integrate import quad

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.chained import PolynomialFamily, shift_polynomial
from coverage_opt.motion.leg import plan_leg
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.types import Pose
from tests.motion.test_chained import boundaries


@settings(max_examples=60, deadline=None)
@given(boundaries(), st.integers(2, 6), st.integers(0, 2**31 - 1))
def test_boundary_values_hold_for_every_member(bc: tuple, p: int, seed: int) -> None:
    za, zb = bc
    fam = PolynomialFamily.from_boundary(za, zb, p)
    alpha = np.random.default_rng(seed).uniform(-50.0, 50.0, p)
    for z in (za, zb):
        state = fam.chained_state(z[0], alpha)
        scale = 1.0 + np.abs(alpha).sum() / min(1.0, abs(fam.length)) ** 2
        np.testing.assert_allclose(state, z, rtol=1e-9, atol=1e-9 * scale * (1 + np.abs(z).max()))


@settings(max_examples=40, deadline=None)
@given(boundaries(), st.integers(1, 4), st.sampled_from(["length", "curvature"]))
def test_index_form_matches_quadrature(bc: tuple, p: int, index: str) -> None:
    za, zb = bc
    fam = PolynomialFamily.from_boundary(za, zb, p)
    alpha = np.linspace(-2.0, 3.0, p)
    q_mat, q, q0 = fam.index_form(index)  # type: ignore[arg-type]
    m = 1 if index == "length" else 2
    lo, hi = sorted((za[0], zb[0]))
    want = quad(lambda z: fam.evaluate(z, alpha, m) ** 2, lo, hi, epsabs=0, epsrel=1e-12)[0]
    got = alpha @ q_mat @ alpha + q @ alpha + q0
    assert got == pytest.approx(want, rel=1e-8, abs=1e-10 * (1.0 + abs(q0)))
    assert np.all(np.linalg.eigvalsh(q_mat) > 0.0)  # convex in every coefficient


def test_p1_forms_are_the_paper_family_bit_for_bit() -> None:
    za, zb = np.array([0.0, 0.1, 0.4, 0.0]), np.array([9.0, -0.2, 0.0, 1.5])
    fam = PolynomialFamily.from_boundary(za, zb)
    q_mat, q, q0 = fam.index_form("length")
    assert (q_mat[0, 0], q[0], q0) == fam.index_quadratic("length")
    z = np.linspace(0.0, 9.0, 11)
    b, h = fam.base_and_direction(z, 2)
    b2, hs = fam.base_and_directions(z, 2)
    assert np.array_equal(b, b2) and np.array_equal(h, hs[:, 0])
    assert np.array_equal(fam.evaluate(z, 0.3), fam.evaluate(z, [0.3]))
    with pytest.raises(InvalidParameterError, match="index_form"):
        PolynomialFamily.from_boundary(za, zb, 2).index_quadratic("length")


def test_directions_are_powers_times_h() -> None:
    za, zb = np.array([1.0, 0.0, 0.0, 0.0]), np.array([6.0, 0.0, 0.0, 0.0])
    fam = PolynomialFamily.from_boundary(za, zb, 4)
    z = np.linspace(1.0, 6.0, 13)
    s = (z - 1.0) / 5.0
    for k in range(3):
        _, hs = fam.base_and_directions(z, k)
        for j in range(4):
            want = P.polyval(s, P.polyder(fam.directions[j], k)) / 5.0**k
            np.testing.assert_allclose(hs[:, j], want, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(fam.base_and_directions(z)[1][:, 2], s**2 * s**3 * (s - 1) ** 3)


def test_tracking_minimiser_is_the_previous_member_after_a_replan() -> None:
    """A re-plan from a state on the previous member, to the same goal: the previous member
    is in the new family (F_prev - F0_new has triple roots at both ends) and minimises
    the tracking form, for any p and either index."""
    za, zb = np.array([0.0, 0.05, 0.3, 0.0]), np.array([8.0, 0.0, -0.1, 0.7])
    for p in (1, 2, 3):
        fam = PolynomialFamily.from_boundary(za, zb, p)
        alpha = np.array([3.0, -2.0, 1.5][:p])
        for z1 in (1.0, 4.0, 7.9):
            new = PolynomialFamily.from_boundary(fam.chained_state(z1, alpha), zb, p)
            ref = shift_polynomial(fam.coefficients(alpha), fam.x0, fam.length, new.x0, new.length)
            for index in ("length", "curvature"):
                a_new = new.optimal_coefficients(index, ref)
                zz = np.linspace(z1, 8.0, 9)
                scale = 1.0 + np.abs(fam.evaluate(zz, alpha)).max()
                np.testing.assert_allclose(
                    new.evaluate(zz, a_new), fam.evaluate(zz, alpha), atol=1e-9 * scale
                )
                _, _, q0 = new.index_form(index, ref)
                q_mat, q, _ = new.index_form(index, ref)
                assert a_new @ q_mat @ a_new + q @ a_new + q0 == pytest.approx(0.0, abs=1e-9)


def test_shift_polynomial_round_trip() -> None:
    c = np.array([0.3, -1.0, 2.0, 0.5, -0.25])
    there = shift_polynomial(c, 2.0, 5.0, 4.0, 1.5)
    back = shift_polynomial(there, 4.0, 1.5, 2.0, 5.0)
    np.testing.assert_allclose(back, c, rtol=1e-12, atol=1e-13)
    z = np.linspace(4.0, 5.5, 5)
    np.testing.assert_allclose(
        P.polyval((z - 4.0) / 1.5, there), P.polyval((z - 2.0) / 5.0, c), rtol=1e-13
    )


def test_bad_free_coefficients_and_member_sizes_are_clear_errors() -> None:
    za, zb = [0, 0, 0, 0], [5, 0, 0, 0]
    for bad in (0, 7, 1.5, True, "2"):
        with pytest.raises(InvalidParameterError, match="free_coefficients must be an integer"):
            PolynomialFamily.from_boundary(za, zb, bad)  # type: ignore[arg-type]
    fam = PolynomialFamily.from_boundary(za, zb, 3)
    with pytest.raises(InvalidParameterError, match="3 free coefficients, got 2 values"):
        fam.evaluate(1.0, [1.0, 2.0])
    with pytest.raises(InvalidParameterError, match="finite"):
        fam.coefficients([1.0, np.nan, 0.0])


def test_plan_leg_with_p_coefficients_meets_the_chained_system() -> None:
    veh = Vehicle(wheelbase=0.8, max_steer_rate=None)
    plan = plan_leg(Pose(0, 0, 0.3), Pose(7, 1, -0.2), veh, free_coefficients=3)
    assert plan.free_coefficients == 3
    alpha = np.array([5.0, -20.0, 12.0])
    t = np.linspace(plan.t_start, plan.t_arrival, 7)
    # v2 = F''' v1 and the map (15) give the inputs; the scalar input function agrees
    u = plan.inputs(t, alpha)
    fn = plan.input_function(alpha)
    np.testing.assert_allclose([fn(float(tk)) for tk in t], u, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(plan.states(plan.t_arrival, alpha)[:3], (7, 1, -0.2), atol=1e-9)
