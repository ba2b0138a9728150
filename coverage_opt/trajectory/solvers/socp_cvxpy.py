"""``socp``: a convex relaxation (lower bound) and a convex restriction (feasible answer).

This module is the ``p = 1`` formulation; problems with ``p > 1`` free coefficients go to
:mod:`.socp_multi` (the same two problems with the lifted PSD cone). The steering-rate rows
(when the vehicle has a limit) enter only the restriction, linearised in a trust region and
checked exactly (:mod:`.rate_scp`), after the answer without them is found: when that answer
already meets the rate, nothing changes.

Both are cvxpy problems solved by Clarabel, written with cvxpy ``Parameter`` objects so that
they are DPP: each is canonicalised **once per problem shape** (the first solve of a shape) and
re-solved with new parameter values at every re-plan (inactive obstacle rows keep the shape
fixed).

**Variable and scaling.** The variable is ``x = (alpha - c) / s``: ``[c - s, c + s]`` is the
intersection of two ``alpha`` ranges implied by the sampled constraints, the heading guard
``|F'| <= hb`` (exact, linear) and its consequence for steering, ``|F''| <= k (1 + hb^2)^(3/2)``.
The feasible set therefore lies in ``|x| <= 1`` whatever the leg length (a last re-plan over
0.5 mm has ``q2 ~ 5e8`` and an ``alpha`` range of ``1e-4``; a 10 m leg ``q2 ~ 1e-4`` and
``1e3``). Without steering samples ``c = 0`` and ``s = 64 max(1, rho) + |alpha_star|``. The
index is measured in units of ``max(1, |J_min|)``, ``J_min = J(alpha_star)``: it becomes
``kappa (x - x_star)^2`` up to a constant, ``kappa = q2 s^2 / max(1, |J_min|)``, so Clarabel's
gap tolerance means what the ``OPTIMAL`` test below means. Every constraint row is divided by
its largest coefficient. The affine change of variable maps the lifted set ``T >= alpha^2``
onto ``t >= x^2``, so the relaxation is the same as in ``alpha``; only its conditioning changes.

**Backend calls.** Every Clarabel call is a *fresh* Clarabel solver (cvxpy ``warm_start=False``;
the DPP canonicalisation stays cached). cvxpy's default ``warm_start=True`` re-uses the cached
Clarabel object through ``DefaultSolver.update``, which keeps the Ruiz equilibration computed
for the *first* problem of that shape; re-plan data of other magnitudes were then solved with a
stale scaling, which made Clarabel stop "AlmostSolved"/"InsufficientProgress"/"MaxIterations" on
a quarter of the closed-loop re-plans of ``patrol-small`` (docs/solvers.md). Clarabel's own
tolerances are left at their defaults (``1e-8``); options ``max_iter`` and ``time_limit`` (a
budget [s] for the whole solve, shared by all its Clarabel calls) are passed through.

**(a) Relaxation.** Lift ``t >= x^2`` (a second-order cone). Every clearance sample
``g2 alpha^2 + g1 alpha + g0 >= 0`` becomes linear in ``(x, t)`` (``g2 >= 0``, so the lifted set
contains the true one), the heading guard is linear already, the index becomes linear in
``(x, t)``. The steering constraint is *dropped*: its feasible set in ``alpha`` is not convex
(nor is any useful convex superset available), and dropping a constraint keeps a relaxation.
Solved to ``OPTIMAL``, its optimum is a **lower bound** on the optimal index over the sampled
problem (``lower_bound``, never below the unconstrained minimum); its ``alpha``
(``details["relaxation_alpha"]``) may be infeasible. Natively ``infeasible`` is a proof of
infeasibility. Any other outcome (inaccurate, iteration/time limit, error) proves nothing:
``lower_bound`` is then ``None`` (``details["lower_bound_proven"] = False``) and the
restriction still runs, with the side rule below that needs no relaxation point.

**(b) Restriction.** For each obstacle pick the side the relaxation indicates. If the relaxation
is tight (``t = x^2``: its ``alpha_r`` is a real member), that is the sign of the lateral offset
``Dy0 + alpha_r d`` at the window sample of largest half chord ``w`` (the x-wise closest
approach). If it is not tight (or was not solved), ``alpha_r`` is not meaningful (e.g. a
symmetric obstacle: every ``x`` with ``x^2 <= t`` is optimal), and the side is the one of
``alpha_star`` relative to the middle of the obstacle's sampled forbidden interval. Exact ties
go to option ``prefer`` (default ``"low"``, the +y side). Each clearance sample then becomes
the half-space ``e >= w`` or ``e <= -w`` (linear in ``alpha``; rows with ``d = 0`` do not
depend on ``alpha`` and are dropped when they hold); the steering constraint is replaced by its
tangent (inner) linearisation at a point ``u0 = F'``:
``k (1 + u^2)^(3/2) >= k [(1 + u0^2)^(3/2) + 3 u0 sqrt(1 + u0^2)(u - u0)] >= |F''|``.
Both are restrictions, so the convex QP's optimum is feasible for the sampled problem and an
upper bound. **Every restriction answer is checked** against the sampled constraints
(:meth:`TrajectoryProblem.is_sample_feasible`, relative tolerance option
``feasibility_rtol``, default ``1e-7`` as ``ipopt``): an answer that fails is never returned
as a success, and a Clarabel "AlmostSolved" (``optimal_inaccurate``) answer that passes is
used (``details["attempts"]`` records it). Linearisation points, tried in order until the
restriction gives a checked answer: the warm start (previous plan's ``a6``, if given), the
relaxation's ``alpha``, ``alpha_star``; then the sides are flipped one obstacle at a time.
While steering rows are active, up to three convex-concave steps re-linearise at the answer
(each keeps it feasible, so the index never increases).

Reported: ``alpha`` of the restriction, ``objective`` (upper bound), ``lower_bound``
(relaxation, when proven), ``details["gap"]``. Status ``OPTIMAL`` when the bound is proven and
the gap closes (``<= 1e-7 * max(1, |objective|)``), else ``FEASIBLE``. Without a checked answer:
``INFEASIBLE`` (relaxation proof: ``details["proven"] = True``; restriction infeasible for
every side choice tried: ``proven = False``), or the backend's failure (``INACCURATE``,
``LIMIT``, ``ERROR``) when an attempt did not end in a definite answer; never an unchecked
``alpha`` with an ``ok`` status.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from coverage_opt.errors import InvalidParameterError
from coverage_opt.trajectory.problem import TrajectoryProblem
from coverage_opt.trajectory.result import SolverResult, SolverStatus
from coverage_opt.trajectory.solvers.base import (
    COMMON_OPTIONS,
    check_options,
    make_result,
    modules_available,
)
from coverage_opt.trajectory.solvers.rate_scp import sequential_rate
from coverage_opt.trajectory.solvers.socp_common import (
    CCP_STEPS,
    STATUS_MAP,
    clarabel_solve,
    close_restriction,
    normalise,
    rate_not_met,
)
from coverage_opt.trajectory.solvers.socp_multi import MultiCompiled, _VectorQP, solve_multi
from coverage_opt.types import FloatArray

__all__ = ["SocpSolver"]

_STATUS_MAP = STATUS_MAP
_CCP_STEPS = CCP_STEPS
_normalise = normalise


class _Compiled:
    """The two DPP problems of one shape (variable ``x``, index in ``max(1, |J_min|)`` units)."""

    def __init__(self, rows: int, n_lin: int, n_steer: int) -> None:
        import cvxpy as cp

        self.x = cp.Variable(name="x")
        self.t = cp.Variable(name="t")
        self.kt = cp.Parameter(nonneg=True, name="kt")  # kappa
        self.c1 = cp.Parameter(name="c1")  # -2 kappa x_star
        self.g2 = cp.Parameter(rows, name="g2")
        self.g1 = cp.Parameter(rows, name="g1")
        self.g0 = cp.Parameter(rows, name="g0")
        self.ha = cp.Parameter(n_lin, name="ha")
        self.hb = cp.Parameter(n_lin, name="hb")
        relax_cons = [
            cp.square(self.x) <= self.t,
            cp.multiply(self.g2, self.t) + cp.multiply(self.g1, self.x) + self.g0 >= 0,
            cp.multiply(self.ha, self.x) <= self.hb,
        ]
        self.relax = cp.Problem(cp.Minimize(self.kt * self.t + self.c1 * self.x), relax_cons)
        self.relax_cons = relax_cons
        n_rows = rows + 2 * n_steer + n_lin
        self.y = cp.Variable(name="y")
        self.ra = cp.Parameter(n_rows, name="ra")
        self.rb = cp.Parameter(n_rows, name="rb")
        self.restrict = cp.Problem(
            cp.Minimize(self.kt * cp.square(self.y) + self.c1 * self.y),
            [cp.multiply(self.ra, self.y) <= self.rb],
        )
        # canonicalise both now (DPP: once per shape), so that the first solve of a shape
        # does not pay for it and build_time_s says what it costs
        self.kt.value = 1.0
        self.c1.value = 0.0
        for p in (self.g2, self.g1, self.ha, self.ra):
            p.value = np.zeros(p.shape)
        for p in (self.g0, self.hb, self.rb):
            p.value = np.ones(p.shape)
        self.relax.get_problem_data(cp.CLARABEL)
        self.restrict.get_problem_data(cp.CLARABEL)


class _LinearQP:
    """``min kt y^2 + c1 y`` subject to ``ra y <= rb`` with ``n_rows`` rows (DPP): the
    restriction with the steering-rate and trust-region rows appended."""

    def __init__(self, n_rows: int) -> None:
        import cvxpy as cp

        self.y = cp.Variable(name="y")
        self.kt = cp.Parameter(nonneg=True, name="kt")
        self.c1 = cp.Parameter(name="c1")
        self.ra = cp.Parameter(n_rows, name="ra")
        self.rb = cp.Parameter(n_rows, name="rb")
        self.problem = cp.Problem(
            cp.Minimize(self.kt * cp.square(self.y) + self.c1 * self.y),
            [cp.multiply(self.ra, self.y) <= self.rb],
        )
        self.kt.value, self.c1.value = 1.0, 0.0
        self.ra.value, self.rb.value = np.zeros(n_rows), np.ones(n_rows)
        self.problem.get_problem_data(cp.CLARABEL)


class SocpSolver:
    """cvxpy + Clarabel relaxation/restriction adapter (see the module docstring)."""

    name = "socp"
    exact = False
    handles_moving_obstacles = True
    has_lower_bound = True
    required_modules: tuple[str, ...] = ("cvxpy", "clarabel")
    default_options: Mapping[str, Any] = {
        **COMMON_OPTIONS,
        "flip_sides": True,
        "max_iter": 200,
        "time_limit": None,
        "feasibility_rtol": 1e-7,
    }

    def __init__(self) -> None:
        self._cache: dict[tuple[int, int, int], _Compiled] = {}
        self._qp_cache: dict[int, _LinearQP] = {}
        self._multi_cache: dict[tuple[Any, ...], MultiCompiled] = {}
        self._vector_cache: dict[tuple[int, int], _VectorQP] = {}

    def _vector_qp(self, n_rows: int, p: int) -> _VectorQP:
        qp = self._vector_cache.get((n_rows, p))
        if qp is None:
            qp = _VectorQP(n_rows, p)
            self._vector_cache[(n_rows, p)] = qp
        return qp

    def is_available(self) -> bool:
        """Whether cvxpy and clarabel can be found."""
        return modules_available(self.required_modules)

    def prepare(self, shape: tuple[int, int, int], *, rate: bool = True) -> float:
        """Import the backend and canonicalise the problems of ``shape`` now; time taken [s].

        A re-planning loop can call it before its clock starts, so that neither the cvxpy
        import nor the first canonicalisation of a shape lands inside a sampling period.
        ``rate``: also the restriction with steering-rate rows (``n_steer + 2`` samples).
        """
        t0 = time.perf_counter()
        self._compiled(shape)
        if rate:
            n_obs, n_samp, n_steer = shape
            self._rate_qp(n_obs * n_samp + 4 * n_steer + 2 * (n_steer + 2) + 2)
        return time.perf_counter() - t0

    def _compiled(self, shape: tuple[int, int, int]) -> _Compiled:
        comp = self._cache.get(shape)
        if comp is None:
            n_obs, n_samp, n_steer = shape
            comp = _Compiled(n_obs * n_samp, 2 * n_steer, n_steer)
            self._cache[shape] = comp
        return comp

    # ------------------------------------------------------------------ backend calls
    @staticmethod
    def _solve(prob, settings: Mapping[str, Any], deadline: float) -> tuple[SolverStatus, str, int]:
        """One Clarabel call on a **fresh** Clarabel solver (see the module docstring)."""
        return clarabel_solve(prob, settings, deadline)

    # ------------------------------------------------------------------ translation
    @staticmethod
    def _frame(problem: TrajectoryProblem) -> tuple[float, float]:
        """``(c, s)`` of the variable ``x = (alpha - c) / s`` (see the module docstring)."""

        def box(base: FloatArray, slope: FloatArray, bound: FloatArray | float):
            # alpha range of |base + alpha slope| <= bound at every sample with slope != 0
            ok = slope != 0.0
            if not ok.any():
                return -math.inf, math.inf
            bnd = np.broadcast_to(bound, base.shape)[ok]
            with np.errstate(over="ignore"):
                up = (bnd - base[ok]) / slope[ok]
                dn = (-bnd - base[ok]) / slope[ok]
            return float(np.max(np.minimum(up, dn))), float(np.min(np.maximum(up, dn)))

        if problem.n_steer:
            hb = problem.heading_bound
            lo, hi = box(problem.slope_base, problem.slope_dir, hb)
            # |F'| <= hb implies |F''| <= k (1 + hb^2)^(3/2): a necessary steering condition,
            # so this box contains the feasible set too (tight on short legs)
            lo2, hi2 = box(
                problem.curv_base, problem.curv_dir, problem.steer_bound * (1.0 + hb * hb) ** 1.5
            )
            lo, hi = max(lo, lo2), min(hi, hi2)
            if math.isfinite(lo) and math.isfinite(hi) and hi > lo:
                c = 0.5 * (lo + hi)
                return c, max(0.5 * (hi - lo), 1e-12 * max(1.0, abs(c)))
        rho = float(np.max(problem.margin)) if problem.n_obstacles else 1.0
        return 0.0, 64.0 * max(1.0, rho) + abs(problem.alpha_star)

    @staticmethod
    def _clearance_rows(
        problem: TrajectoryProblem, c: float, s: float
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Normalised ``(G2, G1, G0)`` of ``g(c + s x) >= 0`` (``x^2`` lifted to ``t``)."""
        d = problem.lateral1
        e_c = problem.lateral0 + c * d
        w = problem.half_width
        free = d == 0.0  # rows that do not depend on alpha (leg ends, inactive): as stated
        g2 = np.where(free, 0.0, (s * d) ** 2)
        g1 = np.where(free, 0.0, 2.0 * s * d * e_c)
        g0 = np.where(free, problem.g0, e_c * e_c - w * w)
        norm = np.maximum(np.maximum(np.abs(g2), np.abs(g1)), np.maximum(np.abs(g0), 1e-300))
        return (g2 / norm).ravel(), (g1 / norm).ravel(), (g0 / norm).ravel()

    @staticmethod
    def _heading_rows(
        problem: TrajectoryProblem, c: float, s: float
    ) -> tuple[FloatArray, FloatArray]:
        d1 = problem.slope_dir
        u_c = problem.slope_base + d1 * c
        hb = problem.heading_bound
        return _normalise(np.concatenate([d1 * s, -d1 * s]), np.concatenate([hb - u_c, hb + u_c]))

    @staticmethod
    def _steer_rows(
        problem: TrajectoryProblem, c: float, s: float, alpha_lin: float
    ) -> tuple[FloatArray, FloatArray]:
        b1, d1 = problem.slope_base, problem.slope_dir
        b2, d2 = problem.curv_base, problem.curv_dir
        k = problem.steer_bound
        u0 = b1 + d1 * alpha_lin
        root = np.sqrt(1.0 + u0 * u0)
        val = root**3
        slope = 3.0 * u0 * root
        # k [val + slope (F'(alpha) - u0)] >= +-F''(alpha), alpha = c + s x
        u_c = b1 + d1 * c
        curv_c = b2 + d2 * c
        tangent_c = k * (val + slope * (u_c - u0))
        kd = k * slope * d1
        a = np.concatenate([d2 - kd, -d2 - kd]) * s
        b = np.concatenate([tangent_c - curv_c, tangent_c + curv_c])
        return _normalise(a, b)

    @staticmethod
    def _side_rows(
        problem: TrajectoryProblem, c: float, s: float, sides: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        sig = sides[:, None]
        d = problem.lateral1
        a = -sig * d * s
        b = sig * (problem.lateral0 + c * d) - problem.half_width
        # rows independent of alpha: drop the ones that hold (their side is immaterial);
        # a violated one keeps the restriction infeasible (0 <= -1)
        free = d == 0.0
        a = np.where(free, 0.0, a)
        b = np.where(free, np.where(problem.g0 >= 0.0, 1.0, -1.0), b)
        return _normalise(a.ravel(), b.ravel())

    @staticmethod
    def _sides(problem: TrajectoryProblem, alpha_r: float, tight: bool, prefer: str) -> FloatArray:
        """+1: pass on the +y side (alpha below the obstacle's interval), -1: the -y side."""
        n = problem.n_obstacles
        if n == 0:
            return np.empty(0)
        default = 1.0 if prefer == "low" else -1.0
        rows = np.arange(n)
        # midpoint rule: alpha_star below the middle of the sampled forbidden interval -> +y
        mag = -problem.lateral1
        ok = problem.active & (mag > 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            am = np.where(ok, (problem.lateral0 - problem.half_width) / mag, np.inf)
            ap = np.where(ok, (problem.lateral0 + problem.half_width) / mag, -np.inf)
        lo, hi = am.min(axis=1), ap.max(axis=1)
        with np.errstate(invalid="ignore"):  # inactive rows: inf + -inf
            mid = 0.5 * (lo + hi)
            off = problem.alpha_star - mid
            width = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
        mid_side = np.where(np.abs(off) <= 1e-9 * np.maximum(1.0, width), default, -np.sign(off))
        if not tight:
            return mid_side
        # a tight relaxation (t = x^2) is a real point: its lateral offset at the x-wise closest
        # approach says where it passes; ties fall back to the midpoint rule
        j = np.argmax(np.where(problem.active, problem.half_width, -1.0), axis=1)
        e = problem.lateral0[rows, j] + alpha_r * problem.lateral1[rows, j]
        tie = np.abs(e) <= 1e-6 * np.maximum(1e-3, problem.half_width[rows, j])
        return np.where(tie, mid_side, np.sign(e))

    @staticmethod
    def _dual_bound(comp: _Compiled) -> float | None:
        """Weak-duality bound on the scaled relaxation ``min kt t + c1 x`` from its multipliers.

        For any ``lam, mu >= 0`` (clearance rows ``G2 t + G1 x + G0 >= 0``, heading rows
        ``ha x <= hb``) minimising the Lagrangian over the cone ``t >= x^2`` gives
        ``-B^2 / (4 A) - lam.G0 - mu.hb`` with ``A = kt - lam.G2 > 0``,
        ``B = c1 - lam.G1 + mu.ha``: a bound that does not rely on the interior-point
        primal value (which lies *above* the optimum by up to the gap tolerance). ``None``
        when the multipliers are missing or ``A <= 0``.
        """
        lam = comp.relax_cons[1].dual_value
        mu = comp.relax_cons[2].dual_value
        if lam is None or mu is None:
            return None
        lam = np.maximum(np.asarray(lam, dtype=float).ravel(), 0.0)
        mu = np.maximum(np.asarray(mu, dtype=float).ravel(), 0.0)
        if not (np.all(np.isfinite(lam)) and np.all(np.isfinite(mu))):
            return None
        kt, c1 = float(np.asarray(comp.kt.value)), float(np.asarray(comp.c1.value))
        a = kt - float(lam @ comp.g2.value)
        if not a > 0.0:
            return None
        b = c1 - float(lam @ comp.g1.value) + float(mu @ comp.ha.value)
        bound = -b * b / (4.0 * a) - float(lam @ comp.g0.value) - float(mu @ comp.hb.value)
        return bound if math.isfinite(bound) else None

    @staticmethod
    def _check_options(opts: Mapping[str, Any]) -> None:
        mi = opts["max_iter"]
        if isinstance(mi, bool) or not isinstance(mi, int) or mi < 1:
            raise InvalidParameterError(f"option 'max_iter' must be an integer >= 1, got {mi!r}")
        tl = opts["time_limit"]
        if tl is not None and not (
            isinstance(tl, int | float)
            and not isinstance(tl, bool)
            and math.isfinite(tl)
            and tl > 0
        ):
            raise InvalidParameterError(
                f"option 'time_limit' must be None or a finite number > 0 [s], got {tl!r}"
            )
        rt = opts["feasibility_rtol"]
        if not (isinstance(rt, int | float) and not isinstance(rt, bool) and 0.0 <= rt < 1e-3):
            raise InvalidParameterError(
                f"option 'feasibility_rtol' must be a number in [0, 1e-3), got {rt!r}"
            )

    # ------------------------------------------------------------------ solve
    def solve(
        self, problem: TrajectoryProblem, *, options: Mapping[str, Any] | None = None
    ) -> SolverResult:
        """Relaxation (lower bound) then restriction (feasible answer); never raises."""
        opts = check_options(self.name, self.default_options, options)
        self._check_options(opts)
        if problem.free_coefficients > 1:
            return solve_multi(self, problem, opts)
        prefer = opts["prefer"] or "low"
        settings = {"max_iter": int(opts["max_iter"])}
        rtol = float(opts["feasibility_rtol"])
        t0 = time.perf_counter()
        n_obs, _, n_steer = problem.shape
        build_time = 0.0
        comp = self._cache.get(problem.shape)
        if comp is None:
            comp = self._compiled(problem.shape)
            build_time = time.perf_counter() - t0
        t1 = time.perf_counter()
        deadline = math.inf if opts["time_limit"] is None else t1 + float(opts["time_limit"])
        c, s = self._frame(problem)
        x_star = (problem.alpha_star - c) / s
        j_min = problem.objective(problem.alpha_star)
        # objective in units of max(1, |J_min|): Clarabel's gap tolerances then match the
        # OPTIMAL test (gap <= 1e-7 max(1, |J|)) whatever q2 s^2 is
        j_unit = max(1.0, abs(j_min))
        kappa = problem.q2 * s * s / j_unit
        iterations = 0
        n_inaccurate = 0

        def finish(status, alpha, message, lower=None):
            details["backend_inaccurate"] = n_inaccurate
            return make_result(
                problem,
                self.name,
                status,
                alpha,
                lower_bound=lower,
                solve_time_s=time.perf_counter() - t1,
                build_time_s=build_time,
                iterations=iterations,
                message=message,
                details=details,
            )

        details: dict[str, Any] = {
            "relaxation_status": "not run",
            "proven": True,
            "lower_bound_proven": False,
            "variable": {"center": c, "scale": s},
        }
        # a violated clearance sample that does not depend on alpha (d = 0: the obstacle
        # covers the leg's start or goal) is a proof by itself; a constant row 0 >= 1 also
        # makes Clarabel stop with "InsufficientProgress" instead of a certificate
        stuck = (problem.lateral1 == 0.0) & problem.active & (problem.g0 < 0.0)
        if stuck.any():
            i = int(np.argwhere(stuck)[0, 0])
            return finish(
                SolverStatus.INFEASIBLE,
                None,
                f"obstacle {i} violates an alpha-independent clearance sample (it covers the "
                "leg's start or goal): proof",
            )

        # ---- (a) relaxation
        comp.kt.value = kappa
        comp.c1.value = -2.0 * kappa * x_star
        comp.g2.value, comp.g1.value, comp.g0.value = self._clearance_rows(problem, c, s)
        ha, hb = self._heading_rows(problem, c, s)
        comp.ha.value, comp.hb.value = ha, hb
        r_status, r_native, it = self._solve(comp.relax, settings, deadline)
        iterations += it
        n_inaccurate += r_native.endswith("_inaccurate")
        details["relaxation_status"] = r_native
        if r_native == "infeasible":
            return finish(
                SolverStatus.INFEASIBLE,
                None,
                "relaxation: infeasible (the relaxation is infeasible: proof)",
            )
        lower: float | None = None
        alpha_r, tight = problem.alpha_star, False
        x_v, t_v = comp.x.value, comp.t.value
        if (
            r_status in (SolverStatus.OPTIMAL, SolverStatus.INACCURATE)
            and x_v is not None
            and t_v is not None
            and math.isfinite(float(x_v))
            and math.isfinite(float(t_v))
        ):
            x_r, t_r = float(x_v), float(t_v)
            alpha_r = c + s * x_r
            tight = t_r - x_r * x_r <= 1e-6 * max(1.0, t_r)
            details["relaxation_alpha"] = alpha_r
            details["relaxation_tight"] = tight
            details["relaxation_objective"] = j_min + j_unit * kappa * (
                t_r - 2.0 * x_star * x_r + x_star * x_star
            )
            dual = self._dual_bound(comp) if r_status is SolverStatus.OPTIMAL else None
            if dual is not None:
                lower = max(j_min, j_min + j_unit * (dual + kappa * x_star * x_star))
                details["lower_bound_proven"] = True

        # ---- (b) restriction
        sides = self._sides(problem, alpha_r, tight, prefer)
        lin_points = [(alpha_r, "tangent at relaxation alpha")]
        if opts["warm_a6"] is not None:
            lin_points.insert(0, (problem.alpha_from_a6(opts["warm_a6"]), "tangent at warm start"))
        lin_points.append((problem.alpha_star, "tangent at alpha_star"))
        attempts: list[tuple[FloatArray, float, str]] = [
            (sides, a_lin, f"relaxation sides, {label}") for a_lin, label in lin_points
        ]
        n_primary = len(attempts)
        if opts["flip_sides"]:
            for i in range(n_obs):
                if problem.window_active[i]:
                    flipped = sides.copy()
                    flipped[i] = -flipped[i]
                    attempts.append((flipped, alpha_r, f"side of obstacle {i} flipped"))
        best: tuple[float, FloatArray, str] | None = None
        best_alpha = math.nan
        tried: list[dict[str, Any]] = []
        failure: tuple[SolverStatus, float | None, str] | None = None
        for k_try, (sd, a_lin, label) in enumerate(attempts):
            status, native, alpha, it, note = self._restrict(
                comp, problem, c, s, sd, a_lin, settings, deadline, rtol
            )
            iterations += it
            n_inaccurate += native.endswith("_inaccurate")
            tried.append({"attempt": label, "status": native, "result": note})
            if status is SolverStatus.OPTIMAL and alpha is not None:
                obj = problem.objective(alpha)
                if best is None or obj < best[0]:
                    best = (obj, sd, label)
                    best_alpha = alpha
                if k_try < n_primary:
                    break  # the relaxation's side choice worked: no flips needed
            elif status is not SolverStatus.INFEASIBLE and failure is None:
                failure = (status, alpha, f"{label}: {note}")
            if status is SolverStatus.LIMIT:
                break  # time budget spent
        details["attempts"] = tried
        if best is None:
            details["proven"] = False
            if failure is None:
                return finish(
                    SolverStatus.INFEASIBLE,
                    None,
                    "restriction infeasible for every side choice tried (not a proof)",
                    lower,
                )
            f_status, f_alpha, f_msg = failure
            return finish(f_status, f_alpha, f"restriction: {f_msg}", lower)
        # convex-concave steps: re-linearise the steering tangent at the answer (each step
        # keeps the current point feasible, so the index never increases)
        obj, sd, label = best
        for _ in range(_CCP_STEPS):
            if not (
                n_steer
                and np.any(problem.steering_values(best_alpha) > -1e-6 * problem.steer_bound)
            ):
                break
            status, _, alpha2, it, _ = self._restrict(
                comp, problem, c, s, sd, best_alpha, settings, deadline, rtol
            )
            iterations += it
            if status is not SolverStatus.OPTIMAL or alpha2 is None:
                break
            obj2 = problem.objective(alpha2)
            if not obj2 < obj - 1e-12 * max(1.0, abs(obj)):
                break
            best_alpha, obj = alpha2, obj2
            label += " + re-linearised"
        if problem.n_rate and not problem.is_sample_feasible(best_alpha, rtol=rtol):
            # steering rate: linearised in a trust region around the answer, every answer
            # checked exactly (rate_scp); the relaxation (no rate rows) stays a lower bound
            warm = None if opts["warm_a6"] is None else problem.alpha_from_a6(opts["warm_a6"])
            found, trials = self._rate_phase(
                problem, c, s, sd, best_alpha, settings, deadline, rtol, kappa, x_star, warm
            )
            details["rate_trials"] = trials
            iterations += sum(t.get("iterations", 0) for t in trials)
            if found is None:
                return rate_not_met(finish, details, sd, lower)
            best_alpha, obj = found, problem.objective(found)
            label += " + steering rate (trust region)"
        return close_restriction(
            finish,
            details,
            sides=sd,
            label=label,
            alpha=best_alpha,
            objective=obj,
            lower=lower,
            relaxation_status=r_native,
        )

    def _rate_qp(self, n_rows: int) -> _LinearQP:
        qp = self._qp_cache.get(n_rows)
        if qp is None:
            qp = _LinearQP(n_rows)
            self._qp_cache[n_rows] = qp
        return qp

    def _rate_phase(
        self, problem, c, s, sides, start, settings, deadline, rtol, kappa, x_star, warm=None
    ):
        """Steering rate by :func:`~.rate_scp.sequential_rate` on the restriction with the
        given sides, from ``start``, then ``alpha_star`` and the warm start (a tracking
        objective's minimiser is the plan being driven, which met the rate); returns
        ``(alpha or None, trials)``."""
        a_c, b_c = self._side_rows(problem, c, s, sides)
        a_h, b_h = self._heading_rows(problem, c, s)
        n_extra = 2 * problem.n_rate + 2
        qp = self._rate_qp(a_c.size + 2 * problem.n_steer + a_h.size + n_extra)
        qp.kt.value = kappa
        qp.c1.value = -2.0 * kappa * x_star
        calls: list[dict[str, Any]] = []

        def solve_with(a_rows, b_rows, a_lin):
            if problem.n_steer:
                a_s, b_s = self._steer_rows(problem, c, s, float(a_lin[0]))
            else:
                a_s, b_s = np.empty(0), np.empty(0)
            # extra rows A alpha <= b with alpha = c + s x: (A s) x <= b - A c
            a_x, b_x = _normalise(a_rows[:, 0] * s, b_rows - a_rows[:, 0] * c)
            qp.ra.value = np.concatenate([a_c, a_s, a_h, a_x])
            qp.rb.value = np.concatenate([b_c, b_s, b_h, b_x])
            status, native, it = self._solve(qp.problem, settings, deadline)
            calls.append({"status": native, "iterations": it})
            y = qp.y.value
            if status not in (SolverStatus.OPTIMAL, SolverStatus.INACCURATE) or y is None:
                return None
            alpha = c + s * float(y)
            return np.array([alpha]) if math.isfinite(alpha) else None

        starts = [start] + [a for a in (problem.alpha_star, warm) if a is not None and a != start]
        found, trials = sequential_rate(
            problem, solve_with, np.array(starts)[:, None], np.array([0.25 * s]), rtol=rtol
        )
        for trial, call in zip(trials, calls, strict=False):
            trial.update(call)
        return (None if found is None else float(found[0])), trials

    def _restrict(self, comp, problem, c, s, sides, alpha_lin, settings, deadline, rtol):
        """One restriction solve; ``OPTIMAL`` only for an answer that passed the sample check.

        Returns ``(status, native, alpha, iterations, note)``.
        """
        a_c, b_c = self._side_rows(problem, c, s, sides)
        if problem.n_steer:
            a_s, b_s = self._steer_rows(problem, c, s, alpha_lin)
        else:
            a_s, b_s = np.empty(0), np.empty(0)
        a_h, b_h = self._heading_rows(problem, c, s)
        comp.ra.value = np.concatenate([a_c, a_s, a_h])
        comp.rb.value = np.concatenate([b_c, b_s, b_h])
        status, native, it = self._solve(comp.restrict, settings, deadline)
        if status not in (SolverStatus.OPTIMAL, SolverStatus.INACCURATE):
            return status, native, None, it, native
        y = comp.y.value
        alpha = None if y is None else c + s * float(y)
        if alpha is None or not math.isfinite(alpha):
            return SolverStatus.ERROR, native, None, it, f"{native} without a finite answer"
        if not problem.is_sample_feasible(alpha, rtol=rtol, rate=False):
            return (
                SolverStatus.INACCURATE,
                native,
                alpha,
                it,
                f"{native}, but the sampled constraints are violated beyond rtol={rtol}",
            )
        note = "optimal" if status is SolverStatus.OPTIMAL else f"{native}, sample-checked"
        return SolverStatus.OPTIMAL, native, alpha, it, note
