"""Tests of the scenario TOML format and its strict validation."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from coverage_opt.errors import CoverageOptError, ScenarioError
from coverage_opt.motion.vehicle import DEFAULT_MAX_STEER_RATE, Vehicle
from coverage_opt.scenario.schema import (
    Integer,
    Number,
    Rows,
    String,
    Table,
    Tables,
    Vector,
    validate_table,
)
from coverage_opt.scenario.spec import SECTIONS, Scenario, load_scenario, parse_scenario
from coverage_opt.trajectory.obstacles import Obstacle
from coverage_opt.types import Pose

SCENARIOS = Path(__file__).resolve().parents[2] / "experiments" / "scenarios"

ISSUE_EXAMPLE = """
name = "straight-10m"
[robot]
wheelbase = 1.0        # l [m]
wheel_radius = 0.15    # rho [m]
radius = 0.6           # r0 [m], disk around the guide point
max_steer = 0.7        # phi_max [rad]
speed = 1.0            # nominal [m/s]
[segment]
start = [0.0, 0.0, 0.0]      # guide point x, y [m], theta [rad]
goal = [10.0, 2.0, 0.3]
duration = 12.0              # T [s]; default: leg length / speed
[planner]
index = "length"             # or "curvature"
sample_period = 0.5          # Ts [s], used by re-planning
samples = 200                # constraint samples per plan
[[obstacles]]                # used by the solvers issue
center = [5.0, 1.0]
radius = 0.5
velocity = [0.0, 0.0]        # [m/s]
schedule = [[4.0, -0.3, 0.1]]  # optional: from t = 4 s the velocity is (-0.3, 0.1)
"""


def test_issue_example_parses_into_objects() -> None:
    sc = parse_scenario(ISSUE_EXAMPLE)
    assert isinstance(sc, Scenario) and sc.name == "straight-10m"
    assert sc.vehicle == Vehicle(1.0, 0.15, 0.6, 0.7, DEFAULT_MAX_STEER_RATE, 1.0)
    assert sc.segment is not None
    assert sc.segment.start == Pose(0.0, 0.0, 0.0)
    assert sc.segment.goal == Pose(10.0, 2.0, 0.3)
    assert sc.segment.duration == 12.0
    assert sc.segment.goal_steer == 0.0 and sc.segment.start_steer == 0.0
    assert sc.planner.index == "length" and sc.planner.samples == 200
    assert sc.planner.sample_period == 0.5 and sc.planner.solver == "interval"
    (ob,) = sc.obstacles
    assert isinstance(ob, Obstacle)
    assert ob.center == (5.0, 1.0) and ob.radius == 0.5 and ob.schedule == ((4.0, -0.3, 0.1),)
    assert ob.position(6.0).tolist() == pytest.approx([5.0 - 0.6, 1.0 + 0.2])


def test_defaults_fill_absent_tables_and_keys() -> None:
    sc = parse_scenario("[segment]\nstart = [0, 0, 0]\ngoal = [5, 0, 0]\n", default_name="x")
    assert sc.name == "x" and sc.vehicle == Vehicle() and sc.obstacles == ()
    assert sc.segment is not None and sc.segment.duration is None
    assert sc.segment.start == Pose(0.0, 0.0, 0.0)  # TOML integers accepted as numbers
    assert sc.planner.solver == "interval" and sc.planner.index == "length"
    empty = parse_scenario("")
    assert empty.segment is None and empty.name == "scenario"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            '[robot]\nmax_steer = "abc"',
            "robot.max_steer: expected a number > 0 and < 1.5708 [rad], got 'abc'",
        ),
        ("[robot]\nwheel_base = 1.0", "robot.wheel_base: unknown key"),
        ("[robot]\nwheel_base = 1.0", "did you mean 'wheelbase'"),
        ("colour = 'red'", "colour: unknown key"),
        ("[robot]\nspeed = -1.0", "robot.speed: expected a number > 0 [m/s], got -1.0"),
        ("[robot]\nspeed = true", "robot.speed: expected a number > 0 [m/s], got True"),
        ("[robot]\nspeed = inf", "robot.speed: expected a number > 0 [m/s], got inf"),
        ("[robot]\nmax_steer = 1.6", "robot.max_steer: expected a number > 0 and < 1.5708"),
        ("robot = 3", "robot: expected a table, got 3"),
        ("[segment]\ngoal = [1, 2, 3]", "segment.start: missing required key"),
        (
            "[segment]\nstart = [0, 0]\ngoal = [1, 2, 3]",
            "segment.start: expected an array of 3 numbers [x [m], y [m], theta [rad]], "
            "got an array of 2 elements",
        ),
        (
            "[segment]\nstart = [0, 'a', 0]\ngoal = [1, 2, 3]",
            "segment.start[1]: expected a number, got 'a'",
        ),
        (
            "[segment]\nstart = [0, 0, 0]\ngoal = [1, 2, 3]\nduration = 0",
            "segment.duration: expected a number > 0 [s], got 0",
        ),
        (
            "[planner]\nindex = 'energy'",
            "planner.index: expected one of 'length', 'curvature', got 'energy'",
        ),
        ("[planner]\nsamples = 20.0", "planner.samples: expected an integer >= 3 and <= 100000"),
        ("[planner]\nsamples = 2", "planner.samples: expected an integer >= 3 and <= 100000, got"),
        (
            "[planner]\nsamples = 100001",
            "planner.samples: expected an integer >= 3 and <= 100000, got 100001",
        ),
        ("[planner]\nsolver = ''", "planner.solver: expected one of 'interval', 'ipopt', 'socp'"),
        ("[planner]\nsolver = 'foo'", "planner.solver: expected one of 'interval', 'ipopt'"),
        ("name = 5", "name: expected a non-empty string, got 5"),
        ("[[obstacles]]\ncenter = [1, 2]", "obstacles[0].radius: missing required key"),
        (
            "[[obstacles]]\ncenter = [1, 2]\nradius = 1\nspeed = 2",
            "obstacles[0].speed: unknown key",
        ),
        (
            "[[obstacles]]\ncenter = [1, 2]\nradius = 1\n[[obstacles]]\ncenter = [1]\nradius = 1",
            "obstacles[1].center: expected an array of 2 numbers",
        ),
        (
            "[[obstacles]]\ncenter = [1, 2]\nradius = 1\nschedule = [[1, 2]]",
            "obstacles[0].schedule[0]: expected an array of 3 numbers",
        ),
        (
            "[[obstacles]]\ncenter = [1, 2]\nradius = 1\nschedule = [[2, 0, 0], [1, 0, 0]]",
            "obstacles[0]: Obstacle.schedule times must be > 0 and strictly increasing",
        ),
        ("[obstacles]\ncenter = [1, 2]", "obstacles: expected an array of tables, got a table"),
        ("name = 'x'\n[robot\n", "invalid TOML"),
        (  # tomllib accepts integers of any size; float() of this one overflows
            "[robot]\nwheelbase = " + "9" * 400,
            "robot.wheelbase: expected a number > 0 [m], got an integer of 400 digits",
        ),
        (
            "[segment]\nstart = [0, 0, " + "1" * 320 + "]\ngoal = [1, 2, 3]",
            "segment.start[2]: expected a number, got an integer of 320 digits",
        ),
    ],
)
def test_errors_name_the_key(text: str, message: str) -> None:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text)
    assert message in str(info.value)
    assert isinstance(info.value, ValueError) and isinstance(info.value, CoverageOptError)


def test_load_scenario_file_errors(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="cannot read scenario file"):
        load_scenario(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[robot]\nmax_steer = 'abc'\n")
    with pytest.raises(ScenarioError, match=r"bad\.toml: robot\.max_steer: expected a number"):
        load_scenario(bad)
    good = tmp_path / "my-leg.toml"
    good.write_text("[segment]\nstart = [0, 0, 0]\ngoal = [3, 1, 0.2]\n")
    sc = load_scenario(good)
    assert sc.name == "my-leg" and sc.source == str(good)


@pytest.mark.parametrize("path", sorted(SCENARIOS.glob("*.toml")), ids=lambda p: p.stem)
def test_shipped_scenarios_are_valid(path: Path) -> None:
    sc = load_scenario(path)
    assert sc.name == path.stem and (sc.segment is not None or sc.is_patrol)


def test_shipped_scenarios_exist() -> None:
    names = {p.stem for p in SCENARIOS.glob("*.toml")}
    assert {"straight-10m", "s-curve", "heading-80deg", "short-leg", "long-leg"} <= names


# ---------------------------------------------------------------------- the validator
def test_validator_kinds() -> None:
    schema = {
        "n": Number(1.0, ge=0.0, le=2.0),
        "i": Integer(3, le=5),
        "s": String("a", choices=("a", "b")),
        "v": Vector(2, (0.0, 0.0)),
        "r": Rows(2, ()),
        "t": Table({"k": Number(7.0)}, {}),
        "ts": Tables({"k": Number()}, ()),
    }
    out = validate_table({}, schema, "x")
    assert out == {"n": 1.0, "i": 3, "s": "a", "v": (0.0, 0.0), "r": (), "t": {"k": 7.0}, "ts": ()}
    out = validate_table(
        {"n": 2, "i": 5, "s": "b", "v": [1, 2.5], "r": [[1, 2]], "t": {}, "ts": [{"k": 1}]},
        schema,
        "x",
    )
    assert out["n"] == 2.0 and isinstance(out["n"], float)
    assert out["v"] == (1.0, 2.5) and out["r"] == ((1.0, 2.0),) and out["ts"] == ({"k": 1.0},)
    with pytest.raises(ScenarioError, match=r"x\.n: expected a number >= 0 and <= 2, got 2\.5"):
        validate_table({"n": 2.5}, schema, "x")
    with pytest.raises(ScenarioError, match=r"x\.t\.k: expected a number, got 'q'"):
        validate_table({"t": {"k": "q"}}, schema, "x")
    with pytest.raises(ScenarioError, match=r"x\.ts\[0\]\.k: missing required key"):
        validate_table({"ts": [{}]}, schema, "x")


def test_sections_registry_drives_the_top_level() -> None:
    """Every top-level key comes from SECTIONS (the extension point)."""
    assert list(SECTIONS) == [
        "name",
        "robot",
        "segment",
        "planner",
        "obstacles",
        # patrol scenarios (issue 7)
        "region",
        "coverage",
        "patrol",
        "simulation",
    ]
    with pytest.raises(ScenarioError, match="expected one of: coverage, name, obstacles, patrol"):
        parse_scenario("[area]\nx = 1")


def test_robot_limits_and_values() -> None:
    sc = parse_scenario("[robot]\nmax_steer_rate = 0.5\nmax_steer = 1.2\nradius = 0\n")
    assert sc.vehicle.max_steer_rate == 0.5 and sc.vehicle.max_steer == 1.2
    assert sc.vehicle.radius == 0.0
    sc = parse_scenario(
        "[segment]\nstart = [0, 0, 0]\ngoal = [4, 0, 0]\nstart_steer = 0.1\ngoal_steer = -0.2\n"
    )
    assert sc.segment is not None
    assert (sc.segment.start_steer, sc.segment.goal_steer) == (0.1, -0.2)
    with pytest.raises(ScenarioError, match="segment.goal_steer"):
        parse_scenario(f"[segment]\nstart = [0,0,0]\ngoal = [4,0,0]\ngoal_steer = {math.pi / 2}")


def test_steering_rate_default_and_explicit_no_limit() -> None:
    assert parse_scenario("").vehicle.max_steer_rate == DEFAULT_MAX_STEER_RATE == 1.5
    assert parse_scenario("[robot]\nmax_steer_rate = inf\n").vehicle.max_steer_rate is None
    assert parse_scenario("[robot]\nmax_steer_rate = 0.8\n").vehicle.max_steer_rate == 0.8
    cases = (("-1", "-1"), ("0", "0"), ("nan", "nan"), ("-inf", "-inf"), ('"fast"', "'fast'"))
    for bad, shown in cases:
        with pytest.raises(ScenarioError, match=f"robot.max_steer_rate: expected a number > 0 "
                           rf"\[rad/s\], or inf for no limit, got {shown}"):
            parse_scenario(f"[robot]\nmax_steer_rate = {bad}\n")


def test_planner_free_coefficients_and_replan_objective() -> None:
    sc = parse_scenario('[planner]\nfree_coefficients = 3\nreplan_objective = "index"\n')
    assert sc.planner.free_coefficients == 3 and sc.planner.replan_objective == "index"
    default = parse_scenario("").planner
    assert default.free_coefficients == 1 and default.replan_objective == "track"
    with pytest.raises(ScenarioError, match=r"planner.free_coefficients: expected an integer >= 1 "
                       r"and <= 6, got 0"):
        parse_scenario("[planner]\nfree_coefficients = 0\n")
    with pytest.raises(ScenarioError, match="planner.replan_objective"):
        parse_scenario('[planner]\nreplan_objective = "greedy"\n')
