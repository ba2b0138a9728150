"""Waypoint headings: bisectors, chart margins of the legs, refinement for a wheelbase.

:func:`waypoint_headings` gives every waypoint the bisector heading, :func:`leg_margins`
measures how far each leg stays inside the chained-form chart (guide-point or rear-axle
frame), and :func:`refine_headings` adjusts the headings so that the legs are also joinable in
the rear-axle frames.

* **Headings** (:func:`waypoint_headings`): every waypoint's heading is the **bisector** of the
  incoming and outgoing heading directions (the first waypoint of an open path takes the
  outgoing direction, the last the incoming one). A leg can then be joined by the chained-form
  polynomial in a frame along the leg whenever the turn at each end is below pi: the heading
  differs from the leg direction by half the turn, below pi/2. The walk never turns back on
  itself (no step makes a turn of pi), so this holds for every leg, jump legs included, with one
  exception a forward-driving car cannot avoid: leaving a centre that has a single neighbour (a
  leaf) means going back the way it came. Such a leg is driven in **reverse** (``gears == -1``,
  a cusp at the leaf): the robot keeps facing the leaf and backs out, which is again a chained
  form leg in the frame along the reversed leg direction. Jump paths use a reverse leg only when
  no forward path exists, so reverse legs appear only where a leaf forces them; when the leaf
  ends a straight corridor (e.g. centres chained by collinear bridges on a thin region) the
  robot backs out along the corridor and may reach the next unvisited centre in reverse, still
  facing the leaf, and drives on forward from there. With
  ``wheelbase=l`` the headings are further adjusted (:func:`refine_headings`) so that the legs
  are also joinable in the frames of the rear-axle points, the frames the trajectory stage uses.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.patrol.common import wrap, wrap_arr
from coverage_opt.types import FloatArray, IntArray

__all__ = ["waypoint_headings", "leg_margins", "refine_headings"]


def waypoint_headings(
    points: ArrayLike, gears: ArrayLike, closed: bool, heading: float = 0.0
) -> FloatArray:
    """Heading of every waypoint: the bisector of the incoming and outgoing heading directions.

    The heading direction of a leg is its direction when driven forward and the opposite when
    driven in reverse. An open path's first waypoint takes its outgoing direction and its last
    waypoint its incoming direction; a closed path (first point == last point) gives both the
    bisector of the last and the first leg.

    Parameters
    ----------
    points : array_like, shape (M, 2)
        Waypoint positions [m].
    gears : array_like of int, shape (M - 1,)
        ``+1`` forward, ``-1`` reverse per leg.
    closed : bool
        Whether the path returns to its first point.
    heading : float, optional
        Heading [rad] used when there is a single waypoint.

    Returns
    -------
    numpy.ndarray, shape (M,)
        Headings in [-pi, pi) [rad].

    Examples
    --------
    A 60-degree left turn: the middle waypoint faces 30 degrees.

    >>> th = waypoint_headings([[0, 0], [1, 0], [1.5, 3 ** 0.5 / 2]], [1, 1], closed=False)
    >>> [round(float(t), 6) for t in np.degrees(th)]
    [0.0, 30.0, 60.0]
    """
    p = np.asarray(points, dtype=float)
    g = np.asarray(gears, dtype=float)
    m = p.shape[0]
    if m == 1:
        return np.array([wrap(float(heading))])
    d = np.diff(p, axis=0)
    phi = np.arctan2(d[:, 1], d[:, 0]) + np.where(g < 0, np.pi, 0.0)
    theta = np.empty(m)
    inc, out = phi[:-1], phi[1:]
    theta[1:-1] = inc + 0.5 * wrap_arr(out - inc)
    if closed:
        t = phi[-1] + 0.5 * wrap(float(phi[0] - phi[-1]))
        theta[0] = theta[-1] = t
    else:
        theta[0], theta[-1] = phi[0], phi[-1]
    return wrap_arr(theta)


def leg_margins(
    points: ArrayLike, theta: ArrayLike, gears: ArrayLike, wheelbase: float = 0.0
) -> FloatArray:
    """Chart margin of every leg: ``pi/2`` minus the largest end heading offset [rad].

    The offset is ``|theta - psi|`` (wrapped) at both ends, where ``psi`` is the leg direction
    in the frame the chained form is written in: the guide points' chord when
    ``wheelbase == 0``, otherwise the chord between the **rear-axle points** ``l/2`` behind
    the guide points (the frame of :class:`coverage_opt.motion.frame.LegFrame`). A reverse leg
    counts the heading turned by pi (the robot backs along it). A positive margin means the leg is
    joinable by the chained-form polynomial; the larger the margin, the gentler the leg.

    Parameters
    ----------
    points : array_like, shape (M, 2)
        Waypoint positions [m].
    theta : array_like, shape (M,)
        Headings [rad].
    gears : array_like of int, shape (M - 1,)
        ``+1`` forward, ``-1`` reverse.
    wheelbase : float, optional
        ``l`` [m]; 0 measures in the guide-point frame.

    Returns
    -------
    numpy.ndarray, shape (M - 1,)
        Margins [rad]; ``-inf`` for a leg whose (rear-axle) end points coincide.
    """
    p = np.asarray(points, dtype=float)
    th = np.asarray(theta, dtype=float)
    g = np.asarray(gears, dtype=float)
    flip = np.where(g < 0, np.pi, 0.0)
    return _margins(p[:-1], p[1:], th[:-1] + flip, th[1:] + flip, 0.5 * float(wheelbase))


def _margins(pa: FloatArray, pb: FloatArray, ha: FloatArray, hb: FloatArray, half: float):
    """Vectorised chart margin of legs ``pa -> pb`` with effective headings ``ha``, ``hb``."""
    ax = pa[..., 0] - half * np.cos(ha)
    ay = pa[..., 1] - half * np.sin(ha)
    bx = pb[..., 0] - half * np.cos(hb)
    by = pb[..., 1] - half * np.sin(hb)
    dx, dy = bx - ax, by - ay
    psi = np.arctan2(dy, dx)
    worst = np.maximum(np.abs(wrap_arr(ha - psi)), np.abs(wrap_arr(hb - psi)))
    scale = 1e-9 * np.maximum(1.0, np.maximum(np.abs(pa).max(axis=-1), np.abs(pb).max(axis=-1)))
    return np.where(np.hypot(dx, dy) > scale, 0.5 * np.pi - worst, -np.inf)


def refine_headings(
    points: ArrayLike,
    gears: ArrayLike,
    theta: ArrayLike,
    closed: bool,
    wheelbase: float,
    *,
    sweeps: int = 8,
    candidates: int = 61,
    target: float = math.pi / 6,
) -> FloatArray:
    """Adjust bisector headings so that legs are joinable in their rear-axle frames.

    The trajectory stage plans a leg in the frame of the rear-axle points (``l/2`` behind the
    guide points), whose direction differs from the guide points' chord when the headings at
    the two ends differ; with the bisector headings a leg between two sharp opposite turns can
    then leave the chart (``|theta - psi| >= pi/2``) once ``l`` exceeds about ``1.15 R_c``.
    This heuristic raises the worst margin: coordinate ascent over the waypoints next to legs
    whose margin (the smaller of the guide-frame and the rear-axle-frame margin of
    :func:`leg_margins`) is below ``target``, each heading chosen among ``candidates`` offsets
    in ``(-pi/2, pi/2)`` to maximise the smaller margin of its two legs (ties: the offset
    closest to the current heading). A heading changes only when that improves the margin.

    Parameters
    ----------
    points : array_like, shape (M, 2)
        Waypoint positions [m].
    gears : array_like of int, shape (M - 1,)
        ``+1`` forward, ``-1`` reverse.
    theta : array_like, shape (M,)
        Initial headings [rad] (e.g. :func:`waypoint_headings`).
    closed : bool
        Whether ``points[-1] == points[0]`` is one waypoint (its heading stays shared).
    wheelbase : float
        ``l`` [m], > 0.
    sweeps, candidates : int, optional
        Number of passes and of trial offsets per heading.
    target : float, optional
        Margin [rad] above which a leg is left alone.

    Returns
    -------
    numpy.ndarray, shape (M,)
        Headings [rad].
    """
    p = np.asarray(points, dtype=float)
    g = np.asarray(gears, dtype=float)
    th = np.array(theta, dtype=float)
    m = p.shape[0]
    half = 0.5 * float(wheelbase)
    if m < 2 or half <= 0.0:
        return wrap_arr(th)
    nv = m - 1 if closed else m  # heading variables
    v = th[:nv].copy()
    legs = m - 1
    a_idx = np.arange(legs)
    b_idx = (a_idx + 1) % nv
    flip = np.where(g < 0, np.pi, 0.0)
    pa, pb = p[:-1], p[1:]

    def score(k: IntArray, ha: FloatArray, hb: FloatArray) -> FloatArray:
        rear = _margins(pa[k], pb[k], ha + flip[k], hb + flip[k], half)
        guide = _margins(pa[k], pb[k], ha + flip[k], hb + flip[k], 0.0)
        return np.minimum(rear, guide)

    current = score(a_idx, v[a_idx], v[b_idx])
    weak = np.flatnonzero(current < target)
    if weak.size == 0:
        return wrap_arr(th)
    active = np.zeros(nv, dtype=bool)
    for k in (weak - 1, weak, weak + 1):  # ends of the weak legs and of their neighbours
        ok = (k >= 0) & (k < legs) if not closed else np.ones(k.size, dtype=bool)
        k = k[ok] % legs
        active[a_idx[k]] = True
        active[b_idx[k]] = True
    var = np.flatnonzero(active)
    colour = var % 2
    if closed and nv % 2 == 1:
        colour[var == nv - 1] = 2  # variables nv-1 and 0 share a leg
    offsets = np.linspace(-0.5 * np.pi, 0.5 * np.pi, candidates + 2)[1:-1]
    order = np.argsort(np.abs(offsets), kind="stable")  # ties: smallest change first
    offsets = offsets[order]
    k_in = np.where(var > 0, var - 1, legs - 1 if closed else -1)
    k_out = np.where(var < legs, var, -1)
    if closed:
        k_out = var.copy()
    for _ in range(sweeps):
        changed = False
        for c in range(3):
            sel = colour == c
            if not np.any(sel):
                continue
            j = var[sel]
            cand = v[j][:, None] + offsets[None, :]
            best = np.full(cand.shape, np.inf)
            cur = np.full(j.size, np.inf)
            kin, kout = k_in[sel], k_out[sel]
            has = kin >= 0
            if np.any(has):
                k = kin[has]
                left = v[a_idx[k]][:, None]
                best[has] = np.minimum(best[has], score(k[:, None], left, cand[has]))
                cur[has] = np.minimum(cur[has], score(k, v[a_idx[k]], v[j[has]]))
            has = kout >= 0
            if np.any(has):
                k = kout[has]
                right = v[b_idx[k]][:, None]
                best[has] = np.minimum(best[has], score(k[:, None], cand[has], right))
                cur[has] = np.minimum(cur[has], score(k, v[j[has]], v[b_idx[k]]))
            pick = np.argmax(best, axis=1)
            gain = best[np.arange(j.size), pick] > cur + 1e-12
            if np.any(gain):
                v[j[gain]] = cand[np.flatnonzero(gain), pick[gain]]
                changed = True
        if not changed:
            break
    out = np.empty(m)
    out[:nv] = v
    if closed:
        out[-1] = v[0]
    return wrap_arr(out)
