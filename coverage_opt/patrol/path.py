"""Stage 2: the patrol path through the disk centres (seed Sec. III-B, made complete).

The cover stage gives the centres ``A`` of the coverage disks; this stage orders them into a
path ``P`` (eq. (11)) and gives every waypoint a heading for the trajectory stage.

* **Neighbours** (:func:`lattice_neighbours`): Def. 1 *as corrected in the errata*. A centre with
  lattice index (column ``l``, row ``k``) has the neighbours ``(l, k +- 1)`` and, in the adjacent
  columns ``l +- 1``, the rows ``(k, k - 1)`` when ``l`` is odd and ``(k, k + 1)`` when ``l`` is
  even (the printed Def. 1 is right for odd columns only, because even columns are shifted up by
  ``sqrt(3)/2 R_c``). All six lie at distance ``sqrt(3) R_c``. A centre that is not on the
  lattice (index ``(-1, -1)``: added or moved by the cover) has as neighbours every centre within
  ``(1 + eps) sqrt(3) R_c``. When the region is not convex, pairs whose segment leaves the region
  are removed (:func:`drop_edges_outside`): the robot drives the segment.
* **The paper's greedy spiral** (``mode="paper"``): from the start centre, repeatedly move to the
  unvisited neighbour with the smallest distance to the boundary of the region (Def. 2, eq. (10),
  computed exactly against the polygon boundary, holes included); stop when there is none.
  Ties (distances equal to ``1e-9`` of the scale) go first to the candidate with the fewest
  unvisited neighbours (Warnsdorff's rule: a corner centre is taken now rather than stranded),
  then to the candidate whose direction is closest to the boundary tangent that keeps the
  nearest boundary on the side where it lies now (left or right of the current heading; the
  side used last if that is undefined, initially the right), then to the lowest index.
  The tangent rule keeps one sense of circulation around the region, so the path is a spiral
  and not a zigzag. Without a start pose the walk starts at a centre of least degree in the
  neighbour graph (a corner of the pattern), nearest the boundary, lowest index: a spiral that
  starts in a corner does not run into it later, and a leaf is best visited first.
* **The complete patrol** (``mode="complete"``, the default): at a dead end with centres still
  unvisited, drive to the nearest unvisited centre along the neighbour graph, through visited
  centres only (a jump), and continue the spiral from there. Components of the neighbour graph
  that the walk cannot reach are joined by *bridges*: the shortest straight segments between
  centres of different components that lie in the region (:func:`bridge_edges`). Optionally
  the path closes with a return to the start.
* **Headings** (:func:`waypoint_headings`): every waypoint's heading is the **bisector** of the
  incoming and outgoing heading directions (the first waypoint of an open path takes the
  outgoing direction, the last the incoming one). A leg can then be joined by the chained-form
  polynomial in a frame along the leg whenever the turn at each end is below pi: the heading
  differs from the leg direction by half the turn, below pi/2. The walk never turns back on
  itself (no step makes a turn of pi), so this holds for every leg, jump legs included, with one
  exception a forward-driving car cannot avoid: leaving a centre that has a single neighbour (a
  leaf) means going back the way it came. Such a leg is driven in **reverse** (``gears == -1``,
  a cusp at the leaf): the robot keeps facing the leaf and backs out, which is again a chained
  form leg in the frame along the reversed leg direction. Jump paths use a reverse leg only when
  no forward path exists, so reverse legs appear only where a leaf forces them; when the leaf
  ends a straight corridor (e.g. centres chained by collinear bridges on a thin region) the
  robot backs out along the corridor and may reach the next unvisited centre in reverse, still
  facing the leaf, and drives on forward from there. With
  ``wheelbase=l`` the headings are further adjusted (:func:`refine_headings`) so that the legs
  are also joinable in the frames of the rear-axle points, the frames the trajectory stage uses.

Everything in this module is deterministic: the same cover and start give the same path.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy import sparse
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from coverage_opt.errors import InvalidParameterError
from coverage_opt.types import FloatArray, IntArray, Pose
from coverage_opt.validate import nonnegative, positive

if TYPE_CHECKING:  # pragma: no cover
    from coverage_opt.cover.paper import DiskCover

__all__ = [
    "NEIGHBOUR_EPS",
    "MAX_PATROL_CENTERS",
    "MAX_TURN",
    "PatrolMode",
    "Walk",
    "PatrolPath",
    "lattice_neighbours",
    "drop_edges_outside",
    "bridge_edges",
    "start_centre",
    "spiral_walk",
    "waypoint_headings",
    "leg_margins",
    "refine_headings",
    "plan_patrol",
    "check_patrol",
    "LEG_STEP",
    "LEG_JUMP",
    "LEG_RETURN",
]

PatrolMode = Literal["paper", "complete"]

NEIGHBOUR_EPS = 0.05
"""Default ``eps`` of the distance rule: off-lattice neighbours lie within ``(1+eps) sqrt(3) R_c``.

Any value below ``sqrt(3) - 1 = 0.73`` keeps the rule equal to Def. 1 on a perfect lattice
(the next-nearest lattice points are ``3 R_c`` away).
"""

MAX_PATROL_CENTERS = 4_000_000
"""Default largest number of disk centres :func:`plan_patrol` accepts (``max_centers``).

Checked before any graph is built: a larger cover raises
:class:`~coverage_opt.errors.InvalidParameterError` naming both numbers (CLI: exit 2) instead of
running out of memory or for minutes. The patrol is linear in time and memory; measured for
the scaling benchmark (docs/benchmarks.md) at 10^6 centres: about 5-7 s and 0.5 GiB of Python
heap (1 GiB of resident memory with the neighbour graph and the cover), so the default means
about half a minute and 4 GiB. Pass a larger ``max_centers`` if the machine has the memory.
"""

MAX_TURN = math.pi - 1e-6
"""Largest admissible turn [rad] between consecutive heading directions (a turn of pi is a
reversal, which no heading can serve: both legs would need ``|theta - leg| < pi/2``)."""

LEG_STEP = 0
"""Leg kind: a step of the greedy spiral (to an unvisited neighbour)."""
LEG_JUMP = 1
"""Leg kind: part of a jump path from a dead end to the nearest unvisited centre."""
LEG_RETURN = 2
"""Leg kind: part of the closing return to the start (``closed=True``)."""

_LATTICE_TOL = 1e-6  # relative mismatch allowed between lattice spacing and centre distances


def _wrap(angle: float) -> float:
    """Wrap an angle [rad] into [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


# --------------------------------------------------------------------------------------------
# neighbours
# --------------------------------------------------------------------------------------------


def _check_centres(centers: ArrayLike) -> FloatArray:
    pts = np.asarray(centers, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InvalidParameterError(f"centers must have shape (N, 2), got {pts.shape}")
    if pts.shape[0] == 0:
        raise InvalidParameterError("centers is empty: a patrol needs at least one disk centre")
    if not np.all(np.isfinite(pts)):
        raise InvalidParameterError("centers contain non-finite coordinates")
    return pts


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
    pts = _check_centres(centers)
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
    offsets = ((0, -1), (0, 1), (-1, 0), (1, 0), (-1, diag), (1, diag))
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

    pts = _check_centres(centers)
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

    pts = _check_centres(centers)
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


# --------------------------------------------------------------------------------------------
# the walk
# --------------------------------------------------------------------------------------------


def _boundary_heading(polygon: Any, point: FloatArray) -> tuple[float, float]:
    """Heading [rad] along the nearest boundary with the boundary on the right, and the
    direction [rad] from ``point`` to its nearest boundary point (``nan`` if on the boundary)."""
    import shapely

    p = shapely.Point(point)
    line = shapely.shortest_line(p, polygon.boundary)
    (x0, y0), (x1, y1) = np.asarray(line.coords)
    if math.hypot(x1 - x0, y1 - y0) > 0.0:
        to_b = math.atan2(y1 - y0, x1 - x0)
        return _wrap(to_b + math.pi / 2.0), to_b
    # On the boundary: follow the local tangent, oriented so the interior is on the left.
    boundary = polygon.boundary
    s = boundary.project(p)
    h = 1e-6 * max(1.0, math.sqrt(polygon.area))
    a = np.asarray(boundary.interpolate(max(s - h, 0.0)).coords[0])
    b = np.asarray(boundary.interpolate(s + h).coords[0])
    t = math.atan2(b[1] - a[1], b[0] - a[0])
    left = np.asarray(point) + 1e-3 * h * np.array([-math.sin(t), math.cos(t)])
    if not polygon.covers(shapely.Point(left)):
        t = _wrap(t + math.pi)
    return t, math.nan


def start_centre(
    centers: ArrayLike,
    boundary_distance: ArrayLike,
    polygon: Any,
    start: Pose | None = None,
    degree: ArrayLike | None = None,
) -> tuple[int, float, int]:
    """Start centre, reference heading and preferred turning sense of the spiral.

    With a start pose: the centre nearest to it (lowest index on ties), its heading, and the
    side (left or right of that heading) on which the nearest boundary lies. Without: a centre of
    least ``degree`` (when given), nearest the boundary, lowest index; heading along the nearest
    boundary with the boundary on the right (counter-clockwise around the exterior).

    Parameters
    ----------
    centers : array_like, shape (N, 2)
        Centres [m].
    boundary_distance : array_like, shape (N,)
        Their distances to the boundary [m].
    polygon : shapely.Polygon
        The region.
    start : Pose or None
        The robot's start pose.
    degree : array_like of int, shape (N,), optional
        Number of neighbours of each centre.

    Returns
    -------
    index : int
        Start centre.
    heading : float
        Reference heading [rad] for the tie-break of the first step.
    sense : int
        ``-1``: the boundary is taken to be on the right; ``+1``: on the left.
    """
    pts = _check_centres(centers)
    d = np.asarray(boundary_distance, dtype=float)
    if start is None:
        if degree is None:
            i = int(np.argmin(d))
        else:
            i = int(np.lexsort((np.arange(d.size), d, np.asarray(degree)))[0])
        heading, _ = _boundary_heading(polygon, pts[i])
        return i, heading, -1
    i = int(np.argmin(np.hypot(pts[:, 0] - start.x, pts[:, 1] - start.y)))
    heading = _wrap(float(start.theta))
    _, to_b = _boundary_heading(polygon, pts[i])
    sense = -1
    if math.isfinite(to_b) and math.sin(to_b - heading) > 0.0:
        sense = 1  # the boundary lies on the left of the start heading
    return i, heading, sense


@dataclass(frozen=True, slots=True, eq=False)  # arrays: compared by identity
class Walk:
    """The driven sequence of a patrol, before poses are attached.

    Attributes
    ----------
    route : numpy.ndarray of int, shape (M,)
        Every waypoint's centre index, in driving order, re-visits included.
    gears : numpy.ndarray of int8, shape (M - 1,)
        ``+1`` forward, ``-1`` reverse, per leg.
    kinds : numpy.ndarray of int8, shape (M - 1,)
        :data:`LEG_STEP`, :data:`LEG_JUMP` or :data:`LEG_RETURN` per leg.
    order : numpy.ndarray of int, shape (K,)
        Centres in the order of their first visit (``K <= N``).
    jumps : int
        Number of jump paths (dead ends left with a jump).
    """

    route: IntArray
    gears: np.ndarray
    kinds: np.ndarray
    order: IntArray
    jumps: int


Legs = list[tuple[int, int]]
"""A path as ``[(node, gear), ...]`` after its first node."""


class _Graph:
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
        # Scratch arrays of :func:`_node_search`, allocated once per graph and reset entry by
        # entry after each search (a search touches a ball around the dead end, not all N).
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


def _turns_ok(phi: float | None, headings: list[float]) -> bool:
    """Whether no turn between consecutive heading directions exceeds :data:`MAX_TURN`."""
    prev = phi
    for h in headings:
        if prev is not None and abs(_wrap(h - prev)) > MAX_TURN:
            return False
        prev = h
    return True


def _leg_headings(pts: FloatArray, u: int, legs: Legs) -> list[float]:
    out = []
    prev = u
    for w, g in legs:
        d = pts[w] - pts[prev]
        a = math.atan2(d[1], d[0])
        out.append(a if g == 1 else _wrap(a + math.pi))
        prev = w
    return out


def _node_search(
    graph: _Graph,
    pts: FloatArray,
    u: int,
    phi: float | None,
    through: np.ndarray,
    target: np.ndarray,
    bd: FloatArray,
    banned: IntArray | None = None,
) -> tuple[Legs, float] | None:
    """Shortest forward path from ``u`` to the nearest ``target`` node, through ``through`` nodes.

    A node-level search (a shortest path is simple, so on the lattice it never turns back on
    itself); only the first leg is restricted, to turns of at most :data:`MAX_TURN` from ``phi``,
    and the directed edges ``banned`` (encoded ``src * N + dst``) are not used.
    A breadth-first sweep (vectorised) finds a first target and bounds the search ball; scipy's
    Dijkstra then finds the shortest path inside it. Ties: smaller boundary distance, then index.
    Returns ``(legs, length)`` or ``None``.
    """
    seen, parent, loc = graph.scratch_seen, graph.scratch_parent, graph.scratch_loc
    reached = [np.array([u])]
    try:
        return _node_search_in(
            graph, pts, u, phi, through, target, bd, banned, seen, parent, loc, reached
        )
    finally:  # leave the scratch arrays as found: False / -1 everywhere
        ball = np.concatenate(reached)
        seen[ball] = False
        parent[ball] = -1
        loc[ball] = -1


def _node_search_in(
    graph: _Graph,
    pts: FloatArray,
    u: int,
    phi: float | None,
    through: np.ndarray,
    target: np.ndarray,
    bd: FloatArray,
    banned: IntArray | None,
    seen: np.ndarray,
    parent: IntArray,
    loc: IntArray,
    reached: list[IntArray],
) -> tuple[Legs, float] | None:
    """The body of :func:`_node_search` on its scratch arrays (``reached`` lists the touched
    nodes, for the caller to reset)."""
    from scipy.sparse.csgraph import dijkstra

    n = graph.n
    seen[u] = True
    src, eid = graph.gather(np.array([u]))
    if phi is not None:
        ok = np.abs(_wrap_arr(graph.angle[eid] - phi)) <= MAX_TURN
        src, eid = src[ok], eid[ok]
    first_edges = eid
    horizon = -1
    level = 0
    while src.size:
        level += 1
        dst = graph.indices[eid]
        if banned is not None:
            keep = ~np.isin(src * n + dst, banned)
            src, dst = src[keep], dst[keep]
        new = ~seen[dst]
        src, dst = src[new], dst[new]
        dst, first = np.unique(dst, return_index=True)
        parent[dst] = src[first]
        seen[dst] = True
        reached.append(dst)
        if horizon < 0:
            hits = dst[target[dst]]
            if hits.size:
                node, bound = int(hits[0]), 0.0
                while node != u:
                    p = int(parent[node])
                    bound += math.hypot(*(pts[node] - pts[p]))
                    node = p
                horizon = int(math.floor(bound / graph.min_length * (1 + 1e-9) + 1e-9))
        if horizon >= 0 and level >= horizon:
            break
        frontier = dst[through[dst] & ~target[dst]]
        src, eid = graph.gather(frontier)
    if horizon < 0:
        return None
    ball = np.concatenate(reached)
    loc[ball] = np.arange(ball.size)
    inner = ball[(through[ball] & ~target[ball]) & (ball != u)]
    src, eid = graph.gather(inner)
    src = np.concatenate([np.full(first_edges.size, u, dtype=np.int64), src])
    eid = np.concatenate([first_edges, eid])
    dst = graph.indices[eid]
    keep = loc[dst] >= 0
    if banned is not None:
        keep &= ~np.isin(src * n + dst, banned)
    src, dst, w = src[keep], dst[keep], graph.length[eid[keep]]
    sub = sparse.csr_matrix((w, (loc[src], loc[dst])), shape=(ball.size, ball.size))
    dist, pred = dijkstra(sub, directed=True, indices=int(loc[u]), return_predecessors=True)
    cand = np.flatnonzero(target[ball] & np.isfinite(dist))
    if cand.size == 0:  # pragma: no cover - the sweep found one
        return None
    dmin = dist[cand].min()
    cand = cand[dist[cand] <= dmin * (1 + 1e-9) + 1e-12]
    best = cand[np.lexsort((ball[cand], bd[ball[cand]]))[0]]
    legs: Legs = []
    node = int(best)
    while node != loc[u]:
        legs.append((int(ball[node]), 1))
        node = int(pred[node])
    legs.reverse()
    return legs, float(dist[best])


def _state_search(
    graph: _Graph,
    u: int,
    phi: float | None,
    through: np.ndarray,
    is_target: Callable[[int, float, int], bool],
    bd: FloatArray,
) -> Legs | None:
    """Exact fallback: Dijkstra over (directed leg, gear) states, never turning by pi.

    Cost: first the number of reverse legs, then the length. Slow (pure Python), used only when
    the node-level search cannot serve (leaves inside corridors, collinear off-lattice centres).
    """
    counter = 0
    start_key = (-1, u, 0)
    heap: list[tuple[int, float, float, int, int, float, tuple[int, int, int]]] = [
        (0, 0.0, 0.0, counter, u, math.nan if phi is None else phi, start_key)
    ]
    best: dict[tuple[int, int, int], tuple[int, float]] = {start_key: (0, 0.0)}
    parent: dict[tuple[int, int, int], tuple[int, int, int]] = {}
    settled: set[tuple[int, int, int]] = set()
    ptr, idx, ang, lng = graph.ptr_l, graph.idx_l, graph.ang_l, graph.len_l
    while heap:
        rev, length, _, _, x, ph, key = heapq.heappop(heap)
        if key in settled:
            continue
        settled.add(key)
        if key[0] != -1:
            if is_target(x, ph, key[2]):
                legs: Legs = []
                k = key
                while k[0] != -1:
                    legs.append((k[1], k[2]))
                    k = parent[k]
                legs.reverse()
                return legs
            if not through[x]:
                continue
        for e in range(ptr[x], ptr[x + 1]):
            w = idx[e]
            for gear in (1, -1):
                h = ang[e] if gear == 1 else _wrap(ang[e] + math.pi)
                if ph == ph and abs(_wrap(h - ph)) > MAX_TURN:  # ph == ph: not nan
                    continue
                k2 = (x, w, gear)
                if k2 in settled:
                    continue
                cost = (rev + (gear == -1), length + lng[e])
                old = best.get(k2)
                if old is not None and old <= cost:
                    continue
                best[k2] = cost
                parent[k2] = key
                counter += 1
                heapq.heappush(heap, (cost[0], cost[1], float(bd[w]), counter, w, h, k2))
    return None


def _jump(
    graph: _Graph,
    pts: FloatArray,
    u: int,
    phi: float | None,
    visited: np.ndarray,
    bd: FloatArray,
) -> Legs | None:
    """Path from the dead end ``u`` to the nearest unvisited centre through visited ones.

    Arrives driving forward when any such path exists (fewest reverse legs, then shortest);
    otherwise, as a last resort, the arrival may be a reverse leg (backing out of a straight
    corridor that ends in a leaf, where turning round would need a turn of pi).
    """
    through = visited
    target = ~visited
    found = _node_search(graph, pts, u, phi, through, target, bd)
    legs = found[0] if found is not None else None
    if legs is None and phi is not None:
        # Probably a leaf: back out of it in reverse, then search forward again.
        best: tuple[float, Legs] | None = None
        for e in range(graph.ptr_l[u], graph.ptr_l[u + 1]):
            p = graph.idx_l[e]
            h = _wrap(graph.ang_l[e] + math.pi)
            if not visited[p] or abs(_wrap(h - phi)) > MAX_TURN:
                continue
            rest = _node_search(graph, pts, p, h, through, target, bd)
            if rest is not None and (best is None or graph.len_l[e] + rest[1] < best[0]):
                best = (graph.len_l[e] + rest[1], [(p, -1), *rest[0]])
        legs = best[1] if best is not None else None
    if legs is not None and _turns_ok(phi, _leg_headings(pts, u, legs)):
        return legs
    legs = _state_search(
        graph, u, phi, through, lambda x, _h, g: bool(target[x]) and g == 1, bd
    )
    if legs is None and phi is not None:
        # Last resort: a straight corridor behind a leaf (e.g. collinear bridges on a thin
        # region) cannot be left forward; back out along it and reach the target in reverse.
        legs = _state_search(graph, u, phi, through, lambda x, _h, _g: bool(target[x]), bd)
    return legs


def _arrivals_against(graph: _Graph, node: int, heading: float) -> IntArray:
    """Directed edges into ``node`` whose direction turns by more than MAX_TURN into ``heading``."""
    lo, hi = graph.ptr_l[node], graph.ptr_l[node + 1]
    src = graph.indices[lo:hi]
    into = _wrap_arr(graph.angle[lo:hi] + np.pi)  # direction of src -> node
    bad = np.abs(_wrap_arr(heading - into)) > MAX_TURN
    return src[bad] * graph.n + node


def _return(
    graph: _Graph,
    pts: FloatArray,
    u: int,
    phi: float,
    start: int,
    phi_first: float,
    bd: FloatArray,
    visited: np.ndarray,
) -> Legs | None:
    """Path back to ``start`` through visited centres, arriving with a heading compatible with
    the first leg.

    Forward arrival if possible; otherwise (the start is a leaf) back into the start from a
    neighbour, facing along the first leg.
    """
    n = graph.n
    through = visited
    target = np.zeros(n, dtype=bool)
    target[start] = True
    found = _node_search(
        graph, pts, u, phi, through, target, bd, _arrivals_against(graph, start, phi_first)
    )
    if found is not None and _turns_ok(phi, [*_leg_headings(pts, u, found[0]), phi_first]):
        return found[0]
    best: tuple[float, Legs] | None = None
    for e in range(graph.ptr_l[start], graph.ptr_l[start + 1]):
        p, a = graph.idx_l[e], graph.ang_l[e]  # reverse leg p -> start keeps heading a
        if not visited[p] or abs(_wrap(phi_first - a)) > MAX_TURN:
            continue
        if p == u:
            legs: Legs = [(start, -1)]
            if _turns_ok(phi, [*_leg_headings(pts, u, legs), phi_first]):
                best = (graph.len_l[e], legs)
            continue
        tgt = np.zeros(n, dtype=bool)
        tgt[p] = True
        got = _node_search(graph, pts, u, phi, through, tgt, bd, _arrivals_against(graph, p, a))
        if got is None:
            continue
        legs = [*got[0], (start, -1)]
        total = got[1] + graph.len_l[e]
        if _turns_ok(phi, [*_leg_headings(pts, u, legs), phi_first]) and (
            best is None or total < best[0]
        ):
            best = (total, legs)
    if best is not None:
        return best[1]

    def at_start(x: int, h: float, _g: int) -> bool:
        return x == start and abs(_wrap(phi_first - h)) <= MAX_TURN

    return _state_search(graph, u, phi, through, at_start, bd)


def spiral_walk(
    neighbours: sparse.csr_array,
    centers: ArrayLike,
    boundary_distance: ArrayLike,
    start: int,
    heading: float,
    *,
    sense: int = -1,
    mode: PatrolMode = "complete",
    closed: bool = False,
    bridges: sparse.csr_array | None = None,
    polygon: Any = None,
) -> Walk:
    """The greedy spiral of Sec. III-B, optionally completed with jumps and closed.

    Each step goes to the unvisited neighbour with the smallest distance to the boundary,
    among those reachable without turning back (a turn above :data:`MAX_TURN`). Ties (equal
    distances to ``1e-9`` of the scale) go to the candidate with the fewest unvisited
    neighbours, then to the one whose direction is closest to the tangent of the nearest
    boundary that keeps that boundary on the side where it lies relative to the current heading
    (if the current centre is on the boundary or the boundary is straight ahead: the side used
    last, initially ``sense``), then to the lowest index. In ``complete`` mode a dead end is left
    by the shortest path through visited centres to the nearest unvisited one, arriving forward
    (see :func:`_jump`; in reverse only when no forward arrival exists, out of a straight
    corridor behind a leaf); the spiral continues from there.

    Parameters
    ----------
    neighbours : scipy.sparse.csr_array, shape (N, N)
        Neighbour graph (Def. 1) with edge lengths [m]: the candidates of each greedy step.
    centers : array_like, shape (N, 2)
        Centres [m].
    boundary_distance : array_like, shape (N,)
        Distance of each centre to the boundary of the region (Def. 2) [m].
    start : int
        Start centre.
    heading : float
        Reference heading [rad] for the tie-break of the first step.
    sense : {-1, 1}, optional
        Side of the boundary assumed on ties until one is known: ``-1`` right, ``+1`` left.
    mode : {"paper", "complete"}, optional
        ``"paper"`` stops at the first dead end; ``"complete"`` jumps on.
    closed : bool, optional
        Return to the start at the end (for repeated patrols).
    bridges : scipy.sparse.csr_array, optional
        Extra edges usable by jumps and the return only (see :func:`bridge_edges`).
    polygon : shapely.Polygon, optional
        The region, used to find the nearest boundary on ties; without it ties use the
        Warnsdorff count, then the turn closest to straight on.

    Returns
    -------
    Walk
        The route, gears, leg kinds, first-visit order and number of jumps.
    """
    pts = _check_centres(centers)
    n = pts.shape[0]
    if mode not in ("paper", "complete"):
        raise InvalidParameterError(f"mode must be 'paper' or 'complete', got {mode!r}")
    if sense not in (-1, 1):
        raise InvalidParameterError(f"sense must be -1 or 1, got {sense!r}")
    if not (0 <= int(start) < n):
        raise InvalidParameterError(f"start must be a centre index in [0, {n}), got {start!r}")
    start = int(start)
    bd_arr = np.asarray(boundary_distance, dtype=float)
    if bd_arr.shape != (n,):
        raise InvalidParameterError(
            f"boundary_distance must have shape ({n},), got {bd_arr.shape}"
        )
    steps = _Graph(neighbours, pts)
    if bridges is None or bridges.nnz == 0:
        jump_graph = steps
    else:
        jump_graph = _Graph(sparse.csr_array(neighbours + bridges), pts)
    boundary = _BoundaryDirection(polygon, pts) if polygon is not None else None

    # The loop below is the cost of the stage (one pass per centre): it reads the graph through
    # memoryviews (no Python lists of 10^6 objects), keeps the visited flags in one bytearray
    # that numpy sees as the boolean array `visited` (no per-step numpy write), and records
    # gears and kinds only for jump and return legs (greedy steps are forward LEG_STEPs).
    s_ptr, s_idx, s_ang = steps.ptr_l, steps.idx_l, steps.ang_l
    bd_arr = np.ascontiguousarray(bd_arr)
    bd = memoryview(bd_arr)
    scale = float(np.median(steps.length)) if steps.length.size else 1.0
    tol = 1e-9 * max(scale, float(np.max(np.abs(pts))))
    two_pi, pi = 2.0 * math.pi, math.pi
    inf, max_turn, min_turn = math.inf, MAX_TURN, -MAX_TURN  # locals: faster in the loop

    seen = bytearray(n)
    visited = np.frombuffer(seen, dtype=np.bool_)  # the same memory as `seen`
    seen[start] = 1
    route = [start]
    special: list[tuple[int, int, list[int]]] = []  # (first leg, kind, gears) of jumps/returns
    order = [start]
    jumps = 0
    u = start
    phi = _wrap(float(heading))
    constrained = False  # the first step is free: the first pose takes the outgoing heading

    while True:
        # ---- greedy step: unvisited neighbour nearest the boundary ----
        best_w = -1
        best_d = inf
        best_t = 0.0
        tie = False
        for e in range(s_ptr[u], s_ptr[u + 1]):
            w = s_idx[e]
            if seen[w]:
                continue
            t = (s_ang[e] - phi + pi) % two_pi - pi
            if constrained and (t > max_turn or t < min_turn):
                continue
            d = bd[w]
            if d < best_d - tol:
                best_w, best_d, best_t, tie = w, d, t, False
            elif d <= best_d + tol:
                tie = True
                if best_d > d:
                    best_d = d
        if best_w >= 0 and tie:
            to_b = math.nan
            if boundary is not None:
                to_b = boundary.of_centre(u)
                if to_b == to_b:
                    cross = math.sin(to_b - phi)
                    if abs(cross) > 1e-9:
                        sense = 1 if cross > 0 else -1
            tangent = _wrap(to_b - sense * pi / 2) if to_b == to_b else phi
            best_key = None
            for e in range(s_ptr[u], s_ptr[u + 1]):
                w = s_idx[e]
                if seen[w] or bd[w] > best_d + tol:
                    continue
                t = (s_ang[e] - phi + pi) % two_pi - pi
                if constrained and (t > max_turn or t < min_turn):
                    continue
                free = 0  # Warnsdorff: prefer the candidate with the fewest onward options
                for f in range(s_ptr[w], s_ptr[w + 1]):
                    free += not seen[s_idx[f]]
                key = (free, abs(_wrap(s_ang[e] - tangent)), w)
                if best_key is None or key < best_key:
                    best_key, best_w, best_t = key, w, t
        if best_w >= 0:
            route.append(best_w)
            order.append(best_w)
            seen[best_w] = 1
            u, phi, constrained = best_w, (phi + best_t + pi) % two_pi - pi, True
            continue
        if mode == "paper" or len(order) == n:
            break
        # ---- jump: nearest unvisited centre through visited ones ----
        legs = _jump(jump_graph, pts, u, phi if constrained else None, visited, bd_arr)
        if legs is None:
            break  # the rest cannot be reached: reported as unvisited
        jumps += 1
        special.append((len(route) - 1, LEG_JUMP, [g for _, g in legs]))
        prev = u
        for w, _g in legs:
            route.append(w)
            prev, u = u, w
        d = pts[u] - pts[prev]
        phi = math.atan2(d[1], d[0])  # heading direction on arrival (facing back if reversed)
        if legs[-1][1] == -1:
            phi = _wrap(phi + math.pi)
        constrained = True
        order.append(u)
        seen[u] = 1

    if closed and len(route) > 1:
        d0 = pts[route[1]] - pts[route[0]]
        phi_first = math.atan2(d0[1], d0[0])
        first_gear = special[0][2][0] if special and special[0][0] == 0 else 1
        if first_gear == -1:  # pragma: no cover - the first leg is a greedy step or a jump leg
            phi_first = _wrap(phi_first + math.pi)
        legs = _return(jump_graph, pts, u, phi, start, phi_first, bd_arr, visited)
        if legs is None:  # pragma: no cover - the walk's own legs always lead back
            raise RuntimeError("no way back to the start along the visited centres")
        special.append((len(route) - 1, LEG_RETURN, [g for _, g in legs]))
        route.extend(w for w, _ in legs)

    gears = np.ones(len(route) - 1, dtype=np.int8)
    kinds = np.full(len(route) - 1, LEG_STEP, dtype=np.int8)
    for first, kind, leg_gears in special:
        gears[first : first + len(leg_gears)] = leg_gears
        kinds[first : first + len(leg_gears)] = kind
    return Walk(
        route=_frozen(np.asarray(route, dtype=np.int64)),
        gears=_frozen(gears),
        kinds=_frozen(kinds),
        order=_frozen(np.asarray(order, dtype=np.int64)),
        jumps=jumps,
    )


def _segments(polygon: Any) -> FloatArray:
    """Boundary segments ``(S, 4)`` = ``x0, y0, x1, y1`` of a polygon, holes included [m]."""
    rings = [polygon.exterior, *polygon.interiors]
    parts = []
    for ring in rings:
        c = np.asarray(ring.coords, dtype=float)
        parts.append(np.hstack([c[:-1], c[1:]]))
    return np.vstack(parts)


class _BoundaryDirection:
    """Direction [rad] from a centre to its nearest point on the boundary of a polygon.

    Only the greedy walk's ties need it (about 2 % of the steps on the 10^6 benchmark), at
    runs of centres with consecutive indices (a lattice column along a boundary edge). So the
    per-centre part is computed for a block of :attr:`BLOCK` consecutive centres at the first
    tie in the block, with numpy over (block, segments) arrays, and cached; every operation is
    applied element by element as in the per-point formula (projection parameter clipped to
    the segment, foot point, distance, first nearest segment), so the direction is the same as
    computed point by point (``tests/patrol/test_patrol.py`` checks this bit for bit).
    """

    BLOCK = 256

    def __init__(self, polygon: Any, pts: FloatArray) -> None:
        segments = _segments(polygon)
        self.a = segments[:, :2]
        self.ab = segments[:, 2:] - self.a
        den = np.einsum("ij,ij->i", self.ab, self.ab)
        self.den = np.where(den > 0, den, 1.0)
        self.pts = pts
        self.cache: dict[int, tuple[FloatArray, FloatArray, np.ndarray]] = {}

    def direction(self, point: FloatArray) -> float:
        """Direction [rad] from ``point`` to its nearest boundary point (``nan`` if on it)."""
        a, ab = self.a, self.ab
        t = np.clip(np.einsum("ij,ij->i", point - a, ab) / self.den, 0.0, 1.0)
        foot = a + t[:, None] * ab
        d = np.hypot(foot[:, 0] - point[0], foot[:, 1] - point[1])
        i = int(np.argmin(d))
        if d[i] <= 0.0:
            return math.nan
        return math.atan2(foot[i, 1] - point[1], foot[i, 0] - point[0])

    def of_centre(self, index: int) -> float:
        """:meth:`direction` of centre ``index`` of ``pts``, computed by blocks."""
        block, k = divmod(index, self.BLOCK)
        got = self.cache.get(block)
        if got is None:
            got = self._block(self.pts[block * self.BLOCK : (block + 1) * self.BLOCK])
            self.cache[block] = got
        dy, dx, on = got
        if on[k]:
            return math.nan
        return math.atan2(dy[k], dx[k])

    def _block(self, p: FloatArray) -> tuple[FloatArray, FloatArray, np.ndarray]:
        a, ab = self.a, self.ab
        t = np.clip(np.einsum("bij,ij->bi", p[:, None, :] - a, ab) / self.den, 0.0, 1.0)
        fx = a[:, 0] + t * ab[:, 0]
        fy = a[:, 1] + t * ab[:, 1]
        d = np.hypot(fx - p[:, :1], fy - p[:, 1:])
        i = np.argmin(d, axis=1)
        r = np.arange(len(p))
        return fy[r, i] - p[:, 1], fx[r, i] - p[:, 0], d[r, i] <= 0.0


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def waypoint_headings(
    points: ArrayLike, gears: ArrayLike, closed: bool, heading: float = 0.0
) -> FloatArray:
    """Heading of every waypoint: the bisector of the incoming and outgoing heading directions.

    The heading direction of a leg is its direction when driven forward and the opposite when
    driven in reverse. An open path's first waypoint takes its outgoing direction and its last
    waypoint its incoming direction; a closed path (first point == last point) gives both the
    bisector of the last and the first leg.

    Parameters
    ----------
    points : array_like, shape (M, 2)
        Waypoint positions [m].
    gears : array_like of int, shape (M - 1,)
        ``+1`` forward, ``-1`` reverse per leg.
    closed : bool
        Whether the path returns to its first point.
    heading : float, optional
        Heading [rad] used when there is a single waypoint.

    Returns
    -------
    numpy.ndarray, shape (M,)
        Headings in [-pi, pi) [rad].

    Examples
    --------
    A 60-degree left turn: the middle waypoint faces 30 degrees.

    >>> th = waypoint_headings([[0, 0], [1, 0], [1.5, 3 ** 0.5 / 2]], [1, 1], closed=False)
    >>> [round(float(t), 6) for t in np.degrees(th)]
    [0.0, 30.0, 60.0]
    """
    p = np.asarray(points, dtype=float)
    g = np.asarray(gears, dtype=float)
    m = p.shape[0]
    if m == 1:
        return np.array([_wrap(float(heading))])
    d = np.diff(p, axis=0)
    phi = np.arctan2(d[:, 1], d[:, 0]) + np.where(g < 0, np.pi, 0.0)
    theta = np.empty(m)
    inc, out = phi[:-1], phi[1:]
    theta[1:-1] = inc + 0.5 * _wrap_arr(out - inc)
    if closed:
        t = phi[-1] + 0.5 * _wrap(float(phi[0] - phi[-1]))
        theta[0] = theta[-1] = t
    else:
        theta[0], theta[-1] = phi[0], phi[-1]
    return _wrap_arr(theta)


def leg_margins(
    points: ArrayLike, theta: ArrayLike, gears: ArrayLike, wheelbase: float = 0.0
) -> FloatArray:
    """Chart margin of every leg: ``pi/2`` minus the largest end heading offset [rad].

    The offset is ``|theta - psi|`` (wrapped) at both ends, where ``psi`` is the leg direction
    in the frame the chained form is written in: the guide points' chord when
    ``wheelbase == 0``, otherwise the chord between the **rear-axle points** ``l/2`` behind
    the guide points (the frame of :class:`coverage_opt.motion.frame.LegFrame`). A reverse leg
    counts the heading turned by pi (the robot backs along it). A positive margin means the leg is
    joinable by the chained-form polynomial; the larger the margin, the gentler the leg.

    Parameters
    ----------
    points : array_like, shape (M, 2)
        Waypoint positions [m].
    theta : array_like, shape (M,)
        Headings [rad].
    gears : array_like of int, shape (M - 1,)
        ``+1`` forward, ``-1`` reverse.
    wheelbase : float, optional
        ``l`` [m]; 0 measures in the guide-point frame.

    Returns
    -------
    numpy.ndarray, shape (M - 1,)
        Margins [rad]; ``-inf`` for a leg whose (rear-axle) end points coincide.
    """
    p = np.asarray(points, dtype=float)
    th = np.asarray(theta, dtype=float)
    g = np.asarray(gears, dtype=float)
    flip = np.where(g < 0, np.pi, 0.0)
    return _margins(p[:-1], p[1:], th[:-1] + flip, th[1:] + flip, 0.5 * float(wheelbase))


def _margins(pa: FloatArray, pb: FloatArray, ha: FloatArray, hb: FloatArray, half: float):
    """Vectorised chart margin of legs ``pa -> pb`` with effective headings ``ha``, ``hb``."""
    ax = pa[..., 0] - half * np.cos(ha)
    ay = pa[..., 1] - half * np.sin(ha)
    bx = pb[..., 0] - half * np.cos(hb)
    by = pb[..., 1] - half * np.sin(hb)
    dx, dy = bx - ax, by - ay
    psi = np.arctan2(dy, dx)
    worst = np.maximum(np.abs(_wrap_arr(ha - psi)), np.abs(_wrap_arr(hb - psi)))
    scale = 1e-9 * np.maximum(1.0, np.maximum(np.abs(pa).max(axis=-1), np.abs(pb).max(axis=-1)))
    return np.where(np.hypot(dx, dy) > scale, 0.5 * np.pi - worst, -np.inf)


def refine_headings(
    points: ArrayLike,
    gears: ArrayLike,
    theta: ArrayLike,
    closed: bool,
    wheelbase: float,
    *,
    sweeps: int = 8,
    candidates: int = 61,
    target: float = math.pi / 6,
) -> FloatArray:
    """Adjust bisector headings so that legs are joinable in their rear-axle frames.

    The trajectory stage plans a leg in the frame of the rear-axle points (``l/2`` behind the
    guide points), whose direction differs from the guide points' chord when the headings at
    the two ends differ; with the bisector headings a leg between two sharp opposite turns can
    then leave the chart (``|theta - psi| >= pi/2``) once ``l`` exceeds about ``1.15 R_c``.
    This heuristic raises the worst margin: coordinate ascent over the waypoints next to legs
    whose margin (the smaller of the guide-frame and the rear-axle-frame margin of
    :func:`leg_margins`) is below ``target``, each heading chosen among ``candidates`` offsets
    in ``(-pi/2, pi/2)`` to maximise the smaller margin of its two legs (ties: the offset
    closest to the current heading). A heading changes only when that improves the margin.

    Parameters
    ----------
    points : array_like, shape (M, 2)
        Waypoint positions [m].
    gears : array_like of int, shape (M - 1,)
        ``+1`` forward, ``-1`` reverse.
    theta : array_like, shape (M,)
        Initial headings [rad] (e.g. :func:`waypoint_headings`).
    closed : bool
        Whether ``points[-1] == points[0]`` is one waypoint (its heading stays shared).
    wheelbase : float
        ``l`` [m], > 0.
    sweeps, candidates : int, optional
        Number of passes and of trial offsets per heading.
    target : float, optional
        Margin [rad] above which a leg is left alone.

    Returns
    -------
    numpy.ndarray, shape (M,)
        Headings [rad].
    """
    p = np.asarray(points, dtype=float)
    g = np.asarray(gears, dtype=float)
    th = np.array(theta, dtype=float)
    m = p.shape[0]
    half = 0.5 * float(wheelbase)
    if m < 2 or half <= 0.0:
        return _wrap_arr(th)
    nv = m - 1 if closed else m  # heading variables
    v = th[:nv].copy()
    legs = m - 1
    a_idx = np.arange(legs)
    b_idx = (a_idx + 1) % nv
    flip = np.where(g < 0, np.pi, 0.0)
    pa, pb = p[:-1], p[1:]

    def score(k: IntArray, ha: FloatArray, hb: FloatArray) -> FloatArray:
        rear = _margins(pa[k], pb[k], ha + flip[k], hb + flip[k], half)
        guide = _margins(pa[k], pb[k], ha + flip[k], hb + flip[k], 0.0)
        return np.minimum(rear, guide)

    current = score(a_idx, v[a_idx], v[b_idx])
    weak = np.flatnonzero(current < target)
    if weak.size == 0:
        return _wrap_arr(th)
    active = np.zeros(nv, dtype=bool)
    for k in (weak - 1, weak, weak + 1):  # ends of the weak legs and of their neighbours
        ok = (k >= 0) & (k < legs) if not closed else np.ones(k.size, dtype=bool)
        k = k[ok] % legs
        active[a_idx[k]] = True
        active[b_idx[k]] = True
    var = np.flatnonzero(active)
    colour = var % 2
    if closed and nv % 2 == 1:
        colour[var == nv - 1] = 2  # variables nv-1 and 0 share a leg
    offsets = np.linspace(-0.5 * np.pi, 0.5 * np.pi, candidates + 2)[1:-1]
    order = np.argsort(np.abs(offsets), kind="stable")  # ties: smallest change first
    offsets = offsets[order]
    k_in = np.where(var > 0, var - 1, legs - 1 if closed else -1)
    k_out = np.where(var < legs, var, -1)
    if closed:
        k_out = var.copy()
    for _ in range(sweeps):
        changed = False
        for c in range(3):
            sel = colour == c
            if not np.any(sel):
                continue
            j = var[sel]
            cand = v[j][:, None] + offsets[None, :]
            best = np.full(cand.shape, np.inf)
            cur = np.full(j.size, np.inf)
            kin, kout = k_in[sel], k_out[sel]
            has = kin >= 0
            if np.any(has):
                k = kin[has]
                left = v[a_idx[k]][:, None]
                best[has] = np.minimum(best[has], score(k[:, None], left, cand[has]))
                cur[has] = np.minimum(cur[has], score(k, v[a_idx[k]], v[j[has]]))
            has = kout >= 0
            if np.any(has):
                k = kout[has]
                right = v[b_idx[k]][:, None]
                best[has] = np.minimum(best[has], score(k[:, None], cand[has], right))
                cur[has] = np.minimum(cur[has], score(k, v[j[has]], v[b_idx[k]]))
            pick = np.argmax(best, axis=1)
            gain = best[np.arange(j.size), pick] > cur + 1e-12
            if np.any(gain):
                v[j[gain]] = cand[np.flatnonzero(gain), pick[gain]]
                changed = True
        if not changed:
            break
    out = np.empty(m)
    out[:nv] = v
    if closed:
        out[-1] = v[0]
    return _wrap_arr(out)


def _wrap_arr(a: ArrayLike) -> FloatArray:
    return (np.asarray(a, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi


# --------------------------------------------------------------------------------------------
# the stage
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, eq=False)  # arrays: compared by identity
class PatrolPath:
    """A patrol through the centres of a disk cover.

    Attributes
    ----------
    cover : DiskCover
        The cover whose centres are patrolled.
    mode : {"paper", "complete"}
        How the path was built.
    route : numpy.ndarray of int, shape (M,)
        The **full driven sequence**: the centre index of every waypoint, re-visits along jump
        paths and the closing return included. ``poses[i]`` sits at ``cover.centers[route[i]]``.
    order : numpy.ndarray of int, shape (K,)
        The **first visits**: each visited centre once, in the order it is first reached
        (a subsequence of ``route``). ``K == N`` when every centre is visited.
    poses : numpy.ndarray, shape (M, 3)
        Waypoints ``x, y, theta`` [m, m, rad], one per entry of ``route``; ``theta`` is the
        bisector heading of :func:`waypoint_headings`.
    gears : numpy.ndarray of int8, shape (M - 1,)
        ``+1`` for a leg driven forward, ``-1`` for one driven in reverse (only out of a leaf).
    kinds : numpy.ndarray of int8, shape (M - 1,)
        Leg kinds: :data:`LEG_STEP` (greedy step), :data:`LEG_JUMP`, :data:`LEG_RETURN`.
    closed : bool
        Whether the path ends where it starts (``route[0] == route[-1]``).
    jumps : int
        Number of jump paths.
    jump_length : float
        Total length of the jump legs [m] (each jump path in full, including its last leg into
        the new centre).
    visited_fraction : float
        ``K / N``.
    length : float
        Total length of all legs [m].
    wheelbase : float
        The wheelbase [m] the headings were refined for (0: plain bisectors).
    """

    cover: DiskCover
    mode: str
    route: IntArray
    order: IntArray
    poses: FloatArray
    gears: np.ndarray
    kinds: np.ndarray
    closed: bool
    jumps: int
    jump_length: float
    visited_fraction: float
    length: float
    wheelbase: float = 0.0

    @property
    def waypoints(self) -> tuple[Pose, ...]:
        """The poses as :class:`~coverage_opt.types.Pose` objects."""
        return tuple(Pose(float(x), float(y), float(t)) for x, y, t in self.poses)

    @property
    def leg_lengths(self) -> FloatArray:
        """Length of every leg [m], shape (M - 1,)."""
        return np.hypot(*np.diff(self.poses[:, :2], axis=0).T)

    def metrics(self) -> dict[str, Any]:
        """Summary numbers of the path.

        Returns
        -------
        dict
            ``centers`` N, ``waypoints`` M, ``visited`` K, ``visited_fraction``, ``length`` [m],
            ``lower_bound`` = (N - 1) sqrt(3) R_c [m], ``length_ratio`` = length / lower bound
            (``nan`` for N = 1), ``jumps``, ``jump_length`` [m], ``revisit_length`` [m] (legs
            of jumps and return that end at an already visited centre), ``reverse_legs``,
            ``max_heading_offset`` [rad] (largest ``|theta - leg heading direction|`` over both
            ends of every leg; below pi/2 means every leg is joinable), ``min_rear_margin``
            [rad] (smallest :func:`leg_margins` in the rear-axle frames, only when built with a
            wheelbase, else ``None``), ``closed``, ``mode``.
        """
        n = int(self.cover.centers.shape[0])
        lower = (n - 1) * math.sqrt(3.0) * float(self.cover.radius)
        lengths = self.leg_lengths
        seen = np.zeros(n, dtype=bool)
        seen[self.route[0]] = True
        revisit = 0.0
        for i, c in enumerate(self.route[1:].tolist()):
            if seen[c]:
                revisit += float(lengths[i])
            seen[c] = True
        return {
            "mode": self.mode,
            "closed": self.closed,
            "centers": n,
            "waypoints": int(self.route.size),
            "visited": int(self.order.size),
            "visited_fraction": self.visited_fraction,
            "length": self.length,
            "lower_bound": lower,
            "length_ratio": self.length / lower if lower > 0 else math.nan,
            "jumps": self.jumps,
            "jump_length": self.jump_length,
            "revisit_length": revisit,
            "reverse_legs": int(np.count_nonzero(self.gears < 0)),
            "max_heading_offset": _max_heading_offset(self.poses, self.gears),
            "min_rear_margin": _min_rear_margin_of(self),
        }


def _min_rear_margin_of(path: PatrolPath) -> float | None:
    if path.wheelbase <= 0 or path.route.size < 2:
        return None
    p = path.poses
    return float(leg_margins(p[:, :2], p[:, 2], path.gears, path.wheelbase).min())


def _max_heading_offset(poses: FloatArray, gears: np.ndarray) -> float:
    if poses.shape[0] < 2:
        return 0.0
    d = np.diff(poses[:, :2], axis=0)
    phi = np.arctan2(d[:, 1], d[:, 0]) + np.where(np.asarray(gears) < 0, np.pi, 0.0)
    a = np.abs(_wrap_arr(poses[:-1, 2] - phi))
    b = np.abs(_wrap_arr(poses[1:, 2] - phi))
    return float(max(a.max(), b.max()))


def plan_patrol(
    cover: DiskCover,
    start: Pose | None = None,
    mode: PatrolMode = "complete",
    closed: bool = False,
    *,
    eps: float = NEIGHBOUR_EPS,
    wheelbase: float = 0.0,
    max_centers: int = MAX_PATROL_CENTERS,
) -> PatrolPath:
    """Plan the patrol through the centres of a cover (Sec. III-B).

    Parameters
    ----------
    cover : DiskCover
        The disk cover (centres in the region's coordinates, lattice indices per eq. (3)).
    start : Pose, optional
        The robot's start pose: the walk starts at the nearest centre and its heading breaks ties
        of the first step. Default: a corner of the pattern (least degree, nearest the boundary),
        heading along the boundary with the boundary on the right.
    mode : {"complete", "paper"}, optional
        ``"paper"``: the paper's greedy spiral, stopping at the first dead end. ``"complete"``:
        jumps on from dead ends until every reachable centre is visited.
    closed : bool, optional
        Return to the start at the end (for repeated patrols).
    eps : float, optional
        Slack of the distance rule for off-lattice centres (see :func:`lattice_neighbours`).
    wheelbase : float, optional
        The robot's ``l`` [m]. When positive, the bisector headings are adjusted with
        :func:`refine_headings` so that every leg is also joinable in the frame of its
        rear-axle points (the frame the trajectory stage plans in). 0 (default): bisectors.
    max_centers : int, optional
        Largest number of centres accepted (:data:`MAX_PATROL_CENTERS`), checked first.

    Returns
    -------
    PatrolPath

    Raises
    ------
    InvalidParameterError
        On an unknown mode, a start pose that is not a :class:`Pose`, an empty cover, a
        ``max_centers`` that is not an integer >= 1, or a cover with more than ``max_centers``
        centres.
    """
    if isinstance(max_centers, bool) or not isinstance(max_centers, int | np.integer):
        raise InvalidParameterError(f"max_centers must be an integer >= 1, got {max_centers!r}")
    if max_centers < 1:
        raise InvalidParameterError(f"max_centers must be an integer >= 1, got {max_centers!r}")
    count = int(np.shape(cover.centers)[0]) if np.ndim(cover.centers) >= 1 else 0
    if count > max_centers:
        raise InvalidParameterError(
            f"the cover has {count} disk centres: expected at most max_centers = {max_centers} "
            "for a patrol (about 7 s and 1 GiB per 10^6 centres; use a larger R_c, a smaller "
            "region or a larger max_centers)"
        )
    if mode not in ("paper", "complete"):
        raise InvalidParameterError(f"patrol mode must be 'paper' or 'complete', got {mode!r}")
    if start is not None and not isinstance(start, Pose):
        raise InvalidParameterError(f"start must be a Pose or None, got {type(start).__name__}")
    if np.asarray(cover.centers).size == 0:
        raise InvalidParameterError(
            f"the cover has no disk centres (cover mode {getattr(cover, 'mode', '?')!r}, "
            f"R_c = {float(cover.radius):g} m): nothing to patrol; the paper mode's Step 4 drops "
            "every centre outside the region, so try a smaller radius or another cover mode"
        )
    centers = _check_centres(cover.centers)
    region = cover.region
    polygon = region.polygon
    bd = np.asarray(region.distance_to_boundary(centers), dtype=float)
    graph = lattice_neighbours(cover.lattice, centers, cover.radius, eps)
    if not region.is_convex:
        graph = drop_edges_outside(graph, centers, polygon, bd)
    bridges = None
    if mode == "complete":
        bridges = bridge_edges(graph, centers, polygon, bool(region.is_convex))
    i0, heading, sense = start_centre(centers, bd, polygon, start, np.diff(graph.indptr))
    walk = spiral_walk(
        graph,
        centers,
        bd,
        i0,
        heading,
        sense=sense,
        mode=mode,
        closed=closed,
        bridges=bridges,
        polygon=polygon,
    )
    pts = centers[walk.route]
    wb = nonnegative(wheelbase, "wheelbase", unit="m")
    is_closed = bool(closed and walk.route.size > 1)
    theta = waypoint_headings(pts, walk.gears, is_closed, heading)
    if wb > 0.0:
        theta = refine_headings(pts, walk.gears, theta, is_closed, wb)
    poses = _frozen(np.column_stack([pts, theta]))
    lengths = np.hypot(*np.diff(pts, axis=0).T)
    return PatrolPath(
        cover=cover,
        mode=mode,
        route=walk.route,
        order=walk.order,
        poses=poses,
        gears=walk.gears,
        kinds=walk.kinds,
        closed=is_closed,
        jumps=walk.jumps,
        jump_length=float(lengths[walk.kinds == LEG_JUMP].sum()),
        visited_fraction=walk.order.size / centers.shape[0],
        length=float(lengths.sum()),
        wheelbase=wb,
    )


# --------------------------------------------------------------------------------------------
# independent check
# --------------------------------------------------------------------------------------------


def _gear_flip(gears: ArrayLike) -> FloatArray:
    """Heading offset of each leg's driving direction: 0 forward, pi reverse [rad]."""
    return np.where(np.asarray(gears) < 0, np.pi, 0.0)


def check_patrol(path: PatrolPath, *, tol: float = 1e-9) -> tuple[str, ...]:
    """Check a patrol path independently of the planner; return the problems found.

    The check does not use the planner's neighbour graph. It verifies: every waypoint sits on
    its centre and lies in the region (or on its boundary); every leg lies in the region; every
    leg joins two distinct centres and is driven with ``|theta - leg heading direction| < pi/2``
    at both ends (the chained-form condition in a frame along the leg; also in the rear-axle
    frame when the path was built for a wheelbase); ``order`` lists the first
    visits of ``route``; ``closed`` paths end at their first pose; ``visited_fraction`` and
    ``length`` match the route.

    Parameters
    ----------
    path : PatrolPath
        The path to check.
    tol : float, optional
        Geometric tolerance relative to ``R_c``.

    Returns
    -------
    tuple of str
        One message per problem; empty when the path passes.
    """
    import shapely

    problems: list[str] = []
    cover = path.cover
    c = np.asarray(cover.centers, dtype=float)
    poly = cover.region.polygon
    eps_len = tol * float(cover.radius) + 1e-12 * float(np.max(np.abs(c)))
    route = np.asarray(path.route)
    poses = np.asarray(path.poses)
    if poses.shape != (route.size, 3):
        problems.append(f"poses has shape {poses.shape}, expected ({route.size}, 3)")
        return tuple(problems)
    off = np.hypot(*(poses[:, :2] - c[route]).T)
    if np.any(off > eps_len):
        problems.append(f"{int(np.sum(off > eps_len))} waypoints are not on their centres")
    outside = shapely.distance(poly, shapely.points(poses[:, :2]))
    if np.any(outside > eps_len):
        problems.append(f"{int(np.sum(outside > eps_len))} waypoints lie outside the region")
    if route.size > 1:
        segs = shapely.linestrings(np.stack([poses[:-1, :2], poses[1:, :2]], axis=1))
        shapely.prepare(poly)
        inside = shapely.covers(poly, segs)
        if not np.all(inside):
            spill = shapely.length(shapely.difference(segs[~inside], poly))
            if np.any(spill > eps_len):
                problems.append(f"{int(np.sum(spill > eps_len))} legs leave the region")
        d = np.diff(poses[:, :2], axis=0)
        length = np.hypot(d[:, 0], d[:, 1])
        if np.any(length <= eps_len):
            problems.append(f"{int(np.sum(length <= eps_len))} legs have zero length")
        gears = np.asarray(path.gears)
        phi = np.arctan2(d[:, 1], d[:, 0]) + np.where(gears < 0, np.pi, 0.0)
        worst = np.maximum(
            np.abs(_wrap_arr(poses[:-1, 2] - phi)), np.abs(_wrap_arr(poses[1:, 2] - phi))
        )
        if np.any(worst >= math.pi / 2):
            problems.append(
                f"{int(np.sum(worst >= math.pi / 2))} legs have a heading pi/2 or more off the "
                "leg direction at an end"
            )
        if path.wheelbase > 0:
            half = 0.5 * path.wheelbase
            h0, h1 = poses[:-1, 2] + _gear_flip(gears), poses[1:, 2] + _gear_flip(gears)
            ra = poses[:-1, :2] - half * np.column_stack([np.cos(h0), np.sin(h0)])
            rb = poses[1:, :2] - half * np.column_stack([np.cos(h1), np.sin(h1)])
            dr = rb - ra
            psi = np.arctan2(dr[:, 1], dr[:, 0])
            rear = np.maximum(np.abs(_wrap_arr(h0 - psi)), np.abs(_wrap_arr(h1 - psi)))
            short = np.hypot(dr[:, 0], dr[:, 1]) <= eps_len
            if np.any((rear >= math.pi / 2) | short):
                problems.append(
                    f"{int(np.sum((rear >= math.pi / 2) | short))} legs are not joinable in their "
                    f"rear-axle frames (wheelbase {path.wheelbase} m)"
                )
        if abs(float(length.sum()) - path.length) > 1e-9 * max(1.0, path.length):
            problems.append(f"length {path.length} differs from the sum of legs {length.sum()}")
    _, first = np.unique(route, return_index=True)
    expect = route[np.sort(first)]
    if not np.array_equal(expect, np.asarray(path.order)):
        problems.append("order is not the sequence of first visits of route")
    if path.closed and (route[0] != route[-1] or not np.allclose(poses[0], poses[-1])):
        problems.append("closed path does not end at its first pose")
    n = c.shape[0]
    if abs(path.visited_fraction - np.unique(route).size / n) > 1e-12:
        problems.append("visited_fraction does not match the route")
    return tuple(problems)
