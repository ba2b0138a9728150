"""Safe fallback: a search over a tree of input sequences, scored by inflated predicted clearance.

When the re-planning loop has no verified plan, the robot must still move somewhere: this
module chooses that motion (issue 14). It is an **optimisation over a primitive tree**, not a
fixed library:

* **Decision variables.** A sequence of ``depth`` pieces of piecewise-constant commands: a
  guide-point speed ``v`` in ``speed_levels`` (fractions of ``Vehicle.speed``, forward, braking to
  a stop and reversing: ``+1, +1/2, 0, -1/2, -1``) and a steering target ``psi`` in
  ``steer_levels`` (fractions of ``phi_max``). The steering moves to the target at the steering-
  rate limit and then stays (``u2 = +-rate``, then 0), so every sequence satisfies
  ``|phi| <= phi_max``, ``|u2| <= max_steer_rate`` and ``|v| <= speed`` exactly. The first two
  pieces last ``Ts`` each, the last one the rest of the horizon ``horizon_steps * Ts``.
* **Prediction.** Every sensed obstacle moves at its measured velocity (Assumption 3) and its
  disk is **inflated** by the prediction error :class:`PredictionError` implies:
  ``e(tau) = k sqrt(2) (sigma_p + sigma_v tau) + lambda v_max tau^2`` (``k``-sigma of the
  sensor's per-axis position and velocity noise, plus the first-order expected displacement of
  an obstacle that changes velocity at rate ``lambda`` to any velocity of speed at most
  ``v_max``: a change at ``s`` moves it by at most ``2 v_max (tau - s)``, with probability
  ``lambda ds``).
* **Objective** (lexicographic, to be maximised): admissibility (the body disk does not leave
  ``Omega`` further than it already is outside it), the **time** ``t_safe`` until the first
  predicted violation of the inflated clearance (the whole horizon for a safe sequence: "for
  as long as it can"), the predicted clearance ``min(c, target)`` over the horizon, then
  (among sequences safe by ``target``) *holding* before anything else (standing keeps the
  verified plan the loop returns to), then the least distance from the horizon's end to the
  goal (progress), then the least steering effort. Holding still is one candidate of the tree,
  scored like every other; it is chosen only when it is predicted safe with the target margin
  over the whole horizon.
* **Search.** Beam search over the tree: every two-piece prefix (``S x P`` commands each, the
  second one held to the horizon) is integrated and scored; the ``beam`` best are expanded
  with a third piece. All sequences are integrated together (vectorised fixed-step RK4 of
  model (12), :func:`coverage_opt.motion.vehicle.kinematics`, ``substeps`` per ``Ts``),
  clearance at every integration step against every inflated prediction.

The loop drives the chosen sequence's first piece for ``Ts``
(:func:`drive_command`: model (12) through the executor's integrator
:func:`coverage_opt.motion.integrate.integrate_inputs`, the two input phases separately) and
re-plans. A decision is *unsafe* when even the best sequence is predicted to violate the
inflated clearance within the horizon or to leave ``Omega``; its ``t_safe`` says for how long
it is not. The decision keeps its planning time (``plan_time_s``), to be compared with ``Ts``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.vehicle import Vehicle, kinematics
from coverage_opt.trajectory.escape import PredictedObstacle
from coverage_opt.types import FloatArray
from coverage_opt.validate import integer_at_least, nonnegative

__all__ = [
    "PredictionError",
    "Command",
    "FallbackDecision",
    "choose_fallback",
    "drive_command",
    "SPEED_LEVELS",
    "STEER_LEVELS",
]

SPEED_LEVELS = (1.0, 0.5, 0.0, -0.5, -1.0)
"""Speed commands as fractions of ``Vehicle.speed`` (forward, slow, stop, reverse)."""

STEER_LEVELS = (-1.0, -0.5, 0.0, 0.5, 1.0)
"""Steering targets as fractions of ``phi_max``."""


@dataclass(frozen=True, slots=True)
class PredictionError:
    """How far a sensed obstacle may be from its constant-velocity prediction.

    Attributes
    ----------
    position_sigma : float
        Per-axis standard deviation of the measured position [m].
    velocity_sigma : float
        Per-axis standard deviation of the measured velocity [m/s].
    change_rate : float
        Rate of the obstacles' velocity changes ``lambda`` [1/s] (``1 / mean_change``).
    max_speed : float
        Largest obstacle speed ``v_max`` [m/s].
    k_sigma : float
        Multiple of the noise standard deviation covered.
    """

    position_sigma: float = 0.0
    velocity_sigma: float = 0.0
    change_rate: float = 0.0
    max_speed: float = 0.0
    k_sigma: float = 3.0

    def __post_init__(self) -> None:
        for name, unit in (
            ("position_sigma", "m"),
            ("velocity_sigma", "m/s"),
            ("change_rate", "1/s"),
            ("max_speed", "m/s"),
            ("k_sigma", ""),
        ):
            object.__setattr__(self, name, nonnegative(getattr(self, name), name, unit=unit))

    def inflation(self, tau: ArrayLike) -> FloatArray:
        """``e(tau)`` [m] at prediction times ``tau`` [s] (see the module docstring).

        Examples
        --------
        >>> PredictionError(0.02, 0.02, 0.1, 0.5).inflation([0.0, 2.0]).round(4).tolist()
        [0.0849, 0.4546]
        """
        tau = np.asarray(tau, dtype=float)
        noise = self.k_sigma * math.sqrt(2.0) * (self.position_sigma + self.velocity_sigma * tau)
        return noise + self.change_rate * self.max_speed * tau**2


@dataclass(frozen=True, slots=True)
class Command:
    """One piece of a fallback sequence: speed [m/s] and steering target [rad]."""

    speed: float
    steer: float

    @property
    def name(self) -> str:
        """``"v+1.00/phi-0.35"``."""
        return f"v{self.speed:+.2f}/phi{self.steer:+.2f}"


@dataclass(frozen=True, slots=True)
class FallbackDecision:
    """Outcome of :func:`choose_fallback`.

    Attributes
    ----------
    sequence : tuple of Command
        The chosen sequence (its first piece is driven).
    kind : str
        ``"hold"`` (stand, steering unchanged), ``"straighten"`` (stand, steering moves) or
        ``"escape"`` (the robot moves), for the loop's records.
    t_safe : float
        Predicted time to the first violation of the inflated clearance [s] (``horizon``:
        none).
    clearance : float
        Least predicted inflated clearance over the horizon [m].
    clearance_step : float
        The same over the driven step only [m].
    admissible : bool
        Stays in ``Omega`` (no further out than the start).
    hold : dict
        The pure hold candidate's figures (``t_safe``, ``clearance``, ``admissible``).
    horizon, step, steer_rate : float
        Horizon [s], ``Ts`` [s], steering rate [rad/s].
    evaluated : int
        Sequences integrated and scored.
    plan_time_s : float
        Wall time of the decision [s].
    end_state : tuple of 4 floats
        Predicted state at the end of the driven step (the search's RK4).
    """

    sequence: tuple[Command, ...]
    kind: str
    t_safe: float
    clearance: float
    clearance_step: float
    admissible: bool
    hold: dict[str, Any]
    horizon: float
    step: float
    steer_rate: float
    evaluated: int
    plan_time_s: float
    end_state: tuple[float, float, float, float]

    @property
    def unsafe(self) -> bool:
        """Predicted to violate the inflated clearance within the horizon, or to leave Omega."""
        return self.t_safe < self.horizon - 1e-12 or not self.admissible

    def to_dict(self) -> dict[str, Any]:
        """Plain data for the loop's :class:`FallbackRecord`."""
        return {
            "method": "tree",
            "sequence": [[c.speed, c.steer] for c in self.sequence],
            "kind": self.kind,
            "t_safe": self.t_safe,
            "clearance": self.clearance,
            "clearance_step": self.clearance_step,
            "admissible": self.admissible,
            "hold": self.hold,
            "horizon": self.horizon,
            "step": self.step,
            "steer_rate": self.steer_rate,
            "evaluated": self.evaluated,
            "plan_time_s": self.plan_time_s,
        }


def _steer_u2(phi: FloatArray, target: FloatArray, rate: float, h: float) -> FloatArray:
    """Steering rate of one RK4 step: towards the target at ``rate``, not past it."""
    return np.clip((target - phi) / h, -rate, rate)


def _rollout(
    q0: FloatArray,
    speeds: FloatArray,
    steers: FloatArray,
    durations: Sequence[int],
    h: float,
    vehicle: Vehicle,
    rate: float,
) -> FloatArray:
    """States of ``N`` sequences at every RK4 step: (N, sum(durations) + 1, 4)."""
    n = speeds.shape[0]
    total = int(sum(durations))
    out = np.empty((n, total + 1, 4))
    q = np.tile(q0, (n, 1))
    out[:, 0] = q
    k = 0
    for p, steps in enumerate(durations):
        u1 = speeds[:, p] / vehicle.wheel_radius
        for _ in range(steps):
            u2 = _steer_u2(q[:, 3], steers[:, p], rate, h)
            u = np.stack([u1, u2], axis=1)
            k1 = kinematics(q, u, vehicle)
            k2 = kinematics(q + 0.5 * h * k1, u, vehicle)
            k3 = kinematics(q + 0.5 * h * k2, u, vehicle)
            k4 = kinematics(q + h * k3, u, vehicle)
            q = q + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            q[:, 3] = np.clip(q[:, 3], -vehicle.max_steer, vehicle.max_steer)
            k += 1
            out[:, k] = q
    return out


def _body(states: FloatArray, wheelbase: float, mirrored: bool) -> FloatArray:
    """Body-disk centres (N, S, 2): the guide point, or for a mirrored car its reflection."""
    xy = states[..., :2]
    if not mirrored:
        return xy
    th = states[..., 2]
    return xy - wheelbase * np.stack([np.cos(th), np.sin(th)], axis=-1)


def choose_fallback(
    state: ArrayLike,
    obstacles: Sequence[PredictedObstacle],
    vehicle: Vehicle,
    sample_period: float,
    *,
    goal: tuple[float, float] | None = None,
    region: Any = None,
    prediction: PredictionError | None = None,
    horizon_steps: int = 6,
    beam: int = 16,
    substeps: int = 5,
    target: float | None = None,
    mirrored: bool = False,
    stand_steer: float | None = None,
    speed_levels: Sequence[float] = SPEED_LEVELS,
    steer_levels: Sequence[float] = STEER_LEVELS,
) -> FallbackDecision:
    """Choose the fallback motion from ``state`` (see the module docstring).

    Parameters
    ----------
    state : array_like (4,)
        Current world state ``(x, y, theta, phi)`` of the car the planner drives.
    obstacles : sequence of PredictedObstacle
        Sensed obstacles at this instant (world).
    vehicle : Vehicle
    sample_period : float
        ``Ts`` [s].
    goal : (float, float), optional
        The leg's goal (progress tie-break); default the current position.
    region : Region or shapely Polygon, optional
        ``Omega``.
    prediction : PredictionError, optional
        Inflation of the predictions; default none.
    horizon_steps : int
        Horizon in steps ``Ts`` (>= 3: two pieces of ``Ts`` and the rest).
    beam : int
        Prefixes expanded with a third piece.
    substeps : int
        RK4 steps per ``Ts``.
    target : float, optional
        Clearance treated as enough [m]; default ``l/2``.
    mirrored : bool
        ``state`` is the mirrored car of a reverse leg: the body disk is its reflection.
    stand_steer : float, optional
        Steering target of the *standing* candidate [rad]: default the current angle (a pure
        hold); the loop passes 0 after an escape (straighten the wheels in place: from full
        lock a chained-form plan rarely meets ``phi_max``).
    speed_levels, steer_levels : sequences of float
        The tree's commands, as fractions of ``Vehicle.speed`` and ``phi_max``.

    Returns
    -------
    FallbackDecision
    """
    t_wall = time.perf_counter()
    ts = float(sample_period)
    if not (math.isfinite(ts) and ts > 0.0):
        raise InvalidParameterError(f"sample_period must be finite and > 0 [s], got {ts!r}")
    horizon_steps = integer_at_least(horizon_steps, "horizon_steps", 3)
    beam = integer_at_least(beam, "beam", 1)
    substeps = integer_at_least(substeps, "substeps", 1)
    q0 = np.asarray(state, dtype=float)
    if q0.shape != (4,) or not np.all(np.isfinite(q0)):
        raise InvalidParameterError(
            f"state must be 4 finite numbers (x, y, theta, phi), got {q0!r}"
        )
    sp = np.asarray(speed_levels, dtype=float)
    st = np.asarray(steer_levels, dtype=float)
    if sp.size < 1 or st.size < 1 or np.any(np.abs(sp) > 1) or np.any(np.abs(st) > 1):
        raise InvalidParameterError(
            "speed_levels and steer_levels must be non-empty fractions in [-1, 1], got "
            f"{list(sp)} and {list(st)}"
        )
    pred = prediction or PredictionError()
    rate = (
        vehicle.max_steer_rate if vehicle.max_steer_rate is not None else 2 * vehicle.max_steer / ts
    )
    h = ts / substeps
    horizon = horizon_steps * ts
    durations = (substeps, substeps, (horizon_steps - 2) * substeps)
    tau = h * np.arange(sum(durations) + 1)
    tgt = 0.5 * vehicle.wheelbase if target is None else float(target)
    anchor = np.asarray(goal if goal is not None else q0[:2], dtype=float)
    # predicted obstacle centres and inflated radii at every step: (M, S, 2), (M, S); an
    # obstacle that cannot come within ``target`` of any reachable body position is left out
    # (the ranking caps the clearance at ``target``, so it changes no decision)
    grow = pred.inflation(tau)
    reach = vehicle.speed * horizon + vehicle.wheelbase
    b_start = _body(q0[None, None, :], vehicle.wheelbase, mirrored)[0, 0]
    obstacles = [
        o for o in obstacles
        if math.hypot(o.center[0] - b_start[0], o.center[1] - b_start[1])
        - math.hypot(*o.velocity) * horizon
        <= reach + o.radius + vehicle.radius + float(grow[-1]) + tgt
    ]
    if obstacles:
        centres = np.stack(
            [np.asarray(o.center) + np.outer(tau, o.velocity) for o in obstacles]
        )
        radii = np.array([o.radius for o in obstacles])[:, None] + vehicle.radius + grow[None, :]
    poly = None if region is None else getattr(region, "polygon", region)
    start_excess = 0.0
    if poly is not None:
        import shapely

        b0 = shapely.Point(b_start[0], b_start[1])
        start_excess = float(shapely.distance(poly, b0))
        if start_excess == 0.0 and float(shapely.distance(poly.boundary, b0)) > reach:
            poly = None  # no reachable body position can leave Omega
        elif poly is not None:
            shapely.prepare(poly)
    commands = [(float(v), float(s)) for v in sp for s in st]
    k_step = substeps

    def score(seqs: Sequence[tuple[tuple[float, float], ...]]):
        speeds = np.array([[c[0] for c in s] for s in seqs]) * vehicle.speed
        steers = np.array([[c[1] for c in s] for s in seqs]) * vehicle.max_steer
        states = _rollout(q0, speeds, steers, durations, h, vehicle, rate)
        body = _body(states, vehicle.wheelbase, mirrored)
        n = len(seqs)
        if obstacles:
            d = np.hypot(
                body[None, :, :, 0] - centres[:, None, :, 0],
                body[None, :, :, 1] - centres[:, None, :, 1],
            ) - radii[:, None, :]
            clear_t = np.min(d, axis=0)  # (N, S)
        else:
            clear_t = np.full((n, tau.size), np.inf)
        bad = clear_t < 0.0
        first = np.where(np.any(bad, axis=1), np.argmax(bad, axis=1), tau.size)
        t_safe = np.where(first < tau.size, tau[np.minimum(first, tau.size - 1)], horizon)
        clear = np.min(clear_t, axis=1)
        clear_step = np.min(clear_t[:, : k_step + 1], axis=1)
        admissible = np.ones(n, dtype=bool)
        if poly is not None:
            import shapely

            flat = body.reshape(-1, 2)
            dist = np.zeros(flat.shape[0])
            out_k = np.flatnonzero(~shapely.contains_xy(poly, flat[:, 0], flat[:, 1]))
            if out_k.size:
                dist[out_k] = shapely.distance(poly, shapely.points(flat[out_k]))
            admissible = np.max(dist.reshape(n, -1), axis=1) <= start_excess + 1e-9
        end_dist = np.hypot(*(states[:, -1, :2] - anchor).T)
        effort = np.sum(np.abs(steers), axis=1) + 0.1 * np.sum(speeds < 0, axis=1)
        return states, t_safe, clear, clear_step, admissible, end_dist, effort

    # level 1 x level 2 (the second command held to the horizon)
    prefixes = [(a, b, b) for a in commands for b in commands]
    stand = float(q0[3]) if stand_steer is None else float(stand_steer)
    phi_frac = float(np.clip(stand, -vehicle.max_steer, vehicle.max_steer)) / vehicle.max_steer
    hold_seq = ((0.0, phi_frac),) * 3
    seqs = prefixes + [hold_seq]
    out = score(seqs)
    evaluated = len(seqs)

    def ranking(res, seq_list):
        """Indices best first: the lexicographic key of the module docstring."""
        _, t_safe, clear, _, adm, end_dist, effort = res
        is_hold = np.array([s == hold_seq for s in seq_list])
        safe = adm & (t_safe >= horizon - 1e-12) & (clear >= tgt)
        keys = (
            np.arange(len(seq_list)),
            effort,
            np.round(end_dist, 9),
            ~(safe & is_hold),
            -np.round(np.minimum(clear, tgt), 9),
            -np.round(t_safe, 9),
            ~adm,
        )
        return [int(k) for k in np.lexsort(keys)]

    order = ranking(out, seqs)
    hold_k = len(seqs) - 1
    hold_info = {
        "t_safe": float(out[1][hold_k]),
        "clearance": float(out[2][hold_k]),
        "admissible": bool(out[4][hold_k]),
    }
    # level 3: expand the best prefixes with every third command
    tops = [seqs[k] for k in order[:beam] if seqs[k] != hold_seq]
    third = [(s[0], s[1], c) for s in tops for c in commands if c != s[1]]
    if third:
        cand = seqs + third
        res3 = score(third)
        evaluated += len(third)
        merged = tuple(np.concatenate([a, b]) for a, b in zip(out, res3, strict=True))
        order = ranking(merged, cand)
        out, seqs = merged, cand
    best = order[0]
    states, t_safe, clear, clear_step, adm, _, _ = out
    chosen = tuple(Command(c[0] * vehicle.speed, c[1] * vehicle.max_steer) for c in seqs[best])
    first = chosen[0]
    if first.speed != 0.0:
        kind = "escape"
    elif abs(first.steer - float(q0[3])) <= 1e-12:
        kind = "hold"
    else:
        kind = "straighten"
    return FallbackDecision(
        sequence=chosen,
        kind=kind,
        t_safe=float(t_safe[best]),
        clearance=float(clear[best]),
        clearance_step=float(clear_step[best]),
        admissible=bool(adm[best]),
        hold=hold_info,
        horizon=horizon,
        step=ts,
        steer_rate=float(rate),
        evaluated=evaluated,
        plan_time_s=time.perf_counter() - t_wall,
        end_state=tuple(float(v) for v in states[best, k_step]),  # type: ignore[arg-type]
    )


def _constant(u: tuple[float, float]) -> Callable[[float], tuple[float, float]]:
    """The input function ``t -> u`` of one constant piece."""
    return lambda _t: (float(u[0]), float(u[1]))


def drive_command(
    vehicle: Vehicle,
    q0: ArrayLike,
    tt: ArrayLike,
    command: Command,
    steer_rate: float,
    *,
    max_step: float | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Integrate model (12) under one command from ``q0`` at ``tt[0]``.

    The steering moves to ``command.steer`` at ``steer_rate`` and then stays; the two phases
    are integrated separately with :func:`coverage_opt.motion.integrate.integrate_inputs`.

    Returns
    -------
    states : numpy.ndarray, shape (n, 4)
    inputs : numpy.ndarray, shape (n, 2)
        ``(u1, u2)`` at the samples (right-continuous at the switch).
    """
    from coverage_opt.motion.integrate import integrate_inputs

    q0 = np.asarray(q0, dtype=float)
    tt = np.asarray(tt, dtype=float)
    u1 = command.speed / vehicle.wheel_radius
    target = float(np.clip(command.steer, -vehicle.max_steer, vehicle.max_steer))
    delta = target - float(q0[3])
    u2 = math.copysign(steer_rate, delta) if delta else 0.0
    switch = abs(delta) / steer_rate
    rel = tt - tt[0]
    inputs = np.empty((tt.size, 2))
    inputs[:, 0] = u1
    inputs[:, 1] = np.where(rel < switch, u2, 0.0)
    states = np.empty((tt.size, 4))
    states[0] = q0
    q = q0
    t_sw = float(tt[0] + switch)
    for lo, hi, u in ((float(tt[0]), min(t_sw, float(tt[-1])), (u1, u2)), (t_sw, float(tt[-1]),
                                                                          (u1, 0.0))):
        if hi - lo <= 1e-12:
            continue
        mask = (tt > lo) & (tt <= hi)
        grid = np.concatenate([[lo], tt[mask]])
        if grid[-1] < hi - 1e-12:
            grid = np.append(grid, hi)
        qs = integrate_inputs(vehicle, q, grid, _constant(u), max_step=max_step)
        states[mask] = qs[1 : 1 + int(np.count_nonzero(mask))]
        q = qs[-1]
    if abs(target) >= vehicle.max_steer:  # the ramp ends exactly on the limit
        states[:, 3] = np.clip(states[:, 3], -vehicle.max_steer, vehicle.max_steer)
    return states, inputs
