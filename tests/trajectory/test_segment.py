"""Tests of run_segment and the ``coverage-opt segment`` command."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from coverage_opt.cli import main
from coverage_opt.errors import InvalidParameterError, ScenarioError, UnknownSolverError
from coverage_opt.motion.leg import plan_leg
from coverage_opt.scenario.spec import load_scenario, parse_scenario
from coverage_opt.trajectory.segment import run_segment, sample_times

SCENARIOS = Path(__file__).resolve().parents[2] / "experiments" / "scenarios"
KEYS = {"t", "x", "y", "theta", "phi", "u1", "u2"}


def run_cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("name", ["straight-line", "s-curve", "heading-80deg", "short-leg"])
def test_segment_json(capsys: pytest.CaptureFixture[str], name: str) -> None:
    path = SCENARIOS / f"{name}.toml"
    code, out, err = run_cli(capsys, "segment", "--scenario", str(path), "--json", "--dt", "0.05")
    assert code == 0, err
    doc = json.loads(out)
    assert {"status", "a6", "objective", "trajectory", "verification"} <= set(doc)
    check = doc["verification"]
    if name == "short-leg":
        # the unconstrained a6* of the 1.9 m leg needs |u2| = 2.33 rad/s, more than the
        # default 1.5 rad/s servo: reported, not hidden (a solver would choose another a6)
        assert doc["status"] == "violates_limits" and not check["steer_rate_ok"]
        assert check["max_abs_u2"] > check["max_steer_rate"] == 1.5
    else:
        assert doc["status"] == "optimal" and check["limits_ok"]
    assert doc["obstacles_ignored"] == 0
    traj = doc["trajectory"]
    assert set(traj) == KEYS
    t = np.array(traj["t"])
    assert len({len(v) for v in traj.values()}) == 1
    assert t[0] == 0.0 and t[-1] == pytest.approx(doc["t_arrival"])
    np.testing.assert_allclose(np.diff(t)[:-1], 0.05, rtol=1e-9)
    check = doc["verification"]
    assert check["max_deviation"] <= 1e-6 and check["end_error"] <= 1e-6
    assert check["max_abs_phi"] <= check["max_steer"]
    # a6 is the unconstrained minimiser of the scenario's index (closed form, method notes §5)
    sc = load_scenario(path)
    seg = sc.segment
    assert seg is not None
    plan = plan_leg(seg.start, seg.goal, sc.vehicle, t_arrival=seg.duration)
    za, zb = plan.z_start, plan.z_goal
    d = zb[0] - za[0]
    if sc.planner.index == "length":
        a6 = 11 / (12 * d**5) * (8 * (za[2] - zb[2]) + d * (za[1] + zb[1]))
    else:
        a6 = 3 / (4 * d**5) * (2 * (za[2] - zb[2]) + d * (za[1] + zb[1]))
    assert doc["a6"] == pytest.approx(a6, rel=1e-9, abs=1e-15)
    # the trajectory ends at the goal pose
    assert (traj["x"][-1], traj["y"][-1], traj["theta"][-1]) == pytest.approx(
        (seg.goal.x, seg.goal.y, seg.goal.theta), abs=1e-9
    )


def test_segment_with_obstacles_says_they_are_ignored(capsys: pytest.CaptureFixture[str]) -> None:
    path = SCENARIOS / "straight-10m.toml"
    code, out, _ = run_cli(capsys, "segment", "--scenario", str(path), "--json")
    assert code == 0
    doc = json.loads(out)
    assert doc["obstacles_ignored"] == 1 and doc["status"] == "obstacles_ignored"
    assert "ignored" in doc["message"] and doc["solver"] is None
    assert len(doc["trajectory"]["t"]) == 1201  # 12 s every 0.01 s


def test_segment_text_output(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(capsys, "segment", "--scenario", str(SCENARIOS / "long-leg.toml"))
    assert code == 0
    assert "max deviation" in out and "status        optimal" in out


def test_segment_errors_exit_2(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, _, err = run_cli(capsys, "segment", "--scenario", str(tmp_path / "nope.toml"), "--json")
    assert code == 2 and "cannot read scenario file" in err and "Traceback" not in err
    bad = tmp_path / "bad.toml"
    bad.write_text("[robot]\nmax_steer = 'abc'\n")
    code, _, err = run_cli(capsys, "segment", "--scenario", str(bad))
    assert code == 2 and "robot.max_steer: expected a number" in err
    noseg = tmp_path / "noseg.toml"
    noseg.write_text("name = 'x'\n")
    code, _, err = run_cli(capsys, "segment", "--scenario", str(noseg))
    assert code == 2 and "no [segment] table" in err
    backwards = tmp_path / "back.toml"
    backwards.write_text("[segment]\nstart = [0, 0, 0]\ngoal = [10, 0, 3.14159]\n")
    code, _, err = run_cli(capsys, "segment", "--scenario", str(backwards))
    assert code == 2 and "goal pose heading" in err
    code, _, err = run_cli(
        capsys, "segment", "--scenario", str(SCENARIOS / "s-curve.toml"), "--dt", "0"
    )
    assert code == 2 and "dt must be" in err


def test_run_segment_library_interface() -> None:
    sc = parse_scenario(
        "[segment]\nstart = [0, 0, 0]\ngoal = [6, 1, 0.2]\n[robot]\nmax_steer = 0.05\n"
    )
    doc = run_segment(sc, dt=0.5)
    assert doc["status"] == "violates_limits" and "max_steer" in doc["message"]
    assert doc["verification"]["steer_ok"] is False
    with pytest.raises(UnknownSolverError, match="interval, ipopt, socp"):
        run_segment(sc, solver="simplex")
    with pytest.raises(ScenarioError):
        run_segment(parse_scenario(""))


def test_sample_times() -> None:
    np.testing.assert_allclose(sample_times(1.0, 2.0, 0.1), np.linspace(1.0, 2.0, 11))
    assert sample_times(0.0, 1.0, 0.3).tolist() == pytest.approx([0.0, 0.3, 0.6, 0.9, 1.0])
    assert sample_times(0.0, 0.5, 2.0).tolist() == [0.0, 0.5]
    with pytest.raises(InvalidParameterError, match="dt"):
        sample_times(0.0, 1.0, -0.1)
    with pytest.raises(InvalidParameterError, match="larger dt"):
        sample_times(0.0, 1e4, 1e-3)
