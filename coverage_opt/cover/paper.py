"""Stage 1: cover a region with disks of radius R_c on a hexagonal pattern (seed Sec. III-A).

The seed paper's pattern (eq. (3)-(5), corrected per ERRATA): in the frame of the minimum-area
rectangle (origin at its lower-left corner, x along its width side), column ``l = 1..m`` of disks
is at ``x = 0.5 R_c + (l - 1) 1.5 R_c`` (the printed ``0.5`` is ``0.5 R_c``), odd columns at
``y = (k - 1) sqrt(3) R_c`` and even columns shifted up by ``sqrt(3)/2 R_c``, ``k = 1..n``, with
``n`` from eq. (4) and ``m`` from eq. (5) *exactly as printed* (the same ``n`` in every column).
Equivalently ``n = ceil(y_w / (sqrt(3) R_c) + 1/2)`` and ``m = ceil(x_w / (1.5 R_c) + 1/3)``.

The ``paper`` mode of :func:`~coverage_opt.cover.modes.cover_region` (:func:`cover_paper`, a
:class:`~coverage_opt.cover.disk_cover.DiskCover` with a checked
:class:`~coverage_opt.cover.certificate.CoverageCertificate`): Steps 1-4 of Sec. III-A.3:
rectangle, pattern, drop the centres outside Ω (switchable with ``drop_outside``), optional vertex
augmentation (:func:`augment_with_vertices`). Not always complete: the seed says so; the
certificate tells. The ``certified`` and ``min`` modes build on :func:`paper_pattern` and
:func:`paper_lattice`.

Covering the rectangle W itself (Theorem 1, :func:`cover_rectangle`) keeps all ``n m`` disks.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import NamedTuple

import numpy as np
from scipy.spatial import cKDTree
from shapely.geometry import box

from coverage_opt.cover.certificate import certify
from coverage_opt.cover.disk_cover import DiskCover
from coverage_opt.cover.geometry import OrientedRect
from coverage_opt.cover.lattice import (
    MAX_LATTICE_POINTS,
    NOT_ON_LATTICE,
    SQRT3,
    HexLattice,
    check_point_count,
    count_text,
)
from coverage_opt.cover.region import MAX_COORDINATE, Region
from coverage_opt.errors import InvalidParameterError
from coverage_opt.types import FloatArray, IntArray
from coverage_opt.validate import integer_at_least, positive

__all__ = [
    "COUNT_SLACK_CAP",
    "Pattern",
    "paper_counts",
    "paper_pattern",
    "trimmed_pattern",
    "paper_lattice",
    "cover_rectangle",
    "cover_paper",
    "augment_with_vertices",
]


# ---------------------------------------------------------------------- the paper's pattern
COUNT_SLACK_CAP = 1e-10
"""Largest slack of the eq. (4)/(5) comparisons, in units of the column spacing (see
:func:`paper_counts`)."""


def paper_counts(x_w: float, y_w: float, radius: float) -> tuple[int, int]:
    """Disks per column ``n`` (eq. (4)) and number of columns ``m`` (eq. (5)).

    ``I`` is the integer part and ``Re(x) = x - I(x)``:
    ``n = I(t) + 1`` if ``Re(t) <= 1/2`` else ``I(t) + 2`` with ``t = y_w / (sqrt(3) R_c)``;
    ``m = I(s) + 1`` if ``Re(s) <= 2/3`` else ``I(s) + 2`` with ``s = x_w / (1.5 R_c)``.
    Equivalently ``n`` and ``m`` are the smallest counts with ``t <= n - 1/2`` and
    ``s <= m - 1/3``: the widths the pattern covers.

    Slack (a documented decision): the comparisons are ``t <= n - 1/2 + sigma_t`` and
    ``s <= m - 1/3 + sigma_s`` with ``sigma = min(1e-12 max(1, q), 1e-10)`` for ``q = t, s``,
    evaluated in exact rational arithmetic on the given floats (``s = 2 x_w / (3 R_c)`` exactly;
    ``t`` through ``y_w^2 <= 3 R_c^2 (n - 1/2 + sigma_t)^2``). The slack makes an input that is
    a tie only up to its decimal representation (``x_w = 10 R_c``, ``R_c = 0.1``, ``x_w = 1``)
    count as the tie, instead of paying a whole column for the representation error. It is
    capped so that the pattern still covers W within the certificate's tolerance: the strip it
    may leave is at most ``1.5e-10 R_c`` wide (x) or ``sqrt(3) 1e-10 R_c`` high (y), which
    raises the coverage radius by at most ``0.75e-10 R_c`` resp. ``1e-10 R_c``, a tenth of
    :data:`~coverage_opt.cover.certificate.COMPLETE_RTOL`. (Before, the slack grew as ``1e-12 s``
    without cap and the comparison was in floating point: from ``s`` of about 2700 on, inputs
    just above a tie got one column fewer than the cover needs, 0.75e-8 R_c short at
    ``s = 20000``.)

    Examples
    --------
    >>> paper_counts(10.0, 10.0, 1.0)
    (7, 7)
    >>> paper_counts(1.0, 1.0, 1.0)
    (2, 1)
    """
    x_w, y_w = positive(x_w, "x_w", unit="m"), positive(y_w, "y_w", unit="m")
    radius = positive(radius, "radius", unit="m")
    if radius > MAX_COORDINATE:  # the centres lie ~R_c from the origin: coordinates too
        raise InvalidParameterError(
            f"R_c = {radius!r} m: expected at most MAX_COORDINATE = {MAX_COORDINATE:g} m (the "
            "disk centres would be beyond the coordinates a region may have)"
        )
    t = y_w / (SQRT3 * radius)
    s = x_w / (1.5 * radius)
    if not (math.isfinite(t) and math.isfinite(s)):
        raise InvalidParameterError(
            f"the rectangle {x_w!r} x {y_w!r} is too large for R_c = {radius!r}: the counts "
            "n, m overflow a float"
        )
    sig_t = Fraction(min(1e-12 * max(1.0, t), COUNT_SLACK_CAP))
    sig_s = Fraction(min(1e-12 * max(1.0, s), COUNT_SLACK_CAP))
    s_exact = 2 * Fraction(x_w) / (3 * Fraction(radius))
    m = max(1, math.ceil(s_exact + Fraction(1, 3) - sig_s))
    y2, r2 = Fraction(y_w) ** 2, 3 * Fraction(radius) ** 2

    def covers(k: int) -> bool:  # t <= k - 1/2 + sigma_t, exactly
        h = k - Fraction(1, 2) + sig_t
        return h > 0 and y2 <= r2 * h * h

    # start from the exact floor of t = sqrt(y2 / r2) (integer square root): the loops below
    # then take at most two steps, for any size (a float start is off by up to ulp(t), which
    # for t = 1e30 is 1e14 steps)
    q = y2 / r2
    n = max(1, math.isqrt(q.numerator * q.denominator) // q.denominator + 1)
    while n > 1 and covers(n - 1):
        n -= 1
    while not covers(n):
        n += 1
    return n, m


class Pattern(NamedTuple):
    """Disk centres of a rectangle pattern in the rectangle frame."""

    n: int
    """Disks per odd column (eq. (4))."""
    m: int
    """Columns (eq. (5))."""
    centers: FloatArray
    """(N, 2) centres [m], column by column, bottom to top."""
    lattice: IntArray
    """(N, 2) 1-based indices (l, k)."""


def paper_pattern(
    x_w: float, y_w: float, radius: float, *, max_points: int = MAX_LATTICE_POINTS
) -> Pattern:
    """All ``n m`` centres of the paper's pattern (eq. (3) corrected) for a rectangle.

    Parameters
    ----------
    x_w, y_w : float
        Rectangle sides along x and y [m].
    radius : float
        Disk radius R_c [m].
    max_points : int
        Largest ``n m`` allowed (:data:`~coverage_opt.cover.lattice.MAX_LATTICE_POINTS`);
        checked before allocating.

    Returns
    -------
    Pattern
        ``(n, m, centers, lattice)``; centres in the rectangle frame (origin at the lower-left
        corner), every column with ``n`` disks as printed.

    Examples
    --------
    >>> p = paper_pattern(3.0, 2.0, 1.0)
    >>> p.n, p.m, len(p.centers)
    (2, 3, 6)
    >>> p.centers[:3].round(4).tolist()
    [[0.5, 0.0], [0.5, 1.7321], [2.0, 0.866]]
    """
    n, m = paper_counts(x_w, y_w, radius)
    _check_pattern(n, m, x_w, y_w, radius, max_points)
    ll, kk = np.meshgrid(np.arange(1, m + 1), np.arange(1, n + 1), indexing="ij")
    lattice = np.stack([ll.ravel(), kk.ravel()], axis=1).astype(np.int64)
    centers = paper_lattice(radius).local_point(lattice) + np.array([0.5 * radius, 0.0])
    return Pattern(n, m, centers, lattice)


def trimmed_pattern(
    x_w: float, y_w: float, radius: float, *, max_points: int = MAX_LATTICE_POINTS
) -> Pattern:
    """The paper's pattern with even columns given their own count ``ceil(y_w / (sqrt(3) R_c))``.

    ERRATA, eq. (4)/(5): the shifted (even) columns need one disk fewer whenever
    ``Re(y_w / (sqrt(3) R_c)) > 1/2`` or is 0; the cover of W stays complete.

    Examples
    --------
    >>> p = trimmed_pattern(3.0, 2.8, 1.0)
    >>> p.n, p.m, len(p.centers)
    (3, 3, 8)
    """
    n, m = paper_counts(x_w, y_w, radius)
    _check_pattern(n, m, x_w, y_w, radius, max_points)
    n_even = max(1, math.ceil(y_w / (SQRT3 * radius)))
    lk = [(c, k) for c in range(1, m + 1) for k in range(1, (n if c % 2 else n_even) + 1)]
    lattice = np.asarray(lk, dtype=np.int64).reshape(-1, 2)
    centers = paper_lattice(radius).local_point(lattice) + np.array([0.5 * radius, 0.0])
    return Pattern(n, m, centers, lattice)


def _check_pattern(
    n: int, m: int, x_w: float, y_w: float, radius: float, max_points: int
) -> None:
    check_point_count(
        n * m, integer_at_least(max_points, "max_points", 1),
        f"the pattern of the {x_w:g} x {y_w:g} rectangle at R_c = {radius:g} "
        f"(n m = {count_text(n)} x {count_text(m)})",
    )


def paper_lattice(radius: float, rect: OrientedRect | None = None) -> HexLattice:
    """The lattice of eq. (3) in the rectangle frame, or in the world if ``rect`` is given."""
    if rect is None:
        return HexLattice((0.5 * radius, 0.0), 0.0, radius)
    origin = rect.to_world([[0.5 * radius, 0.0]])[0]
    return HexLattice((float(origin[0]), float(origin[1])), rect.angle, radius)


# ---------------------------------------------------------------------- rectangle (Theorem 1)
def cover_rectangle(
    x_w: float, y_w: float, radius: float, *, max_points: int = MAX_LATTICE_POINTS
) -> DiskCover:
    """Cover the rectangle W = [0, x_w] x [0, y_w] with the paper's pattern (Theorem 1).

    All ``n m`` disks are kept, including those whose centres lie just outside W; every centre
    lies in ``[R_c/2, x_w + R_c) x [0, y_w + sqrt(3) R_c)``.

    Parameters
    ----------
    x_w, y_w : float
        Rectangle sides [m].
    radius : float
        Disk radius R_c [m].
    max_points : int
        Largest ``n m`` allowed (:data:`~coverage_opt.cover.lattice.MAX_LATTICE_POINTS`).

    Examples
    --------
    >>> c = cover_rectangle(10.0, 10.0, 1.0)
    >>> c.n, c.m, c.count, c.complete
    (7, 7, 49, True)
    """
    x_w, y_w = positive(x_w, "x_w", unit="m"), positive(y_w, "y_w", unit="m")
    radius = positive(radius, "radius", unit="m")
    pattern = paper_pattern(x_w, y_w, radius, max_points=max_points)
    region = Region(box(0.0, 0.0, x_w, y_w))
    rect = OrientedRect((x_w / 2, y_w / 2), x_w, y_w, 0.0)
    cert = certify(region, pattern.centers, radius)
    return DiskCover(
        region, radius, pattern.centers, pattern.lattice, rect, "paper", cert,
        pattern.n, pattern.m, paper_lattice(radius, rect),
        {"drop_outside": False, "augment_vertices": False, "lattice_count": pattern.n * pattern.m},
    )


# ---------------------------------------------------------------------- regions: the paper mode
def cover_paper(
    region: Region,
    radius: float,
    rect: OrientedRect,
    drop_outside: bool,
    augment: bool,
    max_points: int,
) -> DiskCover:
    """The ``paper`` mode in the rectangle ``rect``: pattern, Step 4, vertex augmentation.

    Called by :func:`~coverage_opt.cover.modes.cover_region`, which validates the arguments and
    finds the rectangle (Step 1); see there for ``drop_outside`` and ``augment`` (its
    ``augment_vertices``).
    """
    pattern = paper_pattern(rect.width, rect.height, radius, max_points=max_points)
    centers = rect.to_world(pattern.centers)
    lattice = pattern.lattice
    if drop_outside:
        inside = region.contains(centers)
        centers, lattice = centers[inside], lattice[inside]
    added = 0
    if augment:
        centers, lattice, added = augment_with_vertices(region, centers, lattice, radius)
    cert = certify(region, centers, radius)
    info = {
        "drop_outside": drop_outside,
        "augment_vertices": augment,
        "lattice_count": pattern.n * pattern.m,
        "vertices_added": added,
    }
    return DiskCover(
        region, radius, centers, lattice, rect, "paper", cert, pattern.n, pattern.m,
        paper_lattice(radius, rect), info,
    )


def augment_with_vertices(
    region: Region, centers: FloatArray, lattice: IntArray, radius: float
) -> tuple[FloatArray, IntArray, int]:
    """The seed's optional step: add each vertex of Ω farther than R_c from the set A.

    Order: the vertices are visited as :attr:`Region.all_vertices` lists them (the exterior
    ring counter-clockwise from its first vertex, then each hole clockwise), and each is
    checked against the *current* set A, i.e. the given centres plus the vertices added before
    it: a vertex added to A counts for the vertices after it. A vertex is added iff its
    Euclidean distance to every point of A is ``> R_c``.

    Cost: O((N + V) log N) with k-d trees instead of O(V N): one query of all vertices against
    the centres (a vertex within R_c of a centre is never added), then, in order, each
    remaining vertex against the remaining vertices already added (pairs within R_c are found
    once with a k-d tree). The k-d trees only propose pairs (radius ``R_c (1 + 1e-9)``); the
    decision uses the same ``hypot`` distance as the direct rule, so the result is identical.

    Returns
    -------
    centers, lattice, added
        The augmented arrays (added vertices get lattice index ``(-1, -1)``) and how many were
        added.

    Examples
    --------
    >>> tri = Region.from_vertices([[0, 0], [3, 0], [0, 3]])
    >>> c, lk, added = augment_with_vertices(tri, np.array([[0.5, 0.5]]), np.ones((1, 2)), 1.0)
    >>> added, c.tolist(), lk[1:].tolist()
    (2, [[0.5, 0.5], [3.0, 0.0], [0.0, 3.0]], [[-1, -1], [-1, -1]])
    """
    base = np.asarray(centers, dtype=float).reshape(-1, 2)
    verts = region.all_vertices
    reach = radius * (1.0 + 1e-9)

    def within(points: FloatArray, v: FloatArray) -> bool:
        return bool(len(points)) and bool(np.min(np.hypot(*(points - v).T)) <= radius)

    free = np.ones(len(verts), dtype=bool)  # farther than R_c from every given centre
    if len(base):
        near = cKDTree(base).query_ball_point(verts, reach)
        for i, lst in enumerate(near):
            free[i] = not within(base[lst], verts[i])
    cand = np.nonzero(free)[0]
    chosen = np.zeros(len(cand), dtype=bool)
    if len(cand):
        pts = verts[cand]
        nb = cKDTree(pts).query_ball_point(pts, reach)
        for j in range(len(cand)):  # in order: earlier added vertices are in A
            earlier = [i for i in nb[j] if i < j and chosen[i]]
            chosen[j] = not within(pts[earlier], pts[j])
    extra_pts = verts[cand[chosen]]
    added = len(extra_pts)
    new_centers = np.concatenate([base, extra_pts]).reshape(-1, 2)
    extra = np.full((added, 2), NOT_ON_LATTICE, dtype=np.int64)
    new_lattice = np.concatenate([np.asarray(lattice, dtype=np.int64).reshape(-1, 2), extra])
    return new_centers, new_lattice, added
