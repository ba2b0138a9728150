"""Tests of the polynomial family F = F0 + a6 h (method notes §2, §5, §6) in normalised form."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.polynomial import polynomial as P
from scipy.integrate import quad

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.chained import INDEX_ORDER, PolynomialFamily

# Boundary data: z1 [m], z2 = F'' [1/m], z3 = F' [-], z4 = F [m].
z1s = st.floats(-200.0, 200.0)
lengths = st.one_of(st.floats(0.5, 60.0), st.floats(-60.0, -0.5))  # includes D < 0
slopes = st.floats(-3.0, 3.0)
curvs = st.floats(-2.0, 2.0)
ords = st.floats(-50.0, 50.0)


@st.composite
def boundaries(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray]:
    x0 = draw(z1s)
    d = draw(lengths)
    za = np.array([x0, draw(curvs), draw(slopes), draw(ords)])
    zb = np.array([x0 + d, draw(curvs), draw(slopes), draw(ords)])
    return za, zb


def closed_form_a6(za: np.ndarray, zb: np.ndarray, m: int) -> float:
    """Method notes §5 closed forms (tan theta = z3, z2 = F'')."""
    d = zb[0] - za[0]
    if m == 1:
        return 11.0 / (12.0 * d**5) * (8.0 * (za[2] - zb[2]) + d * (za[1] + zb[1]))
    return 3.0 / (4.0 * d**5) * (2.0 * (za[2] - zb[2]) + d * (za[1] + zb[1]))


# ---------------------------------------------------------------------- boundary values
@settings(max_examples=100, deadline=None)
@given(boundaries(), st.floats(-1e3, 1e3))
def test_boundary_values_hold_for_every_alpha(bc: tuple, alpha: float) -> None:
    za, zb = bc
    fam = PolynomialFamily.from_boundary(za, zb)
    for z in (za, zb):
        state = fam.chained_state(z[0], alpha)
        scale = 1.0 + abs(alpha) / min(1.0, abs(fam.length)) ** 2
        np.testing.assert_allclose(state, z, rtol=1e-9, atol=1e-9 * scale * (1 + np.abs(z).max()))


@settings(max_examples=50, deadline=None)
@given(boundaries())
def test_direction_is_h_over_d6(bc: tuple) -> None:
    za, zb = bc
    fam = PolynomialFamily.from_boundary(za, zb)
    x0, xf, d = za[0], zb[0], zb[0] - za[0]
    z = np.linspace(min(x0, xf), max(x0, xf), 41)
    _, hdir = fam.base_and_direction(z)
    h = (z - x0) ** 3 * (z - xf) ** 3
    np.testing.assert_allclose(hdir * d**6, h, rtol=1e-9, atol=1e-12 * abs(d) ** 6)
    inner = hdir[1:-1]
    assert np.all(inner < 0.0)  # h < 0 strictly inside, either sign of D
    mid = fam.evaluate(0.5 * (x0 + xf), 1.0) - fam.evaluate(0.5 * (x0 + xf), 0.0)
    assert mid == pytest.approx(-1.0 / 64.0, rel=1e-12)  # |h| = D^6/64 at the midpoint


@settings(max_examples=50, deadline=None)
@given(boundaries(), st.floats(-100.0, 100.0), st.integers(0, 6))
def test_derivatives_match_numpy_polynomial(bc: tuple, alpha: float, k: int) -> None:
    """base_and_direction(z, k) = k-th z1-derivative of the member, checked via raw powers."""
    za, zb = bc
    fam = PolynomialFamily.from_boundary(za, zb)
    # shift to x0 = 0 so the raw-power check itself is well conditioned
    fam0 = PolynomialFamily.from_boundary(za - [za[0], 0, 0, 0], zb - [za[0], 0, 0, 0])
    raw = fam0.raw_coefficients(alpha)
    assert raw[6] == pytest.approx(fam0.a6_from_alpha(alpha), rel=1e-12, abs=1e-300)
    z = np.linspace(0.0, fam0.length, 9)
    expect = P.polyval(z, P.polyder(raw, k))
    got = fam.evaluate(z + za[0], alpha, k)
    scale = np.abs(expect).max() + np.abs(P.polyval(z, np.abs(P.polyder(raw, k)))).max() * 1e-3
    np.testing.assert_allclose(got, expect, atol=1e-8 * (1.0 + scale))
    b, h = fam.base_and_direction(z + za[0], k)
    np.testing.assert_allclose(b + alpha * h, got, rtol=1e-13, atol=1e-13)


def test_straight_boundary_gives_zero_base() -> None:
    fam = PolynomialFamily.from_boundary([0, 0, 0, 0], [10, 0, 0, 0])
    np.testing.assert_array_equal(fam.base, np.zeros(7))
    assert fam.optimal_a6("length") == 0.0 and fam.optimal_a6("curvature") == 0.0


# ---------------------------------------------------------------------- index
@settings(max_examples=40, deadline=None)
@given(boundaries(), st.floats(-50.0, 50.0), st.sampled_from(["length", "curvature"]))
def test_index_quadratic_matches_quadrature(bc: tuple, alpha: float, index: str) -> None:
    za, zb = bc
    fam = PolynomialFamily.from_boundary(za, zb)
    m = INDEX_ORDER[index]
    lo, hi = sorted((za[0], zb[0]))
    numeric, err = quad(lambda z: float(fam.evaluate(z, alpha, m)) ** 2, lo, hi, limit=200)
    q2, q1, q0 = fam.index_quadratic(index)  # type: ignore[arg-type]
    assert q2 > 0.0
    assert q2 * alpha**2 + q1 * alpha + q0 == pytest.approx(numeric, rel=1e-9, abs=1e-12)
    assert fam.index_value(alpha, index) == pytest.approx(numeric, rel=1e-9, abs=1e-12)  # type: ignore[arg-type]


@settings(max_examples=50, deadline=None)
@given(lengths)
def test_direction_energy_closed_forms(d: float) -> None:
    """int h'^2 = D^11/770 and int h''^2 = 2 D^9/35 (in alpha: divided by D^12)."""
    fam = PolynomialFamily.from_boundary([1.0, 0, 0, 0], [1.0 + d, 0, 0, 0])
    q2_len, _, _ = fam.index_quadratic("length")
    q2_curv, _, _ = fam.index_quadratic("curvature")
    assert q2_len * d**12 == pytest.approx(abs(d) ** 11 / 770.0, rel=1e-12)
    assert q2_curv * d**12 == pytest.approx(2.0 * abs(d) ** 9 / 35.0, rel=1e-12)


@settings(max_examples=100, deadline=None)
@given(boundaries(), st.sampled_from([1, 2]))
def test_optimal_a6_matches_closed_form(bc: tuple, m: int) -> None:
    za, zb = bc
    fam = PolynomialFamily.from_boundary(za, zb)
    index = "length" if m == 1 else "curvature"
    expected = closed_form_a6(za, zb, m)
    d = fam.length
    # Rounding scale: the normalised boundary data |Delta|, |d0|, |e0|, |d1|, |e1| [m] (the base
    # coefficients), converted to a6 units by D^6; the moved family below has |Delta| + 10.
    data = abs(zb[3] - za[3]) + 10.0 + abs(d) * (abs(za[2]) + abs(zb[2]))
    data += d * d * (abs(za[1]) + abs(zb[1]))
    tol = 1e-12 * data / d**6
    assert fam.optimal_a6(index) == pytest.approx(expected, rel=1e-10, abs=tol)  # type: ignore[arg-type]
    # the minimiser is independent of the end ordinates y0, yf (method notes §5)
    moved = PolynomialFamily.from_boundary(za + [0, 0, 0, 7.0], zb - [0, 0, 0, 3.0])
    assert moved.optimal_a6(index) == pytest.approx(expected, rel=1e-10, abs=tol)  # type: ignore[arg-type]
    # it really minimises J
    a = fam.optimal_alpha(index)  # type: ignore[arg-type]
    j = fam.index_value(a, index)  # type: ignore[arg-type]
    for da in (-1e-3, 1e-3):
        assert fam.index_value(a + da * (1 + abs(a)), index) > j  # type: ignore[arg-type]


def test_closed_form_m1_m2_examples() -> None:
    """Hand-evaluated closed forms: m = 1 and m = 2 with curvature at both ends."""
    za = np.array([0.0, 0.05, 0.5, 1.0])
    zb = np.array([8.0, -0.02, -0.25, 3.0])
    fam = PolynomialFamily.from_boundary(za, zb)
    # m = 1: 11/(12*8^5) * (8*(0.5+0.25) + 8*(0.03)) = 11/393216 * 6.24
    assert fam.optimal_a6("length") == pytest.approx(11.0 / 393216.0 * 6.24, rel=1e-12)
    # m = 2: 3/(4*8^5) * (2*0.75 + 8*0.03) = 3/131072 * 1.74
    assert fam.optimal_a6("curvature") == pytest.approx(3.0 / 131072.0 * 1.74, rel=1e-12)


def test_reference_scenario_s3() -> None:
    """Method notes §6 S3: x0 = 0, xf = 10, theta0 = pi/4, thetaf = 0, phi = 0."""
    fam = PolynomialFamily.from_boundary([0.0, 0.0, math.tan(math.pi / 4), 0.0], [10, 0, 0, 0])
    assert fam.optimal_a6("length") == pytest.approx(7.3333e-5, rel=1e-4)
    assert fam.optimal_a6("length") == pytest.approx(11.0 * 8.0 / 12.0 / 1e5, rel=1e-12)
    assert fam.optimal_a6("curvature") == pytest.approx(1.5e-5, rel=1e-12)


def test_reference_scenario_s0() -> None:
    fam = PolynomialFamily.from_boundary([0.0, 0.0, 0.0, 0.0], [10.0, 0.0, 0.0, 0.0])
    assert fam.optimal_a6("length") == 0.0
    np.testing.assert_array_equal(fam.evaluate(np.linspace(0, 10, 5), 0.0), np.zeros(5))


def test_alpha_a6_conversion() -> None:
    fam = PolynomialFamily.from_boundary([2.0, 0, 0, 0], [-1.0, 0, 0, 0])  # D = -3
    assert fam.length == -3.0
    assert fam.alpha_from_a6(1.0) == 729.0
    assert fam.a6_from_alpha(729.0) == 1.0


# ---------------------------------------------------------------------- errors
def test_family_rejects_bad_input() -> None:
    with pytest.raises(InvalidParameterError, match="z1 must differ"):
        PolynomialFamily.from_boundary([1.0, 0, 0, 0], [1.0, 0, 1, 0])
    with pytest.raises(InvalidParameterError, match="shape"):
        PolynomialFamily.from_boundary([1.0, 0, 0], [2.0, 0, 0, 0])
    with pytest.raises(InvalidParameterError, match="finite"):
        PolynomialFamily.from_boundary([0.0, 0, math.inf, 0], [2.0, 0, 0, 0])
    fam = PolynomialFamily.from_boundary([0.0, 0, 0, 0], [2.0, 0, 0, 0])
    with pytest.raises(InvalidParameterError, match="index"):
        fam.index_quadratic("energy")  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match="derivative"):
        fam.base_and_direction(1.0, 7)


# ---------------------------------------------------------------------- equality
def test_family_equality_is_exact_value_equality_and_consistent_with_hash() -> None:
    za, zb = [0.0, 0.1, 0.5, 0.0], [10.0, 0.0, 0.0, 2.0]
    a = PolynomialFamily.from_boundary(za, zb)
    b = PolynomialFamily.from_boundary(np.array(za), np.array(zb))
    assert a is not b and a.base is not b.base
    assert a == b and not (a != b) and hash(a) == hash(b)
    assert len({a, b}) == 1 and {a: 1}[b] == 1
    # a change of any boundary value by 1e-9 gives a different family
    for k in range(4):
        zc = list(zb)
        zc[k] += 1e-9
        c = PolynomialFamily.from_boundary(za, zc)
        assert c != a and not (c == a)
    assert (a == "family") is False and a != None  # noqa: E711 - compare with a non-family
    # 0.0 and -0.0 are equal, so they must hash alike
    pos = PolynomialFamily(0.0, 1.0, np.array([0.0, 1.0, 0, 0, 0, 0, 0]))
    neg = PolynomialFamily(0.0, 1.0, np.array([-0.0, 1.0, 0, 0, 0, 0, 0]))
    assert pos == neg and hash(pos) == hash(neg)


def test_family_base_is_a_read_only_copy() -> None:
    coeffs = np.array([0.0, 1.0, 0, 0, 0, 0, 0])
    fam = PolynomialFamily(0.0, 1.0, coeffs)
    coeffs[1] = 5.0  # the caller's array changing does not change the family
    assert fam.base[1] == 1.0 and fam == PolynomialFamily(0.0, 1.0, [0.0, 1.0, 0, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="read-only"):
        fam.base[0] = 1.0
