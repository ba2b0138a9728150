"""The one problem description every ``a6`` solver reads (method notes §3-§5, ERRATA eq. 16-17).

A plan (first plan of a leg or a re-plan at time ``t_now``) is described in the **leg frame**
(origin at the leg start's rear axle, x axis towards the goal's rear axle) by

* the chained state now ``z_now = (z1, z2, z3, z4)`` and at the goal ``z_goal``, joined by the
  family ``F(z1; alpha) = F0(z1) + alpha * d(z1)`` of :mod:`coverage_opt.motion.chained`, where
  ``alpha = a6 D^6`` is the **normalised free coefficient** (``D = z1_goal - z1_now``) and
  ``d(z1) = s^3 (s - 1)^3 < 0`` for ``s = (z1 - z1_now) / D`` in ``(0, 1)``;
* ``z1`` moving linearly in time, ``z1(tau) = z1_now + v1 tau``, ``v1 = D / (t_arrival - t_now)``,
  ``tau = t - t_now`` in ``[0, H]``, ``H = t_arrival - t_now``;
* the obstacles as measured now (centre, velocity, radius in the leg frame), predicted at
  constant velocity over the remaining horizon.

Everything the solvers need is precomputed here, in the variable ``alpha``:

**Index.** ``J(alpha) = q2 alpha^2 + q1 alpha + q0`` (exact, from
:meth:`~coverage_opt.motion.chained.PolynomialFamily.index_quadratic`), minimiser ``alpha_star``.

**Clearance (sufficient, on the rear axle p = (z1, z4)).** With margin
``rho_i = r_i + r0 + l/2`` (:meth:`~coverage_opt.motion.vehicle.Vehicle.clearance_margin`; ERRATA: a
sufficient condition for the true constraint (2) on the guide point), obstacle ``i`` can only be
hit while the x-separation ``Dx(tau) = (z1_now - x_i) + (v1 - vx_i) tau`` satisfies
``|Dx| <= rho_i`` (**time criterion first**, method notes §4): that closed window, intersected
with ``[0, H]``, is sampled at ``n_samples`` times ``tau_ij`` (both ends included), uniformly
in the chord angle ``psi`` with ``Dx = rho_i cos psi`` (``w = rho_i sin psi`` is smooth in
``psi`` but has a square-root singularity in time at the window edges). At each
sample, with the lateral offset ``e(alpha) = Dy0 + alpha d`` (``Dy0 = F0(z1) - y_i(tau)``) and
half chord ``w = sqrt(rho_i^2 - Dx^2)``, the condition ``Dx^2 + e^2 >= rho_i^2`` reads

    g2 alpha^2 + g1 alpha + g0 >= 0,   g2 = d^2,  g1 = 2 d Dy0,  g0 = Dy0^2 - w^2
                                                             (= Dy0^2 + Dx^2 - rho_i^2).

The linear pieces ``(Dy0, d, w)`` are kept as well (``lateral0``, ``lateral1``, ``half_width``):
the two sides of the quadratic are the half-spaces ``e >= w`` (pass on the +y side, small
``alpha``) and ``e <= -w`` (pass on the -y side). Samples of obstacles with an empty window are
inactive rows ``(g2, g1, g0) = (0, 0, 1)`` so that the arrays keep the fixed shape
``(n_obstacles, n_samples)`` across re-plans (compiled solvers are cached per shape).

**Inherited deficit.** If the rear axle is *already* closer to obstacle ``i`` than
``rho_i`` at ``t_now`` (a sampled solver's previous plan undercut the margin between samples by
~1e-5 m, or the obstacle changed velocity unannounced), no ``alpha`` can undo it: the family's
lateral freedom grows like ``s^3`` from the start, so every sample near ``tau = 0`` would forbid
every ``alpha``. If the deficit is at most ``max_inherited_deficit`` (default
``INHERITED_DEFICIT = 1e-3`` m, far above the sampling undercut and far below the ``l/2`` slack
of the sufficient condition), that obstacle's margin for this plan is the current distance
(``margin_deficit`` records the reduction): the plan must not get closer than now. Larger
deficits (an obstacle that came closer than predicted) are not inherited: the plan is then
infeasible and the re-planning loop falls back. The independent verifier still checks the true
constraint (2) and reports the rear-axle margin against the full ``rho_i``.

**Steering.** ``|phi| <= phi_max`` is, through the chained map ``tan phi = l z2 cos^3 theta``,
``z2 = F''`` and ``z3 = tan theta = F'``, exactly

    |F''(z1)| <= k (1 + F'(z1)^2)^(3/2),   k = tan(phi_lim) / l,

which is *not* polynomial-of-low-degree in ``alpha`` (squared, a sextic against a quadratic). It
is therefore kept in neutral form: at ``n_steer`` interior abscissae the linear pieces
``F' = slope_base + alpha slope_dir`` and ``F'' = curv_base + alpha curv_dir`` and the bound
``k_j`` (``steer_bound``). Each solver encodes it its own documented way: ``interval`` computes
the exact forbidden ``alpha`` set of every sample (at most two open intervals, because a line
meets the convex curve ``k (1 + u^2)^(3/2)`` at most twice), ``ipopt`` imposes the exact
nonlinear constraint at the samples, ``socp`` drops it from its relaxation (still a lower bound)
and imposes the tangent (inner, hence safe) linearisation in its restriction.

**Heading (chart guard).** The chained form needs ``|theta| < pi/2`` along the path
(ERRATA eq. 14; the paper keeps theta in (-pi/2, pi/2)). Without a guard the sampled steering
set also contains absurd members with huge ``|alpha|``, whose nearly vertical paths have small
curvature. The problem therefore adds ``|F'| <= tan(max_heading)`` (default 80 deg) at the
steering samples: linear in ``alpha``, so every solver encodes it exactly; it also bounds
the feasible set.

The sample ends ``s = 0, 1`` are excluded: there ``F'' `` is fixed by the boundary data.
Because the steering is only enforced at samples, the solvers use a slightly tightened limit
``phi_lim(s) = phi_max - steer_margin * min(1, s / 0.05)`` (a guard against the excess between
samples, tapered to zero at the start because the current steering angle is given); the
verifier checks the untightened ``phi_max`` densely.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError, LimitError
from coverage_opt.motion.chained import INDEX_ORDER, Index, PolynomialFamily
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.types import FloatArray

__all__ = [
    "MeasuredObstacle",
    "TrajectoryProblem",
    "build_problem",
    "STEER_TAPER",
    "DEFAULT_MAX_HEADING",
    "GRAZE_TOL",
    "ANGULAR_MIN_SWEEP",
    "INHERITED_DEFICIT",
    "MAX_PROBLEM_ENTRIES",
]

MAX_PROBLEM_ENTRIES = 20_000_000
"""Largest obstacles x clearance samples of one problem (each entry is a few float rows)."""

STEER_TAPER = 0.05
"""Fraction of the remaining leg (in ``s``) over which the steering guard grows from 0."""

INHERITED_DEFICIT = 1e-3
"""Largest margin deficit [m] at the planning instant that a plan inherits (see module doc)."""

GRAZE_TOL = 1e-9
"""Distance deficit [m] below which an alpha-independent clearance row (``d = 0``) is taken as
satisfied: a robot re-planning exactly on the inflated disc (grazing) is not "inside" it."""

ANGULAR_MIN_SWEEP = 1e-6
"""Windows are sampled in the chord angle when the obstacle's x-separation changes by at least
this fraction of the margin over the window (``|v1 - vx| (tau_hi - tau_lo) > 1e-6 rho``),
uniformly in time otherwise (no or almost no relative x motion, or a tangent window)."""

DEFAULT_MAX_HEADING = math.radians(80.0)
"""Default chart guard ``|theta| <= 80 deg`` relative to the leg axis [rad]."""


def _frozen(arr: ArrayLike) -> FloatArray:
    out = np.ascontiguousarray(arr, dtype=float)
    out.flags.writeable = False
    return out


def _horner(coeffs: FloatArray, s: FloatArray) -> FloatArray:
    """Evaluate ascending-power coefficients at ``s`` (Horner; faster than ``polyval``).

    A zero leading coefficient (``base[6]`` of every family) is skipped: for finite ``s``
    that gives the same bits (``0 s + c = c``) with two fewer array operations.
    """
    if coeffs.size > 1 and coeffs[-1] == 0.0:
        coeffs = coeffs[:-1]
    acc = np.full_like(s, coeffs[-1])
    for c in coeffs[-2::-1]:
        acc *= s
        acc += c
    return acc


@dataclass(frozen=True, slots=True)
class MeasuredObstacle:
    """An obstacle as the planner sees it now, in the leg frame.

    Parameters
    ----------
    center : (float, float)
        Centre at the planning instant [m].
    velocity : (float, float)
        Velocity, held constant over the prediction [m/s].
    radius : float
        Radius ``r_i`` [m], ``>= 0``.

    Examples
    --------
    >>> MeasuredObstacle((5.0, 0.0), (-1.0, 0.0), 0.5).predict([0.0, 2.0]).tolist()
    [[5.0, 0.0], [3.0, 0.0]]
    """

    center: tuple[float, float]
    velocity: tuple[float, float]
    radius: float

    def __post_init__(self) -> None:
        for name in ("center", "velocity"):
            value = getattr(self, name)
            try:
                x, y = (float(v) for v in np.asarray(value, dtype=float).reshape(-1))
            except (TypeError, ValueError) as exc:
                raise InvalidParameterError(
                    f"MeasuredObstacle.{name} must be a pair [x, y], got {value!r}"
                ) from exc
            if not (math.isfinite(x) and math.isfinite(y)):
                raise InvalidParameterError(f"MeasuredObstacle.{name} must be finite: {value!r}")
            object.__setattr__(self, name, (x, y))
        r = float(self.radius)
        if not (math.isfinite(r) and r >= 0.0):
            raise InvalidParameterError(f"MeasuredObstacle.radius must be >= 0 [m], got {r!r}")
        object.__setattr__(self, "radius", r)

    def predict(self, tau: ArrayLike) -> FloatArray:
        """Constant-velocity prediction ``tau`` [s] after the measurement; shape (..., 2) [m]."""
        tau = np.asarray(tau, dtype=float)[..., None]
        return np.asarray(self.center) + np.asarray(self.velocity) * tau


@dataclass(frozen=True, slots=True, eq=False)  # arrays: compared by identity
class TrajectoryProblem:
    """Everything every ``a6`` solver needs, in the normalised variable ``alpha = a6 D^6``.

    Build it with :func:`build_problem`. Arrays are read-only. Shapes: ``n`` obstacles,
    ``m = n_samples`` clearance samples per obstacle, ``k = n_steer`` steering samples.

    Attributes
    ----------
    family : PolynomialFamily
        The family from ``z_now`` to ``z_goal`` (leg frame).
    z_now, z_goal : numpy.ndarray, shape (4,)
        Chained states at the planning instant and at the goal.
    t_now, t_arrival : float
        Planning instant and arrival time [s].
    v1 : float
        ``dz1/dt`` over the plan [m/s].
    vehicle : Vehicle
    index : str
        Performance index name (``"length"`` or ``"curvature"``).
    obstacles : tuple of MeasuredObstacle
        The measured obstacles (leg frame), in input order.
    q2, q1, q0 : float
        ``J(alpha) = q2 alpha^2 + q1 alpha + q0``; ``q2 > 0``.
    alpha_star : float
        Unconstrained minimiser ``-q1 / (2 q2)`` [m].
    obstacle_center, obstacle_velocity : numpy.ndarray, shape (n, 2)
        The measured obstacles as arrays [m], [m/s].
    margin : numpy.ndarray, shape (n,)
        Margin used for each obstacle [m]: ``rho_i = r_i + r0 + l/2``, or the current
        rear-axle distance when that is smaller (``inherit_deficit``).
    margin_deficit : numpy.ndarray, shape (n,)
        ``r_i + r0 + l/2`` minus the margin used (0 unless the robot starts inside it) [m].
    window : numpy.ndarray, shape (n, 2)
        Time window ``[tau_lo, tau_hi]`` of each obstacle (``nan`` when empty) [s].
    window_active : numpy.ndarray of bool, shape (n,)
    angle_window : numpy.ndarray, shape (n, 2)
        Chord-angle range ``[psi(tau_lo), psi(tau_hi)]`` [rad] of each window, where
        ``Dx = rho cos psi``; ``nan`` for rows sampled uniformly in time (no or almost no
        relative x motion, see :data:`ANGULAR_MIN_SWEEP`).
    tau : numpy.ndarray, shape (n, m)
        Sample times in each window [s]: uniform in ``psi`` (so denser near the window
        edges, where ``w`` has a square-root singularity in time), uniform in ``tau`` for
        rows without relative x motion; 0 for inactive rows.
    active : numpy.ndarray of bool, shape (n, m)
    lateral0, lateral1, half_width : numpy.ndarray, shape (n, m)
        ``Dy0`` [m], ``d`` [-] and ``w`` [m] at the samples (0 for inactive rows).
    g2, g1, g0 : numpy.ndarray, shape (n, m)
        Clearance quadratic ``g2 alpha^2 + g1 alpha + g0 >= 0`` per sample ([-], [m], [m^2]);
        inactive rows are ``(0, 0, 1)``.
    steer_s, steer_z1 : numpy.ndarray, shape (k,)
        Steering sample abscissae, normalised and in the leg frame [m].
    slope_base, slope_dir : numpy.ndarray, shape (k,)
        ``F' = slope_base + alpha slope_dir`` at the steering samples.
    curv_base, curv_dir : numpy.ndarray, shape (k,)
        ``F'' = curv_base + alpha curv_dir`` at the steering samples [1/m].
    steer_phi_limit : numpy.ndarray, shape (k,)
        Limit on ``|phi|`` the solvers use at each sample (tightened, see module doc) [rad].
    steer_bound : numpy.ndarray, shape (k,)
        ``k_j = tan(steer_phi_limit) / l`` [1/m].
    steer_margin : float
        The steering guard [rad].
    heading_bound : float
        ``tan(max_heading)``: the chart guard ``|F'| <= heading_bound`` at the steering
        samples (linear in ``alpha``).
    build_time_s : float
        Time :func:`build_problem` took [s].
    """

    family: PolynomialFamily
    z_now: FloatArray
    z_goal: FloatArray
    t_now: float
    t_arrival: float
    v1: float
    vehicle: Vehicle
    index: str
    obstacles: tuple[MeasuredObstacle, ...]
    q2: float
    q1: float
    q0: float
    alpha_star: float
    obstacle_center: FloatArray
    obstacle_velocity: FloatArray
    margin: FloatArray
    margin_deficit: FloatArray
    window: FloatArray
    window_active: np.ndarray
    angle_window: FloatArray
    tau: FloatArray
    active: np.ndarray
    lateral0: FloatArray
    lateral1: FloatArray
    half_width: FloatArray
    g2: FloatArray
    g1: FloatArray
    g0: FloatArray
    steer_s: FloatArray
    steer_z1: FloatArray
    slope_base: FloatArray
    slope_dir: FloatArray
    curv_base: FloatArray
    curv_dir: FloatArray
    steer_phi_limit: FloatArray
    steer_bound: FloatArray
    steer_margin: float
    heading_bound: float
    build_time_s: float

    # ------------------------------------------------------------------ sizes
    @property
    def horizon(self) -> float:
        """``H = t_arrival - t_now`` [s]."""
        return self.t_arrival - self.t_now

    @property
    def n_obstacles(self) -> int:
        """Number of obstacle rows (active or not)."""
        return int(self.g2.shape[0])

    @property
    def n_samples(self) -> int:
        """Clearance samples per obstacle window."""
        return int(self.g2.shape[1])

    @property
    def n_steer(self) -> int:
        """Number of steering samples."""
        return int(self.steer_s.shape[0])

    @property
    def shape(self) -> tuple[int, int, int]:
        """``(n_obstacles, n_samples, n_steer)``: the key compiled solvers are cached by."""
        return (self.n_obstacles, self.n_samples, self.n_steer)

    # ------------------------------------------------------------------ conversions
    def a6_from_alpha(self, alpha: float) -> float:
        """Raw ``a6 = alpha / D^6`` [1/m^5]."""
        return self.family.a6_from_alpha(alpha)

    def alpha_from_a6(self, a6: float) -> float:
        """Normalised ``alpha = a6 D^6`` [m]."""
        return self.family.alpha_from_a6(a6)

    def objective(self, alpha: float) -> float:
        """Index value ``J(alpha)``."""
        return self.q2 * alpha * alpha + self.q1 * alpha + self.q0

    # ------------------------------------------------------------------ constraint terms
    def lateral_terms(
        self, obstacle: ArrayLike, tau: ArrayLike
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Clearance terms ``(Dy0, d, w)`` of obstacles ``obstacle`` at times ``tau``.

        The same formulas as the stored samples, at arbitrary times (the ``interval`` solver
        refines its extremes between samples with it). ``w`` is ``sqrt(max(rho^2 - Dx^2, 0))``.

        Parameters
        ----------
        obstacle : array_like of int
            Obstacle indices, broadcast against ``tau``.
        tau : array_like
            Times since ``t_now`` [s].
        """
        idx = np.asarray(obstacle, dtype=np.int64)
        tau = np.asarray(tau, dtype=float)
        centers, vels = self.obstacle_center, self.obstacle_velocity
        return _lateral(
            self.family,
            float(self.z_now[0]),
            self.v1,
            centers[idx, 0],
            centers[idx, 1],
            vels[idx, 0],
            vels[idx, 1],
            self.margin[idx],
            tau,
        )

    def clearance_values(self, alpha: float) -> FloatArray:
        """``g2 alpha^2 + g1 alpha + g0`` at every sample, shape (n, m) (``>= 0``: clear) [m^2]."""
        return (self.g2 * alpha + self.g1) * alpha + self.g0

    def steering_values(self, alpha: float) -> FloatArray:
        """``|F''| - k (1 + F'^2)^(3/2)`` at the steering samples (``<= 0``: allowed) [1/m]."""
        slope = self.slope_base + alpha * self.slope_dir
        curv = self.curv_base + alpha * self.curv_dir
        return np.abs(curv) - self.steer_bound * (1.0 + slope * slope) ** 1.5

    def heading_values(self, alpha: float) -> FloatArray:
        """``|F'| - heading_bound`` at the steering samples (``<= 0``: allowed)."""
        return np.abs(self.slope_base + alpha * self.slope_dir) - self.heading_bound

    def is_sample_feasible(self, alpha: float, rtol: float = 1e-9) -> bool:
        """Whether ``alpha`` satisfies every sampled constraint (relative tolerance ``rtol``)."""
        clear = self.clearance_values(alpha)
        scale = np.maximum(1.0, np.abs(self.g0) + np.abs(self.g1 * alpha))
        steer = self.steering_values(alpha)
        head = self.heading_values(alpha)
        return bool(
            np.all(clear >= -rtol * scale)
            and np.all(steer <= rtol * self.steer_bound)
            and np.all(head <= rtol * self.heading_bound)
        )


def _lateral(
    family: PolynomialFamily,
    z1_now: float,
    v1: float,
    cx: FloatArray,
    cy: FloatArray,
    vx: FloatArray,
    vy: FloatArray,
    rho: FloatArray,
    tau: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    z1 = z1_now + v1 * tau
    # clipped: at tau = H round-off may give s = 1 + eps, and d = (s (s-1))^3 must stay <= 0
    s = np.clip((z1 - family.x0) / family.length, 0.0, 1.0)
    base = _horner(family.base, s)
    d = s * (s - 1.0)
    d = d * d * d
    dx = z1 - (cx + vx * tau)
    dy0 = base - (cy + vy * tau)
    w = np.sqrt(np.maximum(rho * rho - dx * dx, 0.0))
    return dy0, d, w


@functools.lru_cache(maxsize=32)
def _unit_grid(n: int) -> FloatArray:
    return _frozen(np.linspace(0.0, 1.0, n))


@functools.lru_cache(maxsize=32)
def _steer_grid(n_steer: int):
    """Interior abscissae and the derivative-evaluation matrices for ``n_steer`` samples."""
    s = np.linspace(0.0, 1.0, n_steer + 2)[1:-1]
    powers = np.arange(7)
    # d/ds s^j = j s^(j-1); d2/ds2 s^j = j (j-1) s^(j-2)
    m1 = powers * s[:, None] ** np.maximum(powers - 1, 0)
    m2 = powers * (powers - 1) * s[:, None] ** np.maximum(powers - 2, 0)
    direction = np.array([0.0, 0.0, 0.0, -1.0, 3.0, -3.0, 1.0])  # s^3 (s - 1)^3
    taper = np.minimum(1.0, s / STEER_TAPER)
    return tuple(_frozen(a) for a in (s, m1, m2, m1 @ direction, m2 @ direction, taper))


@functools.lru_cache(maxsize=32)
def _steer_limits(
    n_steer: int, max_steer: float, steer_margin: float, wheelbase: float
) -> tuple[FloatArray, FloatArray]:
    """Tightened limit ``phi_lim(s)`` [rad] and ``k = tan(phi_lim) / l`` [1/m] per sample.

    A function of the shape and the vehicle only: cached (read-only arrays).
    """
    taper = _steer_grid(n_steer)[5]
    phi_limit = max_steer - steer_margin * taper
    return _frozen(phi_limit), _frozen(np.tan(phi_limit) / wheelbase)


def _check_state(name: str, z: ArrayLike) -> FloatArray:
    arr = np.asarray(z, dtype=float)
    if arr.shape != (4,) or not np.all(np.isfinite(arr)):
        raise InvalidParameterError(
            f"{name} must be a finite chained state (z1, z2, z3, z4), got {z!r}"
        )
    return arr


def build_problem(
    z_now: ArrayLike,
    z_goal: ArrayLike,
    t_now: float,
    t_arrival: float,
    vehicle: Vehicle,
    obstacles: Sequence[MeasuredObstacle] = (),
    *,
    index: Index = "length",
    n_samples: int = 200,
    n_steer: int | None = None,
    steer_margin: float = 1e-3,
    max_heading: float = DEFAULT_MAX_HEADING,
    max_inherited_deficit: float = INHERITED_DEFICIT,
) -> TrajectoryProblem:
    """Build the :class:`TrajectoryProblem` of one plan (first plan or re-plan).

    Parameters
    ----------
    z_now : array_like, shape (4,)
        Chained state ``(z1, z2, z3, z4)`` of the robot at ``t_now``, leg frame.
    z_goal : array_like, shape (4,)
        Chained state at the goal, leg frame; ``z_goal[0] > z_now[0]``.
    t_now, t_arrival : float
        Planning instant and arrival time [s], ``t_arrival > t_now``.
    vehicle : Vehicle
    obstacles : sequence of MeasuredObstacle
        Obstacles as measured at ``t_now`` in the leg frame.
    index : {"length", "curvature"}
        Performance index.
    n_samples : int
        Clearance samples per obstacle window (``>= 3``).
    n_steer : int, optional
        Steering samples (interior abscissae); default ``n_samples``.
    steer_margin : float
        Steering guard [rad], ``0 <= steer_margin < max_steer``.
    max_heading : float
        Chart guard on the heading relative to the leg axis [rad], in ``(0, pi/2)``: the
        plan keeps ``|theta| <= max_heading`` at the steering samples (raised to 0.05 rad
        above the larger end heading when an end is steeper).
    max_inherited_deficit : float
        When the rear axle is already closer to an obstacle than its margin ``rho_i`` by at
        most this much [m], the current distance is that obstacle's margin for this plan (see
        the module docstring; ``margin_deficit`` records it). ``0`` disables it.

    Returns
    -------
    TrajectoryProblem

    Raises
    ------
    InvalidParameterError
        On malformed input (what was expected and what was given).

    Examples
    --------
    >>> prob = build_problem([0, 0, 0, 0], [10, 0, 0, 0], 0.0, 10.0, Vehicle(),
    ...                      [MeasuredObstacle((5.0, 0.0), (0.0, 0.0), 0.0)], n_samples=5)
    >>> prob.window.round(6).tolist()  # |Dx| = |t - 5| <= r0 + l/2 = 1.1
    [[3.9, 6.1]]
    """
    start = time.perf_counter()
    za = _check_state("z_now", z_now)
    zb = _check_state("z_goal", z_goal)
    if not isinstance(vehicle, Vehicle):
        raise InvalidParameterError(f"vehicle must be a Vehicle, got {type(vehicle).__name__}")
    t_now, t_arrival = float(t_now), float(t_arrival)
    if not (math.isfinite(t_now) and math.isfinite(t_arrival) and t_arrival > t_now):
        raise InvalidParameterError(
            f"need finite times with t_arrival > t_now [s], got t_now={t_now!r}, "
            f"t_arrival={t_arrival!r}"
        )
    if zb[0] <= za[0]:
        raise InvalidParameterError(
            f"z1 must increase towards the goal in the leg frame, got z1_now={za[0]!r} and "
            f"z1_goal={zb[0]!r}"
        )
    if index not in INDEX_ORDER:
        raise InvalidParameterError(f"index must be one of {sorted(INDEX_ORDER)}, got {index!r}")
    if isinstance(n_samples, bool) or not isinstance(n_samples, int) or n_samples < 3:
        raise InvalidParameterError(f"n_samples must be an integer >= 3, got {n_samples!r}")
    if n_steer is None:
        n_steer = n_samples
    if isinstance(n_steer, bool) or not isinstance(n_steer, int) or n_steer < 1:
        raise InvalidParameterError(f"n_steer must be an integer >= 1, got {n_steer!r}")
    steer_margin = float(steer_margin)
    if not (math.isfinite(steer_margin) and 0.0 <= steer_margin < vehicle.max_steer):
        raise InvalidParameterError(
            f"steer_margin must lie in [0, max_steer={vehicle.max_steer}) [rad], "
            f"got {steer_margin!r}"
        )
    max_heading = float(max_heading)
    if not (math.isfinite(max_heading) and 0.0 < max_heading < 0.5 * math.pi):
        raise InvalidParameterError(f"max_heading must lie in (0, pi/2) [rad], got {max_heading!r}")
    obs = tuple(obstacles)
    if len(obs) * n_samples > MAX_PROBLEM_ENTRIES:  # before any (obstacle, sample) array
        raise LimitError(
            f"{len(obs)} obstacles x {n_samples} samples exceeds the limit MAX_PROBLEM_ENTRIES = "
            f"{MAX_PROBLEM_ENTRIES:g} (fewer samples or fewer obstacles)"
        )
    for k, o in enumerate(obs):
        if not isinstance(o, MeasuredObstacle):
            raise InvalidParameterError(
                f"obstacles[{k}] must be a MeasuredObstacle, got {type(o).__name__}"
            )

    family = PolynomialFamily.from_boundary(za, zb)
    horizon = t_arrival - t_now
    length = family.length
    v1 = length / horizon
    q2, q1, q0 = family.index_quadratic(index)
    alpha_star = -q1 / (2.0 * q2)

    # ---------------------------------------------------------------- clearance (method notes §4)
    # Written as few whole-array numpy operations as possible (numpy's per-call overhead, not
    # the arithmetic, dominates at these sizes); the values are those of the straightforward
    # formulation (tests/problem_reference.py), operation for operation.
    n = len(obs)
    m = n_samples
    centers = np.array([o.center for o in obs], dtype=float).reshape(n, 2)
    vels = np.array([o.velocity for o in obs], dtype=float).reshape(n, 2)
    radii = np.array([o.radius for o in obs], dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        full_margin = radii + (vehicle.radius + 0.5 * vehicle.wheelbase)  # clearance_margin
        offset = za[0] - centers[:, 0]  # Dx at tau = 0
        # inherited deficit: a rear axle already inside the sufficient margin (a sampled plan
        # undercut it between samples, or the obstacle moved differently than predicted)
        # cannot be undone by alpha (d ~ s^3 at the start); the margin is lowered to the
        # current distance
        now = np.hypot(offset, za[3] - centers[:, 1])
        small = (now < full_margin) & (full_margin - now <= max_inherited_deficit)
        rho = np.where(small, now, full_margin) if small.any() else full_margin
        rel = v1 - vels[:, 0]  # d Dx / d tau
        ta = (-rho - offset) / rel
        tb = (rho - offset) / rel
        lo = np.minimum(ta, tb)
        hi = np.maximum(ta, tb)
        still = rel == 0.0
        any_still = bool(still.any())
        if any_still:  # no relative x motion: whole horizon or never
            near = np.abs(offset) <= rho
            lo = np.where(still, np.where(near, 0.0, np.inf), lo)
            hi = np.where(still, np.where(near, horizon, -np.inf), hi)
        np.maximum(lo, 0.0, out=lo)
        np.minimum(hi, horizon, out=hi)
        window_active = lo <= hi
        all_active = bool(window_active.all())
        if not all_active:
            inactive = ~window_active
            lo[inactive] = 0.0
            hi[inactive] = 0.0
        window = np.array((lo, hi)).T.copy()
        if not all_active:
            window[inactive] = np.nan

        # Samples uniform in the chord angle psi (Dx = rho cos psi, w = rho sin psi) where the
        # obstacle moves relative to the robot in x: w(tau) has a square-root singularity at
        # the window edges, w(psi) is smooth, and the samples crowd where w changes fastest.
        frac = _unit_grid(m)
        psi_lo = np.arccos(np.minimum(np.maximum((offset + rel * lo) / rho, -1.0), 1.0))
        psi_hi = np.arccos(np.minimum(np.maximum((offset + rel * hi) / rho, -1.0), 1.0))
        # chord-angle sampling needs the obstacle to sweep its window in x: with almost no
        # relative x motion tau(psi) = (rho cos psi - Dx0) / rel cancels catastrophically
        # (the samples collapse onto the window ends), so such rows are sampled in time
        angular = window_active & (np.abs(rel) * (hi - lo) > ANGULAR_MIN_SWEEP * rho)
        if any_still:
            angular &= ~still
        if not angular.all():
            psi_lo[~angular] = np.nan
            psi_hi[~angular] = np.nan
        # Only rows with a window are computed (about half of them in the benchmarks); the
        # others are the constant inactive rows, filled in afterwards.
        take: slice | np.ndarray
        if all_active:
            take = slice(None)
        else:
            take = np.flatnonzero(window_active)
        lo_a, hi_a, psi_lo_a, psi_hi_a = lo[take], hi[take], psi_lo[take], psi_hi[take]
        rho_a, offset_a, rel_a, angular_a = rho[take], offset[take], rel[take], angular[take]
        lo_c, hi_c = lo_a[:, None], hi_a[:, None]
        if angular_a.any():
            angle = psi_lo_a[:, None] + (psi_hi_a - psi_lo_a)[:, None] * frac
            tau_a = (rho_a[:, None] * np.cos(angle) - offset_a[:, None]) / rel_a[:, None]
            np.minimum(np.maximum(tau_a, lo_c, out=tau_a), hi_c, out=tau_a)
            if not angular_a.all():  # rows sampled uniformly in time
                uniform = lo_c + (hi_c - lo_c) * frac
                tau_a = np.where(angular_a[:, None], tau_a, uniform)
            tau_a[:, 0] = lo_a  # exact window ends
            tau_a[:, -1] = hi_a
        else:
            tau_a = lo_c + (hi_c - lo_c) * frac
        cen_a, vel_a = centers[take], vels[take]
        dy0_a, d_a, w_a = _lateral(
            family,
            float(za[0]),
            v1,
            cen_a[:, 0:1],
            cen_a[:, 1:2],
            vel_a[:, 0:1],
            vel_a[:, 1:2],
            rho_a[:, None],
            tau_a,
        )
        g2_a = d_a * d_a
        g1_a = 2.0 * d_a
        g1_a *= dy0_a
        g0_a = dy0_a * dy0_a
        g0_a -= w_a * w_a
        # rows at the leg ends (d = 0) do not depend on alpha; at a grazing re-plan instant
        # the distance deficit is round-off: up to GRAZE_TOL [m] it counts as satisfied
        zero = np.nonzero(d_a == 0.0)
        if zero[0].size:
            graze = (g0_a[zero] < 0.0) & (np.abs(dy0_a[zero]) >= w_a[zero] - GRAZE_TOL)
            if graze.any():
                g0_a[zero[0][graze], zero[1][graze]] = 0.0
        if all_active:
            tau, dy0, d, w, g2, g1, g0 = tau_a, dy0_a, d_a, w_a, g2_a, g1_a, g0_a
        else:  # inactive rows: tau = Dy0 = d = w = 0, (g2, g1, g0) = (0, 0, 1)
            tau, dy0, d, w, g2, g1 = (np.zeros((n, m)) for _ in range(6))
            g0 = np.ones((n, m))
            for full, part in (
                (tau, tau_a),
                (dy0, dy0_a),
                (d, d_a),
                (w, w_a),
                (g2, g2_a),
                (g1, g1_a),
                (g0, g0_a),
            ):
                full[take] = part
        active = np.empty((n, m), dtype=bool)
        active[...] = window_active[:, None]

    # ---------------------------------------------------------------- steering (method notes §4)
    s, m1, m2, dir1, dir2, taper = _steer_grid(n_steer)
    base = family.base
    slope_base = m1 @ base / length
    slope_dir = dir1 / length
    curv_base = m2 @ base / (length * length)
    curv_dir = dir2 / (length * length)
    # the guard never excludes the boundary headings themselves
    end_heading = max(abs(math.atan(za[2])), abs(math.atan(zb[2]))) + 0.05
    head_limit = min(max(max_heading, end_heading), 0.5 * math.pi - 1e-3)
    phi_limit, steer_bound = _steer_limits(
        n_steer, vehicle.max_steer, steer_margin, vehicle.wheelbase
    )

    return TrajectoryProblem(
        family=family,
        z_now=_frozen(za),
        z_goal=_frozen(zb),
        t_now=t_now,
        t_arrival=t_arrival,
        v1=v1,
        vehicle=vehicle,
        index=index,
        obstacles=obs,
        q2=q2,
        q1=q1,
        q0=q0,
        alpha_star=alpha_star,
        obstacle_center=_ro(centers),
        obstacle_velocity=_ro(vels),
        margin=_ro(rho),
        margin_deficit=_ro(full_margin - rho),
        window=_ro(window),
        window_active=_ro(window_active),
        angle_window=_ro(np.array((psi_lo, psi_hi)).T.copy()),
        tau=_ro(tau),
        active=_ro(active),
        lateral0=_ro(dy0),
        lateral1=_ro(d),
        half_width=_ro(w),
        g2=_ro(g2),
        g1=_ro(g1),
        g0=_ro(g0),
        steer_s=s,
        steer_z1=_ro(za[0] + length * s),
        slope_base=_ro(slope_base),
        slope_dir=_ro(slope_dir),
        curv_base=_ro(curv_base),
        curv_dir=_ro(curv_dir),
        steer_phi_limit=phi_limit,
        steer_bound=steer_bound,
        steer_margin=steer_margin,
        heading_bound=math.tan(head_limit),
        build_time_s=time.perf_counter() - start,
    )


def _ro(arr: np.ndarray) -> np.ndarray:
    """Mark an array this module just created read-only (no copy)."""
    arr.flags.writeable = False
    return arr
