"""Shared pieces of the patrol stage, below every other patrol module.

The leg kinds (:data:`LEG_STEP`, :data:`LEG_JUMP`, :data:`LEG_RETURN`) and the largest
admissible turn (:data:`MAX_TURN`) that the walk (:mod:`~coverage_opt.patrol.walk`,
:mod:`~coverage_opt.patrol.jumps`) and the path (:mod:`~coverage_opt.patrol.path`) share, the
:data:`PatrolMode` literal, angle wrapping (:func:`wrap` for floats, :func:`wrap_arr` for
arrays), the check of a centre array (:func:`check_centres`) and :func:`frozen` (arrays made
read-only). It imports no other module of the stage.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError
from coverage_opt.types import FloatArray

__all__ = [
    "PatrolMode",
    "MAX_TURN",
    "LEG_STEP",
    "LEG_JUMP",
    "LEG_RETURN",
    "wrap",
    "wrap_arr",
    "check_centres",
    "frozen",
]

PatrolMode = Literal["paper", "complete", "lanes"]
"""``"lanes"`` is planned by :mod:`coverage_opt.patrol.lanes` (not through a disk cover)."""

MAX_TURN = math.pi - 1e-6
"""Largest admissible turn [rad] between consecutive heading directions (a turn of pi is a
reversal, which no heading can serve: both legs would need ``|theta - leg| < pi/2``)."""

LEG_STEP = 0
"""Leg kind: a step of the greedy spiral (to an unvisited neighbour)."""
LEG_JUMP = 1
"""Leg kind: part of a jump path from a dead end to the nearest unvisited centre."""
LEG_RETURN = 2
"""Leg kind: part of the closing return to the start (``closed=True``)."""


def wrap(angle: float) -> float:
    """Wrap an angle [rad] into [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def wrap_arr(a: ArrayLike) -> FloatArray:
    return (np.asarray(a, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi


def check_centres(centers: ArrayLike) -> FloatArray:
    pts = np.asarray(centers, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InvalidParameterError(f"centers must have shape (N, 2), got {pts.shape}")
    if pts.shape[0] == 0:
        raise InvalidParameterError("centers is empty: a patrol needs at least one disk centre")
    if not np.all(np.isfinite(pts)):
        raise InvalidParameterError("centers contain non-finite coordinates")
    return pts


def frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a
