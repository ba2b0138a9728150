"""What only a real process shows: exit statuses of the console script, Ctrl-C, SIGTERM and a
closed output pipe (issue 16). A few subprocesses (about 1 s of start-up each)."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
ENV = dict(os.environ, PYTHONPATH=str(ROOT))

pytestmark = pytest.mark.skipif(
    not Path("/proc/self/stat").exists(), reason="POSIX signals, process groups and /proc"
)


def _cli() -> list[str]:
    script = Path(sys.executable).with_name("coverage-opt")
    return [str(script)] if script.exists() else [sys.executable, "-m", "coverage_opt"]


def _slow_experiment(tmp_path: Path, delay: float, count: int = 4) -> Path:
    path = tmp_path / "slow.toml"
    path.write_text(
        "[experiment]\nname = \"slow\"\n[[sweep]]\nkind = \"tests.runner_kinds:square\"\n"
        f"seeds = {{count = {count}}}\nparams = {{delay = {delay}}}\n"
    )
    return path


def _start(argv: list[str], tmp_path: Path) -> subprocess.Popen[str]:
    return subprocess.Popen(
        argv, cwd=tmp_path, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True,
    )


def running_in_group(pgid: int) -> list[int]:
    """Pids of the process group ``pgid`` that are not zombies (Linux ``/proc``)."""
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:  # the process ended meanwhile
            continue
        fields = stat.rsplit(")", 1)[1].split()  # after "pid (comm)": state ppid pgrp ...
        if int(fields[2]) == pgid and fields[0] != "Z":
            pids.append(int(entry.name))
    return pids


def _wait_for(predicate, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.05)
    raise AssertionError("condition not reached in time")


def test_console_script_exit_status_and_one_line(tmp_path: Path) -> None:
    done = subprocess.run(
        [*_cli(), "cover", "--rect", "1", "1", "--radius", "0"], cwd=tmp_path, env=ENV,
        capture_output=True, text=True, timeout=120,
    )
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr == "coverage-opt cover: error: --radius must be finite and > 0, got '0'\n"
    usage = subprocess.run(
        [*_cli(), "cover", "--rect", "1"], cwd=tmp_path, env=ENV, capture_output=True,
        text=True, timeout=120,
    )
    assert usage.returncode == 2 and usage.stderr.count("\n") == 1
    assert usage.stderr.startswith("coverage-opt cover: error: argument --rect")


@pytest.mark.parametrize(("sig", "status", "word", "jobs"), [
    (signal.SIGINT, 130, "interrupted", 2),  # the pool: workers stopped by the runner
    (signal.SIGTERM, 143, "terminated", 1),  # in-process run
])
def test_ctrl_c_and_sigterm_end_a_run_with_one_line(
    tmp_path: Path, sig: signal.Signals, status: int, word: str, jobs: int
) -> None:
    exp = _slow_experiment(tmp_path, delay=30.0, count=4)
    out = tmp_path / "out"
    proc = _start([*_cli(), "run", str(exp), "--out", str(out), "--no-progress",
                   "--jobs", str(jobs)], tmp_path)
    try:
        # the runs have started (the records file exists, locked) and the workers are up
        _wait_for(lambda: (out / "slow.jsonl").exists())
        time.sleep(3.0 if jobs > 1 else 0.5)
        # a terminal's Ctrl-C goes to the whole foreground group; SIGTERM to the runner only
        if sig == signal.SIGINT:
            os.killpg(proc.pid, sig)
        else:
            proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == status, stderr
    assert stderr == f"coverage-opt run: {word}\n"
    assert stdout == ""
    # nothing of the group is left running (zombies waiting for init to reap them are not
    # running), no temporary file is left
    _wait_for(lambda: not running_in_group(proc.pid), timeout=10.0)
    assert [p.name for p in out.rglob("*") if ".tmp" in p.name] == []


def test_broken_pipe_is_a_quiet_exit(tmp_path: Path) -> None:
    # the reader has gone before the first byte is written (as in `coverage-opt ... | true`):
    # every write of the command meets a closed pipe
    proc = subprocess.Popen(
        [*_cli(), "density", "--json"], cwd=tmp_path, env=ENV, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()
    stderr = proc.stderr.read()
    proc.wait(timeout=120)
    assert proc.returncode == 141
    assert stderr == b""


@pytest.mark.skipif(shutil.which("sh") is None, reason="needs a shell")
def test_pipe_into_head_in_a_shell(tmp_path: Path) -> None:
    cli = " ".join(_cli())
    done = subprocess.run(
        ["sh", "-c", f"{cli} density --sizes 1 2 3 5 10 --aspects 1 2 4 | head -n 1"],
        cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=120,
    )
    assert done.returncode == 0
    assert done.stdout.startswith("      x_w")
    assert done.stderr == ""
