"""The collision oracle (issue 14): avoidable vs unavoidable, with verified witnesses."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.integrate import integrate_inputs
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.sim.metrics import clearance_check
from coverage_opt.sim.oracle import (
    OracleOptions,
    classify_collisions,
    classify_document,
    threat_time,
)
from coverage_opt.trajectory.obstacles import Obstacle

VEHICLE = Vehicle(wheelbase=0.6, wheel_radius=0.15, radius=0.4, max_steer=0.7, speed=1.0)
FAST = OracleOptions(samples=128, iterations=4)


def _standing(t_end: float, dt: float = 0.05):
    t = np.arange(0.0, t_end + 1e-9, dt)
    return t, np.zeros((t.size, 4))


def _collide(t, states, obstacles):
    rep = clearance_check(t, states[:, :2], obstacles, VEHICLE.radius)
    assert rep.collision
    return rep.collision_intervals


def test_threat_time_is_the_start_of_the_last_sensed_interval():
    # seen from 0 to 1 s (within 4 m), gone, seen again from 6 s until contact
    ob = Obstacle((3.0, 0.0), 0.5, (5.0, 0.0), schedule=((1.0, 0.0, 0.0), (3.0, -1.0, 0.0)))
    t = np.linspace(0.0, 11.0, 111)
    # at 1 s the obstacle is at x = 8 (unseen), from 3 s it returns at 1 m/s: x = 8 - (t - 3)
    assert threat_time(t, np.zeros((t.size, 2)), ob, 4.0, 10.0) == pytest.approx(7.0)
    assert threat_time(t, np.zeros((t.size, 2)), ob, math.inf, 10.0) == 0.0
    # a sensing radius below the contact distance: known only at contact
    assert threat_time(t, np.zeros((t.size, 2)), ob, 0.1, 10.0) == 10.0


def test_a_slow_mover_seen_early_is_avoidable_and_the_witness_replays():
    ob = Obstacle((8.0, 0.0), 0.5, (-0.5, 0.0))
    t, q = _standing(20.0)
    intervals = _collide(t, q, [ob])
    (ev,) = classify_collisions(t, q, [ob], VEHICLE, 8.0, intervals, options=FAST)
    assert ev.cls == "avoidable" and ev.obstacle == 0
    assert ev.threat_t == 0.0 and ev.t == pytest.approx(intervals[0][0])
    w = ev.witness
    assert w is not None and w["min_clearance"] >= 0.0
    # replay the witness independently: piecewise-constant inputs through scipy, dense check
    qq = [np.asarray(w["state"])]
    tt = [w["t_start"]]
    for t0, t1, u1, u2 in w["pieces"]:
        assert abs(u1) * VEHICLE.wheel_radius <= VEHICLE.speed + 1e-12
        assert abs(u2) <= VEHICLE.max_steer_rate + 1e-12
        grid = np.linspace(t0, t1, 11)
        qs = integrate_inputs(VEHICLE, qq[-1], grid, lambda _t, a=u1, b=u2: (a, b))
        qq.append(qs[-1])
        tt.append(t1)
        assert np.all(np.abs(qs[:, 3]) <= VEHICLE.max_steer + 1e-9)
        rep = clearance_check(grid, qs[:, :2], [ob], VEHICLE.radius)
        assert rep.min_clearance >= 0.0
    assert tt[-1] >= ev.t_end + FAST.after - 1e-9


def test_a_mover_known_only_at_contact_is_unavoidable():
    ob = Obstacle((6.0, 0.0), 0.5, (-2.0, 0.0))
    t, q = _standing(6.0)
    intervals = _collide(t, q, [ob])
    (ev,) = classify_collisions(t, q, [ob], VEHICLE, 0.9, intervals, options=FAST)
    assert ev.cls == "unavoidable" and ev.witness is None
    assert ev.threat_t == pytest.approx(ev.t, abs=0.05)
    assert ev.best_clearance < FAST.margin


def test_the_region_can_make_a_collision_unavoidable():
    # a robot in a 1.2 m wide corridor end, a mover filling the corridor comes at it: inside
    # Omega there is nowhere to go; without the region the witness leaves sideways
    ob = Obstacle((6.0, 0.0), 0.55, (-0.6, 0.0))
    t, q = _standing(12.0)
    corridor = shapely.box(-0.6, -0.6, 20.0, 0.6)
    intervals = _collide(t, q, [ob])
    free = classify_collisions(t, q, [ob], VEHICLE, 8.0, intervals, options=FAST)
    boxed = classify_collisions(
        t, q, [ob], VEHICLE, 8.0, intervals, region=corridor, options=FAST
    )
    assert free[0].cls == "avoidable"
    assert boxed[0].cls == "unavoidable"


def test_classify_document_reads_a_run_document():
    ob = Obstacle((8.0, 0.0), 0.5, (-0.5, 0.0))
    t, q = _standing(20.0)
    intervals = _collide(t, q, [ob])
    doc = {
        "trajectory": {"t": t, "x": q[:, 0], "y": q[:, 1], "theta": q[:, 2], "phi": q[:, 3]},
        "obstacles": [
            {"center": [8.0, 0.0], "velocity": [-0.5, 0.0], "schedule": [], "radius": 0.5}
        ],
        "collision_intervals": [list(iv) for iv in intervals],
        "region": {"exterior": [[-20, -20], [20, -20], [20, 20], [-20, 20]], "holes": []},
        "sensing_radius": 8.0,
        "config": {
            "vehicle": {
                "wheelbase": 0.6, "wheel_radius": 0.15, "radius": 0.4, "max_steer": 0.7,
                "max_steer_rate": 1.5, "speed": 1.0,
            }
        },
    }
    (ev,) = classify_document(doc, FAST)
    assert set(ev) >= {"t", "obstacle", "threat_t", "class", "witness"}
    assert ev["class"] == "avoidable"


def test_options_are_checked():
    with pytest.raises(InvalidParameterError, match="piece / dt"):
        OracleOptions(piece=0.5, dt=0.3)
    with pytest.raises(InvalidParameterError, match="samples"):
        OracleOptions(samples=2)


def test_after_change_tells_foreknowledge_from_reaction():
    # a mover passes 2 m beside the standing robot and turns at it 0.25 s before contact
    # would be possible to avoid: avoidable with foreknowledge, not after the turn
    ob = Obstacle((-6.0, 2.0), 0.5, (1.0, 0.0), schedule=((6.0, 0.0, -3.0),))
    t, q = _standing(10.0)
    intervals = _collide(t, q, [ob])
    (ev,) = classify_collisions(t, q, [ob], VEHICLE, 8.0, intervals, options=FAST)
    assert ev.cls == "avoidable"
    assert ev.after_change is not None and ev.after_change["t_change"] == 6.0
    assert ev.after_change["avoidable"] is False
    # a mover that turns at the robot early: avoidable after the change too
    ob = Obstacle((-6.0, 2.0), 0.5, (1.0, 0.0), schedule=((1.0, 1.0, -0.4),))
    intervals = _collide(t, q, [ob])
    (ev,) = classify_collisions(t, q, [ob], VEHICLE, 8.0, intervals, options=FAST)
    assert ev.cls == "avoidable" and ev.after_change is not None
    assert ev.after_change["avoidable"] is True


def test_after_change_starts_at_sampling_instants_when_given():
    # the early turn of the test above, but the loop's instants are 2 s apart and none falls
    # between the turn and the contact: not avoidable by reacting at an instant
    ob = Obstacle((-6.0, 2.0), 0.5, (1.0, 0.0), schedule=((1.0, 1.0, -0.4),))
    t, q = _standing(10.0)
    intervals = _collide(t, q, [ob])
    a = intervals[0][0]
    (ev,) = classify_collisions(
        t, q, [ob], VEHICLE, 8.0, intervals, options=FAST, instants=[0.0, a + 0.1]
    )
    assert ev.cls == "avoidable" and ev.after_change == {"t_change": 1.0, "avoidable": False}
