"""Figures of one leg: the path in the plane, and phi(t), u1(t), u2(t).

:func:`draw_leg` draws the planned guide-point path (world frame), the rear-axle curve
``z4 = F(z1)``, the end poses, optional body disks and an optional integrated trajectory;
:func:`draw_leg_signals` draws the steering angle and both inputs against time with the
vehicle's limits. Both take existing Axes, return the artists and never show or save.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.motion.leg import LegPlan

__all__ = ["draw_leg", "draw_leg_signals"]


def draw_leg(
    ax: Any,
    plan: LegPlan,
    alpha: float,
    *,
    samples: int = 400,
    rear_axle: bool = True,
    poses: bool = True,
    bodies: int = 0,
    leg_frame: bool = False,
    integrated: ArrayLike | None = None,
    color: str | None = None,
    label: str | None = None,
) -> list[Any]:
    """Draw a leg's path in world coordinates.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    plan : LegPlan
    alpha : float
        Normalised free coefficient of the member to draw.
    samples : int
        Points along the path.
    rear_axle : bool
        Also draw the rear-axle curve (dashed).
    poses : bool
        Draw the start and goal headings as arrows.
    bodies : int
        Number of body disks (radius ``r0`` around the guide point) at equally spaced times.
    leg_frame : bool
        Draw the leg frame's x axis (start rear axle to goal rear axle, dotted).
    integrated : array_like (n, 4), optional
        Integrated states (e.g. from :func:`coverage_opt.motion.integrate.integrate_inputs`) drawn
        as dots.
    color, label : str, optional
        Line colour and legend label of the guide-point path.

    Returns
    -------
    list
        The artists created.
    """
    from matplotlib.patches import Circle

    t = plan.time_grid(samples)
    q = plan.states(t, alpha)
    artists: list[Any] = []
    (path,) = ax.plot(
        q[:, 0], q[:, 1], "-", color=color, lw=1.8, label=label or "guide point (plan)"
    )
    artists.append(path)
    c = path.get_color()
    if rear_axle:
        rear = plan.rear_points(t, alpha)
        artists += ax.plot(rear[:, 0], rear[:, 1], "--", color=c, lw=0.9, label="rear axle")
    if leg_frame:
        ends = plan.frame.points_to_world([[0.0, 0.0], [plan.frame.length, 0.0]])
        artists += ax.plot(ends[:, 0], ends[:, 1], ":", color="0.5", lw=0.8, label="leg frame x")
    if poses:
        ends = q[[0, -1]]
        scale = 0.1 * max(plan.frame.length, 1e-9)
        artists.append(
            ax.quiver(
                ends[:, 0],
                ends[:, 1],
                scale * np.cos(ends[:, 2]),
                scale * np.sin(ends[:, 2]),
                angles="xy",
                scale_units="xy",
                scale=1.0,
                color=c,
                width=0.004,
            )
        )
        artists += ax.plot(ends[:1, 0], ends[:1, 1], "o", color=c, ms=4)
        artists += ax.plot(ends[1:, 0], ends[1:, 1], "s", color=c, ms=4)
    if bodies > 0:
        tb = np.linspace(plan.t_start, plan.t_arrival, int(bodies))
        for x, y in plan.guide_points(tb, alpha):
            disk = Circle((x, y), plan.vehicle.radius, fill=False, color=c, lw=0.6, alpha=0.6)
            ax.add_patch(disk)
            artists.append(disk)
    if integrated is not None:
        qi = np.asarray(integrated, dtype=float)
        step = max(1, qi.shape[0] // 40)
        artists += ax.plot(
            qi[::step, 0], qi[::step, 1], ".", color="k", ms=3, label="model (12) integrated"
        )
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return artists


def draw_leg_signals(
    axes: Sequence[Any],
    plan: LegPlan,
    alpha: float,
    *,
    samples: int = 400,
    limits: bool = True,
    color: str | None = None,
    label: str | None = None,
) -> list[Any]:
    """Draw ``phi(t)``, ``u1(t)`` and ``u2(t)`` of a leg on three Axes.

    Parameters
    ----------
    axes : sequence of 3 matplotlib.axes.Axes
        For ``phi`` [rad], ``u1`` [rad/s] and ``u2`` [rad/s], in that order.
    plan : LegPlan
    alpha : float
    samples : int
    limits : bool
        Draw ``+-phi_max`` and, if the vehicle has one, ``+-`` the steering-rate limit.
    color, label : str, optional

    Returns
    -------
    list
        The artists created.
    """
    if len(axes) != 3:
        raise ValueError(f"draw_leg_signals needs 3 axes (phi, u1, u2), got {len(axes)}")
    t = plan.time_grid(samples)
    phi = plan.states(t, alpha)[:, 3]
    u = plan.inputs(t, alpha)
    veh = plan.vehicle
    artists: list[Any] = []
    rows = (
        (axes[0], phi, "phi [rad]", veh.max_steer),
        (axes[1], u[:, 0], "u1 [rad/s]", None),
        (axes[2], u[:, 1], "u2 [rad/s]", veh.max_steer_rate),
    )
    for ax, y, ylabel, bound in rows:
        artists += ax.plot(t, y, color=color, label=label)
        if limits and bound is not None:
            for sign in (1.0, -1.0):
                artists.append(ax.axhline(sign * bound, color="r", ls="--", lw=0.8))
        ax.set_ylabel(ylabel)
    axes[2].set_xlabel("t [s]")
    return artists
