"""Progress of simulate and animate (a bar on a terminal, few lines otherwise); their output."""

from __future__ import annotations

import io
import re

from coverage_opt.commands._progress import StepProgress
from coverage_opt.commands.simulate import summary_lines


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_off_a_terminal_prints_at_most_a_line_per_quarter():
    out = io.StringIO()
    bar = StepProgress(200, "simulate x", "waypoints", stream=out)
    for k in range(1, 201):
        bar.update(k, f"t = {k} s simulated")
    bar.close(200)
    lines = out.getvalue().splitlines()
    assert 1 <= len(lines) <= 5
    assert lines[-1].startswith("simulate x [") and "200/200 waypoints" in lines[-1]


def test_progress_on_a_terminal_redraws_one_line():
    out = _Tty()
    bar = StepProgress(10, "animate a.gif", "frames", stream=out)
    for k in range(1, 11):
        bar.update(k)
    bar.close(10)
    text = out.getvalue()
    assert text.count("\r") >= 10 and text.endswith("\n") and text.count("\n") == 1
    assert "10/10 frames" in text.split("\r")[-1]


def test_progress_can_be_off():
    out = io.StringIO()
    bar = StepProgress(3, "x", "frames", stream=out, enabled=False)
    bar.update(1)
    bar.close(3)
    assert out.getvalue() == ""


def test_simulate_summary_is_rounded_with_units():
    m = {
        "solver": "interval", "seed": 0, "obstacles": 4, "final_coverage": 0.9999999999999994,
        "coverage_complete": True, "time_to_full_coverage": 243.1333058533893,
        "collisions": 0, "min_clearance": 0.22248064464663764,
        "min_clearance_time": 219.72201040402012, "duration_s": 246.0887752703617,
        "stopped": "route complete", "path_length": 204.83695007881803,
        "patrol_length": 142.49554416913915, "visited": 23, "waypoints": 23, "skipped": 0,
        "replans": 685, "statuses": {"optimal": 498, "infeasible": 187},
        "planning_time_s": 2.526419778998843, "replan_time_median_s": 0.0006481549999080016,
        "replan_time_p95_s": 0.01767114020030931, "real_time_factor": 0.01026629425183343,
        "fallbacks": 77, "unsafe_fallbacks": 0,
        "fallback_kinds": {"stretch": 2, "hold": 73, "abort": 2}, "wall_s": 62.024352451999675,
    }
    text = "\n".join(summary_lines("patrol-small", m))
    assert "100.00 % of the region, certified complete at t = 243.1 s" in text
    assert "min clearance 0.222 m at t = 219.7 s" in text
    assert "204.8 m executed / 142.5 m planned (x 1.44)" in text
    assert "27.3 % without a verified plan" in text  # 187 / 685
    assert "median 0.65 ms, p95 18 ms" in text
    assert "2 abort, 73 hold, 2 stretch" in text
    # nothing unrounded: no number with more than 4 decimals
    assert not re.search(r"\d\.\d{5,}", text)
    # a metric the run did not record reads n/a instead of failing
    short = "\n".join(summary_lines("x", {k: v for k, v in m.items() if k != "min_clearance"}))
    assert "min clearance n/a" in short


def test_simulate_summary_shows_the_drive_metrics_against_the_limits():
    m = {
        "solver": "interval", "seed": 0, "obstacles": 0, "final_coverage": 1.0,
        "waypoint_states": "smooth", "holds": 0, "hold_time_s": 0.0,
        "peak_steer": 0.6661234, "max_steer": 0.7, "peak_steer_rate": 1.3456789,
        "max_steer_rate": 1.5, "max_outside": 0.0123456, "margin": 0.0,
        "outside_fraction": 0.0,
    }
    text = "\n".join(summary_lines("drive", m))
    assert "smooth, 0 holds (0.0 s standing)" in text
    assert "peak |phi| 0.666 / 0.700 rad, peak |u2| 1.346 / 1.500 rad/s" in text
    assert "up to 0.012 m (margin 0.00 m), 0.0 % of samples beyond it" in text
    no_limit = "\n".join(summary_lines("drive", {**m, "max_steer_rate": None}))
    assert "peak |u2| 1.346 / no limit" in no_limit
    # runs without the drive metrics (older records) print no drive lines
    assert "steering" not in "\n".join(summary_lines("x", {"final_coverage": 1.0}))
