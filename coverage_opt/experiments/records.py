"""Records: the JSON-lines file of an experiment's finished runs, read, repaired and appended.

One JSON object per line, each the record of one finished run (``run_id``, the spec, the result,
timings, environment), written with flush + fsync. A kill mid-write can leave a torn *last*
line: readers ignore it and :func:`repair` cuts it off before new lines are appended; a bad line
anywhere else is a :class:`RecordsError`. :func:`lock` holds an advisory lock beside the file so
that two runners never append to it at once.
"""

from __future__ import annotations

import contextlib
import json
import os
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any, TextIO

from coverage_opt.errors import CoverageOptError, InvalidParameterError
from coverage_opt.experiments.spec import Experiment
from coverage_opt.jsonable import dumps_text

__all__ = [
    "SCHEMA_VERSION",
    "RecordsError",
    "records_path",
    "read_records",
    "recorded_ids",
    "repair",
    "append_line",
    "lock",
]

SCHEMA_VERSION = 1
"""Version of the record layout (``schema`` key of every record)."""


class RecordsError(CoverageOptError, ValueError):
    """A records file is corrupt (a line other than the last is not a JSON object)."""


def records_path(out_dir: str | os.PathLike[str], experiment: Experiment | str) -> Path:
    """``OUT/<experiment name>.jsonl``."""
    name = experiment if isinstance(experiment, str) else experiment.name
    return Path(out_dir) / f"{name}.jsonl"


def _scan(path: Path) -> tuple[list[dict[str, Any]], int]:
    """Parse a records file; return (records, byte length of the valid prefix)."""
    if not path.exists():
        return [], 0
    data = path.read_bytes()
    records: list[dict[str, Any]] = []
    pos = 0
    lines = data.split(b"\n")
    for i, raw in enumerate(lines):
        is_last = i == len(lines) - 1
        if is_last and raw == b"":
            break
        try:
            obj = json.loads(raw)
            if not isinstance(obj, dict) or "run_id" not in obj:
                raise ValueError("not a record object")
        except ValueError as exc:
            # A kill mid-write leaves a torn *last* line; anything earlier is corruption.
            if i < len(lines) - 2:
                raise RecordsError(f"{path}: line {i + 1} is not a JSON record ({exc})") from exc
            return records, pos
        if is_last:
            # valid JSON but no trailing newline: keep it, the writer will add the newline
            records.append(obj)
            pos += len(raw)
            break
        records.append(obj)
        pos += len(raw) + 1
    return records, pos


def read_records(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """All records of a JSON-lines file, in file order; a torn last line is ignored.

    When an id occurs more than once (not written by this runner, which never duplicates), the
    last record wins.
    """
    records, _ = _scan(Path(path))
    last: dict[str, dict[str, Any]] = {}
    for rec in records:
        last.pop(rec["run_id"], None)
        last[rec["run_id"]] = rec
    return list(last.values())


def recorded_ids(path: str | os.PathLike[str]) -> set[str]:
    """The run ids recorded in a records file."""
    return {rec["run_id"] for rec in read_records(path)}


def repair(path: Path) -> list[dict[str, Any]]:
    """Cut a torn last line off and make sure the file ends with a newline."""
    records, valid = _scan(path)
    if not path.exists():
        return records
    size = path.stat().st_size
    with open(path, "r+b") as fh:
        if valid < size:
            fh.truncate(valid)
        if valid > 0:
            fh.seek(valid - 1)
            if fh.read(1) != b"\n":
                fh.seek(valid)
                fh.write(b"\n")
        fh.flush()
        os.fsync(fh.fileno())
    return records


def append_line(fh: TextIO, obj: Mapping[str, Any]) -> None:
    """Write ``obj`` as one JSON line and flush it to disk (flush + fsync)."""
    fh.write(dumps_text(obj) + "\n")
    fh.flush()
    os.fsync(fh.fileno())


@contextlib.contextmanager
def lock(path: Path) -> Iterator[None]:
    """Hold an exclusive advisory lock on ``<path>.lock``; a second holder is an error (POSIX)."""
    lock_path = path.with_name(path.name + ".lock")
    fh = open(lock_path, "a+")
    try:
        if os.name == "posix":  # elsewhere no advisory lock: nothing stops a second runner
            import fcntl

            try:
                fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError as exc:
                raise InvalidParameterError(
                    f"another runner is writing {path} (lock {lock_path} is held)"
                ) from exc
        yield
    finally:
        fh.close()
