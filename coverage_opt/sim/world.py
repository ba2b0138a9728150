"""The dynamic, uncertain world of the closed-loop simulation: random movers and the sensor.

* :func:`random_obstacles` draws disk obstacles whose velocities are piecewise constant and change
  at random times (a Poisson process of the given mean interval), from an explicit
  :class:`numpy.random.Generator`. They start anywhere in the region's bounding box expanded by a
  margin, so they enter and leave the region; an obstacle that has wandered out of that box turns
  back towards a random point of it at its next velocity change.
* :class:`Sensor` implements the seed's Assumption 3: the robot knows an obstacle only while the
  obstacle's centre is within the sensing radius ``R_m`` of the guide point; what it knows is
  the current centre and velocity, optionally with Gaussian measurement noise.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from coverage_opt.errors import InvalidParameterError
from coverage_opt.trajectory.obstacles import Obstacle
from coverage_opt.types import FloatArray
from coverage_opt.validate import integer_at_least, nonnegative, positive

__all__ = ["RandomObstacleSpec", "random_obstacles", "Sensor", "Measurement"]


def _range(name: str, value: Sequence[float], lower: float = 0.0) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(f"{name} must be a pair [min, max], got {value!r}") from exc
    if not (math.isfinite(lo) and math.isfinite(hi) and lower <= lo <= hi):
        raise InvalidParameterError(f"{name} must satisfy {lower:g} <= min <= max, got {value!r}")
    return lo, hi


@dataclass(frozen=True, slots=True)
class RandomObstacleSpec:
    """Parameters of :func:`random_obstacles` (the ``[obstacles.random]`` scenario table).

    Attributes
    ----------
    count : int
        Number of obstacles.
    radius : (float, float)
        Radius range ``[min, max]`` [m] (uniform).
    speed : (float, float)
        Speed range ``[min, max]`` [m/s] (uniform); direction uniform.
    mean_change : float
        Mean time between velocity changes [s] (exponential gaps); ``inf`` = never.
    margin : float
        How far beyond the region's bounding box obstacles may start and roam [m].
    clear_start : float
        Least distance between an obstacle's surface and the robot's start point at ``t = 0``
        [m] (so the run does not start in collision).
    """

    count: int
    radius: tuple[float, float] = (0.3, 0.8)
    speed: tuple[float, float] = (0.0, 0.5)
    mean_change: float = 10.0
    margin: float = 5.0
    clear_start: float = 2.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "count", integer_at_least(self.count, "count", 0))
        object.__setattr__(self, "radius", _range("radius", self.radius))
        object.__setattr__(self, "speed", _range("speed", self.speed))
        mc = positive(self.mean_change, "mean_change", unit="s", allow_inf=True)
        object.__setattr__(self, "mean_change", mc)
        for name in ("margin", "clear_start"):
            object.__setattr__(self, name, nonnegative(getattr(self, name), name, unit="m"))


def _direction(rng: np.random.Generator) -> FloatArray:
    a = rng.uniform(0.0, 2.0 * math.pi)
    return np.array([math.cos(a), math.sin(a)])


def random_obstacles(
    spec: RandomObstacleSpec,
    bounds: tuple[float, float, float, float],
    horizon: float,
    rng: np.random.Generator,
    start: tuple[float, float] | None = None,
) -> tuple[Obstacle, ...]:
    """Draw ``spec.count`` obstacles with random piecewise-constant velocity schedules.

    Parameters
    ----------
    spec : RandomObstacleSpec
    bounds : (minx, miny, maxx, maxy)
        The region's bounding box [m].
    horizon : float
        Velocity changes are drawn up to this time [s]; the last velocity holds afterwards.
    rng : numpy.random.Generator
        The only source of randomness.
    start : (float, float), optional
        The robot's start point, kept ``spec.clear_start`` away from every obstacle at ``t = 0``.

    Returns
    -------
    tuple of Obstacle

    Examples
    --------
    >>> spec = RandomObstacleSpec(count=3, mean_change=5.0)
    >>> a = random_obstacles(spec, (0, 0, 10, 10), 60.0, np.random.default_rng(1))
    >>> b = random_obstacles(spec, (0, 0, 10, 10), 60.0, np.random.default_rng(1))
    >>> a == b, len(a)
    (True, 3)
    """
    if not isinstance(rng, np.random.Generator):
        raise InvalidParameterError(f"rng must be a numpy.random.Generator, got {type(rng)!r}")
    minx, miny, maxx, maxy = (float(v) for v in bounds)
    if not (maxx > minx and maxy > miny):
        raise InvalidParameterError(f"bounds must be (minx, miny, maxx, maxy), got {bounds!r}")
    horizon = nonnegative(horizon, "horizon", unit="s")
    m = spec.margin
    lo = np.array([minx - m, miny - m])
    hi = np.array([maxx + m, maxy + m])
    out: list[Obstacle] = []
    for i in range(spec.count):
        radius = float(rng.uniform(*spec.radius))
        for _ in range(1000):
            center = rng.uniform(lo, hi)
            if start is None or np.hypot(*(center - start)) - radius >= spec.clear_start:
                break
        else:
            raise InvalidParameterError(
                f"cannot place obstacle {i} at least clear_start = {spec.clear_start} m from the "
                "start: enlarge the margin or reduce clear_start"
            )
        vel = float(rng.uniform(*spec.speed)) * _direction(rng)
        schedule: list[tuple[float, float, float]] = []
        if math.isfinite(spec.mean_change):
            t, pos, v = 0.0, center.copy(), vel.copy()
            while True:
                gap = float(rng.exponential(spec.mean_change))
                if t + gap > horizon:
                    break
                pos = pos + v * gap
                t += gap
                speed = float(rng.uniform(*spec.speed))
                if np.any(pos < lo) or np.any(pos > hi):
                    target = rng.uniform(lo, hi)
                    d = target - pos
                    v = speed * d / max(float(np.hypot(*d)), 1e-12)
                else:
                    v = speed * _direction(rng)
                schedule.append((t, float(v[0]), float(v[1])))
        out.append(
            Obstacle(
                center=(float(center[0]), float(center[1])),
                radius=radius,
                velocity=(float(vel[0]), float(vel[1])),
                schedule=tuple(schedule),
            )
        )
    return tuple(out)


@dataclass(frozen=True, slots=True)
class Measurement:
    """What the sensor reports about one obstacle at one instant.

    Attributes
    ----------
    index : int
        Index of the obstacle in the world's list.
    center : (float, float)
        Measured centre [m].
    velocity : (float, float)
        Measured velocity [m/s].
    radius : float
        Radius [m] (known exactly).
    """

    index: int
    center: tuple[float, float]
    velocity: tuple[float, float]
    radius: float


@dataclass(frozen=True, slots=True)
class Sensor:
    """Range-limited sensor with optional Gaussian noise (Assumption 3).

    Attributes
    ----------
    radius : float
        Sensing radius ``R_m`` [m] (``inf`` = omniscient): an obstacle is seen while its centre
        is within ``R_m`` of the guide point.
    position_noise : float
        Standard deviation of the position error, per axis [m].
    velocity_noise : float
        Standard deviation of the velocity error, per axis [m/s].
    """

    radius: float
    position_noise: float = 0.0
    velocity_noise: float = 0.0

    def __post_init__(self) -> None:
        r = positive(self.radius, "sensing radius", unit="m", allow_inf=True)
        object.__setattr__(self, "radius", r)
        for name, unit in (("position_noise", "m"), ("velocity_noise", "m/s")):
            object.__setattr__(self, name, nonnegative(getattr(self, name), name, unit=unit))

    def visible(self, t: float, xy: Sequence[float], obstacles: Sequence[Obstacle]) -> list[int]:
        """Indices of the obstacles within range at time ``t`` of a guide point at ``xy``."""
        if not obstacles:
            return []
        centers = np.array([ob.position(t) for ob in obstacles])
        d = np.hypot(centers[:, 0] - xy[0], centers[:, 1] - xy[1])
        return [int(i) for i in np.flatnonzero(d <= self.radius)]

    def measure(
        self,
        t: float,
        xy: Sequence[float],
        obstacles: Sequence[Obstacle],
        rng: np.random.Generator | None = None,
    ) -> list[Measurement]:
        """Measurements of the visible obstacles; noise needs ``rng`` when it is non-zero.

        Examples
        --------
        >>> obs = [Obstacle((3.0, 0.0), 0.5, (1.0, 0.0)), Obstacle((30.0, 0.0), 0.5)]
        >>> [m.index for m in Sensor(10.0).measure(0.0, (0.0, 0.0), obs)]
        [0]
        """
        noisy = self.position_noise > 0.0 or self.velocity_noise > 0.0
        if noisy and rng is None:
            raise InvalidParameterError("a noisy sensor needs a numpy.random.Generator")
        out = []
        for i in self.visible(t, xy, obstacles):
            p, v = obstacles[i].measure(t)
            p, v = np.asarray(p, dtype=float), np.asarray(v, dtype=float)
            if noisy:
                assert rng is not None
                p = p + rng.normal(0.0, self.position_noise, 2) if self.position_noise else p
                v = v + rng.normal(0.0, self.velocity_noise, 2) if self.velocity_noise else v
            out.append(
                Measurement(
                    index=i,
                    center=(float(p[0]), float(p[1])),
                    velocity=(float(v[0]), float(v[1])),
                    radius=obstacles[i].radius,
                )
            )
        return out
