"""What the re-planning loop measures and how close the robot gets (predicted and true).

:func:`measure_obstacles` is what the planner sees at ``t`` without a sensing model: every
obstacle's true centre and the velocity of its current schedule piece, in the leg frame
(:meth:`Obstacle.measure`). The fallbacks of :func:`~coverage_opt.trajectory.replan.run_replanning`
rank their choices by the clearance predicted from those measurements at constant velocity:
:func:`hold_clearance` of the stationary robot disk (closest approach exact),
:func:`plan_clearance` of a plan's guide point. Afterwards :func:`clearance` checks the executed
guide-point trajectory against every obstacle's **true** path,
``min_t |O(t) - O_i(t)| - (r0 + r_i)`` per obstacle.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from coverage_opt.motion.frame import LegFrame
from coverage_opt.motion.leg import LegPlan
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.trajectory.obstacles import Obstacle
from coverage_opt.trajectory.problem import MeasuredObstacle
from coverage_opt.types import FloatArray

__all__ = [
    "measure_obstacles",
    "hold_clearance",
    "plan_clearance",
    "clearance",
]


def measure_obstacles(
    obstacles: Sequence[Obstacle], t: float, frame: LegFrame
) -> list[MeasuredObstacle]:
    """What the planner sees at ``t``: true centres and current velocities, in the leg frame."""
    out = []
    for ob in obstacles:
        pos, vel = ob.measure(t)
        out.append(
            MeasuredObstacle(
                tuple(frame.points_to_local(pos)), tuple(frame.vectors_to_local(vel)), ob.radius
            )
        )
    return out


def hold_clearance(
    q: FloatArray, measured: Sequence[MeasuredObstacle], frame, vehicle, span, mirrored=False
):
    """Predicted clearance of the stationary robot disk over ``[0, span]`` (exact) [m]."""
    centre = q[:2]
    if mirrored:  # the real body disk: the guide point reflected through the rear axle
        centre = centre - vehicle.wheelbase * np.array([math.cos(q[2]), math.sin(q[2])])
    p = frame.points_to_local(centre)
    worst = math.inf
    for ob in measured:
        c = np.asarray(ob.center) - p
        v = np.asarray(ob.velocity)
        vv = float(v @ v)
        tau = 0.0 if vv == 0.0 else float(np.clip(-(c @ v) / vv, 0.0, span))
        worst = min(worst, float(np.hypot(*(c + v * tau))) - (vehicle.radius + ob.radius))
    return worst


def plan_clearance(plan: LegPlan, alpha: float, t0: float, t1: float, measured, vehicle):
    """Predicted clearance of a plan's guide point over ``[t0, t1]`` (201 samples) [m]."""
    tt = np.linspace(t0, t1, 201)
    xy = plan.states(tt, alpha, world=False)[:, :2]
    worst = math.inf
    for ob in measured:
        d = np.hypot(*(xy - ob.predict(tt - t0)).T) - (vehicle.radius + ob.radius)
        worst = min(worst, float(np.min(d)))
    return worst


def clearance(traj, obstacles: Sequence[Obstacle], vehicle: Vehicle) -> list[float]:
    """True clearance ``min_t |O(t) - O_i(t)| - (r0 + r_i)`` of the executed ``traj`` [m], per
    obstacle (its true path, at the executed sample times)."""
    t = traj["t"]
    xy = np.stack([traj["x"], traj["y"]], axis=1)
    out = []
    for ob in obstacles:
        d = np.hypot(*(xy - ob.position(t)).T)
        out.append(float(np.min(d)) - (vehicle.radius + ob.radius))
    return out
