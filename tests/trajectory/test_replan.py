"""Tests of the re-planning loop: continuity, reaction to true motion, fallbacks, safety."""

from __future__ import annotations

import numpy as np
import pytest

from coverage_opt.errors import InvalidParameterError, UnknownSolverError
from coverage_opt.motion.leg import plan_leg
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.trajectory.obstacles import Obstacle
from coverage_opt.trajectory.replan import run_replanning
from coverage_opt.trajectory.solvers import REGISTRY
from coverage_opt.types import Pose

VEH = Vehicle(wheelbase=1.0, wheel_radius=0.15, radius=0.6, max_steer=0.7)


def _assert_continuous(run) -> None:
    steps = run.steps
    assert steps and steps[0].t0 == 0.0
    for a, b in zip(steps[:-1], steps[1:], strict=True):
        assert a.t1 == b.t0
        # the next plan starts exactly on the executed state (z, hence theta and phi)
        np.testing.assert_allclose(b.z_start, a.z_executed_end, rtol=0, atol=1e-12)
    for st in steps:
        # the executed state follows the driven plan (model (12) integrated, open loop)
        np.testing.assert_allclose(st.z_executed_end, st.z_planned_end, rtol=0, atol=1e-7)
    traj = run.trajectory
    assert np.all(np.diff(traj["t"]) > 0)
    dt = np.diff(traj["t"])
    # no jumps: position and heading move at bounded rates, and phi only by integrating u2
    for key, rate in (("x", 2.0), ("y", 2.0), ("theta", 2.0)):
        assert np.all(np.abs(np.diff(traj[key])) <= rate * dt + 1e-12), key
    u2 = np.abs(traj["u2"])
    bound = np.maximum(u2[:-1], u2[1:]) * dt * 1.5 + 1e-9
    assert np.all(np.abs(np.diff(traj["phi"])) <= bound)


def test_free_space_reoptimises_and_arrives() -> None:
    run = run_replanning(Pose(0, 0, 0), Pose(10, 2, 0.3), VEH, (), t_arrival=12.0)
    assert run.n_replans == len(run.replans) == 24 and not run.fallbacks
    # every plan is the (steering-limited) minimiser over the remaining leg; the greedy
    # re-optimisation defers curvature to the end, where the steering limit becomes active
    assert all(r.status == "optimal" and r.driven for r in run.replans)
    assert all(r.side == "free" for r in run.replans[:-1])
    assert run.max_abs_phi <= VEH.max_steer
    first = plan_leg(Pose(0, 0, 0), Pose(10, 2, 0.3), VEH, t_arrival=12.0)
    assert run.replans[0].a6 == pytest.approx(first.a6_from_alpha(first.optimal_alpha()))
    assert run.arrived and run.end_error < 1e-8 and run.end_heading_error < 1e-8
    assert run.min_clearance == np.inf and not run.collision
    _assert_continuous(run)


@pytest.mark.parametrize("objective", ["index", "track"])
@pytest.mark.parametrize("solver", list(REGISTRY))
def test_velocity_change_mid_leg(solver, objective) -> None:
    ob = Obstacle((5.0, 1.0), 0.5, (0.0, 0.0), schedule=((4.0, -0.3, 0.1),))
    run = run_replanning(
        Pose(0, 0, 0), Pose(10, 2, 0.3), VEH, [ob], t_arrival=12.0, solver=solver,
        replan_objective=objective,
    )
    assert not run.collision and run.min_clearance > 0.0
    assert run.verifier_disagreements == 0
    driven = [r for r in run.replans if r.driven]
    assert all(r.verified for r in driven)
    assert run.arrived and run.end_error < 1e-6
    before = np.array([r.a6 for r in driven if r.t < 4.0])
    after = [r.a6 for r in driven if 4.0 <= r.t < 6.0]
    # before the change the prediction is right, the plan is kept (a6 invariant in the frame)
    if objective == "track" and solver != "interval":
        # the sampled solvers track a plan that sits on the obstacle's margin: each re-plan's
        # new samples move it out by their sampling error (~1e-9 in a6), which adds up to a
        # lateral shift of |da6| max|h| = |da6| D^6 / 64, well below a millimetre
        assert np.ptp(before) * run.frame.length**6 / 64.0 <= 1e-3
    else:
        assert np.ptp(before) <= 1e-6 * abs(before[0])
    if objective == "index":
        # the plan sits on the obstacle's interval end: the unannounced velocity change at
        # t = 4 s moves that end and the re-optimised plan with it
        assert abs(after[0] - before[-1]) > 1e-3 * abs(before[-1])
    else:
        # tracking keeps the driven plan while it stays feasible: after the change it still
        # clears the obstacle's new prediction, so every re-plan returns it (the verifier
        # checked each against the new prediction)
        assert abs(after[0] - before[-1]) <= 1e-6 * abs(before[-1])
    _assert_continuous(run)


def test_goal_blocked_then_freed_holds_and_recovers() -> None:
    # parked on the goal until t = 5 s, then drives away: no plan can reach the goal before
    ob = Obstacle((10.0, 0.0), 0.4, (0.0, 0.0), schedule=((5.0, 0.0, 2.0),))
    run = run_replanning(Pose(0, 0, 0), Pose(10, 0, 0), VEH, [ob], t_arrival=11.0)
    kinds = [f.kind for f in run.fallbacks]
    assert "hold" in kinds and not any(f.unsafe for f in run.fallbacks)
    assert run.t_arrival > run.t_arrival_planned
    assert run.arrived and run.end_error < 1e-6 and not run.collision
    assert any(r.status == "infeasible" for r in run.replans)
    # holding is recorded as a step with zero inputs
    held = [s for s in run.steps if s.kind == "hold"]
    assert held and all(s.z_start == s.z_executed_end for s in held)
    _assert_continuous(run)


def test_bad_input() -> None:
    with pytest.raises(UnknownSolverError):
        run_replanning(Pose(0, 0, 0), Pose(5, 0, 0), VEH, solver="simplex")
    with pytest.raises(InvalidParameterError, match="sample_period"):
        run_replanning(Pose(0, 0, 0), Pose(5, 0, 0), VEH, sample_period=0.0)
    with pytest.raises(InvalidParameterError, match="set by the re-planning loop"):
        run_replanning(Pose(0, 0, 0), Pose(5, 0, 0), VEH, options={"warm_a6": 1.0})


def test_execute_leg_with_a_range_limited_sensor_from_a_later_start() -> None:
    from coverage_opt.sim.world import Measurement
    from coverage_opt.trajectory.replan import execute_leg

    obstacles = [Obstacle((6.0, 0.2), 0.4), Obstacle((30.0, 0.0), 0.4)]

    def sense(t, state):
        out = []
        for k, ob in enumerate(obstacles):
            c, v = ob.measure(t)
            if np.hypot(*(c - state[:2])) <= 4.0:
                out.append(Measurement(k, tuple(c), tuple(v), ob.radius))
        return out

    leg = execute_leg(
        np.array([0.0, 0.0, 0.0, 0.0]),
        3.0,
        Pose(10, 0, 0),
        VEH,
        sense=sense,
        duration=10.0,
        obstacles=obstacles,
    )
    assert leg["reached"] and leg["status"] == "reached"
    t, steps = leg["t"], leg["steps"]
    assert t[0] == 3.0 and t[-1] == pytest.approx(13.0) and steps[-1] == t.size
    # step boundaries appear twice (end of one step, start of the next)
    for k in steps[1:-1]:
        assert t[k] == t[k - 1]
        np.testing.assert_array_equal(leg["states"][k], leg["states"][k - 1])
    sensed = [r["sensed"] for r in leg["replans"]]
    assert sensed[0] == [] and [0] in sensed and not any(1 in s for s in sensed)
    assert leg["run"].min_clearance > 0.0


def test_measure_hook_gives_leg_frame_obstacles_directly() -> None:
    from coverage_opt.trajectory.problem import MeasuredObstacle

    ob = Obstacle((6.0, 0.2), 0.4)
    calls = []

    def measure(t, state, frame):
        calls.append(t)
        c = frame.points_to_local(ob.center)
        return [MeasuredObstacle(tuple(c), (0.0, 0.0), ob.radius)]

    run = run_replanning(Pose(0, 0, 0), Pose(10, 0, 0), VEH, [ob], measure=measure)
    ref = run_replanning(Pose(0, 0, 0), Pose(10, 0, 0), VEH, [ob])
    assert calls and [r.a6 for r in run.replans] == pytest.approx([r.a6 for r in ref.replans])
    with pytest.raises(InvalidParameterError, match="at most one"):
        run_replanning(Pose(0, 0, 0), Pose(10, 0, 0), VEH, measure=measure, sense=lambda t, q: [])
    with pytest.raises(InvalidParameterError, match="MeasuredObstacle"):
        run_replanning(Pose(0, 0, 0), Pose(10, 0, 0), VEH, measure=lambda t, q, f: [(1, 2)])


def test_free_space_leg_without_a_feasible_plan_aborts_at_once_instead_of_holding() -> None:
    """A lane change of 0.8 m over 1 m (turning radius 1.19 m): no member of the family meets
    max_steer, however late the arrival. In free space the loop ends the leg at once (an abort
    on the limits, not unsafe, nothing driven, no hold); before (``limits_abort=False``) it
    stood still re-planning until the delay cap."""
    from coverage_opt.trajectory.replan import LIMITS_ABORT

    start, goal = Pose(0.0, 0.0, 0.0), Pose(1.0, 0.8, 0.0)
    run = run_replanning(start, goal, VEH, t_arrival=2.0)
    kinds = [f.kind for f in run.fallbacks]
    assert kinds[-1] == "abort" and "hold" not in kinds and "hold_unsafe" not in kinds
    assert run.fallbacks[-1].data == {"reason": LIMITS_ABORT}
    assert not run.fallbacks[-1].unsafe and not run.arrived
    assert run.pieces == () and all(not r.verified for r in run.replans)
    old = run_replanning(start, goal, VEH, t_arrival=2.0, limits_abort=False)
    assert sum(f.kind == "hold" for f in old.fallbacks) >= 2 and not old.arrived


def test_a_leg_starting_at_full_lock_straightens_before_a_limits_abort() -> None:
    """From the wheels at full lock (as an escape leaves them) no member meets max_steer; the
    leg must not end in zero time on the limits (the next leg would get the same state: a
    seeded patrol skipped 68 waypoints so): the wheels straighten in place first, then the leg
    aborts on the limits (not unsafe, no hold) from a state the next leg can use."""
    from coverage_opt.trajectory.replan import LIMITS_ABORT

    q0 = np.array([0.0, 0.0, 0.0, VEH.max_steer])
    run = run_replanning(q0, Pose(2.0, 0.5, 0.8), VEH)
    kinds = [f.kind for f in run.fallbacks]
    assert kinds == ["straighten", "abort"] and run.fallbacks[-1].data == {"reason": LIMITS_ABORT}
    assert not any(f.unsafe for f in run.fallbacks) and not run.arrived
    q_end = run.pieces[-1][1][-1]
    assert np.allclose(q_end[:3], q0[:3]) and abs(q_end[3]) < 0.99 * VEH.max_steer


def test_limits_abort_is_not_taken_when_an_obstacle_is_the_reason() -> None:
    """An obstacle parked on the goal makes every plan infeasible, but the leg alone is
    feasible: the robot holds (as before), it does not abort."""
    ob = Obstacle((10.0, 0.0), 0.4, (0.0, 0.0), schedule=((5.0, 0.0, 2.0),))
    run = run_replanning(Pose(0, 0, 0), Pose(10, 0, 0), VEH, [ob], t_arrival=11.0)
    assert "hold" in [f.kind for f in run.fallbacks] and run.arrived
    assert not any(f.kind == "abort" for f in run.fallbacks)


def test_a_velocity_change_between_replans_triggers_a_replan_at_the_next_reading() -> None:
    # parked 3 m beside the path, it starts towards the path at t = 4.13 s, between the re-plan
    # instants 4.0 and 4.5 s: with sense_period = 0.1 s the loop re-plans at the first reading
    # after the change (4.2 s, the next multiple of 0.1 s after the 4.0 s plan), not at 4.5 s
    ob = Obstacle((6.0, 3.0), 0.5, (0.0, 0.0), schedule=((4.13, 0.0, -1.0),))
    kw = dict(t_arrival=10.0, dt=0.05)
    plain = run_replanning(Pose(0, 0, 0), Pose(10, 0, 0), VEH, [ob], **kw)
    watched = run_replanning(
        Pose(0, 0, 0), Pose(10, 0, 0), VEH, [ob], sense_period=0.1, change_threshold=0.1, **kw
    )
    grid = lambda run: [r.t for r in run.replans if abs(r.t / 0.5 - round(r.t / 0.5)) > 1e-6]  # noqa: E731
    assert grid(plain) == [] and plain.extras["change_replans"] == ()
    cuts = watched.extras["change_replans"]
    assert cuts and cuts[0] == pytest.approx(4.2)
    assert min(grid(watched)) == pytest.approx(4.2)
    assert [r.t for r in watched.replans if r.trigger == "change"] == list(cuts)
    assert not watched.collision and watched.arrived
    _assert_continuous(watched)
    # an obstacle that keeps its velocity never triggers
    steady = Obstacle((6.0, 3.0), 0.5, (0.1, 0.0))
    quiet = run_replanning(Pose(0, 0, 0), Pose(10, 0, 0), VEH, [steady], sense_period=0.1, **kw)
    assert quiet.extras["change_replans"] == ()
    with pytest.raises(InvalidParameterError, match="sense_period"):
        run_replanning(Pose(0, 0, 0), Pose(5, 0, 0), VEH, sense_period=-0.1)
    with pytest.raises(InvalidParameterError, match="change_threshold"):
        run_replanning(Pose(0, 0, 0), Pose(5, 0, 0), VEH, sense_period=0.1, change_threshold=0.0)


def test_the_trigger_also_ends_a_fallback_step() -> None:
    # parked on the goal (the loop holds), it drives away at t = 5.13 s: with the trigger the
    # hold being driven ends at its first sensor reading after 5.13 s and the loop plans at once
    ob = Obstacle((10.0, 0.0), 0.4, (0.0, 0.0), schedule=((5.13, 0.0, 2.0),))
    run = run_replanning(
        Pose(0, 0, 0), Pose(10, 0, 0), VEH, [ob], t_arrival=11.0, sense_period=0.1
    )
    cuts = run.extras["change_replans"]
    assert len(cuts) == 1 and 5.13 < cuts[0] <= 5.13 + 0.1 + 1e-9
    held = [f for f in run.fallbacks if f.t < cuts[0]]
    assert held and held[-1].kind == "hold" and held[-1].t < 5.13
    assert any(r.trigger == "change" and r.t == cuts[0] for r in run.replans)
    assert run.arrived and not run.collision
    _assert_continuous(run)
