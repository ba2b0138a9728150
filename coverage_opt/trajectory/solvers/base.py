"""The solver contract (design B3): a Protocol, capability flags and shared plain helpers.

Every adapter only *translates* a :class:`~coverage_opt.trajectory.problem.TrajectoryProblem`
into its backend and maps the backend's status to :class:`SolverStatus`; no adapter builds
constraints of its own. Adapters share no code beyond the helpers below.

Common options (every solver accepts them; unknown keys are an error):

``warm_a6`` : float or None
    ``a6`` of the previous plan of the same leg [1/m^5]. A re-plan's family contains the
    previous polynomial (same goal, boundary data taken on it), so this is the natural warm
    start (``ipopt``) and side hint. Default: none (first plan: start from ``alpha_star``).
``warm_alpha`` : sequence of float or None
    The previous plan as a member of *this* problem's family (its ``p`` normalised
    coefficients; the re-planning loop's tracked member), the warm start when ``p > 1``
    (``a6`` alone does not fix a member then). Default: none.
``prefer`` : {"low", "high"} or None
    Side taken at the previous re-plan, used to break exact ties between the two ends of a
    forbidden interval (``"low"`` = smaller ``alpha`` = pass on the +y/left side). Default
    ``"low"``.
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Mapping
from typing import Any, Protocol, runtime_checkable

import numpy as np

from coverage_opt.errors import InvalidParameterError
from coverage_opt.trajectory.problem import TrajectoryProblem
from coverage_opt.trajectory.result import SolverResult, SolverStatus

__all__ = [
    "A6Solver",
    "COMMON_OPTIONS",
    "check_options",
    "modules_available",
    "make_result",
    "side_of",
]

COMMON_OPTIONS: dict[str, Any] = {"warm_a6": None, "warm_alpha": None, "prefer": None}
"""Options every solver accepts, with their defaults."""


@runtime_checkable
class A6Solver(Protocol):
    """What every ``a6`` solver provides.

    Attributes
    ----------
    name : str
        Registry key.
    exact : bool
        The answer is the global optimum over the sampled feasible set (or a proof of
        infeasibility).
    handles_moving_obstacles : bool
    has_lower_bound : bool
        Reports a proven lower bound on the optimal index.
    required_modules : tuple of str
        Python modules the backend needs.
    default_options : Mapping
        Accepted option keys with their defaults (including :data:`COMMON_OPTIONS`).
    """

    name: str
    exact: bool
    handles_moving_obstacles: bool
    has_lower_bound: bool
    required_modules: tuple[str, ...]
    default_options: Mapping[str, Any]

    def is_available(self) -> bool:
        """Whether the backend can be imported."""
        ...

    def solve(
        self, problem: TrajectoryProblem, *, options: Mapping[str, Any] | None = None
    ) -> SolverResult:
        """Choose ``alpha`` for ``problem``; never raises for infeasibility."""
        ...


def modules_available(modules: tuple[str, ...]) -> bool:
    """True when every module in ``modules`` can be found (without importing it)."""
    return all(importlib.util.find_spec(m) is not None for m in modules)


def check_options(
    solver: str, defaults: Mapping[str, Any], options: Mapping[str, Any] | None
) -> dict[str, Any]:
    """Merge ``options`` over ``defaults``; unknown keys and bad common values raise.

    Raises
    ------
    InvalidParameterError
        Naming the unknown key and the accepted ones, or the bad value.
    """
    merged = dict(defaults)
    for key, value in (options or {}).items():
        if key not in defaults:
            raise InvalidParameterError(
                f"solver {solver!r} has no option {key!r}; accepted: {sorted(defaults)}"
            )
        merged[key] = value
    if merged.get("prefer") not in (None, "low", "high"):
        raise InvalidParameterError(
            f"option 'prefer' must be 'low', 'high' or None, got {merged['prefer']!r}"
        )
    warm = merged.get("warm_a6")
    if warm is not None and not (isinstance(warm, int | float) and math.isfinite(warm)):
        raise InvalidParameterError(f"option 'warm_a6' must be a finite number, got {warm!r}")
    vec = merged.get("warm_alpha")
    if vec is not None:
        try:
            arr = np.asarray(vec, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            arr = np.array([np.nan])
        if arr.size == 0 or not np.all(np.isfinite(arr)):
            raise InvalidParameterError(
                f"option 'warm_alpha' must be a sequence of finite numbers, got {vec!r}"
            )
    return merged


def side_of(problem: TrajectoryProblem, alpha: float, tol: float = 1e-9) -> str:
    """``"low"``/``"high"`` when ``alpha`` is below/above ``alpha_star``, else ``"free"``."""
    scale = max(1.0, abs(problem.alpha_star))
    if alpha < problem.alpha_star - tol * scale:
        return "low"
    if alpha > problem.alpha_star + tol * scale:
        return "high"
    return "free"


def make_result(
    problem: TrajectoryProblem,
    solver: str,
    status: SolverStatus,
    alpha: Any,
    *,
    lower_bound: float | None = None,
    solve_time_s: float = 0.0,
    build_time_s: float = 0.0,
    iterations: int | None = None,
    message: str = "",
    details: Mapping[str, Any] | None = None,
) -> SolverResult:
    """Build a :class:`SolverResult`, filling ``a6`` and ``objective`` from ``alpha``.

    ``alpha`` is a number (``p = 1``), the ``p`` coefficients, or ``None``; a non-finite
    answer is no answer.
    """
    coefficients: tuple[float, ...] | None = None
    if alpha is not None:
        vec = np.asarray(alpha, dtype=float).reshape(-1)
        if vec.size == 0 or not np.all(np.isfinite(vec)):
            alpha = None
        elif problem.free_coefficients > 1:
            coefficients = tuple(float(v) for v in vec)
            alpha = vec
        else:
            alpha = float(vec[0])
    return SolverResult(
        status=status,
        solver=solver,
        alpha=None if alpha is None else float(np.asarray(alpha).reshape(-1)[0]),
        a6=None if alpha is None else problem.a6_from_alpha(alpha),
        objective=None if alpha is None else float(problem.objective(alpha)),
        lower_bound=None if lower_bound is None else float(lower_bound),
        solve_time_s=float(solve_time_s),
        build_time_s=float(build_time_s),
        iterations=iterations,
        message=message,
        details=dict(details or {}),
        coefficients=coefficients,
    )
