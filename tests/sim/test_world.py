"""Random movers and the range-limited sensor."""

from __future__ import annotations

import numpy as np
import pytest

from coverage_opt.sim.world import RandomObstacleSpec, Sensor, random_obstacles
from coverage_opt.trajectory.obstacles import Obstacle

BOUNDS = (0.0, 0.0, 20.0, 10.0)


def test_random_obstacles_are_reproducible_and_in_range():
    spec = RandomObstacleSpec(
        count=8, radius=(0.2, 0.6), speed=(0.1, 0.4), mean_change=4.0, margin=3.0, clear_start=2.0
    )
    a = random_obstacles(spec, BOUNDS, 200.0, np.random.default_rng(7), start=(1.0, 1.0))
    b = random_obstacles(spec, BOUNDS, 200.0, np.random.default_rng(7), start=(1.0, 1.0))
    c = random_obstacles(spec, BOUNDS, 200.0, np.random.default_rng(8), start=(1.0, 1.0))
    assert a == b and a != c and len(a) == 8
    changes = []
    for ob in a:
        assert 0.2 <= ob.radius <= 0.6
        assert -3.0 <= ob.center[0] <= 23.0 and -3.0 <= ob.center[1] <= 13.0
        assert np.hypot(ob.center[0] - 1.0, ob.center[1] - 1.0) - ob.radius >= 2.0
        t = np.concatenate([[0.0], ob.change_times + 1e-9])
        speeds = np.linalg.norm(ob.velocity_at(t), axis=1)
        assert np.all((speeds >= 0.1 - 1e-12) & (speeds <= 0.4 + 1e-12))
        assert np.all(ob.change_times <= 200.0)
        changes.extend(np.diff(np.concatenate([[0.0], ob.change_times])))
    # exponential gaps with mean 4 s (loose statistical check: 8 x ~50 gaps)
    assert 3.0 < np.mean(changes) < 5.0


def test_random_obstacles_come_back_and_cross_the_region():
    spec = RandomObstacleSpec(count=6, speed=(0.3, 0.6), mean_change=5.0, margin=4.0)
    obs = random_obstacles(spec, BOUNDS, 600.0, np.random.default_rng(3))
    t = np.linspace(0.0, 600.0, 6001)
    for ob in obs:
        p = ob.position(t)
        inside = (p[:, 0] >= 0) & (p[:, 0] <= 20) & (p[:, 1] >= 0) & (p[:, 1] <= 10)
        # turns back at each change once out of the box: never far away, and visits the region
        assert np.all(p[:, 0] > -4.0 - 0.6 * 5.0 * 6) and np.all(p[:, 0] < 24.0 + 0.6 * 30)
        assert inside.any() and (~inside).any()


def test_static_obstacles_and_no_changes():
    spec = RandomObstacleSpec(count=3, speed=(0.0, 0.0), mean_change=float("inf"))
    for ob in random_obstacles(spec, BOUNDS, 100.0, np.random.default_rng(0)):
        assert ob.velocity == (0.0, 0.0) and ob.schedule == ()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"count": -1}, "count"),
        ({"count": 1, "radius": (0.5, 0.2)}, "radius"),
        ({"count": 1, "speed": (-1.0, 1.0)}, "speed"),
        ({"count": 1, "mean_change": 0.0}, "mean_change"),
    ],
)
def test_bad_spec(kwargs, match):
    with pytest.raises(ValueError, match=match):
        RandomObstacleSpec(**kwargs)


def test_impossible_clear_start():
    spec = RandomObstacleSpec(count=1, margin=0.0, clear_start=100.0)
    with pytest.raises(ValueError, match="clear_start"):
        random_obstacles(spec, BOUNDS, 10.0, np.random.default_rng(0), start=(10.0, 5.0))


def test_sensor_range_and_noise():
    obs = [Obstacle((3.0, 0.0), 0.5, (1.0, 0.0)), Obstacle((0.0, 9.0), 0.5)]
    s = Sensor(5.0)
    assert [m.index for m in s.measure(0.0, (0.0, 0.0), obs)] == [0]
    assert s.visible(2.5, (0.0, 0.0), obs) == []  # obstacle 0 has moved to x = 5.5
    assert s.visible(0.0, (0.0, 4.0), obs) == [0, 1]  # both exactly at 5 m
    m = s.measure(1.0, (0.0, 0.0), obs)[0]
    assert m.center == (4.0, 0.0) and m.velocity == (1.0, 0.0) and m.radius == 0.5
    noisy = Sensor(5.0, position_noise=0.1, velocity_noise=0.05)
    with pytest.raises(ValueError, match="Generator"):
        noisy.measure(0.0, (0.0, 0.0), obs)
    rng = np.random.default_rng(0)
    errs = np.array(
        [
            np.subtract(noisy.measure(0.0, (0, 0), obs, rng)[0].center, (3.0, 0.0))
            for _ in range(2000)
        ]
    )
    assert errs.std(axis=0) == pytest.approx([0.1, 0.1], rel=0.1)
    with pytest.raises(ValueError, match="sensing radius"):
        Sensor(0.0)
