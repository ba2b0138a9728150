"""Selection on a union of open forbidden intervals (the ``interval`` solver's last step):
merge them, then the feasible point nearest a target with a deterministic tie rule."""

from __future__ import annotations

import math

import numpy as np

from coverage_opt.types import FloatArray

__all__ = ["merge_intervals", "nearest_feasible"]

_TIE_RTOL = 1e-9


def merge_intervals(left: FloatArray, right: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Merge open intervals ``(left_i, right_i)`` (empty ones dropped) into disjoint ones.

    Touching intervals ``(a, b)``, ``(b, c)`` stay separate: ``b`` belongs to neither.

    Examples
    --------
    >>> lo, hi = merge_intervals(np.array([0.0, 1.0, 5.0, 2.0]), np.array([2.0, 3.0, 6.0, 1.0]))
    >>> lo.tolist(), hi.tolist()
    ([0.0, 5.0], [3.0, 6.0])
    """
    keep = left < right
    lo, hi = left[keep], right[keep]
    if lo.size == 0:
        return lo, hi
    order = np.argsort(lo, kind="stable")
    lo, hi = lo[order], hi[order]
    reach = np.maximum.accumulate(hi)
    start = np.empty(lo.size, dtype=bool)
    start[0] = True
    np.greater_equal(lo[1:], reach[:-1], out=start[1:])
    first = np.flatnonzero(start)
    last = np.empty_like(first)
    last[:-1] = first[1:] - 1
    last[-1] = lo.size - 1
    return lo[first], reach[last]


def nearest_feasible(
    lo: FloatArray, hi: FloatArray, target: float, prefer: str = "low"
) -> tuple[float | None, str]:
    """Point of ``R \\ union (lo_i, hi_i)`` (merged, sorted) nearest ``target``.

    Returns ``(alpha, side)`` with side ``"free"`` (target feasible), ``"low"`` or ``"high"``;
    ``(None, "none")`` when the feasible set is empty. Exact ties go to ``prefer``.

    Examples
    --------
    >>> nearest_feasible(np.array([-1.0]), np.array([3.0]), 0.0)
    (-1.0, 'low')
    >>> nearest_feasible(np.array([-1.0]), np.array([1.0]), 0.0, prefer="high")
    (1.0, 'high')
    """
    k = int(np.searchsorted(lo, target, side="left")) - 1
    if k < 0 or not target < hi[k]:
        return float(target), "free"
    a, b = float(lo[k]), float(hi[k])
    fin_a, fin_b = math.isfinite(a), math.isfinite(b)
    if not (fin_a or fin_b):
        return None, "none"
    if not fin_b:
        return a, "low"
    if not fin_a:
        return b, "high"
    da, db = target - a, b - target
    tol = _TIE_RTOL * max(1.0, abs(a), abs(b))
    if abs(da - db) <= tol:
        return (a, "low") if prefer == "low" else (b, "high")
    return (a, "low") if da < db else (b, "high")
