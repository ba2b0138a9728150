"""The ``a6`` solvers, by name, in preference order (design B3).

``REGISTRY`` maps the short lowercase names used everywhere (CLI flags, configs,
``SolverResult.solver``, report columns) to one shared solver instance each; the instances cache
compiled backend problems per problem shape, so re-plans reuse them. Insertion order is the
preference order: ``interval`` (exact, numpy only), ``ipopt`` (CasADi), ``socp`` (cvxpy +
Clarabel). casadi and cvxpy are imported only when a solve needs them.
"""

from __future__ import annotations

from coverage_opt.errors import SolverUnavailableError, UnknownSolverError
from coverage_opt.trajectory.solvers.base import A6Solver
from coverage_opt.trajectory.solvers.interval import IntervalSolver
from coverage_opt.trajectory.solvers.nlp_casadi import IpoptSolver
from coverage_opt.trajectory.solvers.socp_cvxpy import SocpSolver

__all__ = ["REGISTRY", "SOLVER_NAMES", "get_solver", "available_solvers", "A6Solver"]

REGISTRY: dict[str, A6Solver] = {
    "interval": IntervalSolver(),
    "ipopt": IpoptSolver(),
    "socp": SocpSolver(),
}
"""Solver name -> shared instance, in preference order."""

SOLVER_NAMES: tuple[str, ...] = tuple(REGISTRY)


def available_solvers() -> list[str]:
    """Names of the solvers whose backends can be imported, in preference order."""
    return [name for name, solver in REGISTRY.items() if solver.is_available()]


def get_solver(name: str) -> A6Solver:
    """Return the registered solver ``name``.

    Raises
    ------
    UnknownSolverError
        If ``name`` is not registered (the message lists the valid names).
    SolverUnavailableError
        If the solver's backend cannot be imported.

    Examples
    --------
    >>> get_solver("interval").name
    'interval'
    >>> get_solver("simplex")
    Traceback (most recent call last):
    ...
    coverage_opt.errors.UnknownSolverError: unknown solver 'simplex'; valid: interval, ipopt, socp
    """
    solver = REGISTRY.get(name) if isinstance(name, str) else None
    if solver is None:
        raise UnknownSolverError(f"unknown solver {name!r}; valid: {', '.join(REGISTRY)}")
    if not solver.is_available():
        modules = ", ".join(solver.required_modules)
        raise SolverUnavailableError(
            f"solver {name!r} needs the Python package(s) {modules}; "
            f"install them (pip install {' '.join(solver.required_modules)})"
        )
    return solver
