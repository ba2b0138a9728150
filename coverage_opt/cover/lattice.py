"""The hexagonal lattice of disk centres and the constants shared by the cover modes.

:class:`HexLattice` places lattice point ``(l, k)`` (the paper's 1-based column and row indices,
eq. (3) corrected per ERRATA) in the world and finds the nearest index of a point;
:func:`lattice_neighbors` gives the six neighbours of an index (Definition 1). Shared constants:
``SQRT3``, Kershner's covering density :data:`DENSITY_LIMIT`, the index :data:`NOT_ON_LATTICE` of
a centre that is not a lattice point, and the allocation guard :data:`MAX_LATTICE_POINTS` with
:func:`check_point_count`, which every mode calls before allocating points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError
from coverage_opt.types import FloatArray, IntArray

__all__ = [
    "SQRT3",
    "DENSITY_LIMIT",
    "MAX_LATTICE_POINTS",
    "NOT_ON_LATTICE",
    "check_point_count",
    "count_text",
    "HexLattice",
    "lattice_neighbors",
]

SQRT3 = math.sqrt(3.0)
DENSITY_LIMIT = 2.0 * math.pi * SQRT3 / 9.0
"""Kershner's thinnest covering density 2 pi sqrt(3) / 9 = 1.2092 (eq. (8))."""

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
            f"{what} needs {count_text(count)} points: expected at most max_points = "
            f"{max_points} (use a larger R_c, a smaller region or a larger max_points)"
        )


def count_text(count: int) -> str:
    """An integer in full, or in scientific notation beyond 15 digits (any size: the count of a
    lattice for R_c = 1e-300 is beyond a float).

    Examples
    --------
    >>> count_text(12), count_text(3 * 10**20), count_text(10**600)
    ('12', '3.000e+20', '1.000e+600')
    """
    if count < 10**15:
        return str(count)
    e = int(math.log10(count))  # math.log10 takes ints of any size
    m = count / 10**e  # exact-rounded int division
    if m >= 10.0:
        m, e = m / 10.0, e + 1
    return f"{m:.3f}e+{e:02d}"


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
        best: IntArray | None = None
        best_d: FloatArray | None = None
        for dl in (-1, 0, 1, 2):
            ll = l0 + dl
            shift = np.where(ll % 2 == 0, SQRT3 / 2 * r, 0.0)
            kk = np.rint((loc[:, 1] - shift) / (SQRT3 * r)).astype(np.int64) + 1
            cand = np.stack([ll, kk], axis=1)
            d = np.hypot(*(self.local_point(cand) - loc).T)
            if best is None or best_d is None:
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
