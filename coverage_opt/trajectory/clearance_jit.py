"""Compiled sample rows of :func:`coverage_opt.trajectory.clearance.clearance_rows` (numba,
extra ``fast``).

From the windows and the cosines of the chord-angle samples (computed by numpy, so that the
transcendental function is numpy's on every machine) it computes, per sample, the time ``tau``,
the lateral pieces ``(Dy0, d, w)``, the clearance quadratic ``(g2, g1, g0)`` with the graze rule
at the leg ends, and the constant inactive rows, in one loop: the same arithmetic in the same
order as the numpy code (``+``, ``*``, ``/`` and ``sqrt`` are correctly rounded, and numba does
not contract them into fused multiply-adds without ``fastmath``), so the arrays are bit-for-bit
those of the numpy path (``tests/trajectory/test_interval_kernel.py`` checks the builder against
``tests/problem_reference.py`` bit for bit). This module imports numba: import it only when
numba is installed.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["sample_rows_jit"]


@numba.njit(cache=True, nogil=True, error_model="numpy")
def sample_rows_jit(
    cosang, frac, lo, hi, rho, offset, rel, angular, window_active, any_angular,
    centers, vels, base, ncoef, x0, length, z0, v1, graze,
):
    """``tau, dy0, d, w, g2, g1, g0``, each (n, m), as the numpy path of ``clearance_rows``."""
    n, m = lo.size, frac.size
    tau = np.zeros((n, m))
    dy0 = np.zeros((n, m))
    d = np.zeros((n, m))
    w = np.zeros((n, m))
    g2 = np.zeros((n, m))
    g1 = np.zeros((n, m))
    g0 = np.ones((n, m))
    for i in range(n):
        if not window_active[i]:
            continue
        lo_i, hi_i, rho_i = lo[i], hi[i], rho[i]
        cx, cy, vx, vy = centers[i, 0], centers[i, 1], vels[i, 0], vels[i, 1]
        for j in range(m):
            if angular[i]:
                t = (rho_i * cosang[i, j] - offset[i]) / rel[i]
                if not (t >= lo_i or t != t):  # np.maximum(t, lo)
                    t = lo_i
                if not (t <= hi_i or t != t):  # np.minimum(t, hi)
                    t = hi_i
            else:
                t = lo_i + (hi_i - lo_i) * frac[j]
            if any_angular:  # exact window ends (the numpy path sets them when any row is angular)
                if j == 0:
                    t = lo_i
                elif j == m - 1:
                    t = hi_i
            tau[i, j] = t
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
    return tau, dy0, d, w, g2, g1, g0
