"""Continuous-curvature paths (motion/cc_turns.py) and the route's CC via poses.

The paths are checked against the true kinematic model (12), integrated under the steering rate
their curvature profile asks for (nothing of the path's own integration is re-used), and the
route with CC vias against the same route with the Dubins vias only.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.cc_turns import (
    CCLimits,
    cc_limits,
    cc_path,
    cc_sample,
    cc_states,
    cc_turn,
    cc_turn_from,
)
from coverage_opt.motion.integrate import integrate_inputs
from coverage_opt.motion.route import route_states
from coverage_opt.motion.route_eval import RouteContext
from coverage_opt.motion.vehicle import Vehicle

CAR = Vehicle(wheelbase=0.6, wheel_radius=0.15, radius=0.4, max_steer=0.7, max_steer_rate=1.5)
CAR1 = Vehicle(wheelbase=1.0, wheel_radius=0.2, radius=0.6, max_steer=0.7, max_steer_rate=1.5)


def _deflection(pieces):
    p = np.asarray(pieces, dtype=float)
    return float(np.sum(p[:, 0] * 0.5 * (p[:, 1] + p[:, 2])))


@pytest.mark.parametrize("k0", [0.0, 0.4, 1.0, -0.7])
@pytest.mark.parametrize("delta", [-2.5, -0.6, -0.1, 0.03, 0.3, 1.2, 3.0])
def test_turn_from_a_curvature_is_continuous_within_limits_and_turns_exactly(k0, delta):
    lim = CCLimits(kappa=1.0, sigma=2.0)
    pcs = np.asarray(cc_turn_from(k0, delta, lim))
    assert pcs[0, 1] == k0 and pcs[-1, 2] == 0.0
    assert np.all(pcs[:, 0] > 0.0)
    assert np.all(np.abs(pcs[1:, 1] - pcs[:-1, 2]) < 1e-12)  # continuous curvature
    assert np.max(np.abs(pcs[:, 1:])) <= lim.kappa + 1e-12
    assert np.max(np.abs(pcs[:, 2] - pcs[:, 1]) / pcs[:, 0]) <= lim.sigma * (1 + 1e-9)
    assert _deflection(pcs) == pytest.approx(delta, abs=1e-12)


def test_turn_without_arc_below_the_smallest_full_deflection():
    lim = CCLimits(kappa=1.0, sigma=1.0)
    small = cc_turn(0.5 * lim.min_deflection, lim)
    assert len(small) == 2 and max(abs(p[2]) for p in small) < lim.kappa
    assert len(cc_turn(2.0 * lim.min_deflection, lim)) == 3
    assert cc_turn(0.0, lim) == []


def test_limits_come_from_the_servo_at_nominal_speed():
    lim = cc_limits(CAR, reserve=0.1)
    phi = 0.9 * CAR.max_steer
    assert lim.kappa == pytest.approx(math.tan(phi) / CAR.wheelbase)
    # d kappa / ds = u2 / (l v cos^2 phi): the servo's 0.9 x 1.5 rad/s at full reserved lock
    assert lim.sigma == pytest.approx(0.9 * 1.5 * math.cos(phi) ** 2 / 0.6)
    assert cc_limits(CAR, sharpness=4.0).sigma == pytest.approx(4.0 * lim.sigma)
    with pytest.raises(InvalidParameterError, match="reserve"):
        cc_limits(CAR, reserve=1.0)
    with pytest.raises(InvalidParameterError, match="steer_fraction"):
        cc_limits(CAR, steer_fraction=0.0)


def _drive(vehicle, path, speed=1.0):
    """Integrate model (12) at rear-axle speed ``speed`` under the steering rate of the path's
    curvature profile; returns the integrated states at the end of every piece."""
    l, rho = vehicle.wheelbase, vehicle.wheel_radius  # noqa: E741
    pcs = np.asarray(path.pieces)
    edges = np.concatenate([[0.0], np.cumsum(pcs[:, 0])])

    def u_of_t(t):
        s = min(max(t * speed, 0.0), edges[-1])
        k = min(int(np.searchsorted(edges, s, side="right")) - 1, len(pcs) - 1)
        ln, k0, k1 = pcs[k]
        kap = k0 + (k1 - k0) * (s - edges[k]) / ln
        dk = (k1 - k0) / ln
        return (speed / rho, speed * l * dk / (1.0 + (l * kap) ** 2))

    x, y, th = path.start
    q0 = [x + 0.5 * l * math.cos(th), y + 0.5 * l * math.sin(th), th,
          math.atan(l * pcs[0, 1])]
    t = edges / speed
    return integrate_inputs(vehicle, q0, t, u_of_t, max_step=0.05), u_of_t, t


@pytest.mark.parametrize(
    "goal, k_start, k_goal",
    [((0.0, 4.0, math.pi), 0.0, 0.0), ((5.0, 1.5, -0.8), 0.0, 0.0), ((3.0, -3.0, 2.5), 0.9, -0.5)],
)
def test_path_is_driven_by_the_true_model_within_steering_and_rate_limits(goal, k_start, k_goal):
    lim = cc_limits(CAR)
    path = cc_path((0.0, 0.0, 0.0), goal, lim, kappa_start=k_start, kappa_goal=k_goal)
    assert path is not None
    q, u_of_t, t = _drive(CAR, path)
    l = CAR.wheelbase  # noqa: E741
    gx = goal[0] + 0.5 * l * math.cos(goal[2])
    gy = goal[1] + 0.5 * l * math.sin(goal[2])
    assert math.hypot(q[-1, 0] - gx, q[-1, 1] - gy) < 1e-5
    assert abs(math.remainder(q[-1, 2] - goal[2], 2 * math.pi)) < 1e-6
    assert q[-1, 3] == pytest.approx(math.atan(l * k_goal), abs=1e-6)
    tt = np.linspace(0.0, t[-1], 2001)
    u2 = np.array([u_of_t(v)[1] for v in tt])
    assert np.max(np.abs(u2)) <= 0.9 * CAR.max_steer_rate * (1 + 1e-9)
    assert np.max(np.abs(q[:, 3])) <= 0.9 * CAR.max_steer + 1e-9
    # the path's own sampling agrees with the integration at the piece ends
    ends = cc_sample(path, 0.01)
    assert math.hypot(ends[-1, 0] - goal[0], ends[-1, 1] - goal[1]) < 1e-6


def test_states_cut_arcs_and_keep_the_junctions():
    lim = CCLimits(kappa=1.0, sigma=4.0)
    path = cc_path((0.0, 0.0, 0.0), (0.0, 4.0, math.pi), lim)
    st = cc_states(path, max_turn=math.radians(30.0), min_gap=0.05)
    kap = np.abs(st[:, 3])
    assert np.all(kap <= lim.kappa + 1e-12)
    assert np.count_nonzero(np.isclose(kap, lim.kappa)) >= 4  # junctions and arc pieces
    turns = np.abs(np.diff(st[:, 2]))
    assert np.all(turns <= math.radians(30.0) + 1e-9)


def _route(turns_deg, chord):
    p, a = [np.zeros(2)], 0.0
    for t in [0.0, *turns_deg]:
        a += math.radians(t)
        p.append(p[-1] + chord * np.array([math.cos(a), math.sin(a)]))
    return np.array(p)


def test_cc_vias_shorten_the_hairpin_repair():
    """Two 120 degree turns in opposite senses 3.08 m apart (the hexagonal spiral of the field
    at R_c = 1.5 turning radii, l = 1 m): the Dubins vias loop (30.4 m planned for 15.4 m of
    polyline); the CC window along the Dubins reference's headings stays near 23 m."""
    pts = _route([0.0, -120.0, 120.0, -60.0], 3.08)
    gears = np.ones(len(pts) - 1)
    poly = float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))
    old = route_states(pts, gears, RouteContext(CAR1, cc_vias=False), start=(0.0, 0.0))
    new = route_states(pts, gears, RouteContext(CAR1, cc_vias=True), start=(0.0, 0.0))
    assert old.feasible and new.feasible
    assert new.summary()["length"] <= 1.55 * poly < old.summary()["length"]
    assert new.summary()["peak_steer"] <= CAR1.max_steer
