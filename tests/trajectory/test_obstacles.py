"""Tests of coverage_opt.trajectory.obstacles: true motion, measurement, prediction, validation."""

from __future__ import annotations

import numpy as np
import pytest

from coverage_opt.errors import CoverageOptError
from coverage_opt.trajectory.obstacles import Obstacle


def test_static_obstacle_stays_put() -> None:
    ob = Obstacle((1.0, -2.0), 0.5)
    t = np.linspace(-1.0, 10.0, 7)
    np.testing.assert_array_equal(ob.position(t), np.tile([1.0, -2.0], (7, 1)))
    np.testing.assert_array_equal(ob.velocity_at(t), np.zeros((7, 2)))


def test_schedule_is_continuous_and_piecewise_linear() -> None:
    ob = Obstacle((0.0, 0.0), 1.0, (1.0, 0.0), schedule=((2.0, 0.0, -1.0), (5.0, 2.0, 2.0)))
    # Position at the change times is continuous.
    for tc in ob.change_times:
        left, right = ob.position(tc - 1e-9), ob.position(tc)
        np.testing.assert_allclose(left, right, atol=1e-8)
    np.testing.assert_allclose(ob.position(2.0), [2.0, 0.0])
    np.testing.assert_allclose(ob.position(5.0), [2.0, -3.0])
    np.testing.assert_allclose(ob.position(6.0), [4.0, -1.0])
    # Right-continuous velocity.
    np.testing.assert_allclose(ob.velocity_at([1.999, 2.0, 5.0]), [[1, 0], [0, -1], [2, 2]])


def test_numerical_derivative_matches_velocity() -> None:
    rng = np.random.default_rng(3)
    times = np.cumsum(rng.uniform(0.5, 2.0, size=4))
    sched = tuple((float(t), *rng.normal(size=2)) for t in times)
    ob = Obstacle(tuple(rng.normal(size=2)), 0.3, tuple(rng.normal(size=2)), schedule=sched)
    t = np.linspace(0.1, times[-1] + 1.0, 400)
    t = t[np.min(np.abs(t[:, None] - times[None, :]), axis=1) > 1e-3]
    h = 1e-6
    deriv = (ob.position(t + h) - ob.position(t - h)) / (2 * h)
    np.testing.assert_allclose(deriv, ob.velocity_at(t), atol=1e-6)


def test_prediction_uses_velocity_seen_now_not_future_changes() -> None:
    ob = Obstacle((0.0, 0.0), 0.2, (1.0, 0.0), schedule=((3.0, -1.0, 0.0),))
    # Seen at t = 2: velocity (1, 0); the change at t = 3 is unknown to the planner.
    np.testing.assert_allclose(ob.predict(2.0, [0.0, 2.0]), [[2.0, 0.0], [4.0, 0.0]])
    # The true position at t = 4 differs from that prediction.
    np.testing.assert_allclose(ob.position(4.0), [2.0, 0.0])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"center": (0.0, float("nan")), "radius": 1.0}, "center must be finite"),
        ({"center": (0.0,), "radius": 1.0}, "center must be a pair"),
        ({"center": (0.0, 0.0), "radius": -1.0}, "radius must be finite and >= 0"),
        ({"center": (0, 0), "radius": 1, "schedule": ((0.0, 1, 1),)}, "strictly increasing"),
        ({"center": (0, 0), "radius": 1, "schedule": ((2, 1, 1), (1, 0, 0))}, "strictly"),
        ({"center": (0, 0), "radius": 1, "schedule": ((2, 1),)}, r"\[t, vx, vy\]"),
        ({"center": (0, 0), "radius": "big"}, "radius must be a number"),
        ({"center": (0, 0), "radius": None}, "radius must be a number"),
        ({"center": (0, 0), "radius": 1, "schedule": 3}, "schedule must be a sequence"),
    ],
)
def test_invalid_obstacles_are_rejected(kwargs: dict, match: str) -> None:
    with pytest.raises(CoverageOptError, match=match):
        Obstacle(**kwargs)
