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


def test_best_route_states_takes_the_feasible_guess_then_the_shorter_duration():
    """On the 100 m x 60 m field the designed tangents leave turn legs over the steering limit
    and the arc headings do not: whichever order they are given in, the feasible one is taken;
    with one guess it is that guess's result."""
    import math

    import shapely
    from shapely import affinity

    from coverage_opt.cover.region import Region
    from coverage_opt.motion.route_eval import RouteContext
    from coverage_opt.motion.vehicle import Vehicle
    from coverage_opt.patrol.lanes import plan_lanes
    from coverage_opt.sim.approach import best_route_states

    field = affinity.rotate(shapely.box(0.0, 0.0, 100.0, 60.0), 30.0, origin=(0.0, 0.0))
    veh = Vehicle(wheelbase=1.0, radius=0.5, max_steer=math.atan(0.4), max_steer_rate=1.5)
    ctx = RouteContext(veh, region=Region(field), index="curvature")
    p = plan_lanes(field, 2.5, min_turning_radius=veh.min_turning_radius)
    tangents, arcs = p.poses[:, 2], p.route_headings(veh.wheelbase)
    kw = {"fixed": p.fixed_states}
    only_tangents = best_route_states(p.poses[:, :2], p.gears, ctx, [tangents], vias=False, **kw)
    assert not only_tangents.feasible
    for guesses in ([tangents, arcs], [arcs, tangents]):
        got = best_route_states(p.poses[:, :2], p.gears, ctx, guesses, vias=False, **kw)
        assert got.feasible and got.vias == 0
