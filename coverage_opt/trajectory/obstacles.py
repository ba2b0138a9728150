"""Moving obstacles: disks whose centres move with piecewise-constant velocity (Assumption 4).

An :class:`Obstacle` is plain data: its centre at ``t = 0``, its radius, its initial velocity and
a schedule of velocity changes ``(t, vx, vy)``. The *true* motion follows the schedule; a planner
only sees the current position and velocity (:meth:`Obstacle.measure`) and predicts with that
velocity held constant (:meth:`Obstacle.predict`), as in the seed paper.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError
from coverage_opt.types import FloatArray
from coverage_opt.validate import nonnegative

__all__ = ["Obstacle"]


def _pair(name: str, value: Sequence[float]) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in value)
    except (TypeError, ValueError) as exc:
        msg = f"Obstacle.{name} must be a pair [x, y], got {value!r}"
        raise InvalidParameterError(msg) from exc
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InvalidParameterError(f"Obstacle.{name} must be finite, got {value!r}")
    return x, y


@dataclass(frozen=True, slots=True)
class Obstacle:
    """A disk obstacle with piecewise-constant velocity.

    Parameters
    ----------
    center : (float, float)
        Centre at ``t = 0`` [m].
    radius : float
        Radius ``r_i`` [m], ``>= 0``.
    velocity : (float, float)
        Velocity from ``t = 0`` until the first scheduled change [m/s].
    schedule : sequence of (t, vx, vy)
        Velocity changes: from time ``t`` [s] (strictly increasing, ``> 0``) the velocity is
        ``(vx, vy)`` [m/s].

    Examples
    --------
    >>> ob = Obstacle((0.0, 0.0), 0.5, (1.0, 0.0), schedule=((2.0, 0.0, 1.0),))
    >>> ob.position(3.0).tolist()
    [2.0, 1.0]
    >>> ob.predict(1.0, 2.0).tolist()  # seen at t = 1 s, predicted 2 s ahead
    [3.0, 0.0]
    """

    center: tuple[float, float]
    radius: float
    velocity: tuple[float, float] = (0.0, 0.0)
    schedule: tuple[tuple[float, float, float], ...] = ()
    _times: FloatArray = field(init=False, repr=False, compare=False)
    _vels: FloatArray = field(init=False, repr=False, compare=False)
    _starts: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _pair("center", self.center))
        object.__setattr__(self, "velocity", _pair("velocity", self.velocity))
        r = nonnegative(self.radius, "Obstacle.radius", unit="m")
        object.__setattr__(self, "radius", r)
        sched: list[tuple[float, float, float]] = []
        last = 0.0
        try:
            entries = list(self.schedule)
        except TypeError as exc:
            raise InvalidParameterError(
                f"Obstacle.schedule must be a sequence of [t, vx, vy], got {self.schedule!r}"
            ) from exc
        for entry in entries:
            try:
                t, vx, vy = (float(v) for v in entry)
            except (TypeError, ValueError) as exc:
                raise InvalidParameterError(
                    f"Obstacle.schedule entries must be [t, vx, vy], got {entry!r}"
                ) from exc
            if not all(math.isfinite(v) for v in (t, vx, vy)):
                raise InvalidParameterError(f"Obstacle.schedule entry must be finite: {entry!r}")
            if t <= last:
                raise InvalidParameterError(
                    f"Obstacle.schedule times must be > 0 and strictly increasing, got {t!r} "
                    f"after {last!r}"
                )
            sched.append((t, vx, vy))
            last = t
        object.__setattr__(self, "schedule", tuple(sched))
        times = np.array([0.0] + [s[0] for s in sched])
        vels = np.array([self.velocity] + [(s[1], s[2]) for s in sched], dtype=float)
        starts = np.empty_like(vels)
        starts[0] = self.center
        for j in range(1, len(times)):
            starts[j] = starts[j - 1] + vels[j - 1] * (times[j] - times[j - 1])
        for arr in (times, vels, starts):
            arr.flags.writeable = False
        object.__setattr__(self, "_times", times)
        object.__setattr__(self, "_vels", vels)
        object.__setattr__(self, "_starts", starts)

    def _piece(self, t: FloatArray) -> np.ndarray:
        return np.maximum(np.searchsorted(self._times, t, side="right") - 1, 0)

    def position(self, t: ArrayLike) -> FloatArray:
        """True centre at time(s) ``t`` [s]; shape ``t.shape + (2,)`` [m]."""
        t = np.asarray(t, dtype=float)
        j = self._piece(t)
        return self._starts[j] + self._vels[j] * (t - self._times[j])[..., None]

    def velocity_at(self, t: ArrayLike) -> FloatArray:
        """True velocity at time(s) ``t`` (right-continuous); shape ``t.shape + (2,)`` [m/s]."""
        t = np.asarray(t, dtype=float)
        return self._vels[self._piece(t)]

    def measure(self, t: float) -> tuple[FloatArray, FloatArray]:
        """What a sensor reports at time ``t``: (centre [m], velocity [m/s])."""
        return self.position(t), self.velocity_at(t)

    def predict(self, t_now: float, tau: ArrayLike) -> FloatArray:
        """Constant-velocity prediction ``tau`` seconds after a measurement at ``t_now``."""
        p, v = self.measure(t_now)
        tau = np.asarray(tau, dtype=float)
        return p + v * tau[..., None]

    @property
    def change_times(self) -> FloatArray:
        """Times of the scheduled velocity changes [s]."""
        return self._times[1:]
