"""Independent verifier of a chosen ``a6`` (design B3; F2C ``path_planning_checker`` idea).

It shares **no constraint code** with the problem builder or the solvers: it does not read the
problem's windows, samples or ``g`` coefficients. From the problem it takes only the raw inputs
(chained boundary states, times, vehicle, measured obstacles), rebuilds the polynomial family,
and checks on a dense time grid of ``density x`` (all the solver's clearance samples) points over
the whole remaining horizon:

* the **true constraint (2)** on the guide point, ``|O(tau) - O_i(tau)| >= r0 + r_i``, with
  ``O`` obtained from the polynomial path through the chained-to-state map
  (:func:`coverage_opt.motion.vehicle.chained_to_state`) and ``O_i`` the constant-velocity
  prediction;
  every local minimum of the sampled distance is refined by nested grids (bracket between its
  neighbouring samples, shrunk 8x per vectorised round to 1e-11 s);
* the **sufficient rear-axle margin** the solvers use, ``|p(tau) - O_i(tau)| >= r_i + r0 + l/2``
  (ERRATA: a sufficient condition for (2)); here the closest approach is computed
  **analytically**: ``|p - O_i|^2`` is a degree-12 polynomial in ``tau`` whose minimum over the
  horizon is found from the real roots of its derivative;
* the **steering limit** ``|phi| <= phi_max`` (untightened), ``phi = atan(l z2 cos^3 theta)``,
  densely with the largest local maxima refined the same way;
* the **steering-rate limit** ``|u2| <= max_steer_rate`` (untightened; when the vehicle has
  one), with ``u2`` from the input map (15) at the dense states and ``v2 = F3 v1`` (not the
  closed form the problem rows use), the largest local maxima refined the same way.

``ok`` is the verdict the project uses: true clearance, steering and steering rate hold (to
``tol``). The
rear-axle margin is reported separately (``margin_ok``, ``min_margin``): solvers that only
sample it (``ipopt``, ``socp``) may undercut it slightly between samples while (2) still holds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import Polynomial
from numpy.typing import ArrayLike

from coverage_opt.motion.chained import PolynomialFamily
from coverage_opt.motion.vehicle import chained_to_inputs, chained_to_state
from coverage_opt.trajectory.problem import TrajectoryProblem
from coverage_opt.trajectory.result import SolverResult
from coverage_opt.types import FloatArray
from coverage_opt.validate import finite, integer_at_least

__all__ = ["Verification", "verify", "verify_result"]

_MAX_REFINE = 12
_MAX_REFINE_RATE = 4  # |u2| maxima refined (u2 is smooth)
_REFINE_POINTS = 17  # points per bracket and round: the bracket shrinks 8x per round
_REFINE_XATOL = 1e-11  # [s] final bracket width
_REFINE_ROUNDS = 40  # cap (a bracket of 1e4 s reaches 1e-11 s in 14 rounds)


@dataclass(frozen=True, slots=True)
class Verification:
    """Outcome of :func:`verify`.

    Attributes
    ----------
    ok : bool
        ``clearance_ok and steering_ok and rate_ok``.
    clearance_ok : bool
        True constraint (2) on the guide point holds (``min_clearance >= -tol``).
    margin_ok : bool
        Rear-axle sufficient margin holds (``min_margin >= -tol``).
    steering_ok : bool
        ``max_abs_phi <= phi_max + tol``.
    min_clearance : float
        ``min |O - O_i| - (r0 + r_i)`` over obstacles and the horizon [m] (``inf`` if none).
    min_margin : float
        ``min |p - O_i| - (r_i + r0 + l/2)`` [m] (``inf`` if none).
    max_abs_phi : float
        Largest ``|phi|`` along the plan [rad].
    phi_max : float
        The vehicle's limit [rad].
    clearance_by_obstacle, margin_by_obstacle : tuple of float
        Per-obstacle minima [m].
    worst_time : float or None
        Absolute time of ``min_clearance`` [s].
    n_points : int
        Dense grid size.
    alpha : float
        The checked coefficient [m] (the first one when ``p > 1``).
    message : str
        Empty when ``ok``; otherwise what failed.
    rate_ok : bool
        ``max_abs_u2 <= max_steer_rate + tol`` (true without a rate limit).
    max_abs_u2 : float
        Largest ``|u2|`` along the plan [rad/s].
    max_steer_rate : float or None
        The vehicle's rate limit [rad/s].
    coefficients : tuple of float
        All checked coefficients (``(alpha,)`` for ``p = 1``).
    """

    ok: bool
    clearance_ok: bool
    margin_ok: bool
    steering_ok: bool
    min_clearance: float
    min_margin: float
    max_abs_phi: float
    phi_max: float
    clearance_by_obstacle: tuple[float, ...]
    margin_by_obstacle: tuple[float, ...]
    worst_time: float | None
    n_points: int
    alpha: float
    message: str
    rate_ok: bool = True
    max_abs_u2: float = 0.0
    max_steer_rate: float | None = None
    coefficients: tuple[float, ...] = ()

    def to_dict(self) -> dict:
        """Plain-data form for JSON records."""
        return {
            "ok": self.ok,
            "clearance_ok": self.clearance_ok,
            "margin_ok": self.margin_ok,
            "steering_ok": self.steering_ok,
            "min_clearance": self.min_clearance,
            "min_margin": self.min_margin,
            "max_abs_phi": self.max_abs_phi,
            "phi_max": self.phi_max,
            "worst_time": self.worst_time,
            "n_points": self.n_points,
            "message": self.message,
            "rate_ok": self.rate_ok,
            "max_abs_u2": self.max_abs_u2,
            "max_steer_rate": self.max_steer_rate,
            "coefficients": list(self.coefficients),
        }


def _local_minima(values: FloatArray, limit: int) -> np.ndarray:
    """Indices of the ``limit`` smallest local minima of a sampled sequence (ends included)."""
    v = values
    if v.size < 3:
        return np.array([int(np.argmin(v))])
    is_min = np.zeros(v.size, dtype=bool)
    is_min[1:-1] = (v[1:-1] <= v[:-2]) & (v[1:-1] <= v[2:])
    is_min[0] = v[0] <= v[1]
    is_min[-1] = v[-1] <= v[-2]
    idx = np.flatnonzero(is_min)
    return idx[np.argsort(v[idx])[:limit]]


def _refined_min(
    fun, grid: FloatArray, values: FloatArray, limit: int = 0
) -> tuple[float, float]:
    """Minimum of ``fun`` near the best sampled local minima; ``(value, arg)``.

    ``fun`` maps an array of times to an array of values. Each selected local minimum ``j`` of
    the samples is bracketed by its neighbours ``[grid[j-1], grid[j+1]]`` and refined by nested
    grids: every round samples ``_REFINE_POINTS`` equispaced points in each bracket (all brackets
    in one vectorised call) and shrinks the bracket to the best point's neighbours, a factor
    ``(_REFINE_POINTS - 1) / 2`` per round, until it is narrower than ``_REFINE_XATOL``. The
    result is never above the best sample.
    """
    best_v = float(np.min(values))
    best_t = float(grid[int(np.argmin(values))])
    idx = _local_minima(values, limit or _MAX_REFINE)
    a = grid[np.maximum(idx - 1, 0)]
    b = grid[np.minimum(idx + 1, grid.size - 1)]
    keep = b > a
    a, b = a[keep], b[keep]
    frac = np.linspace(0.0, 1.0, _REFINE_POINTS)
    rows = np.arange(a.size)
    for _ in range(_REFINE_ROUNDS):
        if a.size == 0 or float(np.max(b - a)) <= _REFINE_XATOL:
            break
        t = a[:, None] + (b - a)[:, None] * frac
        v = np.asarray(fun(t.ravel()), dtype=float).reshape(t.shape)
        j = np.argmin(v, axis=1)
        vj = v[rows, j]
        k = int(np.argmin(vj))
        if vj[k] < best_v:
            best_v, best_t = float(vj[k]), float(t[k, j[k]])
        a = t[rows, np.maximum(j - 1, 0)]
        b = t[rows, np.minimum(j + 1, _REFINE_POINTS - 1)]
    return best_v, best_t


def verify(
    problem: TrajectoryProblem,
    alpha: float | ArrayLike,
    *,
    density: int = 10,
    tol: float = 1e-9,
) -> Verification:
    """Check ``alpha`` against the true constraint (2), the rear-axle margin, ``phi_max`` and
    the steering-rate limit.

    Parameters
    ----------
    problem : TrajectoryProblem
        Only its raw inputs are used (see the module docstring).
    alpha : float or array_like
        Normalised coefficient ``a6 D^6`` [m] (``p`` coefficients for ``p > 1``).
    density : int
        Dense points per solver clearance sample (``>= 10``).
    tol : float
        Absolute tolerance on distances [m], on ``phi`` [rad] and on ``u2`` [rad/s].

    Returns
    -------
    Verification

    Raises
    ------
    InvalidParameterError
        If ``alpha`` is not finite (or not ``p`` numbers) or ``density < 10``.
    """
    family = PolynomialFamily.from_boundary(
        problem.z_now, problem.z_goal, problem.free_coefficients
    )
    if isinstance(alpha, int | float | np.floating | np.integer):
        alpha = finite(alpha, "alpha")
        avec = family.alpha_vector(alpha)
    else:
        avec = family.alpha_vector(alpha)
        alpha = avec if avec.size > 1 else float(avec[0])
    density = integer_at_least(density, "density", 10)
    vehicle = problem.vehicle
    wheelbase = vehicle.wheelbase
    z1_now = float(problem.z_now[0])
    horizon = problem.t_arrival - problem.t_now
    v1 = (float(problem.z_goal[0]) - z1_now) / horizon
    obstacles = problem.obstacles
    n_obs = len(obstacles)
    n_points = density * problem.n_samples * max(1, n_obs) + 1
    tau = np.linspace(0.0, horizon, n_points)

    def guide(t: FloatArray) -> FloatArray:
        z1 = z1_now + v1 * np.asarray(t, dtype=float)
        return chained_to_state(family.chained_state(z1, alpha), wheelbase)

    states = guide(tau)
    phi = np.abs(states[:, 3])

    # ---- steering: dense, refine the largest local maxima
    def neg_phi(t: FloatArray) -> FloatArray:
        return -np.abs(guide(t)[:, 3])

    neg_best, _ = _refined_min(neg_phi, tau, -phi)
    max_abs_phi = -neg_best
    steering_ok = max_abs_phi <= vehicle.max_steer + tol

    # ---- steering rate: map (15) at the dense states with v2 = F3 v1, refine the maxima
    def u2_at(t: FloatArray) -> FloatArray:
        t = np.asarray(t, dtype=float)
        z1 = z1_now + v1 * t
        v = np.stack([np.full(z1.shape, v1), family.evaluate(z1, alpha, 3) * v1], axis=-1)
        return chained_to_inputs(guide(t), v, vehicle)[..., 1]

    rate_limit = vehicle.max_steer_rate
    u2_abs = np.abs(u2_at(tau))
    neg_u2, _ = _refined_min(
        lambda t: -np.abs(u2_at(t)), tau, -u2_abs, limit=_MAX_REFINE_RATE
    )
    max_abs_u2 = -neg_u2
    rate_ok = rate_limit is None or max_abs_u2 <= rate_limit + tol

    # ---- obstacles
    clear_by: list[float] = []
    margin_by: list[float] = []
    worst_t: float | None = None
    worst = math.inf
    coeffs = family.coefficients(alpha)  # F in s = tau / H
    f_of_sigma = Polynomial(coeffs)
    for ob in obstacles:
        c = np.asarray(ob.center, dtype=float)
        v = np.asarray(ob.velocity, dtype=float)
        need = vehicle.radius + ob.radius
        rho = need + 0.5 * wheelbase
        pos = c + v * tau[:, None]
        dist = np.hypot(states[:, 0] - pos[:, 0], states[:, 1] - pos[:, 1])

        def gdist(t: FloatArray, c=c, v=v) -> FloatArray:
            st = guide(t)
            return np.hypot(st[:, 0] - (c[0] + v[0] * t), st[:, 1] - (c[1] + v[1] * t))

        dmin, tmin = _refined_min(gdist, tau, dist)
        clear_by.append(dmin - need)
        if dmin - need < worst:
            worst, worst_t = dmin - need, problem.t_now + tmin
        # rear axle: exact closest approach of a polynomial in sigma = tau / H in [0, 1]
        dx = Polynomial([z1_now - c[0], (v1 - v[0]) * horizon])
        dy = f_of_sigma - Polynomial([c[1], v[1] * horizon])
        d2 = dx * dx + dy * dy
        crit = d2.deriv().roots()
        crit = crit[np.abs(crit.imag) <= 1e-9].real
        cand = np.concatenate([[0.0, 1.0], crit[(crit >= 0.0) & (crit <= 1.0)]])
        rear_min = math.sqrt(max(float(np.min(d2(cand))), 0.0))
        # the dense rear-axle samples guard against root-finding loss on a flat d2
        px = z1_now + v1 * tau
        py = family.evaluate(px, alpha)
        rear_dense = float(np.min(np.hypot(px - pos[:, 0], py - pos[:, 1])))
        margin_by.append(min(rear_min, rear_dense) - rho)
    min_clearance = min(clear_by) if clear_by else math.inf
    min_margin = min(margin_by) if margin_by else math.inf
    clearance_ok = min_clearance >= -tol
    margin_ok = min_margin >= -tol
    ok = clearance_ok and steering_ok and rate_ok
    problems = []
    if not clearance_ok:
        problems.append(f"guide-point clearance {min_clearance:.3g} m < 0")
    if not steering_ok:
        problems.append(f"|phi| = {max_abs_phi:.6g} rad > phi_max = {vehicle.max_steer:.6g}")
    if not rate_ok:
        problems.append(f"|u2| = {max_abs_u2:.6g} rad/s > max_steer_rate = {rate_limit:.6g}")
    if not margin_ok:
        problems.append(f"rear-axle margin {min_margin:.3g} m < 0 (sufficient condition)")
    return Verification(
        ok=ok,
        clearance_ok=clearance_ok,
        margin_ok=margin_ok,
        steering_ok=steering_ok,
        min_clearance=min_clearance,
        min_margin=min_margin,
        max_abs_phi=max_abs_phi,
        phi_max=vehicle.max_steer,
        clearance_by_obstacle=tuple(clear_by),
        margin_by_obstacle=tuple(margin_by),
        worst_time=worst_t,
        n_points=n_points,
        alpha=float(avec[0]),
        message="; ".join(problems),
        rate_ok=rate_ok,
        max_abs_u2=max_abs_u2,
        max_steer_rate=rate_limit,
        coefficients=tuple(float(c) for c in avec),
    )


def verify_result(
    problem: TrajectoryProblem, result: SolverResult, **kwargs
) -> Verification | None:
    """:func:`verify` the answer of ``result`` (all its coefficients); ``None`` without one."""
    if result.alpha is None or not math.isfinite(result.alpha):
        return None
    return verify(problem, result.member, **kwargs)
