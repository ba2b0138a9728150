"""Reference copy of ``build_problem`` before its fused rewrite (commit 311ea51).

The straightforward formulation, kept as the oracle of
``tests/trajectory/test_interval_kernel.py``: the
package's :func:`coverage_opt.trajectory.problem.build_problem` must produce the same arrays.
Not used by the package.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.chained import INDEX_ORDER, Index, PolynomialFamily
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.trajectory.problem import (
    DEFAULT_MAX_HEADING,
    GRAZE_TOL,
    INHERITED_DEFICIT,
    STEER_TAPER,
    MeasuredObstacle,
    TrajectoryProblem,
)
from coverage_opt.types import FloatArray


def _frozen(arr: ArrayLike) -> FloatArray:
    out = np.ascontiguousarray(arr, dtype=float)
    out.flags.writeable = False
    return out


def _horner(coeffs: FloatArray, s: FloatArray) -> FloatArray:
    """Evaluate ascending-power coefficients at ``s`` (Horner; faster than ``polyval``)."""
    acc = np.full_like(s, coeffs[-1])
    for c in coeffs[-2::-1]:
        acc *= s
        acc += c
    return acc


def _lateral(
    family: PolynomialFamily,
    z1_now: float,
    v1: float,
    cx: FloatArray,
    cy: FloatArray,
    vx: FloatArray,
    vy: FloatArray,
    rho: FloatArray,
    tau: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    z1 = z1_now + v1 * tau
    # clipped: at tau = H round-off may give s = 1 + eps, and d = (s (s-1))^3 must stay <= 0
    s = np.clip((z1 - family.x0) / family.length, 0.0, 1.0)
    base = _horner(family.base, s)
    d = s * (s - 1.0)
    d = d * d * d
    dx = z1 - (cx + vx * tau)
    dy0 = base - (cy + vy * tau)
    w = np.sqrt(np.maximum(rho * rho - dx * dx, 0.0))
    return dy0, d, w


@functools.lru_cache(maxsize=32)
def _unit_grid(n: int) -> FloatArray:
    return _frozen(np.linspace(0.0, 1.0, n))


@functools.lru_cache(maxsize=32)
def _steer_grid(n_steer: int):
    """Interior abscissae and the derivative-evaluation matrices for ``n_steer`` samples."""
    s = np.linspace(0.0, 1.0, n_steer + 2)[1:-1]
    powers = np.arange(7)
    # d/ds s^j = j s^(j-1); d2/ds2 s^j = j (j-1) s^(j-2)
    m1 = powers * s[:, None] ** np.maximum(powers - 1, 0)
    m2 = powers * (powers - 1) * s[:, None] ** np.maximum(powers - 2, 0)
    direction = np.array([0.0, 0.0, 0.0, -1.0, 3.0, -3.0, 1.0])  # s^3 (s - 1)^3
    taper = np.minimum(1.0, s / STEER_TAPER)
    return tuple(_frozen(a) for a in (s, m1, m2, m1 @ direction, m2 @ direction, taper))


def _check_state(name: str, z: ArrayLike) -> FloatArray:
    arr = np.asarray(z, dtype=float)
    if arr.shape != (4,) or not np.all(np.isfinite(arr)):
        raise InvalidParameterError(
            f"{name} must be a finite chained state (z1, z2, z3, z4), got {z!r}"
        )
    return arr


def reference_build_problem(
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

    Returns
    -------
    TrajectoryProblem

    Raises
    ------
    InvalidParameterError
        On malformed input (what was expected and what was given).

    """
    start = time.perf_counter()
    za = _check_state("z_now", z_now)
    zb = _check_state("z_goal", z_goal)
    if not isinstance(vehicle, Vehicle):
        raise InvalidParameterError(f"vehicle must be a Vehicle, got {type(vehicle).__name__}")
    t_now, t_arrival = float(t_now), float(t_arrival)
    if not (math.isfinite(t_now) and math.isfinite(t_arrival) and t_arrival > t_now):
        raise InvalidParameterError(
            f"need finite times with t_arrival > t_now [s], got t_now={t_now!r}, "
            f"t_arrival={t_arrival!r}"
        )
    if zb[0] <= za[0]:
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
    for k, o in enumerate(obs):
        if not isinstance(o, MeasuredObstacle):
            raise InvalidParameterError(
                f"obstacles[{k}] must be a MeasuredObstacle, got {type(o).__name__}"
            )

    family = PolynomialFamily.from_boundary(za, zb)
    horizon = t_arrival - t_now
    length = family.length
    v1 = length / horizon
    q2, q1, q0 = family.index_quadratic(index)
    alpha_star = -q1 / (2.0 * q2)

    # ---------------------------------------------------------------- clearance (method notes §4)
    n = len(obs)
    centers = np.array([o.center for o in obs], dtype=float).reshape(n, 2)
    vels = np.array([o.velocity for o in obs], dtype=float).reshape(n, 2)
    radii = np.array([o.radius for o in obs], dtype=float)
    full_margin = radii + (vehicle.radius + 0.5 * vehicle.wheelbase)  # Vehicle.clearance_margin
    offset = za[0] - centers[:, 0]  # Dx at tau = 0
    # inherited deficit: a rear axle already inside the sufficient margin (a sampled plan
    # undercut it between samples, or the obstacle moved differently than predicted) cannot be
    # undone by alpha (d ~ s^3 at the start); the margin is lowered to the current distance
    now = np.hypot(offset, za[3] - centers[:, 1])
    small = (now < full_margin) & (full_margin - now <= max_inherited_deficit)
    rho = np.where(small, now, full_margin)
    rel = v1 - vels[:, 0]  # d Dx / d tau
    with np.errstate(divide="ignore", invalid="ignore"):
        ta = (-rho - offset) / rel
        tb = (rho - offset) / rel
    lo = np.minimum(ta, tb)
    hi = np.maximum(ta, tb)
    still = rel == 0.0
    if still.any():  # no relative x motion: whole horizon or never
        near = np.abs(offset) <= rho
        lo = np.where(still, np.where(near, 0.0, np.inf), lo)
        hi = np.where(still, np.where(near, horizon, -np.inf), hi)
    np.maximum(lo, 0.0, out=lo)
    np.minimum(hi, horizon, out=hi)
    window_active = lo <= hi
    if not window_active.all():
        lo = np.where(window_active, lo, 0.0)
        hi = np.where(window_active, hi, 0.0)
    window = np.stack([lo, hi], axis=1)
    if not window_active.all():
        window[~window_active] = np.nan

    # Samples uniform in the chord angle psi (Dx = rho cos psi, w = rho sin psi) where the
    # obstacle moves relative to the robot in x: w(tau) has a square-root singularity at the
    # window edges, w(psi) is smooth, and the samples crowd where w changes fastest.
    frac = _unit_grid(n_samples)
    with np.errstate(divide="ignore", invalid="ignore"):
        psi_lo = np.arccos(np.clip((offset + rel * lo) / rho, -1.0, 1.0))
        psi_hi = np.arccos(np.clip((offset + rel * hi) / rho, -1.0, 1.0))
    angular = (~still) & window_active & (rho > 0.0)
    psi_lo = np.where(angular, psi_lo, np.nan)
    psi_hi = np.where(angular, psi_hi, np.nan)
    angle = psi_lo[:, None] + (psi_hi - psi_lo)[:, None] * frac
    tau = lo[:, None] + (hi - lo)[:, None] * frac
    if angular.any():
        with np.errstate(divide="ignore", invalid="ignore"):
            tau_psi = (rho[:, None] * np.cos(angle) - offset[:, None]) / rel[:, None]
        tau = np.where(angular[:, None], np.clip(tau_psi, lo[:, None], hi[:, None]), tau)
        tau[:, 0] = lo  # exact window ends
        tau[:, -1] = hi
    dy0, d, w = _lateral(
        family,
        float(za[0]),
        v1,
        centers[:, 0:1],
        centers[:, 1:2],
        vels[:, 0:1],
        vels[:, 1:2],
        rho[:, None],
        tau,
    )
    active = np.broadcast_to(window_active[:, None], tau.shape)
    if not window_active.all():
        dy0 = np.where(active, dy0, 0.0)
        d = np.where(active, d, 0.0)
        w = np.where(active, w, 0.0)
    g2 = d * d
    g1 = 2.0 * d * dy0
    g0 = dy0 * dy0 - w * w
    # rows at the leg ends (d = 0) do not depend on alpha; at a grazing re-plan instant the
    # distance deficit is round-off: up to GRAZE_TOL [m] it counts as satisfied
    graze = (d == 0.0) & (g0 < 0.0) & (np.abs(dy0) >= w - GRAZE_TOL)
    if graze.any():
        g0[graze] = 0.0
    if not window_active.all():
        g0[~window_active] = 1.0

    # ---------------------------------------------------------------- steering (method notes §4)
    s, m1, m2, dir1, dir2, taper = _steer_grid(n_steer)
    slope_base = m1 @ family.base / length
    slope_dir = dir1 / length
    curv_base = m2 @ family.base / (length * length)
    curv_dir = dir2 / (length * length)
    # the guard never excludes the boundary headings themselves
    end_heading = max(abs(math.atan(za[2])), abs(math.atan(zb[2]))) + 0.05
    head_limit = min(max(max_heading, end_heading), 0.5 * math.pi - 1e-3)
    phi_limit = vehicle.max_steer - steer_margin * taper
    steer_bound = np.tan(phi_limit) / vehicle.wheelbase

    return TrajectoryProblem(
        family=family,
        z_now=_frozen(za),
        z_goal=_frozen(zb),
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
        obstacle_center=_frozen(centers),
        obstacle_velocity=_frozen(vels),
        margin=_frozen(rho),
        margin_deficit=_frozen(full_margin - rho),
        window=_frozen(window),
        window_active=_frozen_bool(window_active),
        angle_window=_frozen(np.stack([psi_lo, psi_hi], axis=1)),
        tau=_frozen(tau),
        active=_frozen_bool(active),
        lateral0=_frozen(dy0),
        lateral1=_frozen(d),
        half_width=_frozen(w),
        g2=_frozen(g2),
        g1=_frozen(g1),
        g0=_frozen(g0),
        steer_s=_frozen(s),
        steer_z1=_frozen(za[0] + length * s),
        slope_base=_frozen(slope_base),
        slope_dir=_frozen(slope_dir),
        curv_base=_frozen(curv_base),
        curv_dir=_frozen(curv_dir),
        steer_phi_limit=_frozen(phi_limit),
        steer_bound=_frozen(steer_bound),
        steer_margin=steer_margin,
        heading_bound=math.tan(head_limit),
        build_time_s=time.perf_counter() - start,
    )


def _frozen_bool(arr: ArrayLike) -> np.ndarray:
    out = np.array(arr, dtype=bool)
    out.flags.writeable = False
    return out
