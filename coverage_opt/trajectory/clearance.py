"""The clearance rows of a plan: time windows, chord-angle samples, the quadratic per sample.

The formulation (time criterion first, samples uniform in the chord angle, inactive rows,
inherited deficit, the graze rule at the leg ends) is described in
:mod:`coverage_opt.trajectory.problem`, which calls :func:`clearance_rows`. The kernel is written
as a small, fixed number of whole-array numpy operations (numpy's per-call overhead, not the
arithmetic, dominates at these sizes); its values are those of the straightforward formulation
(``tests/problem_reference.py``), operation for operation.
"""

from __future__ import annotations

import functools
import importlib.util
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.motion.chained import PolynomialFamily
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.types import FloatArray

__all__ = ["INHERITED_DEFICIT", "GRAZE_TOL", "ANGULAR_MIN_SWEEP", "clearance_rows"]

INHERITED_DEFICIT = 1e-3
"""Largest margin deficit [m] at the planning instant that a plan inherits (see module doc)."""

GRAZE_TOL = 1e-9
"""Distance deficit [m] below which an alpha-independent clearance row (``d = 0``) is taken as
satisfied: a robot re-planning exactly on the inflated disc (grazing) is not "inside" it."""

ANGULAR_MIN_SWEEP = 1e-6
"""Windows are sampled in the chord angle when the obstacle's x-separation changes by at least
this fraction of the margin over the window (``|v1 - vx| (tau_hi - tau_lo) > 1e-6 rho``),
uniformly in time otherwise (no or almost no relative x motion, or a tangent window)."""


def _frozen(arr: ArrayLike) -> FloatArray:
    out = np.ascontiguousarray(arr, dtype=float)
    out.flags.writeable = False
    return out


def _horner(coeffs: FloatArray, s: FloatArray) -> FloatArray:
    """Evaluate ascending-power coefficients at ``s`` (Horner; faster than ``polyval``).

    A zero leading coefficient (``base[6]`` of every family) is skipped: for finite ``s``
    that gives the same bits (``0 s + c = c``) with two fewer array operations.
    """
    if coeffs.size > 1 and coeffs[-1] == 0.0:
        coeffs = coeffs[:-1]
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


@functools.cache
def _jit() -> Any:
    """:mod:`~coverage_opt.trajectory.clearance_jit` (imports numba: only when installed)."""
    from coverage_opt.trajectory import clearance_jit

    return clearance_jit


@functools.cache
def _numba_available() -> bool:
    """Whether numba is installed (then the sample rows are computed by ``clearance_jit``)."""
    return importlib.util.find_spec("numba") is not None


def _rows_compiled(
    family: PolynomialFamily,
    z1_now: float,
    z4_now: float,
    v1: float,
    horizon: float,
    vehicle: Vehicle,
    obs: Sequence[Any],
    m: int,
    max_inherited_deficit: float,
) -> dict[str, Any]:
    """:func:`clearance_rows` by :mod:`~coverage_opt.trajectory.clearance_jit`: one compiled
    loop for the windows, numpy the chord angles of the window ends and the cosines of the
    chord-angle samples, two compiled loops everything else (the numpy path's bits)."""
    jit = _jit()
    n = len(obs)
    flat = np.array([(*o.center, *o.velocity, o.radius) for o in obs], dtype=float)
    pairs, per, flags, any_angular = jit.windows_jit(
        flat.reshape(n, 5), float(z1_now), float(z4_now), vehicle.radius + 0.5 * vehicle.wheelbase,
        float(max_inherited_deficit), float(v1), float(horizon), ANGULAR_MIN_SWEEP,
    )
    centers, vels, psi = pairs[0], pairs[1], pairs[2]
    np.arccos(psi, out=psi)  # (n, 2): chord angles of the window ends, in place of the cosines
    angular = flags[1]
    frac = _unit_grid(m)
    if any_angular:  # the samples' chord angles (psi of the other rows: nan), their cosines
        cosang = jit.angles_jit(psi, angular, frac)
        np.cos(cosang, out=cosang)
    else:
        psi[...] = np.nan
        cosang = np.empty((0, m))
    base = family.base
    ncoef = base.size - 1 if base.size > 1 and base[-1] == 0.0 else base.size  # as _horner
    block, active = jit.sample_rows_jit(
        cosang, frac, per[4], per[5], per[1], per[3], angular, flags[0],
        any_angular, centers, vels, base, ncoef, float(family.x0), float(family.length),
        float(z1_now), float(v1), GRAZE_TOL,
    )
    # read-only blocks: the views taken from them below are read-only too
    for arr in (block, per, flags, pairs, active):
        arr.flags.writeable = False
    return dict(
        centers=pairs[0], vels=pairs[1], rho=per[1], margin_deficit=per[2], window=pairs[3],
        window_active=flags[0], angle_window=pairs[2], tau=block[0], active=active,
        dy0=block[1], d=block[2], w=block[3], g2=block[4], g1=block[5], g0=block[6],
    )


@functools.lru_cache(maxsize=32)
def _unit_grid(n: int) -> FloatArray:
    return _frozen(np.linspace(0.0, 1.0, n))


def clearance_rows(
    family: PolynomialFamily,
    z1_now: float,
    z4_now: float,
    v1: float,
    horizon: float,
    vehicle: Vehicle,
    obs: Sequence[Any],
    n_samples: int,
    max_inherited_deficit: float,
) -> dict[str, Any]:
    """The clearance rows of one plan (the windows, samples and linear pieces of
    :mod:`coverage_opt.trajectory.problem`), as the arrays the problem stores.

    ``obs`` are the measured obstacles (``center``, ``velocity``, ``radius``; leg frame).
    Returns the read-only arrays ``centers, vels, rho, margin_deficit, window, window_active,
    angle_window, tau, active, dy0, d, w, g2, g1, g0`` (``d`` the first direction, shape
    (n, m)). With numba installed the windows and
    the sample rows are compiled loops (:mod:`~coverage_opt.trajectory.clearance_jit`, the
    same bits).
    """
    if _numba_available():  # the windows and sample rows as compiled loops (same bits)
        return _rows_compiled(
            family, z1_now, z4_now, v1, horizon, vehicle, obs, n_samples, max_inherited_deficit
        )
    za = (z1_now, 0.0, 0.0, z4_now)
    # Written as few whole-array numpy operations as possible (numpy's per-call overhead, not
    # the arithmetic, dominates at these sizes); the values are those of the straightforward
    # formulation (tests/problem_reference.py), operation for operation.
    n = len(obs)
    m = n_samples
    centers = np.array([o.center for o in obs], dtype=float).reshape(n, 2)
    vels = np.array([o.velocity for o in obs], dtype=float).reshape(n, 2)
    radii = np.array([o.radius for o in obs], dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        full_margin = radii + (vehicle.radius + 0.5 * vehicle.wheelbase)  # clearance_margin
        offset = za[0] - centers[:, 0]  # Dx at tau = 0
        # inherited deficit: a rear axle already inside the sufficient margin (a sampled plan
        # undercut it between samples, or the obstacle moved differently than predicted)
        # cannot be undone by alpha (d ~ s^3 at the start); the margin is lowered to the
        # current distance
        now = np.hypot(offset, za[3] - centers[:, 1])
        small = (now < full_margin) & (full_margin - now <= max_inherited_deficit)
        rho = np.where(small, now, full_margin) if small.any() else full_margin
        rel = v1 - vels[:, 0]  # d Dx / d tau
        tab = (np.array((-rho, rho)) - offset) / rel  # (-rho - Dx0) / rel, (rho - Dx0) / rel
        lo = np.minimum(tab[0], tab[1])
        hi = np.maximum(tab[0], tab[1])
        still = rel == 0.0
        any_still = bool(still.any())
        if any_still:  # no relative x motion: whole horizon or never
            near = np.abs(offset) <= rho
            lo = np.where(still, np.where(near, 0.0, np.inf), lo)
            hi = np.where(still, np.where(near, horizon, -np.inf), hi)
        np.maximum(lo, 0.0, out=lo)
        np.minimum(hi, horizon, out=hi)
        window_active = lo <= hi
        all_active = bool(window_active.all())
        if not all_active:
            inactive = ~window_active
            lo[inactive] = 0.0
            hi[inactive] = 0.0
        window = np.array((lo, hi)).T.copy()
        if not all_active:
            window[inactive] = np.nan

        # Samples uniform in the chord angle psi (Dx = rho cos psi, w = rho sin psi) where the
        # obstacle moves relative to the robot in x: w(tau) has a square-root singularity at
        # the window edges, w(psi) is smooth, and the samples crowd where w changes fastest.
        frac = _unit_grid(m)
        cos_ends = (offset + rel * np.array((lo, hi))) / rho
        np.maximum(cos_ends, -1.0, out=cos_ends)
        np.minimum(cos_ends, 1.0, out=cos_ends)
        psi_lo, psi_hi = np.arccos(cos_ends)
        # chord-angle sampling needs the obstacle to sweep its window in x: with almost no
        # relative x motion tau(psi) = (rho cos psi - Dx0) / rel cancels catastrophically
        # (the samples collapse onto the window ends), so such rows are sampled in time
        angular = window_active & (np.abs(rel) * (hi - lo) > ANGULAR_MIN_SWEEP * rho)
        if any_still:
            angular &= ~still
        if not angular.all():
            psi_lo[~angular] = np.nan
            psi_hi[~angular] = np.nan
        # Only rows with a window are computed (about half of them in the benchmarks); the
        # others are the constant inactive rows, filled in afterwards.
        take: slice | np.ndarray
        if all_active:
            take = slice(None)
        else:
            take = np.flatnonzero(window_active)
        lo_a, hi_a, psi_lo_a, psi_hi_a = lo[take], hi[take], psi_lo[take], psi_hi[take]
        rho_a, offset_a, rel_a, angular_a = rho[take], offset[take], rel[take], angular[take]
        lo_c, hi_c = lo_a[:, None], hi_a[:, None]
        if angular_a.any():
            angle = psi_lo_a[:, None] + (psi_hi_a - psi_lo_a)[:, None] * frac
            tau_a = (rho_a[:, None] * np.cos(angle) - offset_a[:, None]) / rel_a[:, None]
            np.minimum(np.maximum(tau_a, lo_c, out=tau_a), hi_c, out=tau_a)
            if not angular_a.all():  # rows sampled uniformly in time
                uniform = lo_c + (hi_c - lo_c) * frac
                tau_a = np.where(angular_a[:, None], tau_a, uniform)
            tau_a[:, 0] = lo_a  # exact window ends
            tau_a[:, -1] = hi_a
        else:
            tau_a = lo_c + (hi_c - lo_c) * frac
        cen_a, vel_a = centers[take], vels[take]
        dy0_a, d_a, w_a = _lateral(
            family,
            float(za[0]),
            v1,
            cen_a[:, 0:1],
            cen_a[:, 1:2],
            vel_a[:, 0:1],
            vel_a[:, 1:2],
            rho_a[:, None],
            tau_a,
        )
        g2_a = d_a * d_a
        g1_a = 2.0 * d_a
        g1_a *= dy0_a
        g0_a = dy0_a * dy0_a
        g0_a -= w_a * w_a
        # rows at the leg ends (d = 0) do not depend on alpha; at a grazing re-plan instant
        # the distance deficit is round-off: up to GRAZE_TOL [m] it counts as satisfied
        zero = np.nonzero(d_a == 0.0)
        if zero[0].size:
            graze = (g0_a[zero] < 0.0) & (np.abs(dy0_a[zero]) >= w_a[zero] - GRAZE_TOL)
            if graze.any():
                g0_a[zero[0][graze], zero[1][graze]] = 0.0
        if all_active:
            tau, dy0, d, w, g2, g1, g0 = tau_a, dy0_a, d_a, w_a, g2_a, g1_a, g0_a
        else:  # inactive rows: tau = Dy0 = d = w = 0, (g2, g1, g0) = (0, 0, 1)
            tau, dy0, d, w, g2, g1 = (np.zeros((n, m)) for _ in range(6))
            g0 = np.ones((n, m))
            for full, part in (
                (tau, tau_a),
                (dy0, dy0_a),
                (d, d_a),
                (w, w_a),
                (g2, g2_a),
                (g1, g1_a),
                (g0, g0_a),
            ):
                full[take] = part
        active = np.empty((n, m), dtype=bool)
        active[...] = window_active[:, None]
    out = dict(
        centers=centers, vels=vels, rho=rho, margin_deficit=full_margin - rho, window=window,
        window_active=window_active, angle_window=np.array((psi_lo, psi_hi)).T.copy(), tau=tau,
        active=active, dy0=dy0, d=d, w=w, g2=g2, g1=g1, g0=g0,
    )
    for arr in out.values():
        arr.flags.writeable = False
    return out
