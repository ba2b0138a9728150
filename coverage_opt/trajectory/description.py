"""The problem description every ``a6`` solver reads: :class:`TrajectoryProblem`.

Its arrays (index quadratic, clearance rows per obstacle and window sample, steering, heading
and steering-rate rows, all in the normalised free coefficient ``alpha``) and the formulation
behind them are described in :mod:`coverage_opt.trajectory.problem`, whose
:func:`~coverage_opt.trajectory.problem.build_problem` makes them (and which re-exports this
class); this module holds the frozen dataclass and its evaluation helpers (objective,
constraint values, the general-``p`` views), which every solver and the verifier use.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.motion.chained import PolynomialFamily
from coverage_opt.motion.vehicle import Vehicle, steer_rate
from coverage_opt.trajectory.clearance import _lateral
from coverage_opt.trajectory.inputs import MeasuredObstacle
from coverage_opt.types import FloatArray

__all__ = ["TrajectoryProblem"]


def _frozen(arr: ArrayLike) -> FloatArray:
    out = np.ascontiguousarray(arr, dtype=float)
    out.flags.writeable = False
    return out


_EMPTY = _frozen(np.empty(0))
_EMPTY3 = _frozen(np.empty((3, 0)))



@dataclass(frozen=True, slots=True, eq=False)  # arrays: compared by identity
class TrajectoryProblem:
    """Everything every ``a6`` solver needs, in the normalised variable ``alpha = a6 D^6``.

    Build it with :func:`~coverage_opt.trajectory.problem.build_problem`. Arrays are read-only.
    Shapes: ``n`` obstacles, ``m = n_samples`` clearance samples per obstacle, ``k = n_steer``
    steering samples.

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
        relative x motion, see :data:`~coverage_opt.trajectory.clearance.ANGULAR_MIN_SWEEP`).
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
        Limit on ``|phi|`` the solvers use at each sample (tightened, see
        :mod:`coverage_opt.trajectory.problem`) [rad].
    steer_bound : numpy.ndarray, shape (k,)
        ``k_j = tan(steer_phi_limit) / l`` [1/m].
    steer_margin : float
        The steering guard [rad].
    heading_bound : float
        ``tan(max_heading)``: the chart guard ``|F'| <= heading_bound`` at the steering
        samples (linear in ``alpha``).
    build_time_s : float
        Time :func:`~coverage_opt.trajectory.problem.build_problem` took [s].
    free_coefficients : int
        ``p``. For ``p > 1``: ``lateral1`` has shape (n, m, p), ``slope_dir`` and ``curv_dir``
        (k, p), the rate directions (k_r, p); ``q2``, ``q1``, ``g2``, ``g1`` and
        ``alpha_star`` are those of the first coefficient alone (the others at 0).
    q_matrix, q_vector : numpy.ndarray, shapes (p, p) and (p,)
        ``J(alpha) = alpha^T Q alpha + q^T alpha + q0`` for any ``p`` (``[[q2]]``, ``[q1]``
        for ``p = 1``).
    coef_star : numpy.ndarray, shape (p,)
        Unconstrained minimiser of ``J`` (``[alpha_star]`` for ``p = 1``).
    tracking : bool
        ``J`` is the tracking form (deviation from a reference path, the previous plan).
    max_steer_rate : float or None
        The vehicle's rate limit ``r`` [rad/s] (``None``: no rate rows).
    rate_margin : float
        Relative rate guard: ``rate_limit = r (1 - rate_margin)``.
    rate_s : numpy.ndarray, shape (k_r,)
        Steering-rate abscissae (normalised; both leg ends included; empty without a limit).
    rate_base : numpy.ndarray, shape (3, k_r)
        First, second [1/m] and third [1/m^2] derivative of the ``alpha = 0`` member at
        ``rate_s`` (views: ``rate_slope_base``, ``rate_curv_base``, ``rate_jerk_base``).
    rate_dir : numpy.ndarray, shape (3, k_r) or (3, k_r, p)
        Their directions (views: ``rate_slope_dir``, ``rate_curv_dir``, ``rate_jerk_dir``).
    rate_limit : numpy.ndarray, shape (k_r,)
        Tightened limit on ``|u2|`` at the rate samples [rad/s].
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
    free_coefficients: int = 1
    q_matrix: FloatArray | None = None
    q_vector: FloatArray | None = None
    coef_star: FloatArray | None = None
    tracking: bool = False
    max_steer_rate: float | None = None
    rate_margin: float = 0.0
    rate_s: FloatArray = field(default_factory=lambda: _EMPTY)
    rate_base: FloatArray = field(default_factory=lambda: _EMPTY3)
    rate_dir: FloatArray = field(default_factory=lambda: _EMPTY3)
    rate_limit: FloatArray = field(default_factory=lambda: _EMPTY)

    def __post_init__(self) -> None:
        # problems built without the general-p fields (p = 1): fill them from the scalars
        if self.q_matrix is None or self.q_vector is None or self.coef_star is None:
            # one read-only block, three read-only views of it
            block = np.array((self.q2, self.q1, self.alpha_star), dtype=float)
            block.flags.writeable = False
            if self.q_matrix is None:
                object.__setattr__(self, "q_matrix", block[0:1].reshape(1, 1))
            if self.q_vector is None:
                object.__setattr__(self, "q_vector", block[1:2])
            if self.coef_star is None:
                object.__setattr__(self, "coef_star", block[2:3])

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
        """``(n_obstacles, n_samples, n_steer)``: the key compiled solvers are cached by
        (with :attr:`n_rate` and :attr:`free_coefficients`)."""
        return (self.n_obstacles, self.n_samples, self.n_steer)

    @property
    def n_rate(self) -> int:
        """Number of steering-rate samples (0 without a rate limit)."""
        return int(self.rate_s.shape[0])

    # ------------------------------------------------------------------ general-p views
    @property
    def lateral_dirs(self) -> FloatArray:
        """``lateral1`` with the coefficient axis last, shape (n, m, p) for every ``p``."""
        return self.lateral1[..., None] if self.free_coefficients == 1 else self.lateral1

    @property
    def slope_dirs(self) -> FloatArray:
        """``slope_dir`` with the coefficient axis last, shape (k, p)."""
        return self.slope_dir[:, None] if self.free_coefficients == 1 else self.slope_dir

    @property
    def curv_dirs(self) -> FloatArray:
        """``curv_dir`` with the coefficient axis last, shape (k, p)."""
        return self.curv_dir[:, None] if self.free_coefficients == 1 else self.curv_dir

    @property
    def rate_slope_base(self) -> FloatArray:
        """First derivative of the ``alpha = 0`` member at the rate samples."""
        return self.rate_base[0]

    @property
    def rate_curv_base(self) -> FloatArray:
        """Second derivative of the ``alpha = 0`` member at the rate samples [1/m]."""
        return self.rate_base[1]

    @property
    def rate_jerk_base(self) -> FloatArray:
        """Third derivative of the ``alpha = 0`` member at the rate samples [1/m^2]."""
        return self.rate_base[2]

    @property
    def rate_slope_dir(self) -> FloatArray:
        """Direction(s) of the first derivative at the rate samples, (k_r,) or (k_r, p)."""
        return self.rate_dir[0]

    @property
    def rate_curv_dir(self) -> FloatArray:
        """Direction(s) of the second derivative at the rate samples [1/m]."""
        return self.rate_dir[1]

    @property
    def rate_jerk_dir(self) -> FloatArray:
        """Direction(s) of the third derivative at the rate samples [1/m^2]."""
        return self.rate_dir[2]

    def rate_dirs(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The rate directions (first, second, third derivative) with the coefficient axis
        last, shape (k_r, p) each."""
        d = self.rate_dir if self.free_coefficients > 1 else self.rate_dir[..., None]
        return d[0], d[1], d[2]

    # ------------------------------------------------------------------ conversions
    def coefficient_vector(self, alpha: float | ArrayLike) -> FloatArray:
        """``alpha`` as an array of shape ``(p,)`` (checked)."""
        return self.family.alpha_vector(alpha)

    def a6_from_alpha(self, alpha: float | ArrayLike) -> float:
        """Raw ``a6 = alpha_0 / D^6`` [1/m^5] (the first coefficient)."""
        return self.family.a6_from_alpha(alpha)

    def alpha_from_a6(self, a6: float) -> float:
        """Normalised ``alpha_0 = a6 D^6`` [m]."""
        return self.family.alpha_from_a6(a6)

    def _scalar_or_vector(self, alpha: float | ArrayLike) -> Any:
        """A float for ``p = 1`` (a number or a one-element sequence), else ``(p,)``."""
        if self.free_coefficients == 1:
            if isinstance(alpha, int | float | np.floating | np.integer):
                return float(alpha)
            return float(self.coefficient_vector(alpha)[0])
        return self.coefficient_vector(alpha)

    def objective(self, alpha: float | ArrayLike) -> float:
        """Index value ``J(alpha)``."""
        a = self._scalar_or_vector(alpha)
        if self.free_coefficients == 1:
            return self.q2 * a * a + self.q1 * a + self.q0
        assert self.q_matrix is not None and self.q_vector is not None
        return float(a @ self.q_matrix @ a + self.q_vector @ a + self.q0)

    # ------------------------------------------------------------------ constraint terms
    def lateral_terms(
        self, obstacle: ArrayLike, tau: ArrayLike
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Clearance terms ``(Dy0, d, w)`` of obstacles ``obstacle`` at times ``tau``.

        The same formulas as the stored samples, at arbitrary times (the ``interval`` solver
        refines its extremes between samples with it). ``w`` is ``sqrt(max(rho^2 - Dx^2, 0))``;
        ``d`` is the direction of the first coefficient.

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

    def clearance_values(self, alpha: float | ArrayLike) -> FloatArray:
        """``e^2 - w^2`` (``g2 alpha^2 + g1 alpha + g0`` for ``p = 1``) at every sample,
        shape (n, m) (``>= 0``: clear) [m^2]."""
        a = self._scalar_or_vector(alpha)
        if self.free_coefficients == 1:
            return (self.g2 * a + self.g1) * a + self.g0
        e = self.lateral0 + self.lateral1 @ a
        values = e * e - self.half_width * self.half_width
        # rows that do not depend on alpha (leg ends, inactive rows): as built (graze rule)
        return np.where(np.all(self.lateral1 == 0.0, axis=-1), self.g0, values)

    def _slope_curv(self, alpha: float | ArrayLike) -> tuple[FloatArray, FloatArray]:
        a = self._scalar_or_vector(alpha)
        if self.free_coefficients == 1:
            return self.slope_base + a * self.slope_dir, self.curv_base + a * self.curv_dir
        return self.slope_base + self.slope_dir @ a, self.curv_base + self.curv_dir @ a

    def steering_values(self, alpha: float | ArrayLike) -> FloatArray:
        """``|F''| - k (1 + F'^2)^(3/2)`` at the steering samples (``<= 0``: allowed) [1/m]."""
        slope, curv = self._slope_curv(alpha)
        return np.abs(curv) - self.steer_bound * (1.0 + slope * slope) ** 1.5

    def heading_values(self, alpha: float | ArrayLike) -> FloatArray:
        """``|F'| - heading_bound`` at the steering samples (``<= 0``: allowed)."""
        return np.abs(self._slope_curv(alpha)[0]) - self.heading_bound

    def rate_derivatives(
        self, alpha: float | ArrayLike
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """First, second and third derivative of the member at the rate samples
        ([-], [1/m], [1/m^2])."""
        a = self._scalar_or_vector(alpha)
        if self.free_coefficients == 1:
            f = self.rate_base + a * self.rate_dir
        else:
            f = self.rate_base + self.rate_dir @ a
        return f[0], f[1], f[2]

    def steer_rates(self, alpha: float | ArrayLike) -> FloatArray:
        """Planned steering rate ``u2`` at the rate samples [rad/s] (empty without a limit)."""
        f1, f2, f3 = self.rate_derivatives(alpha)
        return steer_rate(f1, f2, f3, self.v1, self.vehicle.wheelbase)

    def rate_values(self, alpha: float | ArrayLike) -> FloatArray:
        """``|u2| - rate_limit`` at the rate samples (``<= 0``: allowed) [rad/s]."""
        return np.abs(self.steer_rates(alpha)) - self.rate_limit

    def is_sample_feasible(
        self, alpha: float | ArrayLike, rtol: float = 1e-9, *, rate: bool = True
    ) -> bool:
        """Whether ``alpha`` satisfies every sampled constraint (relative tolerance ``rtol``);
        ``rate=False`` leaves out the steering-rate rows."""
        clear = self.clearance_values(alpha)
        a = self._scalar_or_vector(alpha)
        if self.free_coefficients == 1:
            lin = np.abs(self.g1 * a)
        else:
            lin = np.abs(2.0 * self.lateral0 * (self.lateral1 @ a))
        scale = np.maximum(1.0, np.abs(self.g0) + lin)
        steer = self.steering_values(alpha)
        head = self.heading_values(alpha)
        ok = bool(
            np.all(clear >= -rtol * scale)
            and np.all(steer <= rtol * self.steer_bound)
            and np.all(head <= rtol * self.heading_bound)
        )
        if ok and rate and self.n_rate:
            ok = bool(np.all(self.rate_values(alpha) <= rtol * self.rate_limit))
        return ok
