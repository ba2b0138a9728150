"""Executors (issue 18): the runner and ``compare`` on a Dask cluster, records as with the pool.

One test starts a real cluster as separate processes on localhost -- ``dask scheduler`` and two
``dask worker`` processes, as on two machines -- and drives it through ``coverage-opt run
--scheduler``: records and artifacts written by the driver only, equal to the local runner's
apart from timings and worker; resume after a SIGKILL of the driver; a worker that dies loses
only its run (run again elsewhere); a run that kills every worker comes back as a failure.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from coverage_opt.cli import main
from coverage_opt.errors import InvalidParameterError
from coverage_opt.experiments.executors import check_executor, map_unordered
from coverage_opt.experiments.records import read_records, records_path
from coverage_opt.experiments.runner import run_experiment

distributed = pytest.importorskip("distributed")

ROOT = Path(__file__).resolve().parents[2]
VOLATILE = ("timings", "worker", "env")


def comparable(record: dict) -> dict:
    """A record without what legitimately differs between executors."""
    return {k: v for k, v in record.items() if k not in VOLATILE}


def sweep(tmp_path: Path, name: str, body: str) -> Path:
    path = tmp_path / f"{name}.toml"
    path.write_text(f'[experiment]\nname = "{name}"\n{body}')
    return path


SQUARES = """
[[sweep]]
kind = "tests.runner_kinds:square"
solvers = ["a", "b"]
seeds = {{start = 0, count = {n}}}
params = {{delay = {delay}}}
"""


def artifacts(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted((out / "artifacts").glob("*.json"))}


# ------------------------------------------------------------------ validation, no cluster
def test_executor_names_and_scheduler_are_checked() -> None:
    assert check_executor("local") == "local"
    assert check_executor("dask", "tcp://127.0.0.1:8786") == "dask"
    with pytest.raises(InvalidParameterError, match=r"executor must be one of \['local', 'dask'\]"):
        check_executor("ray")
    with pytest.raises(InvalidParameterError, match="needs executor 'dask'"):
        check_executor("local", "tcp://127.0.0.1:8786")
    with pytest.raises(InvalidParameterError, match="scheduler must be an address"):
        check_executor("dask", " ")
    with pytest.raises(InvalidParameterError, match="or an existing scheduler file, got 'no.json'"):
        check_executor("dask", "no.json")


def test_unreachable_scheduler_is_a_one_line_error(tmp_path) -> None:
    import dask

    exp = sweep(tmp_path, "sq", SQUARES.format(n=1, delay=0.0))
    with (
        dask.config.set({"distributed.comm.timeouts.connect": "1s"}),
        pytest.raises(InvalidParameterError, match="cannot connect to the Dask scheduler "
                      "'tcp://127.0.0.1:1': Timed out"),
    ):
        run_experiment(exp, tmp_path / "o", executor="dask", scheduler="tcp://127.0.0.1:1")
    assert read_records(records_path(tmp_path / "o", "sq")) == []


def test_cli_scheduler_with_local_executor_is_a_one_line_error(tmp_path, capsys) -> None:
    exp = sweep(tmp_path, "sq", SQUARES.format(n=1, delay=0.0))
    code = main(["run", str(exp), "--out", str(tmp_path / "o"), "--executor", "local",
                 "--scheduler", "tcp://127.0.0.1:1"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.strip().splitlines() == [
        "coverage-opt run: error: a scheduler address needs executor 'dask', got executor "
        "'local' with scheduler 'tcp://127.0.0.1:1'"
    ]
    assert not records_path(tmp_path / "o", "sq").exists()


def test_local_pool_yields_every_item_once() -> None:
    outcomes = list(map_unordered(abs, range(-7, 5), jobs=2))
    assert sorted(o.value for o in outcomes) == sorted(abs(i) for i in range(-7, 5))
    assert all(o.lost is None and o.value == abs(o.item) for o in outcomes)
    assert [o.value for o in map_unordered(abs, [-1, -2, 3])] == [1, 2, 3]  # jobs=1: in order


# ------------------------------------------------------------------ embedded LocalCluster
def test_local_cluster_records_equal_the_pool_records(tmp_path, monkeypatch) -> None:
    exp = sweep(tmp_path, "sq", SQUARES.format(n=4, delay=0.0))
    local = run_experiment(exp, tmp_path / "local", jobs=2)
    dask = run_experiment(exp, tmp_path / "dask", jobs=2, executor="dask")
    assert local.completed == dask.completed == 8 and dask.failed == 0
    a = {r["run_id"]: r for r in read_records(local.records)}
    b = {r["run_id"]: r for r in read_records(dask.records)}
    assert a.keys() == b.keys()
    assert all(comparable(a[k]) == comparable(b[k]) for k in a)
    assert artifacts(tmp_path / "local") == artifacts(tmp_path / "dask")
    # the runs ran in the cluster's worker processes, not in the driver
    assert os.getpid() not in {r["worker"]["pid"] for r in b.values()}
    # everything recorded: the next invocation resumes all without starting a cluster
    from coverage_opt.experiments import executors

    def no_cluster(*args, **kwargs):
        raise AssertionError("a cluster was started with nothing to run")

    monkeypatch.setattr(executors, "map_unordered", no_cluster)
    again = run_experiment(exp, tmp_path / "dask", jobs=2, executor="dask")
    assert again.resumed == 8 and again.completed == 0


# ------------------------------------------------------------------ scheduler + 2 workers
def _wait_for(predicate, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.1)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


@contextlib.contextmanager
def cluster(tmp_path: Path, workers: int = 2):
    """``dask scheduler`` and ``workers`` x ``dask worker`` as separate processes (localhost).

    The scheduler tolerates one worker death per task (``allowed-failures = 1``): a task that
    killed two workers is reported as lost. Yields (address, worker processes).
    """
    env = dict(os.environ, PYTHONPATH=str(ROOT), DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES="1")
    sched_file = tmp_path / "scheduler.json"
    procs: list[subprocess.Popen] = []
    logs = []
    try:
        log = open(tmp_path / "scheduler.log", "w")
        logs.append(log)
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port", "0",
             "--no-dashboard", "--dashboard-address", "127.0.0.1:0",
             "--scheduler-file", str(sched_file)],
            cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT,
        ))
        _wait_for(lambda: sched_file.exists() and sched_file.stat().st_size > 0, 60, "scheduler")
        address = json.loads(sched_file.read_text())["address"]
        for k in range(workers):
            log = open(tmp_path / f"worker{k}.log", "w")
            logs.append(log)
            procs.append(subprocess.Popen(
                [sys.executable, "-m", "dask", "worker", address, "--host", "127.0.0.1",
                 "--nworkers", "1", "--nthreads", "1", "--no-dashboard",
                 "--dashboard-address", "127.0.0.1:0", "--name", f"w{k}",
                 "--local-directory", str(tmp_path / f"w{k}")],
                cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT,
            ))
        with distributed.Client(address, timeout=30) as client:
            client.wait_for_workers(workers, timeout=60)
        yield address, procs[1:]
        with distributed.Client(address, timeout=30) as client:
            client.wait_for_workers(workers, timeout=60)  # restarted after deaths, if any
            client.shutdown()  # the scheduler closes the workers and their nannies
        for proc in procs:
            proc.wait(timeout=30)
    finally:
        for proc in procs:  # only if the clean shutdown above did not happen
            if proc.poll() is None:
                proc.kill()
                proc.wait(timeout=10)
        for log in logs:
            log.close()


def _driver(*argv: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "coverage_opt", *argv], cwd=ROOT,
        env=dict(os.environ, PYTHONPATH=str(ROOT)),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )


def test_scheduler_and_two_workers_as_separate_processes(tmp_path, capsys) -> None:
    marker = tmp_path / "died-once"
    exp = sweep(
        tmp_path, "sq",
        SQUARES.format(n=6, delay=0.4)
        + f'\n[[sweep]]\nkind = "tests.runner_kinds:die_once"\nseeds = [7]\n'
        f'params = {{marker = "{marker}"}}\n',
    )
    out = tmp_path / "remote"
    rec = records_path(out, "sq")
    reference = run_experiment(
        sweep(tmp_path, "ref", SQUARES.format(n=6, delay=0.4)), tmp_path / "ref", jobs=2
    )
    with cluster(tmp_path) as (address, worker_procs):
        # 1. the driver is killed (SIGKILL) mid-sweep, after a few records
        driver = _driver("run", str(exp), "--out", str(out), "--scheduler", address,
                         "--no-progress")
        try:
            _wait_for(lambda: rec.exists() and len(rec.read_bytes().splitlines()) >= 2, 90,
                      "two records")
        finally:
            driver.send_signal(signal.SIGKILL)
            driver.wait(timeout=30)
        first = read_records(rec)
        assert 2 <= len(first) < 13
        # 2. the same command resumes: only the missing runs are run, each recorded once
        code = main(["run", str(exp), "--out", str(out), "--scheduler", address,
                     "--no-progress", "--json"])
        summary = json.loads(capsys.readouterr().out)
        assert code == 0, summary
        assert summary["resumed"] >= len(first) and summary["failed"] == 0
        assert summary["resumed"] + summary["completed"] == summary["total"] == 13
        lines = rec.read_bytes().splitlines()
        records = read_records(rec)
        assert len(lines) == len(records) == 13  # no id written twice

        # the worker that ran die_once died; the run was run again and recorded
        by_id = {r["run_id"]: r for r in records}
        (once,) = [r for r in records if r["kind"] == "tests.runner_kinds:die_once"]
        assert once["result"]["first_attempt_pid"] != once["worker"]["pid"]
        assert marker.exists() and not (out / "sq.errors.jsonl").exists()
        # the runs were spread over both workers (separate processes, none of them the driver)
        pids = {r["worker"]["pid"] for r in records}
        assert len(pids) >= 2 and os.getpid() not in pids

        # same records as the local runner apart from timings/worker/env; artifacts shipped
        # back through the driver, byte for byte the same
        ref = {r["run_id"]: r for r in read_records(reference.records)}
        assert set(ref) < set(by_id)
        assert all(comparable(by_id[k]) == comparable(ref[k]) for k in ref)
        assert artifacts(out) == artifacts(tmp_path / "ref")

        # 3. a run that kills every worker it lands on: lost after 2 deaths, recorded as a
        # failure (retried by the next invocation), the driver goes on
        killer = sweep(tmp_path, "killer", '[[sweep]]\nkind = "tests.runner_kinds:die_always"\n'
                       "seeds = [1]\n")
        result = run_experiment(killer, out, executor="dask", scheduler=address)
        assert result.completed == 0 and result.failed == 1
        assert "KilledWorker" in result.failures[0][1]
        errors = [json.loads(x) for x in (out / "killer.errors.jsonl").read_text().splitlines()]
        assert len(errors) == 1 and "KilledWorker" in errors[0]["error"]
        with distributed.Client(address, timeout=30) as client:  # the nannies restarted both
            client.wait_for_workers(2, timeout=60)
        assert all(p.poll() is None for p in worker_procs)


def test_compare_on_dask_equals_compare_in_process(tmp_path, capsys) -> None:
    suite = tmp_path / "tiny.toml"
    suite.write_text(
        'name = "tiny"\nsolvers = ["interval"]\n[planner]\nsamples = 30\nsample_period = 1.0\n'
        '[[cases]]\nname = "static"\n[cases.segment]\nstart = [0.0, 0.0, 0.0]\n'
        'goal = [6.0, 0.0, 0.0]\n[[cases.obstacles]]\ncenter = [3.0, 0.2]\nradius = 0.3\n'
        '[[cases]]\nname = "free"\n[cases.segment]\nstart = [0.0, 0.0, 0.0]\n'
        'goal = [5.0, 1.0, 0.2]\n'
    )
    assert main(["compare", "--suite", str(suite), "--out", str(tmp_path / "a"), "--quiet"]) == 0
    assert main(["compare", "--suite", str(suite), "--out", str(tmp_path / "b"), "--quiet",
                 "--executor", "dask", "--jobs", "2"]) == 0
    capsys.readouterr()

    def untimed(value):  # every "*time_s" key is a timing (solve, build, fallback planning)
        if isinstance(value, dict):
            return {k: untimed(v) for k, v in value.items() if not k.endswith("time_s")}
        if isinstance(value, list):
            return [untimed(v) for v in value]
        return value

    def records(name: str) -> dict:
        lines = (tmp_path / name / "records.jsonl").read_text().splitlines()
        out = {}
        for line in lines:
            r = untimed(json.loads(line))
            out[(r["scenario"], r["solver"])] = r
        return out

    a, b = records("a"), records("b")
    assert len(a) == 2 and a == b
