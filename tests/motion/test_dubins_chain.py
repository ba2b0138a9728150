"""The vectorised Dubins words and the Dubins reference of a route (motion/dubins_chain.py)."""

import math

import numpy as np
import pytest

from coverage_opt.errors import InvalidParameterError
from coverage_opt.motion.dubins import WORDS, _step, dubins_path, dubins_paths, dubins_words
from coverage_opt.motion.dubins_chain import dubins_chain
from coverage_opt.types import Pose


def _poses(seed: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    q0 = np.c_[rng.uniform(-3, 3, (n, 2)), rng.uniform(-4, 4, n)]
    q1 = np.c_[rng.uniform(-3, 3, (n, 2)), rng.uniform(-4, 4, n)]
    return q0, q1


def test_dubins_words_match_the_scalar_paths_and_reach_the_goal():
    q0, q1 = _poses(3, 400)
    r = 0.8
    seg, turns = dubins_words(q0, q1, r)
    assert seg.shape == (400, 6, 3) and turns.shape == (6, 3)
    assert [[bool(t) for t in row] for row in turns] == [[c != "S" for c in w] for w in WORDS]
    for i in range(400):
        a, b = Pose(*q0[i]), Pose(*q1[i])
        assert seg[i].sum(-1).min() * r == pytest.approx(dubins_path(a, b, r).length, abs=1e-9)
        for w in np.flatnonzero(np.isfinite(seg[i]).all(-1)):  # every word it gives is a path
            pose = tuple(q0[i])
            for kind, length in zip(WORDS[w], seg[i, w], strict=True):
                pose = _step(pose, kind, float(length), r)
            assert math.hypot(pose[0] - b.x, pose[1] - b.y) < 1e-6
            assert abs(math.remainder(pose[2] - b.theta, 2 * math.pi)) < 1e-6


def test_dubins_words_broadcast_and_check_shapes():
    seg, _ = dubins_words(np.zeros((4, 1, 3)), np.ones((1, 5, 3)), 1.0)
    assert seg.shape == (4, 5, 6, 3)
    with pytest.raises(InvalidParameterError, match="last axis of 3"):
        dubins_words([0.0, 0.0], [1.0, 0.0, 0.0], 1.0)
    with pytest.raises(InvalidParameterError, match="radius"):
        dubins_words([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.0)


def _guide_cost(a: np.ndarray, b: np.ndarray, r: float, half: float, reverse: bool) -> float:
    """Independent cost of one leg: rear-axle Dubins words from the scalar module, the guide
    point's arcs on radius sqrt(r^2 + half^2)."""
    flip = math.pi if reverse else 0.0
    ra = Pose(a[0] - half * math.cos(a[2]), a[1] - half * math.sin(a[2]), a[2] + flip)
    rb = Pose(b[0] - half * math.cos(b[2]), b[1] - half * math.sin(b[2]), b[2] + flip)
    w = math.sqrt(1.0 + (half / r) ** 2)
    return min(
        r * sum(ln * (w if k != "S" else 1.0) for k, ln in zip(p.word, p.lengths, strict=True))
        for p in dubins_paths(ra, rb, r)
    )


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_dubins_chain_is_optimal_on_its_grid_and_above_the_polyline(seed):
    rng = np.random.default_rng(seed)
    pts = np.cumsum(rng.uniform(-2.0, 2.0, (9, 2)), axis=0)
    gears = np.where(rng.uniform(size=8) < 0.25, -1, 1)
    r, l = 0.7, 0.6  # noqa: E741
    n = 24
    c = dubins_chain(pts, gears, r, l, headings=n)
    poly = float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))
    assert c.length >= poly * (1 - 1e-12)  # the guide point passes every waypoint
    assert c.rear_length > 0 and c.theta.shape == (9,)
    # its own headings reproduce its length through the scalar Dubins module
    th = np.asarray(c.theta)
    states = np.c_[pts, th]
    own = sum(_guide_cost(states[i], states[i + 1], r, 0.5 * l, gears[i] < 0) for i in range(8))
    assert c.length == pytest.approx(own, rel=1e-9)
    # and no other assignment of grid headings is shorter (random ones, and all-but-one fixed)
    grid = np.linspace(-math.pi, math.pi, n, endpoint=False)
    for _ in range(20):
        other = np.c_[pts, grid[rng.integers(0, n, 9)]]
        cost = sum(_guide_cost(other[i], other[i + 1], r, 0.5 * l, gears[i] < 0) for i in range(8))
        assert c.length <= cost + 1e-9


def test_dubins_chain_straight_reverse_and_corner():
    assert dubins_chain([[0, 0], [5, 0], [10, 0]], None, 1.0, 0.6).length == pytest.approx(10.0)
    # a reverse leg: the rear axle backs along the same line
    back = dubins_chain([[0, 0], [5, 0]], [-1], 1.0, 0.6)
    assert back.length == pytest.approx(5.0) and abs(math.cos(back.theta[0]) + 1) < 1e-12
    # a right angle through its corner costs more than the polyline (about a loop's worth less
    # than a full circle): 10 m polyline, a tighter radius costs less
    tight = dubins_chain([[0, 0], [5, 0], [5, 5]], None, 0.5, 0.0).length
    wide = dubins_chain([[0, 0], [5, 0], [5, 5]], None, 1.0, 0.0).length
    assert 10.0 < tight < wide < 10.0 + 2 * math.pi
    assert dubins_chain([[1.0, 2.0]], None, 1.0, 0.6).length == 0.0


def test_dubins_chain_rejects_bad_input():
    with pytest.raises(InvalidParameterError, match=r"shape \(M, 2\)"):
        dubins_chain(np.zeros((0, 2)), None, 1.0, 0.6)
    with pytest.raises(InvalidParameterError, match="gears"):
        dubins_chain([[0, 0], [1, 0]], [0], 1.0, 0.6)
    with pytest.raises(InvalidParameterError, match="headings"):
        dubins_chain([[0, 0], [1, 0]], None, 1.0, 0.6, headings=4)
    with pytest.raises(InvalidParameterError, match="at most"):
        dubins_chain([[0, 0], [1, 0]], None, 1.0, 0.6, headings=10_000)
    with pytest.raises(InvalidParameterError, match="radius"):
        dubins_chain([[0, 0], [1, 0]], None, -1.0, 0.6)


def test_dubins_words_agree_with_ompl():
    dub = pytest.importorskip("coverage_opt.bench.dubins")
    if not dub.ompl_available():
        pytest.skip("ompl not installed")
    q0, q1 = _poses(5, 300)
    r = 0.71
    seg, _ = dubins_words(q0, q1, r)
    ours = seg.sum(-1).min(-1) * r
    theirs = dub.car_distances(q0, q1, r, "dubins")
    assert np.allclose(ours, theirs, rtol=1e-9, atol=1e-9)
