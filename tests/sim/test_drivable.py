"""Issue 13 in the closed loop: route states, goal steering per leg, approaches, drive metrics.

The leg executor here records every request and drives it with the free-space helper of
``tests/sim_helpers.py`` (a6*, no avoidance), so the patrol-level wiring is tested without the
solvers.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import shapely

from coverage_opt.cover.modes import cover_region
from coverage_opt.cover.region import Region
from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.route import connect
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.patrol.path import plan_patrol
from coverage_opt.sim.approach import plan_route, smooth_approach
from coverage_opt.sim.config import PatrolConfig, SimulationOptions, default_inset
from coverage_opt.sim.metrics import drive_metrics, hold_time
from coverage_opt.sim.simulation import simulate
from coverage_opt.types import Pose
from tests.sim_helpers import free_space_executor

CAR = Vehicle(wheelbase=0.6, wheel_radius=0.15, radius=0.4, max_steer=0.7, max_steer_rate=1.5)


def _config(**kw) -> PatrolConfig:
    region = Region(shapely.Polygon([[0, 0], [16, 0], [16, 10], [0, 10]]))
    base = PatrolConfig(
        name="drivable",
        region=region,
        coverage_radius=2.5,
        vehicle=CAR,
        cover_mode="certified",
        index="curvature",
        options=SimulationOptions(dt=0.02, max_time=400.0),
    )
    return replace(base, **kw)


def _recording(config: PatrolConfig):
    requests = []
    inner = free_space_executor(config.vehicle, config.sample_period, 0.02, config.index)

    def run(req):
        requests.append(req)
        return inner(req)

    return run, requests


@pytest.fixture(scope="module")
def smooth_run():
    cfg = _config()
    executor, requests = _recording(cfg)
    return simulate(cfg, executor=executor), requests


def test_smooth_run_drives_the_planned_states(smooth_run):
    run, requests = smooth_run
    m = run.metrics
    assert m["waypoint_states"] == "smooth" and m["route_feasible"]
    assert m["skipped"] == 0 and m["coverage_complete"]
    # each leg ends with the route's steering angle at its goal
    plan = plan_route(run.config, run.patrol, run.config.start)
    planned = {(round(s.pose.x, 9), round(s.pose.y, 9)): s.steer for t in plan.legs_to for s in t}
    steers = []
    for req in requests:
        key = (round(req.goal.x, 9), round(req.goal.y, 9))
        if key in planned and not req.mirrored:
            assert req.goal_steer == pytest.approx(planned[key], abs=1e-12)
            steers.append(req.goal_steer)
    assert len(steers) >= len(run.patrol.poses) - 2
    assert max(abs(s) for s in steers) > 0.05  # curvature carried through the waypoints
    # every leg ends with the steering angle asked for: curvature continuous at the waypoints
    res = run.result
    assert len(res.legs) == len(requests)
    for leg, req in zip(res.legs, requests, strict=True):
        lo, hi = leg.sample_range
        want = -req.goal_steer if req.mirrored else req.goal_steer
        assert res.states[hi - 1, 3] == pytest.approx(want, abs=1e-6)
    # waypoints kept inside: the inset cover
    d = run.config.region.distance_to_boundary(run.cover.centers)
    assert d.min() >= default_inset(CAR, 2.5) * (1 - 2e-3)


def test_drive_metrics_measure_the_executed_run(smooth_run):
    run, _ = smooth_run
    m = run.metrics
    assert m["path_ratio"] == pytest.approx(m["path_length"] / m["patrol_length"])
    # the planned patrol along the route's planned legs (the run starts on the first waypoint:
    # every leg of the route counts); curves through the same points are longer than chords
    assert m["planned_arc_length"] == pytest.approx(m["route_length"])
    # (up to rounding: straight legs have arc = chord)
    assert m["planned_arc_length"] >= m["planned_length"] * (1 - 1e-12)
    assert m["planned_length"] >= m["patrol_length"] * (1 - 1e-12)
    assert m["arc_ratio"] == pytest.approx(m["path_length"] / m["planned_arc_length"])
    # the Dubins reference passes through the same waypoints with bounded curvature: at least
    # the polyline, and the executed car (curvature bounded too, and continuous) at least that
    assert m["dubins_length"] >= m["patrol_length"] * (1 - 1e-12)
    assert m["path_length"] >= m["dubins_length"] * 0.98  # grid headings: a little slack
    assert m["dubins_ratio"] == pytest.approx(m["path_length"] / m["dubins_length"])
    states, inputs = run.result.states, run.result.inputs
    assert m["peak_steer"] == pytest.approx(np.abs(states[:, 3]).max())
    assert m["peak_steer_rate"] == pytest.approx(np.abs(inputs[:, 1]).max())
    assert m["max_steer"] == CAR.max_steer and m["max_steer_rate"] == CAR.max_steer_rate
    out = run.config.region.distance(states[:, :2])
    assert m["max_outside"] == pytest.approx(out.max())
    assert m["route_max_outside"] == 0.0  # planned inside (the helper re-plans greedily)
    assert m["holds"] == 0 and m["hold_time_s"] == 0.0
    assert m["infeasible_replans"] == 0 and m["infeasible_replan_fraction"] == 0.0
    for key in ("route_vias", "route_cusps", "route_peak_steer", "route_seconds", "cover_inset"):
        assert key in m


def test_paper_mode_drives_the_seeds_waypoints():
    cfg = _config(waypoint_states="paper", cover_mode="paper")
    executor, requests = _recording(cfg)
    run = simulate(cfg, executor=executor)
    poses = np.asarray(run.patrol.poses)
    assert np.array_equal(run.result.waypoints, poses)  # the patrol's bisector headings
    assert all(req.goal_steer == 0.0 for req in requests)
    assert np.array_equal(run.start, np.array([*poses[0], 0.0]))
    assert run.metrics["cover_inset"] == 0.0 and run.metrics["waypoint_states"] == "paper"
    targets = {(p[0], p[1], p[2]) for p in poses}
    direct = [r for r in requests if (r.goal.x, r.goal.y, r.goal.theta) in targets]
    assert len(direct) >= len(poses) - 1


def test_off_route_robot_is_joined_to_the_target_state():
    cfg = _config()
    cover = cover_region(cfg.region, cfg.coverage_radius, "certified", inset=cfg.inset)
    patrol = plan_patrol(cover, wheelbase=CAR.wheelbase)
    plan = plan_route(cfg, patrol, None)
    approach = smooth_approach(plan, cfg.options)
    target = 3
    planned = approach(np.array(plan.leg_from[target]), target, False)
    assert list(planned) == list(plan.legs_to[target])
    # a robot elsewhere, facing away: a connection ending in the target's planned state
    wp = plan.waypoints[target]
    q = np.array([wp[0] - 2.0 * math.cos(wp[2]), wp[1] - 2.0 * math.sin(wp[2]),
                  wp[2] + math.pi, 0.0])
    # the planned state when a connection to it meets the limits inside Omega, else the
    # target's position with another heading (and zero steering) that does; the same on a
    # re-route (a leg into it just failed on the limits)
    direct_ok = connect(q, np.array([*wp, plan.steer[target]]), plan.context).feasible
    for reroute in (False, True):
        subs = approach(q, target, False, reroute=reroute)
        end = subs[-1]
        assert (end.pose.x, end.pose.y) == (wp[0], wp[1]) and len(subs) > 1
        if direct_ok:
            assert end.pose == Pose(*(float(v) for v in wp))
            assert end.steer == pytest.approx(plan.steer[target])
        else:
            assert end.pose.theta != wp[2] and end.steer == 0.0
            alt = np.array([wp[0], wp[1], end.pose.theta, 0.0])
            assert connect(q, alt, plan.context).feasible


def test_start_pose_away_from_the_first_waypoint_is_planned_in_the_route():
    cfg = _config(start=Pose(8.0, 5.0, math.pi / 2))
    cover = cover_region(cfg.region, cfg.coverage_radius, "certified", inset=cfg.inset)
    patrol = plan_patrol(cover, cfg.start, wheelbase=CAR.wheelbase)
    plan = plan_route(cfg, patrol, cfg.start)
    assert np.array_equal(plan.start, np.array([8.0, 5.0, math.pi / 2, 0.0]))
    assert np.array_equal(plan.leg_from[0], plan.start) and len(plan.legs_to[0]) >= 1
    st = plan.states
    assert st.points[0].tolist() == [8.0, 5.0] and st.waypoint[0] == -1
    assert st.theta[0] == math.pi / 2 and st.phi[0] == 0.0  # the start state is kept
    assert sorted(set(st.waypoint[st.waypoint >= 0].tolist())) == list(range(len(patrol.poses)))


def test_hold_time_counts_only_standing_still():
    t = np.array([0.0, 0.5, 0.5, 1.0, 1.5])
    q = np.array([[0, 0, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0], [2, 0, 0, 0.0]])
    u = np.array([[1, 0], [1, 0], [0, 0], [0, 0], [1, 0.0]])
    assert hold_time(t, q, u) == 0.5


def test_config_rejects_bad_drivability_settings():
    with pytest.raises(InvalidParameterError, match="waypoint_states must be one of"):
        _config(waypoint_states="spline")
    with pytest.raises(InvalidParameterError, match="patrol.margin"):
        _config(margin=-1.0)
    with pytest.raises(InvalidParameterError, match="coverage.inset"):
        _config(cover_inset=-0.5)
    assert _config(cover_inset=0.3).inset == 0.3
    assert _config(cover_mode="paper").inset == 0.0


def test_drive_metrics_with_no_rate_limit():
    car = replace(CAR, max_steer_rate=None)
    cfg = _config(vehicle=car, coverage_radius=3.0)
    run = simulate(cfg, executor=free_space_executor(car, cfg.sample_period, 0.05, cfg.index))
    m = drive_metrics(run.result, run.config, run.patrol, plan_route(cfg, run.patrol, None))
    assert m["max_steer_rate"] is None and m["rate_exceed_fraction"] is None
