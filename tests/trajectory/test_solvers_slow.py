"""Long solver checks (``pytest -m slow``): random problems against the oracle, a suite run."""

from __future__ import annotations

import numpy as np
import pytest

from coverage_opt.experiments.comparison import iter_records, load_suite
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.trajectory.problem import MeasuredObstacle, build_problem
from coverage_opt.trajectory.solvers import REGISTRY
from coverage_opt.trajectory.verify import verify

pytestmark = pytest.mark.slow


def _random_problem(rng: np.random.Generator):
    n = int(rng.integers(1, 9))
    obs = [
        MeasuredObstacle(
            (rng.uniform(1.5, 11.0), rng.uniform(-2.0, 2.0)),
            rng.normal(0.0, 0.5, 2),
            rng.uniform(0.1, 0.7),
        )
        for _ in range(n)
    ]
    za = [0.0, rng.normal(0, 0.02), rng.uniform(-0.3, 0.3), 0.0]
    zb = [rng.uniform(8, 13), 0.0, rng.uniform(-0.3, 0.3), rng.uniform(-1.5, 1.5)]
    veh = Vehicle(max_steer=float(rng.uniform(0.15, 0.8)))
    return build_problem(za, zb, 0.0, zb[0] * rng.uniform(1.0, 1.3), veh, obs, n_samples=120)


def test_random_problems_against_the_oracle() -> None:
    rng = np.random.default_rng(2024)
    checked = 0
    for _ in range(120):
        prob = _random_problem(rng)
        oracle = REGISTRY["interval"].solve(prob)
        if oracle.ok:
            assert verify(prob, oracle.alpha).ok
        for name in ("ipopt", "socp"):
            res = REGISTRY[name].solve(
                prob, options={"multistart": True} if name == "ipopt" else None
            )
            if res.ok:
                checked += 1
                check = verify(prob, res.alpha)
                assert check.ok, (name, res)
                if not oracle.ok:
                    # interval is exact for the rear-axle margin: a sampled solver can only be
                    # "feasible" in a sliver between its samples, undercutting that margin
                    assert not check.margin_ok, f"{name} beat an interval infeasibility proof"
                    continue
                if res.objective < oracle.objective - 1e-9 * max(1.0, oracle.objective):
                    # interval is the exact optimum for the rear-axle margin: a better index
                    # is only possible by undercutting that margin between samples
                    assert not check.margin_ok, (name, res.objective, oracle.objective)
            if name == "socp" and res.lower_bound is not None and oracle.ok:
                assert res.lower_bound <= oracle.objective * (1 + 1e-7) + 1e-9
    assert checked >= 80  # enough feasible answers were cross-checked


def test_generated_suite_with_interval_is_safe() -> None:
    suite = load_suite("experiments/solver_comparison.toml")
    for rec in iter_records(suite, solvers=["interval"], dt=0.1):
        assert rec["verifier_disagreements"] == 0, rec["scenario"]
        if rec["n_unsafe_fallbacks"] == 0:
            assert not rec["collision"], rec["scenario"]
