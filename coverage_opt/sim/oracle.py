"""Collision oracle: was a collision avoidable by *some* admissible motion of the car? (issue 14)

For every collision of an executed run (a maximal interval with the true constraint (2)
violated, :func:`coverage_opt.sim.metrics.clearance_check`) the oracle decides, with full
knowledge of every obstacle's **true** motion (its schedule, velocity changes included), whether
the car could have avoided it from the moment it could first have known of the threat:

* ``threat_t``: the start of the last uninterrupted interval, ending at first contact, during
  which the obstacle's centre was within the sensing radius ``R_m`` of the executed guide point
  (Assumption 3: before that the robot could not know the obstacle at all);
* a **witness** is a motion that follows the executed run up to a start time
  ``t_s >= threat_t`` and then drives piecewise-constant inputs (pieces of ``piece`` seconds:
  ``u1`` with ``|rho u1| <= speed``, braking and reversing allowed, and a constant ``u2`` that
  moves the steering linearly to a target in ``[-phi_max, phi_max]`` within the steering-rate
  limit), integrated through model (12), that keeps the body disk clear of **every** obstacle's
  true disk (``min |O(t) - O_i(t)| - (r0 + r_i) >= margin``) from ``t_s`` until ``after``
  seconds past the end of the collision interval, and does not leave ``Omega`` further than the
  robot already was outside it at ``t_s``;
* the search (:func:`find_witness`) is a cross-entropy optimisation over such input sequences
  (seeded, vectorised fixed-step RK4 of :func:`coverage_opt.motion.vehicle.kinematics`, scored
  by the true clearance), tried from several start times between ``threat_t`` and the contact
  (latest first; at most ``lookback`` seconds before the contact, and the witness horizon is
  capped at ``max_horizon``);
* a candidate is accepted only after an **independent** re-check: integrated again with
  :func:`coverage_opt.motion.integrate.integrate_inputs` (scipy, adaptive) and checked densely
  with :func:`coverage_opt.sim.metrics.clearance_check` against the true obstacles.

For an avoidable collision with an obstacle whose velocity changed between ``threat_t`` and
the contact, the search is repeated from start times after its last change (``after_change``):
a collision avoidable only from before the change needed foreknowledge of the change, which a
constant-velocity prediction (Assumption 4) does not have.

``avoidable`` means a verified witness exists (it is returned). ``unavoidable`` means the
search found none: a statement about this search (its sample budget, its start times, its
horizon), not a proof that none exists; the budget is recorded with every event.

The oracle shares the vehicle model and the integrator with the planner, nothing else: it never
imports the trajectory stage's planner, escape or fallback code.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.vehicle import Vehicle, kinematics
from coverage_opt.trajectory.obstacles import Obstacle
from coverage_opt.types import FloatArray
from coverage_opt.validate import integer_at_least, nonnegative, positive

__all__ = [
    "OracleOptions",
    "CollisionEvent",
    "threat_time",
    "find_witness",
    "classify_collisions",
    "classify_document",
]

CLASSES = ("avoidable", "unavoidable")


@dataclass(frozen=True, slots=True)
class OracleOptions:
    """Budget of the oracle's search.

    Attributes
    ----------
    piece : float
        Duration of one input piece [s].
    dt : float
        RK4 step of the search [s] (divides ``piece``).
    samples : int
        Input sequences per cross-entropy iteration.
    iterations : int
        Cross-entropy iterations per start time.
    elite : float
        Fraction of the samples refitted each iteration.
    margin : float
        Clearance a witness must keep at the search's samples [m] (the re-check is dense).
    after : float
        How long past the end of the collision interval the witness must stay clear [s].
    lookback : float
        Earliest start time considered, in seconds before first contact [s].
    max_horizon : float
        Longest witness (start time to end of the check) [s].
    seed : int
        Seed of the search (every event uses ``seed + event index``).
    """

    piece: float = 0.5
    dt: float = 0.05
    samples: int = 384
    iterations: int = 6
    elite: float = 0.1
    margin: float = 0.02
    after: float = 2.0
    lookback: float = 12.0
    max_horizon: float = 16.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("piece", "dt", "elite", "after", "lookback", "max_horizon"):
            object.__setattr__(self, name, positive(getattr(self, name), name))
        object.__setattr__(self, "margin", nonnegative(self.margin, "margin", unit="m"))
        object.__setattr__(self, "samples", integer_at_least(self.samples, "samples", 8))
        object.__setattr__(self, "iterations", integer_at_least(self.iterations, "iterations", 1))
        object.__setattr__(self, "seed", integer_at_least(self.seed, "seed", 0))
        ratio = self.piece / self.dt
        if abs(ratio - round(ratio)) > 1e-9 or self.elite > 1.0:
            raise InvalidParameterError(
                f"OracleOptions: piece / dt must be an integer and elite <= 1, got piece = "
                f"{self.piece!r}, dt = {self.dt!r}, elite = {self.elite!r}"
            )

    def to_dict(self) -> dict[str, Any]:
        """The budget as plain data (recorded with every event)."""
        return {name: getattr(self, name) for name in self.__dataclass_fields__}


@dataclass(frozen=True, slots=True)
class CollisionEvent:
    """One classified collision.

    Attributes
    ----------
    t : float
        First contact [s].
    t_end : float
        End of the collision interval [s].
    obstacle : int
        Index of the obstacle in the world's list.
    depth : float
        Least clearance during the interval [m] (negative).
    threat_t : float
        Earliest time the robot could have known of the obstacle before this contact [s].
    cls : str
        ``"avoidable"`` or ``"unavoidable"``.
    witness : dict or None
        For ``avoidable``: ``t_start`` [s], ``state`` (4 floats), ``pieces`` (rows ``[t0, t1,
        u1, u2]``, [s], [rad/s]), ``t_check_end`` [s], ``min_clearance`` [m] (dense re-check).
    tried : tuple of float
        Start times searched [s].
    best_clearance : float
        Best clearance the search reached over all start times [m].
    after_change : dict or None
        For an avoidable collision with an obstacle that changed velocity between
        ``threat_t`` and the contact: ``t_change`` (its last change before contact [s]) and
        ``avoidable`` (a witness also exists starting at or after it, i.e. with what a
        constant-velocity prediction of the sensed obstacle could know; with ``instants``,
        starting at a sampling instant after it). ``None`` otherwise.
    """

    t: float
    t_end: float
    obstacle: int
    depth: float
    threat_t: float
    cls: str
    witness: dict[str, Any] | None
    tried: tuple[float, ...]
    best_clearance: float
    after_change: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        """The interface of issue 14 (``t, obstacle, threat_t, class, witness``) plus details."""
        return {
            "t": self.t,
            "t_end": self.t_end,
            "obstacle": self.obstacle,
            "depth": self.depth,
            "threat_t": self.threat_t,
            "class": self.cls,
            "witness": self.witness,
            "tried": list(self.tried),
            "best_clearance": self.best_clearance,
            "after_change": self.after_change,
        }


def threat_time(
    t: ArrayLike, xy: ArrayLike, obstacle: Obstacle, sensing_radius: float, t_contact: float
) -> float:
    """Start of the last interval, ending at ``t_contact``, with the obstacle sensed [s].

    Visibility is evaluated at the executed samples (the sensor's rule: centre within ``R_m``
    of the guide point). If the obstacle is not visible at the last sample before contact (a
    sensing radius smaller than the contact distance) the threat time is the contact itself.

    Examples
    --------
    >>> ob = Obstacle((10.0, 0.0), 0.5, (-1.0, 0.0))
    >>> tt = np.linspace(0.0, 9.0, 91)
    >>> threat_time(tt, np.zeros((91, 2)), ob, 4.0, 9.0)
    6.0
    """
    t = np.asarray(t, dtype=float)
    xy = np.asarray(xy, dtype=float)
    upto = t <= t_contact
    if not np.any(upto):
        return float(t_contact)
    if not math.isfinite(sensing_radius):
        return float(t[0])
    tt, pts = t[upto], xy[upto]
    seen = np.hypot(*(pts - np.asarray(obstacle.position(tt))).T) <= sensing_radius
    if not seen[-1]:
        return float(t_contact)
    unseen = np.flatnonzero(~seen)
    return float(tt[0] if unseen.size == 0 else tt[unseen[-1] + 1])


def _rk4(q: FloatArray, u: FloatArray, h: float, vehicle: Vehicle) -> FloatArray:
    k1 = kinematics(q, u, vehicle)
    k2 = kinematics(q + 0.5 * h * k1, u, vehicle)
    k3 = kinematics(q + 0.5 * h * k2, u, vehicle)
    k4 = kinematics(q + h * k3, u, vehicle)
    return q + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def _rollout(
    q0: FloatArray,
    speed: FloatArray,
    target: FloatArray,
    vehicle: Vehicle,
    rate: float,
    opts: OracleOptions,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """States at every RK4 step of ``N`` sequences; returns (states (N, S+1, 4), u1, u2 (N, P))."""
    n, n_pieces = speed.shape
    sub = int(round(opts.piece / opts.dt))
    states = np.empty((n, n_pieces * sub + 1, 4))
    q = np.tile(q0, (n, 1))
    states[:, 0] = q
    u1 = speed / vehicle.wheel_radius
    u2 = np.empty_like(speed)
    for p in range(n_pieces):
        want = (np.clip(target[:, p], -1.0, 1.0) * vehicle.max_steer - q[:, 3]) / opts.piece
        u2[:, p] = np.clip(want, -rate, rate)
        u = np.stack([u1[:, p], u2[:, p]], axis=1)
        for s in range(sub):
            q = _rk4(q, u, opts.dt, vehicle)
            states[:, p * sub + s + 1] = q
    return states, u1, u2


def _scores(
    states: FloatArray,
    times: FloatArray,
    obstacles: Sequence[Obstacle],
    body_radius: float,
    region: Any,
    allowed_excess: float,
) -> tuple[FloatArray, FloatArray]:
    """(least true clearance, region excess beyond the allowance) of each sequence [m]."""
    n = states.shape[0]
    worst = np.full(n, np.inf)
    xy = states[:, :, :2]
    for ob in obstacles:
        c = np.asarray(ob.position(times))  # (S, 2)
        d = np.hypot(xy[:, :, 0] - c[None, :, 0], xy[:, :, 1] - c[None, :, 1])
        worst = np.minimum(worst, np.min(d, axis=1) - (body_radius + ob.radius))
    excess = np.zeros(n)
    if region is not None:
        import shapely

        poly = getattr(region, "polygon", region)
        pts = shapely.points(xy.reshape(-1, 2))
        dist = np.asarray(shapely.distance(poly, pts), dtype=float).reshape(n, -1)
        excess = np.maximum(np.max(dist, axis=1) - allowed_excess, 0.0)
    return worst, excess


def find_witness(
    state: ArrayLike,
    t_start: float,
    t_check_end: float,
    obstacles: Sequence[Obstacle],
    vehicle: Vehicle,
    *,
    region: Any = None,
    options: OracleOptions | None = None,
    rng: np.random.Generator | None = None,
) -> tuple[dict[str, Any] | None, float]:
    """Search for an input sequence from ``state`` at ``t_start`` clear until ``t_check_end``.

    Returns
    -------
    (witness, best) : dict or None, float
        The verified witness (see :class:`CollisionEvent`) or ``None``, and the best clearance
        the search reached [m] (``-inf``-like values mean every sample left ``Omega``).
    """
    from coverage_opt.motion.integrate import integrate_inputs
    from coverage_opt.sim.metrics import clearance_check

    opts = options or OracleOptions()
    rng = rng if rng is not None else np.random.default_rng(opts.seed)
    q0 = np.asarray(state, dtype=float)
    n_pieces = max(1, int(math.ceil((t_check_end - t_start) / opts.piece - 1e-9)))
    sub = int(round(opts.piece / opts.dt))
    times = np.asarray(t_start + opts.dt * np.arange(n_pieces * sub + 1), dtype=float)
    rate = vehicle.max_steer_rate if vehicle.max_steer_rate is not None else math.inf
    vmax = vehicle.speed
    allowed = 0.0
    if region is not None:
        import shapely

        poly = getattr(region, "polygon", region)
        allowed = float(shapely.distance(poly, shapely.Point(q0[0], q0[1]))) + 1e-6
    # sampling distribution per piece: speed in [-vmax, vmax], steering target in [-1, 1]
    mean = np.zeros((2, n_pieces))
    std = np.ones((2, n_pieces))
    n = opts.samples
    n_elite = max(2, int(round(opts.elite * n)))
    best_val = -math.inf
    best: tuple[FloatArray, FloatArray] | None = None
    # fixed candidates: constant inputs (stop, brake-and-reverse, full forward, each lock)
    fixed = [(v, s) for v in (-1.0, -0.5, 0.0, 0.5, 1.0) for s in (-1.0, 0.0, 1.0)]
    for it in range(opts.iterations):
        sp = np.clip(mean[0] + std[0] * rng.standard_normal((n, n_pieces)), -1.0, 1.0)
        st = np.clip(mean[1] + std[1] * rng.standard_normal((n, n_pieces)), -1.0, 1.0)
        if it == 0:
            for k, (v, s) in enumerate(fixed):
                sp[k], st[k] = v, s
        if best is not None:
            sp[-1], st[-1] = best
        states, _, _ = _rollout(q0, sp * vmax, st, vehicle, rate, opts)
        worst, excess = _scores(states, times, obstacles, vehicle.radius, region, allowed)
        value = np.where(excess > 0.0, -10.0 - excess, worst)
        order = np.argsort(-value)
        if value[order[0]] > best_val:
            best_val = float(value[order[0]])
            best = (sp[order[0]].copy(), st[order[0]].copy())
        if best_val >= opts.margin:
            break
        el = order[:n_elite]
        mean = np.stack([sp[el].mean(axis=0), st[el].mean(axis=0)])
        std = np.maximum(np.stack([sp[el].std(axis=0), st[el].std(axis=0)]), 0.05)
    if best is None or best_val < opts.margin:
        return None, best_val
    # independent re-check: scipy's adaptive integrator, dense true clearance
    sp, st = best
    _, u1, u2 = _rollout(q0, (sp * vmax)[None, :], st[None, :], vehicle, rate, opts)
    pieces = [
        [float(t_start + p * opts.piece), float(t_start + (p + 1) * opts.piece),
         float(u1[0, p]), float(u2[0, p])]
        for p in range(n_pieces)
    ]
    q = q0
    ts_all, qs_all = [np.array([t_start])], [q0[None, :]]
    for t0, t1, a, b in pieces:
        grid = np.linspace(t0, t1, 2 * sub + 1)
        qs = integrate_inputs(vehicle, q, grid, _constant(a, b), max_step=opts.dt)
        ts_all.append(grid[1:])
        qs_all.append(qs[1:])
        q = qs[-1]
    tt = np.concatenate(ts_all)
    qq = np.concatenate(qs_all)
    rep = clearance_check(tt, qq[:, :2], obstacles, vehicle.radius)
    if rep.min_clearance < 0.0 or np.max(np.abs(qq[:, 3])) > vehicle.max_steer + 1e-9:
        return None, best_val
    if region is not None:
        import shapely

        poly = getattr(region, "polygon", region)
        if float(np.max(shapely.distance(poly, shapely.points(qq[:, :2])))) > allowed + 1e-3:
            return None, best_val
    witness = {
        "t_start": float(t_start),
        "state": [float(v) for v in q0],
        "pieces": pieces,
        "t_check_end": float(tt[-1]),
        "min_clearance": float(rep.min_clearance),
    }
    return witness, best_val


def _constant(a: float, b: float) -> Callable[[float], tuple[float, float]]:
    """The input function ``t -> (a, b)`` of one piece."""
    return lambda _t: (a, b)


def _state_at(t: FloatArray, states: FloatArray, when: float) -> tuple[float, FloatArray]:
    """The last executed sample at or before ``when`` (time and state)."""
    k = int(np.searchsorted(t, when, side="right")) - 1
    k = max(k, 0)
    return float(t[k]), states[k]


def classify_collisions(
    t: ArrayLike,
    states: ArrayLike,
    obstacles: Sequence[Obstacle],
    vehicle: Vehicle,
    sensing_radius: float,
    intervals: Sequence[tuple[float, float]],
    *,
    region: Any = None,
    options: OracleOptions | None = None,
    instants: ArrayLike | None = None,
) -> tuple[CollisionEvent, ...]:
    """Classify every collision interval of an executed run (see the module docstring).

    Parameters
    ----------
    t : array_like (K,)
        Executed sample times [s] (non-decreasing; repeated step-boundary instants allowed).
    states : array_like (K, 4)
        Executed states of the real robot (guide point) [m], [rad].
    obstacles : sequence of Obstacle
        Every obstacle with its true schedule.
    vehicle : Vehicle
    sensing_radius : float
        ``R_m`` [m] (``inf``: known from the run's start).
    intervals : sequence of (float, float)
        Collision intervals (:attr:`ClearanceReport.collision_intervals`) [s].
    region : Region or shapely Polygon, optional
        ``Omega`` (witnesses may not leave it further than the robot already was).
    options : OracleOptions, optional
    instants : array_like, optional
        The run's sampling instants (where its re-planning steps start) [s]. When given, the
        ``after_change`` search starts only at instants at or after the change (the loop senses
        the new velocity at its next instant); the main search is not restricted.

    Returns
    -------
    tuple of CollisionEvent
    """
    opts = options or OracleOptions()
    t = np.asarray(t, dtype=float)
    q = np.asarray(states, dtype=float)
    if t.ndim != 1 or q.shape != (t.size, 4):
        raise InvalidParameterError(
            f"need times (K,) and states (K, 4), got {t.shape} and {q.shape}"
        )
    events: list[CollisionEvent] = []
    for e, (a, b) in enumerate(intervals):
        # the obstacle in contact: least clearance over the interval's samples
        inside = (t >= a - 1e-9) & (t <= b + 1e-9)
        if not np.any(inside):
            inside = np.zeros(t.size, dtype=bool)
            inside[min(int(np.searchsorted(t, a)), t.size - 1)] = True
        tt, xy = t[inside], q[inside, :2]
        depth = [
            float(np.min(np.hypot(*(xy - np.asarray(ob.position(tt))).T))) - vehicle.radius
            - ob.radius
            for ob in obstacles
        ]
        j = int(np.argmin(depth))
        threat = threat_time(t, q[:, :2], obstacles[j], sensing_radius, a)
        t_end = b + opts.after
        earliest = max(threat, a - opts.lookback, float(t[0]), t_end - opts.max_horizon)
        starts = [a - d for d in (0.5, 1.0, 2.0, 3.0, 5.0, 8.0, 12.0) if a - d > earliest]
        starts.append(earliest)
        rng = np.random.default_rng(opts.seed + e)

        def search(
            candidates: Sequence[float], t_end: float = t_end, rng: np.random.Generator = rng
        ) -> tuple[dict[str, Any] | None, list[float], float]:
            found: dict[str, Any] | None = None
            seen: list[float] = []
            top = -math.inf
            for ts in candidates:
                t0, q0 = _state_at(t, q, ts)
                if seen and abs(t0 - seen[-1]) < 1e-9:
                    continue
                seen.append(t0)
                found, val = find_witness(
                    q0, t0, t_end, obstacles, vehicle, region=region, options=opts, rng=rng
                )
                top = max(top, val)
                if found is not None:
                    break
            return found, seen, top

        witness, tried, best = search(starts)
        # diagnostic: was it avoidable after the obstacle's last velocity change before contact,
        # i.e. with what a constant-velocity prediction of the sensed obstacle could know?
        after_change = None
        changes = [float(c) for c in obstacles[j].change_times if threat < c < a]
        if witness is not None and changes and (
            instants is not None or witness["t_start"] < changes[-1]
        ):
            tc = changes[-1]
            if instants is None:
                late = [x for x in starts if x >= tc] + [tc]
            else:
                inst = np.asarray(instants, dtype=float)
                late = [float(x) for x in inst[(inst >= tc) & (inst < a)]]
            w2 = search(sorted(set(late), reverse=True))[0] if late else None
            after_change = {"t_change": tc, "avoidable": w2 is not None}
        elif witness is not None and changes:
            after_change = {"t_change": changes[-1], "avoidable": True}
        events.append(
            CollisionEvent(
                t=float(a),
                t_end=float(b),
                obstacle=j,
                depth=float(depth[j]),
                threat_t=float(threat),
                cls="avoidable" if witness is not None else "unavoidable",
                witness=witness,
                tried=tuple(tried),
                best_clearance=float(best),
                after_change=after_change,
            )
        )
    return tuple(events)


def classify_document(doc: dict[str, Any], options: OracleOptions | None = None) -> list[dict]:
    """Classify the collisions of a run document (``simulate --json``, a run's artifact).

    Works on documents of any version that has ``trajectory``, ``obstacles`` (with
    ``center``, ``velocity``, ``schedule``, ``radius``), ``collision_intervals``, ``region``,
    ``sensing_radius`` and ``config.vehicle``: so runs recorded before the oracle existed can be
    classified afterwards.
    """
    import shapely

    tr = doc["trajectory"]
    t = np.asarray(tr["t"], dtype=float)
    states = np.column_stack([np.asarray(tr[k], dtype=float) for k in ("x", "y", "theta", "phi")])
    obstacles = [
        Obstacle(
            tuple(o["center"]),
            float(o["radius"]),
            tuple(o["velocity"]),
            schedule=tuple(tuple(s) for s in o["schedule"]),
        )
        for o in doc["obstacles"]
    ]
    v = doc["config"]["vehicle"]
    vehicle = Vehicle(
        wheelbase=v["wheelbase"],
        wheel_radius=v["wheel_radius"],
        radius=v["radius"],
        max_steer=v["max_steer"],
        max_steer_rate=v["max_steer_rate"],
        speed=v["speed"],
    )
    reg = doc["region"]
    region = shapely.Polygon(
        np.asarray(reg["exterior"], dtype=float), [np.asarray(h, dtype=float) for h in reg["holes"]]
    )
    rm = doc.get("sensing_radius")
    sensing = math.inf if rm is None else float(rm)
    intervals = [tuple(iv) for iv in doc.get("collision_intervals", [])]
    steps = tr.get("steps")
    instants = None if steps is None else t[np.asarray(steps, dtype=int)[:-1]]
    events = classify_collisions(
        t, states, obstacles, vehicle, sensing, intervals, region=region, options=options,
        instants=instants,
    )
    return [ev.to_dict() for ev in events]
