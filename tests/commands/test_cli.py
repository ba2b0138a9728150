"""Command-line frame: help, version, and the error contract (one line, exit status 2)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from coverage_opt import __version__
from coverage_opt.cli import COMMANDS, build_parser, main


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--version"]) == 0
    assert __version__ in capsys.readouterr().out


def test_every_command_is_registered() -> None:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert sorted(sub.choices) == sorted(COMMANDS)


def test_missing_command_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("coverage-opt: error: ")


def test_import_stays_light() -> None:
    code = (
        "import sys, coverage_opt, coverage_opt.cli; "
        "heavy = [m for m in ('casadi', 'cvxpy', 'matplotlib') if m in sys.modules]; "
        "print(','.join(heavy))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
