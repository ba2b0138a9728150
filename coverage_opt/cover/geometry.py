"""Plane geometry for the cover stage: oriented rectangles and the minimum-area rectangle.

:func:`min_area_rectangle` is Step 1 of the seed paper's Sec. III-A.3 (the rectangle of
Sec. III-A.2, reference [7]): the minimum-area rectangle enclosing a point set has one side
collinear with an edge of the convex hull (Freeman & Shapira 1975), so it suffices to try every
hull edge direction (rotating calipers). The scan is vectorised over hull edges, with memory
linear in the number of hull vertices.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import ConvexHull, QhullError

from coverage_opt.errors import InvalidParameterError, InvalidRegionError
from coverage_opt.types import FloatArray
from coverage_opt.validate import finite

__all__ = ["OrientedRect", "min_area_rectangle", "convex_hull"]


_BLOCK = 1 << 15  # rows per matrix product in _blocked


def _blocked(pts: FloatArray, f: Callable[[FloatArray], FloatArray]) -> FloatArray:
    """``f(pts)`` for a row-wise ``f`` (a (k, 2) @ (2, 2) product), applied to blocks of rows.

    One product of 10^6 x 2 by 2 x 2 makes OpenBLAS start its threads, which took 0.5-0.6 s
    on the shared 2-core benchmark machine against 0.02-0.05 s for the same rows in blocks of
    32768 (single-threaded). Each output row depends on its input row only, and the blocks use
    the same kernel, so the result is the same (checked bit for bit in
    tests/cover/test_geometry.py).
    """
    if len(pts) <= _BLOCK:
        return f(pts)
    out = np.empty((len(pts), 2))
    for lo in range(0, len(pts), _BLOCK):
        out[lo : lo + _BLOCK] = f(pts[lo : lo + _BLOCK])
    return out


@dataclass(frozen=True, slots=True, eq=False)
class OrientedRect:
    """A rectangle of any orientation.

    Parameters
    ----------
    center : (float, float)
        Centre [m].
    width : float
        Side length along the direction ``angle`` [m] (the local x axis), ``> 0``.
    height : float
        Side length along ``angle + pi/2`` [m] (the local y axis), ``> 0``.
    angle : float
        Direction of the width side [rad].

    Notes
    -----
    The *local frame* (the paper's Step 2) has its origin at the lower-left corner
    ``center - R (width/2, height/2)`` and its x axis along the width side; in it the rectangle
    is ``[0, width] x [0, height]``.

    Examples
    --------
    >>> r = OrientedRect((1.0, 1.0), 2.0, 1.0, math.pi / 2)
    >>> r.corners().round(12).tolist()
    [[1.5, 0.0], [1.5, 2.0], [0.5, 2.0], [0.5, 0.0]]
    >>> r.to_local([[1.5, 0.0], [0.5, 2.0]]).round(12).tolist()
    [[0.0, 0.0], [2.0, 1.0]]
    """

    center: tuple[float, float]
    width: float
    height: float
    angle: float

    def __post_init__(self) -> None:
        cx, cy = (float(c) for c in self.center)
        object.__setattr__(self, "center", (cx, cy))
        for name, unit in (("width", "m"), ("height", "m"), ("angle", "rad")):
            value = finite(getattr(self, name), f"OrientedRect.{name}", unit=unit)
            object.__setattr__(self, name, value)
        if not (math.isfinite(cx) and math.isfinite(cy)):
            raise InvalidParameterError(f"OrientedRect.center must be finite, got {self.center}")
        if self.width <= 0 or self.height <= 0:
            raise InvalidParameterError(
                f"OrientedRect sides must be > 0, got width={self.width}, height={self.height}"
            )

    @property
    def area(self) -> float:
        """Area [m²]."""
        return self.width * self.height

    @property
    def rotation(self) -> FloatArray:
        """Rotation matrix (2, 2) from local to world axes."""
        c, s = math.cos(self.angle), math.sin(self.angle)
        return np.array([[c, -s], [s, c]])

    @property
    def origin(self) -> FloatArray:
        """World coordinates of the local origin (the lower-left corner) [m], shape (2,)."""
        return np.asarray(self.center) - self.rotation @ np.array([self.width, self.height]) / 2

    def to_world(self, points: ArrayLike) -> FloatArray:
        """Map local-frame points (k, 2) [m] to world coordinates (k, 2) [m].

        Computed as ``points @ R.T + origin`` in blocks of :data:`_BLOCK` rows (see
        :func:`_blocked`).
        """
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        rot_t, origin = self.rotation.T, self.origin
        return _blocked(pts, lambda blk: blk @ rot_t + origin)

    def to_local(self, points: ArrayLike) -> FloatArray:
        """Map world points (k, 2) [m] to the local frame (k, 2) [m] (in row blocks too)."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        rot, origin = self.rotation, self.origin
        return _blocked(pts, lambda blk: (blk - origin) @ rot)

    def corners(self) -> FloatArray:
        """The four corners [m], counter-clockwise from the local origin, shape (4, 2)."""
        w, h = self.width, self.height
        return self.to_world([[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]])

    def to_dict(self) -> dict[str, object]:
        """JSON-ready ``{"center", "width", "height", "angle"}`` ([m], [rad])."""
        return {
            "center": list(self.center),
            "width": self.width,
            "height": self.height,
            "angle": self.angle,
        }


def convex_hull(points: ArrayLike) -> FloatArray:
    """Vertices of the convex hull, counter-clockwise, shape (h, 2) with h >= 3.

    Raises
    ------
    InvalidRegionError
        Fewer than 3 points, non-finite points, or all points collinear (zero-area hull).
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3:
        raise InvalidRegionError(f"need at least 3 points of shape (k, 2), got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise InvalidRegionError("points must be finite")
    try:
        hull = ConvexHull(pts)
    except QhullError as exc:
        raise InvalidRegionError("the points are collinear: their hull has zero area") from exc
    return pts[hull.vertices]  # scipy returns 2-D hull vertices counter-clockwise


def _extreme(hull: FloatArray, dirs: FloatArray, sign: float) -> FloatArray:
    """``max_k sign * <hull[k], dirs[i]>`` for every direction ``i``, in O((h + e) log h).

    The vertex of a convex polygon that is extreme in direction ``d`` is the one whose normal
    cone holds ``d``: with the outward edge normals of the CCW hull at increasing angles
    ``phi_0 < phi_1 < ...`` (unwrapped), it is vertex ``k`` for ``phi_{k-1} < angle(d) <=
    phi_k``, found by binary search (rotating calipers without the h x e projection matrix,
    whose memory grew as the square of the vertex count: 3.6 GB for a 15,000-vertex circle).
    The two neighbours of the found vertex are compared too, so rounding in the angles cannot
    pick a vertex that is not extreme.
    """
    h = len(hull)
    e = np.roll(hull, -1, axis=0) - hull
    phi = np.unwrap(np.arctan2(e[:, 1], e[:, 0]) - np.pi / 2)  # outward normal of edge k
    d = sign * dirs
    ang = np.arctan2(d[:, 1], d[:, 0])
    ang = phi[0] + np.mod(ang - phi[0], 2 * np.pi)  # into [phi_0, phi_0 + 2 pi)
    k = np.searchsorted(phi, ang) % h
    best = np.full(len(d), -np.inf)
    for shift in (-1, 0, 1):
        idx = (k + shift) % h
        best = np.maximum(best, np.einsum("ij,ij->i", hull[idx], d))
    return best


def min_area_rectangle(points_or_region: object) -> OrientedRect:
    """Minimum-area rectangle enclosing a point set or a region, by rotating calipers.

    One side of the optimum is collinear with a convex-hull edge, so every hull edge direction is
    tried (vectorised); the extreme vertices along each direction are found by binary search
    over the hull's edge normals (:func:`_extreme`), so time is O(h log h) and memory O(h) for
    ``h`` hull vertices. The result is normalised so that ``width >= height`` (the local
    x axis runs along the longer side) and ``angle`` lies in ``(-pi/2, pi/2]``.

    Parameters
    ----------
    points_or_region : (k, 2) array_like or Region
        Points [m] (at least 3, not all collinear), or a :class:`~coverage_opt.cover.region.Region`
        (its exterior vertices are used; holes do not change the rectangle).

    Returns
    -------
    OrientedRect

    Examples
    --------
    >>> r = min_area_rectangle([[0, 0], [2, 2], [1, 3], [-1, 1]])
    >>> round(r.area, 12), round(r.width, 12), round(r.height, 12)
    (4.0, 2.828427124746, 1.414213562373)
    """
    verts: Any = getattr(points_or_region, "vertices", points_or_region)
    hull = convex_hull(verts)
    edges = np.roll(hull, -1, axis=0) - hull
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    ok = lengths > 0
    u = edges[ok] / lengths[ok, None]  # (e, 2) unit edge directions
    v = np.stack([-u[:, 1], u[:, 0]], axis=1)  # inward normals (the hull is CCW)
    umax, umin, vmax, vmin = (
        _extreme(hull, d, sign) for d, sign in ((u, 1.0), (u, -1.0), (v, 1.0), (v, -1.0))
    )
    umin, vmin = -umin, -vmin  # vmin: the edge itself (its lower end point, to rounding)
    areas = (umax - umin) * (vmax - vmin)
    best = int(np.argmin(areas))
    ub, vb = u[best], v[best]
    w, h = umax[best] - umin[best], vmax[best] - vmin[best]
    cu, cv = (umax[best] + umin[best]) / 2, (vmax[best] + vmin[best]) / 2
    center = cu * ub + cv * vb
    angle = math.atan2(ub[1], ub[0])
    if h > w:
        w, h = h, w
        angle += math.pi / 2
    # normalise to (-pi/2, pi/2]; a half-turn maps the rectangle onto itself
    while angle <= -math.pi / 2:
        angle += math.pi
    while angle > math.pi / 2:
        angle -= math.pi
    return OrientedRect((float(center[0]), float(center[1])), float(w), float(h), angle)
