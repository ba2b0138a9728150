"""Stage 4: choosing the free coefficient ``a6`` of a leg among moving obstacles.

One problem description (:mod:`.problem`), one result type (:mod:`.result`), three solvers that
only translate the problem into their backend (:mod:`.solvers`: ``interval``, ``ipopt``,
``socp``), and an independent verifier (:mod:`.verify`) that re-checks any answer densely in
time from the polynomial family and the obstacles, without the solvers' constraint code.

casadi and cvxpy are imported only inside the ``ipopt`` and ``socp`` adapters.
"""

from __future__ import annotations

from coverage_opt.trajectory.problem import MeasuredObstacle, TrajectoryProblem, build_problem
from coverage_opt.trajectory.replan import ReplanRun, run_replanning
from coverage_opt.trajectory.result import SolverResult, SolverStatus
from coverage_opt.trajectory.solvers import REGISTRY, get_solver
from coverage_opt.trajectory.verify import Verification, verify, verify_result

__all__ = [
    "MeasuredObstacle",
    "TrajectoryProblem",
    "build_problem",
    "SolverResult",
    "REGISTRY",
    "get_solver",
    "ReplanRun",
    "run_replanning",
    "SolverStatus",
    "Verification",
    "verify",
    "verify_result",
]
