"""The leg time law's slow-down for the steering rate (issue 13).

A chained-form leg is driven at a constant ``v1`` (``z1`` linear in time), and for a given path
the steering rate is proportional to it: ``u2 = v1 g(z1)`` (the corrected map (15); ``g``
depends only on the path). So a leg whose path needs more steering rate at the nominal speed
than the servo has is made drivable by driving it slower by exactly that ratio, as a car slows
for a tight turn; its path, and with it the steering angle and the coverage, is unchanged.
The patrol loop's time law (:func:`coverage_opt.sim.legs.leg_duration`) and the route's leg
evaluation (:func:`coverage_opt.motion.route_eval.evaluate_legs`) use the same factor.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.types import FloatArray

__all__ = ["RATE_FRACTION", "MAX_SLOWDOWN", "rate_slowdown"]

RATE_FRACTION = 0.9
"""A slowed leg's ``a6*`` member reaches this fraction of ``max_steer_rate`` at its peak: room
for the re-plans, which leave ``a6*`` to avoid obstacles and start from the executed state."""

MAX_SLOWDOWN = 8.0
"""No leg is driven slower than ``1 / MAX_SLOWDOWN`` of its nominal speed: beyond that the leg
stays over the limit (and the route search and the verifier treat it so)."""


def rate_slowdown(
    peak_rate: ArrayLike, max_steer_rate: float | None, fraction: float = RATE_FRACTION
) -> FloatArray:
    """Slow-down factor(s) ``>= 1`` of the leg duration for a peak ``|u2|`` at nominal speed.

    Parameters
    ----------
    peak_rate : array_like
        Peak ``|u2|`` of each leg's path at the nominal speed [rad/s].
    max_steer_rate : float or None
        The vehicle's limit [rad/s]; ``None`` or ``inf``: no slow-down.
    fraction : float
        The slowed peak as a fraction of the limit (default :data:`RATE_FRACTION`).

    Returns
    -------
    numpy.ndarray
        ``clip(peak / (fraction max_steer_rate), 1, MAX_SLOWDOWN)`` (1 where the peak is not
        finite).

    Examples
    --------
    >>> rate_slowdown([0.5, 2.7, 100.0], 1.5).tolist()
    [1.0, 2.0, 8.0]
    """
    peak = np.asarray(peak_rate, dtype=float)
    if max_steer_rate is None or not math.isfinite(max_steer_rate):
        return np.ones_like(peak)
    ratio = peak / (fraction * float(max_steer_rate))
    return np.where(np.isfinite(ratio), np.clip(ratio, 1.0, MAX_SLOWDOWN), 1.0)
