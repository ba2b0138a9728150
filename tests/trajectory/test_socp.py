"""Regression tests of the ``socp`` adapter (cvxpy + Clarabel) against ``interval``.

The closed-loop ``patrol-small`` run once gave socp 207 fallbacks and a collision where interval
had 77 and none: cvxpy's default ``warm_start=True`` re-used the cached Clarabel solver of a
problem shape through ``DefaultSolver.update``, which keeps the equilibration of the first
problem of that shape, and later re-plans (other magnitudes) ended "AlmostSolved",
"InsufficientProgress" or "MaxIterations". ``tests/data/socp_replan_pairs.json`` holds two
pairs of re-plan problems from that run: solving the first and then the second of a pair on one
solver instance reproduced the failure on the second.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.trajectory.problem import MeasuredObstacle, build_problem
from coverage_opt.trajectory.result import SolverStatus
from coverage_opt.trajectory.solvers.interval import IntervalSolver
from coverage_opt.trajectory.solvers.socp_cvxpy import SocpSolver
from coverage_opt.trajectory.verify import verify

pytest.importorskip("cvxpy")

DATA = Path(__file__).resolve().parents[1] / "data" / "socp_replan_pairs.json"
INTERVAL = IntervalSolver()


def _build(raw: dict):
    obstacles = [MeasuredObstacle(tuple(c), tuple(v), r) for c, v, r in raw["obstacles"]]
    return build_problem(
        raw["z_now"],
        raw["z_goal"],
        raw["t_now"],
        raw["t_arrival"],
        Vehicle(**raw["vehicle"]),
        obstacles,
        index=raw["index"],
        n_samples=raw["n_samples"],
        n_steer=raw["n_steer"],
    )


PAIRS = json.loads(DATA.read_text())["pairs"]


def _agrees_with_interval(prob, res, oracle) -> None:
    """``res`` is a verified answer on the oracle's side with the oracle's cost (sampling)."""
    assert res.ok, (res.status, res.message)
    assert prob.is_sample_feasible(res.alpha, rtol=1e-7)
    assert verify(prob, res.alpha).ok
    assert res.objective >= res.lower_bound - 1e-12 * max(1.0, abs(res.objective))
    assert res.lower_bound <= oracle.objective + 1e-9 * max(1.0, abs(oracle.objective))
    _within_documented_gap(prob, res, oracle)


def _within_documented_gap(prob, res, oracle) -> None:
    """socp's cost exceeds interval's by at most its own gap; OPTIMAL: gap <= 1e-7 max(1, J)."""
    tiny = 1e-12 * max(1.0, abs(oracle.objective))
    if res.status is SolverStatus.OPTIMAL:
        assert res.gap <= 1e-7 * max(1.0, abs(res.objective))
    assert res.objective <= oracle.objective + res.gap + tiny
    if res.objective < oracle.objective - 1e-9 * max(1.0, abs(oracle.objective)):
        # only by undercutting the rear-axle margin between samples (interval is exact there)
        assert not verify(prob, res.alpha).margin_ok


@pytest.mark.parametrize("k", range(len(PAIRS)))
def test_stored_replan_pair_solves_after_its_predecessor(k) -> None:
    pair = PAIRS[k]
    first, second = _build(pair["first"]), _build(pair["second"])
    assert first.shape == second.shape  # same compiled instance, as in the loop
    solver = SocpSolver()
    r1 = solver.solve(first, options=pair["first_options"])
    assert r1.ok
    r2 = solver.solve(second, options=pair["second_options"])
    oracle = INTERVAL.solve(second, options=pair["second_options"])
    assert oracle.status is SolverStatus.OPTIMAL
    assert oracle.alpha == pytest.approx(pair["interval_alpha_second"], rel=1e-9, abs=1e-15)
    _agrees_with_interval(second, r2, oracle)
    assert r2.details["backend_inaccurate"] == 0
    assert r2.status is SolverStatus.OPTIMAL  # the gap closes: no obstacle side to choose
    # the answer does not depend on what the instance solved before
    fresh = SocpSolver().solve(second, options=pair["second_options"])
    assert r2.alpha == pytest.approx(fresh.alpha, rel=1e-9, abs=1e-12)


VEH = Vehicle(wheelbase=0.6, radius=0.4, max_steer=0.7)
GOAL = [10.0, 0.0, 0.1, 0.5]


def _leg_tail(rng: np.random.Generator, remaining: float, n_obs: int):
    """A re-plan ``remaining`` [m] before the goal of a 10 m leg, on its first plan's path.

    As in the loop: the state is taken on the previous plan, the goal is fixed, the obstacles
    are predicted to the re-plan instant; the problem shape stays ``(n_obs, 40, 40)``.
    """
    obs = [
        MeasuredObstacle(
            (rng.uniform(2.0, 9.0), rng.choice([-1.0, 1.0]) * rng.uniform(1.2, 2.5)),
            tuple(rng.normal(0.0, 0.05, 2)),
            rng.uniform(0.1, 0.4),
        )
        for _ in range(n_obs)
    ]
    first = build_problem([0, 0, 0, 0], GOAL, 0.0, 12.0, VEH, obs, index="curvature", n_samples=40)
    alpha = INTERVAL.solve(first).alpha
    z1 = GOAL[0] - remaining
    t_now = 12.0 * z1 / GOAL[0]
    z_now = first.family.chained_state(z1, alpha)
    moved = [
        MeasuredObstacle(tuple(o.predict(t_now)), o.velocity, o.radius) for o in first.obstacles
    ]
    return build_problem(z_now, GOAL, t_now, 12.0, VEH, moved, index="curvature", n_samples=40)


def test_one_instance_matches_interval_across_scales() -> None:
    """Re-plans 5 mm to 10 m before the goal (q2 over ~20 decades) on one instance."""
    rng = np.random.default_rng(7)
    solver = SocpSolver()
    remaining = np.geomspace(5e-3, 9.99, 14)
    rng.shuffle(remaining)
    both_ok = 0
    for n_obs in (0, 1, 2):
        for rem in remaining:
            prob = _leg_tail(rng, float(rem), n_obs)
            res = solver.solve(prob)
            oracle = INTERVAL.solve(prob)
            assert res.details["backend_inaccurate"] == 0, (rem, res.details["attempts"])
            if not oracle.ok:
                # interval is exact for the sampled margin: socp can only beat it by a sliver
                assert not res.ok or not verify(prob, res.alpha).margin_ok
                continue
            assert res.ok, (rem, n_obs, res.status, res.message)
            assert verify(prob, res.alpha).ok
            _within_documented_gap(prob, res, oracle)
            both_ok += 1
    assert both_ok >= 36


def test_result_does_not_depend_on_solve_history() -> None:
    """A shared instance gives bit-for-bit what a fresh instance gives (no stale state)."""
    rng = np.random.default_rng(11)
    probs = [_leg_tail(rng, rem, 2) for rem in (0.02, 9.5, 0.3, 4.0, 0.01, 7.0)]
    shared = SocpSolver()
    for prob in probs:
        a = shared.solve(prob)
        b = SocpSolver().solve(prob)
        assert a.status is b.status
        if a.alpha is not None:
            assert a.alpha == pytest.approx(b.alpha, rel=1e-9, abs=1e-12)


def test_short_leg_without_obstacles_is_optimal() -> None:
    """A last re-plan over 0.5 mm (q2 ~ 1e9): the old scaling ended in SolverError."""
    # no rate limit: turning the wheels by 0.06 rad within 0.5 ms is beyond any servo (the
    # test is about the scaling of the relaxation and the restriction)
    veh = Vehicle(wheelbase=0.6, radius=0.4, max_steer=0.7, max_steer_rate=None)
    prob = build_problem(
        [0.0, 0.1, 0.05, 0.0], [5e-4, 0.0, 0.05, 2.5e-5], 0.0, 5e-4, veh, index="curvature"
    )
    assert prob.q2 > 1e6
    res = SocpSolver().solve(prob)
    oracle = INTERVAL.solve(prob)
    _agrees_with_interval(prob, res, oracle)
    assert res.status is SolverStatus.OPTIMAL


def test_inaccurate_restriction_is_sample_checked(monkeypatch) -> None:
    """An "AlmostSolved" restriction answer is used only after the exact sample check."""
    prob = build_problem(
        [0, 0, 0, 0], [10, 0, 0, 0], 0, 10, Vehicle(), [MeasuredObstacle((5, 0.2), (0, 0), 0.5)]
    )
    solver = SocpSolver()
    good = solver.solve(prob)
    assert good.ok
    original = SocpSolver._solve

    def almost(prob_, settings, deadline):
        status, native, it = original(prob_, settings, deadline)
        if prob_ is solver._cache[prob.shape].restrict and status is SolverStatus.OPTIMAL:
            return SolverStatus.INACCURATE, "optimal_inaccurate", it
        return status, native, it

    monkeypatch.setattr(SocpSolver, "_solve", staticmethod(almost))
    res = solver.solve(prob)
    assert res.ok and res.alpha == pytest.approx(good.alpha, rel=1e-9)
    assert "sample-checked" in res.details["attempts"][0]["result"]
    assert verify(prob, res.alpha).ok

    def wrong(prob_, settings, deadline):
        status, native, it = original(prob_, settings, deadline)
        comp = solver._cache[prob.shape]
        if prob_ is comp.restrict and status is SolverStatus.OPTIMAL:
            # an inaccurate answer in the obstacle: must never come back as a success
            c, s = res.details["variable"]["center"], res.details["variable"]["scale"]
            comp.y.value = np.array((prob.alpha_star - c) / s)
            return SolverStatus.INACCURATE, "optimal_inaccurate", it
        return status, native, it

    monkeypatch.setattr(SocpSolver, "_solve", staticmethod(wrong))
    bad = solver.solve(prob)
    assert not bad.ok and bad.status is SolverStatus.INACCURATE
    assert not prob.is_sample_feasible(bad.alpha)


def test_limits_are_statuses_not_answers() -> None:
    prob = build_problem(
        [0, 0, 0, 0], [10, 0, 0, 0], 0, 10, Vehicle(), [MeasuredObstacle((5, 0.2), (0, 0), 0.5)]
    )
    solver = SocpSolver()
    one = solver.solve(prob, options={"max_iter": 1})
    assert not one.ok and one.status is SolverStatus.LIMIT
    assert one.lower_bound is None and not one.details["lower_bound_proven"]
    none_left = solver.solve(prob, options={"time_limit": 1e-9})
    assert not none_left.ok and none_left.status is SolverStatus.LIMIT
    ample = solver.solve(prob, options={"time_limit": 30.0})
    assert ample.ok and verify(prob, ample.alpha).ok


def test_goal_covered_is_proven_infeasible() -> None:
    prob = build_problem(
        [0, 0, 0, 0], [10, 0, 0, 0], 0, 10, Vehicle(), [MeasuredObstacle((10, 0.1), (0, 0), 0.3)]
    )
    res = SocpSolver().solve(prob)
    assert res.status is SolverStatus.INFEASIBLE and res.details["proven"]
    assert INTERVAL.solve(prob).status is SolverStatus.INFEASIBLE


def test_bad_options_are_errors() -> None:
    prob = build_problem([0, 0, 0, 0], [10, 0, 0, 0], 0, 10, Vehicle())
    solver = SocpSolver()
    for opts, word in (
        ({"max_iter": 0}, "max_iter"),
        ({"max_iter": 2.5}, "max_iter"),
        ({"time_limit": -1.0}, "time_limit"),
        ({"time_limit": math.inf}, "time_limit"),
        ({"feasibility_rtol": 0.5}, "feasibility_rtol"),
    ):
        with pytest.raises(InvalidParameterError, match=word):
            solver.solve(prob, options=opts)


def test_prepare_compiles_the_shape() -> None:
    prob = build_problem(
        [0, 0, 0, 0], [10, 0, 0, 0], 0, 10, Vehicle(), [MeasuredObstacle((5, 0.2), (0, 0), 0.5)]
    )
    solver = SocpSolver()
    assert solver.prepare(prob.shape) > 0.0
    res = solver.solve(prob)
    assert res.ok and res.build_time_s == 0.0
