"""One leg of the patrol: the time-parametrised chained-form plan, first plan and re-plan.

A leg joins two guide-point poses A and B (seed Sec. III-C). It is planned in the leg frame
(:class:`~coverage_opt.motion.frame.LegFrame`: origin at A's rear axle, x axis towards B's), so
``z1`` increases along the leg from ``0`` to ``D`` (the rear-axle distance).

:func:`plan_leg` builds a :class:`LegPlan`: the family
``z4 = F(z1; alpha) = F0(z1) + h(z1) / D^6 sum_{k<p} alpha_k s^k`` of
:class:`~coverage_opt.motion.chained.PolynomialFamily` (``p = free_coefficients``, default 1: the
paper's ``F0 + a6 h``, ``alpha = a6 D^6``) together with the time law of method notes §3,

    z1(t) = z1^k + v1 (t - t^k),   v1 = (z1^f - z1^k) / (T - t^k),
    z2 = F'', z3 = F', z4 = F,     v2(t) = F'''(z1(t)) v1,

mapped back to the guide-point state ``q = (x, y, theta, phi)`` and the wheel inputs
``(u1, u2)`` with the corrected maps (14)/(15) of :mod:`coverage_opt.motion.vehicle`. The same
function
re-plans from an intermediate state ``z^k`` at time ``t^k`` with the same goal and arrival time
(:func:`replan`), which is what the re-planning loop calls every ``Ts``.

A plan stores the family, not a chosen coefficient: every evaluation method takes the normalised
coefficient ``alpha`` (a number for ``p = 1``, the ``p`` coefficients otherwise). For ``p = 1``,
``a6`` (the leading coefficient of ``F`` in the leg frame) is invariant under re-planning in
the same frame; ``alpha`` is not (it scales with the remaining ``D^6``). For any ``p`` the
previous plan's path is a member of a re-plan's family (re-planned from a state on it), found
by :meth:`~coverage_opt.motion.chained.PolynomialFamily.optimal_coefficients` with it as the
reference.

The independent check of a plan, integrating the true model (12) under its inputs, is in
:mod:`coverage_opt.motion.integrate` (:func:`~coverage_opt.motion.integrate.verify_leg`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, cast

import numpy as np
from numpy.polynomial import polynomial as P
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError, SingularityError
from coverage_opt.motion.chained import Index, PolynomialFamily
from coverage_opt.motion.frame import LegFrame, require_chart, wrap_angle
from coverage_opt.motion.vehicle import (
    Vehicle,
    chained_to_inputs,
    chained_to_state,
    state_to_chained,
)
from coverage_opt.types import FloatArray, Pose
from coverage_opt.validate import finite, finite_array, integer_at_least

__all__ = [
    "LegPlan",
    "plan_leg",
    "replan",
]

_HALF_PI = 0.5 * math.pi
Coords = Literal["world", "local", "chained"]


# ====================================================================== plan
@dataclass(frozen=True, slots=True)
class LegPlan:
    """A leg's one-parameter family with its time law; evaluate it for a coefficient ``alpha``.

    Build it with :func:`plan_leg` (or :func:`replan`). All ``t`` arguments are absolute times
    in ``[t_start, t_arrival]`` [s]; every method taking ``alpha`` evaluates the member
    ``F = F0 + alpha s^3 (s-1)^3`` (``alpha = a6 D^6``, see :meth:`alpha_from_a6`).
    Plans are equal (and hash alike) when all their fields are; the family compares its
    coefficients exactly (:meth:`PolynomialFamily.__eq__`).

    Attributes
    ----------
    frame : LegFrame
        The leg frame (kept fixed when re-planning).
    family : PolynomialFamily
        ``F(z1; alpha)`` in the leg frame, from ``z_start`` to ``z_goal``.
    vehicle : Vehicle
    z_start, z_goal : tuple of 4 floats
        Chained states ``(z1, z2, z3, z4)`` at ``t_start`` and at the goal (leg frame).
    t_start, t_arrival : float
        Planning instant ``t^k`` and arrival time ``T`` [s].
    goal : Pose
        World goal pose of the guide point.
    goal_steer : float
        Steering angle required at the goal [rad].
    """

    frame: LegFrame
    family: PolynomialFamily
    vehicle: Vehicle
    z_start: tuple[float, float, float, float]
    z_goal: tuple[float, float, float, float]
    t_start: float
    t_arrival: float
    goal: Pose
    goal_steer: float = 0.0

    # ------------------------------------------------------------------ scalars
    @property
    def duration(self) -> float:
        """Remaining time ``T - t^k`` [s]."""
        return self.t_arrival - self.t_start

    @property
    def v1(self) -> float:
        """Constant chained input ``v1 = (z1^f - z1^k) / (T - t^k)`` [m/s]."""
        return (self.z_goal[0] - self.z_start[0]) / self.duration

    @property
    def start_state(self) -> FloatArray:
        """World guide-point state ``(x, y, theta, phi)`` at ``t_start``."""
        return self.frame.states_to_world(chained_to_state(self.z_start, self.vehicle.wheelbase))

    @property
    def goal_state(self) -> FloatArray:
        """World guide-point state ``(x, y, theta, phi)`` at the goal."""
        return self.frame.states_to_world(chained_to_state(self.z_goal, self.vehicle.wheelbase))

    @property
    def free_coefficients(self) -> int:
        """``p``, the number of free coefficients of the family."""
        return self.family.free_coefficients

    def alpha_from_a6(self, a6: float) -> float:
        """Normalised coefficient ``alpha = a6 D^6`` of this plan (``D`` = remaining z1) [m]."""
        return self.family.alpha_from_a6(a6)

    def a6_from_alpha(self, alpha: float | ArrayLike) -> float:
        """Leading coefficient ``a6 = alpha / D^6`` of ``F`` in the leg frame [1/m^5] (``p = 1``;
        for ``p > 1`` the first coefficient ``alpha_0 / D^6``)."""
        return self.family.a6_from_alpha(alpha)

    def optimal_alpha(self, index: Index = "length") -> float:
        """Unconstrained minimiser of the performance index (method notes §5; ``p = 1``)."""
        return self.family.optimal_alpha(index)

    def optimal_coefficients(self, index: Index = "length") -> FloatArray:
        """Unconstrained minimiser of the performance index, shape ``(p,)``."""
        return self.family.optimal_coefficients(index)

    def objective(self, alpha: float | ArrayLike, index: Index = "length") -> float:
        """Performance index ``J(alpha)`` over the remaining leg."""
        return self.family.index_value(alpha, index)

    # ------------------------------------------------------------------ time law
    def time_grid(self, samples: int = 201) -> FloatArray:
        """``samples`` equally spaced times from ``t_start`` to ``t_arrival`` [s]."""
        n = integer_at_least(samples, "samples", 2)
        return np.linspace(self.t_start, self.t_arrival, n)

    def _times(self, t: ArrayLike) -> FloatArray:
        t = np.asarray(t, dtype=float)
        tol = 1e-9 * max(1.0, abs(self.t_start), abs(self.t_arrival))
        if t.size and (
            not np.all(np.isfinite(t))
            or float(np.min(t)) < self.t_start - tol
            or float(np.max(t)) > self.t_arrival + tol
        ):
            raise InvalidParameterError(
                f"times must lie in the plan's interval [{self.t_start:g}, {self.t_arrival:g}] s,"
                f" got values in [{float(np.min(t)):g}, {float(np.max(t)):g}]"
            )
        return t

    def z1(self, t: ArrayLike) -> FloatArray:
        """``z1(t) = z1^k + v1 (t - t^k)`` [m] (leg frame)."""
        t = self._times(t)
        return self.z_start[0] + self.v1 * (t - self.t_start)

    def chained(self, t: ArrayLike, alpha: float | ArrayLike) -> FloatArray:
        """Chained states ``(z1, z2, z3, z4)(t)``, shape ``t.shape + (4,)`` (leg frame)."""
        return self.family.chained_state(self.z1(t), alpha)

    def v2(self, t: ArrayLike, alpha: float | ArrayLike) -> FloatArray:
        """``v2(t) = F'''(z1(t)) v1`` [1/(m^2 s)] (ERRATA eq. 20)."""
        return self.family.evaluate(self.z1(t), alpha, 3) * self.v1

    def chained_inputs(self, t: ArrayLike, alpha: float | ArrayLike) -> FloatArray:
        """Chained inputs ``(v1, v2)(t)``, shape ``t.shape + (2,)``."""
        v2 = self.v2(t, alpha)
        return np.stack([np.full_like(v2, self.v1), v2], axis=-1)

    def states(self, t: ArrayLike, alpha: float | ArrayLike, *, world: bool = True) -> FloatArray:
        """Guide-point states ``(x, y, theta, phi)(t)``, shape ``t.shape + (4,)``.

        World coordinates by default (heading ``psi + theta_local``, continuous); leg frame if
        ``world=False``.
        """
        local = chained_to_state(self.chained(t, alpha), self.vehicle.wheelbase)
        return self.frame.states_to_world(local) if world else local

    def inputs(self, t: ArrayLike, alpha: float | ArrayLike) -> FloatArray:
        """Wheel inputs ``(u1, u2)(t)`` [rad/s] via the corrected map (15); frame-independent."""
        local = self.states(t, alpha, world=False)
        return chained_to_inputs(local, self.chained_inputs(t, alpha), self.vehicle)

    def input_function(self, alpha: float | ArrayLike) -> Callable[[float], tuple[float, float]]:
        """Scalar ``t -> (u1, u2)`` for ODE right-hand sides: :meth:`inputs` without numpy.

        Same formulas as :meth:`inputs` (map (15) written with ``cos theta = 1/sqrt(1+z3^2)``,
        ``tan phi = l z2 cos^3 theta``), evaluated by Horner's rule in pure Python because an
        integrator calls it thousands of times; the tests hold it equal to :meth:`inputs`.
        """
        fam = self.family
        d = fam.length
        if isinstance(alpha, int | float | np.floating | np.integer):
            alpha = finite(alpha, "alpha")
        coeffs = fam.coefficients(alpha)
        # s-derivatives scaled to z1-derivatives, highest power first for Horner.
        deriv = [[float(c) for c in P.polyder(coeffs, k)[::-1] / d**k] for k in (1, 2, 3)]
        x0, z1_start, t_start, v1 = fam.x0, self.z_start[0], self.t_start, self.v1
        wheelbase, rho = self.vehicle.wheelbase, self.vehicle.wheel_radius

        def horner(c: list[float], s: float) -> float:
            acc = 0.0
            for a in c:
                acc = acc * s + a
            return acc

        def u_of_t(t: float) -> tuple[float, float]:
            s = (z1_start + v1 * (t - t_start) - x0) / d
            f1, f2, f3 = (horner(c, s) for c in deriv)
            cos_th = 1.0 / math.sqrt(1.0 + f1 * f1)
            sin_th = f1 * cos_th
            tan_phi = wheelbase * f2 * cos_th**3
            cos2_phi = 1.0 / (1.0 + tan_phi * tan_phi)
            sin2_phi = tan_phi * tan_phi * cos2_phi
            u1 = v1 / (rho * cos_th)
            u2 = -(3.0 * sin_th * sin2_phi) / (wheelbase * cos_th**2) * v1 + (
                wheelbase * cos_th**3 * cos2_phi * f3 * v1
            )
            return u1, u2

        return u_of_t

    def guide_points(
        self, t: ArrayLike, alpha: float | ArrayLike, *, world: bool = True
    ) -> FloatArray:
        """Guide-point positions ``(x, y)(t)`` [m], shape ``t.shape + (2,)``."""
        return self.states(t, alpha, world=world)[..., :2]

    def rear_points(
        self, t: ArrayLike, alpha: float | ArrayLike, *, world: bool = True
    ) -> FloatArray:
        """Rear-axle positions ``(z1, z4)(t)`` (leg frame) or their world image [m]."""
        z = self.chained(t, alpha)
        local = np.stack([z[..., 0], z[..., 3]], axis=-1)
        return self.frame.points_to_world(local) if world else local

    def speed(self, t: ArrayLike, alpha: float | ArrayLike) -> FloatArray:
        """Forward speed of the rear axle ``rho u1 = v1 / cos(theta)`` [m/s]."""
        z = self.chained(t, alpha)
        return self.v1 * np.sqrt(1.0 + z[..., 2] ** 2)

    def curvature(self, t: ArrayLike, alpha: float | ArrayLike) -> FloatArray:
        """Signed curvature of the rear-axle path ``z2 cos^3(theta) = tan(phi) / l`` [1/m]."""
        z = self.chained(t, alpha)
        return z[..., 1] / (1.0 + z[..., 2] ** 2) ** 1.5


def _start_local_state(
    start: Pose | ArrayLike,
    coords: Coords,
    frame: LegFrame,
    start_steer: float,
    wheelbase: float,
    which: str,
) -> FloatArray:
    """Leg-frame chained state of the plan's start, with chart checks."""
    if coords == "chained":
        z = finite_array(cast(ArrayLike, start), "chained start state z", last=4)
        if z.shape != (4,):
            raise InvalidParameterError(f"chained start state must have shape (4,), got {z.shape}")
        return z.astype(float)
    if isinstance(start, Pose):
        q = np.array([start.x, start.y, start.theta, start_steer], dtype=float)
    else:
        q = finite_array(start, "start state (x, y, theta, phi)", last=4)
        if q.shape != (4,):
            raise InvalidParameterError(f"start state must have shape (4,), got {q.shape}")
    if coords == "world":
        frame.check_heading(float(q[2]), which)
        q = frame.states_to_local(q)
    elif coords == "local":
        q = q.copy()
        q[2] = float(wrap_angle(q[2]))
        require_chart(float(q[2]), which, "local heading is", "the leg frame's x axis")
    else:
        raise InvalidParameterError(f"coords must be 'world', 'local' or 'chained', got {coords!r}")
    if abs(float(q[3])) >= _HALF_PI:
        raise SingularityError(
            f"{which} steering angle must satisfy |phi| < pi/2, got {float(q[3]):.6g} rad"
        )
    return state_to_chained(q, wheelbase)


def plan_leg(
    start: Pose | ArrayLike,
    goal: Pose,
    vehicle: Vehicle,
    *,
    t_start: float = 0.0,
    t_arrival: float | None = None,
    start_steer: float = 0.0,
    goal_steer: float = 0.0,
    frame: LegFrame | None = None,
    coords: Coords = "world",
    start_name: str = "start",
    free_coefficients: int = 1,
) -> LegPlan:
    """Plan a leg to ``goal`` arriving at ``t_arrival``: first plan or re-plan.

    Parameters
    ----------
    start : Pose or array_like (4,)
        Where the leg starts at ``t_start``: a guide-point :class:`Pose` (steering angle
        ``start_steer``) or a state ``(x, y, theta, phi)``, both in world coordinates
        (``coords="world"``) or in ``frame`` (``coords="local"``); or a chained state
        ``(z1, z2, z3, z4)`` in ``frame`` (``coords="chained"``, the re-planning case).
    goal : Pose
        World guide-point goal pose.
    vehicle : Vehicle
    t_start : float
        Planning instant ``t^k`` [s].
    t_arrival : float, optional
        Arrival time ``T`` [s], ``> t_start``. Default: ``t_start + (z1^f - z1^k) / speed``,
        i.e. the rear-axle distance travelled at the nominal speed (``v1 = speed``).
    start_steer : float
        Steering angle at the start when ``start`` is a :class:`Pose` [rad].
    goal_steer : float
        Steering angle required at the goal [rad] (default 0: straight wheels at waypoints).
    frame : LegFrame, optional
        Leg frame. Default: :meth:`LegFrame.from_poses` of ``start`` and ``goal`` (needs
        ``coords="world"``). Pass the first plan's frame when re-planning.
    coords : {"world", "local", "chained"}
    start_name : str
        Name of the start pose in error messages (:func:`replan` says ``"current"``).
    free_coefficients : int
        ``p``, the number of free coefficients of the family (default 1: the paper's ``a6``).

    Returns
    -------
    LegPlan

    Raises
    ------
    InvalidParameterError
        Zero-length leg, non-finite input, ``t_arrival <= t_start``, or a start whose ``z1`` is
        not before the goal's (``v1`` must be > 0: the robot drives forwards).
    SingularityError
        A heading (start, goal) not within ``(-pi/2, pi/2)`` of the leg direction, or a
        steering angle with ``|phi| >= pi/2``.

    Examples
    --------
    >>> veh = Vehicle(wheelbase=1.0, speed=1.0)
    >>> plan = plan_leg(Pose(0.0, 0.0, 0.0), Pose(10.0, 0.0, 0.0), veh)
    >>> plan.t_arrival, plan.v1, abs(plan.optimal_alpha())
    (10.0, 1.0, 0.0)
    >>> plan.states(5.0, 0.0).round(12).tolist()
    [5.0, 0.0, 0.0, 0.0]
    """
    if not isinstance(goal, Pose):
        raise InvalidParameterError(f"goal must be a Pose, got {type(goal).__name__}")
    if not isinstance(vehicle, Vehicle):
        raise InvalidParameterError(f"vehicle must be a Vehicle, got {type(vehicle).__name__}")
    t_start = finite(t_start, "t_start", unit="s")
    start_steer = finite(start_steer, "start_steer", unit="rad")
    goal_steer = finite(goal_steer, "goal_steer", unit="rad")
    if abs(goal_steer) >= _HALF_PI:
        raise SingularityError(f"goal steering angle must satisfy |phi| < pi/2, got {goal_steer}")
    wheelbase = vehicle.wheelbase
    if frame is None:
        if coords != "world":
            raise InvalidParameterError(
                f"coords={coords!r} needs the leg frame: pass frame=... (e.g. the first plan's)"
            )
        if isinstance(start, Pose):
            start_pose = start
        else:
            q = finite_array(start, "start state (x, y, theta, phi)", last=4)
            start_pose = Pose(float(q[0]), float(q[1]), float(q[2]))
        frame = LegFrame.from_poses(start_pose, goal, wheelbase)  # checks both headings
    z_start = _start_local_state(start, coords, frame, start_steer, wheelbase, start_name)
    goal_local = frame.pose_to_local(goal)
    frame.check_heading(goal.theta, "goal")
    z_goal = state_to_chained([goal_local.x, goal_local.y, goal_local.theta, goal_steer], wheelbase)
    remaining = float(z_goal[0] - z_start[0])
    if not remaining > 1e-9 * max(1.0, frame.length):
        raise InvalidParameterError(
            f"the {start_name} z1 = {float(z_start[0]):.6g} m must be before the goal's "
            f"z1 = {float(z_goal[0]):.6g} m in the leg frame (remaining {remaining:.3g} m): "
            "the leg is driven forwards"
        )
    if t_arrival is None:
        t_arrival = t_start + remaining / vehicle.speed
    t_arrival = finite(t_arrival, "t_arrival", unit="s")
    if not t_arrival > t_start:
        raise InvalidParameterError(
            f"t_arrival must be later than t_start = {t_start:g} s, got {t_arrival:g} s"
        )
    family = PolynomialFamily.from_boundary(z_start, z_goal, free_coefficients)
    return LegPlan(
        frame=frame,
        family=family,
        vehicle=vehicle,
        z_start=tuple(float(v) for v in z_start),  # type: ignore[arg-type]
        z_goal=tuple(float(v) for v in z_goal),  # type: ignore[arg-type]
        t_start=t_start,
        t_arrival=t_arrival,
        goal=goal,
        goal_steer=goal_steer,
    )


def replan(
    plan: LegPlan,
    t_now: float,
    *,
    z: ArrayLike | None = None,
    state: ArrayLike | None = None,
) -> LegPlan:
    """Re-plan ``plan`` from the current state at ``t_now``: same frame, goal and arrival time.

    Give exactly one of ``z`` (chained state ``z^k`` in the leg frame) or ``state`` (world
    guide-point state ``(x, y, theta, phi)``, e.g. measured).
    """
    if (z is None) == (state is None):
        raise InvalidParameterError("replan needs exactly one of z= (chained) or state= (world)")
    start = z if z is not None else state
    assert start is not None  # exactly one of z, state was checked above
    coords: Coords = "chained" if z is not None else "world"
    return plan_leg(
        start,
        plan.goal,
        plan.vehicle,
        t_start=t_now,
        t_arrival=plan.t_arrival,
        goal_steer=plan.goal_steer,
        frame=plan.frame,
        coords=coords,
        start_name="current",
        free_coefficients=plan.free_coefficients,
    )

