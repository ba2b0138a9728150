"""Escape manoeuvre: the last fallback before holding into a collision.

When an obstacle comes within the planner's rear-axle margin at the planning instant, every
``a6`` is infeasible (the constraint is violated at ``t^k`` itself), and when the stationary
robot is predicted to be hit, holding is no answer either. The escape fallback then drives one
of a small, fixed library of **motion primitives** for one step ``Ts`` and hands back to the
planner.

**Primitives** (:func:`escape_primitives`): forward and reverse at the nominal speed, each with
``steer_levels`` constant steering targets evenly spaced in ``[-phi_max, phi_max]``, and *stop*
(``u = 0``). The steering angle moves from its current value to the target at the steering-rate
limit (``Vehicle.max_steer_rate``; without one ``2 phi_max / Ts``: lock to lock in one step) and
then stays there: ``u2 = +-rate`` for ``|phi_target - phi_0| / rate`` seconds, then ``0``;
``u1 = gear * speed / rho`` throughout. So every primitive is kinematically feasible (model
(12), ``|phi| <= phi_max``, ``|u2| <= rate``) and continuous in the state.

**Scoring** (:func:`choose_escape`): each primitive is integrated through the true model (12)
(:func:`coverage_opt.motion.integrate.integrate_inputs`, the executor's integrator) over a horizon
of ``horizon_steps * Ts`` and scored by its **predicted clearance**: the minimum over the horizon
of ``|O(t) - O_i(t)| - (r0 + r_i)`` (the true constraint (2) on the body disk) against every
sensed obstacle predicted at constant velocity (Assumption 3), closest approach exact on the
piecewise-linear interpolation of the integrated samples. When a region ``Omega`` is given,
a primitive whose guide point leaves ``Omega`` (further than the robot already is outside it)
is *inadmissible* and ranked after every admissible one. Among admissible primitives the
choice maximises ``min(clearance, target)`` (``target``: ``l/2`` by default; a body disk that
clear also meets the planner's rear-axle margin at that instant, whatever the heading), then the
smallest distance of the step's end point to the goal (least deviation from the leg), then the
smallest ``|phi_target|``, then the library order (forward before reverse): deterministic, no
randomness.

The decision (:class:`EscapeDecision`) keeps every candidate's numbers, so a run can be
replayed and audited; it is *unsafe* when the best predicted clearance over the horizon is still
negative. The caller (:func:`coverage_opt.trajectory.replan.run_replanning`) drives the chosen
primitive for ``Ts`` and re-plans from the new state.

This is a heuristic of our own (in the spirit of velocity-obstacle evasion with a discrete set
of controls), not part of the seed paper: it promises nothing when the obstacles are faster than
the robot and close in from several sides, or when the prediction is wrong (an obstacle turning
within the horizon).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.types import FloatArray

__all__ = [
    "EscapePrimitive",
    "EscapeCandidate",
    "EscapeDecision",
    "PredictedObstacle",
    "escape_primitives",
    "primitive_inputs",
    "drive_primitive",
    "predicted_clearance",
    "choose_escape",
]


@dataclass(frozen=True, slots=True)
class PredictedObstacle:
    """A sensed obstacle in world coordinates at the decision instant.

    Attributes
    ----------
    center : (float, float)
        Centre at the decision instant [m].
    velocity : (float, float)
        Velocity, held constant over the horizon [m/s].
    radius : float
        ``r_i`` [m].
    """

    center: tuple[float, float]
    velocity: tuple[float, float]
    radius: float


@dataclass(frozen=True, slots=True)
class EscapePrimitive:
    """One motion primitive.

    Attributes
    ----------
    gear : int
        ``+1`` forward, ``-1`` reverse, ``0`` stop.
    steer : float
        Target steering angle [rad] (``|steer| <= phi_max``); ignored by *stop*.
    speed : float
        Guide-point speed scale ``rho |u1|`` [m/s] (0 for *stop*).
    """

    gear: int
    steer: float
    speed: float

    @property
    def name(self) -> str:
        """``"stop"``, ``"forward(+0.35)"``, ``"reverse(-0.70)"``."""
        if self.gear == 0:
            return "stop"
        return f"{'forward' if self.gear > 0 else 'reverse'}({self.steer:+.2f})"


@dataclass(frozen=True, slots=True)
class EscapeCandidate:
    """A primitive with its predicted figures.

    Attributes
    ----------
    primitive : EscapePrimitive
    clearance : float
        Predicted body-disk clearance over the horizon [m] (``inf`` without obstacles).
    clearance_step : float
        The same over the driven step ``[0, Ts]`` only [m].
    region_excess : float
        Largest distance of the guide point outside ``Omega`` over the horizon [m] (0 inside or
        without a region).
    admissible : bool
        Does not leave ``Omega`` further than the start state already is outside it.
    end_distance : float
        Distance from the step's end guide point to the goal [m] (to the start without a goal).
    end_state : tuple of 4 floats
        Predicted (integrated) world state at the end of the step.
    """

    primitive: EscapePrimitive
    clearance: float
    clearance_step: float
    region_excess: float
    admissible: bool
    end_distance: float
    end_state: tuple[float, float, float, float]

    def to_dict(self) -> dict[str, Any]:
        """Plain dict for JSON (the primitive flattened)."""
        return {
            "primitive": self.primitive.name,
            "gear": self.primitive.gear,
            "steer": self.primitive.steer,
            "speed": self.primitive.speed,
            "clearance": self.clearance,
            "clearance_step": self.clearance_step,
            "region_excess": self.region_excess,
            "admissible": self.admissible,
            "end_distance": self.end_distance,
        }


@dataclass(frozen=True, slots=True)
class EscapeDecision:
    """Outcome of :func:`choose_escape`.

    Attributes
    ----------
    chosen : EscapeCandidate
    candidates : tuple of EscapeCandidate
        Every primitive scored, in library order.
    horizon : float
        Scoring horizon [s].
    step : float
        Driven duration ``Ts`` [s].
    steer_rate : float
        Steering rate the primitives use [rad/s].
    target : float
        Clearance above which candidates count as equally safe [m].
    """

    chosen: EscapeCandidate
    candidates: tuple[EscapeCandidate, ...]
    horizon: float
    step: float
    steer_rate: float
    target: float

    @property
    def unsafe(self) -> bool:
        """The best predicted clearance over the horizon is negative (or the region is left)."""
        return self.chosen.clearance < 0.0 or not self.chosen.admissible

    def to_dict(self) -> dict[str, Any]:
        """Plain dict for JSON: the chosen primitive's index and every candidate."""
        return {
            "chosen": self.candidates.index(self.chosen),
            "primitive": self.chosen.primitive.name,
            "horizon": self.horizon,
            "step": self.step,
            "steer_rate": self.steer_rate,
            "target": self.target,
            "candidates": [c.to_dict() for c in self.candidates],
        }


def escape_primitives(vehicle: Vehicle, steer_levels: int = 5) -> tuple[EscapePrimitive, ...]:
    """The primitive library: forward, reverse (``steer_levels`` steering targets each), stop.

    Examples
    --------
    >>> lib = escape_primitives(Vehicle(max_steer=0.6), steer_levels=3)
    >>> [p.name for p in lib]  # doctest: +NORMALIZE_WHITESPACE
    ['forward(-0.60)', 'forward(+0.00)', 'forward(+0.60)', 'reverse(-0.60)', 'reverse(+0.00)',
     'reverse(+0.60)', 'stop']
    """
    if isinstance(steer_levels, bool) or not isinstance(steer_levels, int) or steer_levels < 1:
        raise InvalidParameterError(f"steer_levels must be an integer >= 1, got {steer_levels!r}")
    steers = (
        [0.0] if steer_levels == 1 else np.linspace(-1.0, 1.0, steer_levels) * vehicle.max_steer
    )
    out = [EscapePrimitive(gear, float(s), vehicle.speed) for gear in (1, -1) for s in steers]
    out.append(EscapePrimitive(0, 0.0, 0.0))
    return tuple(out)


def primitive_inputs(
    primitive: EscapePrimitive, phi0: float, vehicle: Vehicle, steer_rate: float
) -> tuple[float, float, float, float]:
    """Piecewise-constant inputs of a primitive from steering angle ``phi0``.

    Returns
    -------
    (u1, u2, switch, u2_after) : floats
        ``u = (u1, u2)`` on ``[0, switch)`` and ``(u1, u2_after = 0)`` afterwards [rad/s], [s].

    Examples
    --------
    >>> primitive_inputs(EscapePrimitive(1, 0.5, 1.0), 0.0, Vehicle(wheel_radius=0.25), 2.0)
    (4.0, 2.0, 0.25, 0.0)
    """
    if primitive.gear == 0:
        return 0.0, 0.0, 0.0, 0.0
    u1 = primitive.gear * primitive.speed / vehicle.wheel_radius
    target = float(np.clip(primitive.steer, -vehicle.max_steer, vehicle.max_steer))
    delta = target - float(phi0)
    switch = abs(delta) / steer_rate
    return u1, math.copysign(steer_rate, delta) if delta else 0.0, switch, 0.0



def _constant(u: tuple[float, float]) -> Callable[[float], tuple[float, float]]:
    """The input function ``t -> u`` of one constant piece."""
    return lambda _t: u

def drive_primitive(
    vehicle: Vehicle,
    q0: ArrayLike,
    tt: ArrayLike,
    primitive: EscapePrimitive,
    steer_rate: float,
    *,
    max_step: float | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Integrate model (12) under a primitive from ``q0`` at ``tt[0]``.

    The two input pieces (steering ramp, constant steering) are integrated separately with
    :func:`coverage_opt.motion.integrate.integrate_inputs` (no input jump inside an integration).

    Returns
    -------
    states : numpy.ndarray, shape (n, 4)
    inputs : numpy.ndarray, shape (n, 2)
        The inputs at the samples (right-continuous at the switch).
    """
    from coverage_opt.motion.integrate import integrate_inputs

    q0 = np.asarray(q0, dtype=float)
    tt = np.asarray(tt, dtype=float)
    u1, u2, switch, u2b = primitive_inputs(primitive, float(q0[3]), vehicle, steer_rate)
    inputs = np.empty((tt.size, 2))
    inputs[:, 0] = u1
    rel = tt - tt[0]
    inputs[:, 1] = np.where(rel < switch, u2, u2b)
    if primitive.gear == 0:
        return np.tile(q0, (tt.size, 1)), inputs
    t_sw = float(tt[0] + switch)
    states = np.empty((tt.size, 4))
    states[0] = q0
    q = q0
    for lo, hi, u in (
        (float(tt[0]), min(t_sw, float(tt[-1])), (u1, u2)),
        (t_sw, float(tt[-1]), (u1, u2b)),
    ):
        if hi - lo <= 1e-12:
            continue
        mask = (tt > lo) & (tt <= hi)
        grid = np.concatenate([[lo], tt[mask]])
        if grid[-1] < hi - 1e-12:
            grid = np.append(grid, hi)
        qs = integrate_inputs(vehicle, q, grid, _constant((float(u[0]), float(u[1]))),
                              max_step=max_step)
        states[mask] = qs[1 : 1 + int(np.count_nonzero(mask))]
        q = qs[-1]
    return states, inputs


def _body_centres(states: FloatArray, wheelbase: float, mirrored: bool) -> FloatArray:
    """Body-disk centres of the real robot: the guide point, or (mirrored legs) its reflection
    through the rear axle ``G - l (cos theta, sin theta)``."""
    xy = states[:, :2]
    if not mirrored:
        return xy
    th = states[:, 2]
    return xy - wheelbase * np.stack([np.cos(th), np.sin(th)], axis=1)


def predicted_clearance(
    tau: ArrayLike,
    centres: ArrayLike,
    obstacles: Sequence[PredictedObstacle],
    body_radius: float,
) -> float:
    """Smallest ``|c(tau) - (O_i + v_i tau)| - (r0 + r_i)`` over a sampled path [m].

    The relative position is interpolated linearly between samples and its closest approach
    on every segment is exact.

    Examples
    --------
    >>> ob = PredictedObstacle((4.0, 0.0), (-1.0, 0.0), 0.5)
    >>> round(predicted_clearance([0.0, 2.0], [[0.0, 0.0], [0.0, 0.0]], [ob], 0.5), 12)
    1.0
    >>> round(predicted_clearance([0.0, 4.0], [[0.0, 1.0], [0.0, 1.0]], [ob], 0.5), 12)
    0.0
    """
    tau = np.asarray(tau, dtype=float)
    c = np.asarray(centres, dtype=float)
    worst = math.inf
    for ob in obstacles:
        rel = c - (np.asarray(ob.center) + np.outer(tau, ob.velocity))
        a, d = rel[:-1], np.diff(rel, axis=0)
        dd = np.einsum("ij,ij->i", d, d)
        s = np.where(
            dd > 0.0, np.clip(-np.einsum("ij,ij->i", a, d) / np.where(dd > 0, dd, 1), 0, 1), 0
        )
        closest = a + s[:, None] * d
        dist = float(min(np.min(np.hypot(*closest.T)), np.hypot(*rel[-1])))
        worst = min(worst, dist - (body_radius + ob.radius))
    return worst


def _region_excess(region: Any, xy: FloatArray) -> FloatArray:
    import shapely

    poly = getattr(region, "polygon", region)
    return np.asarray(shapely.distance(poly, shapely.points(xy)), dtype=float)


def choose_escape(
    state: ArrayLike,
    obstacles: Sequence[PredictedObstacle],
    vehicle: Vehicle,
    sample_period: float,
    *,
    goal: tuple[float, float] | None = None,
    region: Any = None,
    horizon_steps: int = 4,
    steer_levels: int = 5,
    target: float | None = None,
    mirrored: bool = False,
    samples_per_step: int = 25,
    progress: Callable[[EscapeCandidate], None] | None = None,
) -> EscapeDecision:
    """Score every primitive from ``state`` and pick one (see the module docstring).

    Parameters
    ----------
    state : array_like (4,)
        Current world state ``(x, y, theta, phi)`` of the car the planner drives.
    obstacles : sequence of PredictedObstacle
        Sensed obstacles at this instant (world).
    vehicle : Vehicle
    sample_period : float
        ``Ts`` [s]: the driven duration.
    goal : (float, float), optional
        World goal of the leg (tie-break: least distance to it after the step).
    region : shapely Polygon or Region, optional
        ``Omega``: primitives leaving it are ranked last.
    horizon_steps : int
        Scoring horizon in steps ``Ts`` (>= 1).
    steer_levels : int
        Steering targets per gear.
    target : float, optional
        Clearance treated as enough [m]; default ``l/2``.
    mirrored : bool
        ``state`` is the mirrored car of a reverse leg
        (:func:`coverage_opt.sim.legs.mirror_states`): the body disk is centred on the
        reflection of its guide point through the rear axle.
    samples_per_step : int
        Integration output samples per ``Ts`` (the clearance is exact between them on the
        piecewise-linear path).
    progress : callable, optional
        Called with every scored candidate (tests, logging).

    Returns
    -------
    EscapeDecision
    """
    if not (
        isinstance(sample_period, int | float)
        and math.isfinite(sample_period)
        and sample_period > 0
    ):
        raise InvalidParameterError(
            f"sample_period must be a finite number > 0 [s], got {sample_period!r}"
        )
    if isinstance(horizon_steps, bool) or not isinstance(horizon_steps, int) or horizon_steps < 1:
        raise InvalidParameterError(f"horizon_steps must be an integer >= 1, got {horizon_steps!r}")
    q0 = np.asarray(state, dtype=float)
    if q0.shape != (4,) or not np.all(np.isfinite(q0)):
        raise InvalidParameterError(
            f"state must be 4 finite numbers (x, y, theta, phi), got {q0!r}"
        )
    ts = float(sample_period)
    horizon = horizon_steps * ts
    rate = (
        vehicle.max_steer_rate
        if vehicle.max_steer_rate is not None
        else 2.0 * vehicle.max_steer / ts
    )
    tgt = 0.5 * vehicle.wheelbase if target is None else float(target)
    n = horizon_steps * samples_per_step
    tau = np.linspace(0.0, horizon, n + 1)
    k_step = samples_per_step
    start_excess = 0.0
    if region is not None:
        start_body = _body_centres(q0[None, :], vehicle.wheelbase, mirrored)
        start_excess = float(_region_excess(region, start_body)[0])
    anchor = np.asarray(goal if goal is not None else q0[:2], dtype=float)
    cands: list[EscapeCandidate] = []
    for prim in escape_primitives(vehicle, steer_levels):
        qs, _ = drive_primitive(vehicle, q0, tau, prim, rate, max_step=ts)
        body = _body_centres(qs, vehicle.wheelbase, mirrored)
        clear = predicted_clearance(tau, body, obstacles, vehicle.radius)
        clear_step = predicted_clearance(
            tau[: k_step + 1], body[: k_step + 1], obstacles, vehicle.radius
        )
        excess = 0.0
        if region is not None:
            excess = float(np.max(_region_excess(region, body)))
        cand = EscapeCandidate(
            primitive=prim,
            clearance=clear,
            clearance_step=clear_step,
            region_excess=excess,
            admissible=excess <= start_excess + 1e-9,
            end_distance=float(np.hypot(*(qs[k_step, :2] - anchor))),
            end_state=tuple(float(v) for v in qs[k_step]),  # type: ignore[arg-type]
        )
        if progress is not None:
            progress(cand)
        cands.append(cand)

    def key(item: tuple[int, EscapeCandidate]):
        k, c = item
        return (not c.admissible, -min(c.clearance, tgt), c.end_distance, abs(c.primitive.steer), k)

    chosen = min(enumerate(cands), key=key)[1]
    return EscapeDecision(chosen, tuple(cands), horizon, ts, float(rate), tgt)
