"""Dubins / Reeds-Shepp distances through OMPL, against closed forms and an independent oracle.

The oracle is a plain re-implementation of the six Dubins words (LSL, RSR, LSR, RSL, RLR, LRL;
Shkel & Lumelsky 2001) written here, sharing no code with OMPL. Closed forms: a straight line has
length d; a single arc of turning angle <= pi is optimal for both models (the heading must change
by that angle and |dtheta/ds| <= 1/r), so the U-turn to (0, 2r, pi) costs pi r and the quarter turn
to (r, r, pi/2) costs pi r / 2; backing up by d costs d with Reeds-Shepp.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from coverage_opt.bench import dubins as dub
from coverage_opt.errors import InvalidParameterError, SolverUnavailableError
from coverage_opt.types import Pose

needs_ompl = pytest.mark.skipif(not dub.ompl_available(), reason="ompl not installed")

TWO_PI = 2.0 * math.pi


def _mod2pi(a: float) -> float:
    # Angles a rounding error below 2 pi are 0: otherwise coincident headings that differ in the
    # last bit would cost a full circle.
    m = a % TWO_PI
    return 0.0 if m > TWO_PI - 1e-12 else m


def reference_dubins(
    p: tuple[float, float, float], q: tuple[float, float, float], r: float
) -> float:
    """Shortest of the six Dubins words, in units of r, times r."""
    dx, dy = q[0] - p[0], q[1] - p[1]
    d = math.hypot(dx, dy) / r
    phi = math.atan2(dy, dx) if d > 0 else 0.0
    a, b = _mod2pi(p[2] - phi), _mod2pi(q[2] - phi)
    sa, sb, ca, cb = math.sin(a), math.sin(b), math.cos(a), math.cos(b)
    cab = math.cos(a - b)
    lengths = []
    p2 = 2 + d * d - 2 * cab + 2 * d * (sa - sb)  # LSL
    if p2 >= 0:
        tmp = math.atan2(cb - ca, d + sa - sb)
        lengths.append(_mod2pi(-a + tmp) + math.sqrt(p2) + _mod2pi(b - tmp))
    p2 = 2 + d * d - 2 * cab + 2 * d * (sb - sa)  # RSR
    if p2 >= 0:
        tmp = math.atan2(ca - cb, d - sa + sb)
        lengths.append(_mod2pi(a - tmp) + math.sqrt(p2) + _mod2pi(-b + tmp))
    p2 = -2 + d * d + 2 * cab + 2 * d * (sa + sb)  # LSR
    if p2 >= 0:
        pp = math.sqrt(p2)
        tmp = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, pp)
        lengths.append(_mod2pi(-a + tmp) + pp + _mod2pi(-b + tmp))
    p2 = -2 + d * d + 2 * cab - 2 * d * (sa + sb)  # RSL
    if p2 >= 0:
        pp = math.sqrt(p2)
        tmp = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, pp)
        lengths.append(_mod2pi(a - tmp) + pp + _mod2pi(b - tmp))
    tmp = (6 - d * d + 2 * cab + 2 * d * (sa - sb)) / 8  # RLR
    if abs(tmp) <= 1:
        pp = _mod2pi(TWO_PI - math.acos(tmp))
        t = _mod2pi(a - math.atan2(ca - cb, d - sa + sb) + pp / 2)
        lengths.append(t + pp + _mod2pi(a - b - t + pp))
    tmp = (6 - d * d + 2 * cab + 2 * d * (sb - sa)) / 8  # LRL
    if abs(tmp) <= 1:
        pp = _mod2pi(TWO_PI - math.acos(tmp))
        t = _mod2pi(-a - math.atan2(ca - cb, d + sa - sb) + pp / 2)
        lengths.append(t + pp + _mod2pi(b - a - t + pp))
    return r * min(lengths)


@needs_ompl
@pytest.mark.parametrize("r", [0.5, 1.0, 2.0])
def test_closed_forms(r: float) -> None:
    assert dub.dubins_distance((0, 0, 0), (7.0, 0, 0), r) == pytest.approx(7.0, abs=1e-9)
    assert dub.dubins_distance((0, 0, 0), (0, 2 * r, math.pi), r) == pytest.approx(math.pi * r)
    assert dub.dubins_distance((0, 0, 0), (0, -2 * r, -math.pi), r) == pytest.approx(math.pi * r)
    assert dub.dubins_distance((0, 0, 0), (r, r, math.pi / 2), r) == pytest.approx(math.pi * r / 2)
    # Backing up 5r: forward-only needs two U-turns (2 pi r) plus the straight 5r.
    assert dub.dubins_distance((0, 0, 0), (-5 * r, 0, 0), r) == pytest.approx(5 * r + TWO_PI * r)
    assert dub.reeds_shepp_distance((0, 0, 0), (-5 * r, 0, 0), r) == pytest.approx(5 * r)
    assert dub.reeds_shepp_distance((0, 0, 0), (0, 2 * r, math.pi), r) == pytest.approx(math.pi * r)
    assert dub.reeds_shepp_distance((0, 0, 0), (r, r, math.pi / 2), r) == pytest.approx(
        math.pi * r / 2
    )


@needs_ompl
def test_poses_accept_pose_objects_and_wrap_angles() -> None:
    a = dub.dubins_distance(Pose(0.0, 0.0, 0.0), Pose(0.0, 2.0, math.pi), 1.0)
    b = dub.dubins_distance((0.0, 0.0, TWO_PI), (0.0, 2.0, 3 * math.pi), 1.0)
    assert a == pytest.approx(math.pi) and b == pytest.approx(math.pi)


pose = st.tuples(
    st.floats(-20, 20, allow_nan=False),
    st.floats(-20, 20, allow_nan=False),
    st.floats(-math.pi, math.pi, allow_nan=False),
)


@needs_ompl
@settings(max_examples=100, deadline=None)
@given(p=pose, q=pose, r=st.floats(0.2, 5.0))
def test_dubins_matches_independent_oracle(p, q, r) -> None:  # type: ignore[no-untyped-def]
    # The Dubins distance is discontinuous at coincident positions (0 for equal headings, a
    # loop of about 2 pi r for headings a rounding error apart), so two correct implementations
    # may disagree there by a full loop: compare only where the problem is well conditioned.
    assume(math.hypot(q[0] - p[0], q[1] - p[1]) > 1e-6 * r)
    got = dub.dubins_distance(p, q, r)
    assert got == pytest.approx(reference_dubins(p, q, r), rel=1e-7, abs=1e-7)


@needs_ompl
@settings(max_examples=100, deadline=None)
@given(p=pose, q=pose, r=st.floats(0.2, 5.0))
def test_reeds_shepp_bounds_and_symmetry(p, q, r) -> None:  # type: ignore[no-untyped-def]
    # Near-coincident positions are ill-conditioned (distances ~ sqrt of the offset, where
    # OMPL's rounding decides): see test_dubins_matches_independent_oracle.
    assume(math.hypot(q[0] - p[0], q[1] - p[1]) > 1e-6 * r)
    rs = dub.reeds_shepp_distance(p, q, r)
    euclid = math.hypot(q[0] - p[0], q[1] - p[1])
    assert euclid - 1e-9 <= rs <= dub.dubins_distance(p, q, r) + 1e-9
    # Reversible: driving the path backwards joins q to p.
    assert dub.reeds_shepp_distance(q, p, r) == pytest.approx(rs, rel=1e-7, abs=1e-7)
    # Scale invariance: D(k poses, k r) = k D(poses, r).
    k = 3.0
    pk = (k * p[0], k * p[1], p[2])
    qk = (k * q[0], k * q[1], q[2])
    assert dub.reeds_shepp_distance(pk, qk, k * r) == pytest.approx(k * rs, rel=1e-7, abs=1e-7)


@needs_ompl
def test_batch_equals_singles() -> None:
    rng = np.random.default_rng(3)
    a = np.column_stack([rng.uniform(-5, 5, (20, 2)), rng.uniform(-3, 3, 20)])
    b = np.column_stack([rng.uniform(-5, 5, (20, 2)), rng.uniform(-3, 3, 20)])
    batch = dub.car_distances(a, b, 1.3, "reeds_shepp")
    singles = [dub.reeds_shepp_distance(p, q, 1.3) for p, q in zip(a, b, strict=True)]
    np.testing.assert_allclose(batch, singles, rtol=0, atol=0)


def test_rear_axle_pose() -> None:
    out = dub.rear_axle_pose(np.array([[1.0, 1.0, math.pi / 2], [0.0, 0.0, math.pi]]), 2.0)
    np.testing.assert_allclose(out, [[1.0, 0.0, math.pi / 2], [1.0, 0.0, math.pi]], atol=1e-12)


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (((0, 0, 0), (1, 0, 0), 0.0), "turning_radius"),
        (((0, 0, 0), (1, 0, 0), float("nan")), "turning_radius"),
        (((0, 0), (1, 0, 0), 1.0), r"shape \(1, 2\)"),
        (((0, 0, float("inf")), (1, 0, 0), 1.0), "finite"),
        (([(0, 0, 0), (1, 1, 1)], (1, 0, 0), 1.0), "pair up"),
    ],
)
def test_bad_input_is_a_clear_error(args, match) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(InvalidParameterError, match=match):
        dub.car_distances(*args)


def test_bad_kind() -> None:
    with pytest.raises(InvalidParameterError, match="kind"):
        dub.car_distances((0, 0, 0), (1, 0, 0), 1.0, kind="dubbins")  # type: ignore[arg-type]


def test_missing_ompl_is_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    import builtins

    real_import = builtins.__import__

    def fake_import(name, *args, **kwargs):  # type: ignore[no-untyped-def]
        if name == "ompl" or name.startswith("ompl."):
            raise ImportError("No module named 'ompl'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", fake_import)
    with pytest.raises(SolverUnavailableError, match=r"pip install"):
        dub.dubins_distance((0, 0, 0), (1, 0, 0), 1.0)
    assert not dub.ompl_available()


@needs_ompl
@settings(max_examples=60, deadline=None)
@given(p=pose, q=pose, r=st.floats(0.2, 5.0))
def test_ompl_agrees_with_the_simulations_dubins_paths(p, q, r) -> None:  # type: ignore[no-untyped-def]
    # coverage_opt.motion.dubins (the simulation's own Dubins paths, checked by integration) is a
    # third,
    # independent implementation.
    from coverage_opt.motion.dubins import dubins_path

    # Coincident positions are left out: there dubins_path returns a full 2 pi r loop where the
    # shortest path is 0 (equal poses) -- reported to the simulation's owner.
    assume(math.hypot(q[0] - p[0], q[1] - p[1]) > 1e-6 * r)
    own = dubins_path(Pose(*p), Pose(*q), r).length
    assert dub.dubins_distance(p, q, r) == pytest.approx(own, rel=1e-6, abs=1e-6)
