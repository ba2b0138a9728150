"""Shortest-path distances of a car with a minimum turning radius, through OMPL.

The *Dubins* distance is the length of the shortest path between two poses (x, y, heading) of
a point that moves forward only, with curvature at most ``1 / r``; the *Reeds--Shepp* distance
allows reversing as well (so it is never longer). Both are computed by OMPL's
``DubinsStateSpace`` / ``ReedsSheppStateSpace`` (the ``ompl`` wheel on PyPI, installed with the
``bench`` extra: ``pip install 'coverage-opt[bench]'``); the module imports OMPL lazily and raises
:class:`~coverage_opt.errors.SolverUnavailableError` with the install command if it is missing.

Like with like
--------------
The Dubins model is the **rear-axle midpoint** of a car-like robot: it moves along its heading
and turns with radius ``l / tan(phi)``, so with the steering limit ``phi_max`` its minimum turning
radius is ``r = l / tan(phi_max)`` (:attr:`coverage_opt.motion.vehicle.Vehicle.min_turning_radius`).
The guide point midway between the axles does *not* obey that model (it slips sideways by
``(l/2) thetadot`` and turns on the larger radius ``sqrt(r^2 + (l/2)^2)``). So a leg's executed
length must be measured on the rear-axle curve and compared with the Dubins distance between the
leg's rear-axle poses: convert guide-point poses with :func:`rear_axle_pose` first.
:func:`leg_ratios` does both for one executed leg (the limits and solvers suites use it).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Literal, cast

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError, SolverUnavailableError
from coverage_opt.types import FloatArray, Pose
from coverage_opt.validate import positive

__all__ = [
    "ompl_available",
    "dubins_distance",
    "reeds_shepp_distance",
    "car_distances",
    "rear_axle_pose",
    "path_length",
    "leg_ratios",
]

Kind = Literal["dubins", "reeds_shepp"]

_INSTALL = "pip install 'coverage-opt[bench]'  (or: pip install ompl)"


def ompl_available() -> bool:
    """True if OMPL's Python bindings (``ompl.base``) can be imported."""
    try:
        _import_ompl_base()
    except SolverUnavailableError:
        return False
    return True


def _import_ompl_base() -> Any:
    try:
        from ompl import base as ob
    except ImportError as exc:
        raise SolverUnavailableError(
            f"the Dubins/Reeds-Shepp distances need OMPL's Python bindings, which are not "
            f"installed ({exc}); install them with: {_INSTALL}"
        ) from exc
    return ob


def _poses(poses: ArrayLike | Sequence[Pose] | Pose, what: str) -> FloatArray:
    arr: FloatArray
    if isinstance(poses, Pose):
        arr = poses.as_array()[None, :]
    else:
        items: Any = poses if isinstance(poses, np.ndarray) else list(cast(Any, poses))
        if len(items) and isinstance(items[0], Pose):
            arr = np.array([p.as_array() for p in items], dtype=np.float64)
        else:
            arr = np.asarray(items, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise InvalidParameterError(
            f"{what} must be poses (x, y, theta): shape (3,) or (n, 3), got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise InvalidParameterError(f"{what} must be finite, got {arr.tolist()}")
    return arr


def car_distances(
    starts: ArrayLike | Sequence[Pose] | Pose,
    goals: ArrayLike | Sequence[Pose] | Pose,
    turning_radius: float,
    kind: Kind = "dubins",
) -> FloatArray:
    """Dubins or Reeds--Shepp distances between pairs of poses [m].

    Parameters
    ----------
    starts, goals : array_like, shape (n, 3), or sequences of Pose
        Rear-axle poses ``(x [m], y [m], theta [rad])`` (see the module docstring).
    turning_radius : float
        Minimum turning radius ``r`` [m] (``l / tan(phi_max)`` for the car).
    kind : {"dubins", "reeds_shepp"}
        Forward-only (Dubins) or forward and reverse (Reeds--Shepp).

    Returns
    -------
    numpy.ndarray, shape (n,)
        Shortest-path lengths [m].

    Raises
    ------
    InvalidParameterError
        Bad poses (shape, non-finite, unequal counts), radius or kind.
    SolverUnavailableError
        OMPL is not installed.
    """
    r = positive(turning_radius, "turning_radius", unit="m")
    a = _poses(starts, "starts")
    b = _poses(goals, "goals")
    if a.shape != b.shape:
        raise InvalidParameterError(
            f"starts and goals must pair up: {a.shape[0]} starts, {b.shape[0]} goals"
        )
    if kind not in ("dubins", "reeds_shepp"):
        raise InvalidParameterError(f"kind must be 'dubins' or 'reeds_shepp', got {kind!r}")
    ob = _import_ompl_base()
    space = (
        ob.DubinsStateSpace(turningRadius=r)
        if kind == "dubins"
        else ob.ReedsSheppStateSpace(turningRadius=r)
    )
    s0, s1 = space.allocState(), space.allocState()
    out = np.empty(a.shape[0])
    for i, (p, q) in enumerate(zip(a, b, strict=True)):
        s0.setX(p[0])
        s0.setY(p[1])
        s0.setYaw(math.remainder(p[2], 2.0 * math.pi))
        s1.setX(q[0])
        s1.setY(q[1])
        s1.setYaw(math.remainder(q[2], 2.0 * math.pi))
        out[i] = space.distance(s0, s1)
    return out


def dubins_distance(
    start: ArrayLike | Pose, goal: ArrayLike | Pose, turning_radius: float
) -> float:
    """Length of the shortest forward path with curvature <= 1/r between two poses [m].

    Parameters
    ----------
    start, goal : Pose or array_like (x [m], y [m], theta [rad])
        Rear-axle poses.
    turning_radius : float
        Minimum turning radius [m].

    Returns
    -------
    float

    Raises
    ------
    InvalidParameterError, SolverUnavailableError
        As :func:`car_distances`.
    """
    return float(car_distances(start, goal, turning_radius, "dubins")[0])


def reeds_shepp_distance(
    start: ArrayLike | Pose, goal: ArrayLike | Pose, turning_radius: float
) -> float:
    """Length of the shortest forward-or-reverse path with curvature <= 1/r [m].

    See :func:`dubins_distance`; never longer than the Dubins distance.
    """
    return float(car_distances(start, goal, turning_radius, "reeds_shepp")[0])


def rear_axle_pose(pose: ArrayLike | Pose, wheelbase: float) -> FloatArray:
    """Rear-axle pose ``(x - (l/2) cos theta, y - (l/2) sin theta, theta)`` of guide-point poses.

    Parameters
    ----------
    pose : Pose or array_like, shape (3,) or (n, 3)
        Guide-point pose(s) [m, m, rad].
    wheelbase : float
        ``l`` [m].

    Returns
    -------
    numpy.ndarray, same shape as ``pose`` ((3,) for a Pose)

    Examples
    --------
    >>> rear_axle_pose(Pose(1.0, 2.0, 0.0), wheelbase=1.0).tolist()
    [0.5, 2.0, 0.0]
    """
    arr = pose.as_array() if isinstance(pose, Pose) else np.asarray(pose, dtype=float)
    if arr.shape[-1] != 3:
        raise InvalidParameterError(f"pose must end in (x, y, theta), got shape {arr.shape}")
    half = 0.5 * float(wheelbase)
    out = arr.copy()
    out[..., 0] -= half * np.cos(arr[..., 2])
    out[..., 1] -= half * np.sin(arr[..., 2])
    return out


def path_length(points: np.ndarray) -> float:
    """Length of a polyline through ``points`` (n, 2) [m].

    Examples
    --------
    >>> path_length(np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 5.0]]))
    6.0
    """
    d = np.diff(np.asarray(points, dtype=float), axis=0)
    return float(np.sum(np.hypot(d[:, 0], d[:, 1])))


def leg_ratios(states: np.ndarray, wheelbase: float, turning_radius: float) -> dict[str, float]:
    """Executed rear-axle length of one leg against the Dubins and Reeds--Shepp distances.

    Parameters
    ----------
    states : (n, 4) or (n, 3) ndarray
        Executed guide-point states ``(x, y, theta[, phi])`` densely sampled in time.
    wheelbase : float
        ``l`` [m].
    turning_radius : float
        Minimum turning radius of the rear axle [m].

    Returns
    -------
    dict
        ``length`` (rear axle) [m], ``dubins`` [m], ``reeds_shepp`` [m] and the two ratios.
    """
    rear = rear_axle_pose(np.asarray(states, dtype=float)[:, :3], wheelbase)
    length = path_length(rear[:, :2])
    ends_a, ends_b = rear[:1], rear[-1:]
    dub = float(car_distances(ends_a, ends_b, turning_radius, "dubins")[0])
    rs = float(car_distances(ends_a, ends_b, turning_radius, "reeds_shepp")[0])
    return {
        "length": length,
        "dubins": dub,
        "reeds_shepp": rs,
        "ratio_dubins": length / dub if dub > 0 else float("nan"),
        "ratio_reeds_shepp": length / rs if rs > 0 else float("nan"),
    }
