"""Sweep-up: drive to what the executed path left uncovered, until the certificate proves 100 %.

Coverage is continuous along the path (eq. (1), corrected): a point is covered once the guide
point has passed within ``R_c`` of it, and the run's coverage is certified on the *executed*
path (:func:`coverage_opt.sim.metrics.certified_cover_time`). A patrol whose design covers
``Omega`` with little spare (a lane patrol's corner, a tight hexagonal cover) can end its route a
few centimetres short of a proof when the car does not follow its plan exactly. Instead of
reporting "not certified", the closed loop then **sweeps up**: the exact certificate on the
executed samples (:func:`coverage_opt.cover.certificate.certify`) names the uncovered points;
they are grouped into targets (each target within ``R_c / 2`` of the points it serves, moved
into ``Omega`` shrunk by the cover inset when that stays within ``R_c / 2``), ordered nearest
first from where the robot is, and driven like any patrol (:func:`~coverage_opt.sim.patrol_loop.
run_patrol`, from the robot's state and time, with the movers where they are then; smooth
states: :func:`~coverage_opt.sim.approach.plan_route` on the targets). At most
``SimulationOptions.sweep_up`` rounds (default 2; 0 disables it), and only after a route that
completed within ``max_time``. The metrics say how many targets were driven
(``sweep_up_targets``, ``sweep_up_rounds``); the executed path, its length and the time to
certified 100 % include the sweep-up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from coverage_opt.sim.metrics import _thinned
from coverage_opt.sim.patrol_loop import SimulationResult
from coverage_opt.types import FloatArray, Pose

__all__ = ["MAX_TARGETS", "uncovered_targets", "chain_results", "sweep_up"]

MAX_TARGETS = 64
"""Targets of one sweep-up round at most (nearest first)."""


def uncovered_targets(
    region: Any,
    xy: FloatArray,
    radius: float,
    spacing: float,
    inset: float = 0.0,
    start: tuple[float, float] | None = None,
) -> FloatArray:
    """Poses ``(x, y, theta)`` [m, m, rad] to drive to so that the path covers what it missed.

    Parameters
    ----------
    region : Region
        ``Omega`` (``polygon``).
    xy : array_like, shape (K, 2)
        The executed guide-point samples [m].
    radius : float
        ``R_c`` [m].
    spacing : float
        Thinning of the samples for the exact certificate [m] (as the run's metrics).
    inset : float
        Targets are moved into ``Omega`` shrunk by this [m] when that keeps them within
        ``R_c / 2`` of their uncovered points.
    start : (x, y), optional
        Where the robot is: targets are ordered nearest first from here (greedy), each heading
        along the direction from the previous one.

    Returns
    -------
    numpy.ndarray, shape (k, 3)
        Empty when the samples already cover ``Omega`` (certificate complete).
    """
    import shapely
    from shapely.ops import nearest_points

    from coverage_opt.cover.certificate import certify

    pts, _ = _thinned(xy, spacing)
    cert = certify(region, pts, radius, area=False)
    if cert.complete:
        return np.empty((0, 3))
    holes = np.asarray(cert.uncovered_points, dtype=float).reshape(-1, 2)
    if holes.shape[0] == 0:  # complete up to the tolerance but a witness beyond: drive to it
        holes = np.asarray(cert.witness, dtype=float).reshape(1, 2)
    poly = region.polygon
    inner = poly.buffer(-inset) if inset > 0.0 else poly
    if inner.is_empty:
        inner = poly
    reach = 0.5 * float(radius)
    targets: list[tuple[float, float]] = []
    left = holes
    while left.shape[0] and len(targets) < MAX_TARGETS:
        h = left[0]
        p = shapely.Point(float(h[0]), float(h[1]))
        if inner.contains(p):
            tx, ty = float(h[0]), float(h[1])
        else:
            q = nearest_points(inner, p)[0]
            tx, ty = (q.x, q.y) if q.distance(p) <= reach else (float(h[0]), float(h[1]))
        targets.append((tx, ty))
        left = left[np.hypot(left[:, 0] - tx, left[:, 1] - ty) > reach]
    here = tuple(start) if start is not None else (float(pts[-1, 0]), float(pts[-1, 1]))
    out = np.empty((len(targets), 3))
    for i in range(len(targets)):  # nearest first, each heading from the previous one
        k = int(np.argmin([math.hypot(x - here[0], y - here[1]) for x, y in targets]))
        x, y = targets.pop(k)
        out[i] = (x, y, math.atan2(y - here[1], x - here[0]))
        here = (x, y)
    return out


def chain_results(a: SimulationResult, b: SimulationResult) -> SimulationResult:
    """``a`` followed by ``b`` (a run that started where ``a`` ended): one executed run.

    ``b``'s samples, steps and legs are appended (indices shifted); its legs, re-plans and
    fallbacks are tagged ``target = -1`` (not patrol waypoints); the visits, skipped waypoints
    and the route are ``a``'s; ``stopped`` is ``b``'s when it hit the time limit.
    """
    n = int(a.t.size)
    t = np.concatenate([a.t, b.t])
    states = np.concatenate([a.states, b.states])
    inputs = np.concatenate([a.inputs, b.inputs])
    steps = np.concatenate([np.asarray(a.steps)[:-1], np.asarray(b.steps) + n])
    for arr in (t, states, inputs, steps):
        arr.flags.writeable = False
    k = len(a.legs)
    legs = a.legs + tuple(
        replace(
            leg, target=-1, sample_range=(leg.sample_range[0] + n, leg.sample_range[1] + n)
        )
        for leg in b.legs
    )
    replans = a.replans + tuple(dict(r, leg=int(r.get("leg", 0)) + k, target=-1) for r in b.replans)
    fallbacks = a.fallbacks + tuple(
        dict(f, leg=int(f.get("leg", 0)) + k, target=-1) for f in b.fallbacks
    )
    return replace(
        a,
        t=t,
        states=states,
        inputs=inputs,
        steps=steps,
        legs=legs,
        replans=replans,
        fallbacks=fallbacks,
        stopped=b.stopped if b.stopped == "time limit" else a.stopped,
        wall_s=a.wall_s + b.wall_s,
    )


@dataclass(frozen=True, slots=True, eq=False)  # arrays: compared by identity
class _Targets:
    """The patrol-like object :func:`~coverage_opt.sim.approach.plan_route` reads."""

    poses: FloatArray
    gears: np.ndarray


def sweep_up(
    result: SimulationResult,
    config: Any,
    run: Any,
    covered: Any,
    spacing: float,
) -> tuple[SimulationResult, int, int]:
    """Sweep-up rounds after a run (see the module docstring).

    Parameters
    ----------
    result : SimulationResult
        The patrol's run.
    config : PatrolConfig
        ``region``, ``coverage_radius``, ``inset``, ``options`` (``sweep_up``, ``max_time``),
        ``waypoint_states``.
    run : callable
        ``run(waypoints, gears, state, t_start, approach) -> SimulationResult``: the patrol loop
        with the run's vehicle, obstacles, sensor and executor.
    covered : callable
        ``covered(result) -> bool``: whether the run's coverage is certified (the metrics').
    spacing : float
        Thinning of the executed samples for the certificate that names the uncovered points
        [m] (the metrics' exact certificate's).

    Returns
    -------
    (SimulationResult, targets driven, rounds)
    """
    from coverage_opt.sim.approach import plan_route, smooth_approach

    opts = config.options
    n_targets = 0
    rounds = 0
    while (
        rounds < int(opts.sweep_up)
        and result.stopped == "route complete"
        and float(result.t[-1]) < opts.max_time
        and not covered(result)
    ):
        q = np.asarray(result.states[-1], dtype=float)
        targets = uncovered_targets(
            config.region, result.states[:, :2], config.coverage_radius, spacing,
            inset=float(config.inset), start=(float(q[0]), float(q[1])),
        )
        if targets.shape[0] == 0:
            break
        rounds += 1
        n_targets += int(targets.shape[0])
        gears = np.ones(targets.shape[0] - 1, dtype=np.int64)
        approach = None
        if config.waypoint_states == "smooth":
            plan = plan_route(
                config, _Targets(targets, gears), Pose(float(q[0]), float(q[1]), float(q[2]))
            )
            approach = smooth_approach(plan, opts)
        extra = run(targets, gears, q, float(result.t[-1]), approach)
        result = chain_results(result, extra)
    return result, n_targets, rounds
