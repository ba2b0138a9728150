"""The car-like robot: parameters, kinematic model (12) and the chained-form maps (14)/(15).

All formulas are the corrected forms of ``shared/seed/ERRATA.md``:

* state ``q = (x, y, theta, phi)`` where ``(x, y)`` is the **guide point** midway between the
  axles (centre of the body disk of radius ``r0``); the rear-axle midpoint is
  ``p = (x - (l/2) cos theta, y - (l/2) sin theta)`` and is the flat output;
* model (12)::

      xdot     = rho u1 cos(theta) - (l/2) sin(theta) thetadot
      ydot     = rho u1 sin(theta) + (l/2) cos(theta) thetadot
      thetadot = (rho / l) tan(phi) u1
      phidot   = u2

* state map (14): ``z1 = x - (l/2) cos theta``, ``z2 = tan phi / (l cos^3 theta)``,
  ``z3 = tan theta``, ``z4 = y - (l/2) sin theta``;
* input map (15): ``u1 = v1 / (rho cos theta)``,
  ``u2 = -(3 sin theta sin^2 phi) / (l cos^2 theta) v1 + l cos^3 theta cos^2 phi v2``
  (the printed paper has ``sin^2 phi`` on the ``v2`` term: wrong).

The maps are valid for ``|theta| < pi/2`` and ``|phi| < pi/2``; outside that chart they raise
:class:`~coverage_opt.errors.SingularityError`.

Along a chained-form path ``z4 = F(z1)`` driven at ``z1dot = v1`` the steering rate is, in closed
form (:func:`steer_rate`; ``F1, F2, F3`` the first three derivatives of ``F``),

    u2 = l v1 [F3 (1 + F1^2) - 3 F1 F2^2] sqrt(1 + F1^2) / [(1 + F1^2)^3 + l^2 F2^2],

the derivative of ``phi = atan(l F2 (1 + F1^2)^(-3/2))`` times ``v1``; it equals map (15) with
``v2 = F3 v1`` (tested). The steering-rate limit ``|u2| <= max_steer_rate`` is a constraint of
every planner (:data:`DEFAULT_MAX_STEER_RATE` unless a vehicle says otherwise).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError, SingularityError
from coverage_opt.types import FloatArray
from coverage_opt.validate import finite, finite_array, nonnegative, positive

__all__ = [
    "DEFAULT_MAX_STEER_RATE",
    "Vehicle",
    "steer_rate",
    "kinematics",
    "state_to_chained",
    "chained_to_state",
    "inputs_to_chained",
    "chained_to_inputs",
    "guide_to_rear",
    "rear_to_guide",
]

_HALF_PI = 0.5 * math.pi

DEFAULT_MAX_STEER_RATE = 1.5
"""Default steering-rate limit [rad/s]: a plausible steering servo for a small car-like robot.

Hobby and robot steering servos are rated at 0.1--0.2 s per 60 deg unloaded (5--10 rad/s); under
the load of a steering linkage and with a controller that must not saturate, 1--3 rad/s is what
the wheels actually follow (road cars: 0.4--0.6 rad/s at the wheels). 1.5 rad/s moves the
default ``max_steer = 0.7`` rad from lock to lock (1.4 rad) in about 0.93 s, i.e. about two
re-planning periods of 0.5 s."""


@dataclass(frozen=True, slots=True)
class Vehicle:
    """Parameters of the car-like robot.

    Parameters
    ----------
    wheelbase : float
        Distance ``l`` between the axle centres [m].
    wheel_radius : float
        Radius ``rho`` of the rear driving wheel [m].
    radius : float
        Radius ``r0`` of the body disk around the guide point [m].
    max_steer : float
        Steering limit ``phi_max`` [rad], in (0, pi/2).
    max_steer_rate : float or None
        Steering-rate limit ``|u2| <= max_steer_rate`` [rad/s], default
        :data:`DEFAULT_MAX_STEER_RATE` (1.5 rad/s). ``None`` (or ``math.inf``, stored as
        ``None``) means *no* rate limit and must be asked for explicitly.
    speed : float
        Nominal forward speed [m/s], used to choose leg durations.

    Examples
    --------
    >>> v = Vehicle(wheelbase=1.0, max_steer=math.pi / 4)
    >>> round(v.min_turning_radius, 12)
    1.0
    """

    wheelbase: float = 1.0
    wheel_radius: float = 0.15
    radius: float = 0.6
    max_steer: float = 0.7
    max_steer_rate: float | None = DEFAULT_MAX_STEER_RATE
    speed: float = 1.0

    def __post_init__(self) -> None:
        for name, unit in (("wheelbase", "m"), ("wheel_radius", "m"), ("speed", "m/s")):
            value = positive(getattr(self, name), f"Vehicle.{name}", unit=unit)
            object.__setattr__(self, name, value)
        if isinstance(self.max_steer_rate, int | float) and self.max_steer_rate == math.inf:
            object.__setattr__(self, "max_steer_rate", None)  # explicitly unlimited
        if self.max_steer_rate is not None:
            rate = positive(self.max_steer_rate, "Vehicle.max_steer_rate", unit="rad/s")
            object.__setattr__(self, "max_steer_rate", rate)
        object.__setattr__(self, "radius", nonnegative(self.radius, "Vehicle.radius", unit="m"))
        steer = finite(self.max_steer, "Vehicle.max_steer", unit="rad")
        if not 0.0 < steer < _HALF_PI:
            raise InvalidParameterError(
                f"Vehicle.max_steer must lie in (0, pi/2) [rad], got {self.max_steer!r}"
            )
        object.__setattr__(self, "max_steer", steer)

    @property
    def min_turning_radius(self) -> float:
        """Smallest turning radius of the rear axle, ``l / tan(phi_max)`` [m]."""
        return self.wheelbase / math.tan(self.max_steer)

    @property
    def max_curvature(self) -> float:
        """Largest path curvature of the rear axle, ``tan(phi_max) / l`` [1/m]."""
        return math.tan(self.max_steer) / self.wheelbase

    def clearance_margin(self, obstacle_radius: float) -> float:
        """Sufficient clearance margin on the rear-axle point, ``r_i + r0 + l/2`` [m].

        The body disk (radius ``r0``, centred on the guide point) lies within ``l/2`` of the rear
        axle, so ``|p - O_i| >= r_i + r0 + l/2`` implies the true constraint (2)
        ``|O - O_i| >= r_i + r0``.
        """
        return float(obstacle_radius) + self.radius + 0.5 * self.wheelbase


def _check_chart(theta: FloatArray, phi: FloatArray) -> None:
    bad_theta = np.abs(theta) >= _HALF_PI
    if np.any(bad_theta):
        worst = float(np.max(np.abs(theta)))
        raise SingularityError(
            f"heading |theta| must be < pi/2 for the chained form, got |theta| = {worst:.6g} rad"
        )
    bad_phi = np.abs(phi) >= _HALF_PI
    if np.any(bad_phi):
        worst = float(np.max(np.abs(phi)))
        raise SingularityError(
            f"steering |phi| must be < pi/2 for the chained form, got |phi| = {worst:.6g} rad"
        )


def guide_to_rear(x: ArrayLike, y: ArrayLike, theta: ArrayLike, wheelbase: float):
    """Rear-axle midpoint from the guide point: ``p = (x, y) - (l/2)(cos, sin)(theta)`` [m]."""
    theta = np.asarray(theta, dtype=float)
    half = 0.5 * wheelbase
    return np.asarray(x) - half * np.cos(theta), np.asarray(y) - half * np.sin(theta)


def rear_to_guide(px: ArrayLike, py: ArrayLike, theta: ArrayLike, wheelbase: float):
    """Guide point from the rear-axle midpoint: ``(x, y) = p + (l/2)(cos, sin)(theta)`` [m]."""
    theta = np.asarray(theta, dtype=float)
    half = 0.5 * wheelbase
    return np.asarray(px) + half * np.cos(theta), np.asarray(py) + half * np.sin(theta)


def kinematics(q: ArrayLike, u: ArrayLike, vehicle: Vehicle) -> FloatArray:
    """Right-hand side of model (12), corrected: ``qdot = f(q, u)``.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        State ``(x, y, theta, phi)``: guide point [m], heading [rad], steering angle [rad].
    u : array_like, shape (..., 2)
        Inputs ``(u1, u2)``: drive-wheel angular rate [rad/s], steering rate [rad/s].
    vehicle : Vehicle

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        ``(xdot, ydot, thetadot, phidot)``.

    Examples
    --------
    >>> v = Vehicle(wheelbase=1.0, wheel_radius=0.5)
    >>> kinematics([0.0, 0.0, 0.0, 0.0], [2.0, 0.0], v).tolist()
    [1.0, 0.0, 0.0, 0.0]
    """
    q = np.asarray(q, dtype=float)
    u = np.asarray(u, dtype=float)
    theta, phi = q[..., 2], q[..., 3]
    u1, u2 = u[..., 0], u[..., 1]
    rho, half = vehicle.wheel_radius, 0.5 * vehicle.wheelbase
    thetadot = rho / vehicle.wheelbase * np.tan(phi) * u1
    c, s = np.cos(theta), np.sin(theta)
    xdot = rho * u1 * c - half * s * thetadot
    ydot = rho * u1 * s + half * c * thetadot
    return np.stack([xdot, ydot, thetadot, np.broadcast_to(u2, thetadot.shape)], axis=-1)


def state_to_chained(q: ArrayLike, wheelbase: float) -> FloatArray:
    """Map guide-point states ``(x, y, theta, phi)`` to chained coordinates ``(z1..z4)``.

    Raises
    ------
    SingularityError
        If ``|theta| >= pi/2`` or ``|phi| >= pi/2``.

    Examples
    --------
    >>> state_to_chained([1.0, 2.0, 0.0, 0.0], wheelbase=1.0).tolist()
    [0.5, 0.0, 0.0, 2.0]
    """
    q = finite_array(q, "state q", last=4)
    x, y, theta, phi = (q[..., i] for i in range(4))
    _check_chart(theta, phi)
    c = np.cos(theta)
    z1 = x - 0.5 * wheelbase * c
    z2 = np.tan(phi) / (wheelbase * c**3)
    z3 = np.tan(theta)
    z4 = y - 0.5 * wheelbase * np.sin(theta)
    return np.stack([z1, z2, z3, z4], axis=-1)


def chained_to_state(z: ArrayLike, wheelbase: float) -> FloatArray:
    """Inverse of :func:`state_to_chained`: ``(z1..z4)`` to ``(x, y, theta, phi)``.

    ``theta = atan(z3)``, ``phi = atan(l z2 cos^3 theta)``; always inside the chart.
    """
    z = finite_array(z, "chained state z", last=4)
    z1, z2, z3, z4 = (z[..., i] for i in range(4))
    theta = np.arctan(z3)
    c = np.cos(theta)
    phi = np.arctan(wheelbase * z2 * c**3)
    x = z1 + 0.5 * wheelbase * c
    y = z4 + 0.5 * wheelbase * np.sin(theta)
    return np.stack([x, y, theta, phi], axis=-1)


def chained_to_inputs(q: ArrayLike, v: ArrayLike, vehicle: Vehicle) -> FloatArray:
    """Map chained inputs ``(v1, v2)`` at state ``q`` to wheel inputs ``(u1, u2)``, eq. (15).

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Guide-point state ``(x, y, theta, phi)``.
    v : array_like, shape (..., 2)
        ``v1 = z1dot`` [m/s] and ``v2 = z2dot`` [1/(m^2 s)].
    vehicle : Vehicle

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        ``u1`` [rad/s] and ``u2`` [rad/s].
    """
    rho_c, a, b = _eq15_coefficients(q, vehicle)
    v = np.asarray(v, dtype=float)
    v1, v2 = v[..., 0], v[..., 1]
    return np.stack([v1 / rho_c, a * v1 + b * v2], axis=-1)


def inputs_to_chained(q: ArrayLike, u: ArrayLike, vehicle: Vehicle) -> FloatArray:
    """Inverse of :func:`chained_to_inputs`: wheel inputs ``(u1, u2)`` to ``(v1, v2)``."""
    rho_c, a, b = _eq15_coefficients(q, vehicle)
    u = np.asarray(u, dtype=float)
    u1, u2 = u[..., 0], u[..., 1]
    v1 = rho_c * u1
    return np.stack([v1, (u2 - a * v1) / b], axis=-1)


def _eq15_coefficients(
    q: ArrayLike, vehicle: Vehicle
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Coefficients of eq. (15) at the states ``q``: ``u1 = v1 / (rho c)``, ``u2 = a v1 + b v2``.

    ``rho c = rho cos(theta)``, ``a = -3 sin(theta) sin(phi)^2 / (l cos(theta)^2)`` and
    ``b = l cos(theta)^3 cos(phi)^2``; both directions of the input map use them.
    """
    q = finite_array(q, "state q", last=4)
    theta, phi = q[..., 2], q[..., 3]
    _check_chart(theta, phi)
    l = vehicle.wheelbase  # noqa: E741 - the paper's symbol
    c, s = np.cos(theta), np.sin(theta)
    a = -(3.0 * s * np.sin(phi) ** 2) / (l * c**2)
    b = l * c**3 * np.cos(phi) ** 2
    return vehicle.wheel_radius * c, a, b


def steer_rate(
    slope: ArrayLike, curv: ArrayLike, jerk: ArrayLike, v1: ArrayLike, wheelbase: float
) -> FloatArray:
    """Steering rate ``u2 = dphi/dt`` [rad/s] along a path ``z4 = F(z1)`` with ``z1dot = v1``.

    ``u2 = l v1 [F3 (1 + F1^2) - 3 F1 F2^2] sqrt(1 + F1^2) / [(1 + F1^2)^3 + l^2 F2^2]``
    with ``F1 = slope``, ``F2 = curv`` [1/m], ``F3 = jerk`` [1/m^2], ``v1`` [m/s]: the time
    derivative of ``phi = atan(l F2 (1 + F1^2)^(-3/2))`` (chained map (14)). Equal to the
    ``u2`` of map (15) with ``v2 = F3 v1`` (:func:`chained_to_inputs`), without trigonometry.

    Examples
    --------
    >>> float(steer_rate(0.0, 0.0, 1.0, 2.0, 0.5))  # straight: u2 = l v1 F3
    1.0
    """
    f1 = np.asarray(slope, dtype=float)
    f2 = np.asarray(curv, dtype=float)
    f3 = np.asarray(jerk, dtype=float)
    s = 1.0 + f1 * f1
    num = f3 * s - 3.0 * f1 * f2 * f2
    den = s * s * s + wheelbase * wheelbase * f2 * f2
    return wheelbase * np.asarray(v1, dtype=float) * num * np.sqrt(s) / den
