"""Exact coverage certificate: the coverage radius of a region for any set of disk centres.

The *coverage radius* of Ω by centres P is ``max_{q in Ω} min_i ||q - p_i||``. Inside the
Voronoi cell of ``p_i`` the distance to the nearest centre is the convex function
``||q - p_i||``, and ``cell_i ∩ Ω`` is a polygon (possibly with several pieces when Ω is not
convex or has holes), so the maximum over it is attained at one of its vertices. Those vertices
are, over all cells:

1. Voronoi vertices that lie in Ω,
2. intersections of Voronoi edges with ∂Ω (exterior ring and holes),
3. vertices of Ω (exterior and holes).

:func:`certify` evaluates the nearest-centre distance at all of them (a k-d tree query) and
returns the maximum: the coverage radius, exact up to floating-point rounding. The cover with
disks of radius ``R_c`` is complete iff the coverage radius is ``<= R_c`` (we accept a relative
rounding slack of 1e-9).

Robustness: the Voronoi diagram is built with four far-away dummy sites, so one or two centres,
collinear centres and unbounded cells need no special case: the dummies are far enough that no
point of Ω is closer to a dummy than to its nearest real centre, so the diagram restricted to Ω
is unchanged. Duplicate centres are merged. Near-parallel Voronoi edges and boundary edges
contribute the projections of the Voronoi edge's endpoints, and Voronoi vertices within a tiny
distance of Ω count as inside (both can only *raise* the reported radius, by at most the
rounding slack). The cost is O(N log N) for N centres (Qhull, k-d tree, an STR tree over the
boundary).

Local frame: everything (region, centres, dummies, tolerances) is computed in coordinates
centred on the midpoint of the region's bounding box, and the witness and uncovered points are
translated back to world coordinates. Delaunay, circumcentres and edge intersections on raw
coordinates far from the origin lose the digits that distinguish nearby points (a 10 x 10 box at
offset 1e8 under-reported the radius by 10 %, at 1e9 by 85 %); in the local frame the result
depends on the inputs only through their differences, so it is the same as for the region moved
to the origin. Subtracting the centre is exact for coordinates within a factor 2 of it
(Sterbenz), otherwise it rounds by half an ulp of the local coordinate. The one limit left is the
inputs' own resolution: a coordinate of magnitude X is only known to half an ulp of X
(7.5e-9 m at X = 1e8), so the radius of a cover given at that offset can differ from the same
cover given at the origin by that much; the certificate cannot know which digits were lost
before it was called.

Fast path (issue 8; ``fast`` of :func:`certify`). For a lattice cover of a large region Qhull
over all N centres dominates the cost. A centre whose six nearest centres form a regular hexagon
around it is *interior*: its cell w.r.t. those 7 sites is a hexagon with vertices at distance
``rho`` (about R_c for a hex cover), and its true cell is a subset, so its points are within
``rho`` of it; ``U`` is the largest ``rho``. An interior centre that is a Voronoi neighbour of a
non-interior ("ring") centre r is within ``2 U`` of r (their common edge lies in the hexagon),
and a cell is the intersection of the half-planes of its Voronoi neighbours, so triangulating
only the ring centres, the interior centres within ``2 U`` of them and the dummies (placed from
all centres) gives every ring cell exactly. Its candidates are points of Ω (or within the
rounding slack), evaluated against *all* centres, so their maximum ``M`` never exceeds the true
radius; a candidate whose nearest centre is an excluded interior one lies in that centre's
cell, hence is within ``U``. The true radius is ``max(M, interior contribution) <=
max(M, U)``, so when ``M >= U (1 - 1e-12)`` (a lattice cover: the ring cells share hexagon
vertices with interior cells) ``M`` is the radius to 1e-12; otherwise, or when ``U`` exceeds
R_c (interior cells could then be uncovered), the full triangulation is used. With ``U <= R_c``
every uncovered candidate belongs to a ring cell, so the uncovered points and the cells of the
area below are the same. Only the triangulated sites' tree picks the cells for the area, so in
an exact tie within the 1e-9 slack between an excluded interior centre and a ring centre the
area could omit that interior cell's sliver (< 1e-4 pi R_c^2, see below).

The *uncovered area* is computed cell by cell: in the cell of ``p_i`` a point is covered iff it
lies in the disk of ``p_i``, so the uncovered area is the sum over the cells with a vertex
farther than ``R_c`` of ``area((cell_i ∩ Ω) minus disk_i)``. The disks are replaced by inscribed
polygons with ``k = 4 * quad_segs`` sides, so the area is approximate (an over-estimate, by less
than ``(1 - sin(2 pi / k) k / (2 pi)) pi R_c^2`` per such cell: 1.0e-4 pi R_c^2 for the default
k = 256), while the radius is exact. A cover proved complete reports an
uncovered area of exactly 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import ArrayLike
from scipy.spatial import Delaunay, QhullError, cKDTree

from coverage_opt.errors import InvalidParameterError, InvalidRegionError
from coverage_opt.types import FloatArray
from coverage_opt.validate import positive

__all__ = ["CoverageCertificate", "certify", "coverage_radius", "region_cells", "COMPLETE_RTOL"]

COMPLETE_RTOL = 1e-9
"""Relative slack accepted for floating-point rounding: complete iff radius <= R_c (1 + 1e-9)."""

FAST_MIN_CENTERS = 2000
"""``certify`` tries the hexagonal-interior fast path from this many centres on."""

FAST_RTOL = 1e-12
"""The fast path is used only if its radius is >= U (1 - FAST_RTOL) (module notes)."""


@dataclass(frozen=True, slots=True, eq=False)
class CoverageCertificate:
    """The outcome of :func:`certify`.

    Attributes
    ----------
    radius : float
        The disk radius R_c the cover was checked against [m].
    coverage_radius : float
        Largest distance from a point of Ω to its nearest centre [m] (exact; ``inf`` when there
        are no centres).
    witness : (2,) ndarray
        A point of Ω where the coverage radius is attained [m].
    uncovered_area : float
        Area of Ω outside every disk [m²] (approximate, see the module notes; 0 when complete;
        ``nan`` when not computed).
    complete : bool
        ``coverage_radius <= radius * (1 + COMPLETE_RTOL)``.
    uncovered_points : (k, 2) ndarray
        Every candidate point (see the module notes) farther than R_c from all centres [m]:
        empty when complete. The ``min`` mode adds them as witness points.
    n_candidates : int
        Number of candidate points evaluated.
    quad_segs : int
        Polygonal resolution of the disks used for the area (segments per quarter circle).
    """

    radius: float
    coverage_radius: float
    witness: FloatArray
    uncovered_area: float
    complete: bool
    uncovered_points: FloatArray
    n_candidates: int
    quad_segs: int

    def to_dict(self) -> dict[str, object]:
        """JSON-ready summary (without the uncovered points)."""
        return {
            "radius": self.radius,
            "coverage_radius": self.coverage_radius,
            "witness": self.witness.tolist(),
            "uncovered_area": self.uncovered_area,
            "complete": self.complete,
            "n_candidates": self.n_candidates,
        }


def _geometry(region: object) -> shapely.Geometry:
    geom = getattr(region, "polygon", region)
    if not isinstance(geom, shapely.Polygon | shapely.MultiPolygon):
        raise InvalidRegionError(
            f"certify needs a Region, Polygon or MultiPolygon, got {type(region).__name__}"
        )
    if geom.is_empty or not geom.area > 0:
        raise InvalidRegionError("certify needs a region with positive area")
    return geom


def _centers(centers: ArrayLike) -> FloatArray:
    pts = np.asarray(centers, dtype=float)
    if pts.size == 0:
        return np.empty((0, 2))
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InvalidParameterError(f"centers must have shape (N, 2), got {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise InvalidParameterError("centers must be finite")
    return _unique_rows(pts)


def _unique_rows(pts: FloatArray) -> FloatArray:
    """The distinct rows of a finite (N, 2) array, sorted by x then y.

    The same rows in the same order as ``np.unique(pts, axis=0)`` (which sorts a structured
    view, about 8x slower at 10^6 rows), by a stable ``lexsort`` of the two columns, skipped when
    the rows are already in that order (``certify`` calls it again after subtracting the local
    origin, which keeps the order). Rows equal as numbers are merged (``0.0 == -0.0``: of such
    rows the first in input order is kept).

    Examples
    --------
    >>> _unique_rows(np.array([[1.0, 2.0], [0.0, 5.0], [1.0, 2.0], [1.0, -1.0]])).tolist()
    [[0.0, 5.0], [1.0, -1.0], [1.0, 2.0]]
    """
    if len(pts) == 0:
        return pts.reshape(0, 2)
    dx = np.diff(pts[:, 0])
    if np.all(dx >= 0) and np.all(np.diff(pts[:, 1])[dx == 0] >= 0):
        srt = pts  # already in order (the stable sort would not move a row): skip the sort
    else:
        srt = pts[np.lexsort((pts[:, 1], pts[:, 0]))]
    keep = np.empty(len(srt), dtype=bool)
    keep[0] = True
    np.not_equal(srt[1:, 0], srt[:-1, 0], out=keep[1:])
    keep[1:] |= srt[1:, 1] != srt[:-1, 1]
    return srt[keep]


def _local_frame(geom: shapely.Geometry) -> tuple[FloatArray, shapely.Geometry]:
    """The midpoint of the bounding box and the geometry translated to it (module notes)."""
    x0, y0, x1, y1 = geom.bounds
    origin = np.array([(x0 + x1) / 2.0, (y0 + y1) / 2.0])
    return origin, shapely.transform(geom, lambda c: c - origin)


def _boundary_segments(geom: shapely.Geometry) -> FloatArray:
    rings = shapely.get_rings(shapely.get_parts(geom))
    segs = []
    for ring in rings:
        c = shapely.get_coordinates(ring)
        segs.append(np.stack([c[:-1], c[1:]], axis=1))
    return np.concatenate(segs, axis=0)


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


@dataclass(frozen=True, slots=True, eq=False)  # arrays: compared by identity
class _Diagram:
    centers: FloatArray
    tree: cKDTree
    simplices: np.ndarray  # (T, 3) Delaunay triangles of centres + dummies
    circumcenters: FloatArray  # (T, 2) = the Voronoi vertices
    candidates: FloatArray


def _circumcenters(p: FloatArray) -> FloatArray:
    """Circumcentres of triangles ``p`` of shape (T, 3, 2)."""
    a = p[:, 0]
    b, c = p[:, 1] - a, p[:, 2] - a
    d = 2.0 * _cross(b, c)
    bb, cc = np.einsum("ij,ij->i", b, b), np.einsum("ij,ij->i", c, c)
    ux = (c[:, 1] * bb - b[:, 1] * cc) / d
    uy = (b[:, 0] * cc - c[:, 0] * bb) / d
    return a + np.stack([ux, uy], axis=1)


def _build(
    geom: shapely.Geometry, centers: FloatArray, subset: np.ndarray | None = None
) -> _Diagram:
    """Candidate points (module notes, items 1-3) for the unique ``centers``.

    The Voronoi diagram is taken as the dual of the Delaunay triangulation (Qhull): its vertices
    are the triangles' circumcentres and its edges join the circumcentres of adjacent triangles.
    With ``subset`` (indices into ``centers``) only those sites are triangulated (the fast path,
    see :func:`_fast_subset`); the dummies are still placed from all ``centers``, and the
    returned diagram's ``centers``/``tree`` are the subset's.
    """
    shapely.prepare(geom)
    verts = shapely.get_coordinates(shapely.get_rings(shapely.get_parts(geom)))
    lo = np.minimum(verts.min(axis=0), centers.min(axis=0))
    hi = np.maximum(verts.max(axis=0), centers.max(axis=0))
    if subset is not None:
        centers = centers[subset]
    tree = cKDTree(centers)
    n = len(centers)
    mid, diag = (lo + hi) / 2, float(np.hypot(*(hi - lo))) + 1e-300
    far = 10.0 * diag
    dummies = mid + far * np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
    sites = np.concatenate([centers, dummies])
    try:
        tri = Delaunay(sites)
    except QhullError:  # pragma: no cover - the dummies make the input full-dimensional
        tri = Delaunay(sites, qhull_options="Qbb Qc Qz Q12 QJ")
    simplices = tri.simplices
    vv = _circumcenters(sites[simplices])
    tol = 1e-9 * diag
    parts = [verts]
    finite = np.all(np.isfinite(vv), axis=1)  # a flat triangle has no circumcentre
    inside = finite & shapely.intersects_xy(geom, vv[:, 0], vv[:, 1])
    near = np.zeros_like(inside)
    rest = finite & ~inside
    if np.any(rest):
        near[rest] = shapely.dwithin(geom, shapely.points(vv[rest]), tol)
    parts.append(vv[inside | near])
    # Voronoi edges: dual of each interior Delaunay edge, kept when both sites are real
    t_idx, e_idx = np.nonzero(tri.neighbors > np.arange(len(simplices))[:, None])
    nb = tri.neighbors[t_idx, e_idx]
    s1 = simplices[t_idx, (e_idx + 1) % 3]
    s2 = simplices[t_idx, (e_idx + 2) % 3]
    keep = (s1 < n) & (s2 < n) & finite[t_idx] & finite[nb]
    ridges = np.stack([vv[t_idx[keep]], vv[nb[keep]]], axis=1)
    # a zero-length ridge (cocircular sites) is a Voronoi vertex, already a candidate
    ridges = ridges[np.hypot(*(ridges[:, 1] - ridges[:, 0]).T) > 0]
    if len(ridges):
        segs = _boundary_segments(geom)
        seg_tree = shapely.STRtree(shapely.linestrings(segs))
        ri, si = seg_tree.query(shapely.linestrings(ridges), predicate="intersects")
        if len(ri):
            a, b = ridges[ri, 0], ridges[ri, 1]
            c, d = segs[si, 0], segs[si, 1]
            r, q, w = b - a, d - c, c - a
            den = _cross(r, q)
            scale = np.hypot(*r.T) * np.hypot(*q.T)
            crossing = np.abs(den) > 1e-12 * scale
            t = np.where(crossing, _cross(w, r) / np.where(crossing, den, 1.0), 0.0)
            pts = c + np.clip(t, 0.0, 1.0)[:, None] * q
            parts.append(pts[crossing])
            if np.any(~crossing):  # (near-)parallel overlap: project the ridge ends on the edge
                cp, qp = c[~crossing], q[~crossing]
                qq = np.einsum("ij,ij->i", qp, qp)
                for end in (a[~crossing], b[~crossing]):
                    tt = np.clip(np.einsum("ij,ij->i", end - cp, qp) / qq, 0.0, 1.0)
                    parts.append(cp + tt[:, None] * qp)
    return _Diagram(centers, tree, simplices, vv, np.concatenate(parts, axis=0))


def coverage_radius(region: object, centers: ArrayLike) -> tuple[float, FloatArray]:
    """Exact coverage radius of a region by centres, and a point where it is attained.

    Parameters
    ----------
    region : Region, shapely Polygon or MultiPolygon
        The closed region Ω (holes allowed).
    centers : (N, 2) array_like
        Disk centres [m] (anywhere; duplicates allowed).

    Returns
    -------
    radius : float
        ``max_{q in Ω} min_i ||q - p_i||`` [m]; ``inf`` if there are no centres.
    witness : (2,) ndarray
        A point of Ω attaining it [m].

    Examples
    --------
    >>> from shapely.geometry import box
    >>> r, w = coverage_radius(box(0, 0, 2, 1), [[0.5, 0.5], [1.5, 0.5]])
    >>> round(r, 12)  # attained at the corners and where the bisector x = 1 meets the boundary
    0.707106781187
    """
    cert = certify(region, centers, radius=np.inf, area=False)
    return cert.coverage_radius, cert.witness


def certify(
    region: object,
    centers: ArrayLike,
    radius: float,
    *,
    area: bool = True,
    quad_segs: int = 64,
    fast: bool | None = None,
) -> CoverageCertificate:
    """Certify a disk cover of a region: exact coverage radius and uncovered area.

    Parameters
    ----------
    region : Region, shapely Polygon or MultiPolygon
        The closed region Ω (non-convex and with holes allowed).
    centers : (N, 2) array_like
        Disk centres [m].
    radius : float
        Disk radius R_c [m], ``> 0`` (``inf`` to compute the radius only).
    area : bool
        Compute the uncovered area (only costs anything when the cover is incomplete).
    quad_segs : int
        Segments per quarter circle of the polygonal disks used for the area.
    fast : bool or None
        Use the hexagonal-interior fast path (module notes) when it can prove the result;
        ``None`` (default) tries it for ``>= FAST_MIN_CENTERS`` centres, ``False`` never does.
        The coverage radius, completeness and uncovered points are the same either way.

    Returns
    -------
    CoverageCertificate

    Examples
    --------
    >>> from shapely.geometry import box
    >>> c = certify(box(0, 0, 2, 1), [[0.5, 0.5], [1.5, 0.5]], radius=0.6)
    >>> c.complete, round(c.coverage_radius, 6), round(c.uncovered_area, 3)
    (False, 0.707107, 0.098)
    >>> certify(box(0, 0, 2, 1), [[0.5, 0.5], [1.5, 0.5]], radius=0.75).uncovered_area
    0.0
    """
    world = _geometry(region)
    radius = positive(radius, "radius", unit="m", allow_inf=True)
    pts = _centers(centers)
    if len(pts) == 0:
        witness = np.asarray(shapely.get_coordinates(world.representative_point())[0])
        return CoverageCertificate(
            radius, float("inf"), witness, float(world.area) if area else float("nan"),
            False, witness[None, :], 0, quad_segs,
        )
    origin, geom = _local_frame(world)
    local = _unique_rows(pts - origin)
    limit = radius * (1.0 + COMPLETE_RTOL)
    diagram = None
    use_fast = len(local) >= FAST_MIN_CENTERS if fast is None else fast
    if use_fast:
        full_tree = cKDTree(local)
        subset, bound = _fast_subset(local, full_tree)
        if len(subset) < len(local) and bound <= limit:
            sub = _build(geom, local, subset)
            dist, _ = full_tree.query(sub.candidates)
            if len(dist) and dist.max() >= bound * (1.0 - FAST_RTOL):
                diagram = sub
    if diagram is None:
        diagram = _build(geom, local)
        dist, _ = diagram.tree.query(diagram.candidates)
    k = int(np.argmax(dist))
    cov = float(dist[k])
    complete = cov <= limit
    bad = dist > limit
    uncovered_points = diagram.candidates[bad]
    if complete:
        uncovered = 0.0
    elif area and np.isfinite(radius):
        uncovered = _uncovered_area(geom, diagram, uncovered_points, dist[bad], radius, quad_segs)
    else:
        uncovered = float("nan")
    return CoverageCertificate(
        radius, cov, diagram.candidates[k] + origin, uncovered, bool(complete),
        uncovered_points + origin, len(diagram.candidates), quad_segs,
    )


_FAST_CHUNK = 1 << 15  # centres per block of _interior_block: temporaries stay in cache


def _interior_block(
    centers: FloatArray, d: FloatArray, j: np.ndarray, lo: int
) -> tuple[np.ndarray, float]:
    """Interior flags and the largest interior circumradius ``rho`` of the centres
    ``lo .. lo + len(d)`` (see :func:`_fast_subset`), from their 7-nearest-neighbour query.

    Works on separate (b, 6) x and y arrays: the same floating-point operations, element by
    element, as the original (n, 6, 2) formulation (``tests/cover/test_certificate_fast.py`` checks
    the
    sites and ``U`` bit for bit against it), in blocks so that 10^6 centres do not allocate
    dozens of 50 MB temporaries. ``rho`` is ``-inf`` when the block has no interior centre.
    """
    b = len(d)
    nb = j[:, 1:]
    cx, cy = centers[:, 0], centers[:, 1]
    own = slice(lo, lo + b)
    qx = cx[nb] - cx[own, None]
    qy = cy[nb] - cy[own, None]
    ang = np.arctan2(qy, qx)
    flat = np.argsort(ang, axis=1) + 6 * np.arange(b)[:, None]
    qx, qy, ang = qx.ravel()[flat], qy.ravel()[flat], ang.ravel()[flat]
    gaps = np.empty_like(ang)
    gaps[:, :5] = ang[:, 1:] - ang[:, :5]
    gaps[:, 5] = (ang[:, 0] + 2.0 * np.pi) - ang[:, 5]
    nd = d[:, 1:]
    s = nd.mean(axis=1)
    interior = (
        (nd[:, 0] > 0)
        & np.all(np.abs(nd - s[:, None]) <= 1e-6 * s[:, None], axis=1)
        & np.all(np.abs(gaps - np.pi / 3.0) <= 1e-6, axis=1)
    )
    if not np.any(interior):
        return interior, -np.inf
    bx, by = qx[interior], qy[interior]
    nxt = [1, 2, 3, 4, 5, 0]  # the angularly next neighbour
    ox, oy = bx[:, nxt], by[:, nxt]
    den = 2.0 * (bx * oy - by * ox)
    bb, cc = bx * bx + by * by, ox * ox + oy * oy
    ux = (oy * bb - by * cc) / den
    uy = (bx * cc - ox * bb) / den
    return interior, float(np.max(np.hypot(ux, uy)))


def _fast_subset(centers: FloatArray, tree: cKDTree) -> tuple[np.ndarray, float]:
    """Sites to triangulate on the fast path, and the bound U on the interior cells' radius.

    A centre is *interior* when its six nearest other centres form a regular hexagon around it
    (equal distances and 60° gaps, to a relative 1e-6). Its cell w.r.t. those 7 sites is the
    hexagon whose vertices are the circumcentres of the centre and two angularly consecutive
    neighbours; the cell w.r.t. all sites is a subset, so no point of it is farther than
    ``rho`` (the largest of those six circumradii) from its centre; ``U = max rho``. Every
    other centre is a *ring* centre. An interior centre q sharing a Voronoi edge with a ring
    centre r shares a point x with |x - q| = |x - r| <= U, so |q - r| <= 2 U: the ring centres
    plus the interior ones within 2 U of a ring centre contain every Voronoi neighbour of every
    ring centre (and of the far dummies), hence give the ring cells exactly.
    """
    n = len(centers)
    every = np.arange(n)
    if n < 7:
        return every, float("inf")
    d, j = tree.query(centers, k=7)
    interior = np.empty(n, dtype=bool)
    bound = -np.inf
    for lo in range(0, n, _FAST_CHUNK):
        hi = min(lo + _FAST_CHUNK, n)
        inside, rho = _interior_block(centers, d[lo:hi], j[lo:hi], lo)
        interior[lo:hi] = inside
        bound = max(bound, rho)
    if not np.any(interior) or np.all(interior):
        return every, float("inf")
    bound = float(bound)
    ring = every[~interior]
    inner = every[interior]
    near, _ = cKDTree(centers[ring]).query(
        centers[inner], distance_upper_bound=2.0 * bound * (1.0 + 1e-6)
    )
    return np.sort(np.concatenate([ring, inner[np.isfinite(near)]])), bound


def _uncovered_area(
    geom: shapely.Geometry,
    diagram: _Diagram,
    bad_points: FloatArray,
    bad_dist: FloatArray,
    radius: float,
    quad_segs: int,
) -> float:
    """Sum over the cells with an uncovered vertex of area((cell ∩ Ω) minus disk)."""
    lists = diagram.tree.query_ball_point(bad_points, bad_dist * (1 + 1e-9) + 1e-300)
    cells = np.array(sorted({i for lst in lists for i in lst}), dtype=np.int64)
    # triangles incident to each bad site: their circumcentres are the cell's vertices
    flat = diagram.simplices.ravel()
    order = np.argsort(flat, kind="stable")
    sorted_sites = flat[order]
    lo = np.searchsorted(sorted_sites, cells, side="left")
    hi = np.searchsorted(sorted_sites, cells, side="right")
    counts = hi - lo
    take = np.concatenate([order[a:b] for a, b in zip(lo, hi, strict=True)]) // 3
    owner = np.repeat(np.arange(len(cells)), counts)
    hulls = shapely.multipoints(diagram.circumcenters[take], indices=owner)
    polys = shapely.convex_hull(hulls)
    disks = shapely.buffer(shapely.points(diagram.centers[cells]), radius, quad_segs=quad_segs)
    pieces = shapely.difference(shapely.intersection(polys, geom), disks)
    return float(np.sum(shapely.area(pieces)))


def region_cells(region: object, centers: ArrayLike) -> np.ndarray:
    """The Voronoi cell of each centre clipped to Ω: ``cell_i ∩ Ω`` as shapely geometries.

    Parameters
    ----------
    region : Region, shapely Polygon or MultiPolygon
    centers : (N, 2) array_like
        Distinct disk centres [m] (duplicates raise).

    Returns
    -------
    (N,) object ndarray of shapely geometries
        Possibly empty, or with several pieces when Ω is not convex or has holes.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> cells = region_cells(box(0, 0, 2, 1), [[0.5, 0.5], [1.5, 0.5]])
    >>> [round(c.area, 12) for c in cells]
    [1.0, 1.0]
    """
    geom = _geometry(region)
    pts = np.asarray(centers, dtype=float).reshape(-1, 2)
    if len(np.unique(pts, axis=0)) != len(pts):
        raise InvalidParameterError("region_cells needs distinct centres")
    if len(pts) == 0:
        return np.empty(0, dtype=object)
    origin, local = _local_frame(geom)
    diagram = _build(local, pts - origin)
    flat = diagram.simplices.ravel()
    order = np.argsort(flat, kind="stable")
    sorted_sites = flat[order]
    ids = np.arange(len(pts))
    lo = np.searchsorted(sorted_sites, ids, side="left")
    hi = np.searchsorted(sorted_sites, ids, side="right")
    take = np.concatenate([order[a:b] for a, b in zip(lo, hi, strict=True)]) // 3
    owner = np.repeat(ids, hi - lo)
    cells = shapely.convex_hull(shapely.multipoints(diagram.circumcenters[take], indices=owner))
    return shapely.transform(shapely.intersection(cells, local), lambda c: c + origin)
