"""Independent run metrics: dense clearance check and coverage over time."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from coverage_opt.sim.metrics import (
    clearance_check,
    coverage_complete_time,
    coverage_timeline,
    path_length,
)
from coverage_opt.trajectory.obstacles import Obstacle

finite = st.floats(-10.0, 10.0)


@settings(max_examples=60, deadline=None)
@given(
    p0=st.tuples(finite, finite),
    v=st.tuples(finite, finite),
    c0=st.tuples(finite, finite),
    w=st.tuples(finite, finite),
    n=st.integers(2, 7),
)
def test_closest_approach_of_linear_motions_is_exact(p0, v, c0, w, n):
    """Robot and obstacle both linear: the exact closest approach, however coarse the samples."""
    t = np.linspace(0.0, 3.0, n)
    xy = np.asarray(p0) + np.outer(t, v)
    ob = Obstacle(c0, 0.25, w)
    rep = clearance_check(t, xy, [ob], 0.5)
    d0 = np.subtract(p0, c0)
    dv = np.subtract(v, w)
    dd = float(dv @ dv)
    s = 0.0 if dd == 0 else float(np.clip(-(d0 @ dv) / dd, 0.0, 3.0))
    exact = float(np.hypot(*(d0 + s * dv))) - 0.75
    assert rep.min_clearance == pytest.approx(exact, abs=1e-9)
    dense_t = np.linspace(0.0, 3.0, 20001)
    dense = np.hypot(*(d0[:, None] + np.outer(dv, dense_t))) - 0.75
    assert rep.min_clearance <= dense.min() + 1e-12
    speed = float(np.hypot(*dv))
    assert rep.min_clearance >= dense.min() - speed * 3.0 / 20000 - 1e-12
    # the collision intervals are where the dense clearance is negative
    inside = np.zeros_like(dense_t, dtype=bool)
    for a, b in rep.collision_intervals:
        inside |= (dense_t >= a) & (dense_t <= b)
    assert np.all(dense[~inside] >= -1e-9) and np.all(dense[inside] <= 1e-9)
    assert rep.collisions == len(rep.collision_intervals) <= 1


def test_collisions_are_counted_as_intervals():
    t = np.linspace(0.0, 20.0, 2001)
    xy = np.stack([t, np.zeros_like(t)], axis=1)
    obs = [Obstacle((5.0, 0.3), 0.2), Obstacle((15.0, -5.0), 0.2), Obstacle((12.0, 0.0), 0.1)]
    rep = clearance_check(t, xy, obs, 0.5)
    assert rep.collision and rep.collisions == 2
    # obstacle 0: |dx| < sqrt(0.7^2 - 0.3^2) = 0.632..., obstacle 2: |dx| < 0.6
    assert rep.collision_time == pytest.approx(2 * math.sqrt(0.49 - 0.09) + 1.2, abs=0.03)
    assert rep.per_obstacle[1] == pytest.approx(5.0 - 0.7)
    assert rep.min_obstacle == 2 and rep.min_clearance == pytest.approx(0.0 - 0.6)


def test_scheduled_obstacle_uses_true_motion():
    # obstacle turns towards the robot's path at t = 5 s; a constant-velocity guess would miss it
    ob = Obstacle((10.0, 5.0), 0.5, (0.0, 0.0), schedule=((5.0, 0.0, -1.0),))
    t = np.linspace(0.0, 20.0, 4001)
    xy = np.stack([t, np.zeros_like(t)], axis=1)
    rep = clearance_check(t, xy, [ob], 0.5)
    assert rep.collision and 9.0 < rep.min_time < 11.0


def test_no_obstacles():
    rep = clearance_check([0.0, 1.0], [[0, 0], [1, 0]], [], 0.5)
    assert rep.min_clearance == math.inf and not rep.collision and rep.collisions == 0


def test_bad_samples():
    with pytest.raises(ValueError, match="shape"):
        clearance_check([0.0, 1.0], [[0, 0]], [], 0.5)
    with pytest.raises(ValueError, match="non-decreasing"):
        clearance_check([1.0, 0.0], [[0, 0], [1, 1]], [], 0.5)


@pytest.mark.parametrize("h", [0.3, 0.8, 1.0])
def test_coverage_of_a_strip_matches_the_closed_form(h):
    """Rectangle [0, L] x [-h, h], path along y = 0 at unit speed, R_c = 1."""
    L, R = 10.0, 1.0
    rect = shapely.box(0.0, -h, L, h)
    t = np.linspace(0.0, 8.0, 801)
    xy = np.stack([t, np.zeros_like(t)], axis=1)
    times, frac = coverage_timeline(rect, t, xy, R, [0.0, 2.0, 5.0, 8.0], quad_segs=64)

    def closed_form(s, r):
        hh = min(h, r)
        cap = hh * math.sqrt(r * r - hh * hh) + r * r * math.asin(hh / r)
        return (2 * hh * s + cap) / (2 * h * L)

    proved = R - 0.5 * 0.01  # the chord allowance: samples 0.01 m apart (one sample: R)
    for s, f in zip(times, frac, strict=True):
        assert f == pytest.approx(closed_form(s, proved if s > 0 else R), rel=2e-3)
        assert f <= closed_form(s, R) + 1e-12  # a proved lower bound: never an over-estimate
    assert np.all(np.diff(frac) >= 0.0)


def test_coverage_complete_time_by_bisection():
    grid = np.stack(np.meshgrid(np.linspace(0, 10, 41), np.linspace(0, 1, 5)), -1).reshape(-1, 2)

    def radius_of(points):
        d = np.hypot(grid[:, None, 0] - points[None, :, 0], grid[:, None, 1] - points[None, :, 1])
        return float(d.min(axis=1).max())

    t = np.linspace(0.0, 12.0, 121)
    xy = np.stack([t, np.full_like(t, 0.5)], axis=1)
    when, final = coverage_complete_time(t, xy, 1.0, radius_of)
    # the corner (10, 0) and (10, 1) are within 1 of (x, 0.5) once x >= 10 - sqrt(0.75)
    assert when == pytest.approx(10.0 - math.sqrt(0.75), abs=0.1 + 1e-9)
    assert radius_of(xy[t <= when]) <= 1.0 < radius_of(xy[t < when - 1e-9])
    short = t <= 5.0
    assert coverage_complete_time(t[short], xy[short], 1.0, radius_of)[0] is None


def test_path_length():
    assert path_length([[0, 0]]) == 0.0


def test_exact_cover_time_proves_what_the_chord_buffers_give_away():
    """A 10 x 1 strip swept along its centre line: every point is within 0.5 m of the path,
    so R_c = 0.505 m covers it, but the chord buffers (R_c - c/2 and the polygon rounding, with
    5 cm chords) fall short; the exact certificate on the thinned samples proves it, first when
    the path reaches the far corners (x = 10, t = 11 s), and not at R_c = 0.49 m."""
    from coverage_opt.errors import InvalidParameterError
    from coverage_opt.sim.metrics import certified_cover_time, exact_cover_time

    strip = shapely.box(0.0, 0.0, 10.0, 1.0)
    t = np.linspace(0.0, 12.0, 241)  # 5 cm apart
    xy = np.column_stack([t - 1.0, np.full_like(t, 0.5)])
    assert certified_cover_time(strip, t, xy, 0.505) is None
    when, radius = exact_cover_time(strip, t, xy, 0.505, 0.05 * 0.505)
    assert when is not None and 10.95 <= when <= 11.05
    assert radius == pytest.approx(0.5, abs=0.02)
    assert exact_cover_time(strip, t, xy, 0.49, 0.05 * 0.49)[0] is None
    with pytest.raises(InvalidParameterError, match="one time per sample"):
        exact_cover_time(strip, t[:-1], xy, 0.505, 0.025)
