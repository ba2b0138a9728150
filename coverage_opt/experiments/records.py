"""Records: JSON-lines files of finished runs, read, repaired, locked and appended.

One JSON object per line, each the record of one finished run (``run_id``, the spec, the result,
timings, environment), written with flush + fsync by :class:`RecordsWriter`. The same rules serve
the runner's ``OUT/<experiment>.jsonl`` (:data:`RUN_RECORDS`), its ``OUT/<experiment>.errors.jsonl``
(:data:`ERROR_RECORDS`) and ``coverage-opt compare``'s ``OUT/records.jsonl``
(:data:`COMPARE_RECORDS`); they differ only in the keys a record must have.

**Torn tails.** A kill in the middle of a write can leave the *last* line cut short: it then has
no terminating newline, is not valid JSON, and starts like every line a writer of this module
writes (``{"``). Only such a line is *torn*: readers ignore it and :meth:`RecordsWriter.open`
cuts it off before appending. Any other bad line -- a terminated line that is not a record, a
record with a field of the wrong type, an unterminated last line that cannot be a cut-short
record -- is a :class:`RecordsError` naming the file and the line, and nothing is truncated: a
file that is not a records file is never changed.

**Lock.** :meth:`RecordsWriter.open` holds an exclusive OS lock (``fcntl.flock``) on the records
file itself, not on a separate lock file, so deleting or renaming any other file cannot let two
writers in; a writer also checks before every append that the path still names the file it
locked (a records file deleted or replaced under a running writer stops it with an error). The
file descriptor is not inherited by processes the runner spawns, so workers never hold the lock.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import stat
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from coverage_opt.errors import CoverageOptError, FileAccessError
from coverage_opt.experiments.spec import Experiment
from coverage_opt.fileio import os_reason, read_bytes
from coverage_opt.jsonable import dumps_text, to_jsonable

__all__ = [
    "SCHEMA_VERSION",
    "RecordsError",
    "RecordsLockedError",
    "Layout",
    "RUN_RECORDS",
    "ERROR_RECORDS",
    "COMPARE_RECORDS",
    "records_path",
    "scan_records",
    "read_records",
    "recorded_ids",
    "RecordsWriter",
    "append_line",
]

SCHEMA_VERSION = 1
"""Version of the record layout (``schema`` key of every record)."""

TORN_PREFIX = b'{"'
"""How every line written by :func:`append_line` starts; a torn tail starts the same way."""


class RecordsError(CoverageOptError, ValueError):
    """A records file is corrupt or is not a records file (the message names the line)."""


class RecordsLockedError(CoverageOptError, RuntimeError):
    """Another writer holds the lock of a records file."""


_NONE = type(None)


@dataclass(frozen=True, slots=True)
class Layout:
    """What a line of one kind of records file must hold.

    Attributes
    ----------
    what : str
        How messages name a record (``"run record"``).
    required : tuple of str
        Keys every record has (string values).
    types : mapping
        ``key -> allowed types`` for keys that may be present.
    key : str or None
        The key identifying a record (the last record of an id wins when reading).
    """

    what: str
    required: tuple[str, ...]
    types: Mapping[str, tuple[type, ...]] = field(default_factory=dict)
    key: str | None = None

    def problem(self, obj: Any) -> str | None:
        """Why ``obj`` is not a record of this layout (``None`` if it is one)."""
        if not isinstance(obj, dict):
            return f"a JSON {type(obj).__name__}, not an object"
        for k in self.required:
            if not isinstance(obj.get(k), str) or not obj[k]:
                return f"no {k!r} string"
        for k, allowed in self.types.items():
            if k not in obj:
                continue
            v = obj[k]
            if not isinstance(v, allowed) or (isinstance(v, bool) and bool not in allowed):
                names = " or ".join("null" if t is _NONE else t.__name__ for t in allowed)
                shown = "null" if v is None else type(v).__name__
                return f"field {k!r} is {shown}, expected {names}"
        return None


RUN_RECORDS = Layout(
    "run record",
    ("run_id", "kind"),
    {
        "schema": (int,),
        "status": (str,),
        "scenario_name": (str, _NONE),
        "scenario_path": (str, _NONE),
        "scenario": (dict, _NONE),
        "solver": (str, _NONE),
        "seed": (int, _NONE),
        "params": (dict,),
        "result": (dict,),
        "artifact": (str, _NONE),
        "timings": (dict,),
        "worker": (dict,),
        "env": (dict,),
    },
    key="run_id",
)
"""A line of ``OUT/<experiment>.jsonl`` (what :func:`coverage_opt.experiments.runner.execute`
writes); ``artifact`` must also be a relative path ``artifacts/<name>.json``."""

ERROR_RECORDS = Layout("failure record", ("run_id", "error"))
"""A line of ``OUT/<experiment>.errors.jsonl``."""

COMPARE_RECORDS = Layout("comparison record", ("scenario", "solver"))
"""A line of ``coverage-opt compare``'s ``OUT/records.jsonl``."""


def records_path(out_dir: str | os.PathLike[str], experiment: Experiment | str) -> Path:
    """``OUT/<experiment name>.jsonl``."""
    name = experiment if isinstance(experiment, str) else experiment.name
    return Path(out_dir) / f"{name}.jsonl"


def _artifact_problem(rec: dict[str, Any]) -> str | None:
    rel = rec.get("artifact")
    if rel is None:
        return None
    parts = Path(rel).parts
    if len(parts) != 2 or parts[0] != "artifacts" or parts[1].startswith(".") or "\0" in rel:
        return f"artifact {rel!r} is not of the form 'artifacts/<name>.json'"
    return None


def _torn(tail: bytes) -> bool:
    """Whether an unterminated, unparsable last line can be a record cut short."""
    return tail[: len(TORN_PREFIX)] == TORN_PREFIX[: len(tail)]


def scan_records(
    path: str | os.PathLike[str], layout: Layout = RUN_RECORDS, data: bytes | None = None
) -> tuple[list[dict[str, Any]], int]:
    """Parse a records file: the records in file order and the byte length of the valid prefix.

    The valid prefix excludes a torn tail (see the module docstring); blank lines are skipped.
    A missing file has no records.

    Raises
    ------
    RecordsError
        A line that is not a record of ``layout`` (other than a torn tail).
    FileAccessError
        The file cannot be read.
    """
    p = Path(path)
    if data is None:
        if not p.exists():
            return [], 0
        data = read_bytes(p, "records file")
    records: list[dict[str, Any]] = []
    lines = data.split(b"\n")
    pos = 0
    for i, raw in enumerate(lines):
        last = i == len(lines) - 1
        if last and raw == b"":
            break
        where = f"{p}: line {i + 1}"
        if raw.strip() == b"":
            pos += len(raw) + 1
            continue
        try:
            obj = json.loads(raw)
        except (ValueError, RecursionError) as exc:  # JSONDecodeError, UnicodeDecodeError
            if last and _torn(raw):
                return records, pos  # cut short by a kill mid-write: the writer drops it
            reason = "nested too deeply" if isinstance(exc, RecursionError) else (
                getattr(exc, "msg", None) or "not UTF-8"
            )
            suffix = (
                " and, without a final newline, it is not a record cut short either; the file "
                "is left as it is"
                if last
                else ""
            )
            raise RecordsError(f"{where} is not a JSON {layout.what} ({reason}){suffix}") from exc
        problem = layout.problem(obj)
        if problem is None and layout is RUN_RECORDS:
            problem = _artifact_problem(obj)
        if problem is not None:
            raise RecordsError(f"{where} is not a {layout.what}: {problem}")
        records.append(obj)
        pos += len(raw) + (0 if last else 1)
    return records, pos


def read_records(
    path: str | os.PathLike[str], layout: Layout = RUN_RECORDS
) -> list[dict[str, Any]]:
    """All records of a records file, in file order; a torn last line is ignored.

    When an id occurs more than once (not written by this runner, which never duplicates), the
    last record wins.

    Raises
    ------
    RecordsError
        Any bad line other than a torn tail.
    """
    records, _ = scan_records(path, layout)
    if layout.key is None:
        return records
    last: dict[str, dict[str, Any]] = {}
    for rec in records:
        last.pop(rec[layout.key], None)
        last[rec[layout.key]] = rec
    return list(last.values())


def recorded_ids(path: str | os.PathLike[str]) -> set[str]:
    """The run ids recorded in a records file."""
    return {rec["run_id"] for rec in read_records(path)}


def append_line(fh: Any, obj: Mapping[str, Any]) -> None:
    """Write ``obj`` as one JSON line to a text or binary file and flush it to disk (fsync)."""
    line = dumps_text(obj) + "\n"
    fh.write(line.encode("utf-8") if "b" in getattr(fh, "mode", "") else line)
    fh.flush()
    os.fsync(fh.fileno())


class RecordsWriter:
    """An open, locked, repaired records file, appended one record per call.

    Use :meth:`open` as a context manager::

        with RecordsWriter.open(path, RUN_RECORDS) as writer:
            done = {r["run_id"] for r in writer.records}
            writer.append(record)
    """

    def __init__(self, path: Path, fd: int, layout: Layout, records: list[dict[str, Any]]):
        self.path = path
        self.layout = layout
        self.records = records
        self._fd = fd
        st = os.fstat(fd)
        self._identity = (st.st_dev, st.st_ino)

    @classmethod
    @contextlib.contextmanager
    def open(
        cls, path: str | os.PathLike[str], layout: Layout = RUN_RECORDS, *, lock: bool = True
    ) -> Iterator[RecordsWriter]:
        """Open (creating) ``path``, take its lock, cut a torn tail off, yield the writer.

        Raises
        ------
        RecordsLockedError
            Another writer holds the lock.
        RecordsError
            The file is not a records file of ``layout`` (it is then not changed).
        FileAccessError
            The file cannot be opened (a directory, permission, ...) or is not a regular file.
        """
        p = Path(path)
        flags = os.O_RDWR | os.O_CREAT | os.O_APPEND | getattr(os, "O_CLOEXEC", 0)
        try:
            fd = os.open(p, flags, 0o644)
        except OSError as exc:
            raise FileAccessError(f"cannot open records file {str(p)!r}: {os_reason(exc)}") \
                from exc
        try:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                raise FileAccessError(f"records file {str(p)!r} is not a regular file")
            if lock:
                _lock(fd, p)
            data = _read_all(fd)
            records, valid = scan_records(p, layout, data)
            if valid < len(data):
                os.ftruncate(fd, valid)  # only a torn tail (scan_records refuses anything else)
            if valid > 0 and data[valid - 1 : valid] != b"\n":
                os.write(fd, b"\n")  # a last record without its newline: complete it
            os.fsync(fd)
            writer = cls(p, fd, layout, records)
            yield writer
        finally:
            os.close(fd)

    def check_identity(self) -> None:
        """Raise if the path no longer names the file this writer locked (deleted, replaced)."""
        try:
            st = os.stat(self.path)
            now = (st.st_dev, st.st_ino)
        except FileNotFoundError:
            now = None
        if now != self._identity:
            raise RecordsError(
                f"records file {str(self.path)!r} was deleted or replaced while this runner was "
                "writing it; stopped (the records written so far are in the replaced file)"
            )

    def append(self, obj: Mapping[str, Any]) -> None:
        """Append one record (one JSON line, fsync), after :meth:`check_identity`."""
        problem = self.layout.problem(to_jsonable(dict(obj)))
        if problem is not None:  # a bug of the caller: never write what readers refuse
            raise RecordsError(f"refusing to write a bad {self.layout.what}: {problem}")
        self.check_identity()
        data = (dumps_text(obj) + "\n").encode("utf-8")
        try:
            while data:
                n = os.write(self._fd, data)
                data = data[n:]
            os.fsync(self._fd)
        except OSError as exc:
            raise FileAccessError(
                f"cannot append to records file {str(self.path)!r}: {os_reason(exc)}"
            ) from exc


def _read_all(fd: int) -> bytes:
    os.lseek(fd, 0, os.SEEK_SET)
    chunks: list[bytes] = []
    while True:
        chunk = os.read(fd, 1 << 20)
        if not chunk:
            return b"".join(chunks)
        chunks.append(chunk)


def _lock(fd: int, path: Path) -> None:
    """Take the exclusive lock of an open records file (POSIX ``flock``), or raise."""
    if os.name != "posix":  # pragma: no cover - no advisory lock elsewhere
        return
    import fcntl

    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            raise RecordsLockedError(
                f"another runner is writing {path} (the file is locked); wait for it to finish "
                "or stop it"
            ) from exc
        raise FileAccessError(f"cannot lock records file {str(path)!r}: {os_reason(exc)}") \
            from exc
    st = os.fstat(fd)
    try:
        now = os.stat(path)
    except FileNotFoundError:
        now = None
    if now is None or (now.st_dev, now.st_ino) != (st.st_dev, st.st_ino):
        raise RecordsLockedError(
            f"records file {path} was replaced while this runner opened it; another runner is "
            "probably starting: try again"
        )
