"""The interval solver's fused passes (numpy, and numba when installed) against the unfused
implementation they replaced (``tests/interval_unfused.py``, the oracle): same obstacle
intervals, same steering intervals, same answer, status and side, to 1e-12.

The generated problems mix the cases the passes branch on: obstacles with and without relative
x motion (chord-angle or time sampling, so the general formula), empty windows, the robot
inside an inflated disc now (the whole line forbidden) or just inside it (inherited deficit),
obstacles at the start or the goal (``d = 0`` limits: rays to +-inf), zero radii, steering
limits from loose to tight (often no feasible alpha: an empty set), and rate limits from none to
tight (the lazy rate sets). The last test checks the builder's compiled sample rows against its
numpy path, bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.trajectory.problem import MeasuredObstacle, build_problem
from coverage_opt.trajectory.solvers import interval
from coverage_opt.trajectory.solvers.interval import IntervalSolver, numba_available
from tests import interval_unfused as oracle

KERNELS = ["numpy"] + (["numba"] if numba_available() else [])
TOL = 1e-12


def _problem(seed: int):
    """A random plan with the special cases of the module docstring mixed in."""
    rng = np.random.default_rng(seed)
    length = rng.uniform(4.0, 14.0)
    z1_now = rng.uniform(-2.0, 2.0)
    t_now = rng.uniform(0.0, 3.0)
    horizon = rng.uniform(3.0, 15.0)
    z_now = np.array([z1_now, rng.normal(0, 0.05), np.tan(rng.uniform(-0.5, 0.5)), 0.0])
    z_goal = np.array([z1_now + length, 0.0, np.tan(rng.uniform(-0.3, 0.3)), rng.uniform(-2, 2)])
    rate = [None, 1.5, 1.5, 0.4][int(rng.integers(0, 4))]
    vehicle = Vehicle(max_steer=rng.uniform(0.25, 0.9), max_steer_rate=rate)
    t_arrival = t_now + horizon
    v1 = (z_goal[0] - z_now[0]) / (t_arrival - t_now)
    rho0 = vehicle.radius + 0.5 * vehicle.wheelbase
    obs = []
    for _ in range(int(rng.integers(0, 7))):
        kind = int(rng.integers(0, 18))
        center = np.array([z1_now + rng.uniform(1.0, length + 3), rng.uniform(-3, 3)])
        vel = rng.normal(0.0, 0.6, 2)
        radius = rng.uniform(0.0, 0.7)
        if kind == 0:  # no relative x motion: the window is sampled in time (general form)
            vel[0] = v1
            rho = radius + rho0
            center = z_now[[0, 3]] + np.array(
                [rng.uniform(-0.8, 0.8) * rho, rng.choice([-1, 1]) * (rho + rng.uniform(0.05, 1.5))]
            )
        elif kind == 1:  # just inside the margin now: inherited deficit
            ang = rng.uniform(0, 2 * np.pi)
            center = z_now[[0, 3]] + (radius + rho0 - 5e-4) * np.array([np.cos(ang), np.sin(ang)])
        elif kind == 2:  # far away in x: empty window
            center[0] = z1_now - 50.0
            vel[0] = -1.0
        elif kind == 3:
            radius = 0.0
        elif kind == 4:  # robot well inside the inflated disc now: every alpha forbidden
            center = z_now[[0, 3]] + np.array([0.1, 0.05])
        elif kind == 5:  # near the start, clear of it: a limit at the leg start (d = 0)
            center = z_now[[0, 3]] + np.array([0.0, radius + rho0 + rng.uniform(0.01, 0.5)])
            vel = np.array([v1 + rng.normal(0, 0.2), rng.normal(0, 0.2)])
        elif kind == 6:  # sitting at the goal until the arrival time: a limit at the leg end
            center = z_goal[[0, 3]] + np.array([0.0, rng.choice([-1, 1]) * (radius + rho0 + 0.2)])
            vel = np.zeros(2)
        obs.append(MeasuredObstacle(tuple(center), tuple(vel), radius))
    n_samples = int(rng.integers(3, 220))
    n_steer = int(rng.integers(1, 220))
    return build_problem(
        z_now,
        z_goal,
        t_now,
        t_arrival,
        vehicle,
        obs,
        n_samples=n_samples,
        n_steer=n_steer,
        index="length" if rng.random() < 0.7 else "curvature",
    )


def _close(got, want, what: str) -> None:
    got, want = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
    assert got.shape == want.shape, what
    fin = np.isfinite(want)
    np.testing.assert_array_equal(got[~fin], want[~fin], err_msg=what)
    err = np.abs(got[fin] - want[fin])
    assert np.all(err <= TOL * np.maximum(1.0, np.abs(want[fin]))), (what, got, want)


@pytest.mark.parametrize("kernel", KERNELS)
@settings(max_examples=120, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
@example(seed=0)
@example(seed=3064914)
def test_fused_pass_equals_the_unfused_implementation(kernel, seed) -> None:
    prob = _problem(seed)
    _close(
        np.array(interval.obstacle_intervals(prob, kernel)),
        np.array(oracle.obstacle_intervals(prob)),
        "obstacle intervals",
    )
    assert interval.heading_range(prob, kernel) == oracle.heading_range(prob)
    for within in ((-np.inf, np.inf), oracle.heading_range(prob)):
        got = interval.steering_intervals(prob, within, kernel)
        want = oracle.steering_intervals(prob, within)
        _close(np.array(got), np.array(want), "steering intervals")
    for prefer in ("low", "high"):
        res = IntervalSolver().solve(prob, options={"prefer": prefer, "kernel": kernel})
        ref = oracle.IntervalSolver().solve(prob, options={"prefer": prefer})
        assert res.status is ref.status, (res.message, ref.message)
        assert res.details["side"] == ref.details["side"]
        if ref.alpha is None:
            assert res.alpha is None
        else:
            _close(res.alpha, ref.alpha, "alpha")
            _close(res.objective, ref.objective, "objective")
        _close(res.details["forbidden"], ref.details["forbidden"], "forbidden set")
        _close(res.details["obstacle_intervals"], ref.details["obstacle_intervals"], "obstacles")
        for key in ("rate_samples_exact", "rate_bracketed"):
            assert res.details.get(key) == ref.details.get(key), key


def test_the_generated_problems_reach_every_case() -> None:
    """The generator above is not vacuous: over its first seeds it makes empty and non-empty
    feasible sets, answers on both sides and free, unbounded forbidden rays, whole-line
    obstacles, time-sampled windows and lazily computed rate sets."""
    seen: dict[str, int] = {}

    def count(key: str) -> None:
        seen[key] = seen.get(key, 0) + 1

    for seed in range(150):
        prob = _problem(seed)
        res = oracle.IntervalSolver().solve(prob)
        count(res.status.value)
        count("side " + res.details["side"])
        lo, hi = oracle.obstacle_intervals(prob)
        if np.any(np.isneginf(lo) & np.isposinf(hi)):
            count("whole line")
        if np.any(np.isfinite(lo) & np.isposinf(hi)) or np.any(np.isneginf(lo) & np.isfinite(hi)):
            count("ray")
        if np.any(prob.window_active & np.isnan(prob.angle_window[:, 0])):
            count("time sampled")
        if res.details.get("rate_samples_exact", 0) > 0:
            count("rate sets")
    for key in ("optimal", "infeasible", "side free", "side low", "side high", "whole line",
                "ray", "time sampled", "rate sets"):
        assert seen.get(key, 0) >= 2, (key, seen)


def test_kernel_option_is_checked() -> None:
    prob = _problem(1)
    with pytest.raises(InvalidParameterError, match="interval kernel must be one of"):
        IntervalSolver().solve(prob, options={"kernel": "fortran"})
    if not numba_available():
        with pytest.raises(InvalidParameterError, match="needs numba"):
            IntervalSolver().solve(prob, options={"kernel": "numba"})
    res = IntervalSolver().solve(prob, options={"kernel": "numpy"})
    assert res.details["kernel"] == "numpy"
    assert IntervalSolver().solve(prob).details["kernel"] == KERNELS[-1]  # auto


@pytest.mark.skipif(not numba_available(), reason="numba not installed (extra 'fast')")
@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
@example(seed=0)
def test_compiled_builder_rows_equal_the_numpy_rows_bit_for_bit(seed) -> None:
    """``build_problem`` with the compiled sample rows (numba) gives the numpy path's arrays
    to the bit, signs of zeros and nan positions included (the builder has one output)."""
    from dataclasses import fields

    from coverage_opt.trajectory import clearance

    rng = np.random.default_rng(seed)
    prob = _problem(seed)
    p = int(rng.integers(1, 4))
    args = (prob.z_now, prob.z_goal, prob.t_now, prob.t_arrival, prob.vehicle, prob.obstacles)
    kwargs = {"n_samples": prob.n_samples, "n_steer": prob.n_steer, "free_coefficients": p}
    compiled = build_problem(*args, **kwargs)
    clearance._numba_available.cache_clear()
    try:
        import unittest.mock as mock

        with mock.patch.object(clearance.importlib.util, "find_spec", return_value=None):
            plain = build_problem(*args, **kwargs)
    finally:
        clearance._numba_available.cache_clear()
    assert clearance._numba_available()
    for f in fields(prob):
        a, b = getattr(compiled, f.name), getattr(plain, f.name)
        if isinstance(a, np.ndarray):
            assert a.shape == b.shape and a.dtype == b.dtype, f.name
            np.testing.assert_array_equal(a, b, err_msg=f.name)
            if a.dtype.kind == "f":
                assert np.array_equal(np.signbit(a), np.signbit(b)), f.name
            assert not a.flags.writeable, f.name


@pytest.mark.skipif(not numba_available(), reason="numba not installed (extra 'fast')")
@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
@example(seed=0)
def test_compiled_selection_equals_nearest_feasible(seed) -> None:
    """The compiled nearest point (``interval_jit.nearest_jit``, inside the solver's one
    compiled call) is :func:`nearest_feasible` to the bit: same point and side on random
    merged sets with exact ties, targets on interval ends, unbounded ends and the whole line."""
    from coverage_opt.trajectory.solvers import interval_jit
    from coverage_opt.trajectory.solvers.selection import _TIE_RTOL, nearest_feasible

    rng = np.random.default_rng(seed)
    k = int(rng.integers(1, 6))
    ends = np.sort(rng.choice(np.arange(-20, 21), size=2 * k, replace=False)).astype(float)
    lo, hi = ends[0::2].copy(), ends[1::2].copy()
    if rng.random() < 0.3:
        lo[0] = -np.inf
    if rng.random() < 0.3:
        hi[-1] = np.inf
    if rng.random() < 0.1:
        lo, hi = np.array([-np.inf]), np.array([np.inf])
    j = int(rng.integers(0, lo.size))
    targets = [float(rng.uniform(-25, 25)), float(lo[j]), float(hi[j])]  # ends: feasible
    targets.append(float(np.nextafter(hi[j], -np.inf)))
    if np.isfinite(lo[j]) and np.isfinite(hi[j]):
        targets.append(0.5 * (lo[j] + hi[j]))  # an exact tie
    names = {0: "free", 1: "low", 2: "high", -1: "none"}
    for target in targets:
        if not np.isfinite(target):
            continue
        for prefer in ("low", "high"):
            want = nearest_feasible(lo, hi, target, prefer)
            alpha, code = interval_jit.nearest_jit(lo, hi, target, prefer == "low", _TIE_RTOL)
            assert names[code] == want[1], (lo, hi, target, prefer)
            if want[0] is None:
                assert np.isnan(alpha)
            else:
                assert alpha == want[0] and np.signbit(alpha) == np.signbit(want[0])
