"""Stage 4: choosing the free coefficient ``a6`` of a leg among moving obstacles.

One problem description (:mod:`.problem`), one result type (:mod:`.result`), three solvers that
only translate the problem into their backend (:mod:`.solvers`: ``interval``, ``ipopt``,
``socp``), and an independent verifier (:mod:`.verify`) that re-checks any answer densely in
time from the polynomial family and the obstacles, without the solvers' constraint code.

In: a leg (start, goal, :class:`~coverage_opt.motion.vehicle.Vehicle`) and moving
:class:`Obstacle` s (or what a sensor reports of them). Out: a :class:`ReplanRun` (the leg
driven with re-planning every ``Ts``, every plan and fallback recorded) or, for one plan, a
:class:`SolverResult` checked by :func:`verify`.

Modules:

* :mod:`.obstacles` -- :class:`Obstacle`: piecewise-constant velocity schedules, measurement;
* :mod:`.problem` -- :class:`TrajectoryProblem`, :func:`build_problem` (any number ``p`` of free
  coefficients, the steering-rate rows, the tracking objective of a re-plan), with the rows
  of :mod:`.clearance` and :mod:`.steering` and the inputs of :mod:`.inputs`
  (:class:`MeasuredObstacle`, :class:`ReferencePath`);
* :mod:`.result` -- :class:`SolverResult`, :class:`SolverStatus`;
* :mod:`.solvers` -- the ``a6`` solvers and their registry (:func:`get_solver`);
* :mod:`.verify` -- the independent verifier (:func:`verify`, :func:`verify_result`);
* :mod:`.escape` -- the escape fallback: motion primitives scored by predicted clearance;
* :mod:`.measure` -- what the loop measures, predicted and true clearances;
* :mod:`.records` -- :class:`ReplanRun` and the records of its plans, fallbacks and steps;
* :mod:`.replan` -- the re-planning loop (:func:`run_replanning`, :func:`execute_leg`);
* :mod:`.segment` -- a scenario's single ``[segment]`` leg (behind ``coverage-opt segment``).

casadi and cvxpy are imported only inside the ``ipopt`` and ``socp`` adapters.
"""

from __future__ import annotations

from coverage_opt.trajectory.escape import (
    EscapeCandidate,
    EscapeDecision,
    EscapePrimitive,
    PredictedObstacle,
    choose_escape,
    drive_primitive,
    escape_primitives,
    predicted_clearance,
    primitive_inputs,
)
from coverage_opt.trajectory.measure import measure_obstacles
from coverage_opt.trajectory.obstacles import Obstacle
from coverage_opt.trajectory.problem import (
    MeasuredObstacle,
    ReferencePath,
    TrajectoryProblem,
    build_problem,
)
from coverage_opt.trajectory.records import FallbackRecord, ReplanRecord, ReplanRun, StepRecord
from coverage_opt.trajectory.replan import execute_leg, run_replanning
from coverage_opt.trajectory.result import SolverResult, SolverStatus
from coverage_opt.trajectory.segment import plan_segment, replan_segment, run_segment
from coverage_opt.trajectory.solvers import REGISTRY, get_solver
from coverage_opt.trajectory.verify import Verification, verify, verify_result

__all__ = [
    "Obstacle",
    "MeasuredObstacle",
    "ReferencePath",
    "TrajectoryProblem",
    "build_problem",
    "SolverResult",
    "REGISTRY",
    "get_solver",
    "ReplanRun",
    "ReplanRecord",
    "FallbackRecord",
    "StepRecord",
    "run_replanning",
    "execute_leg",
    "measure_obstacles",
    "SolverStatus",
    "Verification",
    "verify",
    "verify_result",
    "EscapePrimitive",
    "EscapeCandidate",
    "EscapeDecision",
    "PredictedObstacle",
    "escape_primitives",
    "primitive_inputs",
    "drive_primitive",
    "predicted_clearance",
    "choose_escape",
    "plan_segment",
    "run_segment",
    "replan_segment",
]
