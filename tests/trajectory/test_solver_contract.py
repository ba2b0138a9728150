"""One contract suite run over every registered a6 solver (design B3/B5.8).

Problems with known answers (method notes §6: margin rho = 1 on a 10 m leg) plus harder ones;
``interval`` is the oracle: the other solvers must agree with it where their local/side choice
matches, the SOCP relaxation bound never exceeds its cost, and every reported success passes the
independent verifier.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from coverage_opt.errors import InvalidParameterError, UnknownSolverError
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.trajectory.problem import MeasuredObstacle, build_problem
from coverage_opt.trajectory.result import SolverResult, SolverStatus
from coverage_opt.trajectory.solvers import REGISTRY, A6Solver, available_solvers, get_solver
from coverage_opt.trajectory.verify import verify

UNIT = Vehicle(wheelbase=1.0, radius=0.5, max_steer=1.5)  # rho = r_i + 1
STRAIGHT = ([0.0, 0.0, 0.0, 0.0], [10.0, 0.0, 0.0, 0.0])
NAMES = list(REGISTRY)


def _problems():
    """name -> (problem, expected interval a6 or None when infeasible)."""
    out = {
        "S0-free": (build_problem(*STRAIGHT, 0.0, 10.0, UNIT), 0.0),
        "S1-static": (
            build_problem(*STRAIGHT, 0.0, 10.0, UNIT, [MeasuredObstacle((5, 0), (0, 0), 0.0)]),
            -6.4e-5,
        ),
        "S2-head-on": (
            build_problem(*STRAIGHT, 0.0, 10.0, UNIT, [MeasuredObstacle((10, 0), (-1, 0), 0.0)]),
            -6.4e-5,
        ),
        "S3-curved-length": (
            build_problem([0.0, 0.0, 1.0, 0.0], STRAIGHT[1], 0.0, 10.0, UNIT),
            11.0 / 12.0 * 8.0 / 1e5,
        ),
        "S3-curved-curvature": (
            build_problem([0.0, 0.0, 1.0, 0.0], STRAIGHT[1], 0.0, 10.0, UNIT, index="curvature"),
            1.5e-5,
        ),
        "goal-occupied": (
            build_problem(*STRAIGHT, 0.0, 10.0, UNIT, [MeasuredObstacle((10, 0), (0, 0), 0.2)]),
            None,
        ),
        "blocked-tight-steering": (
            build_problem(
                *STRAIGHT,
                0.0,
                10.0,
                Vehicle(max_steer=0.05),
                [MeasuredObstacle((5, 0), (0, 0), 0.5)],
            ),
            None,
        ),
    }
    obs = [MeasuredObstacle((3 + i, 0.3 * i), (-0.2, 0.1), 0.3) for i in range(5)]
    # no rate limit: the sides these movers force need |u2| of ~2-3 rad/s (with the default
    # 1.5 rad/s every solver finds the problem infeasible; the rate cases are below)
    free_rate = Vehicle(max_steer=1.0, max_steer_rate=None)
    out["five-movers-steering"] = (
        build_problem([0, 0, 0.2, 0], [10, 1, 0, 0], 0, 10, free_rate, obs),
        "oracle",
    )
    # steering rate: the unconstrained minimiser needs |u2| = 0.72 rad/s > 0.3 rad/s, members
    # within the limit exist (so every solver must find one and move alpha to it); with the
    # obstacle, its nearest end (alpha = 15.3, |u2| = 0.52 rad/s) breaks a 0.5 rad/s limit too
    slow = Vehicle(wheelbase=1.0, max_steer=0.7, max_steer_rate=0.3)
    curved = ([0.0, 0.05, math.tan(0.5), 0.0], [6.0, 0.0, 0.0, 1.0])
    out["rate-limited"] = (build_problem(*curved, 0.0, 6.0, slow, n_samples=50), "oracle")
    out["rate-limited-obstacle"] = (
        build_problem(
            *curved, 0.0, 6.0, Vehicle(wheelbase=1.0, max_steer=0.7, max_steer_rate=0.5),
            [MeasuredObstacle((3.0, -0.8), (0.0, 0.1), 0.2)], n_samples=50,
        ),
        "oracle",
    )
    cross = [
        MeasuredObstacle((6.0, -4.0), (0.0, 0.8), 0.4),
        MeasuredObstacle((3.0, 1.5), (0, 0), 0.3),
    ]
    out["crossing-and-static"] = (
        build_problem([0, 0, 0, 0], [12, 0, 0, 0.5], 0, 12, Vehicle(), cross),
        "oracle",
    )
    return out


PROBLEMS = _problems()
ORACLE = {name: REGISTRY["interval"].solve(p) for name, (p, _) in PROBLEMS.items()}


@pytest.fixture(params=NAMES)
def solver(request) -> A6Solver:
    s = REGISTRY[request.param]
    if not s.is_available():  # pragma: no cover - all backends are core dependencies
        pytest.skip(f"{request.param} backend missing")
    return s


def test_registry_order_and_protocol() -> None:
    assert NAMES == ["interval", "ipopt", "socp"]
    assert available_solvers() == NAMES
    for name, s in REGISTRY.items():
        assert isinstance(s, A6Solver) and s.name == name
        assert isinstance(s.exact, bool) and isinstance(s.required_modules, tuple)
    assert REGISTRY["interval"].exact and not REGISTRY["ipopt"].exact
    with pytest.raises(UnknownSolverError, match="interval, ipopt, socp"):
        get_solver("gurobi")


def test_unknown_option_is_an_error(solver) -> None:
    prob = PROBLEMS["S0-free"][0]
    with pytest.raises(InvalidParameterError, match="no option 'speed'"):
        solver.solve(prob, options={"speed": 3})
    with pytest.raises(InvalidParameterError, match="prefer"):
        solver.solve(prob, options={"prefer": "left"})


@pytest.mark.parametrize("name", list(PROBLEMS))
def test_contract(solver, name) -> None:
    prob, expected = PROBLEMS[name]
    res = solver.solve(prob)
    oracle = ORACLE[name]
    assert isinstance(res, SolverResult) and res.solver == solver.name
    assert res.solve_time_s >= 0.0 and res.build_time_s >= 0.0
    if expected is None:
        # infeasible: the oracle proves it; no solver may claim success
        assert oracle.status is SolverStatus.INFEASIBLE
        assert not res.ok, f"{solver.name} claims {res.status} on an infeasible problem"
        if solver.name == "socp" and name == "goal-occupied":
            assert res.status is SolverStatus.INFEASIBLE and res.details["proven"]
        return
    assert res.ok, f"{solver.name}: {res.status} {res.message}"
    # every success passes the independent verifier (true constraint (2), phi_max, |u2|)
    check = verify(prob, res.alpha)
    assert check.ok, check.message
    if prob.n_rate:
        assert np.all(np.abs(prob.steer_rates(res.alpha)) <= prob.rate_limit * (1 + 1e-7))
        assert check.max_abs_u2 <= prob.vehicle.max_steer_rate
    assert res.a6 == pytest.approx(prob.a6_from_alpha(res.alpha))
    assert res.objective == pytest.approx(prob.objective(res.alpha), rel=1e-12, abs=1e-15)
    if expected != "oracle":
        assert oracle.a6 == pytest.approx(expected, rel=1e-9, abs=1e-15)
    # interval is the exact optimum for the rear-axle margin (its set is the sampled set with
    # the extremes refined): a better index is only possible by undercutting that margin
    # between samples, and only by the sampling error
    if res.objective < oracle.objective - 1e-9 * max(1.0, oracle.objective):
        assert not check.margin_ok
        assert res.objective >= oracle.objective * (1 - 1e-3)
    same_side = (res.alpha - prob.alpha_star) * (oracle.alpha - prob.alpha_star) >= 0
    scale = 64.0 * float(np.max(prob.margin, initial=1.0)) + abs(prob.alpha_star)
    if same_side and solver.name == "socp":
        assert res.alpha == pytest.approx(oracle.alpha, abs=1e-4 * scale)
    if same_side and solver.name == "ipopt":
        # a local optimum on the oracle's side is the oracle's point (sampling error aside)
        assert res.objective <= oracle.objective * (1 + 1e-4) + 1e-12
    if solver.name == "socp":
        assert res.lower_bound <= oracle.objective + 1e-9 * max(1.0, oracle.objective)
        assert res.lower_bound <= res.objective + 1e-9 * max(1.0, res.objective)
        assert "relaxation_alpha" in res.details
    if solver.name == "interval":
        assert res.status is SolverStatus.OPTIMAL and res.lower_bound == res.objective


def test_s1_both_sides_reachable(solver) -> None:
    prob = PROBLEMS["S1-static"][0]
    for prefer, sign in (("low", -1.0), ("high", 1.0)):
        res = solver.solve(prob, options={"prefer": prefer})
        assert res.ok and math.copysign(1.0, res.a6) == sign, res.details
        assert res.a6 == pytest.approx(sign * 6.4e-5, rel=1e-4)  # sampled solvers: 1e-4
        assert verify(prob, res.alpha).ok


def test_warm_start_from_previous_a6(solver) -> None:
    prob = PROBLEMS["five-movers-steering"][0]
    first = solver.solve(prob)
    again = solver.solve(prob, options={"warm_a6": first.a6})
    assert again.ok and again.a6 == pytest.approx(first.a6, rel=1e-5)
    assert again.build_time_s == 0.0  # compiled backend reused for the same shape


def test_ipopt_multistart_finds_the_global_side() -> None:
    prob = PROBLEMS["five-movers-steering"][0]
    ms = REGISTRY["ipopt"].solve(prob, options={"multistart": True})
    assert ms.ok and len(ms.details["runs"]) > 1
    assert ms.objective == pytest.approx(ORACLE["five-movers-steering"].objective, rel=1e-4)
    assert verify(prob, ms.alpha).ok
