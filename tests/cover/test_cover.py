"""The paper's hexagonal pattern (eq. (3)-(5) corrected), Theorem 1, and the paper mode."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import box

from coverage_opt.cover.certificate import certify
from coverage_opt.cover.geometry import OrientedRect
from coverage_opt.cover.lattice import SQRT3, HexLattice, lattice_neighbors
from coverage_opt.cover.modes import cover_region
from coverage_opt.cover.paper import (
    cover_rectangle,
    paper_counts,
    paper_pattern,
    trimmed_pattern,
)
from coverage_opt.cover.region import Region
from coverage_opt.errors import InvalidParameterError
from tests.cover_strategies import regions, sampled_radius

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


def test_point_count_is_checked_before_allocating() -> None:
    # regression: R_c = 1e-5 on a 10 x 10 square died with a MemoryError (2.8 TiB), a 1e300 x 1
    # rectangle with "Maximum allowed size exceeded"
    from coverage_opt.cover.density import density_row
    from coverage_opt.cover.lattice import MAX_LATTICE_POINTS

    sq = Region.from_vertices([[0, 0], [10, 0], [10, 10], [0, 10]])
    for call in (
        lambda: paper_pattern(10.0, 10.0, 1e-5),
        lambda: trimmed_pattern(10.0, 10.0, 1e-5),
        lambda: cover_rectangle(10.0, 10.0, 1e-5),
        lambda: cover_rectangle(1e300, 1.0, 1.0),
        lambda: cover_region(sq, 1e-5),
        lambda: cover_region(sq, 1e-5, "certified"),
        lambda: cover_region(sq, 1e-5, "min"),
        lambda: density_row(10.0, 10.0, 1e-5),
    ):
        limit = f"at most max_points = {MAX_LATTICE_POINTS}"
        with pytest.raises(InvalidParameterError, match=limit):
            call()
    with pytest.raises(InvalidParameterError, match=r"n m = 577351 x 666667\) needs 384900859117"):
        paper_pattern(10.0, 10.0, 1e-5)
    with pytest.raises(InvalidParameterError, match="overflow"):
        paper_counts(1e308, 1e308, 1e-300)
    # the limit is a keyword: 49 disks pass with max_points = 49 and not with 48
    assert cover_rectangle(10.0, 10.0, 1.0, max_points=49).count == 49
    with pytest.raises(InvalidParameterError, match="needs 49 points"):
        cover_rectangle(10.0, 10.0, 1.0, max_points=48)
    with pytest.raises(InvalidParameterError, match=r"\(n m = 2 x 2\) needs 4 points"):
        cover_region(sq, 4.0, "certified", max_points=3)
    with pytest.raises(InvalidParameterError, match="witness grid"):
        cover_region(sq, 1.0, "min", max_points=1000)
    with pytest.raises(InvalidParameterError, match="max_points must be an integer >= 1, got 0"):
        cover_region(sq, 1.0, max_points=0)
    assert density_row(10.0, 10.0, 1e-5, check=False)["count"] == 577351 * 666667


def _augment_reference(region: Region, centers: np.ndarray, radius: float) -> np.ndarray:
    """The seed's vertex rule verbatim: each vertex in order against the current set A."""
    a = [c for c in centers]
    for v in region.all_vertices:
        if not a or np.min(np.hypot(*(np.asarray(a) - v).T)) > radius:
            a.append(v.copy())
    return np.asarray(a).reshape(-1, 2)


def _wavy(n: int, holes: bool = False) -> Region:
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = 10 * (1 + 0.3 * np.sin(7 * t))
    hole = [[[-1, -1], [1, -1], [1, 1], [-1, 1]]] if holes else None
    return Region.from_vertices(np.c_[r * np.cos(t), r * np.sin(t)], holes=hole)


def test_vertex_augmentation_rule_order_and_cost(monkeypatch) -> None:
    # regression: the rule rebuilt an array of all centres per vertex, O(V N) (29.7 s for 5000
    # vertices and 29k centres); the k-d tree version must give the identical result
    import coverage_opt.cover.paper as cover_mod
    from coverage_opt.cover.paper import augment_with_vertices

    # a vertex added to A serves the vertices after it: on this segment-like triangle the
    # vertices are 0.6 apart, so with R_c = 1 only every second one is added
    tri = Region.from_vertices([[0, 0], [0.6, 0], [1.2, 0], [1.8, 0], [1.8, 0.1]])
    out, lk, added = augment_with_vertices(tri, np.empty((0, 2)), np.empty((0, 2)), 1.0)
    assert out.tolist() == [[0.0, 0.0], [1.2, 0.0]] and added == 2
    assert lk.tolist() == [[-1, -1], [-1, -1]]
    assert np.array_equal(out, _augment_reference(tri, np.empty((0, 2)), 1.0))
    for holes in (False, True):
        region = _wavy(700, holes)
        for radius, step in ((0.3, 1), (0.5, 7), (2.0, 3)):
            base = cover_region(region, radius).centers[::step]
            got, _, n_add = augment_with_vertices(region, base, np.ones((len(base), 2)), radius)
            ref = _augment_reference(region, base, radius)
            assert np.array_equal(got, ref) and n_add == len(ref) - len(base)

    # cost: count the point-to-point distances evaluated (old rule: one per vertex and centre)
    class Counting:
        evaluated = 0

        def __getattr__(self, name: str):
            return getattr(np, name)

        def hypot(self, *args):
            out = np.hypot(*args)
            Counting.evaluated += np.size(out)
            return out

    region = _wavy(2000)
    cover = cover_region(region, 0.12)
    monkeypatch.setattr(cover_mod, "np", Counting())
    augment_with_vertices(region, cover.centers, cover.lattice, 0.12)
    n_v, n_c = len(region.all_vertices), cover.count
    assert n_c > 5000 and Counting.evaluated <= 10 * n_v  # V N would be > 1e7


@pytest.mark.bench
def test_bench_vertex_augmentation() -> None:
    import time

    from coverage_opt.cover.paper import augment_with_vertices

    region = _wavy(5000)
    cover = cover_region(region, 0.066)
    t0 = time.perf_counter()
    got = augment_with_vertices(region, cover.centers, cover.lattice, 0.066)[0]
    t1 = time.perf_counter()
    ref = _augment_reference(region, cover.centers, 0.066)
    t2 = time.perf_counter()
    assert np.array_equal(got, ref)
    print(f"V = 5000, N = {cover.count}: k-d tree {t1 - t0:.3f} s, direct rule {t2 - t1:.3f} s")


@pytest.mark.parametrize("axis", ["x", "y"])
@pytest.mark.parametrize("k", [3, 2000, 20000])
@pytest.mark.parametrize("delta", [5e-11, 1e-9, 1e-8])
def test_count_slack_is_consistent_with_the_certificate(axis: str, k: int, delta: float) -> None:
    # regression: eq. (4)/(5) used a slack of 1e-12 q (q = t or s) in floating point, so for
    # q >~ 2700 inputs just above a tie got one column/row fewer than the cover needs (the
    # certificate said incomplete: 1.5e-8 R_c short for y_w = (20000.5 + 1e-8) sqrt(3) R_c)
    from coverage_opt.cover.paper import COUNT_SLACK_CAP

    radius = 0.7
    if axis == "x":
        x_w, y_w = (k + 2 / 3 + delta) * 1.5 * radius, 10.0 * radius
    else:
        x_w, y_w = 10.0 * radius, (k + 0.5 + delta) * SQRT3 * radius
    n, m = paper_counts(x_w, y_w, radius)
    p = paper_pattern(x_w, y_w, radius, max_points=10**6)
    # certify the far end of W (the only place a short count can leave a gap) exactly
    if axis == "x":
        far = box(max(0.0, x_w - 10 * radius), 0.0, x_w, y_w)
        near = p.centers[p.centers[:, 0] > x_w - 14 * radius]
    else:
        far = box(0.0, max(0.0, y_w - 10 * radius), x_w, y_w)
        near = p.centers[p.centers[:, 1] > y_w - 14 * radius]
    cert = certify(far, near, radius, area=False)
    assert cert.complete, cert.coverage_radius / radius - 1
    assert cert.coverage_radius <= radius * (1 + 1e-10)  # well inside the 1e-9 slack
    # the slack is capped at COUNT_SLACK_CAP (and 1e-12 q below q = 100)
    q_count = m if axis == "x" else n
    assert q_count == (k + 1 if delta <= min(1e-12 * max(1, k), COUNT_SLACK_CAP) else k + 2)
