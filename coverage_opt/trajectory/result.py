"""One result type for every ``a6`` solver (design B3): a status, never an exception.

Solvers return a :class:`SolverResult` for every outcome: an optimum, a feasible point without an
optimality proof, infeasibility, an inaccurate answer, an iteration/time limit or a backend
failure. Only caller misuse (bad options, unknown solver, missing backend) raises.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["SolverStatus", "SolverResult"]


class SolverStatus(enum.Enum):
    """Outcome of a solve.

    Members
    -------
    OPTIMAL
        A feasible ``a6`` with the solver's optimality guarantee (global for ``interval``,
        gap-closed for ``socp``).
    FEASIBLE
        A feasible ``a6`` whose optimality is not proven (IPOPT's local KKT point, the SOCP
        restriction with a positive gap).
    INFEASIBLE
        No feasible ``a6`` (proven for ``interval`` and the SOCP relaxation; for ``ipopt`` and
        the SOCP restriction the message says when it is only local).
    INACCURATE
        The backend stopped with reduced accuracy; the ``a6`` is reported but not trusted.
    LIMIT
        Iteration or time limit reached.
    ERROR
        The backend failed.
    """

    OPTIMAL = "optimal"
    FEASIBLE = "feasible"
    INFEASIBLE = "infeasible"
    INACCURATE = "inaccurate"
    LIMIT = "limit"
    ERROR = "error"

    @property
    def ok(self) -> bool:
        """True for :attr:`OPTIMAL` and :attr:`FEASIBLE` (an ``a6`` that may be driven)."""
        return self in (SolverStatus.OPTIMAL, SolverStatus.FEASIBLE)


@dataclass(frozen=True, slots=True)
class SolverResult:
    """What a solver returns.

    Attributes
    ----------
    status : SolverStatus
    solver : str
        Registry name (``"interval"``, ``"ipopt"``, ``"socp"``).
    alpha : float or None
        Normalised coefficient ``alpha = a6 D^6`` [m]; ``None`` when there is no answer. With
        ``p > 1`` free coefficients: the first one (all of them in :attr:`coefficients`).
    a6 : float or None
        Raw (first) coefficient [1/m^5].
    objective : float or None
        Index ``J`` at ``alpha``.
    lower_bound : float or None
        A proven lower bound on the optimal index (``interval``: equals the objective;
        ``socp``: the relaxation optimum; ``ipopt``: none).
    solve_time_s : float
        Wall time of the solve, excluding :attr:`build_time_s` [s].
    build_time_s : float
        Wall time this call spent building backend structures (0 when a cached compiled
        solver was reused) [s].
    iterations : int or None
        Backend iterations (``None`` where not meaningful).
    message : str
    details : Mapping
        Backend extras (native status, gap, relaxation ``alpha``, multistart runs, ...).
    coefficients : tuple of float or None
        Every normalised coefficient of the answer when the problem has ``p > 1`` (``None``
        for ``p = 1``, where :attr:`alpha` is the answer).
    """

    status: SolverStatus
    solver: str
    alpha: float | None = None
    a6: float | None = None
    objective: float | None = None
    lower_bound: float | None = None
    solve_time_s: float = 0.0
    build_time_s: float = 0.0
    iterations: int | None = None
    message: str = ""
    details: Mapping[str, Any] = field(default_factory=dict)
    coefficients: tuple[float, ...] | None = None

    @property
    def member(self) -> Any:
        """The answer as the plan evaluation methods take it: :attr:`alpha` for ``p = 1``, the
        coefficient array for ``p > 1`` (``None`` without an answer)."""
        if self.alpha is None:
            return None
        if self.coefficients is None or len(self.coefficients) == 1:
            return self.alpha
        return np.array(self.coefficients)

    @property
    def ok(self) -> bool:
        """``status.ok`` and a finite ``alpha``."""
        return self.status.ok and self.alpha is not None and math.isfinite(self.alpha)

    @property
    def gap(self) -> float | None:
        """``objective - lower_bound`` when both are known."""
        if self.objective is None or self.lower_bound is None:
            return None
        return self.objective - self.lower_bound

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form for JSON records (status as its string value; ``coefficients``
        only for ``p > 1``)."""
        out: dict[str, Any] = {
            "status": self.status.value,
            "solver": self.solver,
            "alpha": self.alpha,
            "a6": self.a6,
            "objective": self.objective,
            "lower_bound": self.lower_bound,
            "solve_time_s": self.solve_time_s,
            "build_time_s": self.build_time_s,
            "iterations": self.iterations,
            "message": self.message,
            "details": dict(self.details),
        }
        if self.coefficients is not None:
            out["coefficients"] = list(self.coefficients)
        return out
