"""The neighbour graph of the disk centres: Def. 1 (corrected), edges in the region, bridges.

:func:`lattice_neighbours` builds the symmetric CSR adjacency with edge lengths (with its CSR
helpers: the lattice slots, merging the off-lattice pairs into sorted rows),
:func:`drop_edges_outside` removes the pairs whose segment leaves a non-convex region,
:func:`bridge_edges` joins the components of the graph, and :class:`Graph` is the array view
of an adjacency (directions, lengths, scalar views) that the walk
(:mod:`~coverage_opt.patrol.walk`) and its jump searches (:mod:`~coverage_opt.patrol.jumps`)
read.

* **Neighbours** (:func:`lattice_neighbours`): Def. 1 *as corrected in the errata*. A centre with
  lattice index (column ``l``, row ``k``) has the neighbours ``(l, k +- 1)`` and, in the adjacent
  columns ``l +- 1``, the rows ``(k, k - 1)`` when ``l`` is odd and ``(k, k + 1)`` when ``l`` is
  even (the printed Def. 1 is right for odd columns only, because even columns are shifted up by
  ``sqrt(3)/2 R_c``). All six lie at distance ``sqrt(3) R_c``. A centre that is not on the
  lattice (index ``(-1, -1)``: added or moved by the cover) has as neighbours every centre within
  ``(1 + eps) sqrt(3) R_c``. When the region is not convex, pairs whose segment leaves the region
  are removed (:func:`drop_edges_outside`): the robot drives the segment.
* **Bridges** (:func:`bridge_edges`): components of the neighbour graph that the walk cannot
  reach are joined by *bridges*: the shortest straight segments between centres of different
  components that lie in the region.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy import sparse
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from coverage_opt.errors import InvalidParameterError
from coverage_opt.patrol.common import check_centres
from coverage_opt.types import FloatArray, IntArray
from coverage_opt.validate import positive

__all__ = [
    "NEIGHBOUR_EPS",
    "lattice_neighbours",
    "drop_edges_outside",
    "bridge_edges",
    "Graph",
]

NEIGHBOUR_EPS = 0.05
"""Default ``eps`` of the distance rule: off-lattice neighbours lie within ``(1+eps) sqrt(3) R_c``.

Any value below ``sqrt(3) - 1 = 0.73`` keeps the rule equal to Def. 1 on a perfect lattice
(the next-nearest lattice points are ``3 R_c`` away).
"""

_LATTICE_TOL = 1e-6  # relative mismatch allowed between lattice spacing and centre distances


def lattice_neighbours(
    lattice: ArrayLike, centers: ArrayLike, radius: float, eps: float = NEIGHBOUR_EPS
) -> sparse.csr_array:
    """Neighbour graph of the disk centres: Def. 1 (corrected) on the lattice, distance off it.

    Parameters
    ----------
    lattice : array_like of int, shape (N, 2)
        Lattice index (column ``l``, row ``k``), 1-based as in eq. (3); ``(-1, -1)`` for a centre
        that is not on the lattice.
    centers : array_like, shape (N, 2)
        Centre coordinates [m].
    radius : float
        Disk radius ``R_c`` [m]; the lattice spacing is ``sqrt(3) R_c``.
    eps : float, optional
        Relative slack of the distance rule used for off-lattice centres.

    Returns
    -------
    scipy.sparse.csr_array, shape (N, N)
        Symmetric adjacency; ``A[i, j]`` is the distance between centres ``i`` and ``j`` [m].

    Raises
    ------
    InvalidParameterError
        On malformed input, a lattice index used twice, or lattice indices whose centres are not
        ``sqrt(3) R_c`` apart (lattice and coordinates disagree).

    Examples
    --------
    Column 1 (odd) rows 1-2 and column 2 (even) row 1, i.e. a triangle of the lattice:

    >>> s = 3 ** 0.5
    >>> c = [[0.5, 0.0], [0.5, s], [2.0, s / 2]]
    >>> A = lattice_neighbours([[1, 1], [1, 2], [2, 1]], c, 1.0)
    >>> A.toarray().round(3).tolist()
    [[0.0, 1.732, 1.732], [1.732, 0.0, 1.732], [1.732, 1.732, 0.0]]
    """
    pts = check_centres(centers)
    r = positive(radius, "radius", unit="m")
    lat = np.asarray(lattice)
    if lat.shape != pts.shape:
        raise InvalidParameterError(
            f"lattice must have shape {pts.shape} like centers, got {lat.shape}"
        )
    if not np.issubdtype(lat.dtype, np.integer):
        if not np.all(np.isfinite(lat)) or not np.all(lat == np.round(lat)):
            raise InvalidParameterError("lattice indices must be integers")
    lat = lat.astype(np.int64)
    eps = float(eps)
    if not (math.isfinite(eps) and 0.0 <= eps < math.sqrt(3.0) - 1.0):
        raise InvalidParameterError(f"eps must lie in [0, {math.sqrt(3) - 1:.3f}), got {eps!r}")
    on = np.all(lat >= 1, axis=1)
    off = np.all(lat == -1, axis=1)
    if not np.all(on | off):
        bad = np.flatnonzero(~(on | off))[0]
        raise InvalidParameterError(
            f"lattice index must be >= 1 (or (-1, -1) off the lattice), got {lat[bad].tolist()} "
            f"at centre {bad}"
        )
    n = pts.shape[0]
    spacing = math.sqrt(3.0) * r
    # Six lattice neighbours per row at known key offsets, looked up in a key -> index table.
    nbr = np.full((n, 6), -1, dtype=np.int64)
    idx_on = np.flatnonzero(on)
    if idx_on.size:
        nbr[idx_on] = _lattice_slots(lat[idx_on], idx_on)
    # Each row sorted ascending (missing slots, -1, come first), then the rows compacted: the
    # column indices of a row come out in the canonical CSR order (sorted), with no global sort.
    nbr.sort(axis=1)
    present = nbr >= 0
    indices = nbr[present]
    deg = np.count_nonzero(present, axis=1)
    idx_off = np.flatnonzero(off)
    if idx_off.size:
        tree = cKDTree(pts)
        reach = (1.0 + eps) * spacing
        near = tree.query_ball_point(pts[idx_off], reach)
        counts = np.fromiter((len(js) for js in near), dtype=np.int64, count=idx_off.size)
        ii = np.repeat(idx_off, counts)
        jj = np.fromiter((j for js in near for j in js), dtype=np.int64, count=int(counts.sum()))
        ii, jj = ii[ii != jj], jj[ii != jj]
        pair = np.unique(np.minimum(ii, jj) * n + np.maximum(ii, jj))
        indices, deg = _merge_rows(indices, deg, pair // n, pair % n, n)
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(deg, out=indptr[1:])
    rows = np.repeat(np.arange(n, dtype=np.int64), deg)
    # Same value as |c_hi - c_lo| either way round: negation is exact and hypot symmetric.
    # Gathers from contiguous x, y (gathering rows of ``pts`` costs about twice as much).
    x, y = np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1])
    dist = np.hypot(x[indices] - x[rows], y[indices] - y[rows])
    bad = np.abs(dist - spacing) > _LATTICE_TOL * spacing
    if idx_off.size:
        bad &= on[rows] & on[indices]
    if np.any(bad):
        b = np.flatnonzero(bad)[0]
        lo, hi = min(rows[b], indices[b]), max(rows[b], indices[b])
        raise InvalidParameterError(
            f"lattice neighbours {lat[lo].tolist()} and {lat[hi].tolist()} are "
            f"{dist[b]:.6g} m apart, expected sqrt(3) R_c = {spacing:.6g} m: lattice indices "
            "and centres disagree"
        )
    return _csr(indptr, indices, dist, n)


def _lattice_slots(lk: IntArray, ids: IntArray) -> IntArray:
    """Index of the six lattice neighbours of each on-lattice centre, ``-1`` where absent.

    Offsets of Def. 1 (corrected): ``(l, k +- 1)``, ``(l +- 1, k)`` and ``(l +- 1, k + s)``
    with ``s = -1`` in odd columns, ``+1`` in even ones. The key -> index table is dense over
    the bounding key box (padded by one) when that box is at most a few times the centre
    count, otherwise a sorted-key search.
    """
    l_, k_ = lk[:, 0], lk[:, 1]
    l0, k0 = int(l_.min()) - 1, int(k_.min()) - 1
    width = int(k_.max()) - k0 + 2
    height = int(l_.max()) - l0 + 2
    key = (l_ - l0) * width + (k_ - k0)
    diag = np.where((l_ % 2) == 1, -1, 1)
    offsets: tuple[tuple[int | IntArray, int | IntArray], ...] = (
        (0, -1), (0, 1), (-1, 0), (1, 0), (-1, diag), (1, diag)
    )
    out = np.empty((lk.shape[0], 6), dtype=np.int64)
    box = width * height
    if box <= 8 * lk.shape[0] + 1024:
        seen = np.bincount(key, minlength=box)
        if np.any(seen > 1):
            dup = int(np.flatnonzero(seen > 1)[0])
            raise InvalidParameterError(
                f"lattice index (l={dup // width + l0}, k={dup % width + k0}) is used by two "
                "centres"
            )
        table = np.full(box, -1, dtype=np.int64)
        table[key] = ids
        for s, (dl, dk) in enumerate(offsets):
            out[:, s] = table[key + dl * width + dk]
        return out
    order = np.argsort(key, kind="stable")
    sorted_keys = key[order]
    same = sorted_keys[1:] == sorted_keys[:-1]
    if np.any(same):
        dup = int(sorted_keys[1:][same][0])
        raise InvalidParameterError(
            f"lattice index (l={dup // width + l0}, k={dup % width + k0}) is used by two centres"
        )
    for s, (dl, dk) in enumerate(offsets):
        probe = key + dl * width + dk
        pos = np.minimum(np.searchsorted(sorted_keys, probe), sorted_keys.size - 1)
        out[:, s] = np.where(sorted_keys[pos] == probe, ids[order[pos]], -1)
    return out


def _merge_rows(
    indices: IntArray, deg: IntArray, lo: IntArray, hi: IntArray, n: int
) -> tuple[IntArray, IntArray]:
    """Add the undirected pairs ``lo < hi`` to row-sorted CSR columns, keeping rows sorted.

    The pairs must not already be present. Only the rows that receive a pair are re-sorted.
    """
    src = np.concatenate([lo, hi])
    dst = np.concatenate([hi, lo])
    extra = np.argsort(src * n + dst, kind="stable")
    src, dst = src[extra], dst[extra]
    add = np.bincount(src, minlength=n)
    new_deg = deg + add
    start = np.zeros(n, dtype=np.int64)
    np.cumsum(new_deg[:-1], out=start[1:])
    out = np.empty(int(new_deg.sum()), dtype=np.int64)
    rows_old = np.repeat(np.arange(n, dtype=np.int64), deg)
    old_start = np.zeros(n, dtype=np.int64)
    np.cumsum(deg[:-1], out=old_start[1:])
    out[start[rows_old] + np.arange(indices.size) - old_start[rows_old]] = indices
    add_start = np.zeros(n, dtype=np.int64)
    np.cumsum(add[:-1], out=add_start[1:])
    out[start[src] + deg[src] + np.arange(src.size) - add_start[src]] = dst
    # Rows with old and new entries: sort their blocks (row blocks stay in place, rows ascend).
    mixed = np.flatnonzero((add > 0) & (deg > 0))
    if mixed.size:
        cnt = new_deg[mixed]
        pos = np.repeat(start[mixed] - (np.cumsum(cnt) - cnt), cnt) + np.arange(int(cnt.sum()))
        rws = np.repeat(mixed, cnt)
        out[pos] = out[pos][np.argsort(rws * n + out[pos], kind="stable")]
    return out, new_deg


def _csr(indptr: IntArray, indices: IntArray, data: FloatArray, n: int) -> sparse.csr_array:
    """CSR adjacency from row-sorted int64 arrays (the index dtype COO -> CSR gives here)."""
    a = sparse.csr_array((data, indices, indptr), shape=(n, n), copy=False)
    a.has_sorted_indices = True
    return a


def _symmetric(lo: IntArray, hi: IntArray, dist: FloatArray, n: int) -> sparse.csr_array:
    """Symmetric CSR adjacency from unique pairs ``lo < hi`` with lengths ``dist``."""
    a = sparse.coo_array(
        (np.concatenate([dist, dist]), (np.concatenate([lo, hi]), np.concatenate([hi, lo]))),
        shape=(n, n),
    ).tocsr()
    a.sort_indices()
    return a


def _pairs(adjacency: sparse.csr_array) -> tuple[IntArray, IntArray, FloatArray]:
    """Unique undirected edges ``(lo, hi, length)`` of a symmetric adjacency."""
    coo = sparse.triu(adjacency, k=1).tocoo()
    return coo.row.astype(np.int64), coo.col.astype(np.int64), coo.data.astype(float)


def drop_edges_outside(
    adjacency: sparse.csr_array,
    centers: ArrayLike,
    polygon: Any,
    boundary_distance: ArrayLike,
) -> sparse.csr_array:
    """Remove the neighbour pairs whose straight segment leaves the region.

    Only pairs with ``d_i + d_j <= |c_i c_j|`` (``d`` = distance to the boundary) can cross the
    boundary: a crossing point ``b`` would give ``|c_i b| >= d_i`` and ``|b c_j| >= d_j``. Those
    few are tested exactly with ``shapely.covers`` (a segment touching the boundary is kept).

    Parameters
    ----------
    adjacency : scipy.sparse.csr_array, shape (N, N)
        Symmetric adjacency with edge lengths [m].
    centers : array_like, shape (N, 2)
        Centre coordinates [m], inside the region or on its boundary.
    polygon : shapely.Polygon
        The region (holes allowed).
    boundary_distance : array_like, shape (N,)
        Distance of each centre to the boundary of the region [m].

    Returns
    -------
    scipy.sparse.csr_array
        The adjacency without the edges that leave the region.
    """
    import shapely

    pts = check_centres(centers)
    d = np.asarray(boundary_distance, dtype=float)
    lo, hi, length = _pairs(adjacency)
    suspect = d[lo] + d[hi] <= length * (1.0 + 1e-12)
    keep = np.ones(lo.size, dtype=bool)
    if np.any(suspect):
        segs = np.stack([pts[lo[suspect]], pts[hi[suspect]]], axis=1)
        lines = shapely.linestrings(segs)
        shapely.prepare(polygon)
        keep[suspect] = shapely.covers(polygon, lines)
    return _symmetric(lo[keep], hi[keep], length[keep], pts.shape[0])


def bridge_edges(
    adjacency: sparse.csr_array,
    centers: ArrayLike,
    polygon: Any,
    convex: bool,
    *,
    max_k: int = 1024,
) -> sparse.csr_array:
    """Bridges joining the components of the neighbour graph by straight segments in the region.

    Kruskal over candidate pairs: for every centre outside the largest component, its ``k``
    nearest centres in other components (``k = 16``, quadrupled while components remain, up to
    ``max_k``), shortest first; a pair is accepted if it joins two components and its segment
    lies in the region (always true when the region is convex). Components that no candidate can
    join stay separate: the patrol reports them as unvisited.

    Parameters
    ----------
    adjacency : scipy.sparse.csr_array, shape (N, N)
        Neighbour graph.
    centers : array_like, shape (N, 2)
        Centre coordinates [m].
    polygon : shapely.Polygon
        The region.
    convex : bool
        Whether the region is convex (skips the segment test).
    max_k : int, optional
        Largest number of nearest centres examined per centre.

    Returns
    -------
    scipy.sparse.csr_array, shape (N, N)
        Symmetric adjacency of the bridges alone (empty when the graph is connected).
    """
    import shapely

    pts = check_centres(centers)
    n = pts.shape[0]
    ncomp, labels = connected_components(adjacency, directed=False)
    empty = np.zeros(0, dtype=np.int64)
    if ncomp <= 1:
        return _symmetric(empty, empty, np.zeros(0), n)
    parent = list(range(ncomp))

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    tree = cKDTree(pts)
    sizes = np.bincount(labels, minlength=ncomp)
    accepted: list[tuple[int, int, float]] = []
    tried: set[tuple[int, int]] = set()
    joined = 1
    k = 16
    if not convex:
        shapely.prepare(polygon)
    while joined < ncomp:
        roots = np.array([find(c) for c in range(ncomp)])
        big = roots[np.argmax(sizes)]
        query = np.flatnonzero(roots[labels] != big)
        kk = min(n, k)
        dist, nb = tree.query(pts[query], k=kk)
        dist = np.asarray(dist).reshape(query.size, kk)
        nb = np.asarray(nb).reshape(query.size, kk)
        ii = np.repeat(query, kk)
        jj = nb.ravel()
        dd = dist.ravel()
        cross = roots[labels[ii]] != roots[labels[jj]]
        ii, jj, dd = ii[cross], jj[cross], dd[cross]
        lo, hi = np.minimum(ii, jj), np.maximum(ii, jj)
        sel = np.lexsort((hi, lo, dd))
        for a, b, length in zip(lo[sel].tolist(), hi[sel].tolist(), dd[sel].tolist(), strict=True):
            ra, rb = find(labels[a]), find(labels[b])
            if ra == rb or (a, b) in tried:
                continue
            tried.add((a, b))
            if not convex and not shapely.covers(polygon, shapely.linestrings([pts[a], pts[b]])):
                continue
            parent[ra] = rb
            joined += 1
            accepted.append((a, b, length))
        if kk >= min(n, max_k):
            break
        k *= 4
    if not accepted:
        return _symmetric(empty, empty, np.zeros(0), n)
    arr = np.array(accepted)
    return _symmetric(arr[:, 0].astype(np.int64), arr[:, 1].astype(np.int64), arr[:, 2], n)


class Graph:
    """CSR arrays of a graph with the direction [rad] and length [m] of every directed edge."""

    def __init__(self, adjacency: sparse.csr_array, pts: FloatArray) -> None:
        g = sparse.csr_array(adjacency)
        g.sort_indices()
        n = pts.shape[0]
        self.n = n
        # No copies when the arrays already have these dtypes (lattice_neighbours gives int64):
        # the graph only reads them.
        self.indptr = g.indptr.astype(np.int64, copy=False)
        self.indices = g.indices.astype(np.int64, copy=False)
        self.length = g.data.astype(float, copy=False)
        rows = np.repeat(np.arange(n), np.diff(self.indptr))
        x, y = np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1])
        self.angle = np.arctan2(y[self.indices] - y[rows], x[self.indices] - x[rows])
        self.min_length = float(self.length.min()) if self.length.size else 1.0
        # Scalar views for the Python loops: indexing a memoryview gives the same Python int or
        # float as the list from ``tolist`` would, without converting 10^6..10^7 entries into
        # Python objects first (and with 8 bytes per entry instead of 32-36, which matters for
        # the cache once the graph no longer fits in it).
        self.ptr_l = memoryview(self.indptr)
        self.idx_l = memoryview(self.indices)
        self.ang_l = memoryview(self.angle)
        self.len_l = memoryview(self.length)
        # Scratch arrays of :func:`coverage_opt.patrol.jumps._node_search`, allocated once per
        # graph and reset entry by entry after each search (a search touches a ball around the
        # dead end, not all N).
        self.scratch_seen = np.zeros(n, dtype=bool)
        self.scratch_parent = np.full(n, -1, dtype=np.int64)
        self.scratch_loc = np.full(n, -1, dtype=np.int64)

    def gather(self, nodes: IntArray) -> tuple[IntArray, IntArray]:
        """Source node and edge id of every out-edge of ``nodes``."""
        starts = self.indptr[nodes]
        counts = self.indptr[nodes + 1] - starts
        total = int(counts.sum())
        offsets = np.repeat(starts - (np.cumsum(counts) - counts), counts)
        return np.repeat(nodes, counts), offsets + np.arange(total)
