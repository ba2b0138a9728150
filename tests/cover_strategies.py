"""Hypothesis strategies and helpers shared by the cover-stage tests: random polygons."""

from __future__ import annotations

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st
from shapely.geometry import Polygon

from coverage_opt.cover.region import Region


def _convex(rng: np.random.Generator, n: int, scale: float, aspect: float) -> np.ndarray:
    from scipy.spatial import ConvexHull

    pts = rng.uniform(-1, 1, size=(max(n, 3) + 3, 2)) * [scale * aspect, scale]
    return pts[ConvexHull(pts).vertices]


def _star(rng: np.random.Generator, n: int, scale: float) -> np.ndarray:
    ang = np.sort(rng.uniform(0, 2 * np.pi - 2e-3, size=max(n, 5)))
    ang += np.linspace(0, 1e-3, len(ang))  # strictly increasing, no wrap-around
    rad = scale * rng.uniform(0.35, 1.0, size=len(ang))
    return np.c_[rad * np.cos(ang), rad * np.sin(ang)]


@st.composite
def regions(
    draw: st.DrawFn,
    *,
    convex: bool | None = None,
    holes: bool | None = None,
    scale: tuple[float, float] = (2.0, 6.0),
) -> Region:
    """A random region: convex hull, or star-shaped (non-convex), optionally with a hole."""
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    s = draw(st.floats(*scale))
    is_convex = draw(st.booleans()) if convex is None else convex
    n = draw(st.integers(3, 12))
    if is_convex:
        shell = _convex(rng, n, s, draw(st.floats(0.3, 3.0)))
    else:
        shell = _star(rng, n + 3, s)
    with_hole = draw(st.booleans()) if holes is None else holes
    poly = Polygon(shell)
    if with_hole:
        inner = poly.buffer(-0.25 * s)
        if not inner.is_empty and inner.geom_type == "Polygon" and inner.area > 0.05 * s * s:
            c = np.asarray(inner.representative_point().coords[0])
            r = 0.3 * np.sqrt(inner.area / np.pi)
            hole = _convex(rng, 6, r, 1.0) + c
            hp = Polygon(hole)
            if inner.contains(hp):
                poly = Polygon(shell, [hole])
    assume(poly.is_valid and poly.area > 1e-3 * s * s)
    return Region(poly)


def dense_samples(region: Region, h: float) -> np.ndarray:
    """Grid points of spacing ``h`` inside the region plus boundary points at spacing ``h``.

    Every point of the region is within ``(1/sqrt(2) + 1/2) h`` of a sample.
    """
    import shapely

    x0, y0, x1, y1 = region.bounds
    xs = np.arange(x0, x1 + h, h)
    ys = np.arange(y0, y1 + h, h)
    gx, gy = np.meshgrid(xs, ys)
    grid = np.c_[gx.ravel(), gy.ravel()]
    grid = grid[region.contains(grid)]
    bnd = []
    for ring in shapely.get_rings(region.polygon):
        length = ring.length
        t = np.linspace(0, length, max(int(np.ceil(length / h)) + 1, 4))
        bnd.append(shapely.get_coordinates(shapely.line_interpolate_point(ring, t)))
    return np.concatenate([grid, *bnd, region.all_vertices])


def sampled_radius(region: Region, centers: np.ndarray, h: float) -> float:
    """Largest nearest-centre distance over :func:`dense_samples` (a lower bound)."""
    from scipy.spatial import cKDTree

    d, _ = cKDTree(centers).query(dense_samples(region, h))
    return float(d.max())
