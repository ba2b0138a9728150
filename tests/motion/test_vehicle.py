"""Tests of the vehicle model (12) and the chained-form maps (14)/(15), corrected per ERRATA."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from coverage_opt.errors import CoverageOptError, InvalidParameterError, SingularityError
from coverage_opt.motion.vehicle import (
    Vehicle,
    chained_to_inputs,
    chained_to_state,
    guide_to_rear,
    inputs_to_chained,
    kinematics,
    rear_to_guide,
    state_to_chained,
)

TIGHT = {"method": "DOP853", "rtol": 1e-10, "atol": 1e-12}

coord = st.floats(-1e3, 1e3, allow_nan=False)
angle_in_chart = st.floats(-1.45, 1.45, allow_nan=False)
wheelbase = st.floats(0.2, 5.0)
vehicles = st.builds(
    Vehicle,
    wheelbase=wheelbase,
    wheel_radius=st.floats(0.05, 0.5),
    radius=st.floats(0.0, 2.0),
    max_steer=st.floats(0.1, 1.5),
)


def chained_rhs(z: np.ndarray, v1: float, v2: float) -> np.ndarray:
    """Chained system (13): z1' = v1, z2' = v2, z3' = z2 v1, z4' = z3 v1."""
    return np.array([v1, v2, z[1] * v1, z[2] * v1])


# ---------------------------------------------------------------------- parameters
@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [
        ({"wheelbase": 0.0}, "wheelbase"),
        ({"wheelbase": -1.0}, "wheelbase"),
        ({"wheel_radius": math.nan}, "wheel_radius"),
        ({"speed": 0.0}, "speed"),
        ({"radius": -0.1}, "radius"),
        ({"max_steer": math.pi / 2}, "max_steer"),
        ({"max_steer": 0.0}, "max_steer"),
        ({"max_steer_rate": -1.0}, "max_steer_rate"),
    ],
)
def test_vehicle_rejects_bad_parameters(kwargs: dict, fragment: str) -> None:
    with pytest.raises(InvalidParameterError, match=fragment):
        Vehicle(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [
        ({"wheelbase": True}, "Vehicle.wheelbase must be a number, got True"),
        ({"radius": "0.5"}, "Vehicle.radius must be a number, got '0.5'"),
        ({"max_steer": None}, "Vehicle.max_steer must be a number, got None"),
        ({"max_steer_rate": "fast"}, "Vehicle.max_steer_rate must be a number"),
    ],
)
def test_vehicle_rejects_non_numbers(kwargs: dict, fragment: str) -> None:
    with pytest.raises(InvalidParameterError, match=fragment):
        Vehicle(**kwargs)


def test_vehicle_accepts_numpy_scalars_and_stores_floats() -> None:
    v = Vehicle(
        wheelbase=np.float32(1.5), wheel_radius=np.float64(0.2), radius=np.int64(1),
        max_steer=np.float32(0.5), max_steer_rate=np.int32(2), speed=np.int64(3),
    )
    assert v.wheelbase == 1.5 and v.radius == 1.0 and v.speed == 3.0 and v.max_steer_rate == 2.0
    assert all(
        type(getattr(v, name)) is float
        for name in ("wheelbase", "wheel_radius", "radius", "max_steer", "max_steer_rate", "speed")
    )


def test_vehicle_derived_quantities() -> None:
    v = Vehicle(wheelbase=2.0, max_steer=math.atan(0.5), radius=0.6)
    assert v.min_turning_radius == pytest.approx(4.0, rel=1e-14)
    assert v.max_curvature == pytest.approx(0.25, rel=1e-14)
    assert v.clearance_margin(0.5) == pytest.approx(0.5 + 0.6 + 1.0)


# ---------------------------------------------------------------------- round trips
@settings(max_examples=100, deadline=None)
@given(coord, coord, angle_in_chart, angle_in_chart, wheelbase)
def test_state_chained_round_trip(x: float, y: float, th: float, ph: float, l: float) -> None:  # noqa: E741
    q = np.array([x, y, th, ph])
    z = state_to_chained(q, l)
    assert z[0] == pytest.approx(x - 0.5 * l * math.cos(th), abs=1e-12)
    assert z[2] == pytest.approx(math.tan(th), rel=1e-12)
    np.testing.assert_allclose(chained_to_state(z, l), q, rtol=1e-12, atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(
    st.lists(st.floats(-50.0, 50.0), min_size=4, max_size=4),
    wheelbase,
)
def test_chained_state_round_trip(zl: list[float], l: float) -> None:  # noqa: E741
    z = np.array(zl)
    q = chained_to_state(z, l)
    assert abs(q[2]) < math.pi / 2 and abs(q[3]) < math.pi / 2
    np.testing.assert_allclose(state_to_chained(q, l), z, rtol=1e-9, atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(
    vehicles,
    angle_in_chart,
    angle_in_chart,
    st.floats(-20.0, 20.0),
    st.floats(-5.0, 5.0),
)
def test_inputs_round_trip(veh: Vehicle, th: float, ph: float, u1: float, u2: float) -> None:
    q = np.array([1.0, -2.0, th, ph])
    v = inputs_to_chained(q, [u1, u2], veh)
    np.testing.assert_allclose(chained_to_inputs(q, v, veh), [u1, u2], rtol=1e-9, atol=1e-9)


def test_maps_are_vectorised() -> None:
    rng = np.random.default_rng(5)
    q = np.column_stack(
        [rng.normal(size=(7, 2)), rng.uniform(-1.4, 1.4, size=7), rng.uniform(-1.4, 1.4, size=7)]
    ).reshape(7, 4)
    z = state_to_chained(q, 1.3)
    assert z.shape == (7, 4)
    for i in range(7):
        np.testing.assert_array_equal(z[i], state_to_chained(q[i], 1.3))
    veh = Vehicle(wheelbase=1.3)
    u = chained_to_inputs(q, rng.normal(size=(7, 2)), veh)
    assert u.shape == (7, 2)


def test_guide_rear_round_trip() -> None:
    px, py = guide_to_rear(3.0, 4.0, 0.7, 2.0)
    assert (px, py) == pytest.approx((3.0 - math.cos(0.7), 4.0 - math.sin(0.7)))
    assert rear_to_guide(px, py, 0.7, 2.0) == pytest.approx((3.0, 4.0), abs=1e-15)


# ---------------------------------------------------------------------- singularities
@pytest.mark.parametrize(
    ("theta", "phi", "fragment"),
    [
        (math.pi / 2, 0.0, "theta"),
        (-math.pi / 2, 0.0, "theta"),
        (2.5, 0.0, "theta"),
        (0.0, math.pi / 2, "phi"),
        (0.3, -1.6, "phi"),
    ],
)
def test_singular_states_raise(theta: float, phi: float, fragment: str) -> None:
    veh = Vehicle()
    q = [0.0, 0.0, theta, phi]
    for call in (
        lambda: state_to_chained(q, 1.0),
        lambda: chained_to_inputs(q, [1.0, 0.0], veh),
        lambda: inputs_to_chained(q, [1.0, 0.0], veh),
    ):
        with pytest.raises(SingularityError, match=fragment) as info:
            call()
        assert isinstance(info.value, ValueError) and isinstance(info.value, CoverageOptError)


def test_bad_shapes_and_values_raise() -> None:
    with pytest.raises(InvalidParameterError, match="last dimension 4"):
        state_to_chained([0.0, 0.0, 0.0], 1.0)
    with pytest.raises(InvalidParameterError, match="finite"):
        state_to_chained([0.0, math.nan, 0.0, 0.0], 1.0)
    with pytest.raises(InvalidParameterError, match="last dimension 4"):
        chained_to_state(np.zeros((3, 5)), 1.0)


# ---------------------------------------------------------------------- model (12)
@settings(max_examples=100, deadline=None)
@given(vehicles, angle_in_chart, angle_in_chart, st.floats(-10, 10), st.floats(-3, 3))
def test_kinematics_respects_both_nonholonomic_constraints(
    veh: Vehicle, th: float, ph: float, u1: float, u2: float
) -> None:
    """Rear axle moves along theta at rho*u1; front axle moves along theta + phi."""
    qd = kinematics([0.3, -0.2, th, ph], [u1, u2], veh)
    half = 0.5 * veh.wheelbase
    c, s = math.cos(th), math.sin(th)
    rear_v = qd[:2] + half * qd[2] * np.array([s, -c])
    front_v = qd[:2] - half * qd[2] * np.array([s, -c])
    np.testing.assert_allclose(rear_v, veh.wheel_radius * u1 * np.array([c, s]), atol=1e-9)
    lateral = -math.sin(th + ph) * front_v[0] + math.cos(th + ph) * front_v[1]
    assert lateral == pytest.approx(0.0, abs=1e-9 * (1.0 + abs(u1)) / math.cos(ph) ** 2)
    assert qd[3] == u2


@settings(max_examples=100, deadline=None)
@given(vehicles, angle_in_chart, st.floats(-1.3, 1.3), st.floats(-5, 5), st.floats(-2, 2))
def test_chained_form_is_the_derivative_of_the_state_map(
    veh: Vehicle, th: float, ph: float, u1: float, u2: float
) -> None:
    """d/dt z(q(t)) under model (12) equals the chained system (13) with v = map(u)."""
    q = np.array([0.7, 0.1, th, ph])
    qd = kinematics(q, [u1, u2], veh)
    eps = 1e-6
    dz = (
        state_to_chained(q + eps * qd, veh.wheelbase)
        - state_to_chained(q - eps * qd, veh.wheelbase)
    ) / (2 * eps)
    v1, v2 = inputs_to_chained(q, [u1, u2], veh)
    expected = chained_rhs(state_to_chained(q, veh.wheelbase), v1, v2)
    np.testing.assert_allclose(dz, expected, rtol=1e-5, atol=1e-5 * (1 + np.abs(expected).max()))


def test_integrating_chained_and_model_gives_same_trajectory() -> None:
    """Chained system (13) under v(t) == model (12) under u = map(q, v(t)) from matching states."""
    veh = Vehicle(wheelbase=1.2, wheel_radius=0.2)
    q0 = np.array([2.0, -1.0, 0.4, -0.2])
    z0 = state_to_chained(q0, veh.wheelbase)

    def v_of_t(t: float) -> tuple[float, float]:
        return 1.0 + 0.3 * math.sin(t), 0.25 * math.cos(1.3 * t)

    t_eval = np.linspace(0.0, 4.0, 81)
    zs = solve_ivp(lambda t, z: chained_rhs(z, *v_of_t(t)), (0, 4), z0, t_eval=t_eval, **TIGHT)
    qs = solve_ivp(
        lambda t, q: kinematics(q, chained_to_inputs(q, v_of_t(t), veh), veh),
        (0, 4),
        q0,
        t_eval=t_eval,
        **TIGHT,
    )
    assert zs.success and qs.success
    z_from_q = state_to_chained(qs.y.T, veh.wheelbase)
    # the trajectory really turns (else the test would be weak)
    assert np.ptp(qs.y[2]) > 0.3 and np.ptp(qs.y[3]) > 0.2
    np.testing.assert_allclose(z_from_q, zs.y.T, rtol=0, atol=1e-8)
    np.testing.assert_allclose(chained_to_state(zs.y.T, veh.wheelbase), qs.y.T, atol=1e-8)


def test_integrating_model_and_chained_under_wheel_inputs_agree() -> None:
    """Reverse direction: model (12) under u(t) == chained system under v = map^-1(q(z), u(t))."""
    veh = Vehicle(wheelbase=0.8, wheel_radius=0.1)
    q0 = np.array([0.0, 0.0, -0.3, 0.1])

    def u_of_t(t: float) -> tuple[float, float]:
        return 8.0 + math.cos(t), 0.3 * math.sin(2.0 * t)

    t_eval = np.linspace(0.0, 3.0, 61)
    qs = solve_ivp(lambda t, q: kinematics(q, u_of_t(t), veh), (0, 3), q0, t_eval=t_eval, **TIGHT)
    zs = solve_ivp(
        lambda t, z: chained_rhs(
            z, *inputs_to_chained(chained_to_state(z, veh.wheelbase), u_of_t(t), veh)
        ),
        (0, 3),
        state_to_chained(q0, veh.wheelbase),
        t_eval=t_eval,
        **TIGHT,
    )
    assert qs.success and zs.success
    np.testing.assert_allclose(chained_to_state(zs.y.T, veh.wheelbase), qs.y.T, atol=1e-8)
