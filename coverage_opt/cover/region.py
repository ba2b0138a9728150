"""Regions to cover: validated polygons, possibly non-convex and with holes (stage 1 input).

A :class:`Region` wraps a valid shapely ``Polygon`` with its exterior oriented counter-clockwise
and its holes clockwise. It is the only entry point for geometry: every constructor
(:meth:`Region.from_vertices`, :meth:`Region.from_wkt`, :meth:`Region.from_geojson`,
:meth:`Region.from_curve`, :func:`load_region`) validates its input and raises
:class:`~coverage_opt.errors.InvalidRegionError` with a one-line message naming what was expected
and what was given.

The seed paper's Assumption 2 asks for a convex region; :attr:`Region.is_convex` records it.
Non-convex regions and regions with holes are accepted: every cover mode and the coverage
certificate handle them (issue 3). Regions that are not connected (GeoJSON MultiPolygon) are
rejected unless the caller asks for each part with ``parts="each"``.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import shapely
from numpy.typing import ArrayLike
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.polygon import orient
from shapely.validation import explain_validity

from coverage_opt.errors import InvalidRegionError
from coverage_opt.types import FloatArray

__all__ = [
    "Region",
    "load_region",
    "load_regions",
    "segment_distances",
    "NUMPY_DISTANCE_MAX_SEGMENTS",
]

Parts = Literal["single", "each"]


MAX_COORDINATE = 1e12
"""Largest coordinate magnitude of a region [m] (squares of coordinates stay far from float
overflow, and 1e12 m keeps 0.1 mm resolution)."""

MAX_RING_VERTICES = 1_000_000
"""Largest number of vertices of one ring, checked before its array is built (the geometry is
linear in it, but the certificate and the patrol of a 10^6-vertex boundary already take
minutes: simplify the polygon first, e.g. ``shapely.simplify``)."""


def _as_ring(points: ArrayLike, what: str) -> FloatArray:
    """Return the distinct vertices of a ring as an (n, 2) float array, closing point removed."""
    n = len(points) if hasattr(points, "__len__") else 0  # type: ignore[arg-type]
    if n > MAX_RING_VERTICES:
        raise InvalidRegionError(
            f"{what} has {n} vertices: expected at most MAX_RING_VERTICES = {MAX_RING_VERTICES} "
            "(simplify the polygon, e.g. with shapely.simplify)"
        )
    try:
        arr = np.asarray(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidRegionError(
            f"{what} must be a list of [x, y] pairs, got {_short(points)}"
        ) from exc
    if arr.size == 0:
        raise InvalidRegionError(f"{what} is empty: expected at least 3 vertices [x, y]")
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InvalidRegionError(
            f"{what} must be a list of [x, y] pairs (shape (n, 2)), got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        bad = arr[~np.all(np.isfinite(arr), axis=1)][0].tolist()
        raise InvalidRegionError(f"{what} has a non-finite coordinate: {bad}")
    # Drop consecutive duplicates (including the closing point of a closed ring).
    keep = np.ones(len(arr), dtype=bool)
    keep[1:] = np.any(arr[1:] != arr[:-1], axis=1)
    arr = arr[keep]
    if len(arr) > 1 and np.all(arr[0] == arr[-1]):
        arr = arr[:-1]
    n_distinct = len(np.unique(arr, axis=0))
    if n_distinct < 3:
        raise InvalidRegionError(
            f"{what} needs at least 3 distinct vertices, got {n_distinct}"
        )
    return arr


def _short(obj: Any, limit: int = 60) -> str:
    text = repr(obj)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _ring_coords(ring: Any) -> FloatArray:
    """Coordinates of a shapely ring without the closing point, shape (n, 2)."""
    return np.asarray(ring.coords, dtype=float)[:-1, :2]


def _is_convex(vertices: FloatArray) -> bool:
    """True iff the simple polygon with these CCW vertices is convex (collinear runs allowed).

    Translation-invariant: the turn at each vertex, ``cross(d1, d2)`` of its two edges, may be
    negative by at most ``1e-12 |d1| |d2|`` (a relative turn of 1e-12 rad) plus the rounding
    the inputs themselves carry (half an ulp of the largest coordinate per coordinate, which
    moves the cross product by at most ``2 ulp (|d1| + |d2|)``). The coordinates are centred
    first. The previous tolerance grew with the square of the absolute coordinates: a 10 m
    square with a 1 cm notch was "convex" at offset 5e6.

    Examples
    --------
    >>> notch = np.array([[0, 0], [4.9, 0], [5, 0.01], [5.1, 0], [10, 0], [10, 10], [0, 10]])
    >>> _is_convex(notch + 5e6), _is_convex(np.array([[0, 0], [10, 0], [10, 10], [0, 10.0]]))
    (False, True)
    """
    v = vertices - vertices.mean(axis=0)
    d1 = np.roll(v, -1, axis=0) - v
    d2 = np.roll(d1, -1, axis=0)
    cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    len1, len2 = np.hypot(d1[:, 0], d1[:, 1]), np.hypot(d2[:, 0], d2[:, 1])
    ulp = float(np.spacing(np.max(np.abs(vertices))))
    return bool(np.all(cross >= -(1e-12 * len1 * len2 + 4.0 * ulp * (len1 + len2))))


@dataclass(frozen=True, slots=True, eq=False)
class Region:
    """A closed polygonal region Ω to cover (exterior CCW, holes CW).

    Build it with one of the constructors; the plain constructor takes a shapely ``Polygon`` and
    validates it.

    Parameters
    ----------
    polygon : shapely.geometry.Polygon
        A valid polygon with positive area and finite coordinates [m]. It is re-oriented
        (exterior counter-clockwise, holes clockwise).

    Attributes
    ----------
    vertices : (n, 2) ndarray
        Exterior vertices [m], counter-clockwise, without the closing point.
    holes : tuple of (n_i, 2) ndarray
        Hole vertices [m], clockwise, without the closing point.

    Examples
    --------
    >>> sq = Region.from_vertices([[0, 0], [2, 0], [2, 1], [0, 1]])
    >>> sq.area, sq.is_convex
    (2.0, True)
    >>> sq.distance_to_boundary([[1.0, 0.5], [3.0, 0.5]]).tolist()
    [0.5, 1.0]
    >>> sq.contains([[2.0, 1.0], [2.1, 1.0]]).tolist()  # closed set
    [True, False]
    """

    polygon: Polygon
    vertices: FloatArray = field(init=False, repr=False)
    holes: tuple[FloatArray, ...] = field(init=False, repr=False)
    is_convex: bool = field(init=False)
    _boundary: Any = field(init=False, repr=False)

    def __post_init__(self) -> None:
        poly = self.polygon
        if not isinstance(poly, Polygon):
            kind = getattr(poly, "geom_type", type(poly).__name__)
            raise InvalidRegionError(f"a region must be a Polygon, got {kind}")
        if poly.is_empty:
            raise InvalidRegionError("the region is empty: expected a polygon with area > 0")
        coords = shapely.get_coordinates(poly)
        if not np.all(np.isfinite(coords)):
            raise InvalidRegionError("the region has non-finite coordinates")
        biggest = float(np.max(np.abs(coords)))
        if biggest > MAX_COORDINATE:
            raise InvalidRegionError(
                f"the region has a coordinate of magnitude {biggest:.3g} m: expected at most "
                f"MAX_COORDINATE = {MAX_COORDINATE:g} m (areas would overflow a float)"
            )
        shell = np.asarray(poly.exterior.coords, dtype=float)
        centred = shell - shell.mean(axis=0)
        scale = float(np.max(np.abs(centred))) or 1.0
        if np.linalg.svd(centred / scale, compute_uv=False)[-1] <= 1e-12:
            raise InvalidRegionError(
                "the region has zero area (all exterior vertices are collinear): expected a "
                "polygon with area > 0"
            )
        if not poly.is_valid:
            raise InvalidRegionError(
                f"the region is not a valid polygon (self-intersecting or overlapping rings): "
                f"{explain_validity(poly)}"
            )
        if not poly.area > 0.0:
            raise InvalidRegionError("the region has zero area: expected a polygon with area > 0")
        poly = orient(poly, sign=1.0)
        shapely.prepare(poly)
        vertices = _ring_coords(poly.exterior)
        holes = tuple(_ring_coords(r) for r in poly.interiors)
        object.__setattr__(self, "polygon", poly)
        object.__setattr__(self, "vertices", vertices)
        object.__setattr__(self, "holes", holes)
        object.__setattr__(self, "is_convex", not holes and _is_convex(vertices))
        boundary = poly.boundary
        shapely.prepare(boundary)
        object.__setattr__(self, "_boundary", boundary)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_vertices(
        cls, vertices: ArrayLike, holes: Sequence[ArrayLike] | None = None
    ) -> Region:
        """Build a region from an exterior vertex list and optional hole vertex lists.

        Parameters
        ----------
        vertices : (n, 2) array_like
            Exterior vertices [m] in order (either orientation; a closing point is optional).
        holes : sequence of (n_i, 2) array_like, optional
            Interior rings [m].

        Raises
        ------
        InvalidRegionError
            Empty, fewer than 3 distinct vertices, non-finite, zero area or self-intersecting.
        """
        shell = _as_ring(vertices, "region polygon")
        rings = [_as_ring(h, f"hole {i + 1}") for i, h in enumerate(holes or ())]
        return cls(Polygon(shell, rings))

    @classmethod
    def from_wkt(cls, text: str) -> Region:
        """Build a region from WKT text holding one ``POLYGON`` (holes allowed).

        Raises
        ------
        InvalidRegionError
            The text is not WKT, or holds another geometry type.
        """
        try:
            geom = shapely.from_wkt(text.strip())
        except Exception as exc:  # shapely raises GEOSException for bad WKT
            raise InvalidRegionError(f"cannot parse WKT: {' '.join(str(exc).split())}") from exc
        if geom is None:
            raise InvalidRegionError("cannot parse WKT: empty text")
        if isinstance(geom, MultiPolygon):
            raise InvalidRegionError(
                f"WKT holds a MultiPolygon with {len(geom.geoms)} parts: expected one POLYGON "
                "(cover each part separately with parts='each')"
            )
        if not isinstance(geom, Polygon):
            raise InvalidRegionError(f"WKT must hold a POLYGON, got {geom.geom_type}")
        return cls._from_shapely(geom)

    @classmethod
    def from_geojson(cls, obj: Any) -> Region:
        """Build a region from GeoJSON: a Polygon geometry, a Feature or a FeatureCollection.

        Parameters
        ----------
        obj : dict, str or path-like
            A parsed GeoJSON object, or the path of a ``.geojson``/``.json`` file. A
            FeatureCollection must hold exactly one feature, with a Polygon geometry (interior
            rings are holes).

        Raises
        ------
        InvalidRegionError
            Wrong geometry type (MultiPolygon included: use :func:`load_regions` with
            ``parts="each"``), malformed coordinates, or an invalid polygon.
        """
        regions = _regions_from_geojson(obj, parts="single")
        return regions[0]

    @classmethod
    def from_curve(cls, points: ArrayLike, tolerance: float = 0.0) -> Region:
        """Build a region bounded by an arbitrary closed curve given as a dense point sequence.

        The seed paper (Sec. III-A.2, its reference [7]) chain-codes the curve on a fine grid
        before taking its convex hull. We use the samples directly: the region is the polygon
        through the points in order, optionally simplified by Douglas-Peucker within
        ``tolerance`` [m] (topology preserved, so the simplified boundary stays within
        ``tolerance`` of the sampled curve). The minimum-area rectangle depends on the convex
        hull only, which the samples determine exactly.

        Parameters
        ----------
        points : (n, 2) array_like
            Samples of the closed curve [m], in order along the curve.
        tolerance : float
            Simplification tolerance [m], ``>= 0`` (0 keeps every sample).

        Examples
        --------
        >>> t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
        >>> disk = Region.from_curve(np.c_[np.cos(t), np.sin(t)], tolerance=1e-3)
        >>> round(disk.area, 2), len(disk.vertices) < 400
        (3.14, True)
        """
        if not (math.isfinite(tolerance) and tolerance >= 0.0):
            raise InvalidRegionError(f"curve tolerance must be finite and >= 0, got {tolerance!r}")
        ring = _as_ring(points, "closed curve")
        poly = Polygon(ring)
        if not poly.is_valid:
            raise InvalidRegionError(
                f"the closed curve crosses itself: {explain_validity(poly)}"
            )
        if tolerance > 0.0:
            poly = poly.simplify(tolerance, preserve_topology=True)
        return cls._from_shapely(poly)

    @classmethod
    def _from_shapely(cls, geom: Polygon) -> Region:
        shell = _as_ring(_ring_coords(geom.exterior), "region polygon")
        rings = [_as_ring(_ring_coords(r), f"hole {i + 1}") for i, r in enumerate(geom.interiors)]
        return cls(Polygon(shell, rings))

    # ------------------------------------------------------------------ queries
    @property
    def area(self) -> float:
        """Area of Ω [m²] (holes excluded)."""
        return float(self.polygon.area)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """Axis-aligned bounds ``(xmin, ymin, xmax, ymax)`` [m]."""
        return tuple(float(b) for b in self.polygon.bounds)  # type: ignore[return-value]

    @property
    def boundary_segments(self) -> FloatArray:
        """Every boundary edge (exterior and holes) as an (E, 2, 2) array of endpoints [m]."""
        segs = []
        for ring in (self.vertices, *self.holes):
            segs.append(np.stack([ring, np.roll(ring, -1, axis=0)], axis=1))
        return np.concatenate(segs, axis=0)

    @property
    def all_vertices(self) -> FloatArray:
        """Exterior and hole vertices stacked, shape (V, 2) [m]."""
        return np.concatenate([self.vertices, *self.holes], axis=0)

    def distance_to_boundary(self, points: ArrayLike) -> FloatArray:
        """Euclidean distance [m] from each point to ∂Ω (exterior ring and holes).

        Parameters
        ----------
        points : (k, 2) array_like
            Query points [m].

        Returns
        -------
        (k,) ndarray
            Distances [m], exact up to floating point, for points inside or outside Ω.

        Notes
        -----
        For a boundary of at most :data:`NUMPY_DISTANCE_MAX_SEGMENTS` edges the distances are
        computed by :func:`segment_distances` in numpy (no shapely point objects; 10^6 points
        and 8 edges take about 0.1 s instead of 0.8 s). That function evaluates GEOS's own
        point-to-segment formula operation by operation, so the result is bit-for-bit the value
        ``shapely.distance`` returns (checked in ``tests/cover/test_region.py``); larger boundaries
        use ``shapely.distance`` (its indexed search is faster there).
        """
        pts = _points(points)
        segs = self.boundary_segments
        if len(segs) <= NUMPY_DISTANCE_MAX_SEGMENTS:
            return segment_distances(pts, segs)
        return shapely.distance(self._boundary, shapely.points(pts))

    def distance(self, points: ArrayLike) -> FloatArray:
        """Distance [m] from each point to Ω (0 inside Ω), shape (k,)."""
        pts = _points(points)
        return shapely.distance(self.polygon, shapely.points(pts))

    def contains(self, points: ArrayLike) -> np.ndarray:
        """Whether each point lies in the closed region Ω (boundary included), shape (k,)."""
        pts = _points(points)
        return shapely.intersects_xy(self.polygon, pts[:, 0], pts[:, 1])

    def nearest_points(self, points: ArrayLike) -> FloatArray:
        """The nearest point of Ω to each query point [m], shape (k, 2) (itself if inside).

        A projected point that rounding leaves just outside Ω (GEOS computes the foot of the
        perpendicular in floating point) is repaired: within 1e-9 of the region's size of a
        vertex of ∂Ω it becomes that vertex (a vertex belongs to the closed region exactly);
        otherwise it is nudged along the inward normal of the boundary edges within that
        distance (summed, so near a vertex it moves along the bisector: one edge's normal can
        lead out through the other edge at an acute corner), by at most 1e-9 of the size.
        Every returned point satisfies :meth:`contains`; if a point cannot be repaired a
        ``RuntimeError`` says so rather than returning a point outside Ω.

        Examples
        --------
        >>> sq = Region.from_vertices([[0, 0], [2, 0], [2, 2], [0, 2]])
        >>> sq.nearest_points([[3.0, 1.0], [-1.0, -1.0], [1.0, 1.0]]).tolist()
        [[2.0, 1.0], [0.0, 0.0], [1.0, 1.0]]
        """
        pts = _points(points)
        out = pts.copy()
        outside = ~self.contains(pts)
        if not np.any(outside):
            return out
        lines = shapely.shortest_line(self.polygon, shapely.points(pts[outside]))
        out[outside] = shapely.get_coordinates(lines).reshape(-1, 2, 2)[:, 0, :]
        bad = np.nonzero(outside)[0]
        bad = bad[~self.contains(out[bad])]
        if not len(bad):
            return out
        x0, y0, x1, y1 = self.polygon.bounds
        size = max(x1 - x0, y1 - y0)
        tol = 1e-9 * size
        verts = self.all_vertices
        gap = np.hypot(*(out[bad][:, None, :] - verts[None, :, :]).transpose(2, 0, 1))
        j = np.argmin(gap, axis=1)
        snap = gap[np.arange(len(bad)), j] <= tol
        out[bad[snap]] = verts[j[snap]]
        bad = bad[~snap]
        if len(bad):
            # inward normals of the edges within tol (Ω lies to the left of every edge:
            # exterior counter-clockwise, holes clockwise)
            segs = self.boundary_segments
            e = segs[:, 1] - segs[:, 0]
            unit = np.stack([-e[:, 1], e[:, 0]], axis=1) / np.hypot(*e.T)[:, None]
            tree = shapely.STRtree(shapely.linestrings(segs))
            near = tree.nearest(shapely.points(out[bad]))
            normal = unit[near].copy()
            pi, si = tree.query(shapely.points(out[bad]), predicate="dwithin", distance=tol)
            summed = np.zeros_like(normal)
            np.add.at(summed, pi, unit[si])
            length = np.hypot(*summed.T)
            use = length > 1e-12
            normal[use] = summed[use] / length[use, None]
            base = out[bad].copy()
            step = 1e-15 * size
            while len(bad) and step <= tol:
                out[bad] = base + step * normal
                still = ~self.contains(out[bad])
                bad, base, normal = bad[still], base[still], normal[still]
                step *= 4.0
        if len(bad):
            raise RuntimeError(
                f"nearest_points: {len(bad)} projected point(s) stay outside the region after "
                f"repair, e.g. {pts[bad[0]].tolist()} -> {out[bad[0]].tolist()}"
            )
        return out


NUMPY_DISTANCE_MAX_SEGMENTS = 64
"""Boundaries with at most this many edges get numpy distances (:func:`segment_distances`)."""

_DISTANCE_CHUNK = 65536  # points per block: keeps the temporaries in cache


def segment_distances(points: ArrayLike, segments: ArrayLike) -> FloatArray:
    """Distance [m] from each point to the nearest of the segments, exactly as GEOS computes it.

    Per segment ``A -> B`` this is GEOS's ``Distance::pointToSegment`` written out in numpy
    with the same operations in the same order (IEEE double, no fused multiply-add), so the
    result equals ``shapely.distance`` bit for bit: with ``L2 = |B - A|^2``,
    ``r = ((p - A) . (B - A)) / L2``; ``|p - A|`` if ``r <= 0``, ``|p - B|`` if ``r >= 1``,
    else ``|((A_y - p_y)(B_x - A_x) - (A_x - p_x)(B_y - A_y)) / L2| sqrt(L2)``; a segment
    with ``A == B`` gives ``|p - A|``. The minimum over the segments is exact. Cost
    O(points x segments), in blocks of points.

    Parameters
    ----------
    points : (k, 2) array_like
        Query points [m].
    segments : (s, 2, 2) array_like
        Segments as endpoint pairs ``[[A_x, A_y], [B_x, B_y]]`` [m], oriented as in the
        geometry whose distance is wanted (the rounding depends on the direction).

    Returns
    -------
    (k,) ndarray
        Distances [m]; ``inf`` for every point when there are no segments.

    Examples
    --------
    >>> segment_distances([[0.5, 1.0], [2.0, 0.0], [-3.0, 4.0]], [[[0, 0], [1, 0]]]).tolist()
    [1.0, 1.0, 5.0]
    """
    pts = _points(points)
    segs = np.asarray(segments, dtype=float).reshape(-1, 2, 2)
    out = np.full(len(pts), np.inf)
    for lo in range(0, len(pts), _DISTANCE_CHUNK):
        px = pts[lo : lo + _DISTANCE_CHUNK, 0]
        py = pts[lo : lo + _DISTANCE_CHUNK, 1]
        best = out[lo : lo + _DISTANCE_CHUNK]
        for (ax, ay), (bx, by) in segs.tolist():
            ux, uy = px - ax, py - ay
            da = np.sqrt(ux * ux + uy * uy)
            dx, dy = bx - ax, by - ay
            len2 = dx * dx + dy * dy
            if len2 == 0.0:
                np.minimum(best, da, out=best)
                continue
            r = (ux * dx + uy * dy) / len2
            s = ((ay - py) * dx - (ax - px) * dy) / len2
            d = np.abs(s) * math.sqrt(len2)
            vx, vy = px - bx, py - by
            db = np.sqrt(vx * vx + vy * vy)
            d = np.where(r <= 0.0, da, np.where(r >= 1.0, db, d))
            np.minimum(best, d, out=best)
    return out


def _points(points: ArrayLike) -> FloatArray:
    pts = np.asarray(points, dtype=float)
    if pts.ndim == 1 and pts.shape == (2,):
        pts = pts[None, :]
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InvalidRegionError(f"points must have shape (k, 2), got {pts.shape}")
    return pts


# ---------------------------------------------------------------------- GeoJSON / files
def _read_text(path: Path) -> str:
    """The text of a region file, decoded as UTF-8 (RFC 7946, TOML 1.0; WKT is ASCII); a
    missing file, a directory, no permission or bytes that are not UTF-8 are
    InvalidRegionError errors naming the file."""
    from coverage_opt.fileio import read_text

    return read_text(path, "region file", error=InvalidRegionError)


def _polygon_from_geojson_coords(coords: Any, where: str) -> Polygon:
    if not isinstance(coords, list) or not coords:
        raise InvalidRegionError(
            f"{where}: Polygon coordinates must be a non-empty list of rings, got {_short(coords)}"
        )
    shell = _as_ring(_xy(coords[0]), f"{where} exterior ring")
    holes = [_as_ring(_xy(r), f"{where} hole {i + 1}") for i, r in enumerate(coords[1:])]
    return Polygon(shell, holes)


def _xy(ring: Any) -> Any:
    """GeoJSON positions without their altitude: ``[x, y, z, ...]`` -> ``[x, y]`` (RFC 7946).

    Anything that is not a list of positions with at least two elements is returned unchanged,
    for :func:`_as_ring` to report.
    """
    if isinstance(ring, list) and all(isinstance(p, list) and len(p) >= 2 for p in ring):
        return [p[:2] for p in ring]
    return ring


def _geometries(obj: Any) -> list[dict[str, Any]]:
    """The geometry objects of a GeoJSON document (geometry, Feature or FeatureCollection)."""
    if not isinstance(obj, dict) or "type" not in obj:
        raise InvalidRegionError(
            f"GeoJSON must be an object with a 'type' member, got {_short(obj)}"
        )
    kind = obj["type"]
    if kind == "FeatureCollection":
        feats = obj.get("features")
        if not isinstance(feats, list) or len(feats) != 1:
            n = len(feats) if isinstance(feats, list) else "no"
            raise InvalidRegionError(
                f"GeoJSON FeatureCollection must hold exactly one feature, got {n}"
            )
        return _geometries(feats[0])
    if kind == "Feature":
        geom = obj.get("geometry")
        if geom is None:
            raise InvalidRegionError("GeoJSON Feature has no geometry")
        return _geometries(geom)
    return [obj]


def _regions_from_geojson(obj: Any, parts: Parts) -> list[Region]:
    from coverage_opt.fileio import loads_json

    if isinstance(obj, str | Path) and not (isinstance(obj, str) and obj.lstrip().startswith("{")):
        path = Path(obj)
        text = _read_text(path)
        obj = loads_json(text, str(path), error=InvalidRegionError)
    elif isinstance(obj, str):
        obj = loads_json(obj, "GeoJSON text", error=InvalidRegionError)
    (geom,) = _geometries(obj)
    kind = geom.get("type")
    coords = geom.get("coordinates")
    if kind == "Polygon":
        return [Region._from_shapely(_polygon_from_geojson_coords(coords, "GeoJSON Polygon"))]
    if kind == "MultiPolygon":
        if not isinstance(coords, list) or not coords:
            raise InvalidRegionError("GeoJSON MultiPolygon has no polygons")
        if parts != "each":
            raise InvalidRegionError(
                f"GeoJSON MultiPolygon with {len(coords)} parts: the region is not connected; "
                "expected one Polygon (or ask to cover each part: parts='each' / --parts each)"
            )
        return [
            Region._from_shapely(_polygon_from_geojson_coords(c, f"MultiPolygon part {i + 1}"))
            for i, c in enumerate(coords)
        ]
    raise InvalidRegionError(f"GeoJSON geometry must be a Polygon, got {kind!r}")


def _regions_from_toml(path: Path) -> list[Region]:
    try:
        data = tomllib.loads(_read_text(path))
    except tomllib.TOMLDecodeError as exc:
        raise InvalidRegionError(f"{path}: not valid TOML ({exc})") from exc
    except RecursionError as exc:
        raise InvalidRegionError(f"{path}: TOML nested too deeply to read") from exc
    section = data.get("region")
    if not isinstance(section, dict) or "polygon" not in section:
        raise InvalidRegionError(
            f"{path}: expected a [region] table with polygon = [[x, y], ...], got keys "
            f"{sorted(data)}"
        )
    unknown = sorted(set(section) - {"polygon", "holes"})
    if unknown:
        raise InvalidRegionError(
            f"{path}: unknown key(s) in [region]: {unknown}; expected 'polygon' and 'holes'"
        )
    return [Region.from_vertices(section["polygon"], section.get("holes"))]


def load_regions(path: str | Path, parts: Parts = "single") -> list[Region]:
    """Load the region(s) in a file, dispatching on the extension.

    ``.geojson``/``.json`` (GeoJSON), ``.wkt`` (WKT text) and ``.toml`` (a ``[region]`` table
    with ``polygon = [[x, y], ...]`` and optional ``holes = [[[x, y], ...], ...]``).

    Parameters
    ----------
    path : str or Path
        The file.
    parts : {"single", "each"}
        ``"single"`` rejects multi-part regions; ``"each"`` returns one region per part.

    Returns
    -------
    list of Region
        One region unless ``parts="each"`` and the file holds a multi-part geometry.
    """
    if parts not in ("single", "each"):
        raise InvalidRegionError(f"parts must be 'single' or 'each', got {parts!r}")
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in (".geojson", ".json"):
        return _regions_from_geojson(path, parts)
    if suffix == ".wkt":
        text = _read_text(path)
        if parts == "each":
            try:
                geom = shapely.from_wkt(text.strip())
            except Exception as exc:
                raise InvalidRegionError(f"{path}: cannot parse WKT") from exc
            if isinstance(geom, MultiPolygon):
                return [Region._from_shapely(g) for g in geom.geoms]
        return [Region.from_wkt(text)]
    if suffix == ".toml":
        return _regions_from_toml(path)
    raise InvalidRegionError(
        f"unknown region file type {suffix!r} ({path}): expected .geojson, .json, .wkt or .toml"
    )


def load_region(path: str | Path) -> Region:
    """Load one region from a ``.geojson``/``.json``, ``.wkt`` or ``.toml`` file.

    See :func:`load_regions` for the formats.

    Raises
    ------
    InvalidRegionError
        Unknown extension, missing file, malformed content or a multi-part geometry.
    """
    return load_regions(path, parts="single")[0]
