"""coverage_opt: coverage patrol planning for a car-like robot among moving obstacles.

The pipeline, one subpackage per stage (value types flow between them):

1. :mod:`coverage_opt.cover` -- region -> minimum-area rectangle -> hexagonal disk cover, with
   an exact coverage certificate (:func:`cover_region` -> :class:`DiskCover`);
2. :mod:`coverage_opt.patrol` -- disk centres -> a spiral patrol route with headings
   (:func:`plan_patrol` -> :class:`PatrolPath`, checked by :func:`check_patrol`);
3. :mod:`coverage_opt.motion` -- the car (model (12), chained form) and the polynomial legs
   between poses (:class:`Vehicle`, :func:`plan_leg` -> :class:`LegPlan`, :func:`verify_leg`);
4. :mod:`coverage_opt.trajectory` -- the free coefficients among moving obstacles: one
   problem, three solvers, one verifier, re-planning every ``Ts`` (:func:`build_problem`,
   :func:`get_solver`, :func:`verify`, :func:`run_replanning`);
5. :mod:`coverage_opt.sim` -- the closed-loop patrol and its independent metrics
   (:func:`simulate` -> :class:`PatrolRun`);
6. :mod:`coverage_opt.experiments` -- the resumable experiment runner and the PDF report
   (:func:`run_experiment`, :func:`build_report`).

Scenario files are read by :mod:`coverage_opt.scenario` (:func:`load_scenario`); benchmarks
live in :mod:`coverage_opt.bench`, the command line in :mod:`coverage_opt.commands`.

The names below are the small flat public face of the package. They are loaded on first use,
so ``import coverage_opt`` stays light: it imports none of casadi, cvxpy, matplotlib, scipy or
shapely.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

# public name -> defining subpackage (each subpackage re-exports it)
_PUBLIC: dict[str, str] = {
    # errors and shared value types
    "CoverageOptError": "coverage_opt.errors",
    "InvalidParameterError": "coverage_opt.errors",
    "InvalidRegionError": "coverage_opt.errors",
    "ScenarioError": "coverage_opt.errors",
    "SingularityError": "coverage_opt.errors",
    "UnknownSolverError": "coverage_opt.errors",
    "SolverUnavailableError": "coverage_opt.errors",
    "Pose": "coverage_opt.types",
    # 1. cover
    "Region": "coverage_opt.cover",
    "load_region": "coverage_opt.cover",
    "OrientedRect": "coverage_opt.cover",
    "min_area_rectangle": "coverage_opt.cover",
    "DiskCover": "coverage_opt.cover",
    "cover_region": "coverage_opt.cover",
    "CoverageCertificate": "coverage_opt.cover",
    "certify": "coverage_opt.cover",
    "coverage_radius": "coverage_opt.cover",
    "density_table": "coverage_opt.cover",
    # 2. patrol
    "PatrolPath": "coverage_opt.patrol",
    "plan_patrol": "coverage_opt.patrol",
    "check_patrol": "coverage_opt.patrol",
    # 3. motion
    "Vehicle": "coverage_opt.motion",
    "PolynomialFamily": "coverage_opt.motion",
    "LegFrame": "coverage_opt.motion",
    "LegPlan": "coverage_opt.motion",
    "plan_leg": "coverage_opt.motion",
    "replan": "coverage_opt.motion",
    "integrate_inputs": "coverage_opt.motion",
    "verify_leg": "coverage_opt.motion",
    # 4. trajectory
    "Obstacle": "coverage_opt.trajectory",
    "MeasuredObstacle": "coverage_opt.trajectory",
    "TrajectoryProblem": "coverage_opt.trajectory",
    "build_problem": "coverage_opt.trajectory",
    "SolverResult": "coverage_opt.trajectory",
    "SolverStatus": "coverage_opt.trajectory",
    "get_solver": "coverage_opt.trajectory",
    "verify": "coverage_opt.trajectory",
    "run_replanning": "coverage_opt.trajectory",
    "execute_leg": "coverage_opt.trajectory",
    "run_segment": "coverage_opt.trajectory",
    # 5. closed loop
    "PatrolConfig": "coverage_opt.sim",
    "SimulationOptions": "coverage_opt.sim",
    "PatrolRun": "coverage_opt.sim",
    "simulate": "coverage_opt.sim",
    "patrol_config": "coverage_opt.sim",
    "run_to_dict": "coverage_opt.sim",
    # scenarios and experiments
    "Scenario": "coverage_opt.scenario",
    "load_scenario": "coverage_opt.scenario",
    "load_experiment": "coverage_opt.experiments",
    "run_experiment": "coverage_opt.experiments",
    "build_report": "coverage_opt.experiments",
}

__all__ = [
    "__version__",
    "CoverageOptError",
    "InvalidParameterError",
    "InvalidRegionError",
    "ScenarioError",
    "SingularityError",
    "UnknownSolverError",
    "SolverUnavailableError",
    "Pose",
    "Region",
    "load_region",
    "OrientedRect",
    "min_area_rectangle",
    "DiskCover",
    "cover_region",
    "CoverageCertificate",
    "certify",
    "coverage_radius",
    "density_table",
    "PatrolPath",
    "plan_patrol",
    "check_patrol",
    "Vehicle",
    "PolynomialFamily",
    "LegFrame",
    "LegPlan",
    "plan_leg",
    "replan",
    "integrate_inputs",
    "verify_leg",
    "Obstacle",
    "MeasuredObstacle",
    "TrajectoryProblem",
    "build_problem",
    "SolverResult",
    "SolverStatus",
    "get_solver",
    "verify",
    "run_replanning",
    "execute_leg",
    "run_segment",
    "PatrolConfig",
    "SimulationOptions",
    "PatrolRun",
    "simulate",
    "patrol_config",
    "run_to_dict",
    "Scenario",
    "load_scenario",
    "load_experiment",
    "run_experiment",
    "build_report",
]


def __getattr__(name: str) -> Any:
    """Load a public name from its subpackage on first access (PEP 562)."""
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'coverage_opt' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later accesses skip __getattr__
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


if TYPE_CHECKING:  # static checkers and IDEs see the names eagerly
    from coverage_opt.cover import (
        CoverageCertificate,
        DiskCover,
        OrientedRect,
        Region,
        certify,
        cover_region,
        coverage_radius,
        density_table,
        load_region,
        min_area_rectangle,
    )
    from coverage_opt.errors import (
        CoverageOptError,
        InvalidParameterError,
        InvalidRegionError,
        ScenarioError,
        SingularityError,
        SolverUnavailableError,
        UnknownSolverError,
    )
    from coverage_opt.experiments import build_report, load_experiment, run_experiment
    from coverage_opt.motion import (
        LegFrame,
        LegPlan,
        PolynomialFamily,
        Vehicle,
        integrate_inputs,
        plan_leg,
        replan,
        verify_leg,
    )
    from coverage_opt.patrol import PatrolPath, check_patrol, plan_patrol
    from coverage_opt.scenario import Scenario, load_scenario
    from coverage_opt.sim import (
        PatrolConfig,
        PatrolRun,
        SimulationOptions,
        patrol_config,
        run_to_dict,
        simulate,
    )
    from coverage_opt.trajectory import (
        MeasuredObstacle,
        Obstacle,
        SolverResult,
        SolverStatus,
        TrajectoryProblem,
        build_problem,
        execute_leg,
        get_solver,
        run_replanning,
        run_segment,
        verify,
    )
    from coverage_opt.types import Pose
