"""Cover modes beyond the paper: certified and min, on convex and non-convex regions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import csr_matrix

from coverage_opt.cover.certificate import certify
from coverage_opt.cover.certified import move_inside, prune
from coverage_opt.cover.geometry import min_area_rectangle
from coverage_opt.cover.minimal import _reduce, cover_min, lattice_search
from coverage_opt.cover.modes import cover_region
from coverage_opt.cover.paper import paper_pattern
from coverage_opt.cover.region import Region
from coverage_opt.cover.tables import SQUARE_RADII, cover_comparison, example_regions, square_table
from coverage_opt.errors import InvalidParameterError
from tests.cover_strategies import regions, sampled_radius

FAST_MIN = {"fine_limit": 0, "offsets": 4, "time_limit": 10.0}


def _intersecting(region: Region, radius: float) -> int:
    rect = min_area_rectangle(region)
    centers = rect.to_world(paper_pattern(rect.width, rect.height, radius).centers)
    return int(np.sum(region.distance(centers) <= radius * (1 + 1e-12)))


def _check_complete(region: Region, cover, radius: float) -> None:
    assert cover.complete
    again = certify(region, cover.centers, radius, area=False)
    assert again.complete and again.coverage_radius <= radius * (1 + 1e-9)
    x0, y0, x1, y1 = region.bounds
    h = max(x1 - x0, y1 - y0) / 120
    assert sampled_radius(region, cover.centers, h) <= radius * (1 + 1e-9)
    assert cover.certificate.uncovered_area == 0.0


def _check_lattice(cover) -> None:
    on = cover.on_lattice
    if np.any(on):
        np.testing.assert_allclose(
            cover.hex_lattice.point(cover.lattice[on]), cover.centers[on], atol=1e-9
        )
        assert np.all(cover.lattice[on] >= 1)
    assert np.all(cover.lattice[~on] == -1)


@settings(max_examples=40, deadline=None)
@given(regions(), st.floats(0.5, 1.5))
def test_certified_is_complete_and_not_larger_than_the_lattice(region: Region, radius) -> None:
    inter = _intersecting(region, radius)
    allow = cover_region(region, radius, "certified", outside="allow")
    _check_complete(region, allow, radius)
    assert allow.count <= inter == allow.info["intersecting"]
    proj = cover_region(region, radius, "certified")
    _check_complete(region, proj, radius)
    assert np.all(region.contains(proj.centers))  # reachable waypoints
    if region.is_convex:
        # projection onto a convex region is non-expansive: moving never adds disks
        assert proj.info["split"] == 0 and proj.info["repaired"] == 0
        assert proj.count <= inter
    _check_lattice(proj)


@settings(max_examples=15, deadline=None)
@given(regions(scale=(2.0, 4.5)), st.floats(0.6, 1.5))
def test_min_is_complete_and_not_larger_than_certified(region: Region, radius) -> None:
    certified = cover_region(region, radius, "certified")
    mn = cover_region(region, radius, "min", **FAST_MIN)
    _check_complete(region, mn, radius)
    assert np.all(region.contains(mn.centers))
    assert mn.count <= certified.count
    if mn.info["optimal"]:
        assert mn.info["lower_bound"] == mn.count
    _check_lattice(mn)


def test_min_with_the_fine_phase_on_a_small_region() -> None:
    tri = example_regions()["triangle"]
    mn = cover_min(tri, 1.0)
    _check_complete(tri, mn, 1.0)
    assert mn.info["phases"] == 2
    assert mn.count <= mn.info["certified_count"]
    assert mn.count < cover_region(tri, 1.0, augment_vertices=True).count + 3


def test_outside_allow_keeps_outside_centres_and_is_complete() -> None:
    region = example_regions()["L-shape"]
    allow = cover_region(region, 1.0, "certified", outside="allow")
    assert not np.all(region.contains(allow.centers))
    _check_complete(region, allow, 1.0)
    mn = cover_region(region, 1.0, "min", outside="allow", **FAST_MIN)
    _check_complete(region, mn, 1.0)
    with pytest.raises(InvalidParameterError, match="outside"):
        cover_region(region, 1.0, "certified", outside="ignore")


def test_moving_centres_into_a_non_convex_region() -> None:
    # the L-shape's reflex corner: the lattice disk centred outside it covers both arms, and no
    # point of the region covers its Voronoi piece alone, so it is split into two disks
    region = example_regions()["L-shape"]
    allow = cover_region(region, 1.0, "certified", outside="allow")
    moved, lk, stats = move_inside(region, allow.centers, allow.lattice, 1.0)
    assert np.all(region.contains(moved))
    assert stats["split"] >= 1
    original = {tuple(c) for c in np.round(allow.centers, 12)}
    new = np.array([tuple(c) not in original for c in np.round(moved, 12)])
    assert new.any() and np.all(lk[new] == -1)  # moved centres are off the lattice
    proj = cover_region(region, 1.0, "certified")
    _check_complete(region, proj, 1.0)
    assert proj.info["split"] >= 1
    # the price of reachable waypoints here: one disk more than the lattice disks meeting Ω
    assert proj.count == proj.info["intersecting"] + 1


def test_prune_removes_only_redundant_disks() -> None:
    sq = Region.from_vertices([[0, 0], [1, 0], [1, 1], [0, 1]])
    quad = np.array([[0.25, 0.25], [0.75, 0.25], [0.25, 0.75], [0.75, 0.75]])
    extra = np.array([[0.5, 0.5], [0.3, 0.3]])
    centers = np.concatenate([quad, extra])
    kept, _, removed = prune(sq, centers, np.full((6, 2), -1), math.sqrt(2) / 4 + 1e-9)
    assert removed == 2 and len(kept) == 4
    np.testing.assert_allclose(np.sort(kept, axis=0), np.sort(quad, axis=0))
    kept, _, removed = prune(sq, quad, np.full((4, 2), -1), math.sqrt(2) / 4 + 1e-9)
    assert removed == 0


def test_set_cover_reduction_keeps_the_optimum() -> None:
    from scipy.optimize import milp

    rng = np.random.default_rng(5)
    for _ in range(20):
        a = (rng.random((40, 15)) < 0.2).astype(float)
        a[np.arange(40), rng.integers(0, 15, 40)] = 1.0
        full = milp(np.ones(15), constraints=[(a, 1, np.inf)], integrality=np.ones(15),
                    bounds=(0, 1))
        red, cols = _reduce(csr_matrix(a))
        small = milp(np.ones(len(cols)), constraints=[(red.toarray(), 1, np.inf)],
                     integrality=np.ones(len(cols)), bounds=(0, 1))
        assert small.fun == pytest.approx(full.fun)
        x = np.zeros(15)
        x[cols[small.x > 0.5]] = 1
        assert np.all(a @ x >= 1)


def test_lattice_search_covers_and_includes_the_paper_placement() -> None:
    region = example_regions()["two holes"]
    rect = min_area_rectangle(region)
    res = lattice_search(region, 1.0, rect, offsets=3)
    assert len(res) == 1 + 2 * 9
    assert [r["count"] for r in res] == sorted(r["count"] for r in res)
    for r in res[:3]:
        assert certify(region, r["points"], 1.0, area=False).complete
    paper = next(r for r in res if r["offset"] is None)
    assert res[0]["count"] <= paper["count"]


# golden counts (R_c = 1): certified (project), min with the default options; measured and
# reviewed (docs/cover.md). A change means the algorithm changed: re-measure and re-review.
GOLDEN = {
    "rectangle 10x6": (28, 28),
    "hexagon": (47, 47),
    "two holes": (55, 51),
    "star with hole": (56, 51),
}


@pytest.mark.parametrize("name", sorted(GOLDEN))
def test_golden_counts(name: str) -> None:
    region = example_regions()[name]
    cert = cover_region(region, 1.0, "certified")
    mn = cover_region(region, 1.0, "min")
    assert (cert.count, mn.count) == GOLDEN[name]
    assert cert.complete and mn.complete


def test_comparison_and_square_tables_structure() -> None:
    regs = {k: v for k, v in example_regions().items() if k in ("triangle", "L-shape")}
    rows = cover_comparison(regs, 1.5, min_options=FAST_MIN)
    assert [r["region"] for r in rows] == ["triangle", "L-shape"]
    for r in rows:
        assert r["certified"]["complete"] and r["min"]["complete"]
        assert r["min"]["count"] <= r["certified"]["count"]
        assert r["paper+vertices"]["count"] >= r["paper"]["count"]
        assert r["certified"]["uncovered_area"] == 0.0
    sq = square_table((1, 4), min_options=FAST_MIN)
    assert [r["n"] for r in sq] == [1, 4]
    assert sq[1]["r"] == pytest.approx(math.sqrt(2) / 4)
    for r in sq:
        assert r["min"]["count"] >= 1 and r["certified"]["complete"]
    with pytest.raises(InvalidParameterError, match="1..12"):
        square_table((13,))
    assert [n for n, _, _ in SQUARE_RADII] == list(range(1, 13))


def test_square_radii_match_their_closed_forms() -> None:
    r = {n: v for n, v, _ in SQUARE_RADII}
    assert r[1] == pytest.approx(1 / math.sqrt(2))
    assert r[3] == pytest.approx(math.sqrt(65) / 16)
    assert r[7] == pytest.approx(1 / (1 + math.sqrt(7)))
    assert r[10] == pytest.approx(13 / (18 + 24 * math.sqrt(3)))
    # r(n) decreases with n, and the optimal 4-cover is the quadrant cover
    assert all(r[n + 1] < r[n] for n in range(1, 12))
    sq = Region.from_vertices([[0, 0], [1, 0], [1, 1], [0, 1]])
    quad = [[0.25, 0.25], [0.75, 0.25], [0.25, 0.75], [0.75, 0.75]]
    assert certify(sq, quad, r[4]).complete


def test_min_rejects_bad_options() -> None:
    sq = Region.from_vertices([[0, 0], [1, 0], [1, 1], [0, 1]])
    with pytest.raises(InvalidParameterError, match="time_limit"):
        cover_min(sq, 0.5, time_limit=0)
    with pytest.raises(InvalidParameterError, match="offsets"):
        cover_min(sq, 0.5, offsets=0)
