"""Fault tests of the runner (issue 16): kill the parent only, kill the group, delete the lock
(and the records file), torn tails in ``run``, ``compare`` and ``report``, a full disk."""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from coverage_opt.cli import main
from coverage_opt.experiments import runner
from coverage_opt.experiments.records import (
    COMPARE_RECORDS,
    RecordsError,
    RecordsWriter,
    read_records,
)
from coverage_opt.experiments.runner import run_experiment
from coverage_opt.experiments.spec import artifact_name, load_experiment

ROOT = Path(__file__).resolve().parents[2]
ENV = dict(os.environ, PYTHONPATH=str(ROOT))
LINUX = Path("/proc/self/stat").exists()


def _experiment(tmp_path: Path, count: int = 12, delay: float = 0.0, name: str = "sq") -> Path:
    path = tmp_path / f"{name}.toml"
    path.write_text(
        f'[experiment]\nname = "{name}"\n[[sweep]]\nkind = "tests.runner_kinds:square"\n'
        f"seeds = {{count = {count}}}\nparams = {{delay = {delay}}}\n"
    )
    return path


def _gated(tmp_path: Path, count: int = 6, name: str = "sq") -> tuple[Path, Path]:
    """An experiment whose seed 0 finishes at once and whose other seeds wait for the gate."""
    gate = tmp_path / "gate"
    path = tmp_path / f"{name}.toml"
    path.write_text(
        f'[experiment]\nname = "{name}"\n[[sweep]]\nkind = "tests.runner_kinds:gate"\n'
        f'seeds = {{count = {count}}}\nparams = {{gate = "{gate}"}}\n'
    )
    return path, gate


def _lines(path: Path) -> list[str]:
    return [ln for ln in path.read_text().splitlines() if ln.strip()]


def _cmd(exp: Path, out: Path, jobs: int = 2) -> list[str]:
    return [sys.executable, "-m", "coverage_opt", "run", str(exp), "--out", str(out),
            "--jobs", str(jobs), "--no-progress"]


def _wait_for(predicate, timeout: float = 90.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.05)
    raise AssertionError("condition not reached in time")


def _children(pid: int) -> list[int]:
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid and fields[0] != "Z":
                out.append(int(entry.name))
    return out


def _running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not LINUX, reason="reads /proc")
def test_killing_only_the_parent_ends_its_workers_and_resume_works(tmp_path: Path) -> None:
    exp, gate = _gated(tmp_path, count=6)
    out = tmp_path / "out"
    rec = out / "sq.jsonl"
    proc = subprocess.Popen(_cmd(exp, out), cwd=ROOT, env=ENV, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        _wait_for(lambda: rec.exists() and len(_lines(rec)) >= 1)  # seed 0 done, 2 waiting
        workers = [p for p in _children(proc.pid)
                   if "spawn_main" in Path(f"/proc/{p}/cmdline").read_text()]
        assert len(workers) == 2
        proc.send_signal(signal.SIGKILL)  # the parent only, not the group
        proc.wait(timeout=30)
        # the workers notice within a fraction of a second and exit
        _wait_for(lambda: not any(_running(w) for w in workers), timeout=10.0)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
    assert len(read_records(rec)) == 1
    gate.touch()
    done = subprocess.run(_cmd(exp, out), cwd=ROOT, env=ENV, capture_output=True, text=True,
                          timeout=180)
    assert done.returncode == 0, done.stderr  # not "another runner is writing"
    assert "5 new, 1 resumed" in done.stdout
    ids = [json.loads(ln)["run_id"] for ln in _lines(rec)]
    assert len(ids) == 6 == len(set(ids))
    assert [p.name for p in out.rglob("*") if ".tmp" in p.name] == []


def test_the_lock_is_on_the_records_file_itself(tmp_path: Path) -> None:
    exp, gate = _gated(tmp_path, count=6)
    out = tmp_path / "out"
    rec = out / "sq.jsonl"
    first = subprocess.Popen(_cmd(exp, out, jobs=1), cwd=ROOT, env=ENV, start_new_session=True,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for(lambda: rec.exists() and len(_lines(rec)) >= 1)  # holding the lock, waiting
        # no lock file to delete: deleting any other file cannot let a second runner in
        assert [p.name for p in out.iterdir() if p.name.endswith(".lock")] == []
        second = subprocess.run(_cmd(exp, out, jobs=1), cwd=ROOT, env=ENV, capture_output=True,
                                text=True, timeout=120)
        assert second.returncode == 2
        assert second.stderr.startswith("coverage-opt run: error: another runner is writing")
        assert second.stderr.count("\n") == 1
        gate.touch()
        _, err = first.communicate(timeout=120)
    finally:
        if first.poll() is None:
            os.killpg(first.pid, signal.SIGKILL)
    assert first.returncode == 0, err
    ids = [json.loads(ln)["run_id"] for ln in _lines(rec)]
    assert len(ids) == 6 == len(set(ids))  # no duplicates


def test_deleting_the_records_file_under_a_runner_stops_it(tmp_path: Path) -> None:
    exp, gate = _gated(tmp_path, count=6)
    out = tmp_path / "out"
    rec = out / "sq.jsonl"
    proc = subprocess.Popen(_cmd(exp, out, jobs=1), cwd=ROOT, env=ENV, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for(lambda: rec.exists() and len(_lines(rec)) >= 1)
        rec.unlink()
        gate.touch()  # the next finished run finds its records file gone
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 2
    assert "was deleted or replaced while this runner was writing it" in err
    assert err.count("\n") == 1
    # a new runner starts from scratch (the first one's file is gone) and completes
    s = run_experiment(exp, out, jobs=1)
    assert s.ok and s.completed == 6


def test_stale_temporary_artifacts_are_removed_live_ones_kept(tmp_path: Path) -> None:
    exp = _experiment(tmp_path, count=2)
    out = tmp_path / "out"
    spec = load_experiment(exp).runs[0]
    art = out / artifact_name(spec.run_id)
    art.parent.mkdir(parents=True)
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    alive = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        stale = art.with_name(f"{art.name}.tmp{dead.pid}")  # a SIGKILLed writer's leftover
        live = art.with_name(f"{art.name}.tmp{alive.pid}")  # a writer still at work
        other = out / "artifacts" / f"someone-else.json.tmp{dead.pid}"  # not this experiment's
        for p in (stale, live, other):
            p.write_text("{")
        s = run_experiment(exp, out, jobs=1)
    finally:
        alive.kill()
        alive.wait()
    assert s.ok
    assert not stale.exists() and live.exists() and other.exists()


@pytest.mark.skipif(not LINUX, reason="reads /proc/self/fd")
def test_a_full_disk_while_writing_an_artifact_leaves_no_temporary_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    exp = _experiment(tmp_path, count=2)
    out = tmp_path / "out"
    real_fsync = os.fsync

    def fsync(fd: int) -> None:  # the disk fills up while a temporary artifact is written
        if ".tmp" in os.readlink(f"/proc/self/fd/{fd}"):
            raise OSError(errno.ENOSPC, "No space left on device")
        real_fsync(fd)

    monkeypatch.setattr(runner.os, "fsync", fsync)
    s = run_experiment(exp, out, jobs=1)
    assert s.failed == 2 and s.completed == 0
    assert all("No space left" in e for _, e in s.failures)
    assert [p.name for p in out.rglob("*") if ".tmp" in p.name] == []
    monkeypatch.undo()
    s = run_experiment(exp, out, jobs=1)  # space again: the failed runs are retried
    assert s.ok and s.completed == 2


def test_a_full_disk_on_the_records_file_is_one_line_and_resumable(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    exp = _experiment(tmp_path, count=4)
    out = tmp_path / "out"
    rec = out / "sq.jsonl"
    real_write = os.write
    calls = {"n": 0}

    def write(fd: int, data: bytes) -> int:
        if fd > 2 and data.startswith(b'{"schema"'):
            calls["n"] += 1
            if calls["n"] == 3:  # the third record: half of it written, then the disk is full
                real_write(fd, data[: len(data) // 2])
                raise OSError(errno.ENOSPC, "No space left on device")
        return real_write(fd, data)

    monkeypatch.setattr(os, "write", write)
    code = main(["run", str(exp), "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2
    assert err == (f"coverage-opt run: error: cannot append to records file {str(rec)!r}: no "
                   "space left on device\n")
    monkeypatch.undo()
    assert len(read_records(rec)) == 2  # the half line is a torn tail
    s = run_experiment(exp, out, jobs=1)
    assert s.resumed == 2 and s.completed == 2 and len(_lines(rec)) == 4


# ------------------------------------------------------------------------------ torn tails


def test_run_cuts_only_a_torn_tail(tmp_path: Path) -> None:
    exp = _experiment(tmp_path, count=3)
    out = tmp_path / "out"
    run_experiment(exp, out, jobs=1, max_runs=2)
    rec = out / "sq.jsonl"
    good = rec.read_bytes()
    rec.write_bytes(good + b'{"schema":1,"run_id":"sq-no')  # torn by a kill
    s = run_experiment(exp, out, jobs=1)
    assert s.resumed == 2 and s.completed == 1
    assert rec.read_bytes().startswith(good) and len(_lines(rec)) == 3
    # a bad line that is not the tail, or a tail that cannot be a record cut short: refused,
    # the file left as it is
    for bad in (good + b"garbage\n", good[:-1] + b"x\n", b"garbage\n" + good, good + b"notes"):
        rec.write_bytes(bad)
        with pytest.raises(RecordsError):
            run_experiment(exp, out, jobs=1)
        assert rec.read_bytes() == bad


def test_compare_resumes_after_a_torn_tail_and_counts_every_scenario(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    suite = tmp_path / "s.toml"
    suite.write_text(
        'name = "t"\nsolvers = ["interval"]\n[planner]\nsamples = 30\nsample_period = 1.0\n'
        + "".join(
            f'[[cases]]\nname = "c{i}"\n[cases.segment]\nstart = [0.0, 0.0, 0.0]\n'
            f"goal = [{4 + i}.0, 0.3, 0.1]\n"
            for i in range(3)
        )
    )
    out = tmp_path / "out"
    assert main(["compare", "--suite", str(suite), "--out", str(out), "--quiet", "--limit",
                 "2"]) == 0
    path = out / "records.jsonl"
    lines = path.read_bytes().splitlines(keepends=True)
    assert len(lines) == 2
    path.write_bytes(lines[0] + lines[1][:30])  # the second record torn by a kill
    capsys.readouterr()
    assert main(["compare", "--suite", str(suite), "--out", str(out), "--quiet", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["scenarios"] == 3  # was 2 of 3: the new record was appended to the fragment
    recs = read_records(path, COMPARE_RECORDS)
    assert sorted(r["scenario"] for r in recs) == ["c0", "c1", "c2"]
    assert len(path.read_text().splitlines()) == 3


def test_report_ignores_a_torn_tail_and_refuses_a_bad_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    exp = _experiment(tmp_path, count=3)
    rec_dir = tmp_path / "rep" / "records"
    run_experiment(exp, rec_dir, jobs=1)
    rec = rec_dir / "sq.jsonl"
    lines = rec.read_bytes().splitlines(keepends=True)
    argv = ["report", "--rebuild-only", "--experiment", str(exp), "--out", str(tmp_path / "rep"),
            "--json"]
    rec.write_bytes(lines[0] + lines[1] + lines[2][:40])
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["pages"] >= 1
    # the case: a bad second-to-last line, then an unterminated *valid* last line; it
    # used to drop both records and exit 0
    rec.write_bytes(lines[0] + b"garbage\n" + lines[1].rstrip(b"\n"))
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{rec}: line 2 is not a JSON run record" in err


def test_the_writer_refuses_to_write_what_readers_refuse(tmp_path: Path) -> None:
    with RecordsWriter.open(tmp_path / "r.jsonl", COMPARE_RECORDS) as w:
        w.append({"scenario": "a", "solver": "interval"})
        with pytest.raises(RecordsError, match="no 'solver' string"):
            w.append({"scenario": "b"})
    assert len(read_records(tmp_path / "r.jsonl", COMPARE_RECORDS)) == 1
