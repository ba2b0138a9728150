"""The exact coverage certificate, cross-checked against dense sampling and closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import MultiPolygon, Point, box
from shapely.ops import unary_union

from coverage_opt.cover.certificate import certify, coverage_radius
from coverage_opt.cover.region import Region
from coverage_opt.errors import InvalidParameterError, InvalidRegionError
from tests.cover_strategies import dense_samples, regions, sampled_radius

UNIT = Region.from_vertices([[0, 0], [1, 0], [1, 1], [0, 1]])


def test_closed_forms_on_the_unit_square() -> None:
    # one centre: farthest corner
    r, w = coverage_radius(UNIT, [[0.5, 0.5]])
    assert r == pytest.approx(math.sqrt(0.5))
    r, _ = coverage_radius(UNIT, [[0.2, 0.1]])
    assert r == pytest.approx(math.hypot(0.8, 0.9))
    # a centre outside the region
    r, w = coverage_radius(UNIT, [[3.0, 0.5]])
    assert r == pytest.approx(math.hypot(3.0, 0.5))
    # four quadrant centres: r = sqrt(2)/4 (optimal for n = 4)
    q = [[0.25, 0.25], [0.75, 0.25], [0.25, 0.75], [0.75, 0.75]]
    assert coverage_radius(UNIT, q)[0] == pytest.approx(math.sqrt(2) / 4)
    # two centres: attained where the bisector meets the boundary
    r, w = coverage_radius(UNIT, [[0.25, 0.5], [0.75, 0.5]])
    assert r == pytest.approx(math.hypot(0.25, 0.5))


def test_collinear_duplicate_and_degenerate_centres() -> None:
    cols = [[x, 0.5] for x in (0.1, 0.3, 0.5, 0.7, 0.9)]
    r, _ = coverage_radius(UNIT, cols + cols)  # duplicates and collinear
    assert r == pytest.approx(math.hypot(0.1, 0.5))
    # a cocircular (square-grid) set: 4 sites on every empty circle
    g = [[x, y] for x in (0.25, 0.75) for y in (0.25, 0.75)]
    assert coverage_radius(box(0, 0, 1, 1), g)[0] == pytest.approx(math.sqrt(2) / 4)


def test_no_centres_and_input_errors() -> None:
    c = certify(UNIT, np.empty((0, 2)), 1.0)
    assert not c.complete and c.coverage_radius == math.inf and c.uncovered_area == 1.0
    with pytest.raises(InvalidParameterError, match="radius"):
        certify(UNIT, [[0, 0]], 0.0)
    with pytest.raises(InvalidParameterError, match="shape"):
        certify(UNIT, [1, 2, 3], 1.0)
    with pytest.raises(InvalidParameterError, match="finite"):
        certify(UNIT, [[np.nan, 0]], 1.0)
    with pytest.raises(InvalidRegionError, match="Region, Polygon or MultiPolygon"):
        certify(Point(0, 0), [[0, 0]], 1.0)


def test_hole_changes_the_radius() -> None:
    # centre in the middle of a hole: the hole's points need no cover
    sq = Region.from_vertices([[-2, -2], [2, -2], [2, 2], [-2, 2]])
    holed = Region.from_vertices(sq.vertices, holes=[[[-1, -1], [1, -1], [1, 1], [-1, 1]]])
    centers = [[-1.5, -1.5], [1.5, -1.5], [1.5, 1.5], [-1.5, 1.5], [0.0, 0.0]]
    r_full, _ = coverage_radius(sq, centers[:4])
    r_holed, w = coverage_radius(holed, centers[:4])
    assert r_full == pytest.approx(1.5 * math.sqrt(2))  # the middle
    # without the middle, the farthest points of the annulus are the edge midpoints
    # of the hole, e.g. (1, 0): distance to (1.5, 1.5) is sqrt(0.25 + 2.25)
    assert r_holed == pytest.approx(math.sqrt(2.5))
    assert holed.contains(w[None, :])[0]


def test_uncovered_area_against_shapely_union() -> None:
    rng = np.random.default_rng(3)
    region = Region.from_vertices(
        [[0, 0], [6, 0], [7, 4], [3, 6], [0, 4]], holes=[[[2, 2], [3, 2], [3, 3]]]
    )
    centers = rng.uniform(0, 7, size=(15, 2))
    for radius in (0.8, 1.3, 2.0):
        cert = certify(region, centers, radius)
        disks = unary_union([Point(c).buffer(radius, quad_segs=256) for c in centers])
        truth = region.polygon.difference(disks).area
        assert cert.uncovered_area == pytest.approx(truth, rel=2e-3, abs=1e-9)
        assert cert.complete == (truth == 0.0)


def test_multipolygon_input() -> None:
    mp = MultiPolygon([box(0, 0, 1, 1), box(3, 0, 4, 1)])
    r, w = coverage_radius(mp, [[0.5, 0.5], [3.5, 0.5]])
    assert r == pytest.approx(math.sqrt(0.5))


@settings(max_examples=50, deadline=None)
@given(regions(), st.integers(1, 30), st.integers(0, 2**32 - 1))
def test_exact_radius_brackets_dense_sampling(region: Region, n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = region.bounds
    span = max(x1 - x0, y1 - y0)
    centers = rng.uniform([x0 - 0.2 * span, y0 - 0.2 * span], [x1 + 0.2 * span, y1 + 0.2 * span],
                          size=(n, 2))
    if rng.random() < 0.3:  # collinear centres
        centers[:, 1] = centers[0, 1]
    h = span / 150
    cert = certify(region, centers, radius=1.0, area=False)
    exact = cert.coverage_radius
    sampled = sampled_radius(region, centers, h)
    assert sampled <= exact + 1e-9 * span
    assert exact <= sampled + (1 / math.sqrt(2) + 0.5) * h + 1e-9 * span
    # the witness is a point of the region at that distance from its nearest centre
    assert region.distance(cert.witness[None, :])[0] <= 1e-8 * span
    d = np.min(np.hypot(*(centers - cert.witness).T))
    assert d == pytest.approx(exact, rel=1e-9)


@settings(max_examples=30, deadline=None)
@given(regions(), st.floats(0.4, 1.5), st.integers(0, 2**32 - 1))
def test_complete_iff_no_sample_is_uncovered(region: Region, radius: float, seed: int) -> None:
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = region.bounds
    # a jittered grid that covers most of the region
    xs, ys = np.meshgrid(np.arange(x0, x1 + radius, 1.2 * radius),
                         np.arange(y0, y1 + radius, 1.2 * radius))
    centers = np.c_[xs.ravel(), ys.ravel()] + rng.normal(scale=0.1 * radius, size=(xs.size, 2))
    cert = certify(region, centers, radius)
    from scipy.spatial import cKDTree

    d, _ = cKDTree(centers).query(dense_samples(region, radius / 40))
    if cert.complete:
        assert d.max() <= radius * (1 + 1e-9)
        assert cert.uncovered_area == 0.0
    else:
        assert cert.uncovered_area > 0.0
        assert len(cert.uncovered_points) > 0
        # the samples see the gap unless it is thinner than the sampling
        assert d.max() > radius - (1 / math.sqrt(2) + 0.5) * radius / 40


@pytest.mark.parametrize("offset", [0.0, 1e6, 1e8])
def test_certificate_is_translation_invariant(offset: float) -> None:
    # regression: Delaunay on raw coordinates under-reported the radius by 10 % at offset 1e8
    # (85 % at 1e9), so incomplete covers passed as complete
    from shapely import affinity

    rng = np.random.default_rng(5)
    sq = box(0, 0, 10, 10)
    holed = Region.from_vertices(
        [[0, 0], [10, 0], [10, 4], [4, 4], [4, 10], [0, 10]], holes=[[[1, 1], [3, 1], [2, 3]]]
    ).polygon
    for geom in (sq, holed):
        moved = affinity.translate(geom, offset, offset)
        for _ in range(20):
            # dyadic centres: c + offset is exact, so both calls see the same cover
            c = np.round(rng.uniform(-1, 11, (8, 2)) * 2**20) / 2**20
            r0 = certify(geom, c, 1.0)
            r1 = certify(moved, c + offset, 1.0)
            assert r1.coverage_radius == pytest.approx(r0.coverage_radius, rel=1e-9, abs=0)
            assert r1.complete == r0.complete
            assert r1.uncovered_area == pytest.approx(r0.uncovered_area, rel=1e-9, abs=1e-12)
            # the world witness is rounded to the resolution of coordinates near the offset
            ulp = float(np.spacing(offset + 20.0))
            assert np.max(np.abs(r1.witness - offset - r0.witness)) <= ulp + 1e-12
            # the witness is a world point of the moved region, at the reported distance
            d = np.min(np.hypot(*(c + offset - r1.witness).T))
            assert d == pytest.approx(r1.coverage_radius, rel=1e-6)
            # non-dyadic centres: the only difference is the rounding of c + offset itself
            g = rng.uniform(-1, 11, (8, 2))
            seen = (g + offset) - offset  # exact (Sterbenz): what the moved call is given
            ref = coverage_radius(geom, seen)[0]
            assert coverage_radius(moved, g + offset)[0] == pytest.approx(ref, rel=1e-9, abs=0)
