"""The kinematic rows of a plan: steering angle, steering rate and heading samples (cached grids).

A plan's steering angle, steering rate and heading are functions of the first three
derivatives of the path ``F`` at fixed fractions ``s`` of the remaining leg; each derivative is
linear in the free coefficients, ``F^(j)(s) = base_j(s) + dirs_j(s) @ alpha``. This module holds
the sample grids and the derivative matrices that turn a family's coefficients into those
linear pieces (functions of the sample count and ``p`` only, cached and read-only), and the
closed forms the problem evaluates on them:

* **steering angle** at ``n_steer`` interior abscissae (``s = 0`` and ``1`` excluded: there
  ``F''`` is fixed by the boundary data): ``|F''| <= k (1 + F'^2)^(3/2)``,
  ``k = tan(phi_lim) / l`` (:func:`steer_grid`, :func:`steer_limits`);
* **steering rate** at ``n_steer + 2`` abscissae *including both leg ends* (``F'''`` at
  ``s = 0, 1`` depends on ``alpha``): ``|u2| <= r`` with
  ``u2 = l v1 [F3 (1 + F1^2) - 3 F1 F2^2] sqrt(1 + F1^2) / [(1 + F1^2)^3 + l^2 F2^2]``
  (:func:`coverage_opt.motion.vehicle.steer_rate`; :func:`rate_grid`);
* **heading** (chart guard) at the steering samples: ``|F'| <= tan(max_heading)``.

For ``p = 1`` the steering grid is exactly the one the problem builder has always used (the
same matrices, so the same bits); the direction matrices for ``p > 1`` are the derivatives of
``s^k s^3 (s - 1)^3`` at the same abscissae.
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.motion.chained import PolynomialFamily
from coverage_opt.types import FloatArray

__all__ = [
    "STEER_TAPER",
    "steer_grid",
    "steer_limits",
    "steer_directions",
    "rate_grid",
]

STEER_TAPER = 0.05
"""Fraction of the remaining leg (in ``s``) over which the steering guard grows from 0."""


def _frozen(arr: ArrayLike) -> FloatArray:
    out = np.ascontiguousarray(arr, dtype=float)
    out.flags.writeable = False
    return out


def _power_derivatives(s: FloatArray, degree: int, order: int) -> FloatArray:
    """``d^order/ds^order s^j`` at ``s`` for ``j = 0..degree``, shape ``(len(s), degree + 1)``."""
    powers = np.arange(degree + 1)
    fall = np.ones(degree + 1)
    for i in range(order):
        fall = fall * (powers - i)
    return fall * s[:, None] ** np.maximum(powers - order, 0)


@functools.lru_cache(maxsize=32)
def steer_grid(n_steer: int) -> tuple[FloatArray, ...]:
    """Interior abscissae and the derivative-evaluation matrices for ``n_steer`` samples.

    Returns ``(s, m1, m2, dir1, dir2, taper)``: ``m1 @ base`` and ``m2 @ base`` are the first
    and second s-derivatives of a 7-coefficient polynomial at ``s``, ``dir1``/``dir2`` those of
    ``s^3 (s - 1)^3``, ``taper = min(1, s / STEER_TAPER)``.
    """
    s = np.linspace(0.0, 1.0, n_steer + 2)[1:-1]
    powers = np.arange(7)
    # d/ds s^j = j s^(j-1); d2/ds2 s^j = j (j-1) s^(j-2)
    m1 = powers * s[:, None] ** np.maximum(powers - 1, 0)
    m2 = powers * (powers - 1) * s[:, None] ** np.maximum(powers - 2, 0)
    direction = np.array([0.0, 0.0, 0.0, -1.0, 3.0, -3.0, 1.0])  # s^3 (s - 1)^3
    taper = np.minimum(1.0, s / STEER_TAPER)
    return tuple(_frozen(a) for a in (s, m1, m2, m1 @ direction, m2 @ direction, taper))


@functools.lru_cache(maxsize=32)
def steer_limits(
    n_steer: int, max_steer: float, steer_margin: float, wheelbase: float
) -> tuple[FloatArray, FloatArray]:
    """Tightened limit ``phi_lim(s)`` [rad] and ``k = tan(phi_lim) / l`` [1/m] per sample.

    ``phi_lim(s) = phi_max - steer_margin * min(1, s / STEER_TAPER)``. A function of the shape
    and the vehicle only: cached (read-only arrays).
    """
    taper = steer_grid(n_steer)[5]
    phi_limit = max_steer - steer_margin * taper
    return _frozen(phi_limit), _frozen(np.tan(phi_limit) / wheelbase)


@functools.lru_cache(maxsize=32)
def steer_directions(n_steer: int, p: int) -> tuple[FloatArray, FloatArray]:
    """First and second s-derivatives of the ``p`` directions at the steering samples,
    shape ``(n_steer, p)`` each."""
    s = steer_grid(n_steer)[0]
    dirs = PolynomialFamily.from_boundary([0, 0, 0, 0], [1, 0, 0, 0], p).directions
    deg = dirs.shape[1] - 1
    return tuple(  # type: ignore[return-value]
        _frozen(_power_derivatives(s, deg, k) @ dirs.T) for k in (1, 2)
    )


@functools.lru_cache(maxsize=32)
def rate_grid(n_rate: int, p: int) -> tuple[FloatArray, ...]:
    """Steering-rate abscissae ``s = linspace(0, 1, n_rate)`` (both leg ends included) and
    the matrices of the first three s-derivatives, stacked.

    Returns ``(s, mats, dirs, powers)``: ``mats @ base`` (``mats`` of shape ``(3, n_rate, 7)``)
    are the first three s-derivatives of a 7-coefficient base polynomial at ``s``, ``dirs``
    (shape ``(3, n_rate)`` for ``p = 1``, ``(3, n_rate, p)`` otherwise) those of the
    directions, ``powers`` (shape ``(3, 1)``) the derivative orders (the z1-derivatives are the
    s-derivatives over ``D^order``).
    """
    s = np.linspace(0.0, 1.0, n_rate)
    dirs = PolynomialFamily.from_boundary([0, 0, 0, 0], [1, 0, 0, 0], p).directions
    deg = dirs.shape[1] - 1
    mats = np.stack([_power_derivatives(s, 6, k) for k in (1, 2, 3)])
    dmat = np.stack([_power_derivatives(s, deg, k) @ dirs.T for k in (1, 2, 3)])
    if p == 1:
        dmat = dmat[..., 0]
    return _frozen(s), _frozen(mats), _frozen(dmat), _frozen(np.array([[1.0], [2.0], [3.0]]))
