"""The sound path certificate (coverage_opt/cover/path_certificate.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from coverage_opt.cover.certificate import coverage_radius
from coverage_opt.cover.path_certificate import (
    QUAD_SEGS,
    first_covered,
    path_covers,
    path_samples,
    sample_buffer,
)
from coverage_opt.errors import InvalidParameterError


def _line(x0: float, x1: float, y: float, h: float) -> np.ndarray:
    x = np.arange(x0, x1 + 0.5 * h, h)
    return np.column_stack([x, np.full_like(x, y)])


def test_strip_needs_the_chord_allowance():
    """A 2 m strip, the path along its middle: R_c = 1 is exactly tight and not proved; the
    chord allowance h/2 plus the polygon error is enough slack."""
    strip = shapely.box(0.0, -1.0, 10.0, 1.0)
    h = 0.05
    xy = _line(-1.2, 11.2, 0.0, h)
    poly_err = 1.05 * (1.0 - math.cos(math.pi / (4 * QUAD_SEGS)))
    assert not path_covers(strip, xy, 1.0)
    assert path_covers(strip, xy, math.hypot(1.0, 0.0) + 0.5 * h + poly_err + 1e-6)


def test_proof_implies_the_exact_point_certificate():
    """Whatever the buffers prove, the exact certificate of the samples confirms (soundness),
    and an exact radius below R - c/2 - polygon error is always proved (tightness)."""
    rng = np.random.default_rng(7)
    region = shapely.Polygon([(0, 0), (12, 1), (14, 9), (3, 11)], [[(5, 4), (7, 4), (6, 6)]])
    for _ in range(12):
        k = int(rng.integers(200, 600))
        steps = rng.normal(size=(k, 2)) * 0.08 + np.array([0.03, 0.02])
        xy = np.cumsum(steps, axis=0) + rng.uniform(0, 10, size=2)
        xy = np.vstack([xy, rng.uniform(0, 14, size=(1, 2))])  # and one far jump
        r_exact = coverage_radius(region, xy)[0]
        c = float(np.max(np.hypot(*np.diff(xy, axis=0).T)[:-1]))
        for r in (r_exact * 0.99, r_exact * 1.2, r_exact + 0.5 * c + 0.05 * r_exact):
            if path_covers(region, xy, r):
                assert r_exact <= r * (1 + 1e-12)
        # tight: everything within r - c/2 - eps of the samples is inside the chord buffers
        # (the far jump's chord is a piece of its own, it does not shrink the others)
        r_big = (r_exact + 0.5 * c) / (1.0 - 1.05 * (1.0 - math.cos(math.pi / (4 * QUAD_SEGS))))
        assert path_covers(region, xy, r_big * (1 + 1e-6))


def test_first_covered_is_proved_and_not_later_than_the_tight_bound():
    square = shapely.box(0.0, 0.0, 6.0, 6.0)
    h = 0.1
    rows = [_line(0.0, 6.0, y, h)[:: (1 if i % 2 == 0 else -1)] for i, y in enumerate((1, 3, 5))]
    xy = np.vstack(rows)
    t = np.arange(xy.shape[0]) * h
    r = 1.2
    when = first_covered(square, t, xy, r)
    assert when is not None
    k = int(np.searchsorted(t, when))
    assert path_covers(square, xy[: k + 1], r)
    assert not path_covers(square, xy[: k - 300], r)
    # the exact certificate of the samples cannot cover earlier than the buffers' proof ...
    first_exact = next(
        j for j in range(xy.shape[0]) if coverage_radius(square, xy[: j + 1])[0] <= r
    )
    assert first_exact <= k
    # ... and the proof comes no later than the exact certificate at the reduced radius
    tight = r * (1 - 1.05 * (1 - math.cos(math.pi / (4 * QUAD_SEGS)))) - 0.5 * h - 1e-6
    first_tight = next(
        j for j in range(xy.shape[0]) if coverage_radius(square, xy[: j + 1])[0] <= tight
    )
    assert k <= first_tight
    assert first_covered(square, t[:120], xy[:120], r) is None


def test_two_far_samples_prove_nothing_between_them():
    pts = np.array([[0.0, 0.0], [10.0, 0.0]])
    assert sample_buffer(pts, 1.0).is_empty
    assert not path_covers(shapely.box(4.0, -0.1, 6.0, 0.1), pts, 1.0)
    one = sample_buffer(pts[:1], 1.0)
    assert one.area == pytest.approx(math.pi, rel=2e-3) and one.area < math.pi


def test_bad_input_is_a_clear_error():
    with pytest.raises(InvalidParameterError, match="shape"):
        path_samples(np.zeros((3, 3)))
    with pytest.raises(InvalidParameterError, match="finite"):
        path_samples([[0.0, np.nan]])
    with pytest.raises(InvalidParameterError, match="radius"):
        path_covers(shapely.box(0, 0, 1, 1), [[0.5, 0.5]], 0.0)
    with pytest.raises(InvalidParameterError, match="region"):
        path_covers("box", [[0.5, 0.5]], 1.0)
    with pytest.raises(InvalidParameterError, match="one time per sample"):
        first_covered(shapely.box(0, 0, 1, 1), [0.0], [[0.5, 0.5], [0.6, 0.5]], 1.0)
