"""Patrol-scenario additions to the scenario format (issue 7)."""

from __future__ import annotations

import math

import pytest

from coverage_opt.errors import ScenarioError
from coverage_opt.scenario.spec import parse_scenario
from coverage_opt.types import Pose

FULL = """
name = "p"
[robot]
wheelbase = 0.8
radius = 0.4
sensing_radius = 6.0
start = [1.0, 1.0, 0.5]
[region]
polygon = [[0, 0], [20, 0], [20, 12], [0, 12]]
holes = [[[8, 4], [12, 4], [12, 8], [8, 8]]]
[coverage]
radius = 3.0
mode = "min"
[planner]
solver = "socp"
[patrol]
mode = "paper"
closed = true
[simulation]
dt = 0.1
max_revisits = 2
position_noise = 0.05
[[obstacles]]
center = [5, 5]
radius = 0.5
[[obstacles]]
center = [7, 5]
radius = 0.3
velocity = [0.1, 0.0]
[obstacles.random]
count = 3
radius = [0.2, 0.4]
speed = [0.1, 0.3]
mean_change = 5.0
seed = 11
"""


def test_full_patrol_scenario():
    sc = parse_scenario(FULL)
    assert sc.is_patrol and sc.segment is None
    assert sc.sensing_radius == 6.0 and sc.start == Pose(1.0, 1.0, 0.5)
    assert sc.vehicle.wheelbase == 0.8 and sc.vehicle.radius == 0.4
    assert sc.region.polygon[2] == (20.0, 12.0) and len(sc.region.holes) == 1
    assert sc.coverage.radius == 3.0 and sc.coverage.mode == "min"
    assert sc.planner.solver == "socp"
    assert sc.patrol.mode == "paper" and sc.patrol.closed is True
    assert sc.simulation["dt"] == 0.1 and sc.simulation["max_revisits"] == 2
    assert sc.simulation["max_time"] == 3600.0  # default
    # [obstacles.random] after [[obstacles]] attaches to the last entry in TOML: lifted out
    assert len(sc.obstacles) == 2 and sc.obstacles[1].velocity == (0.1, 0.0)
    assert sc.random_obstacles["count"] == 3 and sc.random_obstacles["seed"] == 11
    assert sc.random_obstacles["radius"] == (0.2, 0.4)


def test_random_obstacles_alone_and_defaults():
    sc = parse_scenario(
        "[region]\npolygon = [[0,0],[4,0],[4,4]]\n[coverage]\nradius = 1\n"
        "[obstacles.random]\ncount = 2\n"
    )
    assert sc.obstacles == () and sc.random_obstacles["count"] == 2
    assert sc.random_obstacles["mean_change"] == 10.0 and sc.random_obstacles["seed"] == 0
    assert sc.sensing_radius == math.inf and sc.start is None
    assert sc.coverage.mode == "certified" and sc.patrol.mode == "complete"


def test_segment_scenarios_are_unchanged():
    sc = parse_scenario("[segment]\nstart = [0, 0, 0]\ngoal = [5, 0, 0]\n")
    assert not sc.is_patrol and sc.random_obstacles is None and sc.region is None


@pytest.mark.parametrize(
    "text, message",
    [
        ("[region]\npolygon = [[0,0],[1,0],[1,1]]\n", "needs a [coverage] table"),
        ("[region]\n[coverage]\nradius = 1\n", "exactly one of 'polygon' or 'geojson'"),
        ("[region]\npolygon = [[0,0],[1,0]]\n[coverage]\nradius = 1\n", "at least 3 vertices"),
        ("[region]\npolygon = [[0,0],[1,0],[1,1]]\n[coverage]\nradius = 0\n", "coverage.radius"),
        (
            "[region]\npolygon = [[0,0],[1,0],[1,1]]\n[coverage]\nradius = 1\nmode = 'best'\n",
            "coverage.mode: expected one of",
        ),
        (
            "[region]\npolygon = [[0,0],[1,0],[1,1]]\nholes = [[1, 2]]\n[coverage]\nradius = 1\n",
            "region.holes[0]",
        ),
        (
            "[region]\ngeojson = 'a.geojson'\nholes = [[[0,0],[1,0],[1,1]]]\n"
            "[coverage]\nradius = 1\n",
            "region.holes: only with 'polygon'",
        ),
        (
            "[region]\npolygon = [[0,0],[1,0],[1,1]]\n[coverage]\nradius = 1\n"
            "[segment]\nstart = [0,0,0]\ngoal = [1,0,0]\n",
            "cannot also have a [segment]",
        ),
        ("[robot]\nsensing_radius = -1\n", "robot.sensing_radius: expected a number > 0"),
        ("[robot]\nstart = [1, 2]\n", "robot.start: expected an array of 3 numbers"),
        ("[patrol]\nmode = 'zigzag'\n", "patrol.mode: expected one of"),
        ("[patrol]\nclosed = 1\n", "patrol.closed: expected true or false"),
        ("[simulation]\ndt = 0\n", "simulation.dt: expected a number > 0"),
        ("[simulation]\nmax_revisits = 1.5\n", "simulation.max_revisits: expected an integer"),
        ("[simulation]\nspeed = 1\n", "simulation.speed: unknown key"),
        ("[obstacles.random]\ncount = -1\n", "obstacles.random.count: expected an integer >= 0"),
        ("[obstacles.random]\nradius = [0.3, 0.6]\n", "obstacles.random.count: missing required"),
        ("[obstacles.random]\ncount = 1\nspeed = [1, 0]\n", "obstacles.random.speed: expected 0"),
        ("[obstacles.random]\ncount = 1\ncolour = 1\n", "obstacles.random.colour: unknown key"),
        ("[obstacles]\ncenter = [1, 2]\n", "obstacles: expected an array of tables"),
    ],
)
def test_errors_name_the_key(text, message):
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text)
    assert message in str(info.value)


def test_region_file_relative_to_the_scenario_file(tmp_path):
    from coverage_opt.scenario.spec import load_scenario
    from coverage_opt.sim.simulation import patrol_config

    (tmp_path / "regions").mkdir()
    (tmp_path / "sub").mkdir()
    (tmp_path / "regions" / "tri.geojson").write_text(
        '{"type": "Polygon", "coordinates": [[[0, 0], [6, 0], [0, 6], [0, 0]]]}'
    )
    text = "[robot]\nwheelbase = 0.6\n[region]\ngeojson = '../regions/tri.geojson'\n" \
           "[coverage]\nradius = 1.0\n"
    (tmp_path / "sub" / "ok.toml").write_text(text)
    cfg = patrol_config(load_scenario(tmp_path / "sub" / "ok.toml"))
    assert cfg.region.polygon.area == pytest.approx(18.0)
    (tmp_path / "sub" / "bad.toml").write_text(text.replace("tri.geojson", "none.geojson"))
    with pytest.raises(ScenarioError) as info:
        patrol_config(load_scenario(tmp_path / "sub" / "bad.toml"))
    msg = str(info.value)
    # the resolved file and where the relative name came from, on one line
    assert str((tmp_path / "regions" / "none.geojson").resolve()) in msg
    assert "'../regions/none.geojson' in" in msg and "bad.toml" in msg and "\n" not in msg
