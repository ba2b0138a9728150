"""CLI fuzz suite (issue 16): every case of :mod:`.cases` through ``coverage_opt.cli.main``.

In-process (a subprocess costs ~1 s of start-up per case): stdout and stderr are captured, the
case runs in an empty working folder, and the fixture folder is hashed before and after. Each
case is bounded by a timer (a hang fails the case instead of the session). The subprocess-only
behaviours (signals, broken pipes, the console script's exit status) are in
``test_cli_signals.py``.
"""

from __future__ import annotations

import re
import shlex
import signal
from collections import Counter
from contextlib import contextmanager
from pathlib import Path

import pytest

from coverage_opt.cli import COMMANDS, main
from tests.cli_fuzz.cases import CASES, Case
from tests.cli_fuzz.fixtures import Fixtures, build, long_name, snapshot

CASE_TIMEOUT_S = 60.0
"""A case that runs longer is a hang (the slowest accepted case takes a few seconds)."""


class CaseTimeout(Exception):
    """Raised in the main thread by the case timer."""


@contextmanager
def time_limit(seconds: float):
    def fire(signum, frame):
        raise CaseTimeout(f"case still running after {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, fire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


@pytest.fixture(scope="session")
def fx(tmp_path_factory: pytest.TempPathFactory) -> Fixtures:
    return build(tmp_path_factory.mktemp("fuzz-fixtures"))


class _Names(dict):
    def __init__(self, fx: Fixtures, out: Path, cwd: Path):
        super().__init__(
            out=str(out), cwd=str(cwd), root=str(fx.root), long=long_name(fx.root)[:-5],
            long_base="x" * 300,
        )
        self.fx = fx

    def __missing__(self, key: str) -> str:
        return getattr(self.fx, key)


def argv_of(case: Case, fx: Fixtures, out: Path, cwd: Path) -> list[str]:
    return shlex.split(case.argv.format_map(_Names(fx, out, cwd)))


def run_case(case: Case, fx: Fixtures, tmp: Path, capsys: pytest.CaptureFixture[str],
             monkeypatch: pytest.MonkeyPatch) -> tuple[int, str, str, Path, Path]:
    out, cwd = tmp / "out", tmp / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    if case.setup is not None:
        case.setup(out, fx)
    argv = argv_of(case, fx, out, cwd)
    capsys.readouterr()
    with time_limit(CASE_TIMEOUT_S):
        code = main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err, out, cwd


def test_the_fuzz_set_covers_every_subcommand_with_enough_cases() -> None:
    assert len(CASES) >= 150
    assert len({c.id for c in CASES}) == len(CASES)
    per_command = Counter(c.command for c in CASES)
    assert set(COMMANDS) <= set(per_command), set(COMMANDS) - set(per_command)
    assert min(per_command[c] for c in COMMANDS) >= 10, per_command
    outcomes = Counter(c.expect for c in CASES)
    assert outcomes["error"] >= 100 and outcomes["ok"] >= 25, outcomes


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_cli_case(case: Case, fx: Fixtures, tmp_path: Path,
                  capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    before = snapshot(fx.root)
    out = tmp_path / "out"
    if case.setup is not None:
        case.setup(out, fx)
    kept = {k: (out / k).read_bytes() for k in case.keep}
    # run_case must not call setup a second time
    code, stdout, stderr, out, cwd = run_case(
        Case(case.id, case.argv, case.expect), fx, tmp_path, capsys, monkeypatch
    )
    assert "Traceback" not in stderr and "internal error" not in stderr, stderr
    assert snapshot(fx.root) == before, "a fixture (input) file changed"
    assert list(cwd.iterdir()) == [], "files written outside the output folder"
    for k, data in kept.items():
        assert (out / k).read_bytes() == data, f"{k} changed"
    if case.expect == "error":
        lines = stderr.splitlines()
        assert code == 2, (code, stderr)
        assert len(lines) == 1, stderr
        cmd = case.command if case.command in COMMANDS else ""
        prefix = f"coverage-opt {cmd}".strip() + ": error: "
        assert lines[0].startswith(prefix), lines[0]
        assert re.search(case.match, lines[0]), (case.match, lines[0])
        assert stdout == ""
    else:
        assert code == 0, (code, stderr)
        assert "error" not in stderr.lower(), stderr
        assert re.search(case.match, stdout), (case.match, stdout[:500])
        for name in case.creates:
            assert (out / name).is_file() and (out / name).stat().st_size > 0, name
        leftovers = [p.name for p in out.rglob("*") if ".tmp" in p.name] if out.exists() else []
        assert leftovers == [], leftovers


@pytest.mark.parametrize("where", ["mkdir", "replace"])
def test_an_unwritable_output_folder_is_one_line(
    where: str, tmp_path: Path, capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # as root no folder is read-only, so the refusal is simulated where the OS would give it:
    # making the folder, or renaming the finished temporary file into it
    import errno
    import os

    def denied(*args, **kwargs):
        raise PermissionError(errno.EACCES, "Permission denied")

    if where == "mkdir":
        monkeypatch.setattr(Path, "mkdir", denied)
    else:
        monkeypatch.setattr(os, "replace", denied)
    target = tmp_path / "ro" / "d.json"
    assert main(["density", "--sizes", "1", "--output", str(target)]) == 2
    err = capsys.readouterr().err
    assert err == f"coverage-opt density: error: cannot write --output {str(target)!r}: " \
        "permission denied\n"
    assert not any(".tmp" in p.name for p in tmp_path.rglob("*"))
