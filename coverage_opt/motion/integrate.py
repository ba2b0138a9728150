"""The independent check of a leg: integrate the kinematic model (12) under the planned inputs.

:func:`integrate_inputs` and :func:`verify_leg` integrate the true kinematic model (12)
(:func:`coverage_opt.motion.vehicle.kinematics`, world coordinates) under the planned inputs of a
:class:`~coverage_opt.motion.leg.LegPlan` as functions of time (open loop) and compare with the
plan (:class:`LegVerification`); nothing of the polynomial is re-used for the integrated states.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.frame import wrap_angle
from coverage_opt.motion.leg import LegPlan
from coverage_opt.motion.vehicle import Vehicle, kinematics
from coverage_opt.types import FloatArray
from coverage_opt.validate import finite, finite_array

__all__ = [
    "LegVerification",
    "integrate_inputs",
    "verify_leg",
]


def integrate_inputs(
    vehicle: Vehicle,
    q0: ArrayLike,
    t_grid: ArrayLike,
    u_of_t: Callable[[float], ArrayLike],
    *,
    method: str = "DOP853",
    rtol: float = 1e-11,
    atol: float = 1e-12,
    max_step: float | None = None,
) -> FloatArray:
    """Integrate the kinematic model (12) under open-loop inputs ``u(t)``.

    Parameters
    ----------
    vehicle : Vehicle
    q0 : array_like (4,)
        State ``(x, y, theta, phi)`` at ``t_grid[0]`` (guide point, world) .
    t_grid : array_like (n,)
        Increasing output times [s], ``n >= 2``.
    u_of_t : callable
        ``u_of_t(t) -> (u1, u2)`` [rad/s].
    method, rtol, atol : passed to :func:`scipy.integrate.solve_ivp`.
    max_step : float, optional
        Largest step [s]; default ``(t_end - t_0) / 200``.

    Returns
    -------
    numpy.ndarray, shape (n, 4)
        States at ``t_grid``.
    """
    from scipy.integrate import solve_ivp

    q0 = finite_array(q0, "q0", last=4)
    t = finite_array(t_grid, "t_grid").ravel()
    if t.size < 2 or np.any(np.diff(t) <= 0.0):
        raise InvalidParameterError("t_grid must hold >= 2 strictly increasing times")
    span = float(t[-1] - t[0])
    step = span / 200.0 if max_step is None else float(max_step)

    def rhs(time: float, q: FloatArray) -> FloatArray:
        return kinematics(q, np.asarray(u_of_t(time), dtype=float), vehicle)

    sol = solve_ivp(
        rhs,
        (float(t[0]), float(t[-1])),
        q0,
        method=method,
        t_eval=t,
        rtol=rtol,
        atol=atol,
        max_step=step,
    )
    if not sol.success:  # pragma: no cover - smooth inputs never fail
        raise RuntimeError(f"integration of model (12) failed: {sol.message}")
    return np.asarray(sol.y.T, dtype=float)


@dataclass(frozen=True, slots=True)
class LegVerification:
    """What integrating model (12) under a plan's inputs gives (see :func:`verify_leg`).

    Attributes
    ----------
    max_deviation : float
        Largest distance between the integrated and the planned guide point at equal times [m]
        (an upper bound of the distance to the planned path).
    max_heading_deviation : float
        Largest ``|theta_int - theta_plan|`` [rad].
    max_abs_phi : float
        Largest ``|phi|`` along the integrated trajectory [rad].
    max_steer : float
        The vehicle's ``phi_max`` [rad].
    max_abs_u2 : float
        Largest steering rate ``|u2|`` of the inputs [rad/s].
    max_steer_rate : float or None
        The vehicle's steering-rate limit [rad/s], if set.
    end_error : float
        Distance between the integrated end guide point and the goal [m].
    end_heading_error : float
        ``|theta_end - theta_goal|`` (wrapped) [rad].
    end_steer_error : float
        ``|phi_end - phi_goal|`` [rad].
    samples : int
        Number of comparison times.
    """

    max_deviation: float
    max_heading_deviation: float
    max_abs_phi: float
    max_steer: float
    max_abs_u2: float
    max_steer_rate: float | None
    end_error: float
    end_heading_error: float
    end_steer_error: float
    samples: int

    @property
    def steer_ok(self) -> bool:
        """``max_abs_phi <= max_steer``."""
        return self.max_abs_phi <= self.max_steer

    @property
    def steer_rate_ok(self) -> bool:
        """``max_abs_u2 <= max_steer_rate`` (True when there is no rate limit)."""
        return self.max_steer_rate is None or self.max_abs_u2 <= self.max_steer_rate

    @property
    def limits_ok(self) -> bool:
        """Both the steering and the steering-rate limits hold."""
        return self.steer_ok and self.steer_rate_ok

    def as_dict(self) -> dict[str, float | int | bool | None]:
        """Plain dict of all fields and the three limit flags (for JSON)."""
        out: dict[str, float | int | bool | None] = {
            name: getattr(self, name)
            for name in self.__slots__
        }
        out.update(
            steer_ok=self.steer_ok, steer_rate_ok=self.steer_rate_ok, limits_ok=self.limits_ok
        )
        return out


def verify_leg(
    plan: LegPlan,
    alpha: float | ArrayLike,
    vehicle: Vehicle | None = None,
    *,
    samples: int = 2001,
    rtol: float = 1e-11,
    atol: float = 1e-12,
) -> LegVerification:
    """Integrate model (12) under the plan's inputs and compare with the plan.

    The inputs ``u(t)`` are taken from the plan as functions of time (open loop) and fed to
    :func:`coverage_opt.motion.vehicle.kinematics` in world coordinates from the plan's start state;
    nothing of the polynomial is re-used for the integrated states.

    Parameters
    ----------
    plan : LegPlan
    alpha : float or array_like
        Normalised coefficient of the member to verify (``p`` of them for a family with
        ``p > 1`` free coefficients).
    vehicle : Vehicle, optional
        The vehicle to integrate (default ``plan.vehicle``); its limits are reported.
    samples : int
        Comparison times, equally spaced over ``[t_start, t_arrival]``.
    rtol, atol : float
        Integrator tolerances.

    Returns
    -------
    LegVerification
    """
    veh = plan.vehicle if vehicle is None else vehicle
    if isinstance(alpha, int | float | np.floating | np.integer):
        alpha = finite(alpha, "alpha")
    else:
        alpha = plan.family.alpha_vector(alpha)
    t = plan.time_grid(samples)

    q_int = integrate_inputs(
        veh, plan.start_state, t, plan.input_function(alpha), rtol=rtol, atol=atol
    )
    q_plan = plan.states(t, alpha)
    u = plan.inputs(t, alpha)
    dev = np.hypot(q_int[:, 0] - q_plan[:, 0], q_int[:, 1] - q_plan[:, 1])
    end = q_int[-1]
    goal = plan.goal
    return LegVerification(
        max_deviation=float(np.max(dev)),
        max_heading_deviation=float(np.max(np.abs(wrap_angle(q_int[:, 2] - q_plan[:, 2])))),
        max_abs_phi=float(np.max(np.abs(q_int[:, 3]))),
        max_steer=veh.max_steer,
        max_abs_u2=float(np.max(np.abs(u[:, 1]))),
        max_steer_rate=veh.max_steer_rate,
        end_error=float(math.hypot(end[0] - goal.x, end[1] - goal.y)),
        end_heading_error=float(abs(wrap_angle(end[2] - goal.theta))),
        end_steer_error=float(abs(end[3] - plan.goal_steer)),
        samples=int(t.size),
    )
