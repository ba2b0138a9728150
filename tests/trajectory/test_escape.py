"""Tests of the escape fallback: primitives, predicted clearance, choice, closed-loop safety.

The closed-loop checks do not trust the loop's own numbers: the executed trajectory is
re-integrated from the recorded inputs (model (12), scipy directly) and its clearance against
the obstacles' *true* paths is recomputed on a dense time grid.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.vehicle import Vehicle, kinematics
from coverage_opt.trajectory.escape import (
    EscapePrimitive,
    PredictedObstacle,
    choose_escape,
    drive_primitive,
    escape_primitives,
    predicted_clearance,
)
from coverage_opt.trajectory.obstacles import Obstacle
from coverage_opt.trajectory.replan import run_replanning as _run_replanning
from coverage_opt.types import Pose

VEH = Vehicle(wheelbase=1.0, wheel_radius=0.15, radius=0.6, max_steer=0.7)


def run_replanning(*args, **kwargs):
    """The loop with the escape library this module tests (the default is the tree fallback of
    issue 14, tested in test_fallback.py)."""
    return _run_replanning(*args, fallback="primitives", **kwargs)


# ------------------------------------------------------------------ independent checks
def _replay_escapes(run) -> float:
    """Replay every escape step from its record alone (primitive, steering rate) with scipy's
    own integrator; largest mismatch with the executed states [m, rad]."""
    pieces = {float(p[0][0]): p for p in run.pieces}
    worst = 0.0
    for f in run.fallbacks:
        if f.kind != "escape":
            continue
        tt, qq, _ = pieces[float(f.t)]
        cand = f.data["candidates"][f.data["chosen"]]
        rate = f.data["steer_rate"]
        u1 = cand["gear"] * cand["speed"] / VEH.wheel_radius
        delta = cand["steer"] - qq[0, 3]
        switch = f.t + abs(delta) / rate if cand["gear"] else f.t
        u2 = math.copysign(rate, delta) if cand["gear"] else 0.0
        q = qq[0]
        out = [q]
        for lo, hi, u in ((f.t, min(switch, tt[-1]), (u1, u2)), (switch, tt[-1], (u1, 0.0))):
            if hi - lo <= 1e-12:
                continue
            grid = tt[(tt > lo) & (tt <= hi)]
            sol = solve_ivp(
                lambda _t, y, u=u: kinematics(y, u, VEH),
                (lo, hi),
                q,
                t_eval=np.concatenate([grid, [hi]]) if grid.size == 0 or grid[-1] < hi else grid,
                rtol=1e-10,
                atol=1e-12,
            )
            out.extend(sol.y.T[: grid.size])
            q = sol.y[:, -1]
        worst = max(worst, float(np.max(np.abs(np.array(out) - qq))))
    return worst


def _true_clearance(run, obstacles, dt: float = 0.002) -> float:
    """Dense true clearance of the executed guide point (linear between samples)."""
    traj = run.trajectory
    t = np.arange(traj["t"][0], traj["t"][-1], dt)
    x = np.interp(t, traj["t"], traj["x"])
    y = np.interp(t, traj["t"], traj["y"])
    return min(
        float(np.min(np.hypot(x - ob.position(t)[:, 0], y - ob.position(t)[:, 1])))
        - (VEH.radius + ob.radius)
        for ob in obstacles
    )


# ------------------------------------------------------------------ the primitive library
def test_library_and_bad_input() -> None:
    lib = escape_primitives(VEH)
    assert len(lib) == 11 and lib[-1].gear == 0
    assert {p.gear for p in lib} == {-1, 0, 1}
    assert max(abs(p.steer) for p in lib) == pytest.approx(VEH.max_steer)
    with pytest.raises(InvalidParameterError, match="steer_levels"):
        escape_primitives(VEH, 0)
    with pytest.raises(InvalidParameterError, match="sample_period"):
        choose_escape([0, 0, 0, 0], [], VEH, 0.0)
    with pytest.raises(InvalidParameterError, match="horizon_steps"):
        choose_escape([0, 0, 0, 0], [], VEH, 0.5, horizon_steps=0)
    with pytest.raises(InvalidParameterError, match="state"):
        choose_escape([0, 0, 0], [], VEH, 0.5)


@settings(max_examples=30, deadline=None)
@given(
    phi0=st.floats(-0.7, 0.7),
    k=st.integers(0, 10),
    theta=st.floats(-math.pi, math.pi),
)
def test_primitives_are_feasible_and_follow_model_12(phi0, k, theta) -> None:
    veh = Vehicle(wheelbase=1.0, wheel_radius=0.15, radius=0.6, max_steer=0.7, max_steer_rate=1.5)
    prim = escape_primitives(veh)[k]
    tt = np.linspace(0.0, 1.0, 51)
    q0 = np.array([1.0, -2.0, theta, phi0])
    qs, us = drive_primitive(veh, q0, tt, prim, 1.5)
    assert np.all(np.abs(qs[:, 3]) <= veh.max_steer + 1e-12)
    assert np.all(np.abs(us[:, 1]) <= 1.5 + 1e-12)
    assert np.all(np.abs(us[:, 0]) == pytest.approx(prim.speed / veh.wheel_radius))
    # guide-point speed is the nominal one (body disk moves at rho |u1| / cos-free model (12))
    if prim.gear != 0:
        step = np.hypot(*np.diff(qs[:, :2], axis=0).T)
        assert np.all(step <= 1.0 * (tt[1] - tt[0]) * (1.0 + 0.5 * math.tan(0.7)) + 1e-9)
        # the steering reaches its target at the rate limit and stays there
        if abs(prim.steer - phi0) / 1.5 < 0.9:
            assert qs[-1, 3] == pytest.approx(prim.steer, abs=1e-9)
    # independent integration of the same inputs (sample-and-hold is exact: u is piecewise
    # constant and the switch lies on the grid or inside one interval, so compare loosely there)
    sol = solve_ivp(
        lambda t, y: kinematics(
            y,
            (us[0, 0], us[0, 1] if t < abs(prim.steer - phi0) / 1.5 else 0.0),
            veh,
        ),
        (0.0, 1.0),
        q0,
        t_eval=tt,
        rtol=1e-10,
        atol=1e-12,
        max_step=0.01,
    )
    np.testing.assert_allclose(sol.y.T, qs, atol=1e-5)


# ------------------------------------------------------------------ predicted clearance
@settings(max_examples=50, deadline=None)
@given(
    c=st.tuples(st.floats(-5, 5), st.floats(-5, 5)),
    v=st.tuples(st.floats(-2, 2), st.floats(-2, 2)),
    w=st.tuples(st.floats(-1, 1), st.floats(-1, 1)),
)
def test_predicted_clearance_is_the_exact_closest_approach(c, v, w) -> None:
    # a straight robot path and a constant-velocity obstacle: the relative motion is linear,
    # so the piecewise-linear closest approach is exact; compare with a very dense sampling
    tau = np.linspace(0.0, 2.0, 5)
    path = np.outer(tau, w)
    ob = PredictedObstacle(c, v, 0.3)
    dense = np.linspace(0.0, 2.0, 200001)
    rel = np.outer(dense, w) - (np.asarray(c) + np.outer(dense, v))
    brute = float(np.min(np.hypot(*rel.T))) - 0.8
    exact = predicted_clearance(tau, path, [ob], 0.5)
    # the dense sampling overestimates by at most half a sample step times the relative speed
    assert exact <= brute + 1e-9 and brute - exact <= 2e-5
    assert predicted_clearance(tau, path, [], 0.5) == math.inf


# ------------------------------------------------------------------ the choice
def test_choice_backs_away_from_a_head_on_mover_and_records_every_candidate() -> None:
    ob = PredictedObstacle((1.8, 0.0), (-1.2, 0.0), 0.3)
    dec = choose_escape([0.0, 0.0, 0.0, 0.0], [ob], VEH, 0.5, goal=(10.0, 0.0))
    stop = dec.candidates[-1]
    assert stop.primitive.gear == 0 and stop.clearance < 0.0  # holding is hit within 1 s
    assert dec.chosen.primitive.gear == -1 and not dec.unsafe
    assert dec.chosen.clearance > stop.clearance
    # the choice maximises the saturated clearance, then the distance to the goal
    best = max(min(c.clearance, dec.target) for c in dec.candidates)
    assert min(dec.chosen.clearance, dec.target) == best
    ties = [c for c in dec.candidates if min(c.clearance, dec.target) == best]
    assert dec.chosen.end_distance == min(c.end_distance for c in ties)
    d = dec.to_dict()
    assert d["candidates"][d["chosen"]]["primitive"] == dec.chosen.primitive.name
    assert len(d["candidates"]) == len(escape_primitives(VEH))


def test_choice_stays_inside_the_region() -> None:
    # the robot faces the region's edge 0.3 m away; an obstacle comes at it from behind
    region = shapely.box(-10.0, -10.0, 0.3, 10.0)
    ob = PredictedObstacle((-2.0, 0.0), (1.2, 0.0), 0.3)
    free = choose_escape([0.0, 0.0, 0.0, 0.0], [ob], VEH, 0.5)
    assert free.chosen.primitive.gear == 1  # without Omega it flees forwards, out of it
    dec = choose_escape([0.0, 0.0, 0.0, 0.0], [ob], VEH, 0.5, region=region)
    assert dec.chosen.admissible and dec.chosen.region_excess == 0.0
    outside = [c for c in dec.candidates if not c.admissible]
    assert outside and all(c.region_excess > 0.0 for c in outside)


def test_mirrored_state_uses_the_real_body_disk() -> None:
    # mirrored car at the origin heading +x: the real guide point is at (-1, 0)
    ob = PredictedObstacle((-1.0, 1.4), (0.0, 0.0), 0.3)
    plain = choose_escape([0.0, 0.0, 0.0, 0.0], [ob], VEH, 0.5)
    mirrored = choose_escape([0.0, 0.0, 0.0, 0.0], [ob], VEH, 0.5, mirrored=True)
    stop_plain, stop_mirr = plain.candidates[-1], mirrored.candidates[-1]
    assert stop_plain.clearance == pytest.approx(math.hypot(1.0, 1.4) - 0.9)
    assert stop_mirr.clearance == pytest.approx(1.4 - 0.9)


def test_stop_primitive_is_stationary() -> None:
    qs, us = drive_primitive(
        VEH, [1.0, 2.0, 0.3, 0.2], np.linspace(0, 1, 11), EscapePrimitive(0, 0, 0), 1.0
    )
    assert np.all(qs == qs[0]) and np.all(us == 0.0)


# ------------------------------------------------------------------ closed loop
def _kinds(run) -> dict[str, int]:
    out: dict[str, int] = {}
    for f in run.fallbacks:
        out[f.kind] = out.get(f.kind, 0) + 1
    return out


def test_mover_drives_at_the_stopped_robot_hold_is_hit_escape_is_not() -> None:
    # the goal is blocked by a parked obstacle, so the robot stops at its start; a mover comes
    # straight down at it
    park = Obstacle((6.0, 0.0), 0.4, (0.0, 0.0), schedule=((9.0, 0.0, 2.0),))
    mover = Obstacle((0.0, 6.0), 0.4, (0.0, -1.0))
    obstacles = [park, mover]
    before = run_replanning(
        Pose(0, 0, 0), Pose(6, 0, 0), VEH, obstacles, t_arrival=7.0, escape=False
    )
    assert before.collision and "hold_unsafe" in _kinds(before)
    assert _true_clearance(before, obstacles) < -0.5
    after = run_replanning(Pose(0, 0, 0), Pose(6, 0, 0), VEH, obstacles, t_arrival=7.0)
    kinds = _kinds(after)
    assert "escape" in kinds and "hold_unsafe" not in kinds and "previous_plan" not in kinds
    escapes = [f for f in after.fallbacks if f.kind == "escape"]
    assert not any(f.unsafe for f in escapes)
    assert all(f.data is not None and len(f.data["candidates"]) == 11 for f in escapes)
    # independent: the executed motion is model (12) under the recorded inputs, and its dense
    # true clearance is positive
    assert _replay_escapes(after) < 1e-6
    assert _true_clearance(after, obstacles) > 0.0 and not after.collision
    # the escape steps are recorded as steps of their own, driving
    esc_steps = [s for s in after.steps if s.kind == "escape"]
    assert len(esc_steps) == len(escapes)
    for s in esc_steps:
        np.testing.assert_allclose(s.z_executed_end, s.z_planned_end, atol=1e-7)


def test_head_on_mover_on_the_leg() -> None:
    mover = Obstacle((2.0, 0.0), 0.3, (-1.2, 0.0))
    before = run_replanning(
        Pose(0, 0, 0), Pose(10, 0, 0), VEH, [mover], t_arrival=12.0, escape=False
    )
    assert before.collision
    after = run_replanning(Pose(0, 0, 0), Pose(10, 0, 0), VEH, [mover], t_arrival=12.0)
    assert "escape" in _kinds(after)
    assert _replay_escapes(after) < 1e-6
    assert _true_clearance(after, [mover]) > 0.0


def test_crowd_closing_in() -> None:
    crowd = [
        Obstacle((2.2, 0.3), 0.3, (-0.8, 0.0)),
        Obstacle((0.0, 2.4), 0.3, (0.0, -0.7)),
        Obstacle((-0.5, -2.3), 0.3, (0.1, 0.7)),
    ]
    args = (Pose(0, 0, 0), Pose(10, 0, 0), VEH, crowd)
    before = run_replanning(*args, t_arrival=12.0, escape=False)
    assert before.collision and _true_clearance(before, crowd) < 0.0
    for horizon in (2, 4):
        after = run_replanning(*args, t_arrival=12.0, escape_horizon=horizon)
        escapes = [f for f in after.fallbacks if f.kind == "escape"]
        assert escapes and not any(f.unsafe for f in escapes)
        assert all(f.data["horizon"] == pytest.approx(0.5 * horizon) for f in escapes)
        assert _replay_escapes(after) < 1e-6
        assert _true_clearance(after, crowd) > 0.0
        if horizon == 2:
            assert after.arrived and after.end_error < 1e-6
        else:
            # the default horizon (2 s) holds only when holding is safe for 2 s: here it keeps
            # evading the movers until the delay cap ends the leg (the trade-off of the default)
            assert not after.arrived and after.fallbacks[-1].kind == "abort"


def test_runs_without_threats_are_unchanged() -> None:
    # free space, a static obstacle beside the leg, and a goal blocked then freed (holds only):
    # the escape option changes nothing when it never fires
    cases = [
        ((), 12.0),
        ((Obstacle((5.0, 1.0), 0.5),), 12.0),
        ((Obstacle((10.0, 0.0), 0.4, (0.0, 0.0), schedule=((5.0, 0.0, 2.0),)),), 11.0),
    ]
    for obstacles, arrival in cases:
        goal = Pose(10, 0, 0) if arrival == 11.0 else Pose(10, 2, 0.3)
        a = run_replanning(Pose(0, 0, 0), goal, VEH, obstacles, t_arrival=arrival)
        b = run_replanning(Pose(0, 0, 0), goal, VEH, obstacles, t_arrival=arrival, escape=False)
        assert "escape" not in _kinds(a)
        assert [f.kind for f in a.fallbacks] == [f.kind for f in b.fallbacks]
        for key in ("t", "x", "y", "theta", "phi", "u1", "u2"):
            np.testing.assert_array_equal(a.trajectory[key], b.trajectory[key])


# ------------------------------------------------------------------ patrol plumbing
def test_patrol_legs_pass_region_and_mirroring_to_the_loop(monkeypatch) -> None:
    import coverage_opt.trajectory.replan as replan_mod
    from coverage_opt.cover.region import Region
    from coverage_opt.sim.config import PatrolConfig
    from coverage_opt.sim.legs import execute as _execute
    from coverage_opt.sim.legs import replan_executor
    from coverage_opt.sim.world import Sensor

    seen = []

    def fake_execute_leg(state, t_start, goal, vehicle, **kwargs):
        seen.append((np.asarray(state).copy(), kwargs["region"], kwargs["mirrored"]))
        return {
            "t": np.array([t_start]),
            "states": np.asarray(state)[None, :],
            "inputs": np.zeros((1, 2)),
            "steps": np.array([0, 1]),
            "reached": False,
            "status": "aborted",
            "replans": [],
            "fallbacks": [],
        }

    monkeypatch.setattr(replan_mod, "execute_leg", fake_execute_leg)
    region = Region(shapely.box(0.0, 0.0, 10.0, 10.0))
    cfg = PatrolConfig(name="t", region=region, coverage_radius=2.0, vehicle=VEH)
    executor = replan_executor(cfg, ())
    sensor = Sensor(math.inf)

    def sense(t, q):
        return sensor.measure(t, (float(q[0]), float(q[1])), (), None)

    q = np.array([5.0, 5.0, 0.0, 0.0])
    _execute(executor, VEH, q, 0.0, Pose(8.0, 5.0, 0.0), False, sense)
    _execute(executor, VEH, q, 0.0, Pose(2.0, 5.0, 0.0), True, sense)
    (q_fwd, reg_fwd, m_fwd), (q_rev, reg_rev, m_rev) = seen
    assert reg_fwd is region and reg_rev is region
    assert not m_fwd and m_rev
    # the reverse leg reaches the loop as the mirrored car (heading turned by pi, guide point
    # reflected through the rear axle); the escape puts the body disk back on (5, 5)
    np.testing.assert_allclose(q_fwd, q)
    np.testing.assert_allclose(q_rev[:2], [4.0, 5.0])
    assert abs(abs(q_rev[2]) - math.pi) < 1e-12


def test_escape_out_of_the_chart_ends_the_leg_cleanly() -> None:
    # starting 69 deg off the leg direction, the escapes turn the robot beyond pi/2: the leg
    # cannot be re-planned in its frame nor in a new one from the current pose, so the run
    # stops there (the patrol would continue with turning legs), without a collision
    mover = Obstacle((2.0, 0.0), 0.3, (-1.2, 0.0))
    # only steering faster than a 1.5 rad/s servo turns the robot out of the chart here: the
    # escapes of an unlimited-rate vehicle move the wheels lock to lock in one step
    fast = dataclasses.replace(VEH, max_steer_rate=None)
    run = run_replanning(Pose(0, 0, 1.2), Pose(8, 0, 0), fast, [mover], t_arrival=12.0)
    kinds = _kinds(run)
    assert kinds.get("escape", 0) >= 1 and not run.arrived
    last = run.fallbacks[-1]
    assert last.kind == "abort" and "cannot re-plan" in last.detail and not last.unsafe
    assert abs(run.trajectory["theta"][-1] - run.frame.angle) > math.pi / 2
    # the escape step that left the chart has no chained state at its end
    assert any(np.isnan(s.z_executed_end).all() for s in run.steps if s.kind == "escape")
    assert _replay_escapes(run) < 1e-6 and _true_clearance(run, [mover]) > 0.0
    # with the default 1.5 rad/s servo the same escapes turn less: the leg is re-planned in
    # its frame and arrives, without a collision, every escape step within the rate
    slow = run_replanning(Pose(0, 0, 1.2), Pose(8, 0, 0), VEH, [mover], t_arrival=12.0)
    assert _kinds(slow).get("escape", 0) >= 1 and slow.arrived
    assert _true_clearance(slow, [mover]) > 0.0
    assert slow.max_abs_u2 <= VEH.max_steer_rate + 1e-9
