"""Comparison tables of the cover modes (the experiments' cover stage and docs/cover.md).

:func:`example_regions` names convex and non-convex test regions; :func:`cover_comparison` runs
every mode (``paper``, ``paper+vertices``, ``certified``, ``min``) on them and reports count,
coverage radius and uncovered area; :func:`square_table` does the same on the unit square at the
best known n-disk radii :data:`SQUARE_RADII`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from coverage_opt.cover.disk_cover import DiskCover
from coverage_opt.cover.modes import cover_region
from coverage_opt.cover.region import Region
from coverage_opt.errors import InvalidParameterError
from coverage_opt.types import FloatArray

__all__ = ["example_regions", "cover_comparison", "SQUARE_RADII", "square_table"]


def example_regions() -> dict[str, Region]:
    """Named regions for the comparison tables (lengths in units of R_c = 1).

    Convex: a 10 x 6 rectangle, a thin triangle, a regular hexagon, an ellipse given as a dense
    closed curve. Non-convex: an L-shape, a rectangle with two holes, a star with a hole, and
    ``campus`` (an L-shaped block with two holes needing about 1000 disks at R_c = 1).
    """
    t = np.linspace(0.0, 2.0 * np.pi, 720, endpoint=False)
    ang = np.linspace(0.0, 2.0 * np.pi, 10, endpoint=False) + np.pi / 2
    rad = np.where(np.arange(10) % 2 == 0, 8.0, 4.0)
    k6 = np.arange(6) * np.pi / 3
    hexagon: FloatArray = 6.0 * np.c_[np.cos(k6), np.sin(k6)]
    return {
        "rectangle 10x6": Region.from_vertices([[0, 0], [10, 0], [10, 6], [0, 6]]),
        "triangle": Region.from_vertices([[0.0, 0.0], [9.0, 0.5], [4.0, 3.7]]),
        "hexagon": Region.from_vertices(hexagon),
        "ellipse (curve)": Region.from_curve(np.c_[7 * np.cos(t), 4 * np.sin(t)], 1e-3),
        "L-shape": Region.from_vertices([[0, 0], [10, 0], [10, 3], [3, 3], [3, 8], [0, 8]]),
        "two holes": Region.from_vertices(
            [[0, 0], [12, 0], [12, 9], [0, 9]],
            holes=[[[3, 3], [6, 3], [6, 6], [3, 6]], [[8, 2], [10, 2], [9, 7]]],
        ),
        "star with hole": Region.from_vertices(
            np.c_[rad * np.cos(ang), rad * np.sin(ang)],
            holes=[[[-1, -1], [1, -1], [1, 1], [-1, 1]]],
        ),
        "campus": Region.from_vertices(
            [[0, 0], [70, 0], [70, 25], [45, 25], [45, 45], [0, 45]],
            holes=[[[10, 10], [20, 10], [20, 18], [10, 18]], [[30, 30], [40, 32], [33, 40]]],
        ),
    }


def _summary(cover: DiskCover) -> dict[str, Any]:
    c = cover.certificate
    return {
        "count": cover.count,
        "coverage_radius": c.coverage_radius,
        "ratio": c.coverage_radius / cover.radius,
        "uncovered_area": c.uncovered_area,
        "complete": c.complete,
    }


def cover_comparison(
    regions: Mapping[str, Region], radius: float, *, min_options: Mapping[str, Any] | None = None
) -> list[dict[str, Any]]:
    """Count, coverage radius and uncovered area of every mode on named regions.

    Modes: ``paper`` (centres inside), ``paper+vertices`` (with vertex augmentation),
    ``certified`` and ``min``.

    Returns
    -------
    list of dict
        One row per region: ``region``, ``convex``, ``holes``, ``area``, ``radius``, ``lattice``
        (n m of the rectangle) and, per mode, a dict ``{count, coverage_radius, ratio,
        uncovered_area, complete}`` under the mode's name, plus ``min_optimal`` and
        ``min_seconds``.
    """
    rows = []
    for name, region in regions.items():
        paper = cover_region(region, radius)
        aug = cover_region(region, radius, augment_vertices=True)
        cert = cover_region(region, radius, "certified")
        mn = cover_region(region, radius, "min", **dict(min_options or {}))
        rows.append({
            "region": name,
            "convex": region.is_convex,
            "holes": len(region.holes),
            "area": region.area,
            "radius": radius,
            "lattice": paper.n * paper.m,
            "paper": _summary(paper),
            "paper+vertices": _summary(aug),
            "certified": _summary(cert),
            "min": _summary(mn),
            "min_optimal": mn.info["optimal"],
            "min_seconds": mn.info["seconds"],
        })
    return rows


SQUARE_RADII: tuple[tuple[int, float, str], ...] = (
    (1, math.sqrt(2) / 2, "trivial"),
    (2, math.sqrt(5) / 4, "trivial"),
    (3, math.sqrt(65) / 16, "proved, Nagy 1974"),
    (4, math.sqrt(2) / 4, "proved, Nagy 1974"),
    (5, 0.326160584003987, "proved, Melissen 1997"),
    (6, 0.298727062236919, "found, Melissen 1997"),
    (7, 1 / (1 + math.sqrt(7)), "proved, Melissen 1997"),
    (8, 0.260300, "found, Melissen & Schuur 1997"),
    (9, 0.230637, "found, Nurmela & Ostergard 2000"),
    (10, 13 / (18 + 24 * math.sqrt(3)), "found, Tarnai & Gaspar 1995"),
    (11, 0.212516, "found, Melissen & Schuur 1997"),
    (12, 0.202276, "found, Nurmela & Ostergard 2000"),
)
"""Best known radii r(n) for covering the unit square with n equal disks (method notes §8,
sourced rows only: E. Friedman, "Circles Covering Squares"; n = 5, 6 from Nurmela & Ostergard;
digits of n = 8, 9, 11, 12 beyond Friedman's 3 decimals of s are unconfirmed)."""


def square_table(
    ns: Sequence[int] = tuple(range(1, 13)), *, min_options: Mapping[str, Any] | None = None
) -> list[dict[str, Any]]:
    """Disks each mode needs on the unit square at R_c = r(n), the best known n-disk radius.

    Returns
    -------
    list of dict
        ``n``, ``r`` (= r(n)), ``status`` (source), ``lattice`` (n m of the paper pattern in
        the square), and per mode ``paper``, ``paper+vertices``, ``certified``, ``min`` a dict
        ``{count, coverage_radius, ratio, uncovered_area, complete}``; ``min_optimal``.
    """
    unit = Region.from_vertices([[0, 0], [1, 0], [1, 1], [0, 1]])
    table = {n: (r, s) for n, r, s in SQUARE_RADII}
    rows = []
    for n in ns:
        if n not in table:
            raise InvalidParameterError(f"no sourced r(n) for n = {n}: expected 1..12")
        r, status = table[n]
        paper = cover_region(unit, r)
        mn = cover_region(unit, r, "min", **dict(min_options or {}))
        rows.append({
            "n": n,
            "r": r,
            "status": status,
            "lattice": paper.n * paper.m,
            "paper": _summary(paper),
            "paper+vertices": _summary(cover_region(unit, r, augment_vertices=True)),
            "certified": _summary(cover_region(unit, r, "certified")),
            "min": _summary(mn),
            "min_optimal": mn.info["optimal"],
        })
    return rows
