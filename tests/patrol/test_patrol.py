"""Tests of the patrol stage (coverage_opt.patrol) on hand-made hexagonal patches.

The patches come from ``tests/hexpatch.py``, an independent generator of the eq. (3) pattern
(standing in for the cover stage); the end-to-end tests over ``cover_region`` are in
``tests/patrol/test_patrol_cover.py``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.distance import cdist

from coverage_opt.errors import InvalidParameterError
from coverage_opt.patrol import (
    LEG_JUMP,
    LEG_RETURN,
    LEG_STEP,
    MAX_TURN,
    bridge_edges,
    check_patrol,
    drop_edges_outside,
    lattice_neighbours,
    plan_patrol,
    waypoint_headings,
)
from coverage_opt.types import Pose
from tests.cover_strategies import regions
from tests.hexpatch import FakeCover, FakeRegion, fake_cover, hex_patch

S3 = math.sqrt(3.0)


def hexagon(cx: float, cy: float, r: float) -> shapely.Polygon:
    return shapely.Polygon(
        [(cx + r * math.cos(a), cy + r * math.sin(a)) for a in np.linspace(0, 2 * np.pi, 7)[:-1]]
    )


REGIONS = {
    "square": shapely.box(0, 0, 20, 20),
    "hexagon": hexagon(0, 0, 10),
    "triangle": shapely.Polygon([(0, 0), (30, 0), (5, 18)]),
    "disk": shapely.Point(3, -2).buffer(9, 16),
    "L": shapely.Polygon([(0, 0), (20, 0), (20, 8), (8, 8), (8, 20), (0, 20)]),
    "ring": shapely.box(0, 0, 20, 20).difference(shapely.box(7, 7, 13, 13)),
    "U": shapely.Polygon([(0, 0), (20, 0), (20, 20), (15, 20), (15, 5), (5, 5), (5, 20), (0, 20)]),
}
CONVEX = ("square", "hexagon", "triangle", "disk")


def brute_neighbours(centers, lattice, radius, eps=0.05):
    """Neighbour sets by distance: lattice pairs at sqrt(3) R_c, off-lattice within (1+eps)."""
    d = cdist(centers, centers)
    s = S3 * radius
    on = np.all(lattice >= 1, axis=1)
    both = on[:, None] & on[None, :]
    adj = np.where(both, np.abs(d - s) <= 1e-9 * s, d <= (1 + eps) * s)
    np.fill_diagonal(adj, False)
    return adj


def drivable_neighbours(cov):
    """Brute-force neighbours whose segment stays in the region (the planner's step graph)."""
    adj = brute_neighbours(cov.centers, cov.lattice, cov.radius)
    lo, hi = np.nonzero(np.triu(adj))
    segs = shapely.linestrings(np.stack([cov.centers[lo], cov.centers[hi]], axis=1))
    out = ~shapely.covers(cov.region.polygon, segs)
    adj[lo[out], hi[out]] = adj[hi[out], lo[out]] = False
    return adj


def steps_are_edges(path, adj) -> bool:
    r = path.route
    return bool(np.all(adj[r[:-1], r[1:]]))


# ------------------------------------------------------------------------------------------
# neighbours
# ------------------------------------------------------------------------------------------


def test_def1_corrected_on_odd_and_even_columns():
    # a full 5 x 5 block; centre (3, 3) is in an odd column, (2, 3) in an even one
    pts, lat = hex_patch(shapely.box(0, 0, 7.0, 8.0), 1.0)
    adj = lattice_neighbours(lat, pts, 1.0).toarray() > 0
    index = {tuple(v): i for i, v in enumerate(lat.tolist())}

    def nbrs(col, k):
        return {tuple(lat[j]) for j in np.flatnonzero(adj[index[(col, k)]])}

    assert nbrs(3, 3) == {(3, 2), (3, 4), (2, 3), (2, 2), (4, 3), (4, 2)}  # odd: k, k-1
    assert nbrs(2, 3) == {(2, 2), (2, 4), (1, 3), (1, 4), (3, 3), (3, 4)}  # even: k, k+1
    # the printed Def. 1 (k-1 in the adjacent columns) is wrong for even columns:
    i, j = index[(2, 3)], index[(3, 2)]
    assert math.dist(pts[i], pts[j]) == pytest.approx(math.sqrt(1.5**2 + (1.5 * S3) ** 2))


@settings(max_examples=40, deadline=None)
@given(
    name=st.sampled_from(sorted(REGIONS)),
    radius=st.floats(0.6, 3.0),
    seed=st.integers(0, 2**31 - 1),
    n_extra=st.integers(0, 6),
)
def test_neighbours_match_brute_force(name, radius, seed, n_extra):
    poly = REGIONS[name]
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = poly.bounds
    extra = rng.uniform([x0, y0], [x1, y1], size=(n_extra, 2))
    pts, lat = hex_patch(poly, radius, extra=extra, shuffle_seed=seed)
    a = lattice_neighbours(lat, pts, radius)
    assert (a != a.T).nnz == 0
    adj = a.toarray() > 0
    np.testing.assert_array_equal(adj, brute_neighbours(pts, lat, radius))
    rows, cols = np.nonzero(adj)
    np.testing.assert_allclose(a.toarray()[rows, cols], np.hypot(*(pts[rows] - pts[cols]).T))
    on = np.all(lat >= 1, axis=1)
    assert np.all(adj[on][:, on].sum(axis=1) <= 6)


def _canonical_csr(adj_bool, pts):
    """Reference CSR via scipy's COO -> CSR with sorted indices (the former construction)."""
    from scipy import sparse

    lo, hi = np.nonzero(np.triu(adj_bool, k=1))
    d = np.hypot(*(pts[hi] - pts[lo]).T)
    n = len(pts)
    a = sparse.coo_array(
        (np.concatenate([d, d]), (np.concatenate([lo, hi]), np.concatenate([hi, lo]))),
        shape=(n, n),
    ).tocsr()
    a.sort_indices()
    return a


def _assert_same_csr(a, b):
    for f in ("indptr", "indices", "data"):
        x, y = getattr(a, f), getattr(b, f)
        assert x.dtype == y.dtype, f
        assert x.tobytes() == y.tobytes(), f  # bit-identical, order within rows included


@settings(max_examples=25, deadline=None)
@given(
    name=st.sampled_from(sorted(REGIONS)),
    seed=st.integers(0, 2**31 - 1),
    n_extra=st.integers(0, 6),
)
def test_neighbour_csr_is_the_sorted_coo_construction(name, seed, n_extra):
    # The direct O(N) CSR (6-slot rows, merged off-lattice rows) equals COO -> CSR + sort.
    poly = REGIONS[name]
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = poly.bounds
    extra = rng.uniform([x0, y0], [x1, y1], size=(n_extra, 2))
    pts, lat = hex_patch(poly, 1.3, extra=extra, shuffle_seed=seed)
    a = lattice_neighbours(lat, pts, 1.3)
    _assert_same_csr(a, _canonical_csr(brute_neighbours(pts, lat, 1.3), pts))


def test_neighbours_of_a_sparse_lattice_use_the_sorted_key_search():
    # two 4 x 4 blocks 5000 columns apart: the key box is far larger than the centre count
    cols = np.r_[1:5, 5001:5005]
    lk = np.array([(col, k) for col in cols for k in range(1, 5)])
    lk = lk[np.random.default_rng(3).permutation(len(lk))]
    x = 0.5 + 1.5 * (lk[:, 0] - 1)
    y = S3 * (lk[:, 1] - 1) + np.where(lk[:, 0] % 2 == 0, S3 / 2, 0.0)
    pts = np.column_stack([x, y])
    a = lattice_neighbours(lk, pts, 1.0)
    _assert_same_csr(a, _canonical_csr(brute_neighbours(pts, lk, 1.0), pts))
    assert a.nnz == 2 * 2 * (3 * 4 + 4 * 3 + 3 * 3)  # two blocks: vertical, horizontal, diagonal
    with pytest.raises(InvalidParameterError, match=r"\(l=5001, k=2\) is used by two"):
        lattice_neighbours(np.vstack([lk, [[5001, 2]]]), np.vstack([pts, [[99.0, 99.0]]]), 1.0)


def test_neighbour_errors():
    pts, lat = hex_patch(shapely.box(0, 0, 4, 4), 1.0)
    with pytest.raises(InvalidParameterError, match="used by two centres"):
        lattice_neighbours(np.vstack([lat, lat[:1]]), np.vstack([pts, pts[:1] + 9]), 1.0)
    with pytest.raises(InvalidParameterError, match="disagree"):
        lattice_neighbours(lat, pts * 1.1, 1.0)
    with pytest.raises(InvalidParameterError, match="shape"):
        lattice_neighbours(lat[:-1], pts, 1.0)
    with pytest.raises(InvalidParameterError, match="radius"):
        lattice_neighbours(lat, pts, -1.0)
    with pytest.raises(InvalidParameterError, match="empty"):
        lattice_neighbours(np.zeros((0, 2), int), np.zeros((0, 2)), 1.0)
    with pytest.raises(InvalidParameterError, match=">= 1"):
        lattice_neighbours([[0, 3]], [[0.0, 0.0]], 1.0)
    with pytest.raises(InvalidParameterError, match="non-finite"):
        lattice_neighbours([[1, 1]], [[np.nan, 0.0]], 1.0)


def test_edges_leaving_a_nonconvex_region_are_dropped():
    # a slit between columns 1 and 2 cuts the pairs that cross it
    poly = shapely.box(0, 0, 6, 6).difference(shapely.box(1.2, 0.8, 1.3, 6.5))
    pts, lat = hex_patch(poly, 1.0)
    adj = lattice_neighbours(lat, pts, 1.0)
    bd = shapely.distance(poly.boundary, shapely.points(pts))
    kept = drop_edges_outside(adj, pts, poly, bd)
    lo, hi = np.nonzero(np.triu(adj.toarray()))
    segs = shapely.linestrings(np.stack([pts[lo], pts[hi]], axis=1))
    inside = shapely.covers(poly, segs)
    assert not np.all(inside)  # the slit does cut some pairs
    np.testing.assert_array_equal(kept.toarray()[lo, hi] > 0, inside)
    # a convex region keeps every pair
    sq = shapely.box(0, 0, 6, 6)
    pts2, lat2 = hex_patch(sq, 1.0)
    adj2 = lattice_neighbours(lat2, pts2, 1.0)
    bd2 = shapely.distance(sq.boundary, shapely.points(pts2))
    assert (drop_edges_outside(adj2, pts2, sq, bd2) != adj2).nnz == 0


def test_bridges_join_components_inside_the_region():
    # two lattice blocks in a convex region, no centres in between
    pts, lat = hex_patch(shapely.box(0, 0, 5, 5), 1.0)
    far = pts + [9.0, 0.0]
    lat_far = lat + [6, 0]  # 6 columns right: parity kept, x shift 9 = 6 * 1.5
    allp, alll = np.vstack([pts, far]), np.vstack([lat, lat_far])
    adj = lattice_neighbours(alll, allp, 1.0)
    region = shapely.box(0, 0, 15, 5)
    b = bridge_edges(adj, allp, region, convex=True)
    assert b.nnz == 2  # one bridge, both directions
    i, j = np.nonzero(np.triu(b.toarray()))
    gap = cdist(pts, far).min()
    assert math.dist(allp[i[0]], allp[j[0]]) == pytest.approx(gap)
    # non-convex: the straight gap is blocked by a wall, so no bridge exists
    wall = region.difference(shapely.box(6.0, 0.0, 7.0, 5.0))
    assert bridge_edges(adj, allp, wall, convex=False).nnz == 0


# ------------------------------------------------------------------------------------------
# the walk
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(REGIONS))
def test_paper_mode_is_the_greedy_rule(name):
    cov = fake_cover(REGIONS[name], 1.0)
    path = plan_patrol(cov, mode="paper")
    adj = drivable_neighbours(cov)
    bd = cov.region.distance_to_boundary(cov.centers)
    assert check_patrol(path) == ()
    assert path.jumps == 0 and np.all(path.kinds == LEG_STEP) and np.all(path.gears == 1)
    r = path.route
    assert len(set(r.tolist())) == r.size  # each centre at most once
    assert steps_are_edges(path, adj)
    visited = np.zeros(len(cov.centers), dtype=bool)
    visited[r[0]] = True
    for a, b in zip(r[:-1], r[1:], strict=True):
        free = np.flatnonzero(adj[a] & ~visited)
        assert bd[b] <= bd[free].min() + 1e-9  # Def. 2: smallest distance to the boundary
        visited[b] = True
    # it stops at a dead end: no unvisited neighbour is left at the last centre
    assert not np.any(adj[r[-1]] & ~visited)
    assert path.visited_fraction == pytest.approx(r.size / len(cov.centers))


@pytest.mark.parametrize("name", sorted(REGIONS))
def test_complete_mode_visits_every_centre_once(name):
    cov = fake_cover(REGIONS[name], 1.0)
    path = plan_patrol(cov)
    n = len(cov.centers)
    adj = drivable_neighbours(cov)
    assert check_patrol(path) == ()
    assert sorted(path.order.tolist()) == list(range(n))  # every centre exactly once
    assert path.visited_fraction == 1.0
    assert steps_are_edges(path, adj)
    # greedy steps reach new centres; a jump path runs through visited centres and its last
    # leg reaches a new one, so the jump legs reach exactly `jumps` new centres
    seen = {int(path.route[0])}
    new_by_jump = 0
    for w, kind in zip(path.route[1:].tolist(), path.kinds.tolist(), strict=True):
        if kind == LEG_STEP:
            assert w not in seen
        elif w not in seen:
            assert kind == LEG_JUMP
            new_by_jump += 1
        seen.add(w)
    assert new_by_jump == path.jumps
    assert (path.jumps == 0) == (not np.any(path.kinds == LEG_JUMP))
    assert path.jump_length == pytest.approx(path.leg_lengths[path.kinds == LEG_JUMP].sum())
    m = path.metrics()
    assert m["length"] >= m["lower_bound"] * (1 - 1e-12)
    assert m["length_ratio"] == pytest.approx(path.length / ((n - 1) * S3))
    if name in CONVEX:
        assert m["reverse_legs"] <= 1


def test_no_leg_turns_back():
    for name in sorted(REGIONS):
        path = plan_patrol(fake_cover(REGIONS[name], 1.0), closed=True)
        d = np.diff(path.poses[:, :2], axis=0)
        h = np.arctan2(d[:, 1], d[:, 0]) + np.where(path.gears < 0, np.pi, 0.0)
        turn = np.abs((np.diff(h) + np.pi) % (2 * np.pi) - np.pi)
        assert np.all(turn <= MAX_TURN), name
        assert path.metrics()["max_heading_offset"] < math.pi / 2


def test_determinism():
    cov = fake_cover(REGIONS["U"], 1.0)
    for mode in ("paper", "complete"):
        a = plan_patrol(cov, Pose(10.0, 1.0, 0.3), mode=mode, closed=True)
        b = plan_patrol(cov, Pose(10.0, 1.0, 0.3), mode=mode, closed=True)
        np.testing.assert_array_equal(a.route, b.route)
        np.testing.assert_array_equal(a.poses, b.poses)
        np.testing.assert_array_equal(a.gears, b.gears)


def test_spiral_turns_one_way():
    # on a square the paper walk is a spiral: it winds one way round the centre, ring after
    # ring, moving steadily inwards (boundary distance grows with the visit index)
    from scipy.stats import spearmanr

    cov = fake_cover(REGIONS["square"], 1.0)
    path = plan_patrol(cov, mode="paper")
    assert path.visited_fraction == 1.0
    q = path.poses[:, :2] - [10.0, 10.0]
    ang = np.unwrap(np.arctan2(q[:, 1], q[:, 0]))
    far = np.hypot(*q.T) > 3.0
    step = np.diff(ang)[far[1:] & far[:-1]]
    assert abs(step.sum()) > 0.95 * np.abs(step).sum()  # hardly ever winds backwards
    assert abs(step.sum()) > 4 * 2 * np.pi  # at least four rings
    bd = cov.region.distance_to_boundary(path.poses[:, :2])
    assert spearmanr(np.arange(bd.size), bd)[0] > 0.9


@pytest.mark.parametrize(("theta", "dx"), [(0.0, 1.5), (math.pi, -1.5)])
def test_tie_at_the_start_follows_the_start_heading(theta, dx):
    # centre (11, sqrt(3)/2) has two neighbours on the bottom edge at the same distance (0):
    # the walk takes the one ahead, keeping the boundary on the side where it lies
    cov = fake_cover(REGIONS["square"], 1.0)
    path = plan_patrol(cov, Pose(11.0, S3 / 2, theta), mode="paper")
    np.testing.assert_allclose(path.poses[0, :2], [11.0, S3 / 2])
    np.testing.assert_allclose(path.poses[1, :2], [11.0 + dx, 0.0], atol=1e-12)


def test_start_pose_picks_the_nearest_centre():
    cov = fake_cover(REGIONS["square"], 1.0)
    for x, y in ((10.2, 9.7), (0.1, 19.9), (19.0, 3.0)):
        path = plan_patrol(cov, Pose(x, y, 0.0))
        expect = int(np.argmin(np.hypot(*(cov.centers - [x, y]).T)))
        assert path.route[0] == expect


# ------------------------------------------------------------------------------------------
# golden orders (reviewed on a plot: a counter-clockwise spiral from the start centre)
# ------------------------------------------------------------------------------------------

GOLDEN_HEXAGON = [0, 2, 1, 5, 9, 13, 14, 15, 12, 8, 4, 3, 7, 11, 10, 6]
GOLDEN_TRIANGLE_ROUTE = [0, 1, 2, 5, 7, 8, 7, 5, 6, 3, 4]
GOLDEN_TRIANGLE_GEARS = [1, 1, 1, 1, 1, -1, 1, 1, 1, 1]


def test_golden_hexagon():
    cov = fake_cover(hexagon(5, 5, 4), 1.0)
    assert len(cov.centers) == 16
    path = plan_patrol(cov)
    assert path.route.tolist() == GOLDEN_HEXAGON
    assert path.jumps == 0 and path.visited_fraction == 1.0
    paper = plan_patrol(cov, mode="paper")
    assert paper.route.tolist() == GOLDEN_HEXAGON  # the paper's walk is already complete here


def test_golden_triangle_with_a_leaf():
    # centre 8 at the sharp corner has a single neighbour (7): the walk enters it and backs out
    cov = fake_cover(shapely.Polygon([(0, 0), (9, 0), (1, 5)]), 1.0)
    adj = brute_neighbours(cov.centers, cov.lattice, 1.0)
    assert np.flatnonzero(adj[8]).tolist() == [7]
    start = Pose(0.5, 0.0, 0.0)  # centre 0
    path = plan_patrol(cov, start)
    assert path.route.tolist() == GOLDEN_TRIANGLE_ROUTE
    assert path.gears.tolist() == GOLDEN_TRIANGLE_GEARS
    assert path.jumps == 1
    # without a start pose the walk starts at a leaf (least degree): 8, and leaves 4 last
    default = plan_patrol(cov)
    assert default.route.tolist() == [8, 7, 5, 2, 0, 1, 3, 4, 3, 6]
    assert default.gears.tolist() == [1, 1, 1, 1, 1, 1, 1, -1, 1]
    paper = plan_patrol(cov, start, mode="paper")
    assert paper.route.tolist() == GOLDEN_TRIANGLE_ROUTE[:6]
    assert paper.visited_fraction == pytest.approx(6 / 9)
    # the reverse leg keeps the robot facing the leaf: heading within pi/2 of the reversed leg
    assert check_patrol(path) == ()


# ------------------------------------------------------------------------------------------
# closed loop, headings, metrics, odd inputs
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(REGIONS))
def test_closed_loop(name):
    cov = fake_cover(REGIONS[name], 1.0)
    path = plan_patrol(cov, closed=True)
    assert check_patrol(path) == ()
    assert path.closed and path.route[0] == path.route[-1]
    np.testing.assert_allclose(path.poses[0], path.poses[-1])
    ret = np.flatnonzero(path.kinds == LEG_RETURN)
    assert ret.size >= 1 and ret[-1] == path.kinds.size - 1
    assert np.all(np.diff(ret) == 1)  # the return is one block at the end
    open_path = plan_patrol(cov)
    np.testing.assert_array_equal(path.order, open_path.order)
    assert path.length > open_path.length
    # the paper's walk closed: the return runs through visited centres only
    paper = plan_patrol(cov, mode="paper", closed=True)
    assert check_patrol(paper) == () and paper.route[-1] == paper.route[0]
    assert set(paper.route.tolist()) == set(paper.order.tolist())


def test_closed_loop_from_a_leaf_start():
    cov = fake_cover(shapely.Polygon([(0, 0), (9, 0), (1, 5)]), 1.0)
    path = plan_patrol(cov, Pose(6.5, 0.0, math.pi), closed=True)  # start at the leaf 8
    assert path.route[0] == 8
    assert check_patrol(path) == ()
    assert path.gears[-1] == -1  # it backs into the leaf, facing along the first leg


def test_headings_bisect_the_turns():
    pts = np.array([[0, 0], [1, 0], [1.5, S3 / 2], [1, S3], [0, S3]])
    th = waypoint_headings(pts, [1, 1, 1, 1], closed=False)
    np.testing.assert_allclose(np.degrees(th), [0, 30, 90, 150, 180 - 360], atol=1e-12)
    # a reverse leg: the robot keeps facing +x while backing from (2, 0) to (1, 0)
    th = waypoint_headings([[0, 0], [2, 0], [1, 0]], [1, -1], closed=False)
    np.testing.assert_allclose(th, [0, 0, 0], atol=1e-12)
    # closed: the start pose bisects the last and the first leg
    sq = [[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]]
    th = waypoint_headings(sq, [1, 1, 1, 1], closed=True)
    np.testing.assert_allclose(np.degrees(th), [-45, 45, 135, -135, -45], atol=1e-12)


def test_metrics_and_fields():
    cov = fake_cover(REGIONS["L"], 1.0)
    path = plan_patrol(cov)
    m = path.metrics()
    n = len(cov.centers)
    assert m["centers"] == n and m["waypoints"] == path.route.size == path.poses.shape[0]
    assert m["lower_bound"] == pytest.approx((n - 1) * S3)
    assert m["length"] == pytest.approx(path.leg_lengths.sum())
    assert m["jumps"] == path.jumps and m["visited"] == n
    assert path.gears.size == path.kinds.size == path.route.size - 1
    assert len(path.waypoints) == path.route.size
    assert not path.poses.flags.writeable
    seen, revisit = set(), 0.0
    for i, c in enumerate(path.route.tolist()):
        if c in seen:
            revisit += path.leg_lengths[i - 1]
        seen.add(c)
    assert m["revisit_length"] == pytest.approx(revisit)


def test_single_centre_and_isolated_centres():
    poly = shapely.box(0, 0, 1, 1)
    one = FakeCover(FakeRegion(poly, True), 1.0, np.array([[0.5, 0.5]]), np.array([[1, 1]]))
    path = plan_patrol(one, Pose(0.5, 0.5, 0.7), closed=True)
    assert path.route.tolist() == [0] and path.poses.shape == (1, 3) and not path.closed
    assert path.visited_fraction == 1.0 and check_patrol(path) == ()
    assert math.isnan(path.metrics()["length_ratio"])
    # an off-lattice centre 1.9 sqrt(3) R_c away from the block: reached by a bridge
    pts, lat = hex_patch(shapely.box(0, 0, 4, 4), 1.0)
    far = pts[np.argmax(pts[:, 0])] + [1.9 * S3, 0]
    region = shapely.box(0, 0, far[0] + 0.1, 4)
    cov = FakeCover(
        FakeRegion(region, True), 1.0, np.vstack([pts, far]), np.vstack([lat, [-1, -1]])
    )
    assert plan_patrol(cov, mode="paper").visited_fraction < 1.0
    path = plan_patrol(cov)
    assert path.visited_fraction == 1.0 and check_patrol(path) == ()


def test_plan_patrol_errors():
    cov = fake_cover(REGIONS["square"], 1.0)
    with pytest.raises(InvalidParameterError, match="mode"):
        plan_patrol(cov, mode="zigzag")
    with pytest.raises(InvalidParameterError, match="Pose"):
        plan_patrol(cov, start=(1.0, 2.0, 0.0))


def test_check_patrol_detects_faults():
    import dataclasses

    cov = fake_cover(REGIONS["U"], 1.0)
    path = plan_patrol(cov)
    poses = path.poses.copy()
    poses[3, 2] += math.pi  # a heading turned around
    bad = dataclasses.replace(path, poses=poses)
    assert any("heading" in p for p in check_patrol(bad))
    poses = path.poses.copy()
    poses[5, :2] = [10.0, 10.0]  # in the notch of the U, off its centre
    bad = dataclasses.replace(path, poses=poses)
    problems = " ".join(check_patrol(bad))
    assert "not on their centres" in problems and "outside" in problems
    assert "leave the region" in problems
    bad = dataclasses.replace(path, order=path.order[::-1])
    assert any("first visits" in p for p in check_patrol(bad))


def test_draw_patrol():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from coverage_opt.plotting.patrol import draw_patrol

    path = plan_patrol(fake_cover(shapely.Polygon([(0, 0), (9, 0), (1, 5)]), 1.0), closed=True)
    fig, ax = plt.subplots()
    try:
        artists = draw_patrol(ax, path)
        texts = [t.get_text() for t in ax.texts]
        assert texts == ["1", str(path.route.size)]
        assert len(artists) >= 5
    finally:
        plt.close(fig)


def test_refined_headings_are_joinable_in_rear_axle_frames():
    from coverage_opt.motion.frame import LegFrame
    from coverage_opt.patrol import leg_margins

    wheelbase = 1.0
    for name in sorted(REGIONS):
        poly = shapely.affinity.scale(REGIONS[name], 0.5, 0.5, origin=(0, 0))
        cov = fake_cover(poly, 0.5)  # l = 2 R_c: bisector headings break some rear frames
        plain = plan_patrol(cov, closed=True)
        refined = plan_patrol(cov, closed=True, wheelbase=wheelbase)
        np.testing.assert_array_equal(plain.route, refined.route)
        pts = refined.poses[:, :2]
        before = leg_margins(pts, plain.poses[:, 2], plain.gears, wheelbase)
        after = leg_margins(pts, refined.poses[:, 2], refined.gears, wheelbase)
        assert after.min() > 0.0 and after.min() >= before.min()
        assert leg_margins(pts, refined.poses[:, 2], refined.gears).min() > 0.0  # guide frame
        assert refined.metrics()["min_rear_margin"] == pytest.approx(after.min())
        assert check_patrol(refined) == ()
        # the trajectory stage's own leg frame accepts every leg (reverse legs turned round)
        wps = refined.waypoints
        for a, b, g in zip(wps[:-1], wps[1:], refined.gears.tolist(), strict=True):
            if g < 0:
                a, b = Pose(a.x, a.y, a.theta + math.pi), Pose(b.x, b.y, b.theta + math.pi)
            LegFrame.from_poses(a, b, wheelbase)
    # the square has a leg that the plain bisectors leave outside the chart at this wheelbase
    cov = fake_cover(shapely.box(0, 0, 10, 10), 0.5)
    plain = plan_patrol(cov, closed=True)
    assert leg_margins(plain.poses[:, :2], plain.poses[:, 2], plain.gears, wheelbase).min() < 0
    bad = dataclasses_replace(plain, wheelbase=wheelbase)
    assert any("rear-axle" in p for p in check_patrol(bad))


def dataclasses_replace(obj, **kw):
    import dataclasses

    return dataclasses.replace(obj, **kw)


def test_refine_leaves_good_headings_alone():
    from coverage_opt.patrol import refine_headings

    cov = fake_cover(REGIONS["hexagon"], 3.0)
    path = plan_patrol(cov)
    th = refine_headings(path.poses[:, :2], path.gears, path.poses[:, 2], False, 0.5, target=0.1)
    np.testing.assert_array_equal(th, path.poses[:, 2])
    with pytest.raises(InvalidParameterError, match="wheelbase"):
        plan_patrol(cov, wheelbase=-1.0)


def test_plan_patrol_size_limit():
    """More centres than ``max_centers`` is a clear error, raised before any graph is built;
    the limit is overridable and validated."""
    from coverage_opt.patrol import MAX_PATROL_CENTERS

    cov = fake_cover(REGIONS["square"], 1.0)
    n = len(cov.centers)
    assert MAX_PATROL_CENTERS >= 1_000_000  # the scaling benchmark's 1e6 decade must run
    msg = rf"has {n} disk centres.*max_centers = {n - 1}"
    with pytest.raises(InvalidParameterError, match=msg):
        plan_patrol(cov, max_centers=n - 1)
    path = plan_patrol(cov, max_centers=n)  # exactly at the limit: fine
    assert path.visited_fraction == 1.0 and check_patrol(path) == ()
    for bad in (0, -5, 2.5, True, "10"):
        with pytest.raises(InvalidParameterError, match="max_centers must be an integer"):
            plan_patrol(cov, max_centers=bad)


@settings(max_examples=40, deadline=None)
@given(regions(), st.integers(0, 2**32 - 1))
def test_boundary_direction_by_blocks_is_bit_identical(region, seed):
    """The walk's tie-break direction computed by blocks of centres equals the per-point
    formula bit for bit (nan on the boundary included): random points, vertices, points on
    the edges."""
    from coverage_opt.patrol.walk import _BoundaryDirection, _segments

    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = region.bounds
    segs = _segments(region.polygon)
    on_edge = segs[:, :2] + rng.uniform(0, 1, (len(segs), 1)) * (segs[:, 2:] - segs[:, :2])
    pts = np.vstack(
        [rng.uniform([x0, y0], [x1, y1], (600, 2)), region.all_vertices, on_edge]
    )
    bdir = _BoundaryDirection(region.polygon, pts)
    for i in rng.permutation(len(pts)):
        want, got = bdir.direction(pts[i]), bdir.of_centre(int(i))
        assert (math.isnan(want) and math.isnan(got)) or want == got
    assert len(bdir.cache) == -(-len(pts) // _BoundaryDirection.BLOCK)
