"""coverage_opt.fileio: one-line errors for OS failures, outputs that never replace inputs."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from coverage_opt.errors import FileAccessError, ScenarioError
from coverage_opt.fileio import (
    atomic_output,
    check_outputs,
    prepare_dir,
    prepare_output,
    read_json,
    read_text,
    read_toml,
    write_text,
)


def test_read_errors_name_the_file_and_the_reason(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match=r"cannot read scenario file '.*nope': not found"):
        read_text(tmp_path / "nope", "scenario file", error=ScenarioError)
    with pytest.raises(FileAccessError, match="is a directory, expected a file"):
        read_text(tmp_path, "run file")
    with pytest.raises(FileAccessError, match="file name too long"):
        read_text(tmp_path / ("x" * 300), "run file")
    with pytest.raises(FileAccessError, match="a parent of the path is not a directory"):
        (tmp_path / "f").write_text("x")
        read_text(tmp_path / "f" / "g", "run file")
    (tmp_path / "latin1").write_bytes(b"caf\xe9")
    with pytest.raises(FileAccessError, match=r"not UTF-8 text \(byte 0xe9 at offset 3\)"):
        read_text(tmp_path / "latin1", "run file")


def test_nesting_and_syntax_errors_are_one_line(tmp_path: Path) -> None:
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(FileAccessError, match="nested too deeply"):
        read_json(deep, "run file")
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    with pytest.raises(FileAccessError, match="not valid JSON"):
        read_json(bad, "run file")
    toml = tmp_path / "deep.toml"
    toml.write_text("x = " + "[" * 50_000 + "]" * 50_000)
    with pytest.raises(ScenarioError, match="TOML"):
        read_toml(toml, "scenario file", error=ScenarioError)


def test_outputs_may_not_be_inputs_or_each_other(tmp_path: Path) -> None:
    inp = tmp_path / "s.toml"
    inp.write_text("x")
    link = tmp_path / "link.json"
    os.symlink(inp, link)
    with pytest.raises(FileAccessError, match="is the input file"):
        check_outputs({"--json": link}, [inp])  # through a symlink
    with pytest.raises(FileAccessError, match="is the input file"):
        check_outputs({"--json": tmp_path / "sub" / ".." / "s.toml"}, [inp])
    with pytest.raises(FileAccessError, match="same file as --json"):
        check_outputs({"--json": tmp_path / "a", "--csv": tmp_path / "a"}, [inp])
    check_outputs({"--json": tmp_path / "a", "--csv": tmp_path / "b"}, [inp, None])
    assert inp.read_text() == "x"


def test_atomic_writes_leave_the_old_file_or_the_new_one_and_no_temporary(
    tmp_path: Path,
) -> None:
    target = tmp_path / "out" / "r.json"
    write_text(target, "old", "--json")
    with pytest.raises(RuntimeError), atomic_output(target, "--json") as tmp:
        tmp.write_text("half")
        assert tmp.suffix == ".json" and tmp.parent == target.parent
        raise RuntimeError("the disk is full")
    assert target.read_text() == "old"
    assert sorted(p.name for p in target.parent.iterdir()) == ["r.json"]
    write_text(target, "new", "--json")
    assert target.read_text() == "new"


def test_output_folders(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("x")
    with pytest.raises(FileAccessError, match="exists and is not a directory"):
        prepare_dir(tmp_path / "file", "--out")
    with pytest.raises(FileAccessError, match="is a directory"):
        prepare_output(tmp_path, "--out")
    with pytest.raises(FileAccessError, match="cannot write --out .*file' is not a directory"):
        prepare_output(tmp_path / "file" / "x.gif", "--out")
    with pytest.raises(FileAccessError, match="cannot write --out"):
        prepare_output(tmp_path / "file" / "sub" / "x.gif", "--out")
    assert prepare_dir(tmp_path / "a" / "b", "--out").is_dir()
