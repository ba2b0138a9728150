"""Experiment runner: expansion, stable ids, records, resume after a kill, failures."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from coverage_opt.errors import ScenarioError
from coverage_opt.experiments.records import read_records, records_path
from coverage_opt.experiments.runner import run_experiment
from coverage_opt.experiments.spec import load_experiment

ROOT = Path(__file__).resolve().parents[2]


def write_experiment(tmp_path: Path, count: int = 12, delay: float = 0.0, name: str = "sq") -> Path:
    path = tmp_path / f"{name}.toml"
    path.write_text(
        f"""
[experiment]
name = "{name}"
description = "test sweep"

[[sweep]]
kind = "tests.runner_kinds:square"
solvers = ["a", "b"]
seeds = {{start = 0, count = {count // 2}}}
params = {{delay = {delay}}}
"""
    )
    return path


def test_expansion_ids_are_stable_and_unique(tmp_path):
    path = write_experiment(tmp_path)
    exp1, exp2 = load_experiment(path), load_experiment(path)
    ids = [r.run_id for r in exp1.runs]
    assert ids == [r.run_id for r in exp2.runs]
    assert len(ids) == 12 == len(set(ids))
    assert {r.solver for r in exp1.runs} == {"a", "b"}
    assert sorted({r.seed for r in exp1.runs}) == list(range(6))
    # changing a parameter changes every id
    path.write_text(path.read_text().replace("delay = 0.0", "delay = 0.001"))
    assert not set(ids) & {r.run_id for r in load_experiment(path).runs}


def test_expansion_with_scenario_files(tmp_path):
    (tmp_path / "scen").mkdir()
    (tmp_path / "scen" / "one.toml").write_text(
        'name = "one"\n[region]\npolygon = [[0,0],[1,0],[1,1]]\n'
    )
    (tmp_path / "scen" / "two.toml").write_text("[region]\npolygon = [[0,0],[2,0],[2,2]]\n")
    exp = tmp_path / "exp.toml"
    exp.write_text(
        '[[sweep]]\nkind = "simulate"\n'
        'scenarios = ["scen/one.toml", "scen/two.toml"]\nseeds = [1, 2]\n'
    )
    e = load_experiment(exp)
    assert e.name == "exp"
    assert [(r.scenario_name, r.seed) for r in e.runs] == [
        ("one", 1),
        ("one", 2),
        ("two", 1),
        ("two", 2),
    ]
    assert e.runs[2].scenario == {"region": {"polygon": [[0, 0], [2, 0], [2, 2]]}}
    # a scenario file on its own is a one-run experiment
    single = load_experiment(tmp_path / "scen" / "one.toml")
    assert len(single.runs) == 1 and single.runs[0].kind == "simulate"


@pytest.mark.parametrize(
    "text, match",
    [
        ('[experiment]\nname = "x"\ncolour = 1\n[[sweep]]\nkind = "simulate"\n', "colour"),
        ("[[sweep]]\nkind = 'nope'\n", "unknown run kind"),
        ("[[sweep]]\nkind = 'simulate'\nseeds = [1, 1]\n", "repeated"),
        ("[[sweep]]\nkind = 'simulate'\nseeds = 'all'\n", "seeds"),
        ("[[sweep]]\nkind = 'simulate'\nscenarios = ['missing.toml']\n", "not found"),
        ("[[sweep]]\nkind = 'simulate'\nsolvers = 'interval'\n", "solvers"),
        ("[experiment]\nname = 'x'\n", "at least one"),
        ("title = 'x'\n", "neither an experiment"),
        ("[[sweep]]\nkind = 'simulate'\nscenarios = ['builtin:nope.toml']\n", "no builtin"),
    ],
)
def test_bad_experiments_are_clear_errors(tmp_path, text, match):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=match):
        load_experiment(path)


def _lines(path: Path) -> list[str]:
    return [ln for ln in path.read_text().split("\n") if ln]


def test_records_hold_spec_env_timings_and_artifact(tmp_path):
    path = write_experiment(tmp_path, count=2)
    summary = run_experiment(path, tmp_path / "out", jobs=1)
    assert summary.ok and summary.completed == 2 and summary.resumed == 0
    recs = read_records(records_path(tmp_path / "out", "sq"))
    assert len(recs) == 2
    rec = recs[0]
    for key in ("run_id", "seed", "solver", "params", "scenario", "result", "timings", "env"):
        assert key in rec
    versions = rec["env"]["versions"]
    for pkg in ("numpy", "scipy", "shapely", "casadi", "cvxpy", "clarabel", "matplotlib", "python"):
        assert versions[pkg], pkg
    assert rec["env"]["host"]["cpu_count"] >= 1
    # the code the record comes from: this checkout's commit (None from an installed wheel)
    commit = rec["env"]["commit"]
    assert commit is None or len(commit.removesuffix("-dirty")) == 40
    assert (
        rec["timings"]["wall_s"] >= 0.0 and rec["timings"]["started"] <= rec["timings"]["finished"]
    )
    art = json.loads((tmp_path / "out" / rec["artifact"]).read_text())
    assert len(art["samples"]) == 5
    assert "artifact" not in rec["result"]


def test_parallel_equals_serial(tmp_path):
    path = write_experiment(tmp_path, count=8)
    run_experiment(path, tmp_path / "serial", jobs=1)
    run_experiment(path, tmp_path / "par", jobs=2)
    serial = {r["run_id"]: r["result"] for r in read_records(tmp_path / "serial" / "sq.jsonl")}
    par = {r["run_id"]: r["result"] for r in read_records(tmp_path / "par" / "sq.jsonl")}
    assert serial == par and len(serial) == 8


def test_resume_after_partial_run_and_torn_line(tmp_path):
    path = write_experiment(tmp_path, count=12)
    full = tmp_path / "full"
    run_experiment(path, full, jobs=1)
    expected = {r["run_id"]: r["result"] for r in read_records(full / "sq.jsonl")}

    out = tmp_path / "out"
    s1 = run_experiment(path, out, jobs=2, max_runs=5)
    assert s1.completed == 5 and not s1.ok
    rec_file = out / "sq.jsonl"
    # simulate a kill in the middle of writing record 6
    whole = rec_file.read_text()
    sixth = json.dumps({"run_id": "x" * 40, "result": {"value": 1.0}})
    rec_file.write_text(whole + sixth[: len(sixth) // 2])
    assert len(read_records(rec_file)) == 5  # the torn line is ignored by readers

    s2 = run_experiment(path, out, jobs=2)
    assert s2.resumed == 5 and s2.completed == 7 and s2.ok
    lines = _lines(rec_file)
    ids = [json.loads(ln)["run_id"] for ln in lines]  # every line is valid JSON again
    assert len(ids) == 12 == len(set(ids))
    assert {r["run_id"]: r["result"] for r in read_records(rec_file)} == expected
    # a third invocation has nothing to do
    s3 = run_experiment(path, out, jobs=2)
    assert s3.completed == 0 and s3.resumed == 12
    assert len(_lines(rec_file)) == 12


def test_resume_after_sigkill_of_cli(tmp_path):
    """Kill the real ``coverage-opt run`` process group after k records, then restart."""
    path = write_experiment(tmp_path, count=12, delay=0.25)
    out = tmp_path / "out"
    rec_file = out / "sq.jsonl"
    cmd = [
        sys.executable,
        "-m",
        "coverage_opt",
        "run",
        str(path),
        "--out",
        str(out),
        "--jobs",
        "2",
        "--no-progress",
    ]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(
        cmd,
        cwd=ROOT,
        env=env,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    k = 3
    deadline = time.monotonic() + 60
    try:
        while time.monotonic() < deadline:
            if rec_file.exists() and len(_lines(rec_file)) >= k:
                break
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    killed_at = len(read_records(rec_file))
    assert k <= killed_at < 12
    done = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    ids = [json.loads(ln)["run_id"] for ln in _lines(rec_file)]
    assert len(ids) == 12 == len(set(ids))
    assert set(ids) == {r.run_id for r in load_experiment(path).runs}
    assert f"{12 - killed_at} new" in done.stdout
    # the killed workers' temporary artifacts are gone, and no lock file is used
    assert [p.name for p in out.rglob("*") if ".tmp" in p.name or p.suffix == ".lock"] == []


def test_failures_are_not_recorded_and_are_retried(tmp_path):
    marker = tmp_path / "fixed"
    path = tmp_path / "flaky.toml"
    path.write_text(
        f'[[sweep]]\nkind = "tests.runner_kinds:flaky"\nseeds = {{count = 4}}\n'
        f'params = {{marker = "{marker}"}}\n'
    )
    out = tmp_path / "out"
    s1 = run_experiment(path, out, jobs=1)
    assert s1.completed == 2 and s1.failed == 2 and not s1.ok
    errors = [json.loads(ln) for ln in _lines(out / "flaky.errors.jsonl")]
    assert len(errors) == 2 and "seed 1 fails" in errors[0]["error"]
    assert "Traceback" in errors[0]["traceback"]
    marker.write_text("ok")
    s2 = run_experiment(path, out, jobs=1)
    assert s2.completed == 2 and s2.resumed == 2 and s2.ok
    assert sorted(r["result"]["seed_echo"] for r in read_records(out / "flaky.jsonl")) == [
        0,
        1,
        2,
        3,
    ]


def test_corrupt_middle_line_is_an_error(tmp_path):
    path = write_experiment(tmp_path, count=2)
    out = tmp_path / "out"
    run_experiment(path, out, jobs=1)
    rec_file = out / "sq.jsonl"
    rec_file.write_text("garbage\n" + rec_file.read_text())
    with pytest.raises(ValueError, match="line 1"):
        run_experiment(path, out, jobs=1)


def test_progress_bar_on_a_stream(tmp_path):
    import io

    path = write_experiment(tmp_path, count=4)
    buf = io.StringIO()
    run_experiment(path, tmp_path / "out", jobs=1, progress=buf)
    text = buf.getvalue()
    assert "4/4 done" in text and "[" in text


def test_bad_jobs(tmp_path):
    path = write_experiment(tmp_path, count=2)
    with pytest.raises(ValueError, match="jobs"):
        run_experiment(path, tmp_path / "out", jobs=-1)


def test_grid_expands_params(tmp_path):
    path = tmp_path / "g.toml"
    path.write_text(
        '[[sweep]]\nkind = "tests.runner_kinds:square"\nsolvers = ["a", "b"]\n'
        'params = {delay = 0.0}\ngrid = {case = {count = 3}, size = [1, 2]}\n'
    )
    runs = load_experiment(path).runs
    assert len(runs) == 3 * 2 * 2
    assert {(r.params["case"], r.params["size"]) for r in runs} == {
        (c, s) for c in range(3) for s in (1, 2)
    }
    assert all(r.params["delay"] == 0.0 for r in runs)
    assert len({r.run_id for r in runs}) == 12
    assert "case0-size1" in runs[0].run_id
    path.write_text('[[sweep]]\nkind = "simulate"\ngrid = {case = []}\n')
    with pytest.raises(ScenarioError, match="grid.case"):
        load_experiment(path)
