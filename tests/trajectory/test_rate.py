"""The steering-rate limit (issue 13): the closed form, the problem's rows, the verifier, every
solver, p > 1, and re-planning without deferral (the tracking objective)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.integrate import verify_leg
from coverage_opt.motion.leg import plan_leg
from coverage_opt.motion.vehicle import (
    Vehicle,
    chained_to_inputs,
    chained_to_state,
    steer_rate,
)
from coverage_opt.trajectory.obstacles import Obstacle
from coverage_opt.trajectory.problem import MeasuredObstacle, build_problem
from coverage_opt.trajectory.replan import execute_leg, run_replanning
from coverage_opt.trajectory.solvers import REGISTRY
from coverage_opt.trajectory.verify import verify
from coverage_opt.types import Pose

CURVED = ([0.0, 0.05, math.tan(0.5), 0.0], [6.0, 0.0, 0.0, 1.0])
SLOW = Vehicle(wheelbase=1.0, max_steer=0.7, max_steer_rate=0.3)


@settings(max_examples=200, deadline=None)
@given(
    st.floats(-4.0, 4.0),
    st.floats(-3.0, 3.0),
    st.floats(-20.0, 20.0),
    st.floats(0.01, 5.0),
    st.floats(0.1, 3.0),
)
def test_closed_form_u2_equals_the_input_map(f1, f2, f3, v1, wheelbase) -> None:
    """u2 = l v1 [F3 S - 3 F1 F2^2] sqrt(S) / (S^3 + l^2 F2^2) is map (15) with v2 = F3 v1."""
    veh = Vehicle(wheelbase=wheelbase)
    q = chained_to_state([0.0, f2, f1, 0.0], wheelbase)
    u = chained_to_inputs(q, [v1, f3 * v1], veh)
    assert steer_rate(f1, f2, f3, v1, wheelbase) == pytest.approx(u[1], rel=1e-11, abs=1e-12)


@pytest.mark.parametrize("p", [1, 3])
def test_rate_rows_are_the_plans_u2_at_their_abscissae(p: int) -> None:
    plan = plan_leg(Pose(0, 0, 0.4), Pose(6, 1, -0.2), SLOW, free_coefficients=p)
    prob = build_problem(plan.z_start, plan.z_goal, 0.0, plan.t_arrival, SLOW, free_coefficients=p)
    assert prob.n_rate == prob.n_steer + 2 and prob.rate_s[0] == 0.0 and prob.rate_s[-1] == 1.0
    alpha = np.array([3.0, -8.0, 5.0][:p]) if p > 1 else 3.0
    t = plan.t_start + prob.rate_s * plan.duration
    u2 = plan.inputs(t, alpha)[:, 1]
    np.testing.assert_allclose(prob.steer_rates(alpha), u2, rtol=1e-9, atol=1e-10)
    # F''' at both leg ends depends on alpha (the ends are constrained, not only fixed data)
    assert np.all(np.abs(prob.rate_jerk_dir if p == 1 else prob.rate_jerk_dir[:, 0])[[0, -1]] > 0)
    assert np.allclose(prob.rate_limit, 0.3 * (1.0 - prob.rate_margin))
    unlimited = build_problem(plan.z_start, plan.z_goal, 0.0, plan.t_arrival, Vehicle(
        max_steer_rate=None), free_coefficients=p)
    assert unlimited.n_rate == 0 and unlimited.max_steer_rate is None


def test_verifier_catches_a_hand_made_coefficient_that_breaks_the_rate() -> None:
    prob = build_problem(*CURVED, 0.0, 6.0, SLOW, n_samples=50)
    # the unconstrained minimiser needs |u2| = 0.72 rad/s
    bad = verify(prob, prob.alpha_star)
    assert not bad.ok and not bad.rate_ok and bad.clearance_ok and bad.steering_ok
    assert bad.max_abs_u2 == pytest.approx(0.7158, abs=1e-3) and "u2" in bad.message
    # the leg check (model (12) integrated) reports a violation against the same limit
    plan = plan_leg(Pose(0, 0, 0.5), Pose(6.0, 1.0, 0.0), SLOW, t_arrival=6.0)
    leg = verify_leg(plan, plan.optimal_alpha())
    assert not leg.steer_rate_ok and leg.max_abs_u2 > 0.3 and leg.max_steer_rate == 0.3
    # dense: a peak between the rate samples is found (refined), the samples alone miss it
    good = REGISTRY["interval"].solve(prob)
    check = verify(prob, good.alpha)
    assert check.ok and check.max_abs_u2 <= 0.3
    assert check.max_abs_u2 >= float(np.max(np.abs(prob.steer_rates(good.alpha)))) - 1e-12


@pytest.mark.parametrize("solver", list(REGISTRY))
def test_every_solver_moves_alpha_star_into_the_rate_limit(solver: str) -> None:
    prob = build_problem(*CURVED, 0.0, 6.0, SLOW, n_samples=50)
    assert np.max(np.abs(prob.steer_rates(prob.alpha_star))) > 0.7
    res = type(REGISTRY[solver])().solve(prob)
    assert res.ok, res.message
    assert np.all(np.abs(prob.steer_rates(res.alpha)) <= prob.rate_limit * (1 + 1e-7))
    assert verify(prob, res.alpha).ok
    oracle = REGISTRY["interval"].solve(prob)  # exact: the nearest rate-feasible alpha
    assert res.objective == pytest.approx(oracle.objective, rel=1e-6)


@pytest.mark.parametrize("solver", ["ipopt", "socp"])
def test_p3_answers_are_verified_and_no_worse_than_p1(solver: str) -> None:
    veh = Vehicle(wheelbase=1.0, max_steer=0.7)
    za, zb = [0.0, 0.0, math.tan(0.2), 0.0], [10.0, 0.0, 0.0, 0.5]
    obs = [MeasuredObstacle((5.0, 0.3), (0.0, 0.0), 0.4), MeasuredObstacle((8, 3), (0, -0.5), 0.3)]
    p1 = build_problem(za, zb, 0.0, 10.0, veh, obs, n_samples=100)
    p3 = build_problem(za, zb, 0.0, 10.0, veh, obs, n_samples=100, free_coefficients=3)
    one = REGISTRY["interval"].solve(p1)
    res = type(REGISTRY[solver])().solve(p3)
    assert res.ok and len(res.coefficients) == 3, res.message
    check = verify(p3, res.member)
    assert check.ok and check.coefficients == pytest.approx(res.coefficients)
    assert p3.is_sample_feasible(res.member, rtol=1e-7)
    # the p = 1 optimum is a member with alpha_1 = alpha_2 = 0: more freedom, no worse
    assert res.objective <= one.objective * (1 + 1e-9)
    assert res.a6 == pytest.approx(p3.a6_from_alpha(res.member))
    if solver == "socp":
        assert res.lower_bound is not None and res.lower_bound <= res.objective + 1e-12


def test_interval_is_one_dimensional() -> None:
    prob = build_problem(*CURVED, 0.0, 6.0, SLOW, n_samples=20, free_coefficients=2)
    with pytest.raises(InvalidParameterError, match="free_coefficients = 1, got .* = 2"):
        REGISTRY["interval"].solve(prob)
    with pytest.raises(InvalidParameterError, match="free_coefficients"):
        run_replanning(Pose(0, 0, 0), Pose(5, 0, 0), SLOW, free_coefficients=2)


def _first_plan_peaks(run, veh: Vehicle) -> tuple[float, float]:
    """Dense max |u2| and |phi| of the first plan of a run (rebuilt, verified)."""
    first = run.replans[0]
    p = 1 if first.coefficients is None else len(first.coefficients)
    plan = plan_leg(START, GOAL, veh, t_arrival=first.t_arrival, free_coefficients=p)
    prob = build_problem(
        plan.z_start, plan.z_goal, 0.0, first.t_arrival, veh, free_coefficients=p
    )
    member = first.alpha if first.coefficients is None else np.array(first.coefficients)
    check = verify(prob, member)
    return check.max_abs_u2, check.max_abs_phi


START, GOAL = Pose(0, 0, 0.5), Pose(6.0, 1.0, -0.3)
UNLIMITED = Vehicle(wheelbase=1.0, max_steer=0.7, max_steer_rate=None)
LIMITED = Vehicle(wheelbase=1.0, max_steer=0.7)


@pytest.mark.parametrize(
    ("solver", "p"), [("interval", 1), ("ipopt", 1), ("socp", 1), ("ipopt", 3), ("socp", 3)]
)
def test_free_space_replanning_drives_the_first_plan(solver: str, p: int) -> None:
    """Tracking: re-planning every Ts in free space executes the first plan, with its peak
    |u2| and |phi| (the paper's re-optimisation of the remaining index defers curvature to
    the leg's end: without a rate limit its executed |u2| is 28x the first plan's)."""
    for veh in (UNLIMITED, LIMITED):
        run = run_replanning(START, GOAL, veh, solver=solver, free_coefficients=p, dt=0.005)
        assert run.arrived and not run.fallbacks and run.n_replans > 10
        u2_first, phi_first = _first_plan_peaks(run, veh)
        tol = 1e-6 if solver == "interval" else 2e-3
        # never more than the first plan (no deferral), never beyond the limit
        assert run.max_abs_u2 <= u2_first * (1 + tol)
        assert run.max_abs_phi <= phi_first * (1 + tol)
        if veh.max_steer_rate is not None:
            assert run.max_abs_u2 <= veh.max_steer_rate
        if u2_first < 0.98 * (veh.max_steer_rate or math.inf):
            # no constraint active: every re-plan returns the plan being driven
            assert run.max_abs_u2 == pytest.approx(u2_first, rel=tol + 2e-3)  # dt sampling
            assert run.max_abs_phi == pytest.approx(phi_first, rel=tol + 1e-4)
        # (with the rate active, p = 3 here, each re-plan's new samples see the plan up to
        # the sampling excess above the tightened limit and move it back: the executed peak
        # is then lower than the first plan's, 1.41-1.48 against 1.485 rad/s)
    if p == 1:
        paper = run_replanning(START, GOAL, UNLIMITED, solver=solver, replan_objective="index")
        u2_first, _ = _first_plan_peaks(paper, UNLIMITED)
        assert paper.max_abs_u2 > 10.0 * u2_first  # deferral, for comparison
        assert paper.max_abs_phi > 0.69


def test_execute_leg_passes_free_coefficients_and_goal_steer() -> None:
    out = execute_leg(
        np.array([0.0, 0.0, 0.2, 0.0]), 0.0, Pose(6.0, 0.5, 0.0), LIMITED,
        solver="socp", free_coefficients=2, goal_steer=0.1,
        obstacles=[Obstacle((3.0, 2.0), 0.3)],
    )
    assert out["reached"] and all(len(r["coefficients"]) == 2 for r in out["replans"])
    assert out["states"][-1, 3] == pytest.approx(0.1, abs=1e-9)
    assert np.max(np.abs(out["inputs"][:, 1])) <= LIMITED.max_steer_rate


def test_replan_objective_is_checked() -> None:
    with pytest.raises(InvalidParameterError, match="replan_objective must be one of"):
        run_replanning(START, GOAL, LIMITED, replan_objective="greedy")
    with pytest.raises(InvalidParameterError, match="warm_alpha"):
        run_replanning(START, GOAL, LIMITED, options={"warm_alpha": [1.0]})
