"""Pieces shared by the two ``socp`` formulations (``p = 1``: :mod:`.socp_cvxpy`, ``p > 1``:
:mod:`.socp_multi`): Clarabel's status map, row normalisation and one fresh-solver call."""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np

from coverage_opt.trajectory.result import SolverStatus
from coverage_opt.types import FloatArray

__all__ = [
    "STATUS_MAP",
    "GAP_RTOL",
    "CCP_STEPS",
    "normalise",
    "clarabel_solve",
    "rate_not_met",
    "close_restriction",
]

STATUS_MAP: dict[str, SolverStatus] = {
    "optimal": SolverStatus.OPTIMAL,
    "optimal_inaccurate": SolverStatus.INACCURATE,
    "infeasible": SolverStatus.INFEASIBLE,
    "infeasible_inaccurate": SolverStatus.INACCURATE,
    "unbounded": SolverStatus.ERROR,
    "unbounded_inaccurate": SolverStatus.ERROR,
    "user_limit": SolverStatus.LIMIT,
    "infeasible_or_unbounded": SolverStatus.ERROR,
}
"""cvxpy ``problem.status`` -> :class:`SolverStatus` (unknown strings map to ``ERROR``).

Only a native ``"infeasible"`` is a certificate; ``"infeasible_inaccurate"`` proves nothing
and maps to ``INACCURATE``."""

GAP_RTOL = 1e-7
CCP_STEPS = 3


def rate_not_met(finish: Any, details: dict[str, Any], sides: FloatArray, lower: Any) -> Any:
    """The answer when no restriction answer meets the steering-rate limit: ``INFEASIBLE``
    (not proven), through the solver's ``finish(status, alpha, message, lower)``."""
    details["proven"] = False
    details["sides"] = np.asarray(sides).tolist()
    return finish(
        SolverStatus.INFEASIBLE,
        None,
        "no restriction answer meets the steering-rate limit (linearised in a trust region, "
        "checked exactly; not a proof)",
        lower,
    )


def close_restriction(
    finish: Any,
    details: dict[str, Any],
    *,
    sides: FloatArray,
    label: str,
    alpha: Any,
    objective: float,
    lower: float | None,
    relaxation_status: str,
) -> Any:
    """The answer of a restriction ``alpha`` with objective ``objective``: ``OPTIMAL`` when
    its gap to the relaxation's ``lower`` bound is below ``GAP_RTOL`` (relative), else
    ``FEASIBLE`` (also without a lower bound); gap and label go into ``details``."""
    details["sides"] = np.asarray(sides).tolist()
    details["restriction"] = label
    if lower is None:
        return finish(
            SolverStatus.FEASIBLE,
            alpha,
            f"restriction ({label}); no proven lower bound (relaxation: {relaxation_status})",
        )
    gap = objective - lower
    details["gap"] = gap
    details["relative_gap"] = gap / max(1.0, abs(objective))
    closed = gap <= GAP_RTOL * max(1.0, abs(objective))
    return finish(
        SolverStatus.OPTIMAL if closed else SolverStatus.FEASIBLE,
        alpha,
        f"restriction ({label}); gap {gap:.3g}",
        lower,
    )


def normalise(a: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Rows ``a x <= b`` divided by their largest coefficient (``a`` (n,) or (n, p))."""
    if a.ndim == 2:
        norm = np.maximum(np.maximum(np.max(np.abs(a), axis=1), np.abs(b)), 1e-300)
        return a / norm[:, None], b / norm
    norm = np.maximum(np.maximum(np.abs(a), np.abs(b)), 1e-300)
    return a / norm, b / norm


def clarabel_solve(
    prob: Any, settings: Mapping[str, Any], deadline: float
) -> tuple[SolverStatus, str, int]:
    """One Clarabel call on a **fresh** Clarabel solver (``warm_start=False``: a cached
    solver would keep the Ruiz equilibration of the first problem of its shape, see
    :mod:`.socp_cvxpy`); ``time_limit`` is what is left before ``deadline``."""
    import cvxpy as cp

    kwargs = dict(settings)
    if math.isfinite(deadline):
        remaining = deadline - time.perf_counter()
        if remaining <= 0.0:
            return SolverStatus.LIMIT, "time budget spent", 0
        kwargs["time_limit"] = remaining
    try:
        with warnings.catch_warnings():
            # cvxpy warns on "optimal_inaccurate"; that status is returned (native) and
            # mapped below, and an inaccurate answer is sample-checked before any use
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            prob.solve(solver=cp.CLARABEL, warm_start=False, **kwargs)
    except cp.error.SolverError as exc:
        return SolverStatus.ERROR, f"cvxpy SolverError: {exc}", 0
    native = str(prob.status)
    stats = prob.solver_stats
    iters = int(stats.num_iters) if stats is not None and stats.num_iters is not None else 0
    return STATUS_MAP.get(native, SolverStatus.ERROR), native, iters
