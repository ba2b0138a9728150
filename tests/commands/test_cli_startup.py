"""Building the command-line parser stays light (issue 18: ``patrol --json`` near the library)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_segment_solver_choices_are_the_solver_registry() -> None:
    from coverage_opt.commands.segment import SOLVERS
    from coverage_opt.trajectory.solvers import SOLVER_NAMES

    assert SOLVERS == SOLVER_NAMES


def test_building_the_parser_does_not_import_the_trajectory_stage() -> None:
    code = (
        "import sys, json; from coverage_opt.cli import build_parser; build_parser(); "
        "print(json.dumps(sorted(m for m in sys.modules if m.startswith(('coverage_opt.', "
        "'scipy.optimize', 'casadi', 'cvxpy', 'distributed')))))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout
    loaded = json.loads(out)
    heavy = [m for m in loaded if m.startswith(("coverage_opt.trajectory", "coverage_opt.sim",
                                                "scipy.optimize", "casadi", "cvxpy",
                                                "distributed"))]
    assert heavy == [], heavy
