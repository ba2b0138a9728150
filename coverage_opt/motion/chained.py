"""The one-parameter polynomial family of chained-form trajectories (method notes §2, §5).

In a leg frame the rear-axle path is ``z4 = F(z1)`` with

    F(z1; a6) = F0(z1) + a6 h(z1),   h(z1) = (z1 - x0)^3 (z1 - xf)^3,

where ``F0`` is the quintic Hermite interpolant of the six boundary values
``(z4, z3 = F', z2 = F'')`` at ``x0 = z1(start)`` and ``xf = z1(goal)``. Everything is computed
in the normalised abscissa ``s = (z1 - x0) / D``, ``D = xf - x0``, where
``F = P0(s) + alpha s^3 (s - 1)^3`` with the **normalised free coefficient**
``alpha = a6 D^6``. This keeps the coefficients O(1) whatever the leg length (raw powers of z1 are
ill-conditioned, see ERRATA).

Performance indices (quadratic in ``alpha``, exact coefficients by polynomial integration):

* ``"length"``: ``J1 = integral (dF/dz1)^2 dz1`` over the leg (the default);
* ``"curvature"``: ``J2 = integral (d^2F/dz1^2)^2 dz1``.

Integrals are taken over the leg with ``|D|``, so ``J >= 0`` for either sign of ``D``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Literal

import numpy as np
from numpy.polynomial import polynomial as P
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError
from coverage_opt.types import FloatArray

__all__ = ["Index", "INDEX_ORDER", "PolynomialFamily"]

Index = Literal["length", "curvature"]
INDEX_ORDER: dict[str, int] = {"length": 1, "curvature": 2}
"""Derivative order ``m`` of each performance index ``J_m = integral (F^(m))^2 dz1``."""

# s^3 (s - 1)^3 = -s^3 + 3 s^4 - 3 s^5 + s^6, ascending powers of s.
_DIRECTION = np.array([0.0, 0.0, 0.0, -1.0, 3.0, -3.0, 1.0])
_DIRECTION.flags.writeable = False
_DIRECTION_DERIVS = tuple(P.polyder(_DIRECTION, k) for k in range(7))
for _c in _DIRECTION_DERIVS:
    _c.flags.writeable = False


def _exact_moments(m: int) -> tuple[float, FloatArray]:
    """``integral_0^1 (dir^(m))^2 ds`` and ``w_k = integral_0^1 s^k dir^(m)(s) ds``, k = 0..6.

    The direction has integer coefficients, so both are evaluated in exact rationals and
    rounded once: the float sums of products of monomial coefficients cancel badly (e.g.
    ``integral (dir')^2 = 1/770`` from terms of size ~100).
    """
    dh = [Fraction(int(round(c))) for c in P.polyder(_DIRECTION, m)]
    energy = sum(a * b / (i + j + 1) for i, a in enumerate(dh) for j, b in enumerate(dh))
    weights = [sum(b / (k + j + 1) for j, b in enumerate(dh)) for k in range(7)]
    w = np.array([float(x) for x in weights])
    w.flags.writeable = False
    return float(energy), w


_MOMENTS = {m: _exact_moments(m) for m in (1, 2)}
# falling factorials j!/(j-k)! for j = k..6: the k-th derivative of s^j is that times s^(j-k)
_FALLING = tuple(np.array([float(math.perm(j, k)) for j in range(k, 7)]) for k in range(7))
_HILBERT = np.array([[1.0 / (i + j + 1) for j in range(7)] for i in range(7)])
_HILBERT.flags.writeable = False


@dataclass(frozen=True, slots=True, eq=False)
class PolynomialFamily:
    """The family ``F(z1; alpha)`` joining two chained-form boundary states.

    Build it with :meth:`from_boundary`. Coefficients are ascending powers of the normalised
    abscissa ``s``.

    Two families are equal when they are the same polynomial family: exactly equal ``x0``,
    ``xf`` and ``base`` coefficients (see :meth:`__eq__`); equal families hash alike. ``base`` is
    stored as a read-only copy, so neither can change after construction.

    Attributes
    ----------
    x0, xf : float
        ``z1`` at the start and at the goal [m]; ``x0 != xf``.
    base : numpy.ndarray, shape (7,)
        Coefficients of ``P0(s)`` (the ``alpha = 0`` member; ``base[6] == 0``).

    Examples
    --------
    >>> fam = PolynomialFamily.from_boundary([0.0, 0.0, 1.0, 0.0], [10.0, 0.0, 0.0, 0.0])
    >>> round(fam.optimal_a6("length"), 10)  # (11 / (12 D^5)) * 8 (tan th0 - tan thf)
    7.33333e-05
    """

    x0: float
    xf: float
    base: FloatArray
    # s-derivatives of ``base`` (orders 0..6), cached because evaluation sits in ODE loops.
    _base_derivs: tuple[FloatArray, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        base = np.array(self.base, dtype=float)  # a copy: equality and hash rely on it
        base.flags.writeable = False
        object.__setattr__(self, "base", base)
        # same values as P.polyder(base, k), without its per-call overhead (re-plans build
        # families at every step)
        derivs = tuple(base[k:] * _FALLING[k] for k in range(7))
        for c in derivs:
            c.flags.writeable = False
        object.__setattr__(self, "_base_derivs", derivs)

    def __eq__(self, other: object) -> bool:
        """Exact value equality of ``x0``, ``xf`` and the ``base`` coefficients.

        The generated dataclass equality would compare the ``base`` arrays with ``==`` and raise
        (the truth value of an array is ambiguous). Exact rather than approximate comparison
        keeps equality transitive and consistent with :meth:`__hash__`; compare
        :meth:`coefficients` with a tolerance for "numerically the same".

        Examples
        --------
        >>> a = PolynomialFamily.from_boundary([0, 0, 1, 0], [10, 0, 0, 0])
        >>> a == PolynomialFamily.from_boundary([0, 0, 1, 0], [10, 0, 0, 0]), a == "a"
        (True, False)
        >>> a == PolynomialFamily.from_boundary([0, 0, 1, 0], [10, 0, 0, 1])
        False
        """
        if not isinstance(other, PolynomialFamily):
            return NotImplemented
        return (
            self.x0 == other.x0 and self.xf == other.xf and np.array_equal(self.base, other.base)
        )

    def __hash__(self) -> int:
        # float hashing (not the array bytes) so that 0.0 and -0.0, which are equal, hash alike
        return hash((self.x0, self.xf, tuple(self.base.tolist())))

    @classmethod
    def from_boundary(cls, z_start: ArrayLike, z_goal: ArrayLike) -> PolynomialFamily:
        """Build the family from chained states ``(z1, z2, z3, z4)`` at both ends.

        Parameters
        ----------
        z_start, z_goal : array_like, shape (4,)
            ``z1`` [m], ``z2 = F''`` [1/m], ``z3 = F'`` [-], ``z4 = F`` [m].

        Raises
        ------
        InvalidParameterError
            If the states are not finite or ``z1`` is equal at both ends (the paper's
            condition ``z1^0 != z1^f``).
        """
        za = np.asarray(z_start, dtype=float)
        zb = np.asarray(z_goal, dtype=float)
        if za.shape != (4,) or zb.shape != (4,):
            raise InvalidParameterError(
                f"chained states must have shape (4,), got {za.shape} and {zb.shape}"
            )
        if not (np.all(np.isfinite(za)) and np.all(np.isfinite(zb))):
            raise InvalidParameterError(f"chained states must be finite, got {za} and {zb}")
        x0, xf = float(za[0]), float(zb[0])
        d = xf - x0
        scale = max(1.0, abs(x0), abs(xf))
        if abs(d) <= 1e-12 * scale:
            raise InvalidParameterError(
                f"z1 must differ between start and goal (paper: z1^0 != z1^f), got "
                f"z1 = {x0!r} at both ends"
            )
        y0, t0, c0 = float(za[3]), float(za[2]), float(za[1])
        yf, tf, cf = float(zb[3]), float(zb[2]), float(zb[1])
        d0, e0, d1, e1, delta = d * t0, d * d * c0, d * tf, d * d * cf, yf - y0
        b3 = 10.0 * delta - 6.0 * d0 - 4.0 * d1 - 1.5 * e0 + 0.5 * e1
        b4 = -15.0 * delta + 8.0 * d0 + 7.0 * d1 + 1.5 * e0 - e1
        b5 = 6.0 * delta - 3.0 * d0 - 3.0 * d1 - 0.5 * e0 + 0.5 * e1
        base = np.array([y0, d0, 0.5 * e0, b3, b4, b5, 0.0])
        base.flags.writeable = False
        return cls(x0=x0, xf=xf, base=base)

    # ------------------------------------------------------------------ parametrisation
    @property
    def length(self) -> float:
        """``D = xf - x0`` [m]."""
        return self.xf - self.x0

    @property
    def direction(self) -> FloatArray:
        """Coefficients of ``s^3 (s-1)^3`` (the ``alpha`` direction), shape (7,)."""
        return _DIRECTION

    def alpha_from_a6(self, a6: float) -> float:
        """Normalised coefficient ``alpha = a6 D^6`` [m]."""
        return float(a6) * self.length**6

    def a6_from_alpha(self, alpha: float) -> float:
        """Raw coefficient ``a6 = alpha / D^6`` [1/m^5]."""
        return float(alpha) / self.length**6

    def coefficients(self, alpha: float) -> FloatArray:
        """Coefficients in ``s`` of ``F(.; alpha)``, shape (7,)."""
        return self.base + float(alpha) * _DIRECTION

    def raw_coefficients(self, alpha: float) -> FloatArray:
        """Coefficients ``a0..a6`` of ``F`` in powers of ``z1`` itself (the paper's ``a^k``).

        Ill-conditioned far from the origin; meant for display and cross-checks only.
        """
        d, x0 = self.length, self.x0
        # F(z) = sum c_k ((z - x0)/d)^k: expand each power.
        shift = np.array([-x0 / d, 1.0 / d])
        out = np.zeros(1)
        power = np.ones(1)
        for c in self.coefficients(alpha):
            out = P.polyadd(out, c * power)
            power = P.polymul(power, shift)
        return np.pad(out, (0, 7 - out.size))[:7]

    def s_of(self, z1: ArrayLike) -> FloatArray:
        """Normalised abscissa ``s = (z1 - x0) / D``."""
        return (np.asarray(z1, dtype=float) - self.x0) / self.length

    # ------------------------------------------------------------------ evaluation
    def base_and_direction(
        self, z1: ArrayLike, derivative: int = 0
    ) -> tuple[FloatArray, FloatArray]:
        """Split ``d^k F / dz1^k (z1) = base + alpha * direction`` at the points ``z1``.

        This is the linear-in-``alpha`` form every constraint builder uses.

        Parameters
        ----------
        z1 : array_like
            Abscissae [m].
        derivative : int
            Order ``k`` in 0..6.

        Returns
        -------
        (numpy.ndarray, numpy.ndarray)
            ``F0^(k)(z1)`` and ``(h^(k)(z1) / D^6)``, both shaped like ``z1``.
        """
        if derivative not in range(7):
            raise InvalidParameterError(f"derivative must be 0..6, got {derivative!r}")
        s = self.s_of(z1)
        scale = self.length ** (-derivative)
        b = P.polyval(s, self._base_derivs[derivative]) * scale
        h = P.polyval(s, _DIRECTION_DERIVS[derivative]) * scale
        return np.asarray(b, dtype=float), np.asarray(h, dtype=float)

    def evaluate(self, z1: ArrayLike, alpha: float, derivative: int = 0) -> FloatArray:
        """``d^k F / dz1^k`` at ``z1`` for the member ``alpha``."""
        b, h = self.base_and_direction(z1, derivative)
        return b + float(alpha) * h

    def chained_state(self, z1: ArrayLike, alpha: float) -> FloatArray:
        """Chained states ``(z1, z2 = F'', z3 = F', z4 = F)`` along the path, shape (..., 4)."""
        z1 = np.asarray(z1, dtype=float)
        return np.stack(
            [
                z1,
                self.evaluate(z1, alpha, 2),
                self.evaluate(z1, alpha, 1),
                self.evaluate(z1, alpha, 0),
            ],
            axis=-1,
        )

    # ------------------------------------------------------------------ performance index
    def index_quadratic(self, index: Index = "length") -> tuple[float, float, float]:
        """Exact coefficients ``(q2, q1, q0)`` with ``J(alpha) = q2 alpha^2 + q1 alpha + q0``.

        ``J_m = integral over the leg of (d^m F / dz1^m)^2 dz1`` with ``m = 1`` for
        ``"length"`` and ``m = 2`` for ``"curvature"``; ``q2 > 0``. The direction's moments are
        exact rationals (``q2 = 1/(770 |D|)`` resp. ``2/(35 |D|^3)``, method notes §5), so the
        only rounding is in the dot products with the base coefficients.
        """
        if index not in INDEX_ORDER:
            raise InvalidParameterError(
                f"index must be one of {sorted(INDEX_ORDER)}, got {index!r}"
            )
        m = INDEX_ORDER[index]
        scale = abs(self.length) ** (1 - 2 * m)
        db = self._base_derivs[m]
        energy, weights = _MOMENTS[m]
        n = db.size
        q2 = scale * energy
        q1 = 2.0 * scale * float(db @ weights[:n])
        q0 = scale * float(db @ _HILBERT[:n, :n] @ db)
        return q2, q1, q0

    def index_value(self, alpha: float, index: Index = "length") -> float:
        """``J(alpha)`` for the chosen index."""
        q2, q1, q0 = self.index_quadratic(index)
        return q2 * alpha * alpha + q1 * alpha + q0

    def optimal_alpha(self, index: Index = "length") -> float:
        """Unconstrained minimiser ``alpha* = -q1 / (2 q2)`` of the index."""
        q2, q1, _ = self.index_quadratic(index)
        return -q1 / (2.0 * q2)

    def optimal_a6(self, index: Index = "length") -> float:
        """Unconstrained minimiser ``a6* = alpha* / D^6`` [1/m^5]."""
        return self.a6_from_alpha(self.optimal_alpha(index))
