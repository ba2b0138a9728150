"""``interval``: the paper's closed-form selection of ``a6`` (method notes §4-§5). Pure numpy.

1. **Obstacles.** At each sample of obstacle ``i``'s window the forbidden set is the open
   interval between the roots ``a-(tau) = (Dy0 - w) / |d|`` and ``a+(tau) = (Dy0 + w) / |d|``
   (``d < 0`` inside the leg). Over the connected window their union is one open interval
   ``(a_lo_i, a_hi_i)``, ``a_lo_i = min a-``, ``a_hi_i = max a+`` (method notes §4). Samples
   with ``d = 0`` (the leg's ends) contribute ``+-inf`` limits (obstacle overlapping the start
   or covering the goal) or the whole line (already inside the inflated disc).
   **Refinement beyond the grid (stationary point):** a local scan of the two grid cells
   around the best sample (17 points over ``b +- h``, ``h = dtau``: the extreme between
   coarse samples can be a narrow dip next to a singular window end), then, from the best
   scan point, four parabolic steps on the exact functions ``a-(tau)``, ``a+(tau)`` (same
   formulas as :meth:`TrajectoryProblem.lateral_terms`) with a stencil ``(b - h, b, b + h)``
   that shrinks from ``h = dtau/8`` by 10 per step, but not below the step just taken (a
   finite-difference Newton step on
   ``da/dtau = 0``, the parabolic step of Brent's method), plus the value at the final vertex.
   Only true function values are kept (the most extreme one), so the refinement can only
   widen the forbidden interval towards the exact one (safe); for smooth ``a+-`` the remaining
   value error is ``O(h^4)``, below 1e-12 relative. Only the neighbourhood of the best sample
   is refined: a second local extreme between other samples that beats it by less than the
   sampling error would be missed. ``s`` and ``1 - s`` are computed anchored at the window
   ends (``s = s(tau_0) - 2 S1 sin((psi + psi_0)/2) sin((psi - psi_0)/2)``), not as
   ``S0 + S1 cos psi``, which cancels next to a leg end (a window end there came out at
   ``s ~ 1e-16``, round-off over ``|d| ~ 1e-48`` gave values ~1e32); points at a leg end
   (``d = 0``) are left to the samples there (which carry the ``+-inf`` limits with
   ``GRAZE_TOL``). A stencil whose values jump by more than
   ``1e6 (1 + |f(b)|)`` (it reaches the ``1/|d|`` singularity at a window end next to a leg
   end) or that is concave (its vertex is a maximum) takes no parabolic step: it moves to its
   best point (Brent's fallback) and shrinks. Extremes at a window edge that nearly touches a
   leg end (``|d| ~ s^3`` tiny there, ``|alpha| ~ 1e10``) are not fully converged; they
   normally lie far outside the heading guard's range.
2. **Heading guard.** ``|F'| <= heading_bound`` at the steering samples is linear in ``alpha``:
   it allows one closed range ``[h_lo, h_hi]`` (two forbidden rays).
3. **Steering.** At each steering sample the forbidden set of
   ``|F''| > k (1 + F'^2)^(3/2)`` is at most two open intervals: ``F''`` is affine in
   ``alpha`` and ``k (1 + F'^2)^(3/2)`` is convex in ``alpha``, so each of
   ``+-F'' - k(1+F'^2)^(3/2) > 0`` holds on one interval. Its ends are found by Newton's method
   on the convex function ``phi(alpha) = k (1 + F'^2)^(3/2) -+ F''`` started at the roots of
   the Bernoulli minorant ``k (1 + 1.5 F'^2) -+ F''`` (a quadratic): Newton on a convex
   function from outside its roots converges monotonically and never crosses them, so the
   computed intervals always contain the exact ones (safe even if not fully converged).
**Implementation.** Two passes compute the same sets (option ``kernel``, :data:`KERNELS`):

* ``numpy`` (always available): a few whole-array passes per problem: the roots of every
  (obstacle, sample) quadratic at once, the refinement of all ``2 n`` extremes (both sides of
  every obstacle) together on one ``(3, 2 n)`` stencil in the chord-angle form
  ``s = S0 + S1 cos psi``, ``Dy0`` a polynomial in ``s``, ``w = rho sin psi``, each evaluation
  one sine of a ``(5, P, 2 n)`` array (:class:`_Angular`), the steering minorant on one
  ``(2, k)`` array, one sort for the union. At these sizes numpy's per-call overhead, not the
  arithmetic, is the cost (about 300 calls per re-plan at 5 obstacles x 200 samples).
* ``numba`` (extra ``fast``; the default when numba is installed): the same formulas, in the
  same order, as compiled loops (:mod:`~coverage_opt.trajectory.solvers.interval_jit`):
  obstacle roots and refinement, heading range, steering minorant and Newton ends, the merge
  with the lazy steering refinement, the nearest point and the rate check at it, all in one
  compiled call per solve (``front_jit``); only when a rate sample is violated do the exact
  rate sets (numpy, ``interval_rate``) and the compiled merge after them (``settle_jit``) run.
  About 25x faster than the numpy pass on the obstacles. Only the sines and powers may differ
  in the last bit (the C library's against numpy's).

Both agree with the unfused per-quantity implementation they replaced
(``tests/interval_unfused.py``, ``tests/trajectory/test_interval_fused.py``) to 1e-12; the older
straightforward version is the reference of ``tests/interval_reference.py``.

4. **Selection.** The forbidden intervals are merged; the feasible set is the complement
   (a union of closed intervals). Steering intervals start as the closed-form minorant
   intervals (which contain the exact ones) and are made exact lazily: only those that lie in
   the merged component containing ``alpha_star`` are refined, repeatedly, until that
   component consists of exact intervals only (refining only shrinks intervals, so the other
   components cannot grow into it). ``details["forbidden"]`` therefore holds exact
   intervals around the answer and outer bounds elsewhere. The answer is ``alpha_star`` when
   feasible, else the nearer end of the merged interval containing it; exact ties (relative
   1e-9) go to the side the previous re-plan took (option ``prefer``), else to ``"low"``
   (smaller ``alpha``, the +y / left side). Empty feasible set: ``INFEASIBLE``. The index
   is symmetric about ``alpha_star`` (convex quadratic), so this is the global optimum over
   the feasible set: status ``OPTIMAL`` with ``lower_bound = objective``.
"""

from __future__ import annotations

import functools
import importlib.util
import math
import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from coverage_opt.errors import InvalidParameterError
from coverage_opt.trajectory.clearance import GRAZE_TOL
from coverage_opt.trajectory.problem import TrajectoryProblem
from coverage_opt.trajectory.result import SolverResult, SolverStatus
from coverage_opt.trajectory.solvers.base import COMMON_OPTIONS, check_options, make_result
from coverage_opt.trajectory.solvers.interval_numpy import (
    IGNORE,
    PARABOLIC_STEPS,
    SCAN_OFFSETS,
    SINGULAR,
    refine,
    root_values,
)
from coverage_opt.trajectory.solvers.interval_rate import rate_interval_at, rate_intervals
from coverage_opt.trajectory.solvers.selection import (
    _TIE_RTOL,
    merge_intervals,
    nearest_feasible,
)
from coverage_opt.types import FloatArray

__all__ = [
    "IntervalSolver",
    "obstacle_intervals",
    "steering_intervals",
    "heading_range",
    "merge_intervals",
    "nearest_feasible",
]

_SIGN2 = np.array([[1.0], [-1.0]])  # the two sides: a- (+F'') and -a+ (-F'')
_NEWTON_STEPS = 8
_RATE_RTOL = 1e-9  # |u2| above rate_limit (1 + this) at the answer is a violation
_MAX_BRACKETS = 64
_SCAN_FLAT = np.ascontiguousarray(SCAN_OFFSETS.ravel())
_NO_EXTRA = np.empty(0)
_SIDES = {0: "free", 1: "low", 2: "high", -1: "none"}  # front_jit's side codes

KERNELS = ("numpy", "numba")
"""The obstacle passes: ``numpy`` (whole-array operations, no dependency) and ``numba`` (the same
computation as compiled loops, :mod:`~coverage_opt.trajectory.solvers.interval_jit`; needs the
``fast`` extra). They agree to round-off."""


def obstacle_intervals(
    problem: TrajectoryProblem, kernel: str = "auto"
) -> tuple[FloatArray, FloatArray]:
    """Forbidden open interval ``(a_lo_i, a_hi_i)`` of ``alpha`` per obstacle.

    Parameters
    ----------
    problem : TrajectoryProblem
    kernel : {"auto", "numpy", "numba"}
        The pass that computes them (see :data:`KERNELS`): ``"auto"`` is ``"numba"`` when numba
        is installed, else ``"numpy"``.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray), shape (n,)
        ``a_lo``, ``a_hi`` [m]; ``(inf, -inf)`` (empty) for obstacles with an empty window,
        ``(-inf, inf)`` when the robot is already inside the inflated disc.
    """
    use = _kernel_name(kernel)
    with np.errstate(**IGNORE):
        return _obstacle_intervals(problem, use)


@functools.cache
def numba_available() -> bool:
    """Whether numba is installed (then the ``numba`` kernel is the default)."""
    return importlib.util.find_spec("numba") is not None


@functools.cache
def _jit() -> Any:
    """:mod:`~coverage_opt.trajectory.solvers.interval_jit` (imports numba: only when installed)."""
    from coverage_opt.trajectory.solvers import interval_jit

    return interval_jit


def _kernel_name(kernel: Any) -> str:
    """The kernel an option value selects (``"auto"`` resolved); one-line error otherwise."""
    if kernel == "auto":
        return "numba" if numba_available() else "numpy"
    if kernel not in KERNELS:
        raise InvalidParameterError(
            f"interval kernel must be one of {list(KERNELS) + ['auto']}, got {kernel!r}"
        )
    if kernel == "numba" and not numba_available():
        raise InvalidParameterError(
            "interval kernel 'numba' needs numba (pip install 'coverage-opt[fast]'); "
            "use kernel='numpy' or 'auto'"
        )
    return str(kernel)


def _obstacle_intervals(problem: TrajectoryProblem, kernel: str) -> tuple[FloatArray, FloatArray]:
    n = problem.n_obstacles
    if n == 0:
        return np.empty(0), np.empty(0)
    if kernel == "numba":
        from coverage_opt.trajectory.solvers import interval_jit  # numba: only when installed

        return interval_jit.obstacle_intervals_jit(
            problem, SCAN_OFFSETS.ravel(), PARABOLIC_STEPS, SINGULAR, GRAZE_TOL
        )
    ff = root_values(problem)
    best = ff.min(axis=1)
    if np.isfinite(best).any():
        best = refine(problem, best, ff.argmin(axis=1))
    active = problem.window_active
    if active.all():
        return best[:n], -best[n:]
    return np.where(active, best[:n], np.inf), np.where(active, -best[n:], -np.inf)


# ---------------------------------------------------------------------------- steering
class _Steering:
    """Per-sample steering data (``2 k`` rows: ``+F''`` then ``-F''``) and its intervals.

    :meth:`outer` gives, in closed form, intervals that contain the exact forbidden ones (the
    roots of the Bernoulli minorant); :meth:`refine` turns chosen rows into the exact ones.
    The ``+-F''`` sides are computed as one (2, k) array (the slope terms broadcast); call the
    methods inside ``np.errstate``.
    """

    def __init__(self, problem: TrajectoryProblem, kernel: str = "numpy") -> None:
        self.k = problem.n_steer
        self.b1 = problem.slope_base  # (k,), shared by both sides
        self.d1 = problem.slope_dir
        self.kk = problem.steer_bound
        self.left = np.empty(2 * self.k)
        self.right = np.empty(2 * self.k)
        self.exact = np.ones(2 * self.k, dtype=bool)  # rows whose interval is exact
        self.jit: Any = None
        if kernel == "numba":  # the same formulas as compiled loops (interval_jit)
            self.jit = _jit()
            self.c2, self.e2 = problem.curv_base, problem.curv_dir
        else:
            self.b2 = _SIGN2 * problem.curv_base  # (2, k): sigma F''
            self.d2 = _SIGN2 * problem.curv_dir

    def outer(self, within: tuple[float, float]) -> None:
        """Fill every row: exact for ``d1 = 0`` (linear), the minorant's interval otherwise."""
        if self.jit is not None:
            self.jit.steering_outer_jit(
                self.b1, self.d1, self.kk, self.c2, self.e2, float(within[0]),
                float(within[1]), self.left, self.right, self.exact,
            )
            return
        b1, d1, b2, d2, kk = self.b1, self.d1, self.b2, self.d2, self.kk
        lin = d1 == 0.0
        any_lin = bool(lin.any())
        left: FloatArray | None = None
        right: FloatArray | None = None
        if any_lin:
            # d1 = 0: phi = c - d2 alpha is linear; forbidden where phi < 0 (a ray, all, none)
            c = kk * (1.0 + b1 * b1) ** 1.5 - b2
            root = c / d2
            up = lin & (d2 > 0.0)  # alpha > root
            dn = lin & (d2 < 0.0)  # alpha < root
            bad = lin & (d2 == 0.0) & (c < 0.0)
            left = np.where(up, root, np.where(dn | bad, -np.inf, np.inf))
            right = np.where(dn, root, np.where(up | bad, np.inf, -np.inf))
        # Bernoulli minorant psi = A a^2 + B a + C <= phi ((1+x)^1.5 >= 1 + 1.5 x): the
        # forbidden set {phi < 0} lies inside {psi < 0}
        qa = 1.5 * kk * d1 * d1
        qb = 3.0 * kk * b1 * d1 - d2
        qc = kk * (1.0 + 1.5 * b1 * b1) - b2
        disc = qb * qb - 4.0 * qa * qc
        cand = disc > 0.0
        if any_lin:
            cand &= ~lin
        sq = np.sqrt(disc)  # nan where disc < 0: those rows are not candidates
        qq = -0.5 * (qb + np.copysign(sq, qb))
        r1, r2 = qq / qa, qc / qq
        lo_b, hi_b = np.minimum(r1, r2), np.maximum(r1, r2)
        # intervals that cannot meet the allowed range are irrelevant: left empty
        cand &= (hi_b >= within[0]) & (lo_b <= within[1])
        if left is not None and right is not None:  # the rows with d1 = 0 (any_lin)
            self.left = np.where(cand, lo_b, left).ravel()
            self.right = np.where(cand, hi_b, right).ravel()
        else:
            self.left = np.where(cand, lo_b, np.inf).ravel()
            self.right = np.where(cand, hi_b, -np.inf).ravel()
        self.exact = ~cand.ravel()

    def refine(self, rows: np.ndarray) -> None:
        """Exact intervals of ``rows`` (outer ones): existence test, then Newton."""
        if self.jit is not None:
            self.jit.steering_refine_jit(
                rows, self.b1, self.d1, self.kk, self.c2, self.e2, self.left, self.right,
                self.exact, _NEWTON_STEPS,
            )
            return
        col = rows % self.k
        b1, d1, kk = self.b1[col], self.d1[col], self.kk[col]
        b2, d2 = self.b2.ravel()[rows], self.d2.ravel()[rows]
        # minimiser of the convex phi: 3 k u sqrt(1 + u^2) d1 = d2, in closed form for u
        q = d2 / (3.0 * kk * d1)
        u_min = np.sign(q) * np.sqrt(0.5 * (np.sqrt(1.0 + 4.0 * q * q) - 1.0))
        x_min = (u_min - b1) / d1
        phi_min = kk * (1.0 + u_min * u_min) ** 1.5 - (b2 + d2 * x_min)
        exists = phi_min < 0.0
        # Newton from the minorant's roots (outside phi's roots): monotone, never crosses them
        x = np.array((np.minimum(self.left[rows], x_min), np.maximum(self.right[rows], x_min)))
        c3 = 3.0 * kk * d1
        # a converged end is frozen: each row's result then does not depend on which other
        # rows are refined with it (the lazy solver refines a subset; the answer must be
        # the all-exact computation's to the bit)
        done = np.zeros(x.shape, dtype=bool)
        for _it in range(_NEWTON_STEPS):
            u = b1 + d1 * x
            r = 1.0 + u * u
            sr = np.sqrt(r)
            step = (kk * r * sr - b2 - d2 * x) / (c3 * u * sr - d2)
            step[~np.isfinite(step) | done] = 0.0
            x -= step
            done |= np.abs(step) <= 1e-12 * (1.0 + np.abs(x))
            if done.all():
                break
        self.left[rows] = np.where(exists, x[0], np.inf)
        self.right[rows] = np.where(exists, x[1], -np.inf)
        self.exact[rows] = True


def steering_intervals(
    problem: TrajectoryProblem,
    within: tuple[float, float] = (-np.inf, np.inf),
    kernel: str = "auto",
) -> tuple[FloatArray, FloatArray]:
    """Forbidden open intervals of ``alpha`` from the steering samples (exact per sample).

    Parameters
    ----------
    problem : TrajectoryProblem
    within : (float, float)
        Only intervals that can meet this closed range are computed (the others are returned
        empty); the interval solver passes the heading-guard range.
    kernel : {"auto", "numpy", "numba"}
        As for :func:`obstacle_intervals`.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray), shape (2 k,)
        Left and right ends (first ``k``: ``F'' > bound``, last ``k``: ``F'' < -bound``);
        empty intervals have ``left >= right``.
    """
    use = _kernel_name(kernel)
    with np.errstate(**IGNORE):
        st = _Steering(problem, use)
        st.outer(within)
        rows = np.flatnonzero(~st.exact)
        if rows.size:
            st.refine(rows)
    return st.left, st.right


def heading_range(problem: TrajectoryProblem, kernel: str = "auto") -> tuple[float, float]:
    """Closed range of ``alpha`` allowed by the chart guard ``|F'| <= heading_bound``.

    Returns ``(lo, hi)``; ``lo > hi`` when no ``alpha`` is allowed. ``kernel`` as for
    :func:`obstacle_intervals`.
    """
    use = _kernel_name(kernel)
    with np.errstate(**IGNORE):
        return _heading_range(problem, use)


def _heading_range(problem: TrajectoryProblem, kernel: str = "numpy") -> tuple[float, float]:
    b1, d1, bound = problem.slope_base, problem.slope_dir, problem.heading_bound
    if kernel == "numba":
        from coverage_opt.trajectory.solvers import interval_jit

        lo_j, hi_j = interval_jit.heading_range_jit(b1, d1, float(bound))
        return float(lo_j), float(hi_j)
    ra = (-bound - b1) / d1
    rb = (bound - b1) / d1
    lo = np.minimum(ra, rb)
    hi = np.maximum(ra, rb)
    fixed = d1 == 0.0
    if fixed.any():
        if np.any(fixed & (np.abs(b1) > bound)):
            return np.inf, -np.inf
        lo = np.where(fixed, -np.inf, lo)
        hi = np.where(fixed, np.inf, hi)
    return float(lo.max(initial=-np.inf)), float(hi.min(initial=np.inf))


def _pairs(lo: FloatArray, hi: FloatArray) -> list[list[float]]:
    return [[a, b] for a, b in zip(lo.tolist(), hi.tolist(), strict=True)]


def _settle(
    st: _Steering,
    obs_lo: FloatArray,
    obs_hi: FloatArray,
    h_lo: float,
    h_hi: float,
    extra_lo: FloatArray,
    extra_hi: FloatArray,
    target: float,
) -> tuple[FloatArray, FloatArray]:
    """The merged forbidden set (obstacles, heading rays, steering rows, ``extra``: the rate
    samples' exact sets), with the outer steering rows inside the component holding
    ``target`` refined until that component consists of exact intervals only (the numpy
    pass; :func:`~coverage_opt.trajectory.solvers.interval_jit.settle_jit` is the compiled
    one). Call inside ``np.errstate``."""
    fixed_lo = np.concatenate((obs_lo, (-np.inf, h_hi)))
    fixed_hi = np.concatenate((obs_hi, (h_lo, np.inf)))
    while True:
        lo, hi = merge_intervals(
            np.concatenate((fixed_lo, st.left, extra_lo)),
            np.concatenate((fixed_hi, st.right, extra_hi)),
        )
        k = int(np.searchsorted(lo, target, side="left")) - 1
        if k >= 0 and target < hi[k]:
            # outer steering intervals inside the component holding alpha_star: exact
            rows = np.flatnonzero(~st.exact & (st.left < hi[k]) & (st.right > lo[k]))
            if rows.size:
                st.refine(rows)
                continue
        return lo, hi


def _rate_violations(problem: TrajectoryProblem, alpha: float, jit: Any) -> np.ndarray:
    """Rate samples where ``|u2(alpha)|`` exceeds the limit (relative ``_RATE_RTOL``)."""
    if jit is None:
        return problem.rate_values(alpha) > _RATE_RTOL * problem.rate_limit
    return jit.rate_violations_jit(
        problem.rate_base, problem.rate_dir, float(alpha), float(problem.v1),
        float(problem.vehicle.wheelbase), problem.rate_limit, _RATE_RTOL,
    )


class _RateState:
    """What the steering-rate loop of one solve has done (for ``details``)."""

    __slots__ = ("done", "bracketed", "unsettled")

    def __init__(self) -> None:
        self.done: np.ndarray | None = None  # rate samples with exact forbidden sets
        self.bracketed = 0
        self.unsettled = False  # the loop hit its step cap (never seen; a guard)


def _with_rate(
    problem: TrajectoryProblem,
    st: _Steering,
    rate: _RateState,
    obs_lo: FloatArray,
    obs_hi: FloatArray,
    h_lo: float,
    h_hi: float,
    lo: FloatArray,
    hi: FloatArray,
    prefer: str,
) -> tuple[FloatArray, FloatArray, float | None, str]:
    """The nearest point of the merged set ``(lo, hi)`` that meets every steering-rate sample:
    the exact sets of the samples violated at the current answer are added lazily (a
    superset's nearest point that meets every sample is the optimum), and the set merged
    and settled again. Returns ``(lo, hi, alpha, side)``. Call inside ``np.errstate``."""
    target = problem.alpha_star
    n_rate = problem.n_rate
    rate_lo: list[FloatArray] = []
    rate_hi: list[FloatArray] = []
    while True:
        # the nearest point of the set without the rate samples not yet exact
        alpha, side = nearest_feasible(lo, hi, target, prefer)
        if alpha is None or n_rate == 0:
            return lo, hi, alpha, side
        viol = _rate_violations(problem, alpha, st.jit)
        if not viol.any():
            return lo, hi, alpha, side
        if rate.done is None:
            rate.done = np.zeros(n_rate, dtype=bool)
        new = viol & ~rate.done
        if new.any():
            a, b = rate_intervals(problem, np.flatnonzero(new), (h_lo, h_hi))
            rate.done |= new
        else:  # a computed set missed this point (rounding): bracket it
            if rate.bracketed >= _MAX_BRACKETS:
                rate.unsettled = True
                return lo, hi, alpha, side
            j = int(np.flatnonzero(viol)[0])
            a, b = (np.array([v]) for v in rate_interval_at(problem, j, alpha))
            rate.bracketed += 1
        rate_lo.append(a)
        rate_hi.append(b)
        extra_lo, extra_hi = np.concatenate(rate_lo), np.concatenate(rate_hi)
        if st.jit is not None:
            lo, hi = st.jit.settle_jit(
                obs_lo, obs_hi, h_lo, h_hi, st.b1, st.d1, st.kk, st.c2, st.e2, st.left,
                st.right, st.exact, extra_lo, extra_hi, target, _NEWTON_STEPS,
            )
        else:
            lo, hi = _settle(st, obs_lo, obs_hi, h_lo, h_hi, extra_lo, extra_hi, target)


_NO_RATE = _RateState()  # the rate loop did not run (never written to)


class IntervalSolver:
    """The closed-form interval method (see the module docstring); no optional dependency."""

    name = "interval"
    exact = True
    handles_moving_obstacles = True
    has_lower_bound = True
    required_modules: tuple[str, ...] = ()
    default_options: Mapping[str, Any] = {**COMMON_OPTIONS, "kernel": "auto"}

    def is_available(self) -> bool:
        """Always true (numpy only)."""
        return True

    def solve(
        self, problem: TrajectoryProblem, *, options: Mapping[str, Any] | None = None
    ) -> SolverResult:
        """Feasible ``alpha`` nearest ``alpha_star``; ``INFEASIBLE`` when there is none."""
        opts = check_options(self.name, self.default_options, options)
        if problem.free_coefficients != 1:
            raise InvalidParameterError(
                "solver 'interval' is the paper's one-parameter closed form and needs "
                f"free_coefficients = 1, got free_coefficients = {problem.free_coefficients}; "
                "use 'ipopt' or 'socp' for p > 1"
            )
        kernel = _kernel_name(opts["kernel"])
        start = time.perf_counter()
        target = problem.alpha_star
        prefer = opts["prefer"] or "low"
        st = _Steering(problem, kernel)
        rate = _NO_RATE  # replaced by a fresh state when the rate loop runs
        if st.jit is not None:
            # obstacles, heading, steering, the merge, the nearest point and the rate check at
            # it: one compiled call; the rate samples' sets only when the check fails
            obs_lo, obs_hi, h_lo, h_hi, lo, hi, alpha, code, rate_ok = st.jit.front_jit(
                problem, st, _SCAN_FLAT, PARABOLIC_STEPS, SINGULAR, GRAZE_TOL, _NEWTON_STEPS,
                prefer == "low", _TIE_RTOL, _RATE_RTOL,
            )
            side = _SIDES[code]
            if code < 0:
                alpha = None
            elif not rate_ok:
                rate = _RateState()
                with np.errstate(**IGNORE):
                    lo, hi, alpha, side = _with_rate(
                        problem, st, rate, obs_lo, obs_hi, h_lo, h_hi, lo, hi, prefer
                    )
        else:
            rate = _RateState()
            with np.errstate(**IGNORE):
                obs_lo, obs_hi = _obstacle_intervals(problem, kernel)
                h_lo, h_hi = _heading_range(problem, kernel)
                st.outer((h_lo, h_hi))
                lo, hi = _settle(st, obs_lo, obs_hi, h_lo, h_hi, _NO_EXTRA, _NO_EXTRA, target)
                lo, hi, alpha, side = _with_rate(
                    problem, st, rate, obs_lo, obs_hi, h_lo, h_hi, lo, hi, prefer
                )
        n_rate, rate_done, n_bracketed, unsettled = (
            problem.n_rate, rate.done, rate.bracketed, rate.unsettled
        )
        elapsed = time.perf_counter() - start
        details = {
            "side": side,
            "kernel": kernel,
            "alpha_star": target,
            "obstacle_intervals": _pairs(obs_lo, obs_hi),
            "forbidden": _pairs(lo, hi),
        }
        if n_rate:
            details["rate_samples_exact"] = 0 if rate_done is None else int(rate_done.sum())
            details["rate_bracketed"] = n_bracketed
        if unsettled:
            return make_result(
                problem,
                self.name,
                SolverStatus.INACCURATE,
                alpha,
                solve_time_s=elapsed,
                message="steering-rate sets did not settle (rounding); answer not trusted",
                details=details,
            )
        if alpha is None:
            return make_result(
                problem,
                self.name,
                SolverStatus.INFEASIBLE,
                None,
                solve_time_s=elapsed,
                message="the forbidden intervals cover every alpha",
                details=details,
            )
        message = "alpha_star feasible" if side == "free" else f"nearest end ({side} side)"
        if not math.isfinite(alpha):  # never (the ends taken are finite): make_result's rule
            return make_result(
                problem, self.name, SolverStatus.OPTIMAL, alpha, solve_time_s=elapsed,
                message=message, details=details,
            )
        # what make_result gives for a finite p = 1 answer, without its conversions
        objective = problem.objective(alpha)
        return SolverResult(
            status=SolverStatus.OPTIMAL,
            solver=self.name,
            alpha=alpha,
            a6=problem.family.a6_from_alpha(alpha),
            objective=objective,
            lower_bound=objective,
            solve_time_s=elapsed,
            message=message,
            details=details,
        )
