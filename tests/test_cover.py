"""The paper's hexagonal pattern (eq. (3)-(5) corrected), Theorem 1, and the paper mode."""

from __future__ import annotations

import math

import numpy as np
import pytest
from cover_strategies import regions, sampled_radius
from hypothesis import given, settings
from hypothesis import strategies as st

from coverage_opt.certificate import certify
from coverage_opt.cover import (
    SQRT3,
    HexLattice,
    cover_rectangle,
    cover_region,
    lattice_neighbors,
    paper_counts,
    paper_pattern,
    trimmed_pattern,
)
from coverage_opt.errors import InvalidParameterError
from coverage_opt.geometry import OrientedRect
from coverage_opt.region import Region

# Golden n, m, N: worked by hand from eq. (4)/(5) (t = y_w/(sqrt3 R), s = x_w/(1.5 R)).
GOLDEN = [
    # x_w, y_w, R, n, m, N
    (10.0, 10.0, 1.0, 7, 7, 49),  # t = 5.774, s = 6.667 (Re(s) = 2/3 exactly: I + 1)
    (1.0, 1.0, 1.0, 2, 1, 2),  # t = 0.577 (> 1/2), s = 0.667
    (3.0, 2.0, 1.0, 2, 3, 6),  # t = 1.155, s = 2 (Re = 0)
    (4.0, 4.0, 1.0, 3, 3, 9),  # t = 2.309, s = 2.667
    (5.0, 5.0, 1.0, 4, 4, 16),  # t = 2.887, s = 3.333
    (20.0, 20.0, 1.0, 13, 14, 182),  # t = 11.547, s = 13.333
    (100.0, 50.0, 2.0, 15, 34, 510),  # t = 14.434, s = 33.333
    (7.0, 3.0, 0.5, 4, 10, 40),  # t = 3.464, s = 9.333
    (0.5, 0.3, 1.0, 1, 1, 1),  # t = 0.173, s = 0.333
    (2.0, 2.5 * SQRT3, 1.0, 3, 2, 6),  # t = 2.5 exactly: Re = 1/2 -> I + 1
    (1000.0, 1000.0, 1.0, 578, 667, 385526),
]


@pytest.mark.parametrize(("x_w", "y_w", "radius", "n", "m", "count"), GOLDEN)
def test_golden_counts(x_w, y_w, radius, n, m, count) -> None:
    assert paper_counts(x_w, y_w, radius) == (n, m)
    if count < 10000:
        p = paper_pattern(x_w, y_w, radius)
        assert (p.n, p.m, len(p.centers)) == (n, m, count)


def test_eq3_positions_with_the_corrected_offset() -> None:
    p = paper_pattern(3.0, 2.0, 1.0)
    # x = 0.5 R + (l - 1) 1.5 R ; odd columns y = (k-1) sqrt3 R, even shifted up sqrt3/2 R
    expected = [
        [0.5, 0.0], [0.5, SQRT3], [2.0, SQRT3 / 2], [2.0, 1.5 * SQRT3], [3.5, 0], [3.5, SQRT3]
    ]
    np.testing.assert_allclose(p.centers, expected, atol=1e-12)
    np.testing.assert_array_equal(p.lattice, [[1, 1], [1, 2], [2, 1], [2, 2], [3, 1], [3, 2]])
    r = 0.7
    q = paper_pattern(5.0, 4.0, r)
    col, k = q.lattice.T
    np.testing.assert_allclose(q.centers[:, 0], 0.5 * r + (col - 1) * 1.5 * r)
    np.testing.assert_allclose(
        q.centers[:, 1], (k - 1) * SQRT3 * r + (col % 2 == 0) * SQRT3 / 2 * r
    )


def test_counts_validate_their_input() -> None:
    for bad in ((0.0, 1.0, 1.0), (1.0, -1.0, 1.0), (1.0, 1.0, math.inf), (1.0, 1.0, "x")):
        with pytest.raises(InvalidParameterError):
            paper_counts(*bad)


sides = st.floats(0.05, 25.0)


@settings(max_examples=100, deadline=None)
@given(sides, sides, st.floats(0.2, 5.0))
def test_pattern_centres_lie_in_the_expanded_rectangle(xr: float, yr: float, radius: float) -> None:
    x_w, y_w = xr * radius, yr * radius
    p = paper_pattern(x_w, y_w, radius)
    x, y = p.centers.T
    assert np.all(x >= 0.5 * radius - 1e-12) and np.all(x < x_w + radius)
    assert np.all(y >= 0.0) and np.all(y < y_w + SQRT3 * radius)
    assert len(p.centers) == p.n * p.m


@settings(max_examples=60, deadline=None)
@given(sides, sides, st.floats(0.2, 5.0))
def test_pattern_covers_the_whole_rectangle(xr: float, yr: float, radius: float) -> None:
    """Theorem 1's cover is complete: by the certificate and by dense sampling."""
    x_w, y_w = xr * radius, yr * radius
    c = cover_rectangle(x_w, y_w, radius)
    assert c.count == c.n * c.m
    assert c.complete and c.certificate.uncovered_area == 0.0
    assert sampled_radius(c.region, c.centers, min(x_w, y_w, radius) / 30) <= radius * (1 + 1e-9)
    # even columns need only ceil(y_w / (sqrt3 R)) disks (ERRATA)
    t = trimmed_pattern(x_w, y_w, radius)
    assert len(t.centers) <= c.count
    assert certify(c.region, t.centers, radius, area=False).complete


def test_one_disk_fewer_breaks_the_cover_for_a_tight_case() -> None:
    # x_w = R + (m-1) 1.5 R exactly is the largest width m columns cover
    radius, m = 1.0, 4
    x_w = radius + (m - 1) * 1.5 * radius
    c = cover_rectangle(x_w, 3.0, radius)
    assert c.m == m and c.complete
    wider = cover_rectangle(x_w * (1 + 1e-6), 3.0, radius)
    assert wider.m == m + 1
    # the m-column pattern stretched to the wider rectangle leaves a gap
    cert = certify(wider.region, c.centers, radius)
    assert not cert.complete and cert.coverage_radius > radius


def test_theorem_1_is_not_a_minimum_for_small_rectangles() -> None:
    # the 1 x 1 square with R = 1 gets 2 disks although one centred disk covers it
    c = cover_rectangle(1.0, 1.0, 1.0)
    assert c.count == 2
    assert certify(c.region, [[0.5, 0.5]], 1.0).complete


def test_lattice_points_indices_and_neighbours() -> None:
    region = Region.from_vertices([[0, 0], [9, 1], [8, 7], [1, 6]])
    c = cover_region(region, 1.0, drop_outside=False)
    np.testing.assert_allclose(c.hex_lattice.point(c.lattice), c.centers, atol=1e-12)
    np.testing.assert_array_equal(c.hex_lattice.nearest_index(c.centers + 0.3), c.lattice)
    index = c.index_of()
    for col, k in c.lattice[:20]:
        p = c.hex_lattice.point([[col, k]])[0]
        nbrs = c.hex_lattice.point(lattice_neighbors(int(col), int(k)))
        np.testing.assert_allclose(np.hypot(*(nbrs - p).T), SQRT3, atol=1e-12)
        assert len({tuple(x) for x in np.round(nbrs, 9)}) == 6
    assert len(index) == c.count


def test_hex_lattice_rotation() -> None:
    lat = HexLattice((1.0, 2.0), math.pi / 2, 2.0)
    np.testing.assert_allclose(lat.point([[2, 1]]), [[1.0 - SQRT3, 2.0 + 3.0]], atol=1e-12)


def test_paper_mode_step4_and_vertex_augmentation() -> None:
    # a triangle: its sharp corners are far from the lattice centres inside it
    tri = Region.from_vertices([[0, 0], [9, 0.5], [4, 3.7]])
    c = cover_region(tri, 1.0)
    assert np.all(tri.contains(c.centers))
    assert c.info["lattice_count"] == c.n * c.m
    assert not c.complete and c.certificate.uncovered_area > 0
    aug = cover_region(tri, 1.0, augment_vertices=True)
    assert aug.count == c.count + aug.info["vertices_added"]
    assert aug.info["vertices_added"] >= 1
    added = aug.centers[~aug.on_lattice]
    assert all(np.any(np.all(np.isclose(tri.vertices, a), axis=1)) for a in added)
    # afterwards every vertex is within R_c of the set A
    d = np.min(np.hypot(*(aug.centers[None] - tri.vertices[:, None]).transpose(2, 0, 1)), axis=1)
    assert np.all(d <= 1.0)
    assert aug.certificate.coverage_radius <= c.certificate.coverage_radius
    assert not aug.complete  # the seed: near-boundary coverage is 'out of scope'
    keep = cover_region(tri, 1.0, drop_outside=False)
    assert keep.count == keep.n * keep.m and keep.complete


@settings(max_examples=30, deadline=None)
@given(regions(), st.floats(0.4, 1.5))
def test_paper_mode_invariants_on_random_regions(region: Region, radius: float) -> None:
    c = cover_region(region, radius)
    assert np.all(region.contains(c.centers))
    assert c.mode == "paper" and c.count <= c.n * c.m
    full = cover_region(region, radius, drop_outside=False)
    assert full.complete  # the rectangle's pattern covers the rectangle, hence the region
    # the certificate of the returned cover is recomputed, not assumed
    again = certify(region, c.centers, radius, area=False)
    assert again.coverage_radius == pytest.approx(c.certificate.coverage_radius, rel=1e-12)


def test_cover_region_validation() -> None:
    sq = Region.from_vertices([[0, 0], [1, 0], [1, 1], [0, 1]])
    with pytest.raises(InvalidParameterError, match="unknown cover mode"):
        cover_region(sq, 1.0, "best")  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match="radius"):
        cover_region(sq, -1.0)
    with pytest.raises(InvalidParameterError, match="Region"):
        cover_region([[0, 0], [1, 0], [1, 1]], 1.0)  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match="unknown option"):
        cover_region(sq, 1.0, "paper", foo=1)


def test_given_rectangle_is_used() -> None:
    sq = Region.from_vertices([[0, 0], [2, 0], [2, 2], [0, 2]])
    rect = OrientedRect((1.0, 1.0), 2.0, 2.0, math.pi / 2)
    c = cover_region(sq, 0.5, rect=rect, drop_outside=False)
    assert c.rect is rect and c.complete
    np.testing.assert_allclose(c.hex_lattice.origin, rect.to_world([[0.25, 0.0]])[0])


def test_to_dict_has_the_interface_keys() -> None:
    d = cover_rectangle(3.0, 2.0, 1.0).to_dict()
    for key in ("centers", "n", "m", "count", "coverage_radius", "uncovered_area", "complete",
                "rectangle", "mode"):
        assert key in d
    assert set(d["rectangle"]) == {"center", "width", "height", "angle"}
