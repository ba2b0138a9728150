"""The Theorem 1 experiment: covering density of the paper's pattern on rectangles.

The seed's Theorem 1 claims the pattern of eq. (3)-(5) uses the minimum number of disks, with
the count of eq. (6) ``N = (2 sqrt(3) / 9) x_w y_w / R_c^2`` and density
``N pi R_c^2 / (x_w y_w) = 2 pi sqrt(3) / 9 = 1.2092`` (eq. (8)). Eq. (6) drops the integer
rounding of eq. (4)/(5), so the claim holds only asymptotically (Kershner 1939: the thinnest
covering density of the plane is 1.2092). :func:`density_table` measures the real density
``n m pi R_c^2 / (x_w y_w)`` over rectangle sizes and aspect ratios, and (for patterns up to
``check_limit`` disks) checks with the exact certificate that every pattern covers W.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from coverage_opt.cover.certificate import certify
from coverage_opt.cover.lattice import DENSITY_LIMIT, MAX_LATTICE_POINTS, SQRT3
from coverage_opt.cover.paper import paper_counts, paper_pattern, trimmed_pattern
from coverage_opt.errors import InvalidParameterError
from coverage_opt.validate import integer_at_least, positive

__all__ = ["DEFAULT_SIZES", "DEFAULT_ASPECTS", "density_row", "density_table"]

DEFAULT_SIZES: tuple[float, ...] = (1, 2, 3, 5, 10, 20, 50, 100, 200, 500, 1000)
"""Rectangle heights y_w in units of R_c."""

DEFAULT_ASPECTS: tuple[float, ...] = (1, 2, 4)
"""Aspect ratios x_w / y_w."""


def _check_rectangle(x_w: float, y_w: float, radius: float) -> None:
    """Raise unless the rectangle's area in units of R_c^2 is a finite float > 0."""
    radius = positive(radius, "radius", unit="m")
    x_w, y_w = float(x_w), float(y_w)
    area = (x_w / radius) * (y_w / radius)
    if not (math.isfinite(x_w) and math.isfinite(y_w) and math.isfinite(area) and area > 0.0):
        raise InvalidParameterError(
            f"the rectangle {x_w!r} x {y_w!r} m has an area of {area!r} R_c^2 for R_c = "
            f"{radius!r} m: expected a finite area > 0 in units of R_c^2 (a size or aspect too "
            "large or too small for floating point)"
        )


def density_row(
    x_w: float,
    y_w: float,
    radius: float,
    *,
    check: bool = True,
    max_points: int = MAX_LATTICE_POINTS,
) -> dict[str, Any]:
    """One row of the density table for the rectangle ``x_w`` x ``y_w``.

    Parameters
    ----------
    x_w, y_w : float
        Rectangle sides [m].
    radius : float
        Disk radius R_c [m].
    check : bool
        Certify that the ``n m`` disks cover W (exact coverage radius).
    max_points : int
        Largest ``n m`` that may be certified
        (:data:`~coverage_opt.cover.lattice.MAX_LATTICE_POINTS`);
        a larger check raises :class:`~coverage_opt.errors.InvalidParameterError`. The counts
        themselves need no allocation.

    Returns
    -------
    dict
        ``x_w, y_w, radius`` [m], ``n, m, count`` (= n m), ``count_eq6`` (eq. (6) without
        rounding), ``density`` (= count pi R_c^2 / (x_w y_w)), ``density_limit`` (1.2092),
        ``excess`` (density / limit - 1), ``count_trimmed`` and ``density_trimmed`` (even
        columns with their own count), ``coverage_radius`` and ``complete`` (``None`` unless
        checked).

    Examples
    --------
    >>> row = density_row(1000.0, 1000.0, 1.0, check=False)
    >>> row["n"], row["m"], row["count"], round(row["density"], 4), row["excess"] < 0.005
    (578, 667, 385526, 1.2112, True)
    """
    _check_rectangle(x_w, y_w, radius)
    n, m = paper_counts(x_w, y_w, radius)
    count = n * m
    # in units of R_c (every factor finite and > 0 by _check_rectangle), so that neither the
    # area nor the count (an exact int, possibly beyond a float) has to be a float itself
    a, b = x_w / radius, y_w / radius
    n_even = max(1, math.ceil(y_w / (SQRT3 * radius)))
    count_trimmed = (m + 1) // 2 * n + m // 2 * n_even
    density = (n / b) * (m / a) * math.pi
    row: dict[str, Any] = {
        "x_w": x_w,
        "y_w": y_w,
        "radius": radius,
        "n": n,
        "m": m,
        "count": count,
        "count_eq6": 2.0 * SQRT3 / 9.0 * a * b,
        "density": density,
        "density_limit": DENSITY_LIMIT,
        "excess": density / DENSITY_LIMIT - 1.0,
        "count_trimmed": count_trimmed,
        "density_trimmed": ((m + 1) // 2 * n / b + m // 2 * n_even / b) / a * math.pi,
        "coverage_radius": None,
        "complete": None,
    }
    if check:
        from shapely.geometry import box

        w = box(0.0, 0.0, x_w, y_w)
        full = paper_pattern(x_w, y_w, radius, max_points=max_points)
        cert = certify(w, full.centers, radius, area=False)
        part = trimmed_pattern(x_w, y_w, radius, max_points=max_points)
        trimmed = certify(w, part.centers, radius, area=False)
        row["coverage_radius"] = cert.coverage_radius
        row["complete"] = cert.complete and trimmed.complete
    return row


def density_table(
    sizes: Sequence[float] = DEFAULT_SIZES,
    aspects: Sequence[float] = DEFAULT_ASPECTS,
    radius: float = 1.0,
    *,
    check_limit: int = 20000,
    max_points: int = MAX_LATTICE_POINTS,
) -> list[dict[str, Any]]:
    """Density of the paper's pattern over rectangle sizes and aspect ratios.

    Parameters
    ----------
    sizes : sequence of float
        Heights ``y_w`` in units of R_c (``> 0``).
    aspects : sequence of float
        Ratios ``x_w / y_w`` (``> 0``).
    radius : float
        Disk radius R_c [m].
    check_limit : int
        Certify coverage of W for the patterns with at most this many disks (0: never). A
        pattern to certify with more than ``max_points`` disks raises
        :class:`~coverage_opt.errors.InvalidParameterError`.
    max_points : int
        See :func:`density_row`.

    Returns
    -------
    list of dict
        One :func:`density_row` per (aspect, size), sizes ascending within each aspect.
    """
    radius = positive(radius, "radius", unit="m")
    check_limit = integer_at_least(check_limit, "check_limit", 0, note="0: never certify")
    for name, seq in (("sizes", sizes), ("aspects", aspects)):
        if not seq or any(not (math.isfinite(float(v)) and float(v) > 0) for v in seq):
            raise InvalidParameterError(f"{name} must be non-empty and > 0, got {list(seq)}")
    for aspect in aspects:
        for size in sizes:
            _check_rectangle(float(aspect) * float(size) * radius, float(size) * radius, radius)
    rows = []
    for aspect in aspects:
        for size in sorted(sizes):
            y_w = float(size) * radius
            x_w = float(aspect) * y_w
            n, m = paper_counts(x_w, y_w, radius)
            rows.append(
                density_row(x_w, y_w, radius, check=n * m <= check_limit, max_points=max_points)
            )
    return rows
