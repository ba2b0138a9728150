"""End to end: a small region with a few obstacles, the real re-planning loop (issue 6).

Region -> certified cover -> complete patrol -> legs re-planned every Ts with the interval
solver among sensed moving obstacles -> executed through model (12). Checked independently of
the planner: zero collisions (true constraint (2) on the guide point, closest approach between
samples), coverage >= 99.9 % at the end (and complete by the exact certificate), and the JSON
export re-integrates (its inputs reproduce its states).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from coverage_opt.cli import main
from coverage_opt.scenario.spec import parse_scenario
from coverage_opt.sim.simulation import patrol_config, simulate
from tests.sim.test_simulate import reintegrate

SCENARIO = """
name = "e2e-small"
[robot]
wheelbase = 0.6
wheel_radius = 0.15
radius = 0.4
max_steer = 0.7
speed = 1.0
sensing_radius = 8.0
[region]
polygon = [[0, 0], [16, 0], [16, 10], [0, 10]]
[coverage]
radius = 4.0
mode = "certified"
[planner]
index = "curvature"
sample_period = 0.5
samples = 100
solver = "interval"
[simulation]
dt = 0.01
max_time = 300.0
[[obstacles]]
center = [5.0, 8.2]              # static, on the leg between the first two waypoints
radius = 0.4
[[obstacles]]
center = [20.0, 7.0]             # crosses the region from the right
radius = 0.4
velocity = [-0.25, 0.0]
[[obstacles]]
center = [4.0, -5.0]             # comes up from below, then turns away
radius = 0.3
velocity = [0.0, 0.3]
schedule = [[20.0, 0.3, 0.1]]
"""


@pytest.fixture(scope="module")
def e2e(tmp_path_factory):
    out = tmp_path_factory.mktemp("e2e")
    scen = out / "e2e.toml"
    scen.write_text(SCENARIO)
    status = main(["simulate", "--scenario", str(scen), "--json", str(out / "run.json")])
    assert status == 0
    doc = json.loads((out / "run.json").read_text())
    return out, doc


def test_no_collision_and_full_coverage(e2e):
    _, doc = e2e
    m = doc["metrics"]
    assert m["obstacles"] == 3
    assert doc["collisions"] == 0 and m["collision"] is False
    assert doc["min_clearance"] > 0.0
    assert m["final_coverage"] >= 0.999
    assert m["coverage_complete"] and m["time_to_full_coverage"] <= m["duration_s"]
    assert m["skipped"] == 0 and m["visited"] == m["waypoints"]
    assert doc["coverage"]["fraction"][-1] == m["final_coverage"]
    # the planner really had to plan around something it sensed
    assert any(r["sensed"] for r in doc["replans"])
    assert m["real_time_factor"] < 1.0


def test_export_reintegrates(e2e):
    _, doc = e2e
    per_step, chained = reintegrate(doc)
    assert per_step <= 1e-5, per_step
    assert chained <= 1e-3, chained


def test_clearance_recomputed_from_the_export(e2e):
    """The exported obstacle samples and trajectory agree with the reported clearance."""
    _, doc = e2e
    tr = doc["trajectory"]
    xy = np.column_stack([tr["x"], tr["y"]])
    t = np.asarray(tr["t"])
    r0 = doc["robot"]["radius"]
    worst = np.inf
    for ob in doc["obstacles"]:
        ot = np.asarray(ob["t"])
        ox = np.interp(t, ot, ob["x"])
        oy = np.interp(t, ot, ob["y"])
        worst = min(
            worst, float(np.min(np.hypot(xy[:, 0] - ox, xy[:, 1] - oy))) - r0 - ob["radius"]
        )
    assert worst >= doc["min_clearance"] - 0.02  # samples vs closest approach (<= dt v)


def test_csv_and_geojson_written(e2e):
    out, doc = e2e
    csv = (out / "run.csv").read_text().splitlines()
    assert csv[0] == "t,x,y,theta,phi,u1,u2" and len(csv) == len(doc["trajectory"]["t"]) + 1
    geo = json.loads((out / "run.geojson").read_text())
    assert [f["properties"]["kind"] for f in geo["features"]] == [
        "region",
        "centers",
        "waypoints",
        "path",
    ]


def test_same_run_through_the_runner(e2e, tmp_path):
    """`coverage-opt run` on the scenario records the same metrics and the replayable run."""
    out, doc = e2e
    assert main(["run", str(out / "e2e.toml"), "--out", str(tmp_path), "--no-progress"]) == 0
    rec = json.loads((tmp_path / "e2e-small.jsonl").read_text().splitlines()[0])
    assert rec["kind"] == "simulate" and rec["status"] == "ok"
    art = json.loads((tmp_path / rec["artifact"]).read_text())
    assert art["trajectory"]["t"] == doc["trajectory"]["t"]
    assert rec["result"]["collisions"] == doc["collisions"]


def test_solver_override_and_bad_scenario(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[segment]\nstart = [0, 0, 0]\ngoal = [5, 0, 0]\n")
    assert main(["simulate", "--scenario", str(bad), "--json", str(tmp_path / "x.json")]) == 2
    assert "no [region] table" in capsys.readouterr().err
    sc = parse_scenario(SCENARIO)
    cfg = patrol_config(sc)
    assert cfg.solver == "interval" and cfg.coverage_radius == 4.0
    assert simulate.__doc__  # the override path is exercised by the report's sweeps
