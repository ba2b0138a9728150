"""The steering-rate rows of the ``socp`` restriction: linearised in a trust region, checked.

``|u2(alpha)| <= r`` at the rate samples is not convex in ``alpha`` (``u2`` is a rational function
of ``F1, F2, F3``, each affine in ``alpha``; see :mod:`coverage_opt.trajectory.steering`). The
``socp`` solver therefore imposes, around a point ``a0``, the linearisation

    -r <= u2(a0) + G (alpha - a0) <= r,    G = du2/dalpha (a0)   (complex-step derivative),

inside the trust region ``|alpha_k - a0_k| <= delta_k``, and **checks every answer against the
exact sampled constraints** (:meth:`TrajectoryProblem.is_sample_feasible`): the linearised set
is only approximately inside the true one, so an answer that fails the check is never used.
:func:`sequential_rate` runs the sequence: from the answer of the restriction without rate rows
(which violates the rate somewhere, else there is nothing to do), **restoration**: re-linearise
at the latest point and ask every violated sample to shed three quarters of its excess (while it
is above 2 % of the limit; then to end 0.2 % inside it), halving the trust region when a step
has no answer, until an answer passes the exact check (at most ``restore`` steps); then up to
``improve`` steps with the plain linearised limit, kept only when they pass the check and lower
the objective. Every trial is recorded.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from coverage_opt.trajectory.problem import TrajectoryProblem
from coverage_opt.types import FloatArray

__all__ = ["rate_linearisation", "sequential_rate"]

_STEP = 1e-20  # complex step, relative to 1 + |alpha_k|
_SHRINK = 0.25  # restoration: the linearised excess allowed after a step, relative to before
_COARSE = 0.02  # excess (relative to the limit) above which a step only shrinks it
_INNER = 2e-3  # then aim this far inside the (tightened) limit


def _u2(problem: TrajectoryProblem, alpha: Any) -> Any:
    """``u2`` at the rate samples for real or complex ``alpha`` (shape (p,) or a number)."""
    dirs = problem.rate_dirs()
    bases = (problem.rate_slope_base, problem.rate_curv_base, problem.rate_jerk_base)
    a = np.asarray(alpha).reshape(-1)
    f1, f2, f3 = (b + d @ a for b, d in zip(bases, dirs, strict=True))
    s = 1.0 + f1 * f1
    l = problem.vehicle.wheelbase  # noqa: E741 - the paper's symbol
    return l * problem.v1 * (f3 * s - 3.0 * f1 * f2 * f2) * np.sqrt(s) / (s**3 + l * l * f2 * f2)


def rate_linearisation(
    problem: TrajectoryProblem, a0: FloatArray, target: FloatArray | None = None
) -> tuple[FloatArray, FloatArray]:
    """Rows ``A alpha <= b`` (shape (2 k_r, p), (2 k_r,)) of the linearised rate limit at
    ``a0``: ``u2(a0) + G (alpha - a0) <= r`` and ``>= -r``, ``r`` the tightened limit, or the
    per-sample ``target`` instead of ``r`` (restoration)."""
    a0 = np.asarray(a0, dtype=float).reshape(-1)
    u0 = np.real(_u2(problem, a0))
    grad = np.empty((problem.n_rate, a0.size))
    for k in range(a0.size):
        h = _STEP * (1.0 + abs(a0[k]))
        shifted = a0.astype(complex)
        shifted[k] += 1j * h
        grad[:, k] = np.imag(_u2(problem, shifted)) / h
    r = problem.rate_limit if target is None else target
    ga0 = grad @ a0
    return np.concatenate([grad, -grad]), np.concatenate([r - u0 + ga0, r + u0 - ga0])


def _targets(problem: TrajectoryProblem, a0: FloatArray) -> FloatArray:
    """Restoration targets: a violated sample must shed 3/4 of its excess (linearised) while
    the excess is above 2 % of the limit, then aim 0.2 % inside the limit."""
    r = problem.rate_limit
    excess = np.abs(np.real(_u2(problem, a0))) - r
    return np.where(excess > _COARSE * r, r + _SHRINK * excess, r * (1.0 - _INNER))


def sequential_rate(
    problem: TrajectoryProblem,
    solve: Callable[[FloatArray, FloatArray, FloatArray], FloatArray | None],
    start: FloatArray,
    delta: FloatArray,
    *,
    restore: int = 12,
    improve: int = 3,
    rtol: float = 1e-7,
) -> tuple[FloatArray | None, list[dict[str, Any]]]:
    """Find a point that meets every sampled constraint, the rate included (see the module).

    Parameters
    ----------
    problem : TrajectoryProblem
    solve : callable
        ``solve(A, b, a_lin)`` -> the restriction's answer with the extra rows ``A alpha <= b``
        (the steering tangent taken at ``a_lin``), or ``None`` when it has none.
    start : numpy.ndarray, shape (p,) or (n, p)
        The first linearisation point (the restriction's answer without rate rows), or
        several, tried in turn until one restores feasibility (e.g. also the minimiser of a
        tracking objective: the plan being driven, which met the rate already).
    delta : numpy.ndarray, shape (p,)
        The first trust-region half widths.
    restore, improve : int
        Restoration steps (halving ``delta`` after each failed check) and improvement steps.
    rtol : float
        Relative tolerance of the exact check.

    Returns
    -------
    (numpy.ndarray or None, list of dict)
        The checked point (``None`` if restoration failed) and one record per trial.
    """
    p = problem.free_coefficients
    starts = np.asarray(start, dtype=float).reshape(-1, p)
    delta0 = np.asarray(delta, dtype=float).reshape(p).copy()
    trials: list[dict[str, Any]] = []
    eye = np.eye(p)

    def step(a0: FloatArray, width: FloatArray, target: FloatArray | None) -> FloatArray | None:
        a_r, b_r = rate_linearisation(problem, a0, target)
        a_t = np.concatenate([eye, -eye])
        b_t = np.concatenate([a0 + width, -(a0 - width)])
        return solve(np.concatenate([a_r, a_t]), np.concatenate([b_r, b_t]), a0)

    found: FloatArray | None = None
    for k in range(restore * len(starts)):
        if k % restore == 0:  # (next) start
            a_lin, delta = starts[k // restore].copy(), delta0.copy()
        # restoration: the linearised excess of every violated sample shrinks by 3/4 per step
        # (a step asking for all of it at once is often infeasible in the trust region)
        ans = step(a_lin, delta, _targets(problem, a_lin))
        ok = ans is not None and problem.is_sample_feasible(ans, rtol=rtol)
        trials.append({"phase": "restore", "step": k, "delta": delta.tolist(), "checked": ok})
        if ok:
            found = np.asarray(ans, dtype=float).reshape(p)
            break
        if ans is None:
            delta = 0.5 * delta
        else:
            a_lin = np.asarray(ans, dtype=float).reshape(p)
    if found is None:
        return None, trials
    best, best_obj = found, problem.objective(found if p > 1 else float(found[0]))
    for k in range(improve):
        ans = step(best, delta, None)
        if ans is None or not problem.is_sample_feasible(ans, rtol=rtol):
            trials.append(
                {"phase": "improve", "step": k, "delta": delta.tolist(), "checked": False}
            )
            delta = 0.5 * delta
            continue
        cand = np.asarray(ans, dtype=float).reshape(p)
        obj = problem.objective(cand if p > 1 else float(cand[0]))
        better = obj < best_obj - 1e-12 * max(1.0, abs(best_obj))
        trials.append(
            {"phase": "improve", "step": k, "delta": delta.tolist(), "checked": True,
             "improved": bool(better)}
        )
        if not better:
            break
        best, best_obj = cand, obj
    return best, trials
