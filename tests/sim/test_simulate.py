"""Closed-loop patrol simulation: loop, policy, metrics, export, animation.

The end-to-end tests with the real re-planning loop are in ``test_simulate_e2e.py``; here the
leg executor is the free-space helper of ``tests/sim_helpers.py`` (a6*, no avoidance), so the
patrol-level loop, the export and the animation are tested on their own.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest
import shapely
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

from coverage_opt.cli import main
from coverage_opt.cover.region import Region
from coverage_opt.errors import InvalidParameterError
from coverage_opt.jsonable import to_jsonable
from coverage_opt.motion.vehicle import Vehicle, kinematics
from coverage_opt.sim.config import PatrolConfig, SimulationOptions
from coverage_opt.sim.export import run_geojson, run_to_dict, trajectory_csv
from coverage_opt.sim.legs import LegRun
from coverage_opt.sim.patrol_loop import run_patrol
from coverage_opt.sim.simulation import simulate
from coverage_opt.sim.world import RandomObstacleSpec, Sensor
from coverage_opt.trajectory.obstacles import Obstacle
from tests.sim_helpers import free_space_executor

VEH = Vehicle(wheelbase=0.6, wheel_radius=0.15, radius=0.4, max_steer=0.7)


def small_config(**kw) -> PatrolConfig:
    region = Region(shapely.Polygon([[0, 0], [14, 0], [14, 9], [0, 9]]))
    base = PatrolConfig(
        name="tiny",
        region=region,
        coverage_radius=4.0,
        vehicle=VEH,
        cover_mode="paper",
        index="curvature",
        sensing_radius=6.0,
        obstacles=(Obstacle((7.0, 20.0), 0.4, (0.0, -0.3)),),
        random_obstacles=RandomObstacleSpec(count=2, speed=(0.1, 0.3), margin=3.0),
        seed=3,
        options=SimulationOptions(dt=0.01, max_time=200.0),
    )
    return replace(base, **kw)


@pytest.fixture(scope="module")
def tiny_run():
    cfg = small_config()
    run = simulate(cfg, executor=free_space_executor(VEH, cfg.sample_period, 0.01, cfg.index))
    return run, to_jsonable(run_to_dict(run))


def test_run_visits_every_waypoint_in_order(tiny_run):
    run, doc = tiny_run
    res = run.result
    assert res.stopped == "route complete" and res.skipped == ()
    assert [v for v, _ in res.visits] == list(range(len(res.waypoints)))
    times = [t for _, t in res.visits]
    assert times == sorted(times)
    for i, t in res.visits:  # the guide point is at the waypoint when it is visited
        k = int(np.searchsorted(res.t, t, side="right") - 1)
        assert math.hypot(*(res.states[k, :2] - res.waypoints[i, :2])) <= 1e-4
    assert run.metrics["visited"] == len(res.waypoints) and run.metrics["skipped"] == 0


def test_metrics_are_consistent(tiny_run):
    run, doc = tiny_run
    m = run.metrics
    assert m["obstacles"] == 3 and len(doc["obstacles"]) == 3
    assert m["duration_s"] == pytest.approx(run.result.t[-1])
    assert m["path_length"] >= m["patrol_length"] - 1e-6  # the path passes every waypoint
    assert 0.0 < m["final_coverage"] <= 1.0
    assert np.all(np.diff(run.coverage_fraction) >= -1e-12)
    # the exact certificate of the path agrees with the buffer fraction
    if m["coverage_complete"]:
        assert m["final_coverage"] >= 0.999 and m["final_coverage_radius"] <= 4.0 * (1 + 1e-9)
    else:
        assert m["final_coverage_radius"] > 4.0
    assert m["replans"] == len(run.result.replans) > 0


def _integrate_step(t, u, q0):
    spline = CubicSpline(t, u, axis=0)
    sol = solve_ivp(
        lambda tt, qq: kinematics(qq, spline(tt), VEH),
        (t[0], t[-1]),
        q0,
        t_eval=t,
        rtol=1e-11,
        atol=1e-12,
        method="DOP853",
    )
    return sol.y.T


def test_export_reintegrates_step_by_step(tiny_run):
    """Feeding the exported inputs to model (12) reproduces the exported states.

    Each re-planning step (rows ``steps[k]:steps[k+1]``, both end instants included) is
    integrated from its exported first state under a cubic spline of its exported inputs, and
    each leg step after step from the leg's first state only. The residual is the error of
    interpolating inputs sampled every 10 ms (largest in the last steps of a leg, where u2
    varies fastest): about 1e-6 m per step. (Chained over the whole run instead of a leg, the
    steering error of the interpolation integrates twice, phi -> theta -> position, and the
    residual grows with the time driven: that measures the car's open-loop sensitivity, not the
    export.)
    """
    _, doc = tiny_run
    per_step, chained = reintegrate(doc)
    assert per_step <= 1e-5, per_step
    assert chained <= 1e-3, chained


def _smooth_pieces(a: int, b: int, u: np.ndarray) -> list[tuple[int, int]]:
    """Row ranges of step ``a:b`` within which the inputs are smooth.

    A fallback primitive (escape: constant drive, steering ramp then constant steering; hold,
    straighten) switches its steering command between two samples, which no spline through
    the samples reproduces: such a step (constant ``u1``, at most two values of ``u2``) is split
    there, and the interval holding the switch is left out (the next piece starts from its
    exported state).
    """
    uu = u[a:b]
    values = np.unique(uu[:, 1])
    if not (np.all(uu[:, 0] == uu[0, 0]) and 1 < values.size <= 2):
        return [(a, b)]
    k = a + int(np.flatnonzero(np.diff(uu[:, 1]) != 0.0)[0]) + 1  # first row after the switch
    return [(lo, hi) for lo, hi in ((a, k), (k, b)) if hi - lo >= 2]


def reintegrate(doc):
    """Largest position error re-integrating each step from its first state, and chaining the
    steps of each leg from the leg's first state."""
    tr = doc["trajectory"]
    t = np.asarray(tr["t"])
    q = np.column_stack([tr["x"], tr["y"], tr["theta"], tr["phi"]])
    u = np.column_stack([tr["u1"], tr["u2"]])
    steps = list(tr["steps"])
    assert steps[0] == 0 and steps[-1] == t.size
    leg_starts = {int(leg["rows"][0]) for leg in doc["legs"]}
    per_step = chained = 0.0
    state = q[0]
    for a, b in zip(steps[:-1], steps[1:], strict=True):
        if b - a < 2:
            continue
        if a > 0:  # consecutive steps share their boundary instant and state
            assert t[a] == t[a - 1]
            dq = q[a] - q[a - 1]
            dq[2] = (dq[2] + np.pi) % (2 * np.pi) - np.pi  # headings modulo 2 pi
            assert np.allclose(dq, 0.0, rtol=0.0, atol=1e-9)
        if a in leg_starts:
            state = q[a]
        pieces = _smooth_pieces(a, b, u)
        for lo, hi in pieces:
            if lo != a:
                state = q[lo]  # after a primitive's switch
            own = _integrate_step(t[lo:hi], u[lo:hi], q[lo])
            per_step = max(per_step, float(np.abs(own[:, :2] - q[lo:hi, :2]).max()))
            whole = _integrate_step(t[lo:hi], u[lo:hi], state)
            chained = max(chained, float(np.abs(whole[:, :2] - q[lo:hi, :2]).max()))
            state = whole[-1]
    return per_step, chained


def test_export_documents(tiny_run, tmp_path):
    _, doc = tiny_run
    csv = trajectory_csv(doc).splitlines()
    assert csv[0] == "t,x,y,theta,phi,u1,u2" and len(csv) == len(doc["trajectory"]["t"]) + 1
    geo = run_geojson(doc)
    kinds = [f["properties"]["kind"] for f in geo["features"]]
    assert kinds == ["region", "centers", "waypoints", "path"]
    ring = geo["features"][0]["geometry"]["coordinates"][0]
    assert ring[0] == ring[-1] and shapely.Polygon(ring).area == pytest.approx(14 * 9)
    json.dumps(doc, allow_nan=False)  # strict JSON
    for ob in doc["obstacles"]:
        o = Obstacle(
            tuple(ob["center"]),
            ob["radius"],
            tuple(ob["velocity"]),
            tuple(tuple(s) for s in ob["schedule"]),
        )
        assert np.allclose(o.position(np.asarray(ob["t"])), np.column_stack([ob["x"], ob["y"]]))


def test_same_seed_same_run_other_seed_other_world():
    cfg = small_config(options=SimulationOptions(dt=0.1, max_time=3.0))
    ex = free_space_executor(VEH, 2.0, 0.1, cfg.index)
    a, b, c = (
        simulate(cfg, executor=ex),
        simulate(cfg, executor=ex),
        simulate(cfg, seed=4, executor=ex),
    )
    assert a.obstacles == b.obstacles and a.obstacles != c.obstacles
    assert np.array_equal(a.result.states, b.result.states)
    # the time limit is checked between legs: the leg in progress is finished
    assert a.result.stopped == "time limit" and 3.0 <= a.result.t[-1] <= 3.0 + 10.0


def test_skip_and_revisit_policy():
    """A leg that cannot reach its waypoint is skipped and retried after the route."""
    wps = np.array([[0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [6.0, 0.0, 0.0], [9.0, 0.0, 0.0]])
    base = free_space_executor(VEH, 1.5, 0.1, "curvature")
    attempts = {"n": 0}

    def blocked_once(req):
        run = base(req)
        if abs(req.goal.x - 6.0) < 1e-9 and attempts["n"] == 0:
            attempts["n"] += 1
            half = run.t.size // 2  # stop half-way: waypoint not reached
            cut = int(np.searchsorted(run.steps, half))
            end = int(run.steps[cut])
            return LegRun(
                t=run.t[:end],
                states=run.states[:end],
                inputs=run.inputs[:end],
                steps=run.steps[: cut + 1],
                reached=False,
                status="blocked",
                replans=run.replans[:cut],
                fallbacks=[{"t": float(run.t[end - 1]), "kind": "blocked"}],
            )
        return run

    res = run_patrol(
        wps,
        [1, 1, 1],
        np.array([0.0, 0.0, 0.0, 0.0]),
        VEH,
        [],
        Sensor(5.0),
        blocked_once,
        SimulationOptions(dt=0.1, max_revisits=1),
    )
    assert [v for v, _ in res.visits] == [0, 1, 3, 2]  # 2 skipped, revisited after 3
    assert res.skipped == () and len(res.fallbacks) == 1
    attempts["n"] = 0
    never = run_patrol(
        wps,
        [1, 1, 1],
        np.array([0.0, 0.0, 0.0, 0.0]),
        VEH,
        [],
        Sensor(5.0),
        blocked_once,
        SimulationOptions(dt=0.1, max_revisits=0),
    )
    assert never.skipped == (2,) and 2 not in {v for v, _ in never.visits}


def test_reverse_leg_drives_backwards():
    wps = np.array([[0.0, 0.0, 0.0], [5.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    res = run_patrol(
        wps,
        [1, -1],
        np.array([0.0, 0.0, 0.0, 0.0]),
        VEH,
        [],
        Sensor(5.0),
        free_space_executor(VEH, 0.5, 0.1, "curvature"),
        SimulationOptions(dt=0.1),
    )
    back = res.legs[-1]
    a, b = back.sample_range
    assert back.reverse and back.reached
    assert np.all(res.inputs[a:b, 0] < 0)  # wheels turning backwards
    assert np.allclose(np.cos(res.states[a:b, 2]), 1.0, atol=1e-6)  # still facing +x
    assert res.states[b - 1, 0] == pytest.approx(1.0, abs=1e-6)


def test_animate_command(tiny_run, tmp_path):
    _, doc = tiny_run
    path = tmp_path / "run.json"
    path.write_text(json.dumps(doc))
    gif = tmp_path / "run.gif"
    assert main(["animate", str(path), "--out", str(gif), "--frames", "6", "--dpi", "40"]) == 0
    data = gif.read_bytes()
    assert data[:6] in (b"GIF87a", b"GIF89a")
    from PIL import Image

    with Image.open(gif) as im:
        assert im.n_frames == 6


def test_animate_rejects_other_json(tmp_path, capsys):
    bad = tmp_path / "x.json"
    bad.write_text(json.dumps({"rows": []}))
    assert main(["animate", str(bad), "--out", str(tmp_path / "x.gif")]) == 2
    assert "not a run document" in capsys.readouterr().err


def test_planning_error_is_a_failed_leg_not_a_crash():
    from coverage_opt.errors import SingularityError

    wps = np.array([[0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [6.0, 0.0, 0.0]])
    base = free_space_executor(VEH, 1.5, 0.1, "curvature")

    def refuses_three(req):
        if abs(req.goal.x - 3.0) < 1e-9:
            raise SingularityError("heading outside the chart (test)")
        return base(req)

    res = run_patrol(
        wps,
        [1, 1],
        np.array([0.0, 0.0, 0.0, 0.0]),
        VEH,
        [],
        Sensor(5.0),
        refuses_three,
        SimulationOptions(dt=0.1, max_revisits=1),
    )
    assert res.skipped == (1,) and [v for v, _ in res.visits] == [0, 2]
    errs = [f for f in res.fallbacks if f["kind"] == "planning_error"]
    assert len(errs) == 2 and "outside the chart" in errs[0]["detail"]
    assert any(leg.status.startswith("planning error") for leg in res.legs)


def test_collisions_are_classified_in_metrics_and_document():
    # the free-space executor ignores obstacles: it drives through an obstacle parked on a
    # waypoint, which it had in sight long before (avoidable: stopping earlier misses it)
    ex = free_space_executor(VEH, 0.5, 0.01, "curvature")
    free = simulate(small_config(obstacles=(), random_obstacles=None), executor=ex)
    wx, wy = free.result.waypoints[2, :2]
    cfg = small_config(obstacles=(Obstacle((float(wx), float(wy)), 0.4),), random_obstacles=None)
    run = simulate(cfg, executor=ex)
    m = run.metrics
    events = m["collision_events"]
    assert m["collisions"] == len(events) >= 1
    assert m["collisions_avoidable"] + m["collisions_unavoidable"] == len(events)
    assert m["collisions_avoidable"] >= 1
    doc = to_jsonable(run_to_dict(run))
    assert doc["collision_events"] == to_jsonable(events)
    for ev in events:
        assert ev["class"] in ("avoidable", "unavoidable") and ev["obstacle"] == 0
        assert ev["threat_t"] <= ev["t"]
        assert (ev["witness"] is None) == (ev["class"] == "unavoidable")
        if ev["witness"] is not None:
            assert ev["witness"]["t_start"] >= ev["threat_t"] - 1e-9
            assert ev["witness"]["min_clearance"] >= 0.0


def test_turn_margin_inflates_what_the_planner_senses_not_the_world():
    """``[simulation] turn_margin``: every sensed obstacle reaches the leg executor with its
    radius grown by the margin (less only where the robot has less than twice the margin to
    spare, see the next test); the true obstacles (metrics, clearance) keep their radius."""
    seen: list[tuple[float, float]] = []
    inner = free_space_executor(VEH, 0.5, 0.01, "curvature")

    def recording(req):
        q = np.asarray(req.state, dtype=float)
        for m in req.sense(req.t_start, q):
            spare = np.hypot(q[0] - m.center[0], q[1] - m.center[1]) - (VEH.radius + 0.4)
            seen.append((m.radius, spare))
        return inner(req)

    obstacle = Obstacle((7.0, 4.5), 0.4, (0.0, 0.0))  # static, always within sensing range
    with pytest.raises(InvalidParameterError, match="turn_margin"):
        SimulationOptions(turn_margin=-0.1)
    cfg = small_config(
        obstacles=(obstacle,),
        random_obstacles=None,
        options=SimulationOptions(dt=0.01, max_time=20.0, turn_margin=0.35),
    )
    run = simulate(cfg, executor=recording)
    assert seen, "the obstacle was never sensed"
    full = [r for r, spare in seen if spare >= 0.7 + VEH.wheelbase]
    assert full and all(r == pytest.approx(0.75, abs=1e-12) for r in full)
    assert all(0.4 <= r <= 0.75 + 1e-12 for r, _ in seen)
    assert run.obstacles[0].radius == 0.4  # the world is unchanged


def test_the_turn_guard_never_puts_the_robot_inside_a_grown_obstacle():
    """The guard is the margin while the robot has twice that to spare, else half its spare
    distance (guide point or the planner's rear axle, whichever is closer), never negative."""
    from coverage_opt.sim.patrol_loop import turn_guard
    from coverage_opt.sim.world import Measurement

    veh = VEH  # r0 + r_i below, l/2 on the rear axle
    r0, half = veh.radius, 0.5 * veh.wheelbase
    m = Measurement(0, (10.0, 0.0), (0.0, 0.0), 0.4)
    far = np.array([0.0, 0.0, 0.0, 0.0])  # heading at the obstacle: the rear axle is farther
    assert turn_guard(m, far, veh, 0.1) == 0.1
    # guide point 0.1 m clear, heading at it: guard 0.05; heading away: the rear axle is then
    # l/2 closer than the guide point and rho has l/2 more, so the rear margin is 0.1 - 0 too
    near = np.array([10.0 - 0.4 - r0 - 0.1, 0.0, 0.0, 0.0])
    assert turn_guard(m, near, veh, 0.1) == pytest.approx(0.05, abs=1e-12)
    away = near.copy()
    away[2] = np.pi  # the rear axle l/2 nearer the obstacle: rear margin 0.1 - l
    assert turn_guard(m, away, veh, 0.1) == 0.0
    inside = np.array([10.0 - 0.4 - r0 + 0.05, 0.0, 0.0, 0.0])  # already in contact
    assert turn_guard(m, inside, veh, 0.1) == 0.0
    # the grown disk never contains the robot: guide clearance to the grown obstacle >= 0
    rng = np.random.default_rng(3)
    for _ in range(200):
        st = np.array([rng.uniform(8.0, 12.0), rng.uniform(-2.0, 2.0), rng.uniform(-3, 3), 0.0])
        g = turn_guard(m, st, veh, 0.1)
        spare = np.hypot(st[0] - 10.0, st[1]) - (r0 + 0.4)
        assert 0.0 <= g <= 0.1 and (spare < 0 or spare - g >= 0.5 * spare - 1e-12)
        assert g == 0.1 or g <= 0.5 * spare + half + 1e-12
