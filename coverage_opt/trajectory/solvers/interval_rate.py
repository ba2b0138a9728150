"""Exact forbidden sets of the steering-rate samples for the ``interval`` solver (``p = 1``).

At a rate sample the path's derivatives are affine in ``alpha``: ``F1 = b1 + d1 alpha``,
``F2 = b2 + d2 alpha``, ``F3 = b3 + d3 alpha`` (:class:`~coverage_opt.trajectory.problem.
TrajectoryProblem` ``rate_*``), and the steering rate is

    u2 = l v1 P sqrt(S) / R,   S = 1 + F1^2,  P = F3 S - 3 F1 F2^2,  R = S^3 + l^2 F2^2 > 0

(:func:`coverage_opt.motion.vehicle.steer_rate`). ``|u2| <= r`` is therefore exactly

    Pi(alpha) = l^2 v1^2 P^2 S - r^2 R^2 <= 0,

a polynomial of degree 12 in ``alpha`` (4 where ``d1 = 0``, e.g. the middle of the leg; 2 at the
leg ends, where ``d1 = d2 = 0``). Its real roots split the line into at most 13 intervals on
each of which the sign of ``Pi`` is constant; the forbidden ones (``|u2| > r`` at an interior
point, evaluated with the closed form, not the polynomial) are returned. The roots are found in
the variable ``x = (alpha - c) / w`` of the heading-guard range ``[c - w, c + w]`` (which holds
every feasible ``alpha``; the coefficients are then of comparable size), as the eigenvalues of
the batched companion matrices of the rows of equal degree (coefficients below ``1e-13`` of the
row's largest are dropped, so a nearly vanishing ``d1`` does not produce a badly scaled
companion matrix), then polished by two Newton steps on ``Pi`` (kept only where they reduce
``|Pi|``).

:func:`rate_interval_at` is the safeguard for a sample whose computed set does not exclude a
point where the closed form says ``|u2| > r`` (a root lost to rounding, e.g. two nearly equal
roots returned as a complex pair): it brackets the forbidden interval around that point by
geometric expansion and bisection on the closed form. Such an interval may be wider than the
exact one (it can swallow a feasible gap the expansion stepped over), never narrower.
"""

from __future__ import annotations

import math

import numpy as np

from coverage_opt.motion.vehicle import steer_rate
from coverage_opt.trajectory.problem import TrajectoryProblem
from coverage_opt.types import FloatArray

__all__ = ["rate_intervals", "rate_interval_at"]

_TRIM = 1e-13  # relative size below which a leading coefficient is dropped
_IMAG = 1e-7  # |imag| <= _IMAG (1 + |real|): a real root


def _pmul(a: FloatArray, b: FloatArray) -> FloatArray:
    """Row-wise product of ascending coefficient arrays ``(k, na)`` and ``(k, nb)``."""
    k, na = a.shape
    nb = b.shape[1]
    out = np.zeros((k, na + nb - 1))
    for i in range(na):
        out[:, i : i + nb] += a[:, i : i + 1] * b
    return out


def _rate_polynomial(
    f1: tuple[FloatArray, FloatArray],
    f2: tuple[FloatArray, FloatArray],
    f3: tuple[FloatArray, FloatArray],
    lv1: float,
    r: FloatArray,
    wheelbase: float,
) -> FloatArray:
    """Coefficients (ascending, shape (k, 13)) of ``Pi(x)`` for ``F_j = A_j + B_j x``."""
    (a1, b1), (a2, b2), (a3, b3) = f1, f2, f3
    s = np.stack([1.0 + a1 * a1, 2.0 * a1 * b1, b1 * b1], axis=1)
    f2sq = np.stack([a2 * a2, 2.0 * a2 * b2, b2 * b2], axis=1)
    p = _pmul(np.stack([a3, b3], axis=1), s) - 3.0 * _pmul(np.stack([a1, b1], axis=1), f2sq)
    s3 = _pmul(_pmul(s, s), s)
    rr = s3.copy()
    rr[:, :3] += wheelbase * wheelbase * f2sq
    out = -(r * r)[:, None] * _pmul(rr, rr)  # degree 12
    out[:, :9] += lv1 * lv1 * _pmul(_pmul(p, p), s)  # degree 8
    return out


def _horner2(coeffs: FloatArray, x: FloatArray) -> FloatArray:
    """Row-wise polynomial values: ``coeffs`` (g, n) ascending, ``x`` (g, j)."""
    acc = np.zeros_like(x) + coeffs[:, -1:]
    for i in range(coeffs.shape[1] - 2, -1, -1):
        acc = acc * x + coeffs[:, i : i + 1]
    return acc


def _real_roots(coeffs: FloatArray) -> list[tuple[np.ndarray, FloatArray]]:
    """Real roots of every row (ascending coefficients), polished, grouped by degree.

    Returns ``(rows, x)`` pairs: ``x`` (len(rows), d) holds each row's real roots in
    ascending order, padded with ``+inf``.
    """
    scale = np.max(np.abs(coeffs), axis=1)
    scale[scale == 0.0] = 1.0
    c = coeffs / scale[:, None]
    big = np.abs(c) > _TRIM
    deg = np.where(big.any(axis=1), c.shape[1] - 1 - np.argmax(big[:, ::-1], axis=1), 0)
    out: list[tuple[np.ndarray, FloatArray]] = []
    for d in np.unique(deg):
        rows = np.flatnonzero(deg == d)
        if d < 1:
            out.append((rows, np.empty((rows.size, 0))))
            continue
        poly = c[rows, : d + 1]
        comp = np.zeros((rows.size, d, d))
        comp[:, 0, :] = -poly[:, d - 1 :: -1] / poly[:, d : d + 1]
        if d > 1:
            comp[:, np.arange(1, d), np.arange(d - 1)] = 1.0
        z = np.linalg.eigvals(comp)
        real = np.abs(z.imag) <= _IMAG * (1.0 + np.abs(z.real))
        x = np.where(real, z.real, 0.0)
        dpoly = poly[:, 1:] * np.arange(1, d + 1)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            for _ in range(2):  # Newton polish, kept where it reduces |Pi|
                v = _horner2(poly, x)
                cand = x - v / _horner2(dpoly, x)
                better = np.isfinite(cand) & (np.abs(_horner2(poly, cand)) < np.abs(v))
                x = np.where(better, cand, x)
        out.append((rows, np.sort(np.where(real, x, np.inf), axis=1)))
    return out


def _frame(problem: TrajectoryProblem, box: tuple[float, float]) -> tuple[float, float]:
    lo, hi = box
    if math.isfinite(lo) and math.isfinite(hi) and hi > lo:
        c = 0.5 * (lo + hi)
        return c, max(0.5 * (hi - lo), 1e-12 * max(1.0, abs(c)))
    return problem.alpha_star, 64.0 + abs(problem.alpha_star)


def _abs_rate(problem: TrajectoryProblem, rows: np.ndarray, alpha: FloatArray) -> FloatArray:
    """``|u2|`` of the samples ``rows`` at ``alpha`` (same shape, broadcast per row)."""
    f1 = problem.rate_slope_base[rows] + alpha * problem.rate_slope_dir[rows]
    f2 = problem.rate_curv_base[rows] + alpha * problem.rate_curv_dir[rows]
    f3 = problem.rate_jerk_base[rows] + alpha * problem.rate_jerk_dir[rows]
    return np.abs(steer_rate(f1, f2, f3, problem.v1, problem.vehicle.wheelbase))


def rate_intervals(
    problem: TrajectoryProblem, rows: np.ndarray, box: tuple[float, float]
) -> tuple[FloatArray, FloatArray]:
    """Exact forbidden open intervals of ``alpha`` of the rate samples ``rows``.

    Parameters
    ----------
    problem : TrajectoryProblem
        A ``p = 1`` problem with rate rows.
    rows : numpy.ndarray of int
        Rate-sample indices.
    box : (float, float)
        An ``alpha`` range holding the feasible set (the heading-guard range): it only scales
        the variable of the root finding.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Left and right ends of the forbidden intervals (``|u2| > rate_limit`` inside).
    """
    rows = np.asarray(rows, dtype=np.int64)
    if rows.size == 0:
        return np.empty(0), np.empty(0)
    c, w = _frame(problem, box)
    pieces = []
    for base, dirn in (
        (problem.rate_slope_base, problem.rate_slope_dir),
        (problem.rate_curv_base, problem.rate_curv_dir),
        (problem.rate_jerk_base, problem.rate_jerk_dir),
    ):
        pieces.append((base[rows] + dirn[rows] * c, dirn[rows] * w))
    lv1 = problem.vehicle.wheelbase * problem.v1
    poly = _rate_polynomial(
        pieces[0], pieces[1], pieces[2], lv1, problem.rate_limit[rows], problem.vehicle.wheelbase
    )
    lefts, rights = [], []
    for grp, x in _real_roots(poly):
        g = grp.size
        left = np.concatenate((np.full((g, 1), -np.inf), x), axis=1)
        right = np.concatenate((x, np.full((g, 1), np.inf)), axis=1)
        valid = left < right
        with np.errstate(invalid="ignore"):
            mid = np.where(
                np.isfinite(left) & np.isfinite(right),
                0.5 * (left + right),
                np.where(
                    np.isfinite(left), left + 1.0 + np.abs(left), right - 1.0 - np.abs(right)
                ),
            )
        mid = np.where(np.isfinite(mid), mid, 0.0)  # no real root: one interval, test x = 0
        sample = rows[grp][:, None]
        bad = valid & (_abs_rate(problem, sample, c + w * mid) > problem.rate_limit[sample])
        lefts.append(c + w * left[bad])
        rights.append(c + w * right[bad])
    return np.concatenate(lefts), np.concatenate(rights)


def rate_interval_at(problem: TrajectoryProblem, row: int, alpha: float) -> tuple[float, float]:
    """A forbidden open interval of rate sample ``row`` that contains ``alpha`` (where
    ``|u2| > rate_limit``), by expansion and bisection on the closed form (see the module
    docstring). Its ends are points where ``|u2| <= rate_limit`` (``+-inf`` if none is found)."""
    limit = float(problem.rate_limit[row])
    idx = np.array([row])

    def bad(a: float) -> bool:
        return bool(_abs_rate(problem, idx, np.array([a]))[0] > limit)

    ends = []
    for sign in (-1.0, 1.0):
        inner = alpha
        step = 1e-9 * max(1.0, abs(alpha))
        outer = math.inf * sign
        for _ in range(200):
            trial = alpha + sign * step
            if not bad(trial):
                outer = trial
                break
            inner = trial
            step *= 2.0
        if math.isfinite(outer):
            for _ in range(80):
                mid = 0.5 * (inner + outer)
                if mid in (inner, outer):
                    break
                if bad(mid):
                    inner = mid
                else:
                    outer = mid
        ends.append(outer)
    return ends[0], ends[1]
