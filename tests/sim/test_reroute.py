"""The patrol loop re-routes at once when a leg fails on the limits alone (issue 13): no hold in
free space, the waypoint reached through a verified connection, not skipped."""

from __future__ import annotations

import numpy as np

from coverage_opt.motion.route import connect
from coverage_opt.motion.route_eval import RouteContext
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.sim.approach import SubGoal
from coverage_opt.sim.config import SimulationOptions
from coverage_opt.sim.legs import LegRequest, LegRun
from coverage_opt.sim.metrics import HOLD_KINDS
from coverage_opt.sim.patrol_loop import run_patrol
from coverage_opt.sim.world import Sensor
from coverage_opt.trajectory.replan import execute_leg
from coverage_opt.types import Pose

CAR = Vehicle(wheelbase=0.6, wheel_radius=0.15, radius=0.4, max_steer=0.7, max_steer_rate=1.5)


def _executor(req: LegRequest) -> LegRun:
    """The real re-planning loop (interval solver, free space)."""
    out = execute_leg(
        np.asarray(req.state, dtype=float), req.t_start, req.goal, CAR, sense=req.sense,
        duration=req.duration, index="curvature", sample_period=0.5, n_samples=60, dt=0.05,
        max_delay=req.max_delay, goal_steer=float(req.goal_steer),
    )
    return LegRun(
        t=out["t"], states=out["states"], inputs=out["inputs"], steps=out["steps"],
        reached=out["reached"], status=out["status"], replans=out["replans"],
        fallbacks=out["fallbacks"],
    )


def test_free_space_leg_without_a_feasible_plan_is_rerouted_with_no_hold():
    # waypoint 1 is 0.6 m to the side of a 1 m leg (turning radius 0.71 m): the direct leg the
    # "route" plans into it has no feasible member; on the re-route the approach joins it with
    # route.connect (via poses, continuous steering, limits checked)
    wps = np.array([[0.0, 0.0, 0.0], [1.0, 0.6, 0.0], [6.0, 0.6, 0.0]])
    ctx = RouteContext(CAR, index="curvature")
    calls: list[tuple[int, bool]] = []

    def approach(state, target, reverse, reroute=False):
        calls.append((target, reroute))
        goal = Pose(*wps[target])
        if not reroute:
            return [SubGoal(goal, 0.0, False)]
        conn = connect(np.asarray(state, dtype=float), np.array([*wps[target], 0.0]), ctx)
        assert conn.feasible
        return [
            SubGoal(Pose(float(s[0]), float(s[1]), float(s[2])), float(s[3]), rev)
            for s, rev in zip(conn.states, conn.reverse, strict=True)
        ]

    res = run_patrol(
        wps, [1, 1], np.zeros(4), CAR, [], Sensor(5.0), _executor,
        SimulationOptions(dt=0.05, max_revisits=1), index="curvature", approach=approach,
    )
    assert calls[:2] == [(1, False), (1, True)]  # re-routed at once, not after the route
    assert [v for v, _ in res.visits] == [0, 1, 2] and res.skipped == ()
    assert not any(f["kind"] in HOLD_KINDS for f in res.fallbacks)
    aborts = [f for f in res.fallbacks if f["kind"] == "abort"]
    assert len(aborts) == 1 and aborts[0]["data"] == {"reason": "limits"}
    # nothing was driven by the aborted leg: the trajectory is continuous (no jump) and the
    # steering and its rate stay within the limits
    step = np.hypot(*np.diff(res.states[:, :2], axis=0).T)
    assert step.max() <= 0.2
    assert np.abs(res.states[:, 3]).max() <= CAR.max_steer + 1e-9
    assert np.abs(res.inputs[:, 1]).max() <= CAR.max_steer_rate + 1e-9


def test_a_leg_that_ends_on_its_goal_is_reached_whatever_its_last_replan_said():
    # the re-planning loop may report "aborted" (an infeasible re-plan at the arrival instant)
    # after driving the robot onto its goal: the loop counts the waypoint and drives on, with no
    # re-route (measured on the L-shape at R_c = 2.37 m: a 10-leg, 16 m detour back to a point
    # the robot stood on)
    wps = np.array([[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [8.0, 0.0, 0.0]])
    calls: list[tuple[int, bool]] = []

    def approach(state, target, reverse, reroute=False):
        calls.append((target, reroute))
        return [SubGoal(Pose(*wps[target]), 0.0, False)]

    def aborting(req: LegRequest) -> LegRun:
        run = _executor(req)
        fb = [*run.fallbacks, {"t": float(run.t[-1]), "kind": "abort", "unsafe": False,
                               "message": "no feasible plan", "data": {"reason": "limits"}}]
        return LegRun(t=run.t, states=run.states, inputs=run.inputs, steps=run.steps,
                      reached=False, status="aborted", replans=run.replans, fallbacks=fb)

    res = run_patrol(
        wps, [1, 1], np.zeros(4), CAR, [], Sensor(5.0), aborting,
        SimulationOptions(dt=0.05, max_revisits=1), index="curvature", approach=approach,
    )
    assert calls == [(1, False), (2, False)]  # no re-route, no revisit
    assert [v for v, _ in res.visits] == [0, 1, 2] and res.skipped == ()
    assert all(leg.reached for leg in res.legs)
