"""The leg frame of one leg: :class:`LegFrame`, :func:`wrap_angle` and the chart check.

A leg joins two guide-point poses A and B (seed Sec. III-C). It is planned in a **leg frame**
(:class:`LegFrame`) whose origin is A's rear-axle point and whose x axis points at B's rear-axle
point, so ``z1`` increases along the leg from ``0`` to ``D`` (the rear-axle distance) and the
polynomial coefficients stay O(1) (ERRATA: raw powers of world coordinates are ill-conditioned).
A pose can be planned in the frame only while its heading lies within ``(-pi/2, pi/2)`` of the
leg direction, the chart of the chained form (``z3 = tan theta``): :func:`require_chart` and
:meth:`LegFrame.check_heading` raise otherwise, naming the pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError, SingularityError
from coverage_opt.motion.vehicle import guide_to_rear
from coverage_opt.types import FloatArray, Pose
from coverage_opt.validate import finite, finite_array, positive

__all__ = [
    "LegFrame",
    "wrap_angle",
    "require_chart",
]

_HALF_PI = 0.5 * math.pi


def wrap_angle(angle: ArrayLike) -> FloatArray:
    """Wrap angles to ``[-pi, pi]`` [rad].

    Examples
    --------
    >>> float(wrap_angle(3 * math.pi / 2))
    -1.5707963267948966
    """
    a = np.asarray(angle, dtype=float)
    return np.asarray(np.remainder(a + math.pi, 2.0 * math.pi) - math.pi, dtype=float)


def require_chart(rel: float, which: str, what: str, reference: str) -> None:
    """Raise unless the relative heading ``rel`` lies in ``(-pi/2, pi/2)``."""
    if abs(rel) >= _HALF_PI:
        excess = abs(rel) - _HALF_PI
        raise SingularityError(
            f"{which} pose {what} {rel:+.6g} rad ({math.degrees(rel):+.4g} deg) from {reference};"
            f" it must lie within (-pi/2, pi/2) of it, and exceeds that by {excess:.4g} rad "
            f"({math.degrees(excess):.4g} deg)"
        )


# ====================================================================== leg frame
@dataclass(frozen=True, slots=True)
class LegFrame:
    """Local frame of one leg: origin at A's rear axle, x axis towards B's rear axle.

    Build it with :meth:`from_poses`. World and local coordinates are related by
    ``world = origin + R(angle) local``.

    Attributes
    ----------
    origin : (float, float)
        World position of the start pose's rear-axle point [m].
    angle : float
        Leg direction ``psi`` in the world frame, in ``[-pi, pi]`` [rad].
    length : float
        Distance ``D`` between the rear-axle points of the two poses [m], ``> 0``; the goal's
        ``z1`` in this frame.

    Examples
    --------
    >>> fr = LegFrame.from_poses(Pose(0.5, 0.0, 0.0), Pose(4.5, 3.0, 0.0), wheelbase=1.0)
    >>> fr.origin, round(fr.angle, 6), round(fr.length, 12)
    ((0.0, 0.0), 0.643501, 5.0)
    >>> fr.points_to_local([4.5, 3.0]).round(12).tolist()  # the goal's guide point
    [5.4, -0.3]
    """

    origin: tuple[float, float]
    angle: float
    length: float

    def __post_init__(self) -> None:
        ox, oy = (finite(v, "LegFrame.origin", unit="m") for v in self.origin)
        object.__setattr__(self, "origin", (ox, oy))
        object.__setattr__(self, "angle", finite(self.angle, "LegFrame.angle", unit="rad"))
        object.__setattr__(self, "length", positive(self.length, "LegFrame.length", unit="m"))

    @classmethod
    def from_poses(cls, start: Pose, goal: Pose, wheelbase: float) -> LegFrame:
        """Frame of the leg from ``start`` to ``goal`` (guide-point poses).

        Parameters
        ----------
        start, goal : Pose
            World guide-point poses A and B.
        wheelbase : float
            ``l`` [m]; the rear axle is ``l/2`` behind the guide point.

        Raises
        ------
        InvalidParameterError
            If the rear-axle points coincide (zero-length leg).
        SingularityError
            If a pose's heading is not within ``(-pi/2, pi/2)`` of the leg direction: the chained
            form (``z3 = tan theta``) cannot represent it. The message names the pose.
        """
        ax, ay = guide_to_rear(start.x, start.y, start.theta, wheelbase)
        bx, by = guide_to_rear(goal.x, goal.y, goal.theta, wheelbase)
        dx, dy = float(bx - ax), float(by - ay)
        length = math.hypot(dx, dy)
        scale = max(1.0, abs(float(ax)), abs(float(ay)), abs(float(bx)), abs(float(by)))
        if length <= 1e-9 * scale:
            raise InvalidParameterError(
                "zero-length leg: the rear-axle points of the start pose "
                f"({start.x:g}, {start.y:g}, {start.theta:g}) and the goal pose "
                f"({goal.x:g}, {goal.y:g}, {goal.theta:g}) coincide "
                f"(distance {length:.3g} m); a leg needs z1 to change"
            )
        frame = cls(origin=(float(ax), float(ay)), angle=math.atan2(dy, dx), length=length)
        frame.check_heading(start.theta, "start")
        frame.check_heading(goal.theta, "goal")
        return frame

    # ------------------------------------------------------------------ headings
    def heading_to_local(self, theta: ArrayLike) -> FloatArray:
        """World heading to the local heading, wrapped to ``[-pi, pi]`` [rad]."""
        return wrap_angle(np.asarray(theta, dtype=float) - self.angle)

    def heading_to_world(self, theta: ArrayLike) -> FloatArray:
        """Local heading to the world heading ``theta + psi`` (not wrapped, so continuous) [rad]."""
        return np.asarray(theta, dtype=float) + self.angle

    def check_heading(self, theta: float, which: str) -> float:
        """Return the local heading of a world heading, or raise if it is outside the chart.

        Parameters
        ----------
        theta : float
            World heading [rad].
        which : str
            Name of the pose for the message (``"start"``, ``"goal"``, ``"current"``).

        Raises
        ------
        SingularityError
            If ``|theta - psi|`` (wrapped) is not below ``pi/2``.
        """
        rel = float(self.heading_to_local(theta))
        require_chart(
            rel,
            which,
            f"heading {float(theta):.6g} rad is",
            f"the leg direction {self.angle:.6g} rad",
        )
        return rel

    # ------------------------------------------------------------------ points, vectors
    def _rot(self) -> tuple[float, float]:
        return math.cos(self.angle), math.sin(self.angle)

    def vectors_to_local(self, v: ArrayLike) -> FloatArray:
        """Rotate world vectors (velocities) ``(..., 2)`` into the leg frame."""
        v = finite_array(v, "vectors", last=2)
        c, s = self._rot()
        return np.stack([c * v[..., 0] + s * v[..., 1], -s * v[..., 0] + c * v[..., 1]], axis=-1)

    def vectors_to_world(self, v: ArrayLike) -> FloatArray:
        """Rotate leg-frame vectors (velocities) ``(..., 2)`` into the world frame."""
        v = finite_array(v, "vectors", last=2)
        c, s = self._rot()
        return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)

    def points_to_local(self, p: ArrayLike) -> FloatArray:
        """World points ``(..., 2)`` [m] to leg-frame points [m]."""
        p = finite_array(p, "points", last=2)
        return self.vectors_to_local(p - np.asarray(self.origin))

    def points_to_world(self, p: ArrayLike) -> FloatArray:
        """Leg-frame points ``(..., 2)`` [m] to world points [m]."""
        return self.vectors_to_world(p) + np.asarray(self.origin)

    # ------------------------------------------------------------------ poses, states
    def pose_to_local(self, pose: Pose) -> Pose:
        """World pose to leg-frame pose (heading wrapped to ``[-pi, pi]``)."""
        x, y = self.points_to_local([pose.x, pose.y])
        return Pose(float(x), float(y), float(self.heading_to_local(pose.theta)))

    def pose_to_world(self, pose: Pose) -> Pose:
        """Leg-frame pose to world pose (heading ``theta + psi``, not wrapped)."""
        x, y = self.points_to_world([pose.x, pose.y])
        return Pose(float(x), float(y), float(self.heading_to_world(pose.theta)))

    def states_to_local(self, q: ArrayLike) -> FloatArray:
        """World states ``(..., 4) = (x, y, theta, phi)`` to leg-frame states (phi unchanged)."""
        q = finite_array(q, "states", last=4)
        xy = self.points_to_local(q[..., :2])
        return np.concatenate(
            [xy, self.heading_to_local(q[..., 2])[..., None], q[..., 3:4]], axis=-1
        )

    def states_to_world(self, q: ArrayLike) -> FloatArray:
        """Leg-frame states ``(..., 4)`` to world states (heading not wrapped, phi unchanged)."""
        q = finite_array(q, "states", last=4)
        xy = self.points_to_world(q[..., :2])
        return np.concatenate(
            [xy, self.heading_to_world(q[..., 2])[..., None], q[..., 3:4]], axis=-1
        )
