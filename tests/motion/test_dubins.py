"""Dubins paths used to join poses that one leg cannot."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coverage_opt.motion.dubins import DubinsPath, dubins_end, dubins_path, dubins_waypoints
from coverage_opt.types import Pose

coord = st.floats(-8.0, 8.0)
angle = st.floats(-math.pi, math.pi)


@settings(max_examples=100, deadline=None)
@given(sx=coord, sy=coord, sth=angle, gx=coord, gy=coord, gth=angle, r=st.floats(0.2, 3.0))
def test_path_ends_at_the_goal_and_pieces_join(sx, sy, sth, gx, gy, gth, r):
    start, goal = Pose(sx, sy, sth), Pose(gx, gy, gth)
    p = dubins_path(start, goal, r)
    end = dubins_end(p)
    assert math.hypot(end.x - gx, end.y - gy) <= 1e-6 * r
    assert abs(math.remainder(end.theta - gth, 2 * math.pi)) <= 1e-6
    distance = math.hypot(gx - sx, gy - sy)
    if p.length == 0.0:  # documented: poses closer than 1e-9 R (and 1e-9 rad) coincide
        assert distance <= 1e-9 * r
    else:
        assert p.length >= distance - 1e-9
    assert p.word[1] in "SLR" and all(seg >= 0 for seg in p.lengths)
    w = dubins_waypoints(p)
    if not w:  # start == goal: nothing to drive
        assert p.length <= 1e-6 * r
        return
    assert math.hypot(w[-1].x - gx, w[-1].y - gy) <= 1e-6 * r
    # consecutive poses: turn of at most pi/3, and the chord lies within pi/6 of both headings
    prev = start
    for q in w:
        turn = math.remainder(q.theta - prev.theta, 2 * math.pi)
        assert abs(turn) <= math.pi / 3 + 1e-9
        chord = math.atan2(q.y - prev.y, q.x - prev.x)
        assert abs(math.remainder(chord - prev.theta, 2 * math.pi)) <= math.pi / 6 + 1e-6
        prev = q


@pytest.mark.parametrize(
    ("sth", "goal", "r"),
    [
        (0.0, (5.960464477539063e-08, 0.0, 0.0), 3.0),  # the issue-16 example: was length 0
        (0.0, (5.960464477539063e-08, 0.0, 1e-9), 3.0),
        (math.pi / 2, (0.0, 5.960464477539063e-08, math.pi / 2), 3.0),
        (math.pi, (-5.960464477539063e-08, 0.0, -math.pi), 3.0),
        (0.0, (1e-7, 0.0, 0.0), 0.2),
    ],
)
def test_a_goal_closer_than_the_tolerance_but_not_coincident_is_driven(sth, goal, r):
    # the candidates' end check accepts 1e-6 R: an all-zero word used to pass it and win over
    # the straight one, whose length 2 + d^2 - 2 cos(a - b) lost to cancellation
    start = Pose(0.0, 0.0, sth)
    p = dubins_path(start, Pose(*goal), r)
    distance = math.hypot(goal[0], goal[1])
    assert p.length >= distance * (1 - 1e-9)
    assert p.length == pytest.approx(distance, rel=1e-6)
    end = dubins_end(p)
    assert math.hypot(end.x - goal[0], end.y - goal[1]) <= 1e-12


def test_known_paths():
    # straight ahead
    p = dubins_path(Pose(0, 0, 0), Pose(7, 0, 0), 1.0)
    assert p.length == pytest.approx(7.0)
    # a U-turn to the left lane: a half circle
    p = dubins_path(Pose(0, 0, 0), Pose(0, 2, math.pi), 1.0)
    assert p.length == pytest.approx(math.pi) and p.word[0] == "L"
    # pose behind, same heading, close: needs more than a circle's worth of path
    p = dubins_path(Pose(0, 0, 0), Pose(-0.5, 0, 0), 1.0)
    assert p.length > 2 * math.pi - 1e-9


def test_shortest_among_sampled_alternatives():
    """Brute force: random 3-segment paths that happen to end near the goal are never shorter."""
    rng = np.random.default_rng(4)
    start, goal = Pose(0.0, 0.0, 0.3), Pose(3.0, 1.0, -2.0)
    best = dubins_path(start, goal, 1.0)
    for word in ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL"):
        lens = rng.uniform(0.0, 2 * math.pi, size=(20000, 3))
        for L in lens:
            e = dubins_end(DubinsPath(start, 1.0, word, tuple(L)))
            if (
                math.hypot(e.x - goal.x, e.y - goal.y) < 0.05
                and abs(math.remainder(e.theta - goal.theta, 2 * math.pi)) < 0.05
            ):
                assert L.sum() >= best.length - 0.2


def test_bad_radius():
    with pytest.raises(ValueError, match="radius"):
        dubins_path(Pose(0, 0, 0), Pose(1, 0, 0), 0.0)
