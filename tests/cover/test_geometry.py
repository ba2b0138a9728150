"""Oriented rectangles and the minimum-area rectangle (rotating calipers)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from coverage_opt.cover.geometry import OrientedRect, convex_hull, min_area_rectangle
from coverage_opt.cover.region import Region
from coverage_opt.errors import InvalidParameterError, InvalidRegionError
from tests.cover_strategies import regions


def test_frames_round_trip_and_corners() -> None:
    r = OrientedRect((3.0, -1.0), 4.0, 2.0, 0.7)
    rng = np.random.default_rng(1)
    pts = rng.normal(size=(20, 2))
    np.testing.assert_allclose(r.to_world(r.to_local(pts)), pts, atol=1e-12)
    local = r.to_local(r.corners())
    np.testing.assert_allclose(local, [[0, 0], [4, 0], [4, 2], [0, 2]], atol=1e-12)
    np.testing.assert_allclose(r.corners().mean(axis=0), r.center, atol=1e-12)
    assert shapely.Polygon(r.corners()).exterior.is_ccw
    assert r.area == 8.0
    assert r.to_dict() == {"center": [3.0, -1.0], "width": 4.0, "height": 2.0, "angle": 0.7}


def test_rect_validation() -> None:
    with pytest.raises(InvalidParameterError, match="sides must be > 0"):
        OrientedRect((0, 0), 0.0, 1.0, 0.0)
    with pytest.raises(InvalidParameterError, match="finite"):
        OrientedRect((0, 0), 1.0, 1.0, math.nan)


def test_axis_aligned_and_rotated_rectangles_are_recovered() -> None:
    r = min_area_rectangle([[0, 0], [5, 0], [5, 2], [0, 2], [1, 1]])
    assert (r.width, r.height, r.angle) == pytest.approx((5.0, 2.0, 0.0))
    truth = OrientedRect((1.0, 2.0), 6.0, 1.5, 0.4)
    got = min_area_rectangle(truth.corners())
    assert got.area == pytest.approx(9.0)
    assert got.angle == pytest.approx(0.4)
    np.testing.assert_allclose(got.center, truth.center, atol=1e-12)


def test_region_input_and_degenerate_points() -> None:
    region = Region.from_vertices(
        [[0, 0], [4, 0], [4, 4], [0, 4]], holes=[[[1, 1], [2, 1], [2, 2]]]
    )
    assert min_area_rectangle(region).area == pytest.approx(16.0)
    with pytest.raises(InvalidRegionError, match="collinear"):
        min_area_rectangle([[0, 0], [1, 1], [2, 2]])
    with pytest.raises(InvalidRegionError, match="at least 3"):
        convex_hull([[0, 0], [1, 1]])


def _brute_force_area(points: np.ndarray, steps: int = 20000) -> float:
    ang = np.linspace(0, np.pi / 2, steps, endpoint=False)
    u = np.c_[np.cos(ang), np.sin(ang)]
    v = np.c_[-np.sin(ang), np.cos(ang)]
    pu, pv = points @ u.T, points @ v.T
    return float(np.min(np.ptp(pu, axis=0) * np.ptp(pv, axis=0)))


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(3, 40), st.floats(0.05, 20.0))
def test_minimum_area_against_scan_and_shapely(seed: int, k: int, aspect: float) -> None:
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(k, 2)) * [aspect, 1.0] + rng.normal(size=2) * 5
    try:
        hull = convex_hull(pts)
    except InvalidRegionError:
        return
    r = min_area_rectangle(pts)
    # encloses the hull
    local = r.to_local(hull)
    tol = 1e-9 * (1 + np.abs(pts).max())
    assert np.all(local >= -tol) and np.all(local[:, 0] <= r.width + tol)
    assert np.all(local[:, 1] <= r.height + tol)
    # one side collinear with a hull edge: two hull points on one side
    on_side = np.isclose(local, 0.0, atol=tol).sum(axis=0) + np.isclose(
        local, [r.width, r.height], atol=tol
    ).sum(axis=0)
    assert on_side.max() >= 2
    # minimal: no angle of a fine scan does better, and shapely agrees
    assert r.area <= _brute_force_area(hull) * (1 + 1e-9)
    env = shapely.oriented_envelope(shapely.MultiPoint(pts))
    assert r.area == pytest.approx(env.area, rel=1e-9, abs=1e-12)
    assert r.width >= r.height and -np.pi / 2 < r.angle <= np.pi / 2


@settings(max_examples=40, deadline=None)
@given(regions())
def test_rectangle_of_random_regions_encloses_them(region: Region) -> None:
    r = min_area_rectangle(region)
    rect = shapely.Polygon(r.corners()).buffer(1e-9 * (1 + max(map(abs, region.bounds))))
    assert rect.covers(region.polygon)
    assert r.area == pytest.approx(shapely.oriented_envelope(region.polygon).area, rel=1e-9)


def test_frame_maps_in_blocks_are_bit_identical_to_one_product() -> None:
    """to_world / to_local work in row blocks (one big product started OpenBLAS threads and was
    25x slower on the benchmark machine); the result must be the one product's, bit for bit."""
    from coverage_opt.cover import geometry

    rng = np.random.default_rng(11)
    rect = OrientedRect((1234.5, -678.9), 300.0, 120.0, 0.7357)
    pts = rng.uniform(-500.0, 500.0, (3 * geometry._BLOCK + 17, 2))
    np.testing.assert_array_equal(rect.to_world(pts), pts @ rect.rotation.T + rect.origin)
    np.testing.assert_array_equal(rect.to_local(pts), (pts - rect.origin) @ rect.rotation)
    np.testing.assert_array_equal(rect.to_world(pts[:5]), pts[:5] @ rect.rotation.T + rect.origin)


def _all_edges_area(points: np.ndarray) -> float:
    """The previous implementation: every hull vertex projected on every edge direction (an
    h x e matrix; the reference of the O(h) search)."""
    hull = convex_hull(points)
    edges = np.roll(hull, -1, axis=0) - hull
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    u = edges[lengths > 0] / lengths[lengths > 0, None]
    v = np.stack([-u[:, 1], u[:, 0]], axis=1)
    pu, pv = hull @ u.T, hull @ v.T
    return float(np.min(np.ptp(pu, axis=0) * np.ptp(pv, axis=0)))


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(3, 60), st.sampled_from(["grid", "ring", "blob"]))
def test_extreme_vertex_search_matches_the_all_edges_matrix(seed: int, k: int, kind: str) -> None:
    # grid points: many collinear hull points and exact ties; rings: nearly equal edge angles
    rng = np.random.default_rng(seed)
    if kind == "grid":
        pts = rng.integers(-3, 4, size=(k, 2)).astype(float)
    elif kind == "ring":
        a = rng.uniform(0.0, 2 * np.pi, k)
        pts = np.c_[np.cos(a), np.sin(a)] * [rng.uniform(1.0, 5.0), 1.0]
    else:
        pts = rng.normal(size=(k, 2)) * rng.uniform(0.01, 100.0)
    try:
        expected = _all_edges_area(pts)
    except InvalidRegionError:
        return
    assert min_area_rectangle(pts).area == pytest.approx(expected, rel=1e-12)


def test_memory_is_linear_in_the_vertex_count() -> None:
    # issue 16: a valid 15,000-vertex circle needed 3.6 GB (hull x edges matrix); 50,000
    # vertices would need 40 GB. Linear memory: a few hundred bytes per vertex.
    import tracemalloc

    n = 50_000
    a = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    pts = np.c_[np.cos(a), np.sin(a)] * 100.0
    tracemalloc.start()
    try:
        r = min_area_rectangle(pts)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert r.area == pytest.approx(200.0**2, rel=1e-6)
    assert peak < 1000 * n, f"peak {peak / 1e6:.1f} MB for {n} vertices"
