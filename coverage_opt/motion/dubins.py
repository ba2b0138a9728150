"""Dubins paths: the shortest forward path of bounded curvature between two poses.

Used by the closed-loop simulation to join poses that one chained-form leg cannot (the start
heading or the goal heading too far off the leg direction): the Dubins path is cut into pieces
-- arcs of at most ``pi/3`` and straight segments -- whose end poses are drivable legs.

The six words (LSL, RSR, LSR, RSL, RLR, LRL) follow Shkel & Lumelsky, "Classification of the
Dubins set" (2001), in the normalised form with ``d = D / R``, ``a = theta0 - phi``,
``b = theta1 - phi``; every candidate is checked by integrating its segments
(:func:`dubins_end`), so a wrong formula can only drop a candidate, never return a wrong path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError
from coverage_opt.types import Pose
from coverage_opt.validate import positive

__all__ = [
    "WORDS",
    "WORD_TURNS",
    "dubins_words",
    "DubinsPath",
    "dubins_path",
    "dubins_paths",
    "dubins_end",
    "dubins_waypoints",
    "dubins_sample",
]

_TWO_PI = 2.0 * math.pi

WORDS: tuple[str, ...] = ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL")
"""The six Dubins words, in the order of :func:`dubins_words`' second axis."""

WORD_TURNS = np.array([[ch != "S" for ch in w] for w in WORDS])
"""(6, 3) bool: which segments of each word of :data:`WORDS` are arcs."""
WORD_TURNS.flags.writeable = False


def _mod(a: float) -> float:
    """``a`` modulo 2 pi in ``[0, 2 pi)``; a rounding error below 2 pi counts as 0 (otherwise
    equal headings that differ in the last bit would cost a full circle)."""
    m = a % _TWO_PI
    return 0.0 if m > _TWO_PI - 1e-12 else m


@dataclass(frozen=True, slots=True)
class DubinsPath:
    """A Dubins path: three segments ``word[i]`` in ``"LSR"`` of lengths ``lengths[i]``.

    Attributes
    ----------
    start : Pose
    radius : float
        Turning radius ``R`` [m].
    word : str
        Three letters: ``L`` (left arc), ``S`` (straight), ``R`` (right arc).
    lengths : (float, float, float)
        Segment lengths in units of ``R`` (arc angles [rad] for ``L``/``R``).
    """

    start: Pose
    radius: float
    word: str
    lengths: tuple[float, float, float]

    @property
    def length(self) -> float:
        """Total length [m]."""
        return self.radius * sum(self.lengths)


def _step(pose: tuple[float, float, float], kind: str, length: float, radius: float):
    x, y, th = pose
    if kind == "S":
        return x + radius * length * math.cos(th), y + radius * length * math.sin(th), th
    sign = 1.0 if kind == "L" else -1.0
    th2 = th + sign * length
    x2 = x + sign * radius * (math.sin(th2) - math.sin(th))
    y2 = y - sign * radius * (math.cos(th2) - math.cos(th))
    return x2, y2, th2


def dubins_end(path: DubinsPath) -> Pose:
    """End pose of a Dubins path (integrating its segments).

    Examples
    --------
    >>> p = DubinsPath(Pose(0.0, 0.0, 0.0), 1.0, "LSL", (math.pi / 2, 2.0, 0.0))
    >>> e = dubins_end(p)
    >>> round(e.x, 9), round(e.y, 9), round(e.theta, 9)
    (1.0, 3.0, 1.570796327)
    """
    pose = (path.start.x, path.start.y, path.start.theta)
    for kind, length in zip(path.word, path.lengths, strict=True):
        pose = _step(pose, kind, length, path.radius)
    return Pose(pose[0], pose[1], math.remainder(pose[2], _TWO_PI))


def _candidates(d: float, a: float, b: float) -> list[tuple[str, tuple[float, float, float]]]:
    sa, ca, sb, cb = math.sin(a), math.cos(a), math.sin(b), math.cos(b)
    cab = math.cos(a - b)
    # 2 - 2 cos(a - b) written as 4 sin^2((a - b) / 2): no cancellation when a ~ b, so that the
    # straight word of a short leg keeps its length (2 + d^2 - 2 cab is 0 for d < 1e-8)
    h2 = 4.0 * math.sin(0.5 * (a - b)) ** 2
    out: list[tuple[str, tuple[float, float, float]]] = []
    # LSL
    p2 = d * d + h2 + 2.0 * d * (sa - sb)
    if p2 >= 0.0:
        tmp = math.atan2(cb - ca, d + sa - sb)
        out.append(("LSL", (_mod(-a + tmp), math.sqrt(p2), _mod(b - tmp))))
    # RSR
    p2 = d * d + h2 + 2.0 * d * (sb - sa)
    if p2 >= 0.0:
        tmp = math.atan2(ca - cb, d - sa + sb)
        out.append(("RSR", (_mod(a - tmp), math.sqrt(p2), _mod(-b + tmp))))
    # LSR
    p2 = d * d - h2 + 2.0 * d * (sa + sb)
    if p2 >= 0.0:
        p = math.sqrt(p2)
        tmp = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        out.append(("LSR", (_mod(-a + tmp), p, _mod(-_mod(b) + tmp))))
    # RSL
    p2 = d * d - h2 - 2.0 * d * (sa + sb)
    if p2 >= 0.0:
        p = math.sqrt(p2)
        tmp = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        out.append(("RSL", (_mod(a - tmp), p, _mod(b - tmp))))
    # RLR
    tmp = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sa - sb)) / 8.0
    if abs(tmp) <= 1.0:
        p = _mod(_TWO_PI - math.acos(tmp))
        t = _mod(a - math.atan2(ca - cb, d - sa + sb) + p / 2.0)
        out.append(("RLR", (t, p, _mod(a - b - t + p))))
    # LRL
    tmp = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sb - sa)) / 8.0
    if abs(tmp) <= 1.0:
        p = _mod(_TWO_PI - math.acos(tmp))
        t = _mod(-a - math.atan2(ca - cb, d + sa - sb) + p / 2.0)
        out.append(("LRL", (t, p, _mod(_mod(b) - a - t + p))))
    return out


def dubins_paths(start: Pose, goal: Pose, radius: float, tol: float = 1e-6) -> list[DubinsPath]:
    """Every Dubins word joining ``start`` to ``goal`` with radius ``radius``, shortest first.

    The same candidates :func:`dubins_path` chooses from (each integrated and kept only if it
    ends at ``goal`` within ``tol`` relative to ``radius``); callers with further constraints
    (e.g. staying inside a region) pick among them.

    Examples
    --------
    >>> ps = dubins_paths(Pose(0.0, 0.0, 0.0), Pose(10.0, 0.0, 0.0), 1.0)
    >>> ps[0].word[1], len(ps) >= 2, ps[0].length <= ps[-1].length
    ('S', True, True)
    """
    radius = positive(radius, "radius", unit="m")
    dx, dy = goal.x - start.x, goal.y - start.y
    d = math.hypot(dx, dy) / radius
    if d <= 1e-9 and abs(math.remainder(goal.theta - start.theta, _TWO_PI)) <= 1e-9:
        return [DubinsPath(start, radius, "LSL", (0.0, 0.0, 0.0))]
    phi = math.atan2(dy, dx) if d > 0 else 0.0
    a, b = _mod(start.theta - phi), _mod(goal.theta - phi)
    out = []
    for word, lengths in _candidates(d, a, b):
        cand = DubinsPath(start, radius, word, lengths)
        end = dubins_end(cand)
        err = math.hypot(end.x - goal.x, end.y - goal.y) / radius
        err += abs(math.remainder(end.theta - goal.theta, _TWO_PI))
        if err <= tol:
            out.append(cand)
    out.sort(key=lambda p: p.length)
    return out


def dubins_sample(path: DubinsPath, step: float) -> list[Pose]:
    """Poses along a Dubins path at most ``step`` [m] apart, both ends included."""
    step = positive(step, "step", unit="m")
    out = [path.start]
    pose = (path.start.x, path.start.y, path.start.theta)
    for kind, length in zip(path.word, path.lengths, strict=True):
        if length <= 0.0:
            continue
        n = max(1, int(math.ceil(length * path.radius / step)))
        for k in range(1, n + 1):
            x, y, th = _step(pose, kind, length * k / n, path.radius)
            out.append(Pose(x, y, th))
        pose = _step(pose, kind, length, path.radius)
    return out


def dubins_path(start: Pose, goal: Pose, radius: float, tol: float = 1e-6) -> DubinsPath:
    """The shortest Dubins path from ``start`` to ``goal`` with turning radius ``radius``.

    Every candidate word is integrated and kept only if it ends at ``goal`` (within ``tol``
    relative to ``radius``). Poses closer than ``1e-9 R`` with headings within 1e-9 rad are
    taken as coincident (a zero-length path, not the full loop the exact problem would need).

    Examples
    --------
    >>> p = dubins_path(Pose(0.0, 0.0, 0.0), Pose(10.0, 0.0, 0.0), 1.0)
    >>> p.word[1], round(p.length, 9)
    ('S', 10.0)
    >>> q = dubins_path(Pose(0.0, 0.0, 0.0), Pose(0.0, 0.0, math.pi), 1.0)  # turn on the spot
    >>> round(q.length, 6) > 2 * 1.0 * math.pi / 2
    True
    """
    radius = positive(radius, "radius", unit="m")
    dx, dy = goal.x - start.x, goal.y - start.y
    d = math.hypot(dx, dy) / radius
    if d <= 1e-9 and abs(math.remainder(goal.theta - start.theta, _TWO_PI)) <= 1e-9:
        # coincident poses (to rounding): nothing to drive, not a full loop
        return DubinsPath(start, radius, "LSL", (0.0, 0.0, 0.0))
    phi = math.atan2(dy, dx) if d > 0 else 0.0
    a, b = _mod(start.theta - phi), _mod(goal.theta - phi)
    best: DubinsPath | None = None
    for word, lengths in _candidates(d, a, b):
        cand = DubinsPath(start, radius, word, lengths)
        if sum(lengths) < d * (1.0 - 1e-9):
            # shorter than the straight line: a degenerate candidate (e.g. all lengths 0 for a
            # goal closer than tol R) that passes the end check only through the tolerance
            continue
        end = dubins_end(cand)
        err = math.hypot(end.x - goal.x, end.y - goal.y) / radius
        err += abs(math.remainder(end.theta - goal.theta, _TWO_PI))
        if err <= tol and (best is None or cand.length < best.length):
            best = cand
    if best is None:  # pragma: no cover - some word always exists between two poses
        raise RuntimeError(f"no Dubins path found from {start} to {goal}")
    return best


def dubins_waypoints(path: DubinsPath, max_turn: float = math.pi / 3) -> list[Pose]:
    """Poses along a Dubins path: the end of every straight segment and of every arc piece
    (arcs cut into pieces of at most ``max_turn`` [rad]); ends with the path's end pose.

    Examples
    --------
    >>> p = dubins_path(Pose(0.0, 0.0, 0.0), Pose(0.0, 4.0, math.pi), 1.0)
    >>> w = dubins_waypoints(p)
    >>> all(abs(math.remainder(b.theta - a.theta, 2 * math.pi)) <= math.pi / 3 + 1e-9
    ...     for a, b in zip([p.start] + w[:-1], w))
    True
    """
    out: list[Pose] = []
    pose = (path.start.x, path.start.y, path.start.theta)
    for kind, length in zip(path.word, path.lengths, strict=True):
        if length <= 1e-9:
            continue
        pieces = 1 if kind == "S" else max(int(math.ceil(length / max_turn - 1e-9)), 1)
        for _ in range(pieces):
            pose = _step(pose, kind, length / pieces, path.radius)
            out.append(Pose(pose[0], pose[1], math.remainder(pose[2], _TWO_PI)))
    return out


def dubins_words(
    start: ArrayLike, goal: ArrayLike, radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """Segment lengths of all six Dubins words for many pose pairs at once (numpy).

    The formulas of :func:`dubins_paths` (Shkel & Lumelsky's normalised form), vectorised: for
    OMPL-style distances and dynamic programming over many candidate headings.

    Parameters
    ----------
    start, goal : array_like, shape (..., 3)
        Poses ``(x [m], y [m], theta [rad])``, broadcast against each other.
    radius : float
        Turning radius ``R`` [m], ``> 0``.

    Returns
    -------
    lengths : numpy.ndarray, shape (..., 6, 3)
        Per word of :data:`WORDS` its three segment lengths in units of ``R`` (arc angles [rad]
        for ``L``/``R``); ``inf`` for a word that does not exist for the pair.
    turns : numpy.ndarray of bool, shape (6, 3)
        Which segments are arcs (:data:`WORD_TURNS`).

    Examples
    --------
    >>> seg, turns = dubins_words([0.0, 0.0, 0.0], [10.0, 0.0, 0.0], 1.0)
    >>> float(seg.sum(axis=-1).min())  # the straight line LSL / RSR with zero arcs
    10.0
    """
    radius = positive(radius, "radius", unit="m")
    q0 = np.asarray(start, dtype=float)
    q1 = np.asarray(goal, dtype=float)
    if q0.shape[-1:] != (3,) or q1.shape[-1:] != (3,):
        raise InvalidParameterError(
            f"start and goal must have a last axis of 3 (x, y, theta), got shapes {q0.shape} "
            f"and {q1.shape}"
        )
    dx = (q1[..., 0] - q0[..., 0]) / radius
    dy = (q1[..., 1] - q0[..., 1]) / radius
    d = np.hypot(dx, dy)
    phi = np.where(d > 0.0, np.arctan2(dy, dx), 0.0)
    a = np.mod(q0[..., 2] - phi, _TWO_PI)
    b = np.mod(q1[..., 2] - phi, _TWO_PI)
    sa, ca, sb, cb = np.sin(a), np.cos(a), np.sin(b), np.cos(b)
    cab = np.cos(a - b)
    h2 = 4.0 * np.sin(0.5 * (a - b)) ** 2  # 2 - 2 cos(a - b) without cancellation
    inf = np.inf
    out = np.full((*d.shape, 6, 3), inf)
    two = _TWO_PI
    with np.errstate(invalid="ignore"):
        # LSL
        p2 = d * d + h2 + 2.0 * d * (sa - sb)
        tmp = np.arctan2(cb - ca, d + sa - sb)
        ok = p2 >= 0.0
        out[..., 0, :] = np.where(ok[..., None], np.stack(
            [np.mod(tmp - a, two), np.sqrt(np.maximum(p2, 0.0)), np.mod(b - tmp, two)], -1), inf)
        # RSR
        p2 = d * d + h2 + 2.0 * d * (sb - sa)
        tmp = np.arctan2(ca - cb, d - sa + sb)
        ok = p2 >= 0.0
        out[..., 1, :] = np.where(ok[..., None], np.stack(
            [np.mod(a - tmp, two), np.sqrt(np.maximum(p2, 0.0)), np.mod(tmp - b, two)], -1), inf)
        # LSR
        p2 = d * d - h2 + 2.0 * d * (sa + sb)
        p = np.sqrt(np.maximum(p2, 0.0))
        tmp = np.arctan2(-ca - cb, d + sa + sb) - np.arctan2(-2.0, p)
        ok = p2 >= 0.0
        out[..., 2, :] = np.where(ok[..., None], np.stack(
            [np.mod(tmp - a, two), p, np.mod(tmp - b, two)], -1), inf)
        # RSL
        p2 = d * d - h2 - 2.0 * d * (sa + sb)
        p = np.sqrt(np.maximum(p2, 0.0))
        tmp = np.arctan2(ca + cb, d - sa - sb) - np.arctan2(2.0, p)
        ok = p2 >= 0.0
        out[..., 3, :] = np.where(ok[..., None], np.stack(
            [np.mod(a - tmp, two), p, np.mod(b - tmp, two)], -1), inf)
        # RLR
        c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sa - sb)) / 8.0
        p = np.mod(two - np.arccos(np.clip(c, -1.0, 1.0)), two)
        t = np.mod(a - np.arctan2(ca - cb, d - sa + sb) + 0.5 * p, two)
        ok = np.abs(c) <= 1.0
        out[..., 4, :] = np.where(ok[..., None], np.stack(
            [t, p, np.mod(a - b - t + p, two)], -1), inf)
        # LRL
        c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sb - sa)) / 8.0
        p = np.mod(two - np.arccos(np.clip(c, -1.0, 1.0)), two)
        t = np.mod(-a - np.arctan2(ca - cb, d + sa - sb) + 0.5 * p, two)
        ok = np.abs(c) <= 1.0
        out[..., 5, :] = np.where(ok[..., None], np.stack(
            [t, p, np.mod(b - a - t + p, two)], -1), inf)
    return out, WORD_TURNS
