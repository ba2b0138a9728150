"""Tests of the leg figures (Agg backend; nothing is shown)."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from coverage_opt.motion.integrate import integrate_inputs  # noqa: E402
from coverage_opt.motion.leg import plan_leg  # noqa: E402
from coverage_opt.motion.vehicle import Vehicle  # noqa: E402
from coverage_opt.plotting.trajectory import draw_leg, draw_leg_signals  # noqa: E402
from coverage_opt.types import Pose  # noqa: E402

VEH = Vehicle(max_steer_rate=0.5)


@pytest.fixture
def plan():
    return plan_leg(Pose(0.0, 0.0, -0.17), Pose(8.0, 6.0, math.radians(70)), VEH, t_arrival=12.0)


def test_draw_leg(plan, tmp_path) -> None:
    alpha = plan.optimal_alpha()
    t = plan.time_grid(101)
    qi = integrate_inputs(VEH, plan.start_state, t, plan.input_function(alpha))
    fig, ax = plt.subplots()
    artists = draw_leg(ax, plan, alpha, bodies=5, leg_frame=True, integrated=qi, label="leg")
    line = artists[0]
    q = plan.states(plan.time_grid(400), alpha)
    np.testing.assert_allclose(line.get_xdata(), q[:, 0])
    np.testing.assert_allclose(line.get_ydata(), q[:, 1])
    assert len(ax.patches) == 5
    assert line.get_label() == "leg"
    fig.savefig(tmp_path / "leg.png")
    plt.close(fig)


def test_draw_leg_signals(plan, tmp_path) -> None:
    alpha = plan.optimal_alpha()
    fig, axes = plt.subplots(3, 1, sharex=True)
    artists = draw_leg_signals(axes, plan, alpha, samples=50)
    t = plan.time_grid(50)
    np.testing.assert_allclose(artists[0].get_ydata(), plan.states(t, alpha)[:, 3])
    assert len(axes[0].lines) == 3  # phi and +-phi_max
    assert len(axes[1].lines) == 1  # u1 has no limit
    assert len(axes[2].lines) == 3  # u2 and +-rate limit
    np.testing.assert_allclose(axes[2].lines[0].get_ydata(), plan.inputs(t, alpha)[:, 1])
    fig.savefig(tmp_path / "signals.png")
    plt.close(fig)
    with pytest.raises(ValueError, match="3 axes"):
        draw_leg_signals(axes[:2], plan, alpha)
