"""Compiled obstacle pass of the ``interval`` solver (optional: numba, extra ``fast``).

The same computation as the numpy pass of :mod:`coverage_opt.trajectory.solvers.interval`
(method notes §4; the module docstring there describes it): per (side, obstacle) row the
sampled roots ``a-`` / ``-a+`` with the ``d = 0`` limits of the leg ends, their minimum, then the
local scan of ``_SCAN`` points and the four shrinking parabolic steps around the best sample,
in the chord-angle form anchored at the window ends (or the general form when some active row
is sampled in time). Written as scalar loops, in the numpy pass's order of operations; only
the sines may differ in the last bit (the C library's against numpy's), so the intervals agree
with the numpy pass to round-off (``tests/trajectory/test_interval_fused.py`` checks 1e-12).

At 5 obstacles x 200 samples the numpy pass is ~300 array operations on arrays of 10--3400
elements, so numpy's per-call overhead, not arithmetic, sets its time; the loops here do the
same arithmetic without it. The kernel is compiled on first use (``cache=True``: later
processes load it from numba's cache); without numba the solver
uses the numpy pass. This module imports numba: import it only when numba is installed
(:func:`coverage_opt.trajectory.solvers.interval.numba_available`).
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from coverage_opt.trajectory.clearance import _unit_grid
from coverage_opt.types import FloatArray

__all__ = ["obstacle_intervals_jit", "front_jit", "settle_jit"]


def _njit(fun: Any) -> Any:
    """numba's ``njit``, cached, with numpy's division semantics (``x / 0`` is inf or nan)."""
    return numba.njit(cache=True, nogil=True, error_model="numpy")(fun)


def obstacle_intervals_jit(
    problem: Any, scan_offsets: FloatArray, parabolic_steps: int, singular: float, graze: float
) -> tuple[FloatArray, FloatArray]:
    """``(a_lo, a_hi)`` per obstacle, as :func:`~coverage_opt.trajectory.solvers.interval.
    obstacle_intervals` (``p = 1`` problems with at least one obstacle)."""
    fam = problem.family
    lo, hi = _kernel(
        problem.lateral0,
        problem.lateral1,
        problem.half_width,
        problem.window_active,
        problem.angle_window,
        problem.window,
        _unit_grid(problem.n_samples),
        problem.tau,
        problem.obstacle_center,
        problem.obstacle_velocity,
        problem.margin,
        fam.base,
        float(problem.z_now[0]),
        float(problem.v1),
        float(fam.length),
        float(problem.horizon),
        scan_offsets,
        int(parabolic_steps),
        float(singular),
        float(graze),
    )
    return lo, hi



@_njit
def _fmax(a: float, b: float) -> float:
    if a != a:
        return b
    if b != b:
        return a
    return a if a >= b else b

@_njit
def _value_angular(u, k):
    hu = 0.5 * u
    s = math.sin(hu + 0.5 * k[9]) * math.sin(hu + -0.5 * k[9])
    s = s * (-2.0 * k[1])
    s = s + k[10]
    r = math.sin(hu + 0.5 * k[11]) * math.sin(hu + -0.5 * k[11])
    r = r * (2.0 * k[1])
    r = r + k[12]
    acc = k[2] * s
    acc = acc + k[3]
    acc = acc * s
    acc = acc + k[4]
    acc = acc * s
    acc = acc + k[5]
    acc = acc * s
    acc = acc + k[6]
    acc = acc * s
    acc = acc + k[7]
    acc = acc - k[8] * math.sin(u)
    dd = s * r
    d3 = dd * dd
    d3 = d3 * dd
    if d3 > 0.0:
        return acc / d3
    return math.inf

@_njit
def _value_general(u, g, base, z0, v1, horizon, ks):
    # g: cx, cy, vx, vy, rho, sign, psi0, psi1, t0, t1, angular
    cx, cy, vx, vy, rho, sign = g[0], g[1], g[2], g[3], g[4], g[5]
    if g[10] > 0.0:
        p0, p1 = g[6], g[7]
        scale = 2.0 * rho / (v1 - vx)
        since = g[8] - scale * math.sin(0.5 * (u + p0)) * math.sin(0.5 * (u - p0))
        left = (horizon - g[9]) + scale * math.sin(0.5 * (u + p1)) * math.sin(0.5 * (u - p1))
    else:
        since = u
        left = horizon - u
    tau = since
    z1 = z0 + v1 * tau
    s = since * ks
    r = left * ks
    bb = ((((base[5] * s + base[4]) * s + base[3]) * s + base[2]) * s + base[1]) * s + base[0]
    dx = z1 - cx - vx * tau
    if g[10] > 0.0:
        w = rho * abs(math.sin(u))
    else:
        w = math.sqrt(max(rho * rho - dx * dx, 0.0))
    dd = s * r
    val = (sign * (bb - cy - vy * tau) - w) / (dd * dd * dd)
    if not (s > 0.0 and r > 0.0) or val != val:
        return math.inf
    return val

@_njit
def _evaluate(u, general, k, g, base, z0, v1, horizon, ks):
    if general:
        return _value_general(u, g, base, z0, v1, horizon, ks)
    return _value_angular(u, k)

@_njit
def _kernel(
    dy0, d, w, window_active, psi, window, frac, tau, center, velocity, rho, base,
    z0, v1, length, horizon, offsets, steps, singular, graze,
):
    n, m = d.shape
    rows = 2 * n
    best = np.empty(rows)
    jj = np.zeros(rows, dtype=np.int64)
    # ---- sampled roots and their minimum (first index of the minimum, as argmin); both
    # sides of an obstacle in one pass over its samples (the same values as one pass each)
    for i in range(n):
        r0, r1 = i, n + i
        if not window_active[i]:
            best[r0] = math.inf
            best[r1] = math.inf
            continue
        bv0 = bv1 = math.inf
        bj0 = bj1 = 0
        for j in range(m):
            dj = d[i, j]
            dz = dy0[i, j]
            wj = w[i, j]
            if dj == 0.0:
                inside = abs(dz) < wj - graze
                lim = math.inf if dz >= 0.0 else -math.inf
                if inside:
                    f0 = -math.inf
                    f1 = -math.inf
                else:
                    f0 = lim
                    f1 = -lim
            else:
                inv = -1.0 / dj
                f0 = (dz - wj) * inv
                f1 = (-(dz + wj)) * inv
            if j == 0 or f0 < bv0:
                bv0 = f0
                bj0 = j
            if j == 0 or f1 < bv1:
                bv1 = f1
                bj1 = j
        best[r0] = bv0
        jj[r0] = bj0
        best[r1] = bv1
        jj[r1] = bj1
    out = best.copy()
    angular_all = True
    for i in range(n):
        if not (psi[i, 0] == psi[i, 0]):
            angular_all = False
    general = False
    if not angular_all:
        for r in range(rows):
            i = r % n
            if math.isfinite(best[r]) and not (psi[i, 0] == psi[i, 0]):
                general = True
    ks = v1 / length
    k = np.empty(13)
    g = np.empty(11)
    nscan = offsets.size
    stencil = np.empty(3)
    fs = np.empty(3)
    spread = np.empty(3)
    for r in range(rows):
        if not math.isfinite(best[r]):
            continue
        i = r % n
        sg = 1.0 if r < n else -1.0
        ang = psi[i, 0] == psi[i, 0]
        if ang:
            p0, p1 = psi[i, 0], psi[i, 1]
        else:
            p0, p1 = window[i, 0], window[i, 1]
        lo_u, hi_u = min(p0, p1), max(p0, p1)
        if ang:
            start = psi[i, 0] + (psi[i, 1] - psi[i, 0]) * frac[jj[r]]
        else:
            start = tau[i, jj[r]]
        h = (hi_u - lo_u) / (m - 1)
        # the row's constants (_stencil_constants, _value_general)
        cx, cy = center[i, 0], center[i, 1]
        vx, vy = velocity[i, 0], velocity[i, 1]
        rr = rho[i]
        scale = ks / (v1 - vx)
        k[0] = (cx - z0) * scale
        k[1] = rr * scale
        k[2] = sg * base[5]
        k[3] = sg * base[4]
        k[4] = sg * base[3]
        k[5] = sg * base[2]
        k[6] = sg * (base[1] - vy / ks)
        k[7] = sg * (base[0] - cy)
        k[8] = rr
        k[9] = psi[i, 0]
        k[10] = window[i, 0] * ks
        k[11] = psi[i, 1]
        k[12] = (horizon - window[i, 1]) * ks
        g[0], g[1], g[2], g[3], g[4], g[5] = cx, cy, vx, vy, rr, sg
        g[6], g[7], g[8], g[9] = psi[i, 0], psi[i, 1], window[i, 0], window[i, 1]
        g[10] = 1.0 if ang else 0.0
        # local scan of the two grid cells around the best sample
        o = best[r]
        bf = math.inf
        b = start
        firstp = True
        for q in range(nscan):
            x = min(max(start + offsets[q] * h, lo_u), hi_u)
            f = _evaluate(x, general, k, g, base, z0, v1, horizon, ks)
            if firstp or f < bf:
                bf = f
                b = x
                firstp = False
        o = min(o, bf)
        step = h / (0.5 * (nscan - 1))
        spread[0], spread[1], spread[2] = -step, 0.0 * step, step
        for _ in range(steps):
            for q in range(3):
                stencil[q] = min(max(b + spread[q], lo_u), hi_u)
                fs[q] = _evaluate(stencil[q], general, k, g, base, z0, v1, horizon, ks)
            fa, fb, fc = fs[0], fs[1], fs[2]
            o = min(o, min(fa, min(fb, fc)))
            ba = b - stencil[0]
            bc = b - stencil[2]
            pp = ba * (fb - fc)
            qq = bc * (fb - fa)
            pmq = pp - qq
            v = b - (ba * pp - bc * qq) / (2.0 * pmq)
            regular = _fmax(fa, fc) - fb <= singular * (1.0 + abs(fb))
            regular = regular and math.isfinite(v) and pmq < 0.0
            if regular:
                bn = v
            else:
                q_best = 0
                if fs[1] < fs[q_best]:
                    q_best = 1
                if fs[2] < fs[q_best]:
                    q_best = 2
                bn = stencil[q_best]
            bn = min(max(bn, stencil[0]), stencil[2])
            factor = _fmax(0.1, abs(bn - b) / spread[2])
            for q in range(3):
                spread[q] = spread[q] * factor
            b = bn
        fl = _evaluate(b, general, k, g, base, z0, v1, horizon, ks)
        if math.isfinite(fl):
            o = min(o, fl)
        out[r] = o
    lo = np.empty(n)
    hi = np.empty(n)
    for i in range(n):
        if window_active[i]:
            lo[i] = out[i]
            hi[i] = -out[n + i]
        else:
            lo[i] = math.inf
            hi[i] = -math.inf
    return lo, hi


# ---------------------------------------------------------------------------- steering
@_njit
def heading_range_jit(b1, d1, bound):
    """The chart guard's closed range ``(lo, hi)`` (``lo > hi``: empty), as
    :func:`~coverage_opt.trajectory.solvers.interval.heading_range`."""
    lo = -math.inf
    hi = math.inf
    for j in range(b1.size):
        if d1[j] == 0.0:
            if abs(b1[j]) > bound:
                return math.inf, -math.inf
            continue
        ra = (-bound - b1[j]) / d1[j]
        rb = (bound - b1[j]) / d1[j]
        lo = max(lo, min(ra, rb))
        hi = min(hi, max(ra, rb))
    return lo, hi


@_njit
def steering_outer_jit(b1, d1, kk, curv_base, curv_dir, w_lo, w_hi, left, right, exact):
    """The outer (Bernoulli minorant) steering intervals of every row, in place, as
    ``_Steering.outer`` (rows ``j`` and ``k + j``: ``+F''`` and ``-F''`` at sample ``j``)."""
    k = b1.size
    for side in range(2):
        sg = 1.0 if side == 0 else -1.0
        for j in range(k):
            r = side * k + j
            b2 = sg * curv_base[j]
            d2 = sg * curv_dir[j]
            if d1[j] == 0.0:
                # phi = c - d2 alpha is linear: forbidden where phi < 0 (a ray, all, none)
                c = kk[j] * (1.0 + b1[j] * b1[j]) ** 1.5 - b2
                root = c / d2
                up = d2 > 0.0
                dn = d2 < 0.0
                bad = d2 == 0.0 and c < 0.0
                left[r] = root if up else (-math.inf if (dn or bad) else math.inf)
                right[r] = root if dn else (math.inf if (up or bad) else -math.inf)
                exact[r] = True
                continue
            qa = 1.5 * kk[j] * d1[j] * d1[j]
            qb = 3.0 * kk[j] * b1[j] * d1[j] - d2
            qc = kk[j] * (1.0 + 1.5 * b1[j] * b1[j]) - b2
            disc = qb * qb - 4.0 * qa * qc
            cand = disc > 0.0
            if cand:
                qq = -0.5 * (qb + math.copysign(math.sqrt(disc), qb))
                r1 = qq / qa
                r2 = qc / qq
                lo_b = min(r1, r2)
                hi_b = max(r1, r2)
                cand = hi_b >= w_lo and lo_b <= w_hi
            if cand:
                left[r] = lo_b
                right[r] = hi_b
                exact[r] = False
            else:
                left[r] = math.inf
                right[r] = -math.inf
                exact[r] = True


@_njit
def steering_refine_jit(rows, b1s, d1s, kks, curv_base, curv_dir, left, right, exact, steps):
    """Exact intervals of the outer rows ``rows``, in place, as ``_Steering.refine``: the
    minimum of the convex ``phi`` in closed form (existence), then Newton from the minorant's
    roots (monotone, never crossing the exact roots); an end stops once its step is below
    ``1e-12 (1 + |x|)``."""
    k = b1s.size
    for t in range(rows.size):
        row = rows[t]
        col = row % k
        sg = 1.0 if row < k else -1.0
        b1, d1, kk = b1s[col], d1s[col], kks[col]
        b2 = sg * curv_base[col]
        d2 = sg * curv_dir[col]
        q = d2 / (3.0 * kk * d1)
        sq = q * q
        u_min = math.sqrt(0.5 * (math.sqrt(1.0 + 4.0 * sq) - 1.0))
        if q < 0.0:
            u_min = -u_min
        elif q == 0.0:
            u_min = 0.0 * u_min
        x_min = (u_min - b1) / d1
        phi_min = kk * (1.0 + u_min * u_min) ** 1.5 - (b2 + d2 * x_min)
        c3 = 3.0 * kk * d1
        ends = (min(left[row], x_min), max(right[row], x_min))
        out = np.empty(2)
        for e in range(2):
            x = ends[e]
            for _ in range(steps):
                u = b1 + d1 * x
                rr = 1.0 + u * u
                sr = math.sqrt(rr)
                step = (kk * rr * sr - b2 - d2 * x) / (c3 * u * sr - d2)
                if not math.isfinite(step):
                    step = 0.0
                x -= step
                if abs(step) <= 1e-12 * (1.0 + abs(x)):
                    break
            out[e] = x
        if phi_min < 0.0:
            left[row] = out[0]
            right[row] = out[1]
        else:
            left[row] = math.inf
            right[row] = -math.inf
        exact[row] = True


# ---------------------------------------------------------------------------- selection, rate
@_njit
def merge_intervals_jit(left, right):
    """Disjoint union of the open intervals ``(left_i, right_i)`` (empty ones dropped), as
    :func:`~coverage_opt.trajectory.solvers.selection.merge_intervals`."""
    keep = left < right
    lo = left[keep]
    hi = right[keep]
    if lo.size == 0:
        return lo, hi
    order = np.argsort(lo, kind="mergesort")
    out_lo = np.empty(lo.size)
    out_hi = np.empty(lo.size)
    g = 0
    out_lo[0] = lo[order[0]]
    reach = hi[order[0]]
    for t in range(1, lo.size):
        a = lo[order[t]]
        b = hi[order[t]]
        if a >= reach:  # touching intervals stay apart: the common end is allowed
            out_hi[g] = reach
            g += 1
            out_lo[g] = a
            reach = b
        elif b > reach:
            reach = b
    out_hi[g] = reach
    return out_lo[: g + 1].copy(), out_hi[: g + 1].copy()


@_njit
def rate_violations_jit(base, dirn, alpha, v1, wheelbase, limit, rtol):
    """``|u2(alpha)| - rate_limit > rtol rate_limit`` at every rate sample (the formula of
    :func:`coverage_opt.motion.vehicle.steer_rate`, same order of operations)."""
    n = limit.size
    out = np.empty(n, dtype=np.bool_)
    for j in range(n):
        f1 = base[0, j] + alpha * dirn[0, j]
        f2 = base[1, j] + alpha * dirn[1, j]
        f3 = base[2, j] + alpha * dirn[2, j]
        s = 1.0 + f1 * f1
        num = f3 * s - 3.0 * f1 * f2 * f2
        den = s * s * s + wheelbase * wheelbase * f2 * f2
        u2 = wheelbase * v1 * num * math.sqrt(s) / den
        out[j] = abs(u2) - limit[j] > rtol * limit[j]
    return out


# ---------------------------------------------------------------------------- one pass
def front_jit(
    problem: Any, st: Any, scan_offsets: FloatArray, parabolic_steps: int, singular: float,
    graze: float, newton_steps: int, prefer_low: bool, tie_rtol: float, rate_rtol: float,
) -> tuple[Any, ...]:
    """One solve up to the steering rate in one compiled call: the obstacle intervals, the
    heading range, the outer steering intervals (into ``st.left``, ``st.right``,
    ``st.exact``), the merge and the lazy steering refinement of :func:`settle_jit`, the
    nearest feasible point (:func:`nearest_jit`) and whether it meets every rate sample
    (:func:`rate_violations_jit`).

    Returns ``(obs_lo, obs_hi, h_lo, h_hi, lo, hi, alpha, side, rate_ok)``: ``side`` 0 free,
    1 low, 2 high, -1 none (``alpha`` nan); the same values as the separate kernels called in
    turn (they are the same compiled functions)."""
    fam = problem.family
    tau = problem.tau
    # the problem's scalars are Python floats (the builder's); float() only where they are not
    obs, h_lo, h_hi, merged, alpha, side, rate_ok = _front(
        problem.lateral0, problem.lateral1, problem.half_width, problem.window_active,
        problem.angle_window, problem.window, _unit_grid(tau.shape[1]), tau,
        problem.obstacle_center, problem.obstacle_velocity, problem.margin, fam.base,
        float(problem.z_now[0]), float(problem.v1), float(fam.xf - fam.x0),
        float(problem.t_arrival - problem.t_now), scan_offsets, parabolic_steps, singular,
        graze, problem.slope_base, problem.slope_dir, problem.steer_bound, problem.curv_base,
        problem.curv_dir, float(problem.heading_bound), st.left, st.right, st.exact,
        float(problem.alpha_star), newton_steps, prefer_low, tie_rtol, problem.rate_base,
        problem.rate_dir, float(problem.vehicle.wheelbase), problem.rate_limit, rate_rtol,
    )
    return obs[0], obs[1], h_lo, h_hi, merged[0], merged[1], alpha, side, rate_ok


@_njit
def _front(
    dy0, d, w, window_active, psi, window, frac, tau, center, velocity, rho, base,
    z0, v1, length, horizon, offsets, steps, singular, graze,
    b1, d1, kk, c2, e2, bound, left, right, exact, target, newton_steps, prefer_low, tie_rtol,
    rate_base, rate_dir, wheelbase, rate_limit, rate_rtol,
):
    n = d.shape[0]
    if n:
        obs_lo, obs_hi = _kernel(
            dy0, d, w, window_active, psi, window, frac, tau, center, velocity, rho, base,
            z0, v1, length, horizon, offsets, steps, singular, graze,
        )
    else:
        obs_lo, obs_hi = np.empty(0), np.empty(0)
    h_lo, h_hi = heading_range_jit(b1, d1, bound)
    steering_outer_jit(b1, d1, kk, c2, e2, h_lo, h_hi, left, right, exact)
    lo, hi = settle_jit(
        obs_lo, obs_hi, h_lo, h_hi, b1, d1, kk, c2, e2, left, right, exact, np.empty(0),
        np.empty(0), target, newton_steps,
    )
    alpha, side = nearest_jit(lo, hi, target, prefer_low, tie_rtol)
    rate_ok = True
    if side >= 0 and rate_limit.size:
        viol = rate_violations_jit(rate_base, rate_dir, alpha, v1, wheelbase, rate_limit, rate_rtol)
        rate_ok = not viol.any()
    # two blocks instead of four arrays (numba boxes each returned array at a cost)
    obs = np.empty((2, n))
    obs[0] = obs_lo
    obs[1] = obs_hi
    merged = np.empty((2, lo.size))
    merged[0] = lo
    merged[1] = hi
    return obs, h_lo, h_hi, merged, alpha, side, rate_ok


@_njit
def nearest_jit(lo, hi, target, prefer_low, tie_rtol):
    """:func:`~coverage_opt.trajectory.solvers.selection.nearest_feasible` (same rule, same
    arithmetic): ``(alpha, side)`` with side 0 free, 1 low, 2 high, -1 none (alpha nan)."""
    c = 0
    while c < lo.size and lo[c] < target:  # searchsorted(lo, target, "left")
        c += 1
    k = c - 1
    if k < 0 or not target < hi[k]:
        return target, 0
    a, b = lo[k], hi[k]
    fin_a, fin_b = math.isfinite(a), math.isfinite(b)
    if not (fin_a or fin_b):
        return math.nan, -1
    if not fin_b:
        return a, 1
    if not fin_a:
        return b, 2
    da, db = target - a, b - target
    tol = tie_rtol * max(1.0, abs(a), abs(b))
    if abs(da - db) <= tol:
        return (a, 1) if prefer_low else (b, 2)
    return (a, 1) if da < db else (b, 2)


@_njit
def settle_jit(
    obs_lo, obs_hi, h_lo, h_hi, b1, d1, kk, c2, e2, left, right, exact, extra_lo, extra_hi,
    target, newton_steps,
):
    """The union of the forbidden intervals, with the steering rows inside the component that
    holds ``target`` made exact (in place), as the interval solver's loop: the intervals in
    its order (obstacles, the heading rays ``(-inf, h_lo)`` and ``(h_hi, inf)``, the steering
    rows, then ``extra`` (the rate samples' exact sets)), merged (:func:`merge_intervals_jit`);
    while the component holding ``target`` meets outer steering rows, those rows are refined
    (:func:`steering_refine_jit`) and the union merged again. Returns the merged ``(lo, hi)``.
    """
    n, k2, ne = obs_lo.size, left.size, extra_lo.size
    tot = n + 2 + k2 + ne
    all_lo = np.empty(tot)
    all_hi = np.empty(tot)
    all_lo[:n] = obs_lo
    all_hi[:n] = obs_hi
    all_lo[n] = -math.inf
    all_hi[n] = h_lo
    all_lo[n + 1] = h_hi
    all_hi[n + 1] = math.inf
    all_lo[n + 2 + k2 :] = extra_lo
    all_hi[n + 2 + k2 :] = extra_hi
    while True:
        all_lo[n + 2 : n + 2 + k2] = left
        all_hi[n + 2 : n + 2 + k2] = right
        lo, hi = merge_intervals_jit(all_lo, all_hi)
        # searchsorted(lo, target, side="left") - 1 (lo sorted, no nan)
        c = 0
        while c < lo.size and lo[c] < target:
            c += 1
        c -= 1
        if c >= 0 and target < hi[c]:
            count = 0
            for r in range(k2):
                if not exact[r] and left[r] < hi[c] and right[r] > lo[c]:
                    count += 1
            if count:
                rows = np.empty(count, dtype=np.int64)
                t = 0
                for r in range(k2):
                    if not exact[r] and left[r] < hi[c] and right[r] > lo[c]:
                        rows[t] = r
                        t += 1
                steering_refine_jit(rows, b1, d1, kk, c2, e2, left, right, exact, newton_steps)
                continue
        return lo, hi
