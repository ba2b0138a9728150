"""Waypoint states chosen over the whole route: heading and steering angle at every waypoint.

A patrol leg joins two full boundary states ``(x, y, theta, phi)``; the leg before a waypoint
and the leg after it share that state, so the steering angle (the curvature ``tan(phi) / l`` of
the rear-axle path) is continuous along the route. The seed fixes ``theta`` to the bisector of
the two legs and ``phi = 0`` (``waypoint_states = "paper"``): the curvature must fall to zero and
rise again at every waypoint, which roughly doubles the peak curvature and steering rate
(method notes §8b). :func:`route_states` (``"smooth"``) chooses every ``(theta_i, phi_i)`` before
driving, for the whole route at once:

* **Legs** are evaluated by :func:`~coverage_opt.motion.route_eval.evaluate_legs` (the
  ``alpha*`` member of the planner's index at the nominal-speed time law: steering, steering
  rate, chart, guide point against ``Omega``).
* **Cost.** Bending energy ``integral kappa^2 ds`` of each leg's rear-axle path [1/m], plus
  ``PENALTY * (1 + violation)`` for a leg that breaks a limit (with the context's reserve), so
  that a least-bad answer always exists and is reported as infeasible.
* **Search.** Dynamic programming (Viterbi, :func:`viterbi`) over candidate ``(theta, phi)``
  per waypoint: a 5 x 5 grid around a guess (the given headings, e.g. the paper's bisectors, and
  the steering of the circle through the previous, current and next waypoint), then finer
  grids around the previous optimum (iterative dynamic programming, :data:`SCHEDULE`). Every
  candidate pair of a leg is evaluated in one vectorised call.
* **Via poses.** A leg that is still infeasible (e.g. a 120 degree zig-zag of the spiral at
  ``R_c`` near the turning radius) gets intermediate states, and the states of a window around
  it are searched again. First (``RouteContext(cc_vias=True)``, ``[patrol] via_paths = "cc"``;
  off by default) from
  **continuous-curvature** paths (:mod:`coverage_opt.motion.cc_turns`: clothoid-arc-clothoid
  turns and a straight, curvature ramps of :data:`CC_SHARPNESS` times the servo's sharpness at
  nominal speed): on the leg between its current end states, and the whole window re-laid leg
  by leg along CC paths between the headings of Dubins references of :data:`CC_REF_RADII`
  (:func:`~coverage_opt.motion.dubins_chain.dubins_chain`); the via states carry the path's
  curvature as their steering angle, so neighbouring legs agree on it. The shortest CC variant
  whose whole window is feasible is taken unless a Dubins variant below is shorter. Then (and
  with ``cc_vias=False`` only) poses along a Dubins path between the leg's end states (radius
  ``k`` turning radii, ``k`` in :data:`VIA_RADII`, pieces of at most 60 degrees, the shortest of
  the six words whose samples stay in ``Omega``). Via poses are sub-goals of the patrol
  (``waypoint == -1``), not patrol waypoints.
* **Check.** The chosen states are re-checked densely against the full limits and the exact
  distance to ``Omega`` (:func:`~coverage_opt.motion.route_eval.check_legs`):
  :attr:`RouteStates.legs`, :attr:`RouteStates.feasible`.

:func:`connect` joins an arbitrary robot state (after a skip, from the start pose) to a
waypoint state the same way: the direct leg if it is feasible, else via poses along Dubins
paths of growing radius, states by the same search. The states do not depend on the ``a6``
solver.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.cc_turns import cc_limits, cc_path, cc_sample, cc_states
from coverage_opt.motion.dubins import dubins_paths, dubins_sample, dubins_waypoints
from coverage_opt.motion.dubins_chain import dubins_chain
from coverage_opt.motion.route_eval import (
    CHART_GUARD,
    LegChecks,
    RouteContext,
    as_route,
    check_legs,
    evaluate_legs,
    leg_basis,
    lobatto,
    wrap,
)
from coverage_opt.types import FloatArray, IntArray, Pose
from coverage_opt.validate import finite_array

__all__ = [
    "WaypointStates",
    "WAYPOINT_STATES",
    "PENALTY",
    "CUSP",
    "FLIP",
    "SCHEDULE",
    "REPAIR_SCHEDULE",
    "VIA_RADII",
    "ARC_RADII",
    "ARC_TURNS",
    "CONNECT_RADII",
    "LEAD_FACTOR",
    "CONNECT_BACKUP",
    "UNWIND_FROM",
    "UNWIND_OPTIONS",
    "RouteStates",
    "Connection",
    "route_states",
    "connect",
    "viterbi",
]

WaypointStates = Literal["smooth", "paper"]
WAYPOINT_STATES: tuple[str, ...] = ("smooth", "paper")
"""``"smooth"``: states chosen by :func:`route_states`; ``"paper"``: the given (bisector)
headings and zero steering, the seed's waypoints, for the reproduction."""

PENALTY = 1.0e3
"""Cost of a leg that breaks a limit, once plus per unit of normalised violation [1/m]."""

CUSP = 5.0
"""Cost of a gear change (a stop) at a waypoint chosen by the search [1/m]."""

FLIP = 5.0
"""Cost of driving a leg in the other gear than the patrol gives [1/m]."""

SCHEDULE: tuple[tuple[int, float, int, float], ...] = (
    (1, 0.30, 1, 0.35),
    (1, 0.20, 1, 0.25),
    (1, 0.12, 1, 0.15),
    (1, 0.06, 1, 0.08),
    (1, 0.03, 1, 0.04),
    (1, 0.015, 1, 0.02),
    (1, 0.008, 1, 0.01),
)
"""Passes of the search: (heading half-width in steps, heading step [rad], steering half-width,
steering step [x max_steer]); a pass searches the grid ``(2 w_t + 1) x (2 w_p + 1)`` around
the previous optimum (3 x 3 grids: measured on the built-in field's patrols, as good as 5 x 5
grids in the bending energy and the infeasible legs left, at a third of the time)."""

REPAIR_SCHEDULE: tuple[tuple[int, float, int, float], ...] = (
    (4, math.pi / 4, 1, 0.35),
) + SCHEDULE[1:]
"""Passes of the search around an infeasible leg: every heading first (steps of 45 degrees)."""

VIA_RADII: tuple[float, ...] = (1.25, 1.6, 2.0)
"""Radii of the Dubins paths tried for via poses, in minimum turning radii, in this order."""

ARC_RADII: tuple[float, ...] = (1.5, 2.0)
"""Radii [x the minimum turning radius] of the first arc of a one-cusp manoeuvre (an arc in
one gear to a via pose, then the other gear into the leg's end)."""

ARC_TURNS: tuple[float, ...] = tuple(
    math.radians(a) for a in (90.0, -90.0, 60.0, -60.0, 120.0, -120.0, 30.0, -30.0)
)
"""Heading changes [rad] of that arc, in the order tried."""

LEAD_FACTOR = 2.5
"""Lead pieces of via-pose Dubins paths: this many times the distance in which the steering
rate limit unwinds full lock at nominal speed (polynomial legs need that slack)."""

_CHUNK = 150_000  # candidate pairs x samples evaluated per call
_WINDOWS = (2, 4)  # waypoints on each side of a leg to repair, per round
_ROUNDS = 3  # rounds of repairs of infeasible legs (the third only if some are left)
_MAX_REPAIRS = 16  # legs repaired per round at most (bounds the time on hopeless routes)


# ====================================================================== results
@dataclass(frozen=True, slots=True, eq=False)  # arrays: compared by identity
class RouteStates:
    """Waypoint states of a route (:func:`route_states`).

    Attributes
    ----------
    mode : {"smooth", "paper"}
    points : numpy.ndarray, shape (M', 2)
        The driven points [m]: the route's waypoints and any via poses, in driving order.
    gears : numpy.ndarray of int, shape (M' - 1,)
        ``+1`` forward, ``-1`` reverse per leg.
    waypoint : numpy.ndarray of int, shape (M',)
        Index of each point in the input route, ``-1`` for a via pose.
    theta, phi : numpy.ndarray, shape (M',)
        Heading and steering angle of the (real) robot at every point [rad].
    legs : LegChecks
        The legs between them, checked densely against the full limits.
    feasible : bool
        Every leg feasible.
    infeasible_legs : tuple of int
        Indices (into ``points``) of the legs that break a limit.
    cost : float
        Sum of the legs' bending energies [1/m].
    seconds : float
        Wall time of search and check [s].
    passes : int
        Dynamic-programming passes over the whole route (0 for ``"paper"``).
    """

    mode: str
    points: FloatArray
    gears: IntArray
    waypoint: IntArray
    theta: FloatArray
    phi: FloatArray
    legs: LegChecks
    feasible: bool
    infeasible_legs: tuple[int, ...]
    cost: float
    seconds: float
    passes: int

    @property
    def vias(self) -> int:
        """Number of via poses inserted."""
        return int(np.count_nonzero(self.waypoint < 0))

    def summary(self) -> dict[str, Any]:
        """Plain numbers: ``mode``, ``feasible``, ``infeasible_legs`` (count), ``vias``,
        ``cost``, ``peak_steer`` [rad], ``peak_steer_rate`` [rad/s], ``max_outside`` [m],
        ``duration_s``, ``length`` [m] (guide point, at nominal speed), ``seconds``, ``passes``."""
        legs = self.legs
        n = legs.cost.size
        return {
            "mode": self.mode,
            "feasible": self.feasible,
            "infeasible_legs": len(self.infeasible_legs),
            "vias": self.vias,
            "cost": self.cost,
            "peak_steer": float(legs.peak_steer.max()) if n else 0.0,
            "peak_steer_rate": float(legs.peak_steer_rate.max()) if n else 0.0,
            "max_outside": float(legs.outside.max()) if n else 0.0,
            "duration_s": float(legs.duration.sum()),
            "length": float(legs.length.sum()),
            "seconds": self.seconds,
            "passes": self.passes,
        }


@dataclass(frozen=True, slots=True, eq=False)  # arrays: compared by identity
class Connection:
    """Sub-goals joining a robot state to a goal state (:func:`connect`).

    Attributes
    ----------
    states : numpy.ndarray, shape (n, 4)
        ``(x, y, theta, phi)`` of every sub-goal, the goal last.
    reverse : tuple of bool
        Per sub-goal: whether the leg into it is driven in reverse.
    feasible : bool
        Every leg within the full limits (dense check).
    legs : LegChecks
    kind : str
        ``"direct"`` or ``"via k"`` (via poses on a Dubins path of ``k`` turning radii).
    """

    states: FloatArray
    reverse: tuple[bool, ...]
    feasible: bool
    legs: LegChecks
    kind: str


# ====================================================================== dynamic programming
def viterbi(
    costs: Sequence[FloatArray], first: FloatArray | None = None
) -> tuple[np.ndarray, float]:
    """Cheapest path through a chain of candidate sets (Viterbi / dynamic programming).

    Parameters
    ----------
    costs : sequence of numpy.ndarray
        ``costs[i][a, b]``: cost from candidate ``a`` of stage ``i`` to candidate ``b`` of stage
        ``i + 1``, shapes ``(K_i, K_{i+1})``.
    first : numpy.ndarray, optional
        Cost of each candidate of stage 0 (default 0).

    Returns
    -------
    choice, total : numpy.ndarray of int, float
        The chosen candidate of every stage (``len(costs) + 1`` entries; ties go to the lowest
        index) and the total cost.

    Examples
    --------
    >>> c = [np.array([[1.0, 5.0], [2.0, 0.0]]), np.array([[3.0], [1.0]])]
    >>> choice, total = viterbi(c)
    >>> choice.tolist(), total
    ([1, 1, 0], 1.0)
    """
    k0 = costs[0].shape[0] if costs else (1 if first is None else len(first))
    value = np.zeros(k0) if first is None else np.asarray(first, dtype=float)
    back: list[np.ndarray] = []
    for c in costs:
        total = value[:, None] + c
        arg = np.argmin(total, axis=0)
        back.append(arg)
        value = total[arg, np.arange(c.shape[1])]
    j = int(np.argmin(value))
    best = float(value[j])
    choice = [j]
    for arg in reversed(back):
        j = int(arg[j])
        choice.append(j)
    return np.array(choice[::-1]), best


def _penalised(ev: dict[str, FloatArray]) -> FloatArray:
    v = ev["violation"]
    return ev["cost"] + np.where(v > 0.0, PENALTY * (1.0 + v), 0.0)


def _leg_costs(
    ctx: RouteContext,
    p: FloatArray,
    rev: FloatArray,
    cand_t: FloatArray,
    cand_p: FloatArray,
    clear: FloatArray,
) -> FloatArray:
    """Penalised costs ``(M - 1, K, K)`` of every leg and candidate pair, in blocks of legs."""
    m, k = cand_t.shape
    block = max(1, _CHUNK // (k * k * ctx.samples))
    out = np.empty((m - 1, k, k))
    for i0 in range(0, m - 1, block):
        i1 = min(m - 1, i0 + block)
        a, b = slice(i0, i1), slice(i0 + 1, i1 + 1)
        ev = evaluate_legs(
            ctx,
            p[a][:, None, None, :],
            cand_t[a][:, :, None],
            cand_p[a][:, :, None],
            p[b][:, None, None, :],
            cand_t[b][:, None, :],
            cand_p[b][:, None, :],
            rev[a][:, None, None],
            clearance=clear[a][:, None, None],
        )
        out[i0:i1] = _penalised(ev)
    return out


def _gear_viterbi(
    costs: FloatArray, flipped: FloatArray | None, free: np.ndarray, rev: FloatArray
) -> tuple[np.ndarray, np.ndarray]:
    """Viterbi over ``(candidate, gear of the incoming leg)`` where some legs' gears are free.

    ``costs[i]`` are the leg costs with the given gears, ``flipped[i]`` with the other gear
    (only read where ``free``); changing gear at a waypoint (a cusp) costs :data:`CUSP`, and a
    free leg driven in the other gear than given costs :data:`FLIP` once.
    """
    n, k, _ = costs.shape
    if flipped is None or not np.any(free):
        choice, _ = viterbi(list(costs))
        return choice, rev.copy()
    mats = []
    for i in range(n):
        g_opts = [rev[i], 1.0 - rev[i]] if free[i] else [rev[i]]
        g_in = [0.0]
        if i > 0:
            g_in = [rev[i - 1], 1.0 - rev[i - 1]] if free[i - 1] else [rev[i - 1]]
        blocks = []
        for gi in g_in:
            row = []
            for j, g in enumerate(g_opts):
                c = costs[i] if j == 0 else flipped[i] + FLIP
                cusp = CUSP if (i > 0 and gi != g) else 0.0
                row.append(c + cusp)
            blocks.append(np.concatenate(row, axis=1))
        mats.append(np.concatenate(blocks, axis=0))
    choice, _ = viterbi(mats)
    gears = rev.copy()
    for i in range(n):
        if free[i] and choice[i + 1] >= k:
            gears[i] = 1.0 - rev[i]
    return choice % k, gears


def _guess_phi(p: FloatArray, rev: FloatArray, ctx: RouteContext) -> FloatArray:
    """Steering of the circle through the previous, current and next point (0 at the ends and
    at cusps; mirrored on reverse legs), within the search's steering limit."""
    m = p.shape[0]
    out = np.zeros(m)
    if m < 3:
        return out
    a, b, c = p[:-2], p[1:-1], p[2:]
    ab, bc, ac = b - a, c - b, c - a
    cross = ab[:, 0] * bc[:, 1] - ab[:, 1] * bc[:, 0]
    denom = np.hypot(*ab.T) * np.hypot(*bc.T) * np.hypot(*ac.T)
    kappa = np.where(denom > 1e-12, 2.0 * cross / np.maximum(denom, 1e-300), 0.0)
    kappa = np.where(rev[:-1] == rev[1:], np.where(rev[1:] > 0, -kappa, kappa), 0.0)
    lim = ctx.steer_limit
    out[1:-1] = np.clip(np.arctan(ctx.vehicle.wheelbase * kappa), -lim, lim)
    return out


def _search(
    ctx: RouteContext,
    p: FloatArray,
    rev: FloatArray,
    th: FloatArray,
    ph: FloatArray,
    fix_t: np.ndarray,
    fix_p: np.ndarray,
    free: np.ndarray | None = None,
    schedule: tuple[tuple[int, float, int, float], ...] = SCHEDULE,
) -> tuple[FloatArray, FloatArray, FloatArray, int]:
    """Iterative dynamic programming over candidate ``(theta, phi)`` grids (:data:`SCHEDULE`).

    ``free`` marks legs whose gear the search may flip (cusps then cost :data:`CUSP`).
    Returns the headings, steering angles, reverse flags and the number of passes.
    """
    m = p.shape[0]
    th, ph, rev = th.copy(), ph.copy(), rev.copy()
    if m < 2:
        return th, ph, rev, 0
    if free is None:
        free = np.zeros(m - 1, dtype=bool)
    clear = ctx.segment_clearance(p[:-1], p[1:])
    lim = ctx.steer_limit
    scale = ctx.vehicle.max_steer
    base = rev.copy()
    passes = 0
    for half_t, dth, half_p, dph in schedule:
        offs_t = np.arange(-half_t, half_t + 1, dtype=float)
        offs_p = np.arange(-half_p, half_p + 1, dtype=float)
        ct = th[:, None, None] + dth * offs_t[None, :, None]
        cp = ph[:, None, None] + (dph * scale) * offs_p[None, None, :]
        ct, cp = (a.reshape(m, -1).copy() for a in np.broadcast_arrays(ct, cp))
        np.clip(cp, -lim, lim, out=cp)
        ct[fix_t] = th[fix_t, None]
        cp[fix_p] = ph[fix_p, None]
        costs = _leg_costs(ctx, p, base, ct, cp, clear)
        flipped = None
        if np.any(free):
            flipped = np.zeros_like(costs)
            idx = np.flatnonzero(free)
            for i in idx:
                flipped[i] = _leg_costs(
                    ctx, p[i : i + 2], 1.0 - base[i : i + 1], ct[i : i + 2], cp[i : i + 2],
                    clear[i : i + 1],
                )[0]
        choice, rev = _gear_viterbi(costs, flipped, free, base)
        th = ct[np.arange(m), choice]
        ph = cp[np.arange(m), choice]
        passes += 1
    return th, ph, rev, passes


# ====================================================================== via poses
def _mirror(x: float, y: float, th: float, l: float) -> tuple[float, float, float]:  # noqa: E741
    """The mirrored car's pose (:func:`coverage_opt.sim.legs.mirror_states`), an involution."""
    return x - l * math.cos(th), y - l * math.sin(th), float(wrap(th + math.pi))


def _dubins_vias(
    ctx: RouteContext,
    a: tuple[float, float, float],
    b: tuple[float, float, float],
    reverse: bool,
    radius: float,
) -> list[tuple[float, float, float]]:
    """Intermediate poses (real guide point, heading) on a Dubins path from ``a`` to ``b``.

    A reverse leg is planned for the mirrored car (forward) and mapped back. The path leaves
    ``a`` and reaches ``b`` on straight lead pieces, ``radius / 2`` long or the distance
    :data:`LEAD_FACTOR` times that in which the steering rate limit at nominal speed unwinds full
    lock, whichever is longer: a Dubins arc ending at the goal would leave the steering no room
    to reach the goal's steering angle. Among the Dubins words between the lead poses, the
    shortest whose guide-point samples stay in ``Omega`` (grid, ``margin``) is used, else the
    least outside; arcs are cut into pieces of at most 60 degrees, and a piece shorter than
    ``radius / 2`` is merged into the next.
    """
    l = ctx.vehicle.wheelbase  # noqa: E741 - the paper's symbol
    pa, pb = (_mirror(*a, l), _mirror(*b, l)) if reverse else (a, b)
    veh = ctx.vehicle
    lead = 0.5 * radius
    if veh.max_steer_rate is not None:  # room to unwind full lock at the rate limit, with slack
        lead = max(lead, LEAD_FACTOR * veh.max_steer * veh.speed / veh.max_steer_rate)
    la = (pa[0] + lead * math.cos(pa[2]), pa[1] + lead * math.sin(pa[2]), pa[2])
    lb = (pb[0] - lead * math.cos(pb[2]), pb[1] - lead * math.sin(pb[2]), pb[2])
    paths = dubins_paths(Pose(*la), Pose(*lb), radius)
    if not paths:  # pragma: no cover - some word always joins two poses
        return []
    best, best_out = paths[0], math.inf
    if ctx.grid is not None:
        for path in paths:
            pts = dubins_sample(path, 0.25 * max(l, 0.1))
            arr = np.array([(q.x, q.y, q.theta) for q in pts])
            if reverse:  # the real guide point, reflected through the rear axle
                arr[:, 0] += l * np.cos(arr[:, 2])
                arr[:, 1] += l * np.sin(arr[:, 2])
            out = float(np.max(ctx.outside(arr[:, 0], arr[:, 1])))
            if out <= ctx.margin:
                best, best_out = path, out
                break
            if out < best_out:
                best, best_out = path, out
    poses = [Pose(*la), *dubins_waypoints(best)[:-1], Pose(*lb)]
    kept: list[tuple[float, float, float]] = []
    prev = (pa[0], pa[1])
    gap = 0.5 * radius
    for k, q in enumerate(poses):
        lead_pose = k in (0, len(poses) - 1)
        near_prev = math.hypot(q.x - prev[0], q.y - prev[1]) < gap * (0.99 if lead_pose else 1)
        near_goal = math.hypot(q.x - pb[0], q.y - pb[1]) < gap * (0.99 if lead_pose else 1)
        if near_prev or (near_goal and not lead_pose):
            continue
        kept.append((q.x, q.y, q.theta))
        prev = (q.x, q.y)
    if reverse:
        kept = [_mirror(*q, l) for q in kept]
    return kept


CC_SHARPNESS: tuple[float, ...] = (2.0, 4.0, 8.0)
"""Sharpness factors of the continuous-curvature via paths (:func:`_cc_vias`), in the order
tried: ``sigma`` is this many times the servo's at nominal speed (the time law slows the legs
that need more, :mod:`coverage_opt.motion.timing`)."""

CC_STEER = 0.95
"""Peak steering of the CC via paths' arcs, as a fraction of the search's (reserved) limit:
a polynomial leg between two states on an arc bulges (measured: +3 % in ``phi`` over 30
degrees of arc, +7 % over 45)."""

CC_MAX_TURN = math.radians(30.0)
"""Largest heading change between two via poses on a CC path's arcs [rad]."""

CC_WINDOW_SHARPNESS = 4.0
"""Sharpness factor of the CC paths that re-lay a repair window along a Dubins reference."""

CC_REF_RADII: tuple[float, ...] = (1.0, 1.2, 1.4, 1.7)
"""Radii of the Dubins references (:func:`~coverage_opt.motion.dubins_chain.dubins_chain`)
whose headings the CC windows follow, in units of the CC paths' smallest radius."""

CC_GAP = 0.1
"""Shortest leg between CC via poses, in wheelbases (junctions closer than that are merged)."""

CC_SCHEDULE: tuple[tuple[int, float, int, float], ...] = SCHEDULE[2:]
"""Passes of the search around CC via poses: near their reference states only."""


def _cc_vias(
    ctx: RouteContext,
    a: tuple[float, float, float],
    b: tuple[float, float, float],
    reverse: bool,
    sharpness: float,
    phi_a: float = 0.0,
    phi_b: float = 0.0,
) -> list[tuple[float, float, float, float]]:
    """Via states ``(x, y, theta, phi)`` (real guide point) on a continuous-curvature path.

    The rear axle's CSC path of clothoid-arc-clothoid turns (:func:`~coverage_opt.motion.
    cc_turns.cc_path`; limits of :func:`~coverage_opt.motion.cc_turns.cc_limits` with the
    context's reserve, :data:`CC_STEER` and ``sharpness``) from ``a`` to ``b``, starting and
    ending at the curvatures of the steering angles ``phi_a``, ``phi_b`` [rad] (within the
    path's limit); a reverse leg is the mirrored car's forward path of the same rear axle. The
    shortest path whose guide-point samples stay in ``Omega`` (grid, ``margin``) is cut at the
    junctions of its pieces and every :data:`CC_MAX_TURN` on arcs, no two states closer than
    :data:`CC_GAP` wheelbases (arc length), nor to the end. The states' steering angles
    ``phi = atan(l kappa)`` (mirrored for reverse) make the curvature of neighbouring legs
    consistent. Empty if there is no such path.
    """
    veh = ctx.vehicle
    l = veh.wheelbase  # noqa: E741 - the paper's symbol
    half = 0.5 * l
    flip = math.pi if reverse else 0.0
    sign = -1.0 if reverse else 1.0

    def rear(q: tuple[float, float, float]) -> tuple[float, float, float]:
        return (q[0] - half * math.cos(q[2]), q[1] - half * math.sin(q[2]), q[2] + flip)

    def guide(st: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        th = st[:, 2] - flip
        return (st[:, 0] + half * np.cos(th), st[:, 1] + half * np.sin(th), th,
                sign * np.arctan(l * st[:, 3]))

    def inside(path: Any) -> bool:
        if ctx.grid is None:
            return True
        gx, gy, _, _ = guide(cc_sample(path, 0.25 * max(l, 0.1)))
        return bool(np.max(ctx.outside(gx, gy)) <= ctx.margin)

    lim = cc_limits(veh, reserve=ctx.reserve, sharpness=sharpness, steer_fraction=CC_STEER)
    path = cc_path(rear(a), rear(b), lim, accept=inside, kappa_start=sign * math.tan(phi_a) / l,
                   kappa_goal=sign * math.tan(phi_b) / l)
    if path is None:
        return []
    st = cc_states(path, CC_MAX_TURN, min_gap=CC_GAP * l)
    if st.shape[0] == 0:
        return []
    gx, gy, th, ph = guide(st)
    return [
        (float(x), float(y), float(wrap(t)), float(f))
        for x, y, t, f in zip(gx, gy, th, ph, strict=True)
    ]


_DENSE = lobatto(33)
_DENSE_BASIS = leg_basis(_DENSE)


def _cc_window(
    ctx: RouteContext,
    arrays: dict[str, np.ndarray],
    ref: FloatArray,
    a: int,
    b: int,
    sharpness: float,
    col: int,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, np.ndarray, np.ndarray, IntArray] | None:
    """The window ``a..b`` re-laid along CC paths between the Dubins reference's headings.

    Every leg of the window gets the via states of :func:`_cc_vias` between its ends: the
    window's own end points keep their states when they are fixed (inside the route), the
    others start from the reference's heading ``ref[:, col]`` (:func:`_references`; where the
    point has one: a waypoint) with zero steering. Returns the window's points, headings, steering
    angles, reverse flags, fixed-state masks and origins, or None if no leg got via poses.
    """
    p, rev, th, ph = arrays["p"], arrays["rev"], arrays["th"], arrays["ph"]
    fix_t, fix_p, origin = arrays["fix_t"], arrays["fix_p"], arrays["origin"]
    m = p.shape[0]
    et, ef = th[a : b + 1].copy(), ph[a : b + 1].copy()
    for k in range(a, b + 1):
        keep = (k == a and a > 0) or (k == b and b < m - 1)
        r = ref[k, col]
        if not keep and np.isfinite(r):
            if not fix_t[k]:
                et[k - a] = r
            if not fix_p[k]:
                ef[k - a] = 0.0
    pts, tt, ff, rr, ft, fp, org = [p[a]], [et[0]], [ef[0]], [], [fix_t[a]], [fix_p[a]], [origin[a]]
    added = 0
    for k in range(a, b):
        qa = (float(p[k, 0]), float(p[k, 1]), float(et[k - a]))
        qb = (float(p[k + 1, 0]), float(p[k + 1, 1]), float(et[k + 1 - a]))
        vias = _cc_vias(ctx, qa, qb, bool(rev[k]), sharpness, float(ef[k - a]),
                        float(ef[k + 1 - a]))
        for x, y, t, f in vias:
            pts.append(np.array([x, y]))
            tt.append(t)
            ff.append(f)
            rr.append(rev[k])
            ft.append(False)
            fp.append(False)
            org.append(-1)
        added += len(vias)
        pts.append(p[k + 1])
        tt.append(et[k + 1 - a])
        ff.append(ef[k + 1 - a])
        rr.append(rev[k])
        ft.append(bool(fix_t[k + 1]))
        fp.append(bool(fix_p[k + 1]))
        org.append(origin[k + 1])
    if not added:
        return None
    return (np.array(pts, dtype=float), np.array(tt), np.array(ff), np.array(rr),
            np.array(ft, dtype=bool), np.array(fp, dtype=bool), np.array(org, dtype=origin.dtype))


def _evaluate_chain(
    ctx: RouteContext,
    p: FloatArray,
    rev: FloatArray,
    th: FloatArray,
    ph: FloatArray,
    full: bool = False,
) -> dict[str, FloatArray]:
    """The legs of a chain at 33 samples, against the search's reserved limits (or the full
    ones, ``full``): what decides whether a leg needs a repair (full limits), a repair is
    taken and a connection is feasible (reserved limits)."""
    veh = ctx.vehicle
    steer_limit: float | None = None
    rate_limit: float | None = None
    if full:
        rate = veh.max_steer_rate
        steer_limit = veh.max_steer
        rate_limit = math.inf if rate is None else float(rate)
    return evaluate_legs(
        ctx, p[:-1], th[:-1], ph[:-1], p[1:], th[1:], ph[1:], rev,
        s=_DENSE, basis=_DENSE_BASIS, clearance=ctx.segment_clearance(p[:-1], p[1:]),
        steer_limit=steer_limit, rate_limit=rate_limit,
    )


def _window_cost(
    ctx: RouteContext, p: FloatArray, rev: FloatArray, th: FloatArray, ph: FloatArray
) -> tuple[float, int, float]:
    """Penalised cost of a chain (with its cusps), how many of its legs break a limit, and its
    guide-point length [m]."""
    ev = _evaluate_chain(ctx, p, rev, th, ph)
    cusps = int(np.count_nonzero(np.diff(rev) != 0)) if rev.size > 1 else 0
    cost = float(np.sum(_penalised(ev))) + CUSP * cusps
    return cost, int(np.count_nonzero(ev["violation"] > 0.0)), float(np.sum(ev["length"]))


def _splice(
    arrays: dict[str, np.ndarray], a: int, b: int, window: tuple[np.ndarray, ...]
) -> dict[str, np.ndarray]:
    """The route's arrays with points ``a..b`` replaced by a window's (points, headings,
    steering angles, reverse flags of its legs, fixed masks, origins); what
    :func:`_references` keeps (the route's input and its references) is carried over."""
    wp, wt, wf, wr, st_t, st_p, w_origin = window
    p, th, ph, rev = arrays["p"], arrays["th"], arrays["ph"], arrays["rev"]
    origin = arrays["origin"]
    out = {
        "p": np.concatenate([p[:a], wp, p[b + 1 :]]),
        "th": np.concatenate([th[:a], wt, th[b + 1 :]]),
        "ph": np.concatenate([ph[:a], wf, ph[b + 1 :]]),
        "rev": np.concatenate([rev[:a], wr, rev[b:]]),
        "origin": np.concatenate([origin[:a], w_origin, origin[b + 1 :]]),
        "fix_t": np.concatenate([arrays["fix_t"][:a], st_t, arrays["fix_t"][b + 1 :]]),
        "fix_p": np.concatenate([arrays["fix_p"][:a], st_p, arrays["fix_p"][b + 1 :]]),
    }
    for key in _INPUT_KEYS + ("ref_full",):
        if key in arrays:
            out[key] = arrays[key]
    return out


_INPUT_KEYS = ("p0", "rev0", "th0", "fix_t0")


def _references(ctx: RouteContext, arrays: dict[str, np.ndarray]) -> FloatArray:
    """Headings ``(M', len(CC_REF_RADII))`` [rad] of the Dubins references at the route's
    current points (NaN at via poses): :func:`~coverage_opt.motion.dubins_chain.dubins_chain`
    through the route's input waypoints at :data:`CC_REF_RADII` x the CC paths' smallest radius,
    the given headings at fixed points; computed once, when a repair first needs them."""
    full = arrays.get("ref_full")
    if full is None:
        p, rev, th, fix_t = (arrays[k] for k in _INPUT_KEYS)
        lim = cc_limits(ctx.vehicle, reserve=ctx.reserve, steer_fraction=CC_STEER)
        gears = np.where(rev > 0, -1, 1)
        full = np.column_stack([
            dubins_chain(p, gears, k / lim.kappa, ctx.vehicle.wheelbase).theta
            for k in CC_REF_RADII
        ])
        full[fix_t] = th[fix_t, None]
        arrays["ref_full"] = full
    origin = arrays["origin"]
    out = np.full((origin.size, full.shape[1]), np.nan)
    out[origin >= 0] = full[origin[origin >= 0]]
    return out


def _repair_leg(
    ctx: RouteContext,
    arrays: dict[str, np.ndarray],
    i: int,
    window: int = 2,
    quick: bool = False,
) -> dict[str, np.ndarray] | None:
    """Try to make leg ``i`` feasible; return the changed arrays, or None if nothing helped.

    A window of ``window`` points on each side (its end states fixed unless they are the
    route's) is searched again with the gears free (cusps allowed) and every heading
    (:data:`REPAIR_SCHEDULE`), first as it is, then with via poses on leg ``i``: its midpoint;
    poses along Dubins paths of :data:`VIA_RADII` turning radii; when the leg starts at the
    robot's fixed start state, one-cusp manoeuvres (an arc of :data:`ARC_RADII` x
    :data:`ARC_TURNS` in either gear, then the other gear into the leg's end) and two-cusp ones
    (two such arcs); Dubins paths in the other gear; a cusp first (:func:`_cusp_pose`) and
    Dubins poses from there; one-cusp manoeuvres anywhere (last). The first
    variant whose window is feasible is taken, else the cheapest one that improves on the
    current window; variants with via poses only if they leave fewer infeasible legs in the
    window (all feasible, or fewer next to other infeasible legs, as three in a row at a field's
    corner: they are then repaired one at a time) and lengthen it by at most the leg's length
    plus one loop of the Dubins radius.
    """
    p, rev, th, ph = arrays["p"], arrays["rev"], arrays["th"], arrays["ph"]
    fix_t, fix_p, origin = arrays["fix_t"], arrays["fix_p"], arrays["origin"]
    m = p.shape[0]
    a, b = max(0, i - window), min(m - 1, i + 1 + window)
    current, bad0, length0 = _window_cost(
        ctx, p[a : b + 1], rev[a:b], th[a : b + 1], ph[a : b + 1]
    )
    chord = float(np.hypot(*(p[i + 1] - p[i])))
    best: tuple[float, dict[str, np.ndarray], float, bool] | None = None
    radius0 = ctx.vehicle.min_turning_radius
    variants: list[Any] = [[]]
    mid = 0.5 * (p[i] + p[i + 1])
    heading = math.atan2(float(p[i + 1, 1] - p[i, 1]), float(p[i + 1, 0] - p[i, 0]))
    variants.append([(float(mid[0]), float(mid[1]), heading + math.pi * rev[i])])
    start = (float(p[i, 0]), float(p[i, 1]), float(th[i]))
    end = (float(p[i + 1, 0]), float(p[i + 1, 1]), float(th[i + 1]))
    g0 = float(rev[i])
    ref: FloatArray | None = None
    if ctx.cc_vias and not (fix_t[i] and fix_p[i]):  # (from the robot's start: manoeuvres)
        for sh in CC_SHARPNESS:  # continuous-curvature vias in the leg's gear
            variants.append(("cc", sh, 0.0, g0))
        if "p0" in arrays:
            for col in range(len(CC_REF_RADII)):  # the window along the Dubins references' headings
                variants.append(("ccwin", CC_WINDOW_SHARPNESS, col, g0))
    n_quick = len(variants) + len(VIA_RADII)
    for kr in VIA_RADII:  # Dubins vias in the leg's gear
        variants.append(("dubins", kr, 0.0, g0))
    if fix_t[i] and fix_p[i]:  # the robot's own start state: one-cusp manoeuvres first
        for kr in ARC_RADII:  # an arc in either gear, then straight into the leg's end
            for turn in ARC_TURNS:
                for first in (1.0 - g0, g0):
                    variants.append(("arc", kr, turn, first))
        for t1, t2 in itertools.product(ARC_TURNS[:6], repeat=2):  # two cusps
            variants.append(("arc2", ARC_RADII[-1], (t1, t2), g0))
    if quick:  # the cheap variants only (the first round)
        variants = variants[:n_quick]
    for kr in VIA_RADII if not quick else ():  # Dubins vias in the other gear
        variants.append(("dubins", kr, 0.0, 1.0 - g0))
    for gear in (g0, 1.0 - g0) if not quick else ():  # a cusp first, then Dubins vias
        for turn in (0.0, math.pi / 4, -math.pi / 4):
            variants.append(("cusp", VIA_RADII[0], turn, gear))
    for kr in ARC_RADII if not quick else ():  # one-cusp manoeuvres anywhere (last resort)
        for turn in ARC_TURNS[:4]:
            for first in (1.0 - g0, g0):
                if not (fix_t[i] and fix_p[i]):
                    variants.append(("arc", kr, turn, first))
    shortest: tuple[float, dict[str, np.ndarray]] | None = None
    for idx, variant in enumerate(variants):
        if shortest is not None and idx >= n_quick:
            break  # feasible CC vias: compared with the Dubins vias in the leg's gear only
        gear = g0
        first_gear = gear
        leg_gears: list[float] | None = None
        window_arrays = None
        vias: list[Any]
        if isinstance(variant, tuple):
            kind, kr, turn, gear = variant
            first_gear = gear
            radius = kr * radius0
            if kind == "cc":
                vias = _cc_vias(ctx, start, end, bool(gear), kr, float(ph[i]), float(ph[i + 1]))
                radius = radius0
            elif kind == "ccwin":
                if ref is None:
                    ref = _references(ctx, arrays)
                window_arrays = _cc_window(ctx, arrays, ref, a, b, kr, int(turn))
                vias = [] if window_arrays is None else [(0.0, 0.0, 0.0, 0.0)]
                radius = radius0
            elif kind == "dubins":
                vias = _dubins_vias(ctx, start, end, bool(gear), radius)
            elif kind == "arc":
                vias = [_arc_pose(start, bool(gear), radius, turn)]
                first_gear, gear = gear, 1.0 - gear
            elif kind == "arc2":
                p1 = _arc_pose(start, bool(gear), radius, turn[0])
                vias = [p1, _arc_pose(p1, not bool(gear), radius, turn[1])]
                leg_gears = [gear, 1.0 - gear, gear]
            else:
                cusp = _cusp_pose(start, bool(gear), CONNECT_BACKUP * radius0, turn)
                vias = [cusp, *_dubins_vias(ctx, cusp, end, bool(gear), radius)]
                first_gear = 1.0 - gear
            if not vias:
                continue
        else:
            vias, radius = variant, VIA_RADII[0] * radius0
        detour = chord + 2.0 * math.pi * radius  # at most one loop
        if window_arrays is not None:
            wp, wt, wf, wr, st_t, st_p, w_origin = window_arrays
            cc = True
        else:
            n = len(vias)
            cc = n > 0 and len(vias[0]) == 4  # CC via states carry their steering angle
            v = np.array(vias, dtype=float).reshape(n, 4 if cc else 3)
            j = i - a  # the leg's index in the window
            wp = np.concatenate([p[a : i + 1], v[:, :2], p[i + 1 : b + 1]])
            wt = np.concatenate([th[a : i + 1], v[:, 2], th[i + 1 : b + 1]])
            wf = np.concatenate([ph[a : i + 1], np.zeros(n), ph[i + 1 : b + 1]])
            if leg_gears is None:
                leg_gears = [first_gear, *([gear] * n)]
            wr = np.concatenate([rev[a:i], leg_gears, rev[i + 1 : b]])
            st_t = np.concatenate([fix_t[a : i + 1], np.zeros(n, bool), fix_t[i + 1 : b + 1]])
            st_p = np.concatenate([fix_p[a : i + 1], np.zeros(n, bool), fix_p[i + 1 : b + 1]])
            w_origin = np.concatenate(
                [origin[a : i + 1], np.full(n, -1, dtype=origin.dtype), origin[i + 1 : b + 1]]
            )
            if cc:
                wf[j + 1 : j + 1 + n] = v[:, 3]
            elif n:
                guess = _guess_phi(wp, wr, ctx)
                wf[j + 1 : j + 1 + n] = guess[j + 1 : j + 1 + n]
        n = int(np.count_nonzero(w_origin < 0) - np.count_nonzero(origin[a : b + 1] < 0))
        ft, fp = st_t.copy(), st_p.copy()
        if a > 0:
            ft[0] = fp[0] = True
        if b < m - 1:
            ft[-1] = fp[-1] = True
        free = np.ones(wr.size, dtype=bool)
        wt, wf, wr, _ = _search(
            ctx, wp, wr, wt, wf, ft, fp, free=free, schedule=CC_SCHEDULE if cc else REPAIR_SCHEDULE
        )
        cost, bad, length = _window_cost(ctx, wp, wr, wt, wf)
        ok = bad == 0
        if n and not (bad < bad0 and length <= length0 + detour):
            # via poses only when they leave fewer infeasible legs in the window (all of them
            # feasible, or, next to other infeasible legs, e.g. three in a row at a field's
            # corner, fewer than before) without a long detour
            continue

        if cc and not ok:  # CC vias only where they make the whole window feasible
            continue
        if cc:  # feasible CC vias: the shortest of them is taken (after all CC variants)
            if shortest is None or length < shortest[0]:
                shortest = (length, _splice(arrays, a, b, (wp, wt, wf, wr, st_t, st_p, w_origin)))
            continue
        if cost < current and (best is None or cost < best[0]):
            best = (cost, _splice(arrays, a, b, (wp, wt, wf, wr, st_t, st_p, w_origin)), length, ok)
        if ok and best is not None and best[0] == cost:
            break
    if shortest is not None and (best is None or not best[3] or shortest[0] < best[2]):
        return shortest[1]  # the shortest feasible CC window, unless a variant above is shorter
    return None if best is None else best[1]


def _refine(
    ctx: RouteContext,
    p: FloatArray,
    rev: FloatArray,
    origin: IntArray,
    th: FloatArray,
    ph: FloatArray,
    fix_t: np.ndarray,
    fix_p: np.ndarray,
) -> tuple[FloatArray, FloatArray, IntArray, FloatArray, FloatArray, np.ndarray, np.ndarray]:
    """Repair the legs the search left over the full limits (:func:`_repair_leg`, which aims at
    the reserved ones), from the back."""
    arrays = {"p": p, "rev": rev, "origin": origin, "th": th, "ph": ph, "fix_t": fix_t,
              "fix_p": fix_p}
    for rnd in range(_ROUNDS):
        ev = _evaluate_chain(
            ctx, arrays["p"], arrays["rev"], arrays["th"], arrays["ph"], full=True
        )
        bad = np.flatnonzero(ev["violation"] > 0.0)
        if bad.size == 0:
            break
        if ctx.cc_vias and "p0" not in arrays:  # for the Dubins references (CC windows)
            arrays.update(p0=p, rev0=rev, th0=th, fix_t0=fix_t)
        if ctx.grid is not None:  # a leg whose end lies outside (up to the grid) is hopeless
            pts = arrays["p"]
            out = ctx.outside(pts[:, 0], pts[:, 1]) > ctx.margin
            bad = bad[~(out[bad] | out[bad + 1])]
        changed = False
        for i in bad[::-1][:_MAX_REPAIRS].tolist():  # from the back: earlier indices stay valid
            new = _repair_leg(
                ctx, arrays, i, _WINDOWS[min(rnd, len(_WINDOWS) - 1)], quick=rnd == 0
            )
            if new is not None:
                arrays = new
                changed = True
        if not changed:
            break
    a = arrays
    return a["p"], a["rev"], a["origin"], a["th"], a["ph"], a["fix_t"], a["fix_p"]


# ====================================================================== public functions
def _bisectors(p: FloatArray, rev: FloatArray) -> FloatArray:
    """Bisector headings of the heading directions (as :mod:`coverage_opt.patrol.headings`)."""
    m = p.shape[0]
    if m == 1:
        return np.zeros(1)
    d = np.diff(p, axis=0)
    di = np.arctan2(d[:, 1], d[:, 0]) + np.pi * rev
    th = np.empty(m)
    th[0], th[-1] = di[0], di[-1]
    th[1:-1] = di[:-1] + 0.5 * wrap(di[1:] - di[:-1])
    return wrap(th)


def _fixed(value: Any, name: str) -> tuple[float | None, float | None]:
    if value is None:
        return None, None
    if not isinstance(value, tuple | list) or len(value) != 2:
        raise InvalidParameterError(f"{name} must be (theta, phi) [rad], got {value!r}")
    out = []
    for v, what in zip(value, ("theta", "phi"), strict=True):
        out.append(None if v is None else float(finite_array(v, f"{name} {what}")))
    return out[0], out[1]


def route_states(
    points: ArrayLike,
    gears: ArrayLike,
    context: RouteContext,
    *,
    theta: ArrayLike | None = None,
    mode: str = "smooth",
    start: tuple[float | None, float | None] | None = None,
    end: tuple[float | None, float | None] | None = None,
    vias: bool = True,
    check_samples: int = 101,
    fixed: ArrayLike | None = None,
) -> RouteStates:
    """Heading and steering angle of every waypoint of a route (see the module docstring).

    Parameters
    ----------
    points : array_like, shape (M, 2)
        Waypoint guide points in driving order [m].
    gears : array_like, shape (M - 1,)
        ``+1`` forward, ``-1`` reverse per leg.
    context : RouteContext
        Vehicle and limits, index, ``Omega`` and ``margin``, reserve.
    theta : array_like, shape (M,), optional
        Headings [rad]: the states of ``"paper"`` (required there) and the first guess of
        ``"smooth"`` (default: the bisectors of the legs' heading directions).
    mode : {"smooth", "paper"}
        ``"paper"`` returns ``theta`` as given and ``phi = 0``, checked, not searched.
    start, end : (theta or None, phi or None), optional
        Fixed heading and/or steering angle of the first / last waypoint [rad] (e.g. the
        robot's start state); ``None`` entries are chosen like the others.
    vias : bool
        Insert via poses on legs the search leaves infeasible (``"smooth"`` only).
    check_samples : int
        Samples per leg of the final dense check.
    fixed : array_like, shape (M, 2), optional
        Fixed ``(theta, phi)`` per waypoint [rad], NaN where the search chooses (e.g. zero
        steering at both ends of a long straight lane, which the bending energy alone would
        let drift sideways); ``start``/``end`` take precedence.

    Returns
    -------
    RouteStates

    Raises
    ------
    InvalidParameterError
        Bad shapes, an unknown mode, ``theta`` missing for ``"paper"``.

    Examples
    --------
    A 60 degree left turn: the paper's zero steering at the middle waypoint needs more steering
    than the smooth states.

    >>> from coverage_opt.motion.vehicle import Vehicle
    >>> ctx = RouteContext(Vehicle(wheelbase=0.6, max_steer=0.7, max_steer_rate=1.5))
    >>> pts = [[0.0, 0.0], [3.0, 0.0], [4.5, 2.598]]
    >>> paper = route_states(pts, [1, 1], ctx, theta=[0.0, 0.5236, 1.0472], mode="paper")
    >>> smooth = route_states(pts, [1, 1], ctx)
    >>> smooth.feasible, smooth.summary()["peak_steer"] < paper.summary()["peak_steer"]
    (True, True)
    """
    t0 = time.perf_counter()
    if mode not in WAYPOINT_STATES:
        raise InvalidParameterError(
            f"waypoint_states must be one of {WAYPOINT_STATES}, got {mode!r}"
        )
    if not isinstance(context, RouteContext):
        raise InvalidParameterError(
            f"context must be a RouteContext, got {type(context).__name__}"
        )
    ctx = context
    p, rev = as_route(points, gears)
    m = p.shape[0]
    if theta is None:
        if mode == "paper":
            raise InvalidParameterError("waypoint_states 'paper' needs the headings theta")
        th = _bisectors(p, rev)
    else:
        th = np.asarray(theta, dtype=float).reshape(-1).copy()
        if th.size != m or not np.all(np.isfinite(th)):
            raise InvalidParameterError(
                f"theta needs one finite heading per waypoint ({m}), got {th.size} values"
            )
    fix_t = np.zeros(m, dtype=bool)
    fix_p = np.zeros(m, dtype=bool)
    ph = np.zeros(m) if mode == "paper" else _guess_phi(p, rev, ctx)
    if fixed is not None:
        fx = np.asarray(fixed, dtype=float)
        if fx.shape != (m, 2):
            raise InvalidParameterError(
                f"fixed must have shape ({m}, 2) (theta, phi per waypoint), got {fx.shape}"
            )
        for col, vals, mask in ((0, th, fix_t), (1, ph, fix_p)):
            sel = np.isfinite(fx[:, col])
            if mode == "smooth":
                vals[sel] = fx[sel, col]
                mask |= sel
    for k, value, name in ((0, start, "start"), (m - 1, end, "end")):
        ft, fp = _fixed(value, name)
        if ft is not None:
            th[k], fix_t[k] = ft, True
        if fp is not None:
            ph[k], fix_p[k] = fp, True
    origin = np.arange(m)
    passes = 0
    if mode == "smooth":
        th, ph, rev, passes = _search(ctx, p, rev, th, ph, fix_t, fix_p)
        if vias:
            p, rev, origin, th, ph, fix_t, fix_p = _refine(
                ctx, p, rev, origin, th, ph, fix_t, fix_p
            )
    gears_out = np.where(rev > 0, -1, 1).astype(np.int64)
    legs = check_legs(ctx, p, gears_out, th, ph, samples=check_samples)
    bad = tuple(int(i) for i in np.flatnonzero(~legs.feasible))
    for arr in (p, gears_out, origin, th, ph):
        arr.flags.writeable = False
    return RouteStates(
        mode=mode,
        points=p,
        gears=gears_out,
        waypoint=origin.astype(np.int64),
        theta=th,
        phi=ph,
        legs=legs,
        feasible=not bad,
        infeasible_legs=bad,
        cost=float(legs.cost.sum()),
        seconds=time.perf_counter() - t0,
        passes=passes,
    )


def connect(
    state: ArrayLike,
    goal: ArrayLike,
    context: RouteContext,
    *,
    reverse: bool = False,
    check_samples: int = 101,
) -> Connection:
    """Sub-goals from a robot state to a goal state with continuous steering.

    Candidates, in this order (the first that meets the reserved limits is taken, else the
    least bad, ``feasible`` False): the direct leg; via poses along Dubins paths of
    :data:`CONNECT_RADII` turning radii (forward; the mirrored car's for ``reverse``), whose
    states are chosen by the route search with both ends fixed; the direct leg in the other
    gear; a cusp first (backing up, or driving forward for ``reverse``, straight or on an arc of
    45 degrees either way, :data:`CONNECT_BACKUP` turning radii long) and then Dubins via
    poses from there (a three-point turn, e.g. out of a corner); last (from a steering angle of
    at least :data:`UNWIND_FROM` ``max_steer``), a first leg that only straightens the wheels
    (:func:`_unwind_pose`, in either gear, its end state fixed with zero steering) and then
    Dubins via poses (out of a state at or near full lock, from which the legs above all ask
    for more steering or steering rate than the car has).

    Parameters
    ----------
    state, goal : array_like, shape (4,)
        ``(x, y, theta, phi)`` of the robot now and at the goal [m, m, rad, rad].
    context : RouteContext
    reverse : bool
        Drive the connection in reverse (the gear of the leg into the goal).
    check_samples : int
        Samples per leg of the dense check.

    Returns
    -------
    Connection
    """
    q = finite_array(state, "state", last=4).reshape(-1)
    g = finite_array(goal, "goal", last=4).reshape(-1)
    if q.size != 4 or g.size != 4:
        raise InvalidParameterError(f"state and goal must have shape (4,), got {q.size}, {g.size}")
    ctx = context
    best: tuple[float, str, FloatArray, FloatArray, FloatArray, FloatArray] | None = None
    for kind, pp, tt, ff, rev in _connections(ctx, q, g, reverse):
        ev = _evaluate_chain(ctx, pp, rev, tt, ff)
        cusps = int(np.count_nonzero(np.diff(rev) != 0)) if rev.size > 1 else 0
        total = float(np.sum(_penalised(ev))) + CUSP * cusps
        if best is None or total < best[0]:
            best = (total, kind, pp, tt, ff, rev)
        if np.all(ev["violation"] <= 0.0):
            best = (total, kind, pp, tt, ff, rev)
            break
    assert best is not None
    _, kind, pp, tt, ff, rev = best
    gears = np.where(rev > 0, -1, 1)
    legs = check_legs(ctx, pp, gears, tt, ff, samples=check_samples)
    states = np.column_stack([pp[1:], tt[1:], ff[1:]])
    states[-1] = g
    return Connection(
        states=states,
        reverse=tuple(bool(r > 0) for r in rev),
        feasible=bool(np.all(legs.feasible)),
        legs=legs,
        kind=kind,
    )


CONNECT_RADII: tuple[float, ...] = (1.25, 1.6, 2.0, 3.0)
"""Radii of the Dubins paths :func:`connect` tries, in minimum turning radii."""

CONNECT_BACKUP = 1.5
"""Length of the first leg of a three-point turn in :func:`connect`, in turning radii."""


def _chain(
    ctx: RouteContext,
    q: FloatArray,
    g: FloatArray,
    mid: list[tuple[float, float, float]],
    rev: FloatArray,
    straight_first: bool = False,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """States of the chain ``q -> mid... -> g`` (ends fixed) chosen by the search;
    ``straight_first``: the first intermediate pose is kept as given with zero steering (an
    unwinding pose, :func:`_unwind_pose`)."""
    p = np.vstack([q[:2], np.array(mid).reshape(-1, 3)[:, :2], g[:2]])
    th = np.concatenate([[q[2]], np.array(mid).reshape(-1, 3)[:, 2], [g[2]]])
    ph = _guess_phi(p, rev, ctx)
    ph[0], ph[-1] = q[3], g[3]
    fix = np.zeros(p.shape[0], dtype=bool)
    fix[0] = fix[-1] = True
    if straight_first and p.shape[0] > 2:
        fix[1] = True
        ph[1] = 0.0
    th, ph, _, _ = _search(ctx, p, rev, th, ph, fix, fix)
    return p, th, ph, rev


UNWIND_FROM = 0.25
"""Unwinding first legs are tried by :func:`connect` only from a steering angle of at least
this fraction of ``max_steer``."""

UNWIND_OPTIONS: tuple[tuple[float, float], ...] = (
    (0.0, 0.6), (0.0, 0.45), (0.5, 0.35), (1.0, 0.35), (1.5, 0.25), (2.5, 0.25)
)
"""Unwinding first legs of :func:`connect`, tried in this order: (straight piece after the
wheels are straight [x the minimum turning radius], fraction of the steering-rate limit at
which they are straightened). The first whose leg polynomial meets the search's limits is
used (the polynomial between the end states is not the exact motion: it needs some room;
measured for l = 0.6 and 1 m, max_steer 0.7 rad, 1.5 rad/s, from 0.1 rad to full lock: the
leg that only straightens the wheels at 0.6 of the rate meets both limits, a straight piece
after it does not always; with straight wheels the first option is empty and skipped)."""


def _unwind_pose(
    ctx: RouteContext, q: FloatArray, backwards: bool
) -> tuple[float, float, float]:
    """Where the real car ends when it drives (``backwards``: in reverse) from ``q`` while it
    straightens its wheels at a fraction of the rate limit at nominal speed, then drives
    straight on (integrated rear-axle kinematics, guide point ``l / 2`` ahead of the rear axle;
    :data:`UNWIND_OPTIONS`): a pose the car reaches with ``phi = 0`` without steering beyond
    its current angle. The first option whose leg (``q`` to the pose, zero steering there)
    meets the full limits inside ``Omega``, else the first within the limits, else the
    last."""
    veh = ctx.vehicle
    l = veh.wheelbase  # noqa: E741 - the paper's symbol
    half = 0.5 * l
    phi0 = float(q[3])
    rate = veh.max_steer_rate
    sign = -1.0 if backwards else 1.0
    pose = (float(q[0]), float(q[1]), float(q[2]))
    limits_ok: tuple[float, float, float] | None = None
    for straight, fraction in UNWIND_OPTIONS:
        th = float(q[2])
        rx, ry = float(q[0]) - half * math.cos(th), float(q[1]) - half * math.sin(th)
        if rate is not None and abs(phi0) > 0.0:
            dist = abs(phi0) / (fraction * float(rate)) * veh.speed  # [m] to straighten
            n = 64
            ds = dist / n
            for k in range(n):  # midpoint rule on phi(s), linear in the distance driven
                phi = phi0 * (1.0 - (k + 0.5) / n)
                dth = sign * ds * math.tan(phi) / l
                mid = th + 0.5 * dth
                rx += sign * ds * math.cos(mid)
                ry += sign * ds * math.sin(mid)
                th += dth
        run = straight * veh.min_turning_radius
        rx += sign * run * math.cos(th)
        ry += sign * run * math.sin(th)
        pose = (rx + half * math.cos(th), ry + half * math.sin(th), th)
        p = np.array([[q[0], q[1]], [pose[0], pose[1]]])
        ev = _evaluate_chain(
            ctx, p, np.array([1.0 if backwards else 0.0]), np.array([q[2], th]),
            np.array([phi0, 0.0]), full=True,
        )
        if ev["violation"][0] <= 0.0:
            return pose
        rate_ok = rate is None or ev["rate"][0] <= float(rate)
        if limits_ok is None and rate_ok and (
            ev["steer"][0] <= veh.max_steer and ev["heading"][0] <= CHART_GUARD
        ):
            limits_ok = pose  # within the limits, only outside Omega (the chain decides)
    return pose if limits_ok is None else limits_ok


def _arc_pose(
    start: tuple[float, float, float], reverse: bool, radius: float, turn: float
) -> tuple[float, float, float]:
    """The pose after driving (backwards for ``reverse``) on an arc of ``radius`` [m] that
    turns the heading by ``turn`` [rad] (straight, ``radius`` long, for ``turn = 0``)."""
    x, y, th = start
    sign = -1.0 if reverse else 1.0
    if turn == 0.0:
        return x + sign * radius * math.cos(th), y + sign * radius * math.sin(th), th
    chord = 2.0 * radius * math.sin(0.5 * abs(turn))
    mid_dir = th + 0.5 * turn
    return x + sign * chord * math.cos(mid_dir), y + sign * chord * math.sin(mid_dir), th + turn


def _cusp_pose(
    start: tuple[float, float, float], reverse: bool, length: float, turn: float
) -> tuple[float, float, float]:
    """Where a first leg against the gear ``reverse`` (backing up for a forward connection)
    of ``length`` [m] ends: straight (``turn = 0``) or on an arc turning the heading by
    ``turn`` [rad]."""
    x, y, th = start
    sign = 1.0 if reverse else -1.0  # its direction of travel along the heading
    if turn == 0.0:
        return x + sign * length * math.cos(th), y + sign * length * math.sin(th), th
    rad = length / abs(turn)
    chord = 2.0 * rad * math.sin(0.5 * abs(turn))
    mid_dir = th + 0.5 * turn
    return x + sign * chord * math.cos(mid_dir), y + sign * chord * math.sin(mid_dir), th + turn


def _connections(ctx: RouteContext, q: FloatArray, g: FloatArray, reverse: bool):
    """The candidates of :func:`connect`, lazily: (kind, points, theta, phi, reverse flags)."""
    r = 1.0 if reverse else 0.0
    yield ("direct", np.array([q[:2], g[:2]]), np.array([q[2], g[2]]), np.array([q[3], g[3]]),
           np.array([r]))
    r0 = ctx.vehicle.min_turning_radius
    for k in CONNECT_RADII:
        vias = _dubins_vias(ctx, (q[0], q[1], q[2]), (g[0], g[1], g[2]), reverse, k * r0)
        if vias:
            yield (f"via {k:g}", *_chain(ctx, q, g, vias, np.full(len(vias) + 1, r)))
    yield ("direct other gear", np.array([q[:2], g[:2]]), np.array([q[2], g[2]]),
           np.array([q[3], g[3]]), np.array([1.0 - r]))
    back = CONNECT_BACKUP * r0
    for turn in (0.0, math.pi / 4, -math.pi / 4):
        cusp = _cusp_pose((float(q[0]), float(q[1]), float(q[2])), reverse, back, turn)
        for k in CONNECT_RADII[:2]:
            vias = _dubins_vias(ctx, cusp, (g[0], g[1], g[2]), reverse, k * r0)
            rev = np.concatenate([[1.0 - r], np.full(len(vias) + 1, r)])
            yield (f"cusp {math.degrees(turn):+.0f} via {k:g}",
                   *_chain(ctx, q, g, [cusp, *vias], rev))
    # last: straighten the wheels first (forwards or backwards), then Dubins via poses: out of
    # a state at (near) full lock from which every leg above asks for more steering or rate
    if abs(float(q[3])) < UNWIND_FROM * ctx.vehicle.max_steer:
        return  # straight enough wheels: the three-point turns above start the same way
    for backwards in (reverse, not reverse):
        unwound = _unwind_pose(ctx, q, backwards)
        for k in CONNECT_RADII[:2]:
            vias = _dubins_vias(ctx, unwound, (g[0], g[1], g[2]), reverse, k * r0)
            rev = np.concatenate([[1.0 if backwards else 0.0], np.full(len(vias) + 1, r)])
            yield (f"unwind {'back' if backwards else 'forward'} via {k:g}",
                   *_chain(ctx, q, g, [unwound, *vias], rev, straight_first=True))
