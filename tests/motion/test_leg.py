"""Tests of the leg frame, the time-parametrised leg plan, re-planning and the verification."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from coverage_opt.errors import InvalidParameterError, SingularityError
from coverage_opt.motion.frame import LegFrame, wrap_angle
from coverage_opt.motion.integrate import integrate_inputs, verify_leg
from coverage_opt.motion.leg import LegPlan, plan_leg, replan
from coverage_opt.motion.vehicle import Vehicle, inputs_to_chained, state_to_chained
from coverage_opt.types import Pose

VEH = Vehicle(wheelbase=1.0, wheel_radius=0.15, radius=0.6, max_steer=0.7, speed=1.0)

# The five legs of the closing note (plus the example); all smooth.
LEGS = {
    "straight": (Pose(0.0, 0.0, 0.0), Pose(10.0, 0.0, 0.0), None),
    "issue-example": (Pose(0.0, 0.0, 0.0), Pose(10.0, 2.0, 0.3), 12.0),
    "s-curve": (Pose(0.0, 0.0, 0.0), Pose(12.0, 3.0, 0.0), None),
    "heading-80deg": (Pose(0.0, 0.0, math.radians(-10)), Pose(8.0, 6.0, math.radians(70)), 12.0),
    "short": (Pose(1.0, 1.0, 0.5), Pose(2.5, 2.2, 0.7), 2.5),
    "long": (Pose(500.0, 300.0, 0.2), Pose(700.0, 350.0, -0.1), None),
    "westward": (Pose(3.0, 1.0, math.pi - 0.2), Pose(-7.0, 2.0, -math.pi + 0.3), None),
}

coord = st.floats(-500.0, 500.0)
heading = st.floats(-math.pi, math.pi)


@st.composite
def legs(draw: st.DrawFn) -> tuple[Pose, Pose]:
    """Random legs 2..40 m long with end headings within 60 deg of the leg direction."""
    x0, y0 = draw(coord), draw(coord)
    psi = draw(heading)
    length = draw(st.floats(2.0, 40.0))
    th0 = psi + draw(st.floats(-1.0, 1.0))
    thf = psi + draw(st.floats(-1.0, 1.0))
    a = Pose(x0, y0, th0)
    b = Pose(x0 + length * math.cos(psi), y0 + length * math.sin(psi), thf)
    return a, b


# ====================================================================== frame
@settings(max_examples=100, deadline=None)
@given(coord, coord, heading, st.floats(0.1, 100.0), coord, coord, heading, st.floats(-1.5, 1.5))
@example(0.0, 0.0, 2.0, 1.0, 7.372414945039227e-157, 0.0, 0.0, 0.0)  # norm's squares underflowed
def test_frame_round_trips(
    ox: float, oy: float, psi: float, length: float, x: float, y: float, th: float, ph: float
) -> None:
    fr = LegFrame((ox, oy), psi, length)
    p = np.array([[x, y], [y, x]])
    np.testing.assert_allclose(fr.points_to_world(fr.points_to_local(p)), p, atol=1e-9)
    np.testing.assert_allclose(fr.vectors_to_world(fr.vectors_to_local(p)), p, atol=1e-9)
    # rotations preserve lengths; points are translated by the origin (lengths by hypot: the
    # squares in np.linalg.norm underflow for components near 1e-157, hypot's do not)
    np.testing.assert_allclose(
        np.hypot(*fr.vectors_to_local(p).T), np.hypot(*p.T), rtol=1e-12
    )
    np.testing.assert_allclose(fr.points_to_local([ox, oy]), [0.0, 0.0], atol=1e-9)
    q = np.array([x, y, th, ph])
    back = fr.states_to_world(fr.states_to_local(q))
    np.testing.assert_allclose(back[:2], q[:2], atol=1e-9)
    assert float(wrap_angle(back[2] - th)) == pytest.approx(0.0, abs=1e-12)
    assert back[3] == ph
    pose = fr.pose_to_world(fr.pose_to_local(Pose(x, y, th)))
    assert (pose.x, pose.y) == pytest.approx((x, y), abs=1e-9)
    assert float(wrap_angle(pose.theta - th)) == pytest.approx(0.0, abs=1e-12)


@settings(max_examples=100, deadline=None)
@given(legs(), st.floats(0.3, 3.0))
def test_frame_from_poses_puts_rear_axles_on_the_x_axis(leg: tuple, l: float) -> None:  # noqa: E741
    a, b = leg
    try:
        fr = LegFrame.from_poses(a, b, l)
    except SingularityError:
        assume(False)  # short legs with big headings can tilt the rear-axle chord
    for pose, expect_x in ((a, 0.0), (b, fr.length)):
        rear = [pose.x - 0.5 * l * math.cos(pose.theta), pose.y - 0.5 * l * math.sin(pose.theta)]
        local = fr.points_to_local(rear)
        assert local == pytest.approx([expect_x, 0.0], abs=1e-9)
        assert abs(float(fr.heading_to_local(pose.theta))) < math.pi / 2


@pytest.mark.parametrize(
    ("start", "goal", "which", "excess_deg"),
    [
        (Pose(0.0, 0.0, math.radians(100)), Pose(10.0, 0.0, 0.0), "start", 10.0),
        (Pose(0.0, 0.0, 0.0), Pose(10.0, 0.0, math.radians(-135)), "goal", 45.0),
        (Pose(0.0, 0.0, 0.0), Pose(10.0, 0.0, math.pi), "goal", 90.0),
    ],
)
def test_frame_rejects_headings_outside_the_chart(
    start: Pose, goal: Pose, which: str, excess_deg: float
) -> None:
    with pytest.raises(SingularityError, match=f"^{which} pose") as info:
        LegFrame.from_poses(start, goal, 1.0)
    message = str(info.value)
    assert "(-pi/2, pi/2)" in message
    # "by how much": the excess in degrees, computed from the rear-axle chord direction
    reported = float(message.split("exceeds that by ")[1].split("(")[1].split(" deg")[0])
    assert reported == pytest.approx(excess_deg, abs=3.0)
    with pytest.raises(SingularityError, match=f"^{which} pose"):
        plan_leg(start, goal, VEH)


def test_frame_rejects_zero_length_legs() -> None:
    with pytest.raises(InvalidParameterError, match="zero-length leg"):
        LegFrame.from_poses(Pose(1.0, 2.0, 0.3), Pose(1.0, 2.0, 0.3), 1.0)
    # different guide points, same rear-axle point (a turn on the spot)
    with pytest.raises(InvalidParameterError, match="rear-axle points"):
        plan_leg(Pose(0.5, 0.0, 0.0), Pose(0.0, 0.5, math.pi / 2), VEH)
    with pytest.raises(InvalidParameterError, match="length"):
        LegFrame((0.0, 0.0), 0.0, 0.0)


# ====================================================================== plan
@pytest.mark.parametrize("name", sorted(LEGS))
def test_plan_meets_both_ends_and_time_law(name: str) -> None:
    a, b, duration = LEGS[name]
    plan = plan_leg(a, b, VEH, t_start=2.0, t_arrival=None if duration is None else 2.0 + duration)
    alpha = plan.optimal_alpha()
    q = plan.states(np.array([plan.t_start, plan.t_arrival]), alpha)
    np.testing.assert_allclose(q[0], [a.x, a.y, a.theta, 0.0], atol=1e-9)
    np.testing.assert_allclose(q[1, :2], [b.x, b.y], atol=1e-9)
    assert float(wrap_angle(q[1, 2] - b.theta)) == pytest.approx(0.0, abs=1e-10)
    assert q[1, 3] == pytest.approx(0.0, abs=1e-10)
    assert plan.z_start[0] == pytest.approx(0.0, abs=1e-9)
    assert plan.z_goal[0] == pytest.approx(plan.frame.length, rel=1e-12)
    if duration is None:  # default duration: rear-axle distance / nominal speed
        assert plan.duration == pytest.approx(plan.frame.length / VEH.speed, rel=1e-12)
        assert plan.v1 == pytest.approx(VEH.speed, rel=1e-12)
    t = plan.time_grid(11)
    np.testing.assert_allclose(np.diff(plan.z1(t)), plan.v1 * np.diff(t), rtol=1e-9)
    # world headings are continuous along the leg (no wrap at +-pi)
    th = plan.states(plan.time_grid(401), alpha)[:, 2]
    assert np.max(np.abs(np.diff(th))) < 0.1


@settings(max_examples=40, deadline=None)
@given(legs(), st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), st.floats(-1.0, 1.0))
def test_plan_satisfies_the_chained_system(
    leg: tuple, phi0: float, phif: float, rel_alpha: float
) -> None:
    """d/dt of the planned chained state equals (v1, v2, z2 v1, z3 v1) (finite differences)."""
    a, b = leg
    try:
        plan = plan_leg(a, b, VEH, start_steer=phi0, goal_steer=phif)
    except SingularityError:
        assume(False)
    alpha = plan.optimal_alpha() + rel_alpha * 0.1 * plan.frame.length
    t = np.linspace(plan.t_start + 0.1, plan.t_arrival - 0.1, 9)
    eps = 1e-5
    dz = (plan.chained(t + eps, alpha) - plan.chained(t - eps, alpha)) / (2 * eps)
    z = plan.chained(t, alpha)
    v = plan.chained_inputs(t, alpha)
    expected = np.column_stack([v[:, 0], v[:, 1], z[:, 1] * v[:, 0], z[:, 2] * v[:, 0]])
    np.testing.assert_allclose(dz, expected, rtol=1e-5, atol=1e-7 * (1 + np.abs(expected).max()))
    # inputs: invert the map (15) at the planned state; and the scalar path equals the array one
    q_local = plan.states(t, alpha, world=False)
    u = plan.inputs(t, alpha)
    np.testing.assert_allclose(inputs_to_chained(q_local, u, VEH), v, rtol=1e-9, atol=1e-12)
    scalar = plan.input_function(alpha)
    np.testing.assert_allclose([scalar(x) for x in t], u, rtol=1e-11, atol=1e-12)
    # speed and curvature
    np.testing.assert_allclose(plan.speed(t, alpha), VEH.wheel_radius * u[:, 0], rtol=1e-12)
    np.testing.assert_allclose(
        plan.curvature(t, alpha), np.tan(q_local[:, 3]) / VEH.wheelbase, rtol=1e-9, atol=1e-12
    )
    # the rear-axle point is l/2 behind the guide point
    rear = plan.rear_points(t, alpha)
    qw = plan.states(t, alpha)
    np.testing.assert_allclose(
        rear + 0.5 * VEH.wheelbase * np.column_stack([np.cos(qw[:, 2]), np.sin(qw[:, 2])]),
        plan.guide_points(t, alpha),
        atol=1e-9,
    )


def test_plan_goal_steer_and_local_coordinates() -> None:
    a, b = Pose(0.0, 0.0, 0.2), Pose(9.0, 1.0, -0.1)
    plan = plan_leg(a, b, VEH, start_steer=0.15, goal_steer=-0.2, t_arrival=11.0)
    alpha = plan.optimal_alpha("curvature")
    q = plan.states(np.array([0.0, 11.0]), alpha)
    assert q[0, 3] == pytest.approx(0.15, abs=1e-12)
    assert q[1, 3] == pytest.approx(-0.2, abs=1e-12)
    # the same start given as a local state or as a chained state gives the same plan
    q0_local = plan.frame.states_to_local([a.x, a.y, a.theta, 0.15])
    for start, coords in (
        (q0_local, "local"),
        (state_to_chained(q0_local, VEH.wheelbase), "chained"),
    ):
        other = plan_leg(
            start, b, VEH, frame=plan.frame, coords=coords, goal_steer=-0.2, t_arrival=11.0
        )
        np.testing.assert_allclose(other.z_start, plan.z_start, atol=1e-12)
        np.testing.assert_allclose(other.family.base, plan.family.base, atol=1e-12)


def test_plan_rejects_bad_input() -> None:
    a, b = Pose(0.0, 0.0, 0.0), Pose(10.0, 0.0, 0.0)
    with pytest.raises(InvalidParameterError, match="t_arrival must be later"):
        plan_leg(a, b, VEH, t_start=5.0, t_arrival=5.0)
    with pytest.raises(InvalidParameterError, match="needs the leg frame"):
        plan_leg([0.0, 0.0, 0.0, 0.0], b, VEH, coords="chained")
    with pytest.raises(SingularityError, match="steering"):
        plan_leg(a, b, VEH, goal_steer=2.0)
    with pytest.raises(InvalidParameterError, match="goal must be a Pose"):
        plan_leg(a, (10.0, 0.0, 0.0), VEH)  # type: ignore[arg-type]
    plan = plan_leg(a, b, VEH)
    with pytest.raises(InvalidParameterError, match="driven forwards"):
        replan(plan, 3.0, z=[10.0, 0.0, 0.0, 0.0])  # goal z1 = D = 10: nothing left to drive
    with pytest.raises(InvalidParameterError, match="exactly one"):
        replan(plan, 3.0)
    with pytest.raises(InvalidParameterError, match="interval"):
        plan.states(10.5, 0.0)
    with pytest.raises(SingularityError, match="^current pose heading"):
        replan(plan, 3.0, state=[3.0, 0.0, 2.0, 0.0])
    with pytest.raises(SingularityError, match="^current steering"):
        replan(plan, 3.0, state=[3.0, 0.0, 0.0, 1.6])


# ====================================================================== verification
@pytest.mark.parametrize("name", sorted(LEGS))
@pytest.mark.parametrize("index", ["length", "curvature"])
def test_verification_integrates_to_the_plan(name: str, index: str) -> None:
    a, b, duration = LEGS[name]
    plan = plan_leg(a, b, VEH, t_arrival=duration)
    alpha = plan.optimal_alpha(index)  # type: ignore[arg-type]
    report = verify_leg(plan, alpha)
    assert report.max_deviation <= 1e-6
    assert report.end_error <= 1e-6
    assert report.end_heading_error <= 1e-6
    assert report.end_steer_error <= 1e-6
    assert report.max_heading_deviation <= 1e-6
    planned_phi = np.abs(plan.states(plan.time_grid(2001), alpha)[:, 3]).max()
    assert report.max_abs_phi == pytest.approx(planned_phi, abs=1e-6)
    assert report.max_steer == VEH.max_steer
    assert report.steer_ok == (report.max_abs_phi <= VEH.max_steer)


def test_verification_detects_wrong_model_and_wrong_input_map() -> None:
    """The check is not vacuous: a different wheelbase or the printed (wrong) u2 drifts."""
    a, b, duration = LEGS["heading-80deg"]
    plan = plan_leg(a, b, VEH, t_arrival=duration)
    alpha = plan.optimal_alpha()
    assert verify_leg(plan, alpha).max_deviation < 1e-6
    other = Vehicle(wheelbase=1.05, wheel_radius=0.15, max_steer=0.7)
    assert verify_leg(plan, alpha, other).max_deviation > 1e-2

    u = plan.input_function(alpha)

    def printed_u(t: float) -> tuple[float, float]:
        """u2 as printed in the seed: sin^2(phi) on the v2 term (ERRATA eq. 15)."""
        q = plan.states(t, alpha, world=False)
        th, ph = q[2], q[3]
        v1, v2 = plan.v1, float(plan.v2(t, alpha))
        u2 = (
            -(3 * math.sin(th) * math.sin(ph) ** 2) / (math.cos(th) ** 2) * v1
            + math.cos(th) ** 3 * math.sin(ph) ** 2 * v2
        )
        return u(t)[0], u2

    t = plan.time_grid(201)
    q_bad = integrate_inputs(VEH, plan.start_state, t, printed_u)
    assert np.max(np.hypot(*(q_bad[:, :2] - plan.guide_points(t, alpha)).T)) > 0.1


def test_verification_reports_limits() -> None:
    a, b = Pose(0.0, 0.0, 0.0), Pose(4.0, 2.0, 0.0)
    tight = Vehicle(wheelbase=1.0, max_steer=0.2, max_steer_rate=0.05)
    plan = plan_leg(a, b, tight, t_arrival=4.0)
    report = verify_leg(plan, plan.optimal_alpha())
    assert report.max_abs_phi > 0.2 and not report.steer_ok
    assert report.max_abs_u2 > 0.05 and not report.steer_rate_ok and not report.limits_ok
    d = report.as_dict()
    assert d["limits_ok"] is False and d["max_steer_rate"] == 0.05
    relaxed = verify_leg(plan, plan.optimal_alpha(), Vehicle(wheelbase=1.0, max_steer=1.5))
    assert relaxed.steer_ok and relaxed.steer_rate_ok  # no rate limit: ok
    assert relaxed.max_deviation < 1e-6


@settings(max_examples=15, deadline=None)
@given(legs())
def test_verification_on_random_legs(leg: tuple) -> None:
    a, b = leg
    try:
        plan = plan_leg(a, b, VEH)
    except SingularityError:
        assume(False)
    report = verify_leg(plan, plan.optimal_alpha(), samples=401)
    assert report.max_deviation <= 1e-6 and report.end_error <= 1e-6


# ====================================================================== re-planning
def test_replan_from_planned_state_reproduces_the_trajectory() -> None:
    """Same goal, same T, start = plan state at t^k, same a6: the same sextic (a6 invariant)."""
    a, b, duration = LEGS["issue-example"]
    plan = plan_leg(a, b, VEH, t_arrival=duration)
    alpha = plan.optimal_alpha()
    a6 = plan.a6_from_alpha(alpha)
    t_k = 4.5
    for new in (
        replan(plan, t_k, z=plan.chained(t_k, alpha)),
        replan(plan, t_k, state=plan.states(t_k, alpha)),
    ):
        assert isinstance(new, LegPlan) and new.frame is plan.frame
        assert new.t_arrival == plan.t_arrival and new.v1 == pytest.approx(plan.v1, rel=1e-12)
        alpha_k = new.alpha_from_a6(a6)
        assert alpha_k == pytest.approx(alpha * (new.family.length / plan.family.length) ** 6)
        t = new.time_grid(51)
        np.testing.assert_allclose(new.states(t, alpha_k), plan.states(t, alpha), atol=1e-9)
        np.testing.assert_allclose(new.inputs(t, alpha_k), plan.inputs(t, alpha), atol=1e-8)
    # the optimum of the remaining leg need not be the old a6 (index over a shorter interval)
    assert new.a6_from_alpha(new.optimal_alpha()) != pytest.approx(a6, rel=1e-6)


def test_replan_from_a_perturbed_state_is_continuous_and_verified() -> None:
    a, b, duration = LEGS["s-curve"]
    plan = plan_leg(a, b, VEH)
    alpha = plan.optimal_alpha()
    t_k = 3.0
    measured = plan.states(t_k, alpha) + np.array([0.02, -0.03, 0.01, 0.005])
    new = replan(plan, t_k, state=measured)
    alpha_k = new.optimal_alpha()
    np.testing.assert_allclose(new.states(t_k, alpha_k), measured, atol=1e-9)
    np.testing.assert_allclose(new.start_state, measured, atol=1e-9)
    report = verify_leg(new, alpha_k)
    assert report.max_deviation <= 1e-6 and report.end_error <= 1e-6


def test_chained_start_state_round_trip_through_world() -> None:
    plan = plan_leg(Pose(1.0, 2.0, 0.4), Pose(6.0, 5.0, 0.9), VEH)
    np.testing.assert_allclose(plan.start_state, [1.0, 2.0, 0.4, 0.0], atol=1e-12)
    goal = plan.goal_state
    assert goal[:3] == pytest.approx([6.0, 5.0, 0.9], abs=1e-12)


def test_integrate_inputs_validates_grid() -> None:
    with pytest.raises(InvalidParameterError, match="increasing"):
        integrate_inputs(VEH, [0, 0, 0, 0], [0.0, 0.0], lambda t: (1.0, 0.0))
    out = integrate_inputs(VEH, [0, 0, 0, 0], [0.0, 1.0, 2.0], lambda t: (2.0, 0.0))
    np.testing.assert_allclose(out[:, 0], [0.0, 0.3, 0.6], atol=1e-12)


def test_plans_compare_by_value_and_hash_alike() -> None:
    a, b, dur = LEGS["issue-example"]
    p1 = plan_leg(a, b, VEH, t_start=0.0, t_arrival=dur)
    p2 = plan_leg(a, b, VEH, t_start=0.0, t_arrival=dur)
    assert p1 is not p2 and p1 == p2 and hash(p1) == hash(p2) and len({p1, p2}) == 1
    later = plan_leg(a, b, VEH, t_start=0.0, t_arrival=dur + 1.0)
    assert later != p1  # same family, other time law
    other = plan_leg(a, Pose(b.x, b.y + 0.1, b.theta), VEH, t_start=0.0, t_arrival=dur)
    assert other != p1 and other.family != p1.family
