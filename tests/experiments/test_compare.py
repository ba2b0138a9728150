"""Smoke tests of ``coverage-opt segment --solver`` and ``coverage-opt compare`` (small)."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from coverage_opt.cli import main  # noqa: E402
from coverage_opt.commands.compare import read_records  # noqa: E402
from coverage_opt.errors import ScenarioError  # noqa: E402
from coverage_opt.experiments.comparison import (  # noqa: E402
    KINDS,
    format_summary,
    generate_cases,
    load_suite,
    parse_suite,
    summarize,
)
from coverage_opt.motion.vehicle import Vehicle  # noqa: E402
from coverage_opt.plotting.solvers import (  # noqa: E402
    draw_alpha_line,
    draw_cost_ratio,
    draw_min_clearance,
    draw_solve_times,
    draw_solver_paths,
)
from coverage_opt.scenario.spec import PlannerSettings  # noqa: E402
from coverage_opt.trajectory.problem import MeasuredObstacle, build_problem  # noqa: E402
from coverage_opt.trajectory.solvers import REGISTRY  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SUITE = ROOT / "experiments" / "solver_comparison.toml"

TINY = """
name = "tiny"
solvers = ["interval", "socp"]
[planner]
samples = 40
sample_period = 1.0
[[cases]]
name = "one-static"
[cases.segment]
start = [0.0, 0.0, 0.0]
goal = [6.0, 0.0, 0.0]
[[cases.obstacles]]
center = [3.0, 0.2]
radius = 0.3
[[cases]]
name = "free"
[cases.segment]
start = [0.0, 0.0, 0.0]
goal = [5.0, 1.0, 0.2]
"""


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_segment_with_solver_json(capsys) -> None:
    path = ROOT / "experiments" / "scenarios" / "straight-10m.toml"
    code, out, _ = run_cli(
        capsys, "segment", "--scenario", str(path), "--solver", "interval", "--json", "--dt", "0.1"
    )
    assert code == 0
    doc = json.loads(out)
    assert doc["solver"] == "interval" and doc["status"] == "optimal"
    assert doc["collision"] is False and doc["min_clearance"] > 0.0
    assert len(doc["replans"]) == 24 and doc["fallbacks"] == []
    first = doc["replans"][0]
    assert {"t", "status", "a6", "objective", "lower_bound", "solve_time_s"} <= set(first)
    traj = doc["trajectory"]
    assert set(traj) == {"t", "x", "y", "theta", "phi", "u1", "u2"} and traj["t"][-1] == 12.0
    assert doc["verification"]["end_error"] < 1e-6


def test_segment_solver_text_and_bad_solver(capsys) -> None:
    path = ROOT / "experiments" / "scenarios" / "straight-10m.toml"
    code, out, _ = run_cli(capsys, "segment", "--scenario", str(path), "--solver", "socp")
    assert code == 0 and "min clearance" in out and "socp" in out
    assert main(["segment", "--scenario", str(path), "--solver", "gurobi"]) == 2
    assert "invalid choice: 'gurobi'" in capsys.readouterr().err


def test_compare_writes_records_resumes_and_summarises(capsys, tmp_path: Path) -> None:
    suite = tmp_path / "tiny.toml"
    suite.write_text(TINY)
    out_dir = tmp_path / "out"
    code, out, err = run_cli(capsys, "compare", "--suite", str(suite), "--out", str(out_dir))
    assert code == 0 and "[4/4]" in err
    records = read_records(out_dir / "records.jsonl")
    assert [(r["scenario"], r["solver"]) for r in records] == [
        ("one-static", "interval"),
        ("one-static", "socp"),
        ("free", "interval"),
        ("free", "socp"),
    ]
    assert all(r["verifier_disagreements"] == 0 and not r["collision"] for r in records)
    # resume: nothing is re-run, the summary is rebuilt from the file
    code, out, err = run_cli(
        capsys, "compare", "--suite", str(suite), "--out", str(out_dir), "--json"
    )
    assert code == 0 and err == ""
    summary = json.loads(out)
    assert summary["scenarios"] == 2 and [r["solver"] for r in summary["solvers"]] == [
        "interval",
        "socp",
    ]
    row = summary["solvers"][0]
    assert row["first_feasible_rate"] == 1.0 and row["collisions"] == 0
    # the summary says what produced it
    assert summary["suite_file"] == str(suite) and summary["solvers_run"] == ["interval", "socp"]
    versions = summary["environment"]["versions"]
    assert versions["numpy"] == np.__version__ and versions["cvxpy"]
    assert records[0]["versions"]["numpy"] == np.__version__
    assert "commit" in summary and records[0]["commit"] == summary["commit"]
    assert (out_dir / "summary.txt").read_text().startswith("solver")
    assert len(read_records(out_dir / "records.jsonl")) == 4


def test_suite_file_has_enough_cases_of_every_kind() -> None:
    suite = load_suite(SUITE)
    gen = [c for c in suite.cases if c.kind != "named"]
    named = [c for c in suite.cases if c.kind == "named"]
    assert len(gen) >= 60 and len(named) >= 5
    assert {c.kind for c in gen} == set(KINDS)
    # p = 1 with every solver, p = 3 with the solvers that optimise several coefficients
    assert suite.solvers == (*REGISTRY, "ipopt_p3", "socp_p3")
    counts = [len(c.scenario.obstacles) for c in gen]
    assert min(counts) == 0 and max(counts) >= 5
    # reproducible: the same seed gives the same scenarios
    again = generate_cases(6, 12, Vehicle(), PlannerSettings(samples=200))
    assert [c.scenario.obstacles for c in again] == [c.scenario.obstacles for c in gen[:12]]


def test_suite_errors() -> None:
    with pytest.raises(ScenarioError, match="unknown solver"):
        parse_suite({"solvers": ["simplex"]})
    with pytest.raises(ScenarioError, match="unknown key"):
        parse_suite({"cases_": []})
    with pytest.raises(ScenarioError, match="generate.kinds"):
        parse_suite({"generate": {"seed": 1, "count": 2, "kinds": ["teleport"]}})
    with pytest.raises(ScenarioError, match="duplicate"):
        parse_suite(
            {
                "generate": {"seed": 1, "count": 1},
                "cases": [
                    {"name": "gen-000-free", "segment": {"start": [0, 0, 0], "goal": [5, 0, 0]}}
                ],
            }
        )


def test_summary_and_figures_from_records(tmp_path: Path) -> None:
    suite = parse_suite(__import__("tomllib").loads(TINY))
    from coverage_opt.experiments.comparison import iter_records

    records = list(iter_records(suite, dt=0.2))
    summary = summarize(records)
    text = format_summary(summary)
    assert "interval" in text and "socp" in text
    socp = next(r for r in summary["solvers"] if r["solver"] == "socp")
    assert socp["gap_median"] is not None and socp["gap_median"] >= -1e-6
    fig, axes = plt.subplots(2, 3)
    assert draw_solve_times(axes[0, 0], records)
    assert draw_cost_ratio(axes[0, 1], records)
    assert draw_min_clearance(axes[0, 2], records)
    prob = build_problem(
        [0, 0, 0, 0], [10, 0, 0, 0], 0, 10, Vehicle(), [MeasuredObstacle((5, 0), (0, 0), 0.3)]
    )
    results = {n: s.solve(prob) for n, s in REGISTRY.items()}
    assert draw_alpha_line(axes[1, 0], prob, results)
    assert draw_solver_paths(axes[1, 1], prob, results)
    plt.close(fig)


# a curved leg whose steering-rate limit (0.15 rad/s) no member of the one-parameter family meets,
# while three free coefficients can (the p = 1 set is empty: interval proves it)
RATE_BOUND = """
name = "p-factor"
solvers = ["interval", "socp"]
free_coefficients = [1, 3]
[[cases]]
name = "tight-rate"
[cases.robot]
wheelbase = 1.0
max_steer = 0.7
max_steer_rate = 0.15
[cases.planner]
samples = 50
sample_period = 1.0
[cases.segment]
start = [0.43879, 0.23971, 0.5]
goal = [6.5, 1.0, 0.0]
duration = 6.0
start_steer = 0.03378
"""


def test_free_coefficients_are_a_factor_of_the_comparison() -> None:
    from coverage_opt.experiments.comparison import iter_records, parse_label, solver_label

    suite = parse_suite(__import__("tomllib").loads(RATE_BOUND))
    # interval has p = 1 only: the labels are the p = 1 names, then NAME_p3
    assert suite.solvers == ("interval", "socp", "socp_p3")
    assert parse_label("socp_p3") == ("socp", 3) and solver_label("ipopt", 2) == "ipopt_p2"
    with pytest.raises(ScenarioError, match="p = 1 only"):
        parse_label("interval_p3")
    with pytest.raises(ScenarioError, match="NAME_pP"):
        parse_label("socp_px")
    with pytest.raises(ScenarioError, match="free_coefficients"):
        parse_suite({"free_coefficients": "3"})
    records = list(iter_records(suite, dt=0.1))
    by = {r["solver"]: r for r in records}
    assert "free_coefficients" not in by["interval"] and by["socp_p3"]["free_coefficients"] == 3
    # the closed form (and socp with p = 1) cannot start this leg; socp with p = 3 can
    assert by["interval"]["first_status"] == "infeasible" and not by["interval"]["first_verified"]
    assert not by["socp"]["first_verified"]
    assert by["socp_p3"]["first_verified"] and len(by["socp_p3"]["first_coefficients"]) == 3
    assert by["socp_p3"]["arrived"] and by["socp_p3"]["max_abs_u2"] <= 0.15
    rows = {r["solver"]: r for r in summarize(records)["solvers"]}
    assert rows["socp_p3"]["first_beyond_interval"] == 1
    assert rows["socp"]["first_beyond_interval"] == 0
    assert rows["socp_p3"]["free_coefficients"] == 3
    assert "socp_p3" in format_summary(summarize(records))
