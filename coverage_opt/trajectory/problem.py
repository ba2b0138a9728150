"""The builder of the one problem description every ``a6`` solver reads (method notes §3-§5,
§8b; ERRATA 16-17): :func:`build_problem` makes a
:class:`~coverage_opt.trajectory.description.TrajectoryProblem` (re-exported here), whose
derivation this docstring gives.

A plan (first plan of a leg or a re-plan at time ``t_now``) is described in the **leg frame**
(origin at the leg start's rear axle, x axis towards the goal's rear axle) by

* the chained state now ``z_now = (z1, z2, z3, z4)`` and at the goal ``z_goal``, joined by the
  family ``F(z1; alpha) = F0(z1) + alpha * d(z1)`` of :mod:`coverage_opt.motion.chained`, where
  ``alpha = a6 D^6`` is the **normalised free coefficient** (``D = z1_goal - z1_now``) and
  ``d(z1) = s^3 (s - 1)^3 < 0`` for ``s = (z1 - z1_now) / D`` in ``(0, 1)``;
* ``z1`` moving linearly in time, ``z1(tau) = z1_now + v1 tau``, ``v1 = D / (t_arrival - t_now)``,
  ``tau = t - t_now`` in ``[0, H]``, ``H = t_arrival - t_now``;
* the obstacles as measured now (centre, velocity, radius in the leg frame), predicted at
  constant velocity over the remaining horizon.

Everything the solvers need is precomputed here, in the variable ``alpha``:

**Free coefficients.** With ``free_coefficients = p > 1`` the family is
``F = F0 + d(z1) sum_{k<p} alpha_k s^k`` (method notes §8b): every piece below that is linear in
``alpha`` gains a last axis of length ``p`` (``lateral1`` (n, m, p), ``slope_dir``/``curv_dir``
(k, p), the rate pieces (k_r, p)); ``q2``, ``q1``, ``g2``, ``g1`` and ``alpha_star`` then
describe the first coefficient only (the others held at 0) and every solver that takes
``p > 1`` reads ``Q``, ``q``, ``coef_star`` and the linear pieces. ``p = 1`` builds exactly the
arrays it always has.

**Index.** ``J(alpha) = q2 alpha^2 + q1 alpha + q0`` (exact, from
:meth:`~coverage_opt.motion.chained.PolynomialFamily.index_quadratic`), minimiser ``alpha_star``;
for any ``p``: ``J = alpha^T Q alpha + q^T alpha + q0`` (``index_form``), minimiser ``coef_star``.
**Tracking.** With ``reference`` (the previous plan's path, :class:`ReferencePath`) the
objective is ``integral ((F - F_prev)^(m))^2 dz1`` over the remaining leg: the same quadratic
part, a new linear part. A re-plan from a state on the previous plan (same goal and arrival)
contains that plan as a member, so its unconstrained minimiser *is* the previous plan
(``tracking = True``; see :mod:`coverage_opt.trajectory.replan`).

**Clearance (sufficient, on the rear axle p = (z1, z4)).** With margin
``rho_i = r_i + r0 + l/2`` (:meth:`~coverage_opt.motion.vehicle.Vehicle.clearance_margin`; ERRATA: a
sufficient condition for the true constraint (2) on the guide point), obstacle ``i`` can only be
hit while the x-separation ``Dx(tau) = (z1_now - x_i) + (v1 - vx_i) tau`` satisfies
``|Dx| <= rho_i`` (**time criterion first**, method notes §4): that closed window, intersected
with ``[0, H]``, is sampled at ``n_samples`` times ``tau_ij`` (both ends included), uniformly
in the chord angle ``psi`` with ``Dx = rho_i cos psi`` (``w = rho_i sin psi`` is smooth in
``psi`` but has a square-root singularity in time at the window edges). At each
sample, with the lateral offset ``e(alpha) = Dy0 + alpha d`` (``Dy0 = F0(z1) - y_i(tau)``) and
half chord ``w = sqrt(rho_i^2 - Dx^2)``, the condition ``Dx^2 + e^2 >= rho_i^2`` reads

    g2 alpha^2 + g1 alpha + g0 >= 0,   g2 = d^2,  g1 = 2 d Dy0,  g0 = Dy0^2 - w^2
                                                             (= Dy0^2 + Dx^2 - rho_i^2).

The linear pieces ``(Dy0, d, w)`` are kept as well (``lateral0``, ``lateral1``, ``half_width``):
the two sides of the quadratic are the half-spaces ``e >= w`` (pass on the +y side, small
``alpha``) and ``e <= -w`` (pass on the -y side). Samples of obstacles with an empty window are
inactive rows ``(g2, g1, g0) = (0, 0, 1)`` so that the arrays keep the fixed shape
``(n_obstacles, n_samples)`` across re-plans (compiled solvers are cached per shape).

**Inherited deficit.** If the rear axle is *already* closer to obstacle ``i`` than
``rho_i`` at ``t_now`` (a sampled solver's previous plan undercut the margin between samples by
~1e-5 m, or the obstacle changed velocity unannounced), no ``alpha`` can undo it: the family's
lateral freedom grows like ``s^3`` from the start, so every sample near ``tau = 0`` would forbid
every ``alpha``. If the deficit is at most ``max_inherited_deficit`` (default
``INHERITED_DEFICIT = 1e-3`` m, far above the sampling undercut and far below the ``l/2`` slack
of the sufficient condition), that obstacle's margin for this plan is the current distance
(``margin_deficit`` records the reduction): the plan must not get closer than now. Larger
deficits (an obstacle that came closer than predicted) are not inherited: the plan is then
infeasible and the re-planning loop falls back. The independent verifier still checks the true
constraint (2) and reports the rear-axle margin against the full ``rho_i``.

**Steering.** ``|phi| <= phi_max`` is, through the chained map ``tan phi = l z2 cos^3 theta``,
``z2 = F''`` and ``z3 = tan theta = F'``, exactly

    |F''(z1)| <= k (1 + F'(z1)^2)^(3/2),   k = tan(phi_lim) / l,

which is *not* polynomial-of-low-degree in ``alpha`` (squared, a sextic against a quadratic). It
is therefore kept in neutral form: at ``n_steer`` interior abscissae the linear pieces
``F' = slope_base + alpha slope_dir`` and ``F'' = curv_base + alpha curv_dir`` and the bound
``k_j`` (``steer_bound``). Each solver encodes it its own documented way: ``interval`` computes
the exact forbidden ``alpha`` set of every sample (at most two open intervals, because a line
meets the convex curve ``k (1 + u^2)^(3/2)`` at most twice), ``ipopt`` imposes the exact
nonlinear constraint at the samples, ``socp`` drops it from its relaxation (still a lower bound)
and imposes the tangent (inner, hence safe) linearisation in its restriction.

**Heading (chart guard).** The chained form needs ``|theta| < pi/2`` along the path
(ERRATA eq. 14; the paper keeps theta in (-pi/2, pi/2)). Without a guard the sampled steering
set also contains absurd members with huge ``|alpha|``, whose nearly vertical paths have small
curvature. The problem therefore adds ``|F'| <= tan(max_heading)`` (default 80 deg) at the
steering samples: linear in ``alpha``, so every solver encodes it exactly; it also bounds
the feasible set.

The sample ends ``s = 0, 1`` are excluded: there ``F'' `` is fixed by the boundary data.
Because the steering is only enforced at samples, the solvers use a slightly tightened limit
``phi_lim(s) = phi_max - steer_margin * min(1, s / 0.05)`` (a guard against the excess between
samples, tapered to zero at the start because the current steering angle is given); the
verifier checks the untightened ``phi_max`` densely.

**Steering rate.** When the vehicle has a rate limit ``r`` (``Vehicle.max_steer_rate``, finite
by default), ``|u2| <= r`` at ``n_steer + 2`` abscissae including both leg ends (the third
derivative ``F3`` at ``s = 0, 1`` depends on ``alpha``), with

    u2 = l v1 [F3 S - 3 F' F''^2] sqrt(S) / [S^3 + l^2 F''^2],   S = 1 + F'^2

(:func:`coverage_opt.motion.vehicle.steer_rate`): the problem keeps ``F', F'', F3`` as
``base + dir @ alpha`` at these samples (``rate_*``) and the tightened limit
``rate_limit = r (1 - rate_margin)`` (the excess between samples; the verifier checks the
untightened ``r`` densely). ``interval`` takes the exact feasible set per sample (roots of
``l^2 v1^2 P^2 S - r^2 R^2``, degree 12 in ``alpha``), ``ipopt`` the exact nonlinear rows,
``socp`` a linearisation in a trust region, checked exactly. No rate rows without a limit.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError, LimitError
from coverage_opt.motion.chained import (
    INDEX_ORDER,
    MAX_FREE_COEFFICIENTS,
    Index,
    PolynomialFamily,
)
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.trajectory.clearance import (
    ANGULAR_MIN_SWEEP,
    GRAZE_TOL,
    INHERITED_DEFICIT,
    clearance_rows,
)
from coverage_opt.trajectory.description import _EMPTY, _EMPTY3, TrajectoryProblem
from coverage_opt.trajectory.inputs import MeasuredObstacle, ReferencePath
from coverage_opt.trajectory.steering import (
    STEER_TAPER,
    rate_grid,
    steer_directions,
    steer_grid,
    steer_limits,
)
from coverage_opt.types import FloatArray

__all__ = [
    "MeasuredObstacle",
    "ReferencePath",
    "TrajectoryProblem",
    "build_problem",
    "STEER_TAPER",
    "DEFAULT_MAX_HEADING",
    "GRAZE_TOL",
    "ANGULAR_MIN_SWEEP",
    "INHERITED_DEFICIT",
    "RATE_MARGIN",
    "MAX_PROBLEM_ENTRIES",
]

RATE_MARGIN = 0.01
"""Default relative steering-rate guard: the solvers keep ``|u2| <= r (1 - RATE_MARGIN)`` at
the samples, the verifier checks ``|u2| <= r`` densely."""

MAX_PROBLEM_ENTRIES = 20_000_000
"""Largest obstacles x clearance samples of one problem (each entry is a few float rows)."""

DEFAULT_MAX_HEADING = math.radians(80.0)
"""Default chart guard ``|theta| <= 80 deg`` relative to the leg axis [rad]."""


def _frozen(arr: ArrayLike) -> FloatArray:
    out = np.ascontiguousarray(arr, dtype=float)
    out.flags.writeable = False
    return out


def _check_state(name: str, z: ArrayLike) -> tuple[FloatArray, list[float]]:
    """``z`` as a new float array of shape (4,) (a copy: the problem freezes its own) and as
    four Python floats."""
    arr = np.array(z, dtype=float)
    vals: list[float] = arr.tolist()
    if arr.shape != (4,) or not all(map(math.isfinite, vals)):
        raise InvalidParameterError(
            f"{name} must be a finite chained state (z1, z2, z3, z4), got {z!r}"
        )
    return arr, vals


def build_problem(
    z_now: ArrayLike,
    z_goal: ArrayLike,
    t_now: float,
    t_arrival: float,
    vehicle: Vehicle,
    obstacles: Sequence[MeasuredObstacle] = (),
    *,
    index: Index = "length",
    n_samples: int = 200,
    n_steer: int | None = None,
    steer_margin: float = 1e-3,
    max_heading: float = DEFAULT_MAX_HEADING,
    max_inherited_deficit: float = INHERITED_DEFICIT,
    free_coefficients: int = 1,
    reference: ReferencePath | None = None,
    rate_margin: float = RATE_MARGIN,
) -> TrajectoryProblem:
    """Build the :class:`TrajectoryProblem` of one plan (first plan or re-plan).

    Parameters
    ----------
    z_now : array_like, shape (4,)
        Chained state ``(z1, z2, z3, z4)`` of the robot at ``t_now``, leg frame.
    z_goal : array_like, shape (4,)
        Chained state at the goal, leg frame; ``z_goal[0] > z_now[0]``.
    t_now, t_arrival : float
        Planning instant and arrival time [s], ``t_arrival > t_now``.
    vehicle : Vehicle
    obstacles : sequence of MeasuredObstacle
        Obstacles as measured at ``t_now`` in the leg frame.
    index : {"length", "curvature"}
        Performance index.
    n_samples : int
        Clearance samples per obstacle window (``>= 3``).
    n_steer : int, optional
        Steering samples (interior abscissae); default ``n_samples``.
    steer_margin : float
        Steering guard [rad], ``0 <= steer_margin < max_steer``.
    max_heading : float
        Chart guard on the heading relative to the leg axis [rad], in ``(0, pi/2)``: the
        plan keeps ``|theta| <= max_heading`` at the steering samples (raised to 0.05 rad
        above the larger end heading when an end is steeper).
    max_inherited_deficit : float
        When the rear axle is already closer to an obstacle than its margin ``rho_i`` by at
        most this much [m], the current distance is that obstacle's margin for this plan (see
        the module docstring; ``margin_deficit`` records it). ``0`` disables it.
    free_coefficients : int
        ``p``, the number of free coefficients (1 = the paper's ``a6``).
    reference : ReferencePath, optional
        Minimise the deviation from this path (the previous plan) instead of the plain index:
        ``J = integral ((F - R)^(m))^2 dz1`` over the remaining leg (``tracking = True``).
    rate_margin : float
        Relative steering-rate guard in ``[0, 0.5)``: the solvers keep
        ``|u2| <= max_steer_rate (1 - rate_margin)`` at the rate samples.

    Returns
    -------
    TrajectoryProblem

    Raises
    ------
    InvalidParameterError
        On malformed input (what was expected and what was given).

    Examples
    --------
    >>> prob = build_problem([0, 0, 0, 0], [10, 0, 0, 0], 0.0, 10.0, Vehicle(),
    ...                      [MeasuredObstacle((5.0, 0.0), (0.0, 0.0), 0.0)], n_samples=5)
    >>> prob.window.round(6).tolist()  # |Dx| = |t - 5| <= r0 + l/2 = 1.1
    [[3.9, 6.1]]
    """
    start = time.perf_counter()
    za, za_f = _check_state("z_now", z_now)
    zb, zb_f = _check_state("z_goal", z_goal)
    if not isinstance(vehicle, Vehicle):
        raise InvalidParameterError(f"vehicle must be a Vehicle, got {type(vehicle).__name__}")
    t_now, t_arrival = float(t_now), float(t_arrival)
    if not (math.isfinite(t_now) and math.isfinite(t_arrival) and t_arrival > t_now):
        raise InvalidParameterError(
            f"need finite times with t_arrival > t_now [s], got t_now={t_now!r}, "
            f"t_arrival={t_arrival!r}"
        )
    if zb_f[0] <= za_f[0]:
        raise InvalidParameterError(
            f"z1 must increase towards the goal in the leg frame, got z1_now={za[0]!r} and "
            f"z1_goal={zb[0]!r}"
        )
    if index not in INDEX_ORDER:
        raise InvalidParameterError(f"index must be one of {sorted(INDEX_ORDER)}, got {index!r}")
    if isinstance(n_samples, bool) or not isinstance(n_samples, int) or n_samples < 3:
        raise InvalidParameterError(f"n_samples must be an integer >= 3, got {n_samples!r}")
    if n_steer is None:
        n_steer = n_samples
    if isinstance(n_steer, bool) or not isinstance(n_steer, int) or n_steer < 1:
        raise InvalidParameterError(f"n_steer must be an integer >= 1, got {n_steer!r}")
    steer_margin = float(steer_margin)
    if not (math.isfinite(steer_margin) and 0.0 <= steer_margin < vehicle.max_steer):
        raise InvalidParameterError(
            f"steer_margin must lie in [0, max_steer={vehicle.max_steer}) [rad], "
            f"got {steer_margin!r}"
        )
    max_heading = float(max_heading)
    if not (math.isfinite(max_heading) and 0.0 < max_heading < 0.5 * math.pi):
        raise InvalidParameterError(f"max_heading must lie in (0, pi/2) [rad], got {max_heading!r}")
    obs = tuple(obstacles)
    if len(obs) * n_samples > MAX_PROBLEM_ENTRIES:  # before any (obstacle, sample) array
        raise LimitError(
            f"{len(obs)} obstacles x {n_samples} samples exceeds the limit MAX_PROBLEM_ENTRIES = "
            f"{MAX_PROBLEM_ENTRIES:g} (fewer samples or fewer obstacles)"
        )
    for k, o in enumerate(obs):
        if not isinstance(o, MeasuredObstacle):
            raise InvalidParameterError(
                f"obstacles[{k}] must be a MeasuredObstacle, got {type(o).__name__}"
            )

    p = free_coefficients
    if isinstance(p, bool) or not isinstance(p, int) or not 1 <= p <= MAX_FREE_COEFFICIENTS:
        raise InvalidParameterError(
            f"free_coefficients must be an integer in 1..{MAX_FREE_COEFFICIENTS}, got {p!r}"
        )
    if reference is not None and not isinstance(reference, ReferencePath):
        raise InvalidParameterError(
            f"reference must be a ReferencePath or None, got {type(reference).__name__}"
        )
    rate_margin = float(rate_margin)
    if not (math.isfinite(rate_margin) and 0.0 <= rate_margin < 0.5):
        raise InvalidParameterError(f"rate_margin must lie in [0, 0.5), got {rate_margin!r}")

    # the states and p are checked above: the family from their values, without a re-check
    family = PolynomialFamily._from_states(za_f, zb_f, p)
    horizon = t_arrival - t_now
    length = family.length
    v1 = length / horizon
    if p == 1 and reference is None:
        q2, q1, q0 = family.index_quadratic(index)
        alpha_star = -q1 / (2.0 * q2)
        q_matrix, q_vector, coef_star = None, None, None
    else:
        q_mat, q_vec, q0 = family.index_form(
            index, None if reference is None else reference.in_family(family)
        )
        q2, q1 = float(q_mat[0, 0]), float(q_vec[0])
        star = np.linalg.solve(2.0 * q_mat, -q_vec) if p > 1 else np.array([-q1 / (2.0 * q2)])
        alpha_star = float(star[0])
        q_matrix, q_vector, coef_star = _frozen(q_mat), _frozen(q_vec), _frozen(star)

    # ---------------------------------------------------------------- clearance (method notes §4)
    n = len(obs)
    m = n_samples
    rows = clearance_rows(
        family, za_f[0], za_f[3], v1, horizon, vehicle, obs, m, max_inherited_deficit
    )
    d = rows["d"]
    if p > 1:  # directions s^k d of the p coefficients at the samples: (n, m, p)
        window_active = rows["window_active"]
        take = slice(None) if window_active.all() else np.flatnonzero(window_active)
        d_a = d[take]
        s_a = np.clip((za_f[0] + v1 * rows["tau"][take] - family.x0) / length, 0.0, 1.0)
        lat_a = d_a[..., None] * s_a[..., None] ** np.arange(p)
        d = np.zeros((n, m, p))
        d[take] = lat_a
        d.flags.writeable = False

    # ---------------------------------------------------------------- steering (method notes §4)
    s, m1, m2, dir1, dir2, taper = steer_grid(n_steer)
    base = family.base
    slope_base = m1 @ base / length
    curv_base = m2 @ base / (length * length)
    if p == 1:
        slope_dir = dir1 / length
        curv_dir = dir2 / (length * length)
    else:
        dirs1, dirs2 = steer_directions(n_steer, p)
        slope_dir = dirs1 / length
        curv_dir = dirs2 / (length * length)
    # the guard never excludes the boundary headings themselves
    end_heading = max(abs(math.atan(za_f[2])), abs(math.atan(zb_f[2]))) + 0.05
    head_limit = min(max(max_heading, end_heading), 0.5 * math.pi - 1e-3)
    phi_limit, steer_bound = steer_limits(
        n_steer, vehicle.max_steer, steer_margin, vehicle.wheelbase
    )

    # ---------------------------------------------------------------- steering rate (§8b)
    rate = vehicle.max_steer_rate
    # no rate rows: the dataclass defaults (passed explicitly: a call with ** builds a dict)
    rate_s, rate_base, rate_dir, rate_limit = _EMPTY, _EMPTY3, _EMPTY3, _EMPTY
    if rate is not None:
        r_s, r_mats, r_dirs, r_pow = rate_grid(n_steer + 2, p)
        # F^(j) in z1 = (d^j/ds^j) / L^j: one scale per row of the (3, k_r) stack
        scale = (1.0 / length) ** r_pow
        r_dir = r_dirs * (scale if p == 1 else scale[..., None])
        rate_s = r_s
        rate_base = _ro(r_mats @ base * scale)
        rate_dir = _ro(r_dir)
        rate_limit = _rate_limit(r_s.size, rate, rate_margin)

    return TrajectoryProblem(
        family=family,
        z_now=_ro(za),
        z_goal=_ro(zb),
        t_now=t_now,
        t_arrival=t_arrival,
        v1=v1,
        vehicle=vehicle,
        index=index,
        obstacles=obs,
        q2=q2,
        q1=q1,
        q0=q0,
        alpha_star=alpha_star,
        # the clearance arrays are read-only as clearance_rows returns them
        obstacle_center=rows["centers"],
        obstacle_velocity=rows["vels"],
        margin=rows["rho"],
        margin_deficit=rows["margin_deficit"],
        window=rows["window"],
        window_active=rows["window_active"],
        angle_window=rows["angle_window"],
        tau=rows["tau"],
        active=rows["active"],
        lateral0=rows["dy0"],
        lateral1=d,
        half_width=rows["w"],
        g2=rows["g2"],
        g1=rows["g1"],
        g0=rows["g0"],
        steer_s=s,
        steer_z1=_ro(za_f[0] + length * s),
        slope_base=_ro(slope_base),
        slope_dir=_ro(slope_dir),
        curv_base=_ro(curv_base),
        curv_dir=_ro(curv_dir),
        steer_phi_limit=phi_limit,
        steer_bound=steer_bound,
        steer_margin=steer_margin,
        heading_bound=math.tan(head_limit),
        build_time_s=time.perf_counter() - start,
        free_coefficients=p,
        q_matrix=q_matrix,
        q_vector=q_vector,
        coef_star=coef_star,
        tracking=reference is not None,
        max_steer_rate=rate,
        rate_margin=rate_margin,
        rate_s=rate_s,
        rate_base=rate_base,
        rate_dir=rate_dir,
        rate_limit=rate_limit,
    )


@functools.lru_cache(maxsize=32)
def _rate_limit(n_rate: int, rate: float, margin: float) -> FloatArray:
    """The tightened limit per rate sample (read-only, cached)."""
    return _frozen(np.full(n_rate, rate * (1.0 - margin)))


def _ro(arr: np.ndarray) -> np.ndarray:
    """Mark an array this module just created read-only (no copy)."""
    arr.flags.writeable = False
    return arr
