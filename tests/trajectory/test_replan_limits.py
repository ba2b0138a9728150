"""Limits of the re-planning loop (issue 16): ``t_limit`` ends a leg inside it, the sample
count is checked before the leg starts, and the simulation's ``max_time`` holds inside legs."""

from __future__ import annotations

import pytest

from coverage_opt.errors import LimitError
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.trajectory.replan import MAX_LEG_SAMPLES, run_replanning
from coverage_opt.types import Pose

VEH = Vehicle(wheelbase=0.6, wheel_radius=0.15, radius=0.3, max_steer=0.7)


def test_t_limit_stops_a_leg_at_the_first_step_boundary_after_it() -> None:
    full = run_replanning(Pose(0, 0, 0), Pose(20.0, 0.5, 0.0), VEH, sample_period=0.5, dt=0.1)
    assert full.arrived and full.trajectory["t"][-1] > 15.0
    cut = run_replanning(
        Pose(0, 0, 0), Pose(20.0, 0.5, 0.0), VEH, sample_period=0.5, dt=0.1, t_limit=3.2
    )
    assert not cut.arrived
    t_end = cut.trajectory["t"][-1]
    assert 3.2 <= t_end <= 3.2 + 0.5 + 1e-9
    assert cut.fallbacks[-1].kind == "abort" and "time limit 3.2 s" in cut.fallbacks[-1].detail
    assert not cut.fallbacks[-1].unsafe
    # the part driven is the same as in the full run
    n = len(cut.trajectory["t"])
    assert cut.trajectory["x"][: n - 1].tolist() == full.trajectory["x"][: n - 1].tolist()


def test_samples_of_a_leg_are_checked_before_it_starts() -> None:
    with pytest.raises(LimitError, match="MAX_LEG_SAMPLES"):
        run_replanning(Pose(0, 0, 0), Pose(20.0, 0.5, 0.0), VEH, dt=1e-9)
    # the limit counts the samples up to t_limit when that comes first
    dt = 60.0 / MAX_LEG_SAMPLES * 4
    run = run_replanning(
        Pose(0, 0, 0), Pose(20.0, 0.5, 0.0), VEH, dt=dt, sample_period=0.5, t_limit=1.0
    )
    assert not run.arrived


def test_max_time_holds_inside_a_leg_of_a_simulation() -> None:
    # issue 16: a 200 s limit gave a 1403 s run; here the first leg alone takes ~40 s
    from coverage_opt.scenario.spec import parse_scenario
    from coverage_opt.sim.simulation import patrol_config, simulate

    text = """
name = "one-long-leg"
[robot]
wheelbase = 0.6
radius = 0.3
max_steer = 0.7
speed = 1.0
start = [1.0, 1.0, 0.0]
[region]
polygon = [[0, 0], [44, 0], [44, 2], [0, 2]]
[coverage]
radius = 20.0
mode = "paper"
[planner]
samples = 30
sample_period = 1.0
[simulation]
dt = 0.5
max_time = 6.0
"""
    run = simulate(patrol_config(parse_scenario(text)))
    assert run.result.stopped == "time limit"
    assert run.result.t[-1] <= 6.0 + 1.0 + 1e-9  # at most one sample period after max_time
    assert any(f.get("message", "").startswith("time limit") for f in run.result.fallbacks)
