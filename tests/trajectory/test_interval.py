"""Tests of the interval solver against independent oracles (dense search, brentq, closed forms)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq, minimize_scalar

from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.trajectory.problem import MeasuredObstacle, build_problem
from coverage_opt.trajectory.result import SolverStatus
from coverage_opt.trajectory.solvers.interval import (
    IntervalSolver,
    heading_range,
    merge_intervals,
    nearest_feasible,
    obstacle_intervals,
    steering_intervals,
)
from coverage_opt.trajectory.verify import verify

UNIT = Vehicle(wheelbase=1.0, radius=0.5, max_steer=1.5)
STRAIGHT = ([0.0, 0.0, 0.0, 0.0], [10.0, 0.0, 0.0, 0.0])
SOLVER = IntervalSolver()


def _reference_interval(prob, i):
    """Dense chord-angle search + bounded Brent on the exact root functions (oracle)."""
    rho = prob.margin[i]
    cx, cy = prob.obstacle_center[i]
    vx, vy = prob.obstacle_velocity[i]
    off, rel = prob.z_now[0] - cx, prob.v1 - vx

    def roots(psi):
        tau = (rho * np.cos(psi) - off) / rel
        z1 = prob.z_now[0] + prob.v1 * tau
        dy0 = prob.family.evaluate(z1, 0.0) - (cy + vy * tau)
        sv = prob.family.s_of(z1)
        d = (sv * (sv - 1.0)) ** 3  # factored: the expanded form cancels near s = 1
        w = rho * np.abs(np.sin(psi))
        return (dy0 - w) / -d, (dy0 + w) / -d, tau

    a, b = prob.angle_window[i]
    psi = np.linspace(min(a, b), max(a, b), 40001)[1:-1]
    am, ap, tau = roots(psi)
    ok = (tau >= 0) & (tau <= prob.horizon)
    am, ap = np.where(ok, am, np.inf), np.where(ok, ap, -np.inf)
    out = []
    for vals, sign in ((am, 1.0), (ap, -1.0)):
        j = int(np.argmin(sign * vals))
        lo, hi = psi[max(j - 1, 0)], psi[min(j + 1, psi.size - 1)]
        res = minimize_scalar(
            lambda x, s=sign: s * float(roots(np.array([x]))[0 if s > 0 else 1][0]),
            bounds=(lo, hi),
            method="bounded",
            options={"xatol": 1e-14},
        )
        out.append(sign * min(res.fun, sign * vals[j]))
    return out


def test_s0_free_space_is_alpha_star() -> None:
    prob = build_problem(*STRAIGHT, 0.0, 10.0, UNIT)
    res = SOLVER.solve(prob)
    assert res.status is SolverStatus.OPTIMAL and res.alpha == 0.0 and res.objective == 0.0
    assert res.details["side"] == "free"


@pytest.mark.parametrize(
    "obstacle",
    [MeasuredObstacle((5, 0), (0, 0), 0.0), MeasuredObstacle((10, 0), (-1, 0), 0.0)],
    ids=["S1-static", "S2-head-on"],
)
def test_s1_s2_exact_forbidden_interval(obstacle) -> None:
    prob = build_problem(*STRAIGHT, 0.0, 10.0, UNIT, [obstacle])
    lo, hi = obstacle_intervals(prob)
    # method notes §6: (-6.4e-5, 6.4e-5) in a6, i.e. +-64 in alpha = a6 D^6
    np.testing.assert_allclose([lo[0], hi[0]], [-64.0, 64.0], rtol=1e-12)
    res = SOLVER.solve(prob)
    assert res.status is SolverStatus.OPTIMAL
    assert res.a6 == pytest.approx(-6.4e-5, rel=1e-12)  # tie -> "low" (+y side)
    assert res.details["side"] == "low"
    high = SOLVER.solve(prob, options={"prefer": "high"})
    assert high.a6 == pytest.approx(6.4e-5, rel=1e-12) and high.details["side"] == "high"
    assert high.objective == pytest.approx(res.objective, rel=1e-12)
    # F(5) = -+1: grazes the inflated disc; the verifier's exact rear-axle closest approach is 0
    ver = verify(prob, res.alpha)
    assert ver.ok and abs(ver.min_margin) < 1e-9


def test_s3_curved_ends() -> None:
    for index, a6 in (("length", 7.3333333333e-5), ("curvature", 1.5e-5)):
        prob = build_problem(
            [0.0, 0.0, 1.0, 0.0], [10.0, 0.0, 0.0, 0.0], 0.0, 10.0, UNIT, index=index
        )
        res = SOLVER.solve(prob)
        assert res.a6 == pytest.approx(a6, rel=1e-9)


@settings(max_examples=40, deadline=None)
@given(
    cx=st.floats(1.0, 14.0),
    cy=st.floats(-1.5, 1.5),
    vx=st.floats(-1.5, 0.8),
    vy=st.floats(-0.4, 0.4),
    r=st.floats(0.05, 0.8),
    theta0=st.floats(-0.4, 0.4),
    yf=st.floats(-1.5, 1.5),
)
def test_obstacle_interval_matches_dense_oracle(cx, cy, vx, vy, r, theta0, yf) -> None:
    ob = MeasuredObstacle((cx, cy), (vx, vy), r)
    za, zb = [0.0, 0.0, np.tan(theta0), 0.0], [10.0, 0.0, 0.0, yf]
    prob = build_problem(za, zb, 0.0, 10.0, Vehicle(), [ob])
    lo, hi = obstacle_intervals(prob)
    if not prob.window_active[0]:
        assert lo[0] == np.inf and hi[0] == -np.inf
        return
    ref_lo, ref_hi = _reference_interval(prob, 0)
    # at the leg ends (d = 0) the condition does not depend on alpha: inside the inflated
    # disc -> no alpha; clear -> the roots tend to +-inf (sign of the lateral offset)
    lo_t, hi_t = prob.window[0]
    for t_end in (0.0, prob.horizon):
        if not lo_t <= t_end <= hi_t:
            continue
        z1 = prob.v1 * t_end
        rel_pos = np.array([z1, prob.family.evaluate(z1, 0.0)]) - ob.predict(t_end)
        w_end = np.sqrt(max(prob.margin[0] ** 2 - rel_pos[0] ** 2, 0.0))
        if abs(rel_pos[1]) < w_end - 1e-9:
            ref_lo, ref_hi = -np.inf, np.inf
        elif rel_pos[1] > w_end + 1e-9:
            ref_hi = np.inf
        elif rel_pos[1] < -w_end - 1e-9:
            ref_lo = -np.inf
    h_lo, h_hi = heading_range(prob)
    for got, ref in ((lo[0], ref_lo), (hi[0], ref_hi)):
        if np.isfinite(ref) and not h_lo <= ref <= h_hi:
            # far outside the heading guard (near-tangent window starts give |alpha| ~ 1e10):
            # irrelevant for the answer; it only has to stay outside the allowed range too
            assert not h_lo <= got <= h_hi and np.sign(got) == np.sign(ref)
        elif np.isfinite(ref):
            assert got == pytest.approx(ref, rel=1e-9, abs=1e-9)
        else:
            assert got == ref


def test_obstacle_over_the_goal_or_start_is_infeasible() -> None:
    goal = MeasuredObstacle((10.0, 0.0), (0.0, 0.0), 0.2)  # covers the goal at arrival
    prob = build_problem(*STRAIGHT, 0.0, 10.0, UNIT, [goal])
    lo, hi = obstacle_intervals(prob)
    assert lo[0] == -np.inf and hi[0] == np.inf
    res = SOLVER.solve(prob)
    assert res.status is SolverStatus.INFEASIBLE and res.alpha is None and not res.ok


def test_obstacle_below_the_start_forbids_a_ray() -> None:
    # obstacle 1.2 m below the start, robot clear of it now: passing below is impossible
    ob = MeasuredObstacle((0.5, -1.2), (0.0, 0.0), 0.0)
    prob = build_problem(*STRAIGHT, 0.0, 10.0, UNIT, [ob])
    lo, hi = obstacle_intervals(prob)
    assert np.isfinite(lo[0]) and hi[0] == np.inf
    res = SOLVER.solve(prob)
    assert res.ok and verify(prob, res.alpha).ok


def test_steering_intervals_match_brentq() -> None:
    obs = [MeasuredObstacle((3 + i, 0.3 * i), (-0.2, 0.1), 0.3) for i in range(5)]
    prob = build_problem([0, 0, 0.2, 0], [10, 1, 0, 0], 0, 10, Vehicle(max_steer=1.0), obs)
    left, right = steering_intervals(prob)
    k = prob.n_steer
    found = np.flatnonzero(left < right)
    assert found.size > 20
    for j in found:
        jj, sg = j % k, (1.0 if j < k else -1.0)

        def phi(a, jj=jj, sg=sg):
            u = prob.slope_base[jj] + a * prob.slope_dir[jj]
            return prob.steer_bound[jj] * (1 + u * u) ** 1.5 - sg * (
                prob.curv_base[jj] + a * prob.curv_dir[jj]
            )

        mid = 0.5 * (left[j] + right[j])
        assert phi(mid) < 0.0
        for end, other in ((left[j], mid), (right[j], mid)):
            if np.isfinite(end):
                width = abs(end - other)
                root = brentq(phi, end - 0.01 * width, end + 0.01 * width, xtol=1e-15)
                assert end == pytest.approx(root, rel=1e-12)
    # with the heading-range filter only intervals meeting the range remain, unchanged
    h_lo, h_hi = heading_range(prob)
    fl, fr = steering_intervals(prob, within=(h_lo, h_hi))
    kept = fl < fr
    np.testing.assert_array_equal(fl[kept], left[kept])
    assert np.all((fr[kept] >= h_lo) & (fl[kept] <= h_hi))


def test_tight_steering_makes_a_blocked_leg_infeasible() -> None:
    ob = MeasuredObstacle((5.0, 0.0), (0.0, 0.0), 0.5)
    prob = build_problem(*STRAIGHT, 0.0, 10.0, Vehicle(max_steer=0.05), [ob])
    assert SOLVER.solve(prob).status is SolverStatus.INFEASIBLE
    loose = build_problem(*STRAIGHT, 0.0, 10.0, Vehicle(max_steer=0.7), [ob])
    res = SOLVER.solve(loose)
    assert res.ok and verify(loose, res.alpha).ok


def test_answer_is_the_nearest_feasible_point_on_a_grid() -> None:
    obs = [
        MeasuredObstacle((4.0, 0.4), (0.2, 0.0), 0.4),
        MeasuredObstacle((8, -0.5), (-0.5, 0), 0.3),
    ]
    prob = build_problem([0, 0, 0.1, 0], [10, 0, 0, 0.5], 0, 12, Vehicle(max_steer=0.6), obs)
    res = SOLVER.solve(prob)
    assert res.ok
    grid = np.linspace(-2000.0, 2000.0, 40001)
    feas = np.array([prob.is_sample_feasible(a) for a in grid])
    best = grid[feas][np.argmin(np.abs(grid[feas] - prob.alpha_star))]
    assert abs(res.alpha - prob.alpha_star) <= abs(best - prob.alpha_star) + 1e-9
    assert abs(res.alpha - best) <= 0.1 + 1e-9  # grid spacing
    assert prob.is_sample_feasible(res.alpha, rtol=1e-9)
    assert verify(prob, res.alpha).ok


def test_merge_and_nearest_helpers() -> None:
    lo, hi = merge_intervals(np.array([3.0, 1.0, 2.0, 7.0]), np.array([4.0, 2.0, 3.5, 6.0]))
    assert lo.tolist() == [1.0, 2.0] and hi.tolist() == [2.0, 4.0]  # touching at 2 stays apart
    assert nearest_feasible(lo, hi, 3.2) == (4.0, "high")
    assert nearest_feasible(lo, hi, 3.0) == (2.0, "low")  # exact tie -> default side
    assert nearest_feasible(lo, hi, 1.5, prefer="high") == (2.0, "high")
    assert nearest_feasible(lo, hi, 1.2, prefer="high") == (1.0, "low")  # 1.0 is nearer
    assert nearest_feasible(lo, hi, 5.0) == (5.0, "free")
    assert nearest_feasible(np.array([-np.inf]), np.array([np.inf]), 0.0) == (None, "none")
    assert nearest_feasible(np.array([-np.inf]), np.array([5.0]), 0.0) == (5.0, "high")


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), steer=st.floats(0.1, 0.8))
def test_lazy_steering_refinement_equals_full_computation(seed, steer) -> None:
    rng = np.random.default_rng(seed)
    obs = [
        MeasuredObstacle(
            (rng.uniform(2, 9), rng.uniform(-1.5, 1.5)),
            rng.normal(0, 0.4, 2),
            rng.uniform(0.1, 0.5),
        )
        for _ in range(3)
    ]
    za, zb = [0, 0, rng.uniform(-0.3, 0.3), 0], [10, 0, rng.uniform(-0.3, 0.3), rng.uniform(-1, 1)]
    prob = build_problem(za, zb, 0.0, 11.0, Vehicle(max_steer=steer), obs, n_samples=60)
    res = SOLVER.solve(prob)
    ob_lo, ob_hi = obstacle_intervals(prob)
    h_lo, h_hi = heading_range(prob)
    st_lo, st_hi = steering_intervals(prob)  # every steering interval exact
    lo, hi = merge_intervals(
        np.concatenate([ob_lo, st_lo, [-np.inf, h_hi]]),
        np.concatenate([ob_hi, st_hi, [h_lo, np.inf]]),
    )
    alpha, _ = nearest_feasible(lo, hi, prob.alpha_star)
    if alpha is None:
        assert res.status is SolverStatus.INFEASIBLE
    else:
        assert res.ok and res.alpha == pytest.approx(alpha, rel=1e-12, abs=1e-12)
        assert prob.is_sample_feasible(res.alpha)
