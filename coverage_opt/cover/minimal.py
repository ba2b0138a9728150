"""The ``min`` cover mode: the fewest disks we can find, proved complete by the certificate.

Search the pattern's orientation (columns along either rectangle side) and offset (a grid over
one lattice cell); keep, for each, the lattice disks whose hexagonal cell meets Ω (this gives
every column, even or odd, its own count); take the best as the backbone, add candidate centres
(other offsets near the boundary, boundary points, and for small regions a fine grid) and pick a
minimum-cardinality subset with an exact set-cover MILP (scipy ``milp``/HiGHS) over witness
points, adding the certificate's uncovered points as new witnesses until the certificate proves
the choice complete (lazy constraints). The ``certified`` cover
(:func:`~coverage_opt.cover.certified.cover_certified`) is the first upper bound.

What is optimal and what is heuristic in ``min``: when HiGHS reports the last MILP optimal, the
result is a minimum-cardinality subset of the candidate set C that covers Ω -- the final witness
set W lies in Ω, so any subset of C covering Ω covers W, and the chosen subset covers all of Ω
by the certificate. The candidate set, the orientation/offset search and the witness refinement
are heuristics: nothing is claimed about covers with centres outside C. With a time limit the
MILP may stop early; ``info["milp_status"]`` and ``info["optimal"]`` say so.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import shapely
from scipy.spatial import cKDTree

from coverage_opt.cover.certificate import COMPLETE_RTOL, certify
from coverage_opt.cover.certified import (
    Outside,
    check_outside,
    cover_certified,
    polygonal,
    prune,
    repair,
)
from coverage_opt.cover.disk_cover import DiskCover
from coverage_opt.cover.geometry import OrientedRect, min_area_rectangle
from coverage_opt.cover.lattice import (
    MAX_LATTICE_POINTS,
    NOT_ON_LATTICE,
    SQRT3,
    HexLattice,
    check_point_count,
)
from coverage_opt.cover.paper import paper_counts, paper_lattice, paper_pattern
from coverage_opt.cover.region import Region
from coverage_opt.types import FloatArray, IntArray
from coverage_opt.validate import integer_at_least, positive

__all__ = ["lattice_search", "cover_min"]


# ---------------------------------------------------------------------- min: lattice search
def _hexagons(points: FloatArray, radius: float, angle: float) -> np.ndarray:
    """Regular hexagons (the lattice's Voronoi cells) around points, pointy along ``angle``."""
    a = angle + np.arange(6) * np.pi / 3
    ring = radius * np.stack([np.cos(a), np.sin(a)], axis=1)
    coords = points[:, None, :] + ring[None, :, :]
    return shapely.polygons(coords)


def _lattice_points(
    rect: OrientedRect,
    angle: float,
    offset: tuple[float, float],
    radius: float,
    max_points: int = MAX_LATTICE_POINTS,
) -> tuple[HexLattice, IntArray, FloatArray]:
    """Lattice points (column direction ``angle``, shifted by ``offset``) around ``rect``."""
    c = np.asarray(rect.center)
    half = 0.5 * math.hypot(rect.width, rect.height) + 2.0 * radius
    u = np.array([math.cos(angle), math.sin(angle)])
    v = np.array([-u[1], u[0]])
    origin = c - half * u - (half + SQRT3 * radius) * v + offset[0] * u + offset[1] * v
    lat = HexLattice((float(origin[0]), float(origin[1])), angle, radius)
    m = int(math.ceil(2 * half / (1.5 * radius))) + 2
    n = int(math.ceil((2 * half + SQRT3 * radius) / (SQRT3 * radius))) + 2
    check_point_count(m * n, max_points, f"a lattice of the min search ({m} x {n})")
    ll, kk = np.meshgrid(np.arange(1, m + 1), np.arange(1, n + 1), indexing="ij")
    lk = np.stack([ll.ravel(), kk.ravel()], axis=1).astype(np.int64)
    return lat, lk, lat.point(lk)


def _hex_select(region: Region, points: FloatArray, radius: float, angle: float) -> np.ndarray:
    """Mask of the lattice points whose hexagonal cell meets Ω in positive area.

    The hexagons tile the plane and lie inside the disks, so the selected disks cover Ω.
    """
    near = region.distance(points) <= radius
    idx = np.nonzero(near)[0]
    hexes = _hexagons(points[idx], radius, angle)
    inside = shapely.contains(region.polygon, hexes)
    keep = inside.copy()
    rest = ~inside
    if np.any(rest):
        area = shapely.area(shapely.intersection(hexes[rest], region.polygon))
        keep[rest] = area > 1e-12 * radius * radius
    mask = np.zeros(len(points), dtype=bool)
    mask[idx[keep]] = True
    return mask


def lattice_search(
    region: Region,
    radius: float,
    rect: OrientedRect,
    offsets: int = 8,
    max_points: int = MAX_LATTICE_POINTS,
) -> list[dict[str, Any]]:
    """Count, for each orientation and offset of the lattice, the hexagons that meet Ω.

    Orientations: columns along the rectangle's width side or its height side. Offsets: an
    ``offsets`` x ``offsets`` grid over one lattice cell ``[0, 1.5 R_c) x [0, sqrt(3) R_c)``
    (the lattice is invariant under ``(1.5, sqrt(3)/2) R_c`` and ``(0, sqrt(3)) R_c``, so this
    covers every translation). The paper's own placement is included as the first entry.
    Each lattice may hold at most ``max_points`` points (checked before allocating).

    Returns
    -------
    list of dict
        Sorted by count: ``count``, ``angle`` [rad], ``offset`` [m], ``lattice``, ``lk``
        (selected indices), ``points`` (selected world positions).
    """
    offsets = integer_at_least(offsets, "offsets", 1)
    results = []
    max_points = integer_at_least(max_points, "max_points", 1)
    paper = paper_lattice(radius, rect)
    n_p, m_p = paper_counts(rect.width, rect.height, radius)
    check_point_count((n_p + 2) * (m_p + 2), max_points, "the paper's lattice of the min search")
    p = paper_pattern(rect.width, rect.height, radius, max_points=max_points)
    # the paper's lattice (extended one ring beyond the rectangle)
    configs: list[tuple[float, tuple[float, float] | None]] = [(rect.angle, None)]
    for angle in (rect.angle, rect.angle + math.pi / 2):
        for a in range(offsets):
            for b in range(offsets):
                configs.append((angle, (a / offsets * 1.5 * radius, b / offsets * SQRT3 * radius)))
    for angle, off in configs:
        if off is None:
            lat = paper
            lk = np.concatenate([
                np.stack(np.meshgrid(np.arange(0, p.m + 2), np.arange(0, p.n + 2),
                                     indexing="ij"), axis=-1).reshape(-1, 2)
            ]).astype(np.int64)
            pts = lat.point(lk)
        else:
            lat, lk, pts = _lattice_points(rect, angle, off, radius, max_points)
        mask = _hex_select(region, pts, radius, angle)
        results.append({
            "count": int(mask.sum()), "angle": angle, "offset": off, "lattice": lat,
            "lk": lk[mask], "points": pts[mask],
        })
    results.sort(key=lambda r: r["count"])  # stable: the paper's placement wins ties
    return results


def _rebase(lat: HexLattice, lk: IntArray) -> tuple[HexLattice, IntArray]:
    """Shift indices to start at 1 (columns by an even number, keeping the parity)."""
    lmin, kmin = int(lk[:, 0].min()), int(lk[:, 1].min())
    dl = 2 * ((lmin - 1) // 2)
    dk = kmin - 1
    origin = lat.point([[1 + dl, 1 + dk]])[0]
    new = HexLattice((float(origin[0]), float(origin[1])), lat.angle, lat.radius)
    return new, lk - np.array([dl, dk])


# ---------------------------------------------------------------------- min: set cover
def _boundary_samples(
    region: Region, spacing: float, max_points: int = MAX_LATTICE_POINTS
) -> FloatArray:
    pts = [region.all_vertices]
    rings = shapely.get_rings(region.polygon)
    counts = [max(int(math.ceil(ring.length / spacing)), 3) for ring in rings]
    check_point_count(sum(counts), max_points, f"boundary samples at spacing {spacing:g} m")
    for ring, n in zip(rings, counts, strict=True):
        t = np.linspace(0.0, ring.length, n, endpoint=False)
        pts.append(shapely.get_coordinates(shapely.line_interpolate_point(ring, t)))
    # interpolated boundary points can round to just outside Ω: nudge them in
    return region.nearest_points(np.concatenate(pts))


def _grid_inside(
    region: Region,
    spacing: float,
    rect: OrientedRect | None = None,
    max_points: int = MAX_LATTICE_POINTS,
) -> FloatArray:
    """Points of a triangular grid with the given spacing [m] that lie in Ω.

    With ``rect`` the grid is aligned with the rectangle's axes and centred on its centre
    (symmetric placements such as the centre of a square are then grid points).
    """
    if rect is None:
        x0, y0, x1, y1 = region.bounds
        rect = OrientedRect(((x0 + x1) / 2, (y0 + y1) / 2), x1 - x0 + 1e-300,
                            y1 - y0 + 1e-300, 0.0)
    dy = spacing * SQRT3 / 2
    nx = int(math.ceil(rect.width / (2 * spacing))) + 1
    ny = int(math.ceil(rect.height / (2 * dy))) + 1
    check_point_count(
        (2 * nx + 1) * (2 * ny + 1), max_points, f"a grid of spacing {spacing:g} m over the region"
    )
    jj, ii = np.meshgrid(np.arange(-ny, ny + 1), np.arange(-nx, nx + 1), indexing="ij")
    x = (ii + 0.5 * (jj % 2)) * spacing
    y = jj * dy
    local = np.stack([x.ravel(), y.ravel()], axis=1)
    grid = local @ rect.rotation.T + np.asarray(rect.center)
    return grid[region.contains(grid)]


def _unique_index(a: FloatArray, scale: float) -> IntArray:
    """Indices of the first occurrence of each point (points closer than 1e-9 scale merge)."""
    key = np.round(a / (1e-9 * scale)).astype(np.int64)
    _, idx = np.unique(key, axis=0, return_index=True)
    return np.sort(idx)


def _unique_rows(a: FloatArray, scale: float) -> FloatArray:
    return a[_unique_index(a, scale)]


def _reduce(a: Any) -> tuple[Any, IntArray]:
    """Shrink a set-cover matrix without changing its optimum value.

    Identical and dominated rows (a witness whose covering set contains another witness's
    covering set is implied) and dominated columns (a candidate covering a subset of what
    another candidate covers; of identical ones the first is kept) are removed.

    Returns
    -------
    a : csr_matrix
        The reduced 0/1 matrix.
    cols : (k,) int ndarray
        Original indices of the kept columns.
    """
    a = a.tocsr()
    a.sort_indices()
    # identical rows (hash of the sorted column indices)
    seen: dict[bytes, int] = {}
    for i in range(a.shape[0]):
        seen.setdefault(a.indices[a.indptr[i]:a.indptr[i + 1]].tobytes(), i)
    a = a[np.sort(np.fromiter(seen.values(), dtype=np.int64))]
    # dominated rows: row i goes if some shorter row j is a subset of it; such an i contains
    # the rarest column of j, so only the rows of that column are compared with j
    drop_rows = np.zeros(a.shape[0], dtype=bool)
    csc = a.tocsc()
    colcount = np.diff(csc.indptr)
    rlen = np.diff(a.indptr)
    row_of = np.repeat(np.arange(a.shape[0]), rlen)
    by_rarity = np.lexsort((colcount[a.indices], row_of))
    rarest = a.indices[by_rarity[a.indptr[:-1]]]
    counts = colcount[rarest]
    js = np.repeat(np.arange(a.shape[0]), counts)
    offsets = np.repeat(csc.indptr[rarest] - np.cumsum(counts) + counts, counts)
    is_ = csc.indices[offsets + np.arange(int(counts.sum()))]
    keep_pairs = rlen[is_] > rlen[js]
    js, is_ = js[keep_pairs], is_[keep_pairs]
    # subset test on bitsets of the rows (64 columns per word)
    words = (a.shape[1] + 63) // 64
    bits = np.zeros((a.shape[0], words), dtype=np.uint64)
    shift = (a.indices % 64).astype(np.uint64)
    np.bitwise_or.at(bits, (row_of, a.indices // 64), np.left_shift(np.uint64(1), shift))
    for start in range(0, len(js), 500000):  # bounded memory
        jj, ii = js[start:start + 500000], is_[start:start + 500000]
        subset = ~np.any(bits[jj] & ~bits[ii], axis=1)
        drop_rows[ii[subset]] = True
    a = a[~drop_rows]
    clen = np.asarray(a.sum(axis=0)).ravel()
    t = (a.T @ a).tocoo()
    dom = (t.data == clen[t.row]) & ((clen[t.col] > clen[t.row]) | (
        (clen[t.col] == clen[t.row]) & (t.col < t.row)))
    drop_cols = np.zeros(a.shape[1], dtype=bool)
    drop_cols[t.row[dom]] = True
    drop_cols |= clen == 0
    cols = np.nonzero(~drop_cols)[0]
    return a[:, cols].tocsr(), cols


def _solve_set_cover(
    witnesses: FloatArray,
    candidates: FloatArray,
    radius: float,
    time_limit: float,
    max_count: int | None = None,
) -> tuple[np.ndarray | None, dict[str, Any]]:
    """Minimum number of candidate disks covering every witness (scipy milp / HiGHS).

    ``max_count`` adds the constraint ``sum x <= max_count`` (status 2 = infeasible: no such
    subset exists).
    """
    from scipy.optimize import Bounds, LinearConstraint, milp
    from scipy.sparse import coo_matrix

    tree_w, tree_c = cKDTree(witnesses), cKDTree(candidates)
    reach = radius * (1.0 + COMPLETE_RTOL)  # the certificate's tolerance
    pairs = tree_w.sparse_distance_matrix(tree_c, reach, output_type="coo_matrix")
    rows, cols = pairs.row, pairs.col
    # sparse_distance_matrix omits exact zero distances: add the coincident pairs back
    d0, j0 = tree_c.query(witnesses)
    zero = d0 == 0.0
    rows = np.concatenate([rows, np.nonzero(zero)[0]])
    cols = np.concatenate([cols, j0[zero]])
    a = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(witnesses), len(candidates)))
    a = a.tocsr()
    a.data[:] = 1.0
    if np.any(np.diff(a.indptr) == 0):
        return None, {"status": "uncoverable witness"}
    a, col_ids = _reduce(a)
    constraints = [LinearConstraint(a, lb=1.0, ub=np.inf)]
    if max_count is not None:
        constraints.append(LinearConstraint(np.ones((1, a.shape[1])), lb=0, ub=max_count))
    res = milp(
        c=np.ones(a.shape[1]),
        constraints=constraints,
        integrality=np.ones(a.shape[1]),
        bounds=Bounds(0.0, 1.0),
        options={"time_limit": max(time_limit, 0.1), "disp": False},
    )
    info = {
        "status": int(res.status),
        "message": str(res.message),
        "optimal": res.status == 0,
        "mip_gap": getattr(res, "mip_gap", None),
        "bound": getattr(res, "mip_dual_bound", None),
        "rows": int(a.shape[0]),
        "cols": int(a.shape[1]),
        "witness_rows": int(len(witnesses)),
    }
    if res.x is None:
        return None, info
    x = np.zeros(len(candidates), dtype=bool)
    x[col_ids[res.x > 0.5]] = True
    return x, info


def _arrangement_witnesses(
    region: Region, candidates: FloatArray, radius: float, eps: float = 1e-4
) -> FloatArray:
    """Witness points next to every vertex of the arrangement of the candidate circles in Ω.

    Where the circles of candidates ``i`` and ``j`` cross at ``v``, the point ``v`` pushed by
    ``eps R_c`` away from both centres lies in the face outside both disks; where a circle
    crosses a boundary edge, the crossing pushed along the edge away from the centre. If a set
    of chosen disks leaves a gap, the gap is a face of their arrangement and has such a vertex
    (or a vertex of Ω), so covering these witnesses excludes the gap up to degenerate
    configurations (three circles through one point, features smaller than ``eps R_c``), which
    the certificate still catches.
    """
    pts = [region.all_vertices]
    tree = cKDTree(candidates)
    pairs = tree.query_pairs(2.0 * radius, output_type="ndarray")
    if len(pairs):
        ci, cj = candidates[pairs[:, 0]], candidates[pairs[:, 1]]
        d = np.hypot(*(cj - ci).T)
        ok = d > 0
        ci, cj, d = ci[ok], cj[ok], d[ok]
        h = np.sqrt(np.maximum(radius**2 - (d / 2) ** 2, 0.0)) + eps * radius
        mid = (ci + cj) / 2
        n = np.stack([-(cj - ci)[:, 1], (cj - ci)[:, 0]], axis=1) / d[:, None]
        pts += [mid + h[:, None] * n, mid - h[:, None] * n]
    segs = region.boundary_segments
    seg_tree = shapely.STRtree(shapely.linestrings(segs))
    ci_idx, si = seg_tree.query(
        shapely.points(candidates), predicate="dwithin", distance=radius
    )
    if len(ci_idx):
        o, a, b = candidates[ci_idx], segs[si, 0], segs[si, 1]
        q = b - a
        w = a - o
        qq = np.einsum("ij,ij->i", q, q)
        qw = np.einsum("ij,ij->i", q, w)
        ww = np.einsum("ij,ij->i", w, w)
        disc = qw**2 - qq * (ww - radius**2)
        good = disc >= 0
        root = np.sqrt(np.where(good, disc, 0.0))
        unit = q / np.sqrt(qq)[:, None]
        step = eps * radius / np.sqrt(qq)
        for sign in (-1.0, 1.0):
            t = (-qw + sign * root) / qq
            inside = good & (t >= 0) & (t <= 1)
            p = a + t[:, None] * q
            away = np.sign(np.einsum("ij,ij->i", p - o, unit))
            t2 = np.clip(t + away * step, 0.0, 1.0)
            pts.append((a + t2[:, None] * q)[inside])
    out = np.concatenate(pts)
    return out[region.contains(out)]


class _SetCover:
    """The lazy set-cover loop of ``min``: MILP over witnesses, certificate, more witnesses.

    ``best`` is the smallest complete cover known (an upper bound); each MILP asks for a cover
    of the witnesses with at most ``len(best) - 1`` disks. Infeasible proves ``best`` minimal
    over the candidate set; an optimal MILP solution that the certificate proves complete is
    minimal over the candidate set too (the witnesses lie in Ω). A solution with gaps is
    repaired (disks at the certificate's witness, then pruned) for a new upper bound, and the
    gaps' points become witnesses.
    """

    def __init__(
        self,
        region: Region,
        radius: float,
        scale: float,
        spacing: float,
        patch: float,
        max_points: int = MAX_LATTICE_POINTS,
    ) -> None:
        self.region, self.radius, self.scale, self.patch = region, radius, scale, patch
        # the finest grid first: it is the largest allocation
        self.fine_w = _grid_inside(region, 0.5 * spacing * radius, max_points=max_points)
        initial = [_grid_inside(region, spacing * radius, max_points=max_points),
                   _boundary_samples(region, 0.5 * spacing * radius, max_points)]
        self.witnesses = _unique_rows(np.concatenate(initial), scale)
        self.best: tuple[FloatArray, IntArray, str] = (
            np.empty((0, 2)), np.empty((0, 2), dtype=np.int64), ""
        )
        self.use_arrangement = True
        self.optimal = False
        self.lower_bound = 1
        self.rounds = 0
        self.milp_info: dict[str, Any] = {}
        self.milp_time = 0.0
        self.candidates = np.empty((0, 2))
        self.cand_lk = np.empty((0, 2), dtype=np.int64)

    def run(
        self, candidates: FloatArray, cand_lk: IntArray, budget: float, max_rounds: int
    ) -> None:
        region, radius = self.region, self.radius
        self.candidates, self.cand_lk = candidates, cand_lk
        if self.use_arrangement:
            arr = _arrangement_witnesses(region, candidates, radius)
            self.witnesses = _unique_rows(np.concatenate([self.witnesses, arr]), self.scale)
        start = self.milp_time
        for _ in range(max_rounds):
            remaining = budget - (self.milp_time - start)
            if remaining <= 0 or len(self.best[0]) <= 1:
                return
            self.rounds += 1
            t1 = time.perf_counter()
            x, info = _solve_set_cover(
                self.witnesses, self.candidates, radius, remaining,
                max_count=len(self.best[0]) - 1,
            )
            self.milp_time += time.perf_counter() - t1
            self.milp_info = info
            if info["status"] == "uncoverable witness":
                # a witness no candidate reaches: make it a candidate (it is a point of Ω)
                d, _ = cKDTree(self.candidates).query(self.witnesses)
                extra = self.witnesses[d > radius]
                self.candidates = np.concatenate([self.candidates, extra])
                self.cand_lk = np.concatenate(
                    [self.cand_lk, np.full((len(extra), 2), NOT_ON_LATTICE)]
                )
                continue
            if info["status"] == 2:
                # no subset of C with fewer disks covers W (a subset of Ω): best is minimal
                self.optimal, self.lower_bound = True, len(self.best[0])
                return
            if x is None:  # time limit without an incumbent
                return
            chosen = np.nonzero(x)[0]
            pts, lks = self.candidates[chosen], self.cand_lk[chosen]
            cert = certify(region, pts, radius, area=False)
            if info["optimal"]:
                self.lower_bound = max(self.lower_bound, len(chosen))
            if cert.complete:
                self.best = (pts, lks, "milp")
                if info["optimal"]:
                    self.optimal = True  # minimum over W, and it covers Ω
                    return
                continue
            rc, rl, _ = repair(region, pts, lks, radius, 2 * len(chosen))
            if len(rc) < len(self.best[0]) and certify(region, rc, radius, area=False).complete:
                rc, rl, _ = prune(region, rc, rl, radius)
                if len(rc) < len(self.best[0]):
                    self.best = (rc, rl, "milp + repair")
            self._refine(pts, cert.uncovered_points)

    def _refine(self, chosen: FloatArray, uncovered: FloatArray) -> None:
        region, radius = self.region, self.radius
        new_w = [region.nearest_points(uncovered)]
        disks = shapely.buffer(shapely.points(chosen), radius, quad_segs=16)
        gaps = polygonal(shapely.difference(region.polygon, shapely.union_all(disks)))
        if gaps is not None:
            # a point inside every gap left by the chosen disks, and the points of a finer
            # grid near the gaps (many near-equivalent MILP solutions fail there at once)
            pieces = shapely.get_parts(gaps)
            new_w.append(shapely.get_coordinates(shapely.point_on_surface(pieces)))
            near = shapely.dwithin(gaps, shapely.points(self.fine_w), self.patch * radius)
            new_w.append(self.fine_w[near])
        self.witnesses = _unique_rows(np.concatenate([self.witnesses, *new_w]), self.scale)


def cover_min(
    region: Region,
    radius: float,
    *,
    rect: OrientedRect | None = None,
    outside: Outside = "project",
    offsets: int = 8,
    time_limit: float = 20.0,
    fine_limit: int = 30,
    fine_spacing: float = 0.5,
    fine_time: float = 8.0,
    witness_spacing: float = 1 / 3,
    patch: float = 0.25,
    max_rounds: int = 60,
    max_points: int = MAX_LATTICE_POINTS,
) -> DiskCover:
    """The ``min`` mode: fewest disks we can find, proved complete by the certificate.

    Parameters
    ----------
    region : Region
    radius : float
        R_c [m].
    rect : OrientedRect, optional
        Rectangle of the pattern search (default: the minimum-area rectangle).
    outside : {"project", "allow"}
        Candidate centres outside Ω are moved to the nearest point of Ω (default) or allowed.
    offsets : int
        Offsets per lattice axis in the orientation/offset search (:func:`lattice_search`).
    time_limit : float
        Wall-clock budget of all MILP solves together [s].
    fine_limit : int
        If the best lattice needs at most this many disks, a second phase adds a fine grid of
        candidates inside Ω and on ∂Ω.
    fine_spacing : float
        Spacing of that grid in units of R_c.
    fine_time : float
        MILP budget of the second phase [s] (within ``time_limit``).
    witness_spacing : float
        Spacing of the initial witness grid inside Ω, in units of R_c (boundary witnesses at
        half of it).
    patch : float
        After each round, the points of a grid of half the witness spacing within
        ``patch R_c`` of the uncovered gaps become witnesses too.
    max_rounds : int
        Maximum number of witness-refinement rounds.
    max_points : int
        Largest number of points of any lattice, witness grid or sample set the search
        allocates (:data:`~coverage_opt.cover.lattice.MAX_LATTICE_POINTS`); checked before
        allocating.

    Returns
    -------
    DiskCover
        ``mode="min"``; ``info`` reports the search (``lattice_best``, ``paper_lattice``), the
        candidate and witness counts, the MILP status (``optimal``: proven minimum over the
        candidate set), rounds and timings [s].

    Examples
    --------
    >>> sq = Region.from_vertices([[0, 0], [1, 0], [1, 1], [0, 1]])
    >>> c = cover_min(sq, 0.36)
    >>> c.count, c.complete, c.info["optimal"]  # optimal over its candidates only:
    (6, True, True)

    4 disks centred at (1/4, 1/4), (3/4, 1/4), ... cover the square at this radius
    (r(4) = 0.3536), but those centres are not candidates.
    """
    check_outside(outside)
    time_limit = positive(time_limit, "time_limit", unit="s")
    t0 = time.perf_counter()
    if rect is None:
        rect = min_area_rectangle(region)
    x0, y0, x1, y1 = region.bounds
    scale = max(x1 - x0, y1 - y0, radius)

    max_points = integer_at_least(max_points, "max_points", 1)
    # the largest allocation (the fine witness grid) is checked before any work
    x0r, y0r, x1r, y1r = region.bounds
    fine_dy = 0.5 * witness_spacing * radius * SQRT3 / 2
    fine_n = (2 * int(math.ceil((x1r - x0r) / (witness_spacing * radius))) + 3) * (
        2 * int(math.ceil((y1r - y0r) / (2 * fine_dy))) + 3
    )
    check_point_count(
        fine_n, max_points,
        f"the witness grid of the min mode (spacing {0.5 * witness_spacing * radius:g} m)",
    )
    certified = cover_certified(region, radius, rect=rect, outside=outside, max_points=max_points)
    search = lattice_search(region, radius, rect, offsets, max_points)
    best = search[0]
    t_search = time.perf_counter() - t0

    def place(points: FloatArray) -> FloatArray:
        return region.nearest_points(points) if outside == "project" else points

    # phase 1 candidates (with their index on the backbone lattice, (-1, -1) otherwise): the
    # backbone lattice, the certified cover, other good lattices near the boundary, boundary
    # points; phase 2 (small regions) adds a fine grid
    backbone = place(best["points"])
    moved = np.any(backbone != best["points"], axis=1)
    backbone_lk = np.where(moved[:, None], NOT_ON_LATTICE, best["lk"])
    cand = [backbone, certified.centers]
    for other in search[1:4]:
        pts = other["points"]
        near_edge = region.distance_to_boundary(pts) <= 1.5 * radius
        cand.append(place(pts[near_edge | ~region.contains(pts)]))
    cand.append(_boundary_samples(region, 0.5 * radius, max_points))
    all_c = np.concatenate(cand)
    all_lk = np.full((len(all_c), 2), NOT_ON_LATTICE, dtype=np.int64)
    all_lk[: len(backbone)] = backbone_lk
    keep = _unique_index(all_c, scale)
    state = _SetCover(region, radius, scale, witness_spacing, patch, max_points)
    state.best = (certified.centers, certified.lattice, "certified")
    state.run(all_c[keep], all_lk[keep], time_limit, max_rounds)
    phases = 1
    remaining = time_limit - state.milp_time
    if best["count"] <= fine_limit and remaining > 0:
        fine = np.concatenate([
            _grid_inside(region, fine_spacing * radius, rect, max_points),
            _boundary_samples(region, fine_spacing * radius, max_points),
            region.nearest_points(
                np.array([rect.center, region.polygon.centroid.coords[0]])
            ),
        ])
        all_c = np.concatenate([state.candidates, fine])
        all_lk = np.concatenate([state.cand_lk, np.full((len(fine), 2), NOT_ON_LATTICE)])
        keep = _unique_index(all_c, scale)
        state.optimal, state.lower_bound = False, 1  # the bounds refer to the new, larger C
        state.run(all_c[keep], all_lk[keep], min(remaining, fine_time), max_rounds)
        phases = 2
    best_centers, best_lattice, source = state.best
    optimal, lower_bound, rounds = state.optimal, state.lower_bound, state.rounds
    milp_info, milp_time = state.milp_info, state.milp_time
    candidates, witnesses = state.candidates, state.witnesses

    centers, lattice = best_centers, best_lattice
    pruned = 0
    if source.startswith("milp"):
        centers, lattice, pruned = prune(region, centers, lattice, radius)
        hex_lat, lattice = _rebase_cover(best["lattice"], lattice)
        width, height = rect.width, rect.height
        if abs(best["angle"] - rect.angle) > 1e-12:
            width, height = height, width
        n, m = paper_counts(width, height, radius)
    else:
        hex_lat, n, m = certified.hex_lattice, certified.n, certified.m
    final = certify(region, centers, radius)
    info: dict[str, Any] = {
        "outside": outside,
        "source": source,
        "optimal": optimal,
        "lower_bound": lower_bound,
        "pruned_after_milp": pruned,
        "milp_status": milp_info.get("message"),
        "mip_gap": milp_info.get("mip_gap"),
        "milp_rows": milp_info.get("rows"),
        "milp_cols": milp_info.get("cols"),
        "rounds": rounds,
        "phases": phases,
        "candidates": int(len(candidates)),
        "witnesses": int(len(witnesses)),
        "lattice_best": best["count"],
        "lattice_paper": next(r["count"] for r in search if r["offset"] is None),
        "lattice_angle": best["angle"],
        "lattice_offset": best["offset"],
        "certified_count": certified.count,
        "seconds_search": t_search,
        "seconds_milp": milp_time,
        "seconds": time.perf_counter() - t0,
    }
    return DiskCover(region, radius, centers, lattice, rect, "min", final, n, m, hex_lat, info)


def _rebase_cover(lat: HexLattice, lattice: IntArray) -> tuple[HexLattice, IntArray]:
    on = lattice[:, 0] != NOT_ON_LATTICE
    if not np.any(on):
        return lat, lattice
    new_lat, lk = _rebase(lat, lattice[on])
    out = lattice.copy()
    out[on] = lk
    return new_lat, out
