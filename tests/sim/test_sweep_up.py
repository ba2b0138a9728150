"""Sweep-up (sim/sweep_up.py): after a completed route whose executed path does not certify 100 %
coverage, the loop drives to the uncovered points until the certificate proves it."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import shapely

from coverage_opt.cover.region import Region
from coverage_opt.motion.vehicle import Vehicle
from coverage_opt.sim.config import PatrolConfig, SimulationOptions
from coverage_opt.sim.legs import LegRun
from coverage_opt.sim.patrol_loop import run_patrol
from coverage_opt.sim.simulation import simulate
from coverage_opt.sim.sweep_up import chain_results, uncovered_targets
from coverage_opt.sim.world import Sensor
from tests.sim_helpers import free_space_executor

CAR = Vehicle(wheelbase=0.6, wheel_radius=0.15, radius=0.4, max_steer=0.7, max_steer_rate=1.5)
BOX = Region(shapely.Polygon([[0, 0], [10, 0], [10, 6], [0, 6]]))


def _line(y: float, x0: float = 0.5, x1: float = 9.5, n: int = 400) -> np.ndarray:
    return np.c_[np.linspace(x0, x1, n), np.full(n, y)]


def test_uncovered_targets_serve_every_uncovered_point():
    # a line along the middle with R_c = 3.2 covers the box (corners at 3.04 m)
    assert uncovered_targets(BOX, _line(3.0), 3.2, 0.01).shape == (0, 3)
    # with R_c = 2.5 the bands below y = 0.5 and above y = 5.5 are not covered
    from coverage_opt.cover.certificate import certify

    xy = _line(3.0)
    tg = uncovered_targets(BOX, xy, 2.5, 0.01, inset=0.3, start=(9.5, 3.0))
    assert 1 <= tg.shape[0] <= 64
    holes = certify(BOX, xy[::4], 2.5, area=False).uncovered_points
    d = np.hypot(holes[:, None, 0] - tg[None, :, 0], holes[:, None, 1] - tg[None, :, 1])
    assert d.min(axis=1).max() <= 1.25 + 1e-9  # every hole within R_c / 2 of a target
    inner = BOX.polygon.buffer(-0.3)
    assert all(inner.buffer(1e-9).contains(shapely.Point(x, y)) for x, y, _ in tg)
    # nearest first from the start, headings along the way
    assert math.hypot(tg[0, 0] - 9.5, tg[0, 1] - 3.0) == pytest.approx(
        min(math.hypot(x - 9.5, y - 3.0) for x, y, _ in tg)
    )
    assert tg[0, 2] == pytest.approx(math.atan2(tg[0, 1] - 3.0, tg[0, 0] - 9.5))


def test_chain_results_is_one_continuous_run():
    ex = free_space_executor(CAR, 0.5, 0.05, "curvature")
    opts = SimulationOptions(dt=0.05, max_time=200.0)
    a = run_patrol(np.array([[1.0, 1.0, 0.0], [5.0, 1.0, 0.0]]), [1], np.array([1, 1, 0, 0.0]),
                   CAR, [], Sensor(5.0), ex, opts, index="curvature")
    q = np.asarray(a.states[-1])
    b = run_patrol(np.array([[8.0, 1.0, 0.0]]), [], q, CAR, [], Sensor(5.0), ex, opts,
                   index="curvature", t_start=float(a.t[-1]))
    assert float(b.t[0]) == pytest.approx(float(a.t[-1]))
    c = chain_results(a, b)
    assert c.t.size == a.t.size + b.t.size and np.all(np.diff(c.t) >= 0)
    assert c.steps[-1] == c.t.size and list(c.steps[: len(a.steps) - 1]) == list(a.steps[:-1])
    assert c.legs[len(a.legs)].sample_range[0] == a.t.size + b.legs[0].sample_range[0]
    assert all(leg.target == -1 for leg in c.legs[len(a.legs):])
    assert c.visits == a.visits and c.stopped == "route complete"
    assert {r["leg"] for r in c.replans[len(a.replans):]} <= set(
        range(len(a.legs), len(c.legs))
    )
    assert math.hypot(c.states[-1, 0] - 8.0, c.states[-1, 1] - 1.0) <= 0.05


def _failing(config: PatrolConfig, fail_at: np.ndarray):
    """The free-space executor, except that the legs into ``fail_at`` fail without moving."""
    inner = free_space_executor(config.vehicle, config.sample_period, 0.05, config.index)

    def run(req):
        if np.min(np.hypot(fail_at[:, 0] - req.goal.x, fail_at[:, 1] - req.goal.y)) < 1e-9:
            s = np.asarray(req.state, dtype=float)[None, :]
            return LegRun(t=np.array([req.t_start]), states=s, inputs=np.zeros((1, 2)),
                          steps=np.array([0, 1]), reached=False, status="aborted",
                          replans=[], fallbacks=[])
        return inner(req)

    return run


@pytest.mark.parametrize("rounds", [0, 2])
def test_a_skipped_waypoint_is_swept_up(rounds):
    base = PatrolConfig(
        name="sweep", region=Region(shapely.Polygon([[0, 0], [16, 0], [16, 10], [0, 10]])),
        coverage_radius=2.5, vehicle=CAR, cover_mode="certified", index="curvature",
        options=SimulationOptions(dt=0.05, max_time=600.0, max_revisits=0, sweep_up=rounds),
    )
    from coverage_opt.cover.modes import cover_region
    from coverage_opt.patrol.path import plan_patrol

    cover = cover_region(base.region, 2.5, "certified", inset=base.inset)
    patrol = plan_patrol(cover, None, "complete", False, wheelbase=CAR.wheelbase)
    # the spiral's last three centres fail: the middle of the box is left uncovered
    last = np.asarray(patrol.poses)[-3:, :2]
    run = simulate(replace(base), executor=_failing(base, last))
    m = run.metrics
    assert m["skipped"] == 3 and m["stopped"] == "route complete"
    if rounds == 0:
        assert m["sweep_up_targets"] == 0 and not m["coverage_complete"]
    else:
        assert m["sweep_up_rounds"] >= 1 and m["sweep_up_targets"] >= 1
        assert m["coverage_complete"]  # certified on the executed path, sweep-up included
        assert m["time_to_full_coverage"] > run.result.legs[-1 - m["sweep_up_targets"]].t_end
