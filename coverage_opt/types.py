"""Small value types and array aliases shared by several stages.

Stage-specific value types live beside the stage that produces them (``Region`` in
:mod:`coverage_opt.cover.region`, ``DiskCover`` in :mod:`coverage_opt.cover.disk_cover`, ...); this
module only
holds what more than one stage needs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["FloatArray", "IntArray", "Pose"]

FloatArray = NDArray[np.float64]
"""A float64 array; shapes are given in each docstring."""

IntArray = NDArray[np.int64]
"""An int64 array; shapes are given in each docstring."""


@dataclass(frozen=True, slots=True)
class Pose:
    """A planar pose of the robot's guide point.

    Parameters
    ----------
    x, y : float
        Guide-point position [m] (the point midway between the axles, centre of the body disk).
    theta : float
        Heading [rad], measured from the +x axis.
    """

    x: float
    y: float
    theta: float

    def __post_init__(self) -> None:
        for name in ("x", "y", "theta"):
            value = getattr(self, name)
            if not math.isfinite(value):
                from coverage_opt.errors import InvalidParameterError

                raise InvalidParameterError(f"Pose.{name} must be finite, got {value!r}")

    def as_array(self) -> FloatArray:
        """Return ``[x, y, theta]`` as a float array of shape (3,)."""
        return np.array([self.x, self.y, self.theta], dtype=float)
