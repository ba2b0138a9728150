"""The polynomial family of chained-form trajectories with ``p`` free coefficients (method notes
§2, §5, §8b).

In a leg frame the rear-axle path is ``z4 = F(z1)`` with

    F(z1; alpha) = F0(z1) + h(z1) / D^6 * sum_{k < p} alpha_k s^k,
    h(z1) = (z1 - x0)^3 (z1 - xf)^3,   s = (z1 - x0) / D,   D = xf - x0,

where ``F0`` is the quintic Hermite interpolant of the six boundary values
``(z4, z3 = F', z2 = F'')`` at ``x0 = z1(start)`` and ``xf = z1(goal)``. ``h`` has triple roots
at both ends, so every member meets all six boundary conditions, whatever ``alpha``. Everything
is computed in the normalised abscissa ``s``, where ``F = P0(s) + sum_k alpha_k s^k s^3 (s-1)^3``
with the **normalised free coefficients** ``alpha_k``. ``p = 1`` (the default) is the paper's
one-parameter family ``F0 + a6 h`` with ``alpha_0 = a6 D^6``; ``a6`` always means the first
coefficient ``alpha_0 / D^6``. This keeps the coefficients O(1) whatever the leg length (raw
powers of z1 are ill-conditioned, see ERRATA).

Performance indices (convex quadratics in ``alpha``, exact coefficients by polynomial
integration):

* ``"length"``: ``J1 = integral (dF/dz1)^2 dz1`` over the leg (the default);
* ``"curvature"``: ``J2 = integral (d^2F/dz1^2)^2 dz1``;
* with a ``reference`` polynomial ``R`` (the re-planning loop's previous plan), the **tracking**
  form ``integral ((F - R)^(m))^2 dz1``: the same quadratic part, a new linear part
  (:meth:`PolynomialFamily.index_form`).

Integrals are taken over the leg with ``|D|``, so ``J >= 0`` for either sign of ``D``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Literal

import numpy as np
from numpy.polynomial import polynomial as P
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError
from coverage_opt.types import FloatArray

__all__ = [
    "Index",
    "INDEX_ORDER",
    "MAX_FREE_COEFFICIENTS",
    "PolynomialFamily",
    "shift_polynomial",
]

Index = Literal["length", "curvature"]
INDEX_ORDER: dict[str, int] = {"length": 1, "curvature": 2}
"""Derivative order ``m`` of each performance index ``J_m = integral (F^(m))^2 dz1``."""

MAX_FREE_COEFFICIENTS = 6
"""Largest number ``p`` of free coefficients (members of degree ``5 + p``)."""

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


@functools.lru_cache(maxsize=64)
def _directions(p: int) -> tuple[FloatArray, tuple[FloatArray, ...]]:
    """The ``p`` directions ``s^k s^3 (s-1)^3`` (rows, ascending powers, shape ``(p, 6 + p)``)
    and their s-derivatives of orders 0..6 (read-only)."""
    dirs = np.zeros((p, 6 + p))
    for k in range(p):
        dirs[k, k : k + 7] = _DIRECTION
    dirs.flags.writeable = False
    derivs = []
    for j in range(7):
        if j == 0:
            dj = dirs
        else:
            dj = np.array([P.polyder(row, j) for row in dirs]).reshape(p, -1)
        dj = np.ascontiguousarray(dj)
        dj.flags.writeable = False
        derivs.append(dj)
    return dirs, tuple(derivs)


@functools.lru_cache(maxsize=64)
def _exact_moments_p(m: int, p: int, n: int) -> tuple[FloatArray, FloatArray]:
    """``E_kl = integral_0^1 dir_k^(m) dir_l^(m) ds`` (p, p) and
    ``W_ki = integral_0^1 s^i dir_k^(m)(s) ds`` (p, n), exact rationals rounded once.

    ``dir_k = s^k s^3 (s-1)^3`` has integer coefficients, so both are exact in
    :class:`fractions.Fraction` (see :func:`_exact_moments`)."""
    rows = []
    for k in range(p):
        c = [Fraction(0)] * k + [Fraction(int(v)) for v in _DIRECTION]
        for _ in range(m):  # exact derivative
            c = [c[j] * j for j in range(1, len(c))]
        rows.append(c)

    def inner(a: list[Fraction], b: list[Fraction]) -> Fraction:
        return sum(
            (x * y / (i + j + 1) for i, x in enumerate(a) for j, y in enumerate(b)), Fraction(0)
        )

    e = np.array([[float(inner(a, b)) for b in rows] for a in rows])
    w = np.array(
        [
            [float(sum((b / (i + j + 1) for j, b in enumerate(a)), Fraction(0))) for i in range(n)]
            for a in rows
        ]
    )
    for arr in (e, w):
        arr.flags.writeable = False
    return e, w


def _checked_p(p: object) -> int:
    """``free_coefficients`` as an int in 1 .. :data:`MAX_FREE_COEFFICIENTS` (else an error)."""
    if (
        isinstance(p, bool)
        or not isinstance(p, int | np.integer)
        or not 1 <= int(p) <= MAX_FREE_COEFFICIENTS
    ):
        raise InvalidParameterError(
            f"free_coefficients must be an integer in 1..{MAX_FREE_COEFFICIENTS}, got {p!r}"
        )
    return int(p)


def _hilbert(n: int) -> FloatArray:
    if n <= 7:
        return _HILBERT[:n, :n]
    return np.array([[1.0 / (i + j + 1) for j in range(n)] for i in range(n)])


def shift_polynomial(
    coeffs: ArrayLike, x0_from: float, d_from: float, x0_to: float, d_to: float
) -> FloatArray:
    """Re-express a polynomial given in ``sigma = (z1 - x0_from) / d_from`` in
    ``s = (z1 - x0_to) / d_to``.

    With ``sigma = sigma0 + r s`` (``sigma0 = (x0_to - x0_from) / d_from``,
    ``r = d_to / d_from``), the new coefficients are the Taylor coefficients
    ``P^(j)(sigma0) r^j / j!``: well conditioned for ``|r| <= 1`` (a re-plan over the rest of
    a leg), unlike expanding raw powers.

    Examples
    --------
    >>> shift_polynomial([0.0, 1.0], 0.0, 2.0, 1.0, 1.0).tolist()  # z/2 in s = z - 1
    [0.5, 0.5]
    """
    c = np.asarray(coeffs, dtype=float)
    sigma0 = (float(x0_to) - float(x0_from)) / float(d_from)
    r = float(d_to) / float(d_from)
    out = np.empty(c.size)
    deriv = c
    fact = 1.0
    for j in range(c.size):
        out[j] = P.polyval(sigma0, deriv) * r**j / fact
        deriv = P.polyder(deriv)
        fact *= j + 1
    return out
# falling factorials j!/(j-k)! for j = k..6: the k-th derivative of s^j is that times s^(j-k)
_FALLING = tuple(np.array([float(math.perm(j, k)) for j in range(k, 7)]) for k in range(7))
_HILBERT = np.array([[1.0 / (i + j + 1) for j in range(7)] for i in range(7)])
_HILBERT.flags.writeable = False



@dataclass(frozen=True, slots=True, eq=False)
class PolynomialFamily:
    """The family ``F(z1; alpha)`` joining two chained-form boundary states.

    Build it with :meth:`from_boundary`. Coefficients are ascending powers of the normalised
    abscissa ``s``. A member is given by its normalised coefficients ``alpha``: a number for
    ``p = 1`` (the paper's family, ``alpha = a6 D^6``), a sequence of ``p`` numbers otherwise
    (a sequence of one number is accepted for ``p = 1`` as well).

    Two families are equal when they are the same polynomial family: exactly equal ``x0``,
    ``xf``, ``base`` coefficients and ``free_coefficients`` (see :meth:`__eq__`); equal families
    hash alike. ``base`` is stored as a read-only copy, so neither can change after
    construction.

    Attributes
    ----------
    x0, xf : float
        ``z1`` at the start and at the goal [m]; ``x0 != xf``.
    base : numpy.ndarray, shape (7,)
        Coefficients of ``P0(s)`` (the ``alpha = 0`` member; ``base[6] == 0``).
    free_coefficients : int
        ``p``, the number of free coefficients (1 .. :data:`MAX_FREE_COEFFICIENTS`).

    Examples
    --------
    >>> fam = PolynomialFamily.from_boundary([0.0, 0.0, 1.0, 0.0], [10.0, 0.0, 0.0, 0.0])
    >>> round(fam.optimal_a6("length"), 10)  # (11 / (12 D^5)) * 8 (tan th0 - tan thf)
    7.33333e-05
    >>> fam3 = PolynomialFamily.from_boundary([0, 0, 0, 0], [10, 0, 0, 0], free_coefficients=3)
    >>> fam3.coefficients([0.0, 0.0, 1.0]).tolist()  # F0 = 0, plus s^2 s^3 (s-1)^3
    [0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 3.0, -3.0, 1.0]
    """

    x0: float
    xf: float
    base: FloatArray
    free_coefficients: int = 1
    # s-derivatives of ``base`` (orders 0..6), each computed on first use and kept, because
    # evaluation sits in ODE loops (and a re-plan's problem builder needs only one of them).
    _base_derivs: list[FloatArray | None] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        base = np.array(self.base, dtype=float)  # a copy: equality and hash rely on it
        base.flags.writeable = False
        object.__setattr__(self, "base", base)
        object.__setattr__(self, "free_coefficients", _checked_p(self.free_coefficients))
        object.__setattr__(self, "_base_derivs", [None] * 7)

    @classmethod
    def _made(cls, x0: float, xf: float, base: FloatArray, p: int) -> PolynomialFamily:
        """A family from values this module computed and checked itself (``base`` a fresh
        read-only float array of shape (7,), ``p`` an int in range): no copy, no re-check."""
        fam = object.__new__(cls)
        object.__setattr__(fam, "x0", x0)
        object.__setattr__(fam, "xf", xf)
        object.__setattr__(fam, "base", base)
        object.__setattr__(fam, "free_coefficients", p)
        object.__setattr__(fam, "_base_derivs", [None] * 7)
        return fam

    def _base_deriv(self, k: int) -> FloatArray:
        """``k``-th s-derivative of ``base`` (read-only; computed once)."""
        c = self._base_derivs[k]
        if c is None:
            # same values as P.polyder(base, k), without its per-call overhead
            c = self.base[k:] * _FALLING[k]
            c.flags.writeable = False
            self._base_derivs[k] = c
        return c

    def __eq__(self, other: object) -> bool:
        """Exact value equality of ``x0``, ``xf``, the ``base`` coefficients and ``p``.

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
            self.x0 == other.x0
            and self.xf == other.xf
            and self.free_coefficients == other.free_coefficients
            and np.array_equal(self.base, other.base)
        )

    def __hash__(self) -> int:
        # float hashing (not the array bytes) so that 0.0 and -0.0, which are equal, hash alike
        return hash((self.x0, self.xf, self.free_coefficients, tuple(self.base.tolist())))

    @classmethod
    def from_boundary(
        cls, z_start: ArrayLike, z_goal: ArrayLike, free_coefficients: int = 1
    ) -> PolynomialFamily:
        """Build the family from chained states ``(z1, z2, z3, z4)`` at both ends.

        Parameters
        ----------
        z_start, z_goal : array_like, shape (4,)
            ``z1`` [m], ``z2 = F''`` [1/m], ``z3 = F'`` [-], ``z4 = F`` [m].
        free_coefficients : int
            ``p`` in 1 .. :data:`MAX_FREE_COEFFICIENTS` (default 1, the paper's ``a6``).

        Raises
        ------
        InvalidParameterError
            If the states are not finite, ``z1`` is equal at both ends (the paper's
            condition ``z1^0 != z1^f``), or ``free_coefficients`` is out of range.
        """
        za = np.asarray(z_start, dtype=float)
        zb = np.asarray(z_goal, dtype=float)
        if za.shape != (4,) or zb.shape != (4,):
            raise InvalidParameterError(
                f"chained states must have shape (4,), got {za.shape} and {zb.shape}"
            )
        if not (np.isfinite(za).all() and np.isfinite(zb).all()):
            raise InvalidParameterError(f"chained states must be finite, got {za} and {zb}")
        return cls._from_states(za.tolist(), zb.tolist(), free_coefficients)

    @classmethod
    def _from_states(
        cls, za: Sequence[float], zb: Sequence[float], free_coefficients: int
    ) -> PolynomialFamily:
        """:meth:`from_boundary` for states already checked (4 finite Python floats each): the
        same checks after those and the same coefficients, without array conversions (the
        problem builder calls it once per re-plan).

        Raises
        ------
        InvalidParameterError
            If ``z1`` is equal at both ends, or ``free_coefficients`` is out of range.
        """
        x0, c0, t0, y0 = za
        xf, cf, tf, yf = zb
        d = xf - x0
        scale = max(1.0, abs(x0), abs(xf))
        if abs(d) <= 1e-12 * scale:
            raise InvalidParameterError(
                f"z1 must differ between start and goal (paper: z1^0 != z1^f), got "
                f"z1 = {x0!r} at both ends"
            )
        d0, e0, d1, e1, delta = d * t0, d * d * c0, d * tf, d * d * cf, yf - y0
        b3 = 10.0 * delta - 6.0 * d0 - 4.0 * d1 - 1.5 * e0 + 0.5 * e1
        b4 = -15.0 * delta + 8.0 * d0 + 7.0 * d1 + 1.5 * e0 - e1
        b5 = 6.0 * delta - 3.0 * d0 - 3.0 * d1 - 0.5 * e0 + 0.5 * e1
        p = _checked_p(free_coefficients)
        base = np.array([y0, d0, 0.5 * e0, b3, b4, b5, 0.0])
        base.flags.writeable = False
        return cls._made(x0, xf, base, p)

    # ------------------------------------------------------------------ parametrisation
    @property
    def length(self) -> float:
        """``D = xf - x0`` [m]."""
        return self.xf - self.x0

    @property
    def direction(self) -> FloatArray:
        """Coefficients of ``s^3 (s-1)^3`` (the ``alpha_0`` direction), shape (7,)."""
        return _DIRECTION

    @property
    def directions(self) -> FloatArray:
        """Coefficients of the ``p`` directions ``s^k s^3 (s-1)^3``, shape ``(p, 6 + p)``."""
        return _directions(self.free_coefficients)[0]

    def alpha_vector(self, alpha: float | ArrayLike) -> FloatArray:
        """The member's coefficients as a finite array of shape ``(p,)``.

        Raises
        ------
        InvalidParameterError
            Wrong number of coefficients, or a non-finite one.
        """
        a = np.asarray(alpha, dtype=float).reshape(-1)
        p = self.free_coefficients
        if a.size != p:
            raise InvalidParameterError(
                f"this family has {p} free coefficient{'s' if p > 1 else ''}, got "
                f"{a.size} value{'s' if a.size != 1 else ''}: {np.asarray(alpha).tolist()!r}"
            )
        if not np.all(np.isfinite(a)):
            raise InvalidParameterError(f"coefficients must be finite, got {a.tolist()!r}")
        return a

    def _scalar(self, alpha: float | ArrayLike) -> float:
        """``alpha`` of a ``p = 1`` family as a float (a number or a one-element sequence)."""
        if isinstance(alpha, int | float | np.floating | np.integer):
            return float(alpha)
        return float(self.alpha_vector(alpha)[0])

    def alpha_from_a6(self, a6: float) -> float:
        """Normalised first coefficient ``alpha_0 = a6 D^6`` [m]."""
        return float(a6) * self.length**6

    def a6_from_alpha(self, alpha: float | ArrayLike) -> float:
        """Raw first coefficient ``a6 = alpha_0 / D^6`` [1/m^5] (``alpha`` a number, or the
        member's coefficients)."""
        if not isinstance(alpha, int | float | np.floating | np.integer):
            alpha = float(np.asarray(alpha, dtype=float).reshape(-1)[0])
        return float(alpha) / self.length**6

    def coefficients(self, alpha: float | ArrayLike) -> FloatArray:
        """Coefficients in ``s`` of ``F(.; alpha)``, shape ``(6 + p,)``."""
        if self.free_coefficients == 1:
            return self.base + self._scalar(alpha) * _DIRECTION
        a = self.alpha_vector(alpha)
        return np.concatenate((self.base, np.zeros(self.free_coefficients - 1))) + a @ (
            self.directions
        )

    def raw_coefficients(self, alpha: float | ArrayLike) -> FloatArray:
        """Coefficients ``a0..a_(5+p)`` of ``F`` in powers of ``z1`` itself (the paper's ``a^k``).

        Ill-conditioned far from the origin; meant for display and cross-checks only.
        """
        d, x0 = self.length, self.x0
        # F(z) = sum c_k ((z - x0)/d)^k: expand each power.
        shift = np.array([-x0 / d, 1.0 / d])
        out = np.zeros(1)
        power = np.ones(1)
        coeffs = self.coefficients(alpha)
        for c in coeffs:
            out = P.polyadd(out, c * power)
            power = P.polymul(power, shift)
        n = coeffs.size
        return np.pad(out, (0, n - out.size))[:n]

    def s_of(self, z1: ArrayLike) -> FloatArray:
        """Normalised abscissa ``s = (z1 - x0) / D``."""
        return (np.asarray(z1, dtype=float) - self.x0) / self.length

    # ------------------------------------------------------------------ evaluation
    def base_and_direction(
        self, z1: ArrayLike, derivative: int = 0
    ) -> tuple[FloatArray, FloatArray]:
        """Split ``d^k F / dz1^k (z1) = base + alpha_0 * direction`` at the points ``z1``.

        This is the linear-in-``alpha`` form every constraint builder uses for ``p = 1``; for
        ``p > 1`` the direction is the first one (``alpha_0``): use
        :meth:`base_and_directions` for all of them.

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
        b = P.polyval(s, self._base_deriv(derivative)) * scale
        h = P.polyval(s, _DIRECTION_DERIVS[derivative]) * scale
        return np.asarray(b, dtype=float), np.asarray(h, dtype=float)

    def base_and_directions(
        self, z1: ArrayLike, derivative: int = 0
    ) -> tuple[FloatArray, FloatArray]:
        """Split ``d^k F / dz1^k (z1) = base + directions @ alpha`` at the points ``z1``.

        Returns
        -------
        (numpy.ndarray, numpy.ndarray)
            ``F0^(k)(z1)`` shaped like ``z1``, and the ``p`` directions' ``k``-th derivatives,
            shape ``z1.shape + (p,)`` (for ``p = 1`` the last axis holds
            :meth:`base_and_direction`'s direction).
        """
        if derivative not in range(7):
            raise InvalidParameterError(f"derivative must be 0..6, got {derivative!r}")
        s = self.s_of(z1)
        scale = self.length ** (-derivative)
        b = np.asarray(P.polyval(s, self._base_deriv(derivative)) * scale, dtype=float)
        dd = _directions(self.free_coefficients)[1][derivative]
        # polyval with a 2-D coefficient array evaluates every column at every point
        h = np.moveaxis(np.asarray(P.polyval(s, dd.T), dtype=float), 0, -1) * scale
        return b, h

    def evaluate(self, z1: ArrayLike, alpha: float | ArrayLike, derivative: int = 0) -> FloatArray:
        """``d^k F / dz1^k`` at ``z1`` for the member ``alpha``."""
        if self.free_coefficients == 1:
            b, h = self.base_and_direction(z1, derivative)
            return b + self._scalar(alpha) * h
        a = self.alpha_vector(alpha)
        b, hs = self.base_and_directions(z1, derivative)
        return b + hs @ a

    def chained_state(self, z1: ArrayLike, alpha: float | ArrayLike) -> FloatArray:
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
        only rounding is in the dot products with the base coefficients. ``p = 1`` only (for
        any ``p``: :meth:`index_form`).
        """
        if index not in INDEX_ORDER:
            raise InvalidParameterError(
                f"index must be one of {sorted(INDEX_ORDER)}, got {index!r}"
            )
        if self.free_coefficients != 1:
            raise InvalidParameterError(
                f"index_quadratic is the p = 1 form; this family has p = "
                f"{self.free_coefficients} free coefficients: use index_form"
            )
        m = INDEX_ORDER[index]
        scale = abs(self.length) ** (1 - 2 * m)
        db = self._base_deriv(m)
        energy, weights = _MOMENTS[m]
        n = db.size
        q2 = scale * energy
        q1 = 2.0 * scale * float(db @ weights[:n])
        q0 = scale * float(db @ _HILBERT[:n, :n] @ db)
        return q2, q1, q0

    def index_form(
        self, index: Index = "length", reference: ArrayLike | None = None
    ) -> tuple[FloatArray, FloatArray, float]:
        """Exact ``(Q, q, q0)`` with ``J(alpha) = alpha^T Q alpha + q^T alpha + q0``, any ``p``.

        ``J = integral over the leg of ((F - R)^(m))^2 dz1`` with ``R = 0`` (the plain index)
        or ``R`` the polynomial ``reference`` (coefficients in this family's ``s``, any
        length): the tracking form the re-planning loop minimises (``R`` = the previous
        plan). ``Q`` (``p x p``, positive definite) does not depend on ``R``. All direction
        moments are exact rationals; for ``p = 1`` without a reference the numbers are those
        of :meth:`index_quadratic`.
        """
        if index not in INDEX_ORDER:
            raise InvalidParameterError(
                f"index must be one of {sorted(INDEX_ORDER)}, got {index!r}"
            )
        p = self.free_coefficients
        if p == 1 and reference is None:
            q2, q1, q0 = self.index_quadratic(index)
            return np.array([[q2]]), np.array([q1]), q0
        m = INDEX_ORDER[index]
        scale = abs(self.length) ** (1 - 2 * m)
        diff = self.base
        if reference is not None:
            ref = np.asarray(reference, dtype=float).reshape(-1)
            if not np.all(np.isfinite(ref)):
                raise InvalidParameterError("reference coefficients must be finite")
            n = max(diff.size, ref.size)
            diff = np.pad(diff, (0, n - diff.size)) - np.pad(ref, (0, n - ref.size))
        db = P.polyder(diff, m) if diff.size > m else np.zeros(1)
        energy, weights = _exact_moments_p(m, p, db.size)
        q_mat = scale * energy
        q = 2.0 * scale * (weights @ db)
        q0 = scale * float(db @ _hilbert(db.size) @ db)
        return q_mat, q, q0

    def index_value(self, alpha: float | ArrayLike, index: Index = "length") -> float:
        """``J(alpha)`` for the chosen index."""
        if self.free_coefficients == 1:
            a = self._scalar(alpha)
            q2, q1, q0 = self.index_quadratic(index)
            return q2 * a * a + q1 * a + q0
        x = self.alpha_vector(alpha)
        q_mat, q, q0 = self.index_form(index)
        return float(x @ q_mat @ x + q @ x + q0)

    def optimal_alpha(self, index: Index = "length") -> float:
        """Unconstrained minimiser ``alpha* = -q1 / (2 q2)`` of the index (``p = 1``)."""
        q2, q1, _ = self.index_quadratic(index)
        return -q1 / (2.0 * q2)

    def optimal_coefficients(
        self, index: Index = "length", reference: ArrayLike | None = None
    ) -> FloatArray:
        """Unconstrained minimiser ``-Q^{-1} q / 2`` of :meth:`index_form`, shape ``(p,)``.

        With ``reference`` a member of this family (the previous plan, re-planned from a
        state on it) the minimiser is that member's coefficients.
        """
        if self.free_coefficients == 1 and reference is None:
            return np.array([self.optimal_alpha(index)])
        q_mat, q, _ = self.index_form(index, reference)
        return np.asarray(np.linalg.solve(2.0 * q_mat, -q), dtype=float)

    def optimal_a6(self, index: Index = "length") -> float:
        """Unconstrained minimiser ``a6* = alpha* / D^6`` [1/m^5] (``p = 1``)."""
        return self.a6_from_alpha(self.optimal_alpha(index))
