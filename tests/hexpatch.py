"""Test oracle: an independent hexagonal patch generator standing in for the cover stage.

Builds the eq. (3) pattern (corrected: first column at 0.5 R_c) in the axis-aligned bounding box
of a polygon and keeps the centres the polygon covers, with lattice indices (l, k) 1-based.
It shares no code with coverage_opt.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely


@dataclass(frozen=True)
class FakeRegion:
    polygon: Any
    is_convex: bool

    def distance_to_boundary(self, points):
        return shapely.distance(self.polygon.boundary, shapely.points(np.asarray(points)))

    def contains(self, points):
        return shapely.covers(self.polygon, shapely.points(np.asarray(points)))


@dataclass(frozen=True)
class FakeCover:
    region: FakeRegion
    radius: float
    centers: np.ndarray
    lattice: np.ndarray
    mode: str = "paper"
    rect: Any = None


def hex_patch(polygon, radius, extra=None, shuffle_seed=None):
    """Lattice centres inside ``polygon`` (plus optional off-lattice ``extra`` points)."""
    x0, y0, x1, y1 = polygon.bounds
    s = math.sqrt(3.0) * radius
    m = int(math.ceil((x1 - x0) / (1.5 * radius))) + 2
    n = int(math.ceil((y1 - y0) / s)) + 2
    pts, lat = [], []
    for col in range(1, m + 1):
        for k in range(1, n + 1):
            x = x0 + 0.5 * radius + (col - 1) * 1.5 * radius
            y = y0 + (k - 1) * s + (s / 2 if col % 2 == 0 else 0.0)
            pts.append((x, y))
            lat.append((col, k))
    pts = np.array(pts)
    lat = np.array(lat)
    keep = shapely.covers(polygon, shapely.points(pts))
    pts, lat = pts[keep], lat[keep]
    if extra is not None:
        extra = np.asarray(extra, dtype=float)
        pts = np.vstack([pts, extra])
        lat = np.vstack([lat, -np.ones((len(extra), 2), dtype=int)])
    if shuffle_seed is not None:
        perm = np.random.default_rng(shuffle_seed).permutation(len(pts))
        pts, lat = pts[perm], lat[perm]
    return pts, lat


def fake_cover(polygon, radius, convex=None, **kw):
    pts, lat = hex_patch(polygon, radius, **kw)
    if convex is None:
        convex = bool(abs(polygon.convex_hull.area - polygon.area) <= 1e-12 * polygon.area)
    return FakeCover(FakeRegion(polygon, convex), radius, pts, lat)
