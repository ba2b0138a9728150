"""Generated input files of the CLI fuzz suite: valid ones, and every kind of bad one.

:func:`build` writes them into a folder once per test session (a few seconds: it simulates one
tiny patrol for a real run document and runs one tiny experiment for real records). Nothing in
the folder may change while the cases run: :func:`snapshot` hashes it before and after each case.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path

from coverage_opt.experiments.records import read_records
from coverage_opt.experiments.runner import run_experiment

ROBOT = """
[robot]
wheelbase = 0.6
wheel_radius = 0.15
radius = 0.3
max_steer = 0.7
speed = 1.0
"""

SEGMENT = (
    'name = "seg"\n'
    + ROBOT
    + """
[segment]
start = [0.0, 0.0, 0.0]
goal = [6.0, 0.5, 0.1]
duration = 7.0
[planner]
samples = 30
sample_period = 1.0
[[obstacles]]
center = [3.0, 2.0]
radius = 0.3
"""
)

PATROL = (
    'name = "tiny"\n'
    + ROBOT
    + """
[region]
polygon = [[0, 0], [8, 0], [8, 6], [0, 6]]
[coverage]
radius = 4.0
mode = "paper"
[planner]
samples = 30
sample_period = 1.0
[simulation]
dt = 0.2
max_time = 60.0
"""
)

SUITE = """
name = "fuzz"
solvers = ["interval"]
[planner]
samples = 30
sample_period = 1.0
[[cases]]
name = "free"
[cases.segment]
start = [0.0, 0.0, 0.0]
goal = [4.0, 0.3, 0.1]
"""

EXPERIMENT = """
[experiment]
name = "fz"
[[sweep]]
kind = "tests.runner_kinds:square"
solvers = ["a"]
seeds = [0, 1, 2]
"""

SQUARE_GEOJSON = {"type": "Polygon", "coordinates": [[[0, 0], [6, 0], [6, 4], [0, 4], [0, 0]]]}


def _deep(n: int, open_: str, close: str) -> str:
    return open_ * n + close * n


@dataclass(frozen=True)
class Fixtures:
    """Where the generated files are (``root`` holds all of them)."""

    root: Path

    def __getattr__(self, name: str) -> str:  # fx.seg -> str(root / FILES[name])
        try:
            return str(self.root / FILES[name])
        except KeyError:
            raise AttributeError(name) from None


FILES: dict[str, str] = {}
"""Attribute name -> file name inside the fixture folder (filled by :func:`build`)."""


def build(root: Path) -> Fixtures:
    """Write every fixture file into ``root`` and return the :class:`Fixtures`."""
    root.mkdir(parents=True, exist_ok=True)

    def put(key: str, name: str, content: str | bytes) -> None:
        FILES[key] = name
        path = root / name
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")

    # ---- regions
    put("sq_geojson", "sq.geojson", json.dumps(SQUARE_GEOJSON))
    put("sq_wkt", "sq.wkt", "POLYGON ((0 0, 6 0, 6 4, 0 4, 0 0))")
    put("sq_toml", "sq.toml", "[region]\npolygon = [[0, 0], [6, 0], [6, 4], [0, 4]]\n")
    put("multi", "multi.geojson", json.dumps({
        "type": "MultiPolygon",
        "coordinates": [
            [[[0, 0], [2, 0], [2, 2], [0, 2], [0, 0]]],
            [[[5, 5], [7, 5], [7, 7], [5, 7], [5, 5]]],
        ],
    }))
    put("bowtie", "bowtie.wkt", "POLYGON ((0 0, 4 4, 4 0, 0 4, 0 0))")
    put("region_nan", "nan.geojson", '{"type": "Polygon", "coordinates": '
        '[[[0, 0], [NaN, 0], [1, 1], [0, 0]]]}')
    put("region_huge", "huge.geojson", json.dumps({
        "type": "Polygon",
        "coordinates": [[[0, 0], [1e300, 0], [1e300, 1e300], [0, 1e300], [0, 0]]],
    }))
    put("region_empty", "empty.geojson", "")
    put("region_text", "text.geojson", "this is not json")
    put("region_list", "list.geojson", "[1, 2, 3]")
    put("region_deep", "deep.geojson", _deep(100_000, "[", "]"))
    put("region_badutf8", "badutf8.geojson", b'{"type": "Polygon", "coordinates": \xff\xfe}')
    put("region_xyz", "region.xyz", "POLYGON ((0 0, 1 0, 1 1, 0 0))")
    import numpy as np

    a = np.linspace(0.0, 2 * np.pi, 15_000, endpoint=False)
    ring = (np.c_[np.cos(a), np.sin(a)] * 50.0).tolist()
    put("circle15k", "circle15k.geojson",
        json.dumps({"type": "Polygon", "coordinates": [ring + [ring[0]]]}))

    # ---- scenarios
    put("seg", "seg.toml", SEGMENT)
    put("patrol", "tiny.toml", PATROL)
    put("scen_badutf8", "badutf8.toml", b'name = "x"\n\xff\xfe = 1\n')
    put("scen_invalid", "invalid.toml", "[robot\nwheelbase = ")
    put("scen_deep", "deep.toml", "x = " + _deep(50_000, "[", "]") + "\n")
    put("scen_unknown_key", "unknown.toml", SEGMENT + "\n[planner2]\nx = 1\n")

    def variant(key: str, base: str, old: str, new: str) -> None:
        assert old in base, old
        put(key, f"{key}.toml", base.replace(old, new, 1))

    variant("seg_solver_foo", SEGMENT, "samples = 30", 'samples = 30\nsolver = "foo"')
    variant("seg_samples_huge", SEGMENT, "samples = 30", "samples = 1000000000")
    variant("seg_samples_float", SEGMENT, "samples = 30", "samples = 1e9")
    variant("seg_samples_2", SEGMENT, "samples = 30", "samples = 2")
    variant("seg_start_nan", SEGMENT, "start = [0.0, 0.0, 0.0]", "start = [nan, 0.0, 0.0]")
    variant("seg_start_inf", SEGMENT, "start = [0.0, 0.0, 0.0]", "start = [inf, 0.0, 0.0]")
    variant("seg_goal_behind", SEGMENT, "goal = [6.0, 0.5, 0.1]", "goal = [-6.0, 0.5, 0.1]")
    variant("seg_steer", SEGMENT, "max_steer = 0.7", "max_steer = 2.0")
    variant("seg_duration_0", SEGMENT, "duration = 7.0", "duration = 0.0")
    variant("seg_duration_huge", SEGMENT, "duration = 7.0", "duration = 1e300")
    variant("seg_radius_neg", SEGMENT, "radius = 0.3\n", "radius = -0.3\n")
    variant("seg_name_int", SEGMENT, 'name = "seg"', "name = 5")
    variant("seg_obstacle_nan", SEGMENT, "center = [3.0, 2.0]", "center = [3.0, nan]")
    variant("pat_start_far", PATROL, "speed = 1.0", "speed = 1.0\nstart = [1e9, 1e9, 0.0]")
    variant("pat_dt_tiny", PATROL, "dt = 0.2", "dt = 1e-9")
    variant("pat_max_time_huge", PATROL, "max_time = 60.0", "max_time = 1e300")
    variant("pat_random_many", PATROL, "max_time = 60.0",
            "max_time = 60.0\n[obstacles.random]\ncount = 1000000000")
    variant("pat_random_float", PATROL, "max_time = 60.0",
            "max_time = 60.0\n[obstacles.random]\ncount = 1e9")
    variant("pat_random_seed_neg", PATROL, "max_time = 60.0",
            "max_time = 60.0\n[obstacles.random]\ncount = 2\nseed = -1")
    variant("pat_solver_foo", PATROL, "samples = 30", 'samples = 30\nsolver = "foo"')
    variant("pat_bowtie", PATROL, "polygon = [[0, 0], [8, 0], [8, 6], [0, 6]]",
            "polygon = [[0, 0], [8, 6], [8, 0], [0, 6]]")
    variant("pat_radius_tiny", PATROL, "radius = 4.0", "radius = 1e-300")
    variant("pat_geojson_missing", PATROL, "polygon = [[0, 0], [8, 0], [8, 6], [0, 6]]",
            'geojson = "no-such-region.geojson"')
    variant("pat_geojson", PATROL, "polygon = [[0, 0], [8, 0], [8, 6], [0, 6]]",
            'geojson = "sq.geojson"')
    variant("pat_name_slash", PATROL, 'name = "tiny"', 'name = "../../x"')
    variant("pat_name_nul", PATROL, 'name = "tiny"', 'name = "a\\u0000b"')
    variant("pat_name_long", PATROL, 'name = "tiny"', f'name = "{"n" * 300}"')
    variant("pat_name_dots", PATROL, 'name = "tiny"', 'name = ".."')

    # ---- experiments
    put("exp", "fz.toml", EXPERIMENT)
    put("exp_badutf8", "exp_badutf8.toml", b"[experiment]\nname = \"\xff\"\n")
    put("exp_deep", "exp_deep.toml", "[experiment]\nname = 'x'\ny = " + _deep(50_000, "[", "]"))
    put("exp_seeds_huge", "exp_seeds.toml",
        EXPERIMENT.replace("seeds = [0, 1, 2]", "seeds = {count = 100000000}"))
    put("exp_seeds_neg", "exp_seeds_neg.toml",
        EXPERIMENT.replace("seeds = [0, 1, 2]", "seeds = [-1, 0]"))
    put("exp_seed_start_neg", "exp_seed_start.toml",
        EXPERIMENT.replace("seeds = [0, 1, 2]", "seeds = {start = -5, count = 2}"))
    put("exp_grid_huge", "exp_grid.toml",
        EXPERIMENT + "grid = {a = {count = 10000}, b = {count = 10000}}\n")
    put("exp_name_slash", "exp_name_slash.toml",
        EXPERIMENT.replace('name = "fz"', 'name = "../../x"'))
    put("exp_name_nul", "exp_name_nul.toml", EXPERIMENT.replace('name = "fz"', 'name = "a\\u0000"'))
    put("exp_name_dots", "exp_name_dots.toml", EXPERIMENT.replace('name = "fz"', 'name = ".."'))
    put("exp_name_long", "exp_name_long.toml",
        EXPERIMENT.replace('name = "fz"', f'name = "{"e" * 300}"'))
    put("exp_kind_bad", "exp_kind.toml",
        EXPERIMENT.replace('kind = "tests.runner_kinds:square"', 'kind = "no such kind"'))
    put("exp_solver_foo", "exp_solver.toml",
        '[[sweep]]\nkind = "segment"\nscenarios = ["seg.toml"]\nsolvers = ["foo"]\n')
    put("exp_missing_scen", "exp_missing.toml",
        '[[sweep]]\nkind = "segment"\nscenarios = ["no-such.toml"]\n')
    put("exp_dir_scen", "exp_dir.toml", '[[sweep]]\nkind = "segment"\nscenarios = ["adir"]\n')
    (root / "adir").mkdir(exist_ok=True)
    FILES["adir"] = "adir"
    put("exp_self", "self.jsonl", EXPERIMENT.replace('name = "fz"', 'name = "self"'))
    put("exp_report_json", "report.json", EXPERIMENT)
    put("exp_unknown_top", "exp_top.toml", EXPERIMENT + "\n[extra]\nx = 1\n")

    # ---- suites
    put("suite", "suite.toml", SUITE)
    put("suite_solver_foo", "suite_foo.toml", SUITE.replace('solvers = ["interval"]',
                                                           'solvers = ["foo"]'))
    put("suite_solver_list", "suite_list.toml", SUITE.replace('solvers = ["interval"]',
                                                             "solvers = [[1]]"))
    put("suite_generate_huge", "suite_gen.toml", SUITE + "\n[generate]\nseed = 0\n"
        "count = 1000000000\n")
    put("suite_case_missing", "suite_case.toml", SUITE + '\n[[cases]]\nfile = "no-such.toml"\n')
    put("suite_badutf8", "suite_badutf8.toml", b"name = \"\xff\"\n")

    # ---- a real run document, and broken copies
    from coverage_opt.cli import main

    run_doc = root / "run.json"
    import contextlib
    import io

    with contextlib.redirect_stderr(io.StringIO()), contextlib.redirect_stdout(io.StringIO()):
        status = main(["simulate", "--scenario", fx_path(root, "tiny.toml"),
                       "--json", str(run_doc)])
    assert status == 0, "the fixture simulation failed"
    FILES["run"] = "run.json"
    for extra in ("run.csv", "run.geojson"):
        FILES[extra.replace(".", "_")] = extra
    doc = json.loads(run_doc.read_text())
    bad = dict(doc, trajectory=dict(doc["trajectory"], t="x"))
    put("run_bad_types", "run_bad_types.json", json.dumps(bad))
    bad = dict(doc, obstacles=[{"center": [0, 0], "radius": -1, "velocity": [0, 0],
                                "schedule": []}])
    put("run_bad_obstacle", "run_bad_obstacle.json", json.dumps(bad))
    bad = dict(doc, region={"exterior": [[0, 0], [1, 1]], "holes": []})
    put("run_bad_region", "run_bad_region.json", json.dumps(bad))
    put("run_list", "run_list.json", "[1, 2]")
    put("run_deep", "run_deep.json", _deep(100_000, "[", "]"))
    put("run_badutf8", "run_badutf8.json", b'{"trajectory": "\xff"}')
    put("run_not_doc", "run_not_doc.json", '{"a": 1}')

    # ---- records of a real (tiny) run, and broken copies
    rec_dir = root / "recorded"
    with contextlib.redirect_stderr(io.StringIO()):
        run_experiment(root / "fz.toml", rec_dir, jobs=1)
    records = (rec_dir / "fz.jsonl").read_bytes()
    assert len(read_records(rec_dir / "fz.jsonl")) == 3
    FILES["records"] = "recorded/fz.jsonl"
    lines = records.splitlines(keepends=True)
    put("rec_torn", "rec_torn.jsonl", lines[0] + lines[1] + lines[2][: len(lines[2]) // 2])
    put("rec_bad_then_valid_unterminated", "rec_bad_last2.jsonl",
        lines[0] + b"garbage\n" + lines[1].rstrip(b"\n"))
    put("rec_bad_middle", "rec_bad_middle.jsonl", lines[0] + b"{not json}\n" + lines[1])
    rec = json.loads(lines[0])
    put("rec_wrong_types", "rec_types.jsonl",
        json.dumps(dict(rec, timings="x")).encode() + b"\n" + lines[1])
    put("rec_artifact_escape", "rec_artifact.jsonl",
        json.dumps(dict(rec, artifact="../../../etc/passwd")).encode() + b"\n")
    put("rec_result_rows_str", "rec_rows.jsonl",
        json.dumps(dict(rec, kind="density", result={"rows": "x"})).encode() + b"\n")
    put("notes", "notes.txt", "my notes, not records\n")
    put("notes_unterminated", "notes2.txt", "my notes, not records")
    put("json_object", "object.jsonl", '{"a": 1}\n')

    # ---- bench results
    bench = {"schema": "coverage_opt.bench/1", "profile": "quick", "machine": {},
             "suites": {}, "ratios": {}, "targets": [], "skipped": {}}
    put("bench", "bench-a.json", json.dumps(bench))
    put("bench2", "bench-b.json", json.dumps(bench))
    put("bench_quick", "bench-quick.json", json.dumps(bench))
    put("bench_bad_ratios", "bench_bad.json", json.dumps(dict(bench, ratios="x")))
    put("bench_bad_suites", "bench_bad_suites.json",
        json.dumps(dict(bench, suites={"scaling": {"results": {"decades": [{"x": 1}]}}})))
    put("bench_other", "bench_other.json", json.dumps({"schema": "other"}))
    put("baseline_bad", "baseline_bad.json", "{")
    return Fixtures(root)


def fx_path(root: Path, name: str) -> str:
    return str(root / name)


def long_name(root: Path) -> str:
    """A file name of 300 characters (beyond the usual 255-byte limit)."""
    return str(root / ("x" * 300 + ".toml"))


def snapshot(root: Path) -> dict[str, str]:
    """Hash of every file under ``root`` (symlinks by their target path)."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + filenames:
            p = Path(dirpath) / name
            if p.is_symlink():
                out[str(p)] = "link:" + os.readlink(p)
            elif p.is_file():
                out[str(p)] = hashlib.sha1(p.read_bytes()).hexdigest()
            else:
                out[str(p)] = "dir"
    return out
