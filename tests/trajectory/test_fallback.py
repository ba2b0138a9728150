"""The safe fallback (issue 14): a search over a tree of input sequences with inflated
predictions; the loop's default when no plan verifies."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.integrate import integrate_inputs
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.trajectory.escape import PredictedObstacle
from coverage_opt.trajectory.fallback import (
    Command,
    PredictionError,
    choose_fallback,
    drive_command,
)
from coverage_opt.trajectory.obstacles import Obstacle
from coverage_opt.trajectory.replan import run_replanning
from coverage_opt.types import Pose

VEH = Vehicle(wheelbase=0.6, wheel_radius=0.15, radius=0.4, max_steer=0.7, speed=1.0)
TS = 0.5


def _true_min_clearance(run, obstacles) -> float:
    t = run.trajectory["t"]
    xy = np.column_stack([run.trajectory["x"], run.trajectory["y"]])
    return min(
        float(np.min(np.hypot(*(xy - ob.position(t)).T))) - VEH.radius - ob.radius
        for ob in obstacles
    )


def test_inflation_grows_with_noise_and_velocity_changes():
    none = PredictionError()
    assert none.inflation([0.0, 3.0]).tolist() == [0.0, 0.0]
    e = PredictionError(0.02, 0.02, 1 / 12, 0.4)
    tau = np.array([0.0, 1.0, 3.0])
    expected = 3 * math.sqrt(2) * (0.02 + 0.02 * tau) + 0.4 / 12 * tau**2
    np.testing.assert_allclose(e.inflation(tau), expected)
    with pytest.raises(InvalidParameterError, match="velocity_sigma"):
        PredictionError(velocity_sigma=-1.0)


def test_a_head_on_mover_makes_the_robot_move_not_hold():
    ob = PredictedObstacle((3.0, 0.0), (-1.0, 0.0), 0.5)
    dec = choose_fallback([0.0, 0.0, 0.0, 0.0], [ob], VEH, TS, goal=(6.0, 0.0))
    # standing is hit at 2.1 s (3 m - 0.9 m at 1 m/s); the chosen sequence is clear for the
    # whole horizon
    assert dec.hold["t_safe"] == pytest.approx(2.1) and dec.hold["clearance"] < 0.0
    assert not dec.unsafe and dec.t_safe == pytest.approx(dec.horizon)
    assert any(c.speed != 0.0 for c in dec.sequence)
    assert dec.evaluated > 625 and dec.to_dict()["method"] == "tree"


def test_a_safe_hold_is_chosen_and_free_space_holds():
    dec = choose_fallback([0.0, 0.0, 0.0, 0.0], [], VEH, TS, goal=(6.0, 0.0))
    assert dec.kind == "hold" and not dec.unsafe
    far = PredictedObstacle((30.0, 0.0), (-1.0, 0.0), 0.5)
    assert choose_fallback([0.0, 0.0, 0.0, 0.2], [far], VEH, TS).kind == "hold"
    # off the plan (stand_steer = 0) standing straightens the wheels instead
    dec = choose_fallback([0.0, 0.0, 0.0, 0.2], [far], VEH, TS, stand_steer=0.0)
    assert dec.kind == "straighten" and dec.sequence[0] == Command(0.0, 0.0)


def test_inflation_turns_a_near_miss_into_a_threat():
    # passes 0.1 m clear of the standing robot: safe without inflation, not with noisy sensing
    ob = PredictedObstacle((-2.0, 1.0), (1.0, 0.0), 0.5)
    plain = choose_fallback([0.0, 0.0, 0.0, 0.0], [ob], VEH, TS, target=0.05)
    assert plain.kind == "hold" and plain.hold["clearance"] == pytest.approx(0.1, abs=1e-3)
    noisy = choose_fallback(
        [0.0, 0.0, 0.0, 0.0], [ob], VEH, TS, target=0.05,
        prediction=PredictionError(0.05, 0.05, 0.1, 0.5),
    )
    assert noisy.hold["clearance"] < 0.0 and noisy.kind == "escape" and not noisy.unsafe


def test_the_region_is_kept_and_limits_hold_on_the_driven_step():
    # the robot faces a wall 1 m ahead; the mover comes from behind: going forward leaves Omega
    region = shapely.box(-10.0, -10.0, 1.0, 10.0)
    ob = PredictedObstacle((-3.5, 0.0), (1.2, 0.0), 0.5)
    q0 = np.array([0.0, 0.0, 0.0, 0.0])
    dec = choose_fallback(q0, [ob], VEH, TS, region=region)
    assert dec.admissible and not dec.unsafe
    tt = np.linspace(0.0, TS, 11)
    qs, us = drive_command(VEH, q0, tt, dec.sequence[0], dec.steer_rate, max_step=TS)
    assert np.all(np.abs(us[:, 1]) <= VEH.max_steer_rate + 1e-12)
    assert np.all(np.abs(us[:, 0]) * VEH.wheel_radius <= VEH.speed + 1e-12)
    assert np.all(np.abs(qs[:, 3]) <= VEH.max_steer + 1e-12)
    assert float(np.max(shapely.distance(region, shapely.points(qs[:, :2])))) == 0.0
    # the search's RK4 prediction of the step's end matches scipy's integration
    np.testing.assert_allclose(qs[-1], dec.end_state, atol=1e-4)


def test_drive_command_follows_model_12():
    q0 = np.array([1.0, 2.0, 0.3, -0.2])
    tt = np.linspace(0.0, TS, 26)
    cmd = Command(-0.5, 0.6)
    qs, us = drive_command(VEH, q0, tt, cmd, 1.5, max_step=TS)
    switch = 0.8 / 1.5  # beyond the step: the ramp lasts the whole step
    assert switch > TS
    ref = integrate_inputs(VEH, q0, tt, lambda _t: (-0.5 / VEH.wheel_radius, 1.5))
    np.testing.assert_allclose(qs, ref, atol=1e-9)
    np.testing.assert_allclose(us[:, 1], 1.5)


def test_mirrored_state_uses_the_real_body_disk():
    # a mirrored car at (1, 0) heading pi: its real body disk is at (1, 0) - 0.6 (cos pi, 0)
    # = (1.6, 0); an obstacle touching (1.6, 0) but not (1, 0) makes standing unsafe
    ob = PredictedObstacle((2.6, 0.0), (0.0, 0.0), 0.5)
    q0 = [1.0, 0.0, math.pi, 0.0]
    plain = choose_fallback(q0, [ob], VEH, TS)
    mirrored = choose_fallback(q0, [ob], VEH, TS, mirrored=True)
    assert plain.hold["clearance"] == pytest.approx(0.7, abs=1e-9)
    assert mirrored.hold["clearance"] == pytest.approx(0.1, abs=1e-9)


def test_bad_input_is_one_clear_error():
    with pytest.raises(InvalidParameterError, match="horizon_steps"):
        choose_fallback([0, 0, 0, 0], [], VEH, TS, horizon_steps=2)
    with pytest.raises(InvalidParameterError, match="state"):
        choose_fallback([0, 0, 0], [], VEH, TS)
    with pytest.raises(InvalidParameterError, match="speed_levels"):
        choose_fallback([0, 0, 0, 0], [], VEH, TS, speed_levels=(2.0,))
    with pytest.raises(InvalidParameterError, match="fallback"):
        run_replanning(Pose(0, 0, 0), Pose(5, 0, 0), VEH, fallback="wishful")


def test_loop_escapes_a_mover_driving_at_the_stopped_robot():
    # a parked obstacle blocks the goal until 9 s; a second mover comes straight down at the
    # start: the library's hold test held into it before issue 13; the tree fallback moves
    park = Obstacle((6.0, 0.0), 0.4, (0.0, 0.0), schedule=((9.0, 0.0, 2.0),))
    mover = Obstacle((0.0, 6.0), 0.4, (0.0, -1.0))
    obstacles = [park, mover]
    run = run_replanning(Pose(0, 0, 0), Pose(6, 0, 0), VEH, obstacles, t_arrival=7.0)
    tree = [f for f in run.fallbacks if f.data is not None and f.data.get("method") == "tree"]
    assert tree and any(f.kind == "escape" for f in tree)
    assert not any(f.kind in ("hold_unsafe", "previous_plan") for f in run.fallbacks)
    assert _true_min_clearance(run, obstacles) > 0.0
    assert run.max_abs_u2 <= VEH.max_steer_rate + 1e-9
    assert run.max_abs_phi <= VEH.max_steer + 1e-9
    # every decision fits in the sampling period with a wide margin
    assert all(f.data["plan_time_s"] < TS for f in tree)


def test_loop_runs_without_threats_are_the_same_for_both_fallbacks():
    # free space and a static obstacle beside the leg: no fallback fires, the trajectories
    # are identical
    for obstacles in ((), (Obstacle((5.0, 1.0), 0.5),)):
        a = run_replanning(Pose(0, 0, 0), Pose(10, 2, 0.3), VEH, obstacles, t_arrival=12.0)
        b = run_replanning(
            Pose(0, 0, 0), Pose(10, 2, 0.3), VEH, obstacles, t_arrival=12.0,
            fallback="primitives",
        )
        assert not a.fallbacks and not b.fallbacks
        for key in ("t", "x", "y", "theta", "phi", "u1", "u2"):
            np.testing.assert_array_equal(a.trajectory[key], b.trajectory[key])
