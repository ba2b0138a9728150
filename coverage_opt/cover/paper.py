"""Stage 1: cover a region with disks of radius R_c on a hexagonal pattern (seed Sec. III-A).

The seed paper's pattern (eq. (3)-(5), corrected per ERRATA): in the frame of the minimum-area
rectangle (origin at its lower-left corner, x along its width side), column ``l = 1..m`` of disks
is at ``x = 0.5 R_c + (l - 1) 1.5 R_c`` (the printed ``0.5`` is ``0.5 R_c``), odd columns at
``y = (k - 1) sqrt(3) R_c`` and even columns shifted up by ``sqrt(3)/2 R_c``, ``k = 1..n``, with
``n`` from eq. (4) and ``m`` from eq. (5) *exactly as printed* (the same ``n`` in every column).
Equivalently ``n = ceil(y_w / (sqrt(3) R_c) + 1/2)`` and ``m = ceil(x_w / (1.5 R_c) + 1/3)``.

Modes of :func:`cover_region` (each returns a :class:`DiskCover` with a checked
:class:`~coverage_opt.cover.certificate.CoverageCertificate`):

``paper``
    Steps 1-4 of Sec. III-A.3: rectangle, pattern, drop the centres outside Ω (switchable with
    ``drop_outside``), optional vertex augmentation (``augment_vertices``). Not always complete:
    the seed says so; the certificate tells.
``certified``, ``min``
    Complete by construction and by certificate (issue 3): see :func:`cover_region`.

Covering the rectangle W itself (Theorem 1, :func:`cover_rectangle`) keeps all ``n m`` disks.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree
from shapely.geometry import box

from coverage_opt.cover.certificate import CoverageCertificate, certify
from coverage_opt.cover.geometry import OrientedRect, min_area_rectangle
from coverage_opt.cover.region import Region
from coverage_opt.errors import InvalidParameterError
from coverage_opt.types import FloatArray, IntArray
from coverage_opt.validate import integer_at_least, positive

__all__ = [
    "SQRT3",
    "DENSITY_LIMIT",
    "MAX_LATTICE_POINTS",
    "COUNT_SLACK_CAP",
    "check_point_count",
    "MODES",
    "HexLattice",
    "Pattern",
    "DiskCover",
    "paper_counts",
    "paper_pattern",
    "trimmed_pattern",
    "cover_rectangle",
    "cover_region",
    "lattice_neighbors",
]

SQRT3 = math.sqrt(3.0)
DENSITY_LIMIT = 2.0 * math.pi * SQRT3 / 9.0
"""Kershner's thinnest covering density 2 pi sqrt(3) / 9 = 1.2092 (eq. (8))."""

MODES: tuple[str, ...] = ("paper", "certified", "min")
"""The cover modes of :func:`cover_region` (the CLI's ``cover --mode`` and ``patrol --cover``)."""
MODE_SUMMARY: dict[str, str] = {
    "paper": "the seed's pattern, Steps 1-4; may be incomplete",
    "certified": "complete, centres moved into the region, pruned",
    "min": "complete, fewest disks we can prove over its candidates",
}
"""One-line description of each mode in :data:`MODES` (CLI help)."""
Mode = Literal["paper", "certified", "min"]
MAX_LATTICE_POINTS = 10_000_000
"""Default maximum number of points a cover may allocate (``max_points`` keyword).

Counted before any array is allocated: the ``n m`` lattice points of the paper's pattern (paper
and certified modes, the density check), the lattice points of each orientation/offset tried by
``min`` and its witness grids. Larger requests raise
:class:`~coverage_opt.errors.InvalidParameterError` naming both sizes (CLI: exit 2) instead of
dying with a MemoryError, a numpy size error or an hours-long run. Measured on the development
machine: certifying 1.54e6 disks takes 64 s and 2.0 GB peak memory, so 1e7 points mean about
7 minutes and 13 GB; pass a larger ``max_points`` if the machine has the memory.
"""
NOT_ON_LATTICE = -1
"""Lattice index of a centre that is not a lattice point (vertex augmentation, moved centre)."""


def check_point_count(count: int, max_points: int, what: str) -> None:
    """Raise if ``count`` points (of ``what``) exceed ``max_points``, before allocating them.

    Examples
    --------
    >>> check_point_count(10, 100, "the pattern")
    >>> check_point_count(10**12, 100, "the pattern")
    Traceback (most recent call last):
    ...
    coverage_opt.errors.InvalidParameterError: the pattern needs 1000000000000 points: expected \
at most max_points = 100 (use a larger R_c, a smaller region or a larger max_points)
    """
    if count > max_points:
        raise InvalidParameterError(
            f"{what} needs {_count_text(count)} points: expected at most max_points = "
            f"{max_points} (use a larger R_c, a smaller region or a larger max_points)"
        )


def _count_text(count: int) -> str:
    """An integer in full, or in scientific notation beyond 15 digits."""
    return str(count) if count < 10**15 else f"{float(count):.3e}"


# ---------------------------------------------------------------------- the lattice
@dataclass(frozen=True, slots=True)
class HexLattice:
    """The hexagonal lattice of disk centres, with the paper's 1-based (column, row) indices.

    Lattice point ``(l, k)`` is at ``origin + Rot(angle) (1.5 R_c (l - 1),
    sqrt(3) R_c (k - 1) + [l even] sqrt(3)/2 R_c)``: columns run along the direction ``angle``,
    even columns are shifted by ``sqrt(3)/2 R_c`` along the column axis.

    Parameters
    ----------
    origin : (float, float)
        World position of lattice point ``(1, 1)`` [m].
    angle : float
        Direction of increasing column index ``l`` [rad].
    radius : float
        Disk radius R_c [m].

    Examples
    --------
    >>> lat = HexLattice((0.5, 0.0), 0.0, 1.0)
    >>> lat.point([[1, 1], [2, 1], [1, 2]]).round(6).tolist()
    [[0.5, 0.0], [2.0, 0.866025], [0.5, 1.732051]]
    """

    origin: tuple[float, float]
    angle: float
    radius: float

    def _rot(self) -> FloatArray:
        c, s = math.cos(self.angle), math.sin(self.angle)
        return np.array([[c, -s], [s, c]])

    def point(self, lk: ArrayLike) -> FloatArray:
        """World positions [m] of lattice indices ``(l, k)``, shape (N, 2)."""
        lk = np.atleast_2d(np.asarray(lk, dtype=np.int64))
        local = self.local_point(lk)
        return local @ self._rot().T + np.asarray(self.origin)

    def local_point(self, lk: ArrayLike) -> FloatArray:
        """Positions of ``(l, k)`` in the lattice frame (origin at ``(1, 1)``) [m], (N, 2)."""
        lk = np.atleast_2d(np.asarray(lk, dtype=np.int64))
        r = self.radius
        x = 1.5 * r * (lk[:, 0] - 1)
        y = SQRT3 * r * (lk[:, 1] - 1) + np.where(lk[:, 0] % 2 == 0, SQRT3 / 2 * r, 0.0)
        return np.stack([x, y], axis=1)

    def to_local(self, points: ArrayLike) -> FloatArray:
        """World points [m] in the lattice frame [m], shape (N, 2)."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        return (pts - np.asarray(self.origin)) @ self._rot()

    def nearest_index(self, points: ArrayLike) -> IntArray:
        """The lattice index ``(l, k)`` of the lattice point nearest each point, shape (N, 2)."""
        loc = self.to_local(points)
        r = self.radius
        l0 = np.floor(loc[:, 0] / (1.5 * r)).astype(np.int64) + 1
        best = None
        best_d = None
        for dl in (-1, 0, 1, 2):
            ll = l0 + dl
            shift = np.where(ll % 2 == 0, SQRT3 / 2 * r, 0.0)
            kk = np.rint((loc[:, 1] - shift) / (SQRT3 * r)).astype(np.int64) + 1
            cand = np.stack([ll, kk], axis=1)
            d = np.hypot(*(self.local_point(cand) - loc).T)
            if best is None:
                best, best_d = cand, d
            else:
                better = d < best_d
                best[better], best_d[better] = cand[better], d[better]
        assert best is not None
        return best


def lattice_neighbors(col: int, row: int) -> list[tuple[int, int]]:
    """The six lattice neighbours of ``(l, k) = (col, row)`` (Definition 1, corrected per ERRATA).

    Odd columns: ``(l, k +- 1)``, ``(l +- 1, k)``, ``(l +- 1, k - 1)``; even columns (shifted up
    by ``sqrt(3)/2 R_c``): ``(l, k +- 1)``, ``(l +- 1, k)``, ``(l +- 1, k + 1)``.

    Examples
    --------
    >>> lattice_neighbors(1, 2)
    [(1, 3), (1, 1), (2, 2), (0, 2), (2, 1), (0, 1)]
    >>> lattice_neighbors(2, 2)
    [(2, 3), (2, 1), (3, 2), (1, 2), (3, 3), (1, 3)]
    """
    c, r = col, row
    dr = -1 if c % 2 == 1 else 1
    return [(c, r + 1), (c, r - 1), (c + 1, r), (c - 1, r), (c + 1, r + dr), (c - 1, r + dr)]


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

    n = max(1, math.ceil(t + 0.5))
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
        Largest ``n m`` allowed (:data:`MAX_LATTICE_POINTS`); checked before allocating.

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
    centers = _paper_lattice(radius).local_point(lattice) + np.array([0.5 * radius, 0.0])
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
    centers = _paper_lattice(radius).local_point(lattice) + np.array([0.5 * radius, 0.0])
    return Pattern(n, m, centers, lattice)


def _check_pattern(
    n: int, m: int, x_w: float, y_w: float, radius: float, max_points: int
) -> None:
    check_point_count(
        n * m, integer_at_least(max_points, "max_points", 1),
        f"the pattern of the {x_w:g} x {y_w:g} rectangle at R_c = {radius:g} "
        f"(n m = {_count_text(n)} x {_count_text(m)})",
    )


def _paper_lattice(radius: float, rect: OrientedRect | None = None) -> HexLattice:
    """The lattice of eq. (3) in the rectangle frame, or in the world if ``rect`` is given."""
    if rect is None:
        return HexLattice((0.5 * radius, 0.0), 0.0, radius)
    origin = rect.to_world([[0.5 * radius, 0.0]])[0]
    return HexLattice((float(origin[0]), float(origin[1])), rect.angle, radius)


# ---------------------------------------------------------------------- the cover type
@dataclass(frozen=True, slots=True, eq=False)
class DiskCover:
    """A disk cover of a region, with its certificate.

    Attributes
    ----------
    region : Region
        The covered region Ω.
    radius : float
        Disk radius R_c [m].
    centers : (N, 2) ndarray
        Disk centres [m] in the region's coordinates.
    lattice : (N, 2) int ndarray
        1-based lattice index ``(l, k)`` (column, row) of each centre on :attr:`hex_lattice`
        (eq. (3)); ``(-1, -1)`` for a centre that is not a lattice point (an added vertex or a
        moved centre).
    rect : OrientedRect
        The minimum-area rectangle (or the given rectangle W) the pattern was laid in.
    mode : str
        ``"paper"``, ``"certified"`` or ``"min"``.
    certificate : CoverageCertificate
        The exact coverage check of ``centers`` against Ω (always computed, never assumed).
    n, m : int
        Disks per column (eq. (4)) and columns (eq. (5)) of the pattern's rectangle, in the
        orientation actually used.
    hex_lattice : HexLattice
        The lattice the indices refer to (origin = point ``(1, 1)``, column direction, R_c);
        :func:`lattice_neighbors` gives the six neighbours of an index.
    info : dict
        Mode details (options, counts before pruning, solver status, timings [s]).
    """

    region: Region
    radius: float
    centers: FloatArray
    lattice: IntArray
    rect: OrientedRect
    mode: str
    certificate: CoverageCertificate
    n: int
    m: int
    hex_lattice: HexLattice
    info: Mapping[str, Any] = field(default_factory=dict)

    @property
    def count(self) -> int:
        """Number of disks N."""
        return int(len(self.centers))

    @property
    def complete(self) -> bool:
        """Whether the certificate proves the disks cover Ω."""
        return self.certificate.complete

    @property
    def on_lattice(self) -> np.ndarray:
        """Boolean mask of the centres that are lattice points, shape (N,)."""
        return self.lattice[:, 0] != NOT_ON_LATTICE

    def index_of(self) -> dict[tuple[int, int], int]:
        """Map lattice index ``(l, k)`` -> row of :attr:`centers`, for lattice points only."""
        return {
            (int(c), int(k)): i
            for i, (c, k) in enumerate(self.lattice)
            if c != NOT_ON_LATTICE
        }

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (the ``coverage-opt cover --json`` object)."""
        cert = self.certificate
        return {
            "mode": self.mode,
            "radius": self.radius,
            "n": self.n,
            "m": self.m,
            "count": self.count,
            "centers": self.centers.tolist(),
            "lattice": self.lattice.tolist(),
            "coverage_radius": cert.coverage_radius,
            "witness": cert.witness.tolist(),
            "uncovered_area": cert.uncovered_area,
            "complete": cert.complete,
            "rectangle": self.rect.to_dict(),
            "lattice_frame": {
                "origin": list(self.hex_lattice.origin),
                "angle": self.hex_lattice.angle,
            },
            "region_area": self.region.area,
            "convex": self.region.is_convex,
            "info": dict(self.info),
        }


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
        Largest ``n m`` allowed (:data:`MAX_LATTICE_POINTS`).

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
        pattern.n, pattern.m, _paper_lattice(radius, rect),
        {"drop_outside": False, "augment_vertices": False, "lattice_count": pattern.n * pattern.m},
    )


# ---------------------------------------------------------------------- regions
def cover_region(
    region: Region,
    radius: float,
    mode: Mode = "paper",
    *,
    drop_outside: bool = True,
    augment_vertices: bool = False,
    rect: OrientedRect | None = None,
    max_points: int = MAX_LATTICE_POINTS,
    **options: Any,
) -> DiskCover:
    """Cover a region with disks of radius R_c.

    Parameters
    ----------
    region : Region
        The region Ω (convex or not, holes allowed).
    radius : float
        Disk radius R_c [m].
    mode : {"paper", "certified", "min"}
        ``"paper"``: Sec. III-A.3 Steps 1-4 (see ``drop_outside``, ``augment_vertices``); may be
        incomplete. ``"certified"`` and ``"min"``: complete covers, see
        :func:`coverage_opt.cover.modes.cover_certified` and
        :func:`coverage_opt.cover.modes.cover_min` for their options.
    drop_outside : bool
        ``paper`` mode, Step 4: drop the centres outside Ω (closed set). ``False`` keeps all
        ``n m`` disks of the rectangle.
    augment_vertices : bool
        ``paper`` mode, the optional step after Step 4: visit the vertices of Ω (exterior, then
        holes) in order and add each vertex farther than R_c from every centre kept so far.
    rect : OrientedRect, optional
        Use this rectangle instead of the minimum-area one (it must enclose Ω).
    max_points : int
        Largest number of lattice (and, for ``min``, witness) points any mode may allocate
        (:data:`MAX_LATTICE_POINTS`); checked before allocating, larger requests raise
        :class:`~coverage_opt.errors.InvalidParameterError`.
    **options
        Options of the ``certified`` and ``min`` modes.

    Returns
    -------
    DiskCover

    Examples
    --------
    >>> sq = Region.from_vertices([[0, 0], [4, 0], [4, 4], [0, 4]])
    >>> c = cover_region(sq, 1.0)
    >>> c.count, c.n * c.m, c.complete  # Step 4 drops the centres outside the square
    (8, 9, False)
    >>> cover_region(sq, 1.0, drop_outside=False).complete
    True
    """
    radius = positive(radius, "radius", unit="m")
    max_points = integer_at_least(max_points, "max_points", 1)
    if not isinstance(region, Region):
        raise InvalidParameterError(f"region must be a Region, got {type(region).__name__}")
    if mode not in MODES:
        raise InvalidParameterError(f"unknown cover mode {mode!r}: expected one of {MODES}")
    if rect is None:
        rect = min_area_rectangle(region)
    if mode == "paper":
        if options:
            raise InvalidParameterError(
                f"unknown option(s) for mode 'paper': {sorted(options)}; expected drop_outside, "
                "augment_vertices, rect, max_points"
            )
        return _cover_paper(region, radius, rect, drop_outside, augment_vertices, max_points)
    from coverage_opt.cover import modes as cover_modes

    if mode == "certified":
        return cover_modes.cover_certified(
            region, radius, rect=rect, max_points=max_points, **options
        )
    return cover_modes.cover_min(region, radius, rect=rect, max_points=max_points, **options)


def _cover_paper(
    region: Region,
    radius: float,
    rect: OrientedRect,
    drop_outside: bool,
    augment: bool,
    max_points: int,
) -> DiskCover:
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
        _paper_lattice(radius, rect), info,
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
