"""The fused numpy kernels of ``build_problem`` and the ``interval`` solver against references.

References (independent of the fused code):

* ``tests/problem_reference.py`` and ``tests/interval_reference.py``: the straightforward
  per-quantity implementations the kernels replaced (commit 311ea51), kept verbatim;
* a dense ``alpha`` grid on which every sampled constraint of the problem is evaluated directly
  (``g2 a^2 + g1 a + g0``, the steering and heading conditions), which says nothing about how
  the intervals were computed.

Random problems cover the special rows: obstacles without relative x motion (sampled in time),
windows touching the leg ends (``d = 0`` samples), an inherited margin deficit, empty windows,
an odd ``n_steer`` (``F'`` independent of ``alpha`` at ``s = 1/2``), zero radii.
"""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from coverage_opt.motion.vehicle import Vehicle, steer_rate
from coverage_opt.trajectory.problem import (
    ANGULAR_MIN_SWEEP,
    MeasuredObstacle,
    TrajectoryProblem,
    build_problem,
)
from coverage_opt.trajectory.result import SolverStatus
from coverage_opt.trajectory.solvers.interval import (
    IntervalSolver,
    heading_range,
    merge_intervals,
    nearest_feasible,
    obstacle_intervals,
    steering_intervals,
)
from coverage_opt.trajectory.solvers.interval_rate import rate_intervals
from coverage_opt.trajectory.verify import verify
from tests import interval_reference as ref
from tests.problem_reference import reference_build_problem

SKIP_FIELDS = {"build_time_s", "family", "vehicle", "obstacles"}
# the steering-rate rows (issue 13) postdate the reference builder; they are checked against
# the closed form in tests/trajectory/test_rate.py
RATE_FIELDS = {f.name for f in fields(TrajectoryProblem) if f.name.startswith("rate_")} | {
    "max_steer_rate"
}


def _random_inputs(seed: int) -> tuple[tuple, dict]:
    """Arguments of one plan: curved ends, 0-6 obstacles with special cases mixed in."""
    rng = np.random.default_rng(seed)
    length = rng.uniform(4.0, 14.0)
    z1_now = rng.uniform(-2.0, 2.0)
    t_now = rng.uniform(0.0, 3.0)
    horizon = rng.uniform(3.0, 15.0)
    z_now = np.array([z1_now, rng.normal(0, 0.05), np.tan(rng.uniform(-0.5, 0.5)), 0.0])
    z_goal = np.array([z1_now + length, 0.0, np.tan(rng.uniform(-0.3, 0.3)), rng.uniform(-2, 2)])
    vehicle = Vehicle(max_steer=rng.uniform(0.2, 0.9))
    t_arrival = t_now + horizon
    v1 = (z_goal[0] - z_now[0]) / (t_arrival - t_now)  # the builder's, to the bit
    obs = []
    for _ in range(int(rng.integers(0, 7))):
        kind = rng.integers(0, 6)
        center = np.array([z1_now + rng.uniform(-2, length + 3), rng.uniform(-3, 3)])
        vel = rng.normal(0.0, 0.6, 2)
        radius = rng.uniform(0.0, 0.7)
        if kind == 0:  # no relative x motion (exactly): the window is sampled in time
            vel[0] = v1
        elif kind == 1:  # just inside the margin now: inherited deficit
            rho = radius + vehicle.radius + 0.5 * vehicle.wheelbase
            ang = rng.uniform(0, 2 * np.pi)
            center = np.array([z1_now, 0.0]) + (rho - 5e-4) * np.array([np.cos(ang), np.sin(ang)])
        elif kind == 2:  # far away in x: empty window
            center[0] = z1_now - 50.0
            vel[0] = -1.0
        elif kind == 3:
            radius = 0.0
        obs.append(MeasuredObstacle(tuple(center), tuple(vel), radius))
    n_samples = int(rng.integers(3, 90))
    n_steer = int(rng.integers(1, 90))
    kwargs = {
        "n_samples": n_samples,
        "n_steer": n_steer,
        "index": "length" if rng.random() < 0.7 else "curvature",
    }
    return (z_now, z_goal, t_now, t_arrival, vehicle, obs), kwargs


@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_build_problem_equals_the_reference_bit_for_bit(seed) -> None:
    args, kwargs = _random_inputs(seed)
    new = build_problem(*args, **kwargs)
    old = reference_build_problem(*args, **kwargs)
    # the one intended difference: windows the obstacle barely sweeps in x (ANGULAR_MIN_SWEEP)
    # are sampled in time, where the old builder's chord-angle map cancelled catastrophically
    moved = np.isnan(new.angle_window[:, 0]) & ~np.isnan(old.angle_window[:, 0])
    if moved.any():
        sweep = np.abs(new.v1 - new.obstacle_velocity[:, 0]) * np.diff(new.window, axis=1)[:, 0]
        assert np.all(sweep[moved] <= ANGULAR_MIN_SWEEP * new.margin[moved])
        assume(False)
    assert not np.any(np.isnan(old.angle_window[:, 0]) & ~np.isnan(new.angle_window[:, 0]))
    for f in fields(TrajectoryProblem):
        if f.name in SKIP_FIELDS or f.name in RATE_FIELDS:
            continue
        a, b = getattr(new, f.name), getattr(old, f.name)
        if isinstance(b, np.ndarray):
            assert a.shape == b.shape and a.dtype == b.dtype, f.name
            np.testing.assert_array_equal(a, b, err_msg=f.name)
            assert not a.flags.writeable, f.name
        else:
            assert a == b, f.name
    assert (new.family.x0, new.family.xf) == (old.family.x0, old.family.xf)
    np.testing.assert_array_equal(new.family.base, old.family.base)


def _oracle_points(a, b):
    """Dense grid of ``(a, b)`` plus points geometrically close to both ends (open interval)."""
    lo, hi = min(a, b), max(a, b)
    span = hi - lo
    near = np.logspace(-14, -5, 28) * span
    return np.unique(np.concatenate([np.linspace(lo, hi, 40001)[1:-1], lo + near, hi - near]))


def _oracle_roots(prob, i, u):
    """``a-``, ``a+`` of obstacle ``i`` at the sampling variable ``u``, in ``longdouble``.

    Chord angle ``psi`` (``tau = (rho cos psi - Dx0) / rel``, extended precision so that the
    cancellation next to a leg end does not limit the oracle) or time for rows sampled in
    time; independent of the kernel's anchored form.
    """
    ld = np.longdouble
    rho = ld(prob.margin[i])
    cx, cy = (ld(v) for v in prob.obstacle_center[i])
    vx, vy = (ld(v) for v in prob.obstacle_velocity[i])
    z0, v1, length = ld(float(prob.z_now[0])), ld(prob.v1), ld(prob.family.length)
    b = [ld(c) for c in prob.family.base]
    u = np.asarray(u, dtype=ld)
    angular = np.isfinite(prob.angle_window[i, 0])
    tau = (rho * np.cos(u) - (z0 - cx)) / (v1 - vx) if angular else u
    sv = v1 * tau / length
    base = ((((b[5] * sv + b[4]) * sv + b[3]) * sv + b[2]) * sv + b[1]) * sv + b[0]
    dy0 = base - cy - vy * tau
    if angular:
        w = rho * np.abs(np.sin(u))
    else:
        dx = z0 + v1 * tau - cx - vx * tau
        w = np.sqrt(np.maximum(rho * rho - dx * dx, ld(0)))
    d = (sv * (ld(1) - sv)) ** 3
    ok = (sv > 0) & (sv < 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(ok, (dy0 - w) / d, np.inf), np.where(ok, (dy0 + w) / d, -np.inf)


def _exact_interval(prob, i):
    """Oracle ends of obstacle ``i`` and whether each runs off at a window end.

    Dense search (plus points geometrically close to the window ends) and golden-section
    refinement in extended precision. ``at_end[side]``: the extreme is at the point nearest a
    window end (the function grows without bound towards a leg end, so the true end is
    ``-+inf`` and any true value beyond the oracle's is right).
    """
    angular = np.isfinite(prob.angle_window[i, 0])
    a, b = prob.angle_window[i] if angular else prob.window[i]
    u = _oracle_points(a, b)
    am, ap = _oracle_roots(prob, i, u)
    out, at_end = [], []
    for vals, sign in ((am, 1.0), (ap, -1.0)):
        f = sign * vals
        j = int(np.argmin(f))
        at_end.append(j in (0, u.size - 1))
        x, y = np.longdouble(u[max(j - 1, 0)]), np.longdouble(u[min(j + 1, u.size - 1)])
        g = (np.sqrt(np.longdouble(5)) - 1) / 2
        best = f[j]
        for _ in range(90):
            x1, x2 = y - g * (y - x), x + g * (y - x)
            f1, f2 = (sign * _oracle_roots(prob, i, [x1, x2])[0 if sign > 0 else 1]).tolist()
            best = min(best, f1, f2)
            if f1 < f2:
                y = x2
            else:
                x = x1
        out.append(float(sign * best))
    return out, at_end


def _same_interval_ends(prob, got, want, h_lo, h_hi, side) -> None:
    """``got`` (fused kernel) against ``want`` (reference) for the ``side`` ends (0: lo, 1: hi).

    Equal to 1e-11 relative (both refine the same extreme; only round-off differs), or else
    judged against the oracle interval (:func:`_exact_interval`, extended precision):

    * the kernel's end is **at least as close** to the oracle's as the reference's (to 1e-11
      relative) and **no wider** than it (1e-9 relative): the kernel's local scan and
      safeguarded steps found the extreme where the reference's stencil stopped short, or the
      reference's end was inflated by the cancellation of ``tau(psi)`` next to a leg end;
    * where the oracle's extreme is at its point nearest a window end (the function runs off
      to ``-+inf`` at a leg end, e.g. a grazing start moving inwards), the kernel's end must be
      wider than the reference's or reach past the oracle's value (the true end is infinite:
      any true value there is right, and the larger ones of the reference come from points
      within round-off of the leg end);
    * ends far outside the heading range that are not fully converged in any code (windows
      nearly touching a leg end) may differ otherwise, but must stay outside the range on the
      reference's side of zero.
    """
    got, want = np.asarray(got), np.asarray(want)
    fin = np.isfinite(want)
    np.testing.assert_array_equal(got[~fin], want[~fin])
    assert np.all(np.isfinite(got[fin]))
    for i in np.flatnonzero(fin):
        if abs(got[i] - want[i]) <= 1e-11 * max(1.0, abs(want[i])):
            continue
        ends, at_end = _exact_interval(prob, i)
        exact = ends[side]
        scale = max(1.0, abs(exact))
        within = (got[i] >= exact - 1e-9 * scale) if side == 0 else (got[i] <= exact + 1e-9 * scale)
        closer = abs(got[i] - exact) <= abs(want[i] - exact) + 1e-11 * scale
        wider = got[i] < want[i] if side == 0 else got[i] > want[i]
        past = (got[i] <= exact) if side == 0 else (got[i] >= exact)
        if (within and closer) or (at_end[side] and (wider or past)):
            continue
        assert not h_lo <= want[i] <= h_hi, (i, got[i], want[i], exact)
        assert np.sign(got[i]) == np.sign(want[i]), (i, got[i], want[i], exact)
        assert not h_lo <= got[i] <= h_hi, (i, got[i], want[i], exact)


def _stricter_than_the_reference(prob, lo, hi, ref_lo, ref_hi, want) -> None:
    """The kernel rejected the reference's answer ``want.alpha``: it must be justified.

    Allowed only when (1) ``want.alpha`` lies strictly inside a kernel obstacle interval
    ``(lo_i, hi_i)`` that the kernel refined wider than the reference's (which does not
    contain it): the kernel's ends are true values of ``a-`` / ``a+`` between the samples
    (``_same_interval_ends`` bounds them by the exact interval), so this is the refinement
    catching a violation the reference's thrown-off stencil missed; and (2) the independent
    verifier (:func:`coverage_opt.trajectory.verify.verify`, analytic closest approach of the
    rear axle, no shared code) confirms that ``want.alpha`` violates the rear-axle margin of
    that obstacle, the constraint both codes enforce on the window. Nothing else may differ.
    """
    a = want.alpha
    widened = (lo < a) & (a < hi) & ~((ref_lo < a) & (a < ref_hi))
    assert np.any(widened), (a, lo, hi, ref_lo, ref_hi)
    # the kernel's end is a value of a+- beyond the reference's by more than round-off,
    # so the violation can be tiny (1e-13 m where both ends converge to the same extreme):
    # the verifier's sign decides, not its 1e-9 m acceptance tolerance
    check = verify(prob, a)
    assert any(check.margin_by_obstacle[i] < 0.0 for i in np.flatnonzero(widened)), (a, check)


@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
# n_samples = 3: the reference's stencil from the middle sample ended at a+ = 46.716 (the
# middle sample's root), the kernel's reached a+ = 163.17 (exact window sup ~1.6e5): the
# reference's OPTIMAL alpha = 46.716 undercuts the rear-axle margin by 0.278 m; the kernel
# (with the steering ray [53.17, inf)) is INFEASIBLE, as is the exact window problem
@example(seed=3064914)
def test_interval_kernel_equals_the_reference(seed) -> None:
    args, kwargs = _random_inputs(seed)
    prob = build_problem(*args, **kwargs)
    h_lo, h_hi = heading_range(prob)
    assert (h_lo, h_hi) == ref.heading_range(prob)
    lo, hi = obstacle_intervals(prob)
    ref_lo, ref_hi = ref.obstacle_intervals(prob)
    _same_interval_ends(prob, lo, ref_lo, h_lo, h_hi, 0)
    _same_interval_ends(prob, hi, ref_hi, h_lo, h_hi, 1)
    for within in ((-np.inf, np.inf), (h_lo, h_hi)):
        for got, want in zip(
            steering_intervals(prob, within), ref.steering_intervals(prob, within), strict=True
        ):
            # same Newton iteration; the kernel freezes each end once its step is below the
            # stopping criterion 1e-12 (1 + |x|) (so that an end does not depend on which
            # other rows are refined with it), the reference keeps stepping every row until
            # all have converged: they agree to that criterion (in practice to an ulp or two)
            fin = np.isfinite(want)
            np.testing.assert_array_equal(got[~fin], want[~fin])
            assert np.all(np.abs(got[fin] - want[fin]) <= 1e-12 * (1.0 + np.abs(want[fin])))
    for prefer in ("low", "high"):
        res = IntervalSolver().solve(prob, options={"prefer": prefer})
        want = ref.ReferenceIntervalSolver().solve(prob, options={"prefer": prefer})
        if want.alpha is None:
            assert res.status is want.status and res.alpha is None
            continue
        if res.alpha is None:  # kernel INFEASIBLE, reference OPTIMAL: stricter, justified?
            assert res.status is SolverStatus.INFEASIBLE
            _stricter_than_the_reference(prob, lo, hi, ref_lo, ref_hi, want)
            continue
        assert res.status is want.status
        scale = max(1.0, abs(want.alpha))
        if abs(res.alpha - want.alpha) <= 1e-11 * scale:
            assert res.details["side"] == want.details["side"]
        elif np.any((ref_lo < res.alpha) & (res.alpha < ref_hi)):
            # the reference forbade the kernel's answer: only where its end was inflated
            # (a leg-end round-off value, judged above against the oracle); the kernel's
            # answer must then be truly clear (independent verifier; the rear-axle margin up
            # to the deficit the plan inherits at the planning instant, margin_deficit)
            check = verify(prob, res.alpha)
            assert check.ok, (res.alpha, check)
            short = np.min(np.asarray(check.margin_by_obstacle) + prob.margin_deficit)
            if short < -1e-9:
                # known shared gap (both codes): a window starting at a grazing leg end (an
                # inherited deficit, |Dy0| = w at d = 0, taken as clear with GRAZE_TOL) whose
                # obstacle moves inwards forbids every alpha (a+- -> +-inf as s -> 0), which
                # neither the d = 0 limits nor the local refinement see; then the kernel's
                # answer must be no worse than the reference's (which the reference kept only
                # through round-off values at the leg end)
                other = verify(prob, want.alpha)
                ref_short = np.min(np.asarray(other.margin_by_obstacle) + prob.margin_deficit)
                assert short >= ref_short - 1e-9, (res.alpha, short, want.alpha, ref_short)
        else:  # only where an obstacle end was refined wider than the reference's (above)
            changed = np.concatenate([lo[lo != ref_lo], hi[hi != ref_hi]])
            assert np.any(np.abs(changed - res.alpha) <= 1e-11 * scale)
            # and the reference's answer, now forbidden, truly undercuts the margin
            _stricter_than_the_reference(prob, lo, hi, ref_lo, ref_hi, want)


def _grid_sample_violation(prob: TrajectoryProblem, alphas: np.ndarray) -> np.ndarray:
    """Largest relative violation of every sampled constraint at each ``alpha`` (<= 0: ok)."""
    a = alphas[:, None, None]
    clear = (prob.g2 * a + prob.g1) * a + prob.g0
    scale = np.maximum(1.0, np.abs(prob.g0) + np.abs(prob.g1 * a))
    v_clear = np.max(-clear / scale, axis=(1, 2), initial=-np.inf)
    b = alphas[:, None]
    slope = prob.slope_base + b * prob.slope_dir
    curv = prob.curv_base + b * prob.curv_dir
    steer = np.abs(curv) - prob.steer_bound * (1.0 + slope * slope) ** 1.5
    v_steer = np.max(steer / prob.steer_bound, axis=1)
    v_head = np.max((np.abs(slope) - prob.heading_bound) / prob.heading_bound, axis=1)
    out = np.maximum(np.maximum(v_clear, v_steer), v_head)
    if prob.n_rate:  # steering rate at its samples (closed form), relative to the limit
        f1 = prob.rate_slope_base + b * prob.rate_slope_dir
        f2 = prob.rate_curv_base + b * prob.rate_curv_dir
        f3 = prob.rate_jerk_base + b * prob.rate_jerk_dir
        u2 = steer_rate(f1, f2, f3, prob.v1, prob.vehicle.wheelbase)
        out = np.maximum(out, np.max((np.abs(u2) - prob.rate_limit) / prob.rate_limit, axis=1))
    return out


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_forbidden_set_agrees_with_a_dense_grid_of_the_sampled_constraints(seed) -> None:
    args, kwargs = _random_inputs(seed)
    prob = build_problem(*args, **kwargs)
    h_lo, h_hi = heading_range(prob)
    ob_lo, ob_hi = obstacle_intervals(prob)
    st_lo, st_hi = steering_intervals(prob)
    # the exact steering-rate sets of every rate sample (the solver computes them lazily)
    ra_lo, ra_hi = rate_intervals(prob, np.arange(prob.n_rate), (h_lo, h_hi))
    lo, hi = merge_intervals(
        np.concatenate([ob_lo, st_lo, ra_lo, [-np.inf, h_hi]]),
        np.concatenate([ob_hi, st_hi, ra_hi, [h_lo, np.inf]]),
    )
    centre = prob.alpha_star
    width = 4.0 * max(1.0, abs(centre)) + 100.0
    if np.isfinite(h_lo) and np.isfinite(h_hi) and h_lo <= h_hi:
        centre, width = 0.5 * (h_lo + h_hi), 0.6 * (h_hi - h_lo) + 1.0
    grid = np.linspace(centre - width, centre + width, 4001)
    k = np.searchsorted(lo, grid, side="left") - 1
    forbidden = (k >= 0) & (grid < hi[np.maximum(k, 0)])
    viol = _grid_sample_violation(prob, grid)
    # not forbidden -> every sampled constraint holds (the intervals are never too small)
    assert np.all(viol[~forbidden] <= 1e-9)
    # clearly violated at a sample -> forbidden (refinement only widens the sampled intervals)
    assert np.all(forbidden[viol > 1e-6])
    res = IntervalSolver().solve(prob)
    alpha, _ = nearest_feasible(lo, hi, prob.alpha_star)
    if alpha is None:
        assert res.status is SolverStatus.INFEASIBLE
    else:
        # the lazy solver (exact rate sets only where the answer needs them) gives the
        # all-exact answer, to round-off of the root at a rate end
        assert res.ok and res.alpha == pytest.approx(alpha, rel=1e-12, abs=1e-12)
        assert _grid_sample_violation(prob, np.array([res.alpha]))[0] <= 1e-9


def test_almost_no_relative_x_motion_is_sampled_in_time() -> None:
    # vx within round-off of v1: the chord-angle map tau(psi) cancels catastrophically (the
    # old builder put all but the end samples on tau = 0); such rows are sampled in time and
    # give the interval of the exactly co-moving obstacle
    za, zb, vehicle = [0.0, 0.0, 0.1, 0.0], [10.0, 0.0, 0.0, 0.5], Vehicle()
    v1 = 10.0 / 10.0
    out = {}
    for dv in (0.0, 1e-15, 1e-12):
        ob = MeasuredObstacle((0.6, 1.4), (v1 + dv, 0.05), 0.3)
        prob = build_problem(za, zb, 0.0, 10.0, vehicle, [ob], n_samples=50)
        assert np.isnan(prob.angle_window[0]).all()
        np.testing.assert_allclose(prob.tau[0], np.linspace(0.0, 10.0, 50), rtol=1e-12)
        out[dv] = obstacle_intervals(prob)
    for dv in (1e-15, 1e-12):
        for got, want in zip(out[dv], out[0.0], strict=True):
            np.testing.assert_allclose(got, want, rtol=1e-9)


def test_kernel_infeasible_where_the_reference_undercut_the_margin() -> None:
    # seed 3064914 (n_samples = 3): the reference's OPTIMAL alpha = 46.716 satisfies the three
    # clearance samples but not the window between them; the exact window interval of
    # obstacle 0 (dense search + Brent) reaches far past the heading range, so no alpha of
    # the range clears it: the kernel's INFEASIBLE is the right answer
    args, kwargs = _random_inputs(3064914)
    prob = build_problem(*args, **kwargs)
    h_lo, h_hi = heading_range(prob)
    want = ref.ReferenceIntervalSolver().solve(prob)
    assert want.status is SolverStatus.OPTIMAL and prob.is_sample_feasible(want.alpha + 1.0)
    assert IntervalSolver().solve(prob).status is SolverStatus.INFEASIBLE
    (exact_lo, exact_hi), _ = _exact_interval(prob, 0)
    assert exact_lo < h_lo and exact_hi > h_hi
    for alpha in (want.alpha, 50.0, 53.0):
        check = verify(prob, alpha)
        assert check.margin_by_obstacle[0] < -0.2  # the rear-axle margin, by 0.28 m
    lo, hi = obstacle_intervals(prob)
    assert lo[0] == -np.inf and 53.2 < hi[0] < exact_hi
