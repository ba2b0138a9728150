"""The lane patrol driven by the closed-loop simulation (slow: one 140 m patrol)."""

from __future__ import annotations

import pytest

from coverage_opt.scenario.spec import scenario_from_dict
from coverage_opt.sim.simulation import patrol_config, simulate


@pytest.mark.slow
def test_lanes_on_a_rectangle_are_certified_sooner_than_the_hex_spiral():
    doc = {
        "name": "lanes-rect",
        "robot": {"wheelbase": 0.6, "radius": 0.4, "max_steer": 0.7, "max_steer_rate": 1.5},
        "region": {"polygon": [[0, 0], [30, 0], [30, 20], [0, 20]]},
        "coverage": {"radius": 3.0},
        "planner": {"index": "curvature"},
        "patrol": {"mode": "lanes"},
        "simulation": {"max_time": 1000.0},
    }
    lanes = simulate(patrol_config(scenario_from_dict(doc, default_name="x"))).metrics
    doc["patrol"] = {"mode": "complete"}
    hexes = simulate(patrol_config(scenario_from_dict(doc, default_name="x"))).metrics
    assert lanes["coverage_complete"] and lanes["max_outside"] <= 1e-9
    assert lanes["patrol_mode"] == "lanes" and lanes["route_feasible"]
    assert lanes["time_to_full_coverage"] < hexes["time_to_full_coverage"]
    assert lanes["path_length"] < hexes["path_length"]
