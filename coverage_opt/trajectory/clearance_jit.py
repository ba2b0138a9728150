"""Compiled windows and sample rows of :func:`coverage_opt.trajectory.clearance.clearance_rows`
(numba, extra ``fast``).

:func:`windows_jit` computes the per-obstacle pieces (current distance, margin with the
inherited deficit, time window, chord cosines of its ends, whether it is sampled in the chord
angle) from the obstacles' numbers; :func:`angles_jit` the chord angles of the samples from those of
the window ends (``numpy.arccos``); :func:`sample_rows_jit`, from the windows and the cosines of
the chord-angle samples (``numpy.cos``: every transcendental function is numpy's, on every
machine), computes, per sample, the time ``tau``, the lateral pieces ``(Dy0, d, w)``, the
clearance quadratic ``(g2, g1, g0)`` with the graze rule at the leg ends, and the constant
inactive rows, in one loop. Each is the same arithmetic in the same order as the numpy code
(``+``, ``*``, ``/`` and ``sqrt`` are correctly rounded, and numba does not contract them into
fused multiply-adds without ``fastmath``; ``numpy.maximum``/``minimum`` are mirrored with their
nan propagation and their choice between equal operands, which decides the sign of a zero), so
the arrays are bit-for-bit those of the numpy path (``tests/trajectory/test_interval_fused.py``
compares the two paths, ``tests/trajectory/test_interval_kernel.py`` the builder with
``tests/problem_reference.py``, bit for bit). This module imports numba: import it only when
numba is installed.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["windows_jit", "angles_jit", "sample_rows_jit"]


@numba.njit(cache=True, nogil=True, inline="always")
def _np_maximum(a, b):
    """``numpy.maximum`` of two floats: a nan operand wins, equal operands give ``b``."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a > b else b


@numba.njit(cache=True, nogil=True, inline="always")
def _np_minimum(a, b):
    """``numpy.minimum`` of two floats: a nan operand wins, equal operands give ``b``."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a < b else b


@numba.njit(cache=True, nogil=True, error_model="numpy")
def windows_jit(flat, z1_now, z4_now, pad, max_deficit, v1, horizon, min_sweep):
    """Per obstacle, as the numpy path of ``clearance_rows``, from ``flat`` (n, 5): the rows
    ``(cx, cy, vx, vy, r)`` of the measured obstacles.

    Returns ``(pairs, per, flags, any_angular)``: ``pairs`` (4, n, 2) holds the centres, the
    velocities, the clipped chord cosines of the window ends (their ``arccos`` is the
    problem's ``angle_window``) and the window (nan rows when empty); ``per`` (6, n) the rows
    ``full_margin, rho, full_margin - rho, rel, lo, hi``; ``flags`` (2, n) bool the rows
    ``window_active, angular``; whether any row is angular. (Few arrays: numba boxes each
    returned array at a cost; the problem's arrays are views of these blocks.) The current
    distance is ``math.hypot`` (the C library's ``hypot``, as ``numpy.hypot``).
    """
    n = flat.shape[0]
    pairs = np.empty((4, n, 2))
    centers, vels, ends, window = pairs[0], pairs[1], pairs[2], pairs[3]
    per = np.empty((6, n))
    flags = np.empty((2, n), dtype=np.bool_)
    any_angular = False
    for i in range(n):
        cx, cy, vx, vy = flat[i, 0], flat[i, 1], flat[i, 2], flat[i, 3]
        centers[i, 0] = cx
        centers[i, 1] = cy
        vels[i, 0] = vx
        vels[i, 1] = vy
        f = flat[i, 4] + pad
        off = z1_now - cx  # Dx at tau = 0
        dist = math.hypot(off, z4_now - cy)
        # inherited deficit: the margin is lowered to the current distance
        r = dist if (dist < f and f - dist <= max_deficit) else f
        rl = v1 - vx
        t0 = (-r - off) / rl
        t1 = (r - off) / rl
        a = _np_minimum(t0, t1)
        b = _np_maximum(t0, t1)
        if rl == 0.0:  # no relative x motion: whole horizon or never
            if abs(off) <= r:
                a, b = 0.0, horizon
            else:
                a, b = np.inf, -np.inf
        a = _np_maximum(a, 0.0)
        b = _np_minimum(b, horizon)
        act = a <= b
        if act:
            window[i, 0] = a
            window[i, 1] = b
        else:
            a, b = 0.0, 0.0
            window[i, 0] = np.nan
            window[i, 1] = np.nan
        c0 = (off + rl * a) / r
        c1 = (off + rl * b) / r
        per[0, i] = f
        per[1, i] = r
        per[2, i] = f - r
        per[3, i] = rl
        per[4, i] = a
        per[5, i] = b
        ends[i, 0] = _np_minimum(_np_maximum(c0, -1.0), 1.0)
        ends[i, 1] = _np_minimum(_np_maximum(c1, -1.0), 1.0)
        ang = act and (abs(rl) * (b - a) > min_sweep * r) and not rl == 0.0
        flags[0, i] = act
        flags[1, i] = ang
        any_angular = any_angular or ang
    return pairs, per, flags, any_angular


@numba.njit(cache=True, nogil=True, error_model="numpy")
def angles_jit(psi, angular, frac):
    """Chord angles of the samples, ``psi_lo + (psi_hi - psi_lo) * frac`` (numpy's operation
    order), of the angular rows only, in row order: shape (number of angular rows, m) (the
    cosines are numpy's, of these rows only). ``psi`` (n, 2) of the other rows is set to nan
    in place."""
    n, m = angular.size, frac.size
    k = 0
    for i in range(n):
        if angular[i]:
            k += 1
    angle = np.empty((k, m))
    row = 0
    for i in range(n):
        if not angular[i]:
            psi[i, 0] = np.nan
            psi[i, 1] = np.nan
            continue
        lo = psi[i, 0]
        span = psi[i, 1] - lo
        for j in range(m):
            angle[row, j] = lo + span * frac[j]
        row += 1
    return angle


@numba.njit(cache=True, nogil=True, error_model="numpy")
def sample_rows_jit(
    cosang, frac, lo, hi, rho, rel, angular, window_active, any_angular,
    centers, vels, base, ncoef, x0, length, z0, v1, graze,
):
    """``tau, dy0, d, w, g2, g1, g0`` stacked, shape (7, n, m), and ``active`` (n, m) bool, as
    the numpy path of ``clearance_rows``; ``cosang`` holds the sample cosines of the angular
    rows only, in row order (:func:`angles_jit`)."""
    n, m = lo.size, frac.size
    rows = np.empty((7, n, m))  # every entry written below (one pass over the block)
    tau, dy0, d, w, g2, g1, g0 = rows[0], rows[1], rows[2], rows[3], rows[4], rows[5], rows[6]
    active = np.empty((n, m), dtype=np.bool_)
    slot = 0
    for i in range(n):
        active[i, :] = window_active[i]
        if not window_active[i]:  # inactive rows: tau = Dy0 = d = w = 0, (g2, g1, g0) = (0, 0, 1)
            for q in range(6):
                rows[q, i, :] = 0.0
            g0[i, :] = 1.0
            continue
        lo_i, hi_i, rho_i = lo[i], hi[i], rho[i]
        cx, cy, vx, vy = centers[i, 0], centers[i, 1], vels[i, 0], vels[i, 1]
        if angular[i]:  # this row's cosines are the next row of cosang
            off_i, rel_i = z0 - cx, rel[i]  # Dx at tau = 0
            for j in range(m):
                t = (rho_i * cosang[slot, j] - off_i) / rel_i
                tau[i, j] = _np_minimum(_np_maximum(t, lo_i), hi_i)
            slot += 1
        else:
            for j in range(m):
                tau[i, j] = lo_i + (hi_i - lo_i) * frac[j]
        if any_angular:  # exact window ends (the numpy path sets them when any row is angular)
            tau[i, 0] = lo_i
            tau[i, m - 1] = hi_i
        for j in range(m):
            t = tau[i, j]
            # _lateral
            z1 = z0 + v1 * t
            s = (z1 - x0) / length
            if s == s:  # np.clip(s, 0, 1), nan kept
                s = s if s > 0.0 else 0.0
                s = s if s < 1.0 else 1.0
            acc = base[ncoef - 1]
            for c in range(ncoef - 2, -1, -1):
                acc = acc * s
                acc = acc + base[c]
            dd = s * (s - 1.0)
            dd = dd * dd * dd
            dx = z1 - (cx + vx * t)
            dy = acc - (cy + vy * t)
            q = rho_i * rho_i - dx * dx
            if q < 0.0:  # np.maximum(q, 0.0)
                q = 0.0
            ww = math.sqrt(q)
            dy0[i, j] = dy
            d[i, j] = dd
            w[i, j] = ww
            g2[i, j] = dd * dd
            g1[i, j] = 2.0 * dd * dy
            gg = dy * dy - ww * ww
            # rows at the leg ends (d = 0) do not depend on alpha; at a grazing re-plan instant
            # the distance deficit is round-off: up to graze [m] it counts as satisfied
            if dd == 0.0 and gg < 0.0 and abs(dy) >= ww - graze:
                gg = 0.0
            g0[i, j] = gg
    return rows, active
