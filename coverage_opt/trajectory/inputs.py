"""What a plan is built from besides the boundary states: measured obstacles, a reference path.

* :class:`MeasuredObstacle`: an obstacle as the planner sees it at the planning instant (centre,
  velocity, radius in the leg frame), predicted at constant velocity (Assumption 3);
* :class:`ReferencePath`: a path ``z4 = R(z1)`` in the leg frame, the reference of the tracking
  objective (the re-planning loop's previous plan).

Both are re-exported by :mod:`coverage_opt.trajectory.problem`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.chained import PolynomialFamily, shift_polynomial
from coverage_opt.types import FloatArray

__all__ = ["MeasuredObstacle", "ReferencePath"]


def _frozen(arr: ArrayLike) -> FloatArray:
    out = np.ascontiguousarray(arr, dtype=float)
    out.flags.writeable = False
    return out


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


@dataclass(frozen=True, slots=True, eq=False)  # an array: compared by identity
class ReferencePath:
    """A path ``z4 = R(z1)`` in the leg frame, the reference of a tracking objective.

    ``R(z1) = sum_j coefficients[j] ((z1 - x0) / length)^j``: a plan's member in its own
    normalised abscissa (:meth:`from_member`), re-expressed in any other family's abscissa by
    :func:`~coverage_opt.motion.chained.shift_polynomial`.

    Attributes
    ----------
    x0 : float
        Origin of the normalised abscissa [m].
    length : float
        Its scale [m], non-zero.
    coefficients : numpy.ndarray
        Ascending coefficients [m].
    """

    x0: float
    length: float
    coefficients: FloatArray

    def __post_init__(self) -> None:
        c = _frozen(np.asarray(self.coefficients, dtype=float).reshape(-1))
        if not (
            math.isfinite(self.x0)
            and math.isfinite(self.length)
            and self.length != 0.0
            and c.size
            and np.all(np.isfinite(c))
        ):
            raise InvalidParameterError(
                "ReferencePath needs a finite x0, a finite non-zero length and finite "
                f"coefficients, got x0={self.x0!r}, length={self.length!r}, {c.tolist()!r}"
            )
        object.__setattr__(self, "x0", float(self.x0))
        object.__setattr__(self, "length", float(self.length))
        object.__setattr__(self, "coefficients", c)

    @classmethod
    def from_member(cls, family: PolynomialFamily, alpha: float | ArrayLike) -> ReferencePath:
        """The member ``alpha`` of ``family`` as a reference path."""
        return cls(family.x0, family.length, family.coefficients(alpha))

    def in_family(self, family: PolynomialFamily) -> FloatArray:
        """Coefficients of ``R`` in ``family``'s normalised abscissa."""
        return shift_polynomial(self.coefficients, self.x0, self.length, family.x0, family.length)
