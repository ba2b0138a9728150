"""File access of the command line and the runner: one-line errors, outputs that spare inputs.

Every file the package reads for a user (scenario, experiment, suite, region, run document,
bench results, records) and every file it writes (JSON, CSV, GeoJSON, GIF, PDF, records,
artifacts) goes through these helpers, so that the operating system's failures -- missing file,
a directory given as a file, permission denied, a name too long, no space left, text that is not
UTF-8, JSON nested too deeply -- become a :class:`~coverage_opt.errors.CoverageOptError` whose
one-line message names the file and the reason (the CLI prints it and exits with status 2).

Outputs never destroy inputs: :func:`check_outputs` refuses an output path that resolves to an
input file (or to another output), and :func:`write_text` / :func:`atomic_output` write a
temporary file beside the target and rename it over the target only when complete, so a failed
write (a full disk, Ctrl-C) leaves the previous file as it was and no temporary file behind.

Library code that is not a reader or writer of user files does not use this module.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import tomllib
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

from coverage_opt.errors import CoverageOptError, FileAccessError

__all__ = [
    "os_reason",
    "read_bytes",
    "read_text",
    "read_json",
    "read_toml",
    "loads_json",
    "check_outputs",
    "prepare_output",
    "prepare_dir",
    "write_text",
    "atomic_output",
]

_REASONS: dict[int, str] = {
    errno.ENOENT: "not found",
    errno.EISDIR: "is a directory, expected a file",
    errno.ENOTDIR: "a parent of the path is not a directory",
    errno.EACCES: "permission denied",
    errno.EPERM: "operation not permitted",
    errno.ENAMETOOLONG: "file name too long",
    errno.ENOSPC: "no space left on device",
    errno.EDQUOT: "disk quota exceeded",
    errno.EROFS: "read-only file system",
    errno.ELOOP: "too many levels of symbolic links",
    errno.EEXIST: "file exists",
    errno.EFBIG: "file too large",
    errno.EIO: "input/output error",
}


def os_reason(exc: OSError) -> str:
    """A short lower-case reason for an :class:`OSError` (``"permission denied"``).

    Examples
    --------
    >>> os_reason(IsADirectoryError(errno.EISDIR, "Is a directory"))
    'is a directory, expected a file'
    """
    if exc.errno in _REASONS:
        return _REASONS[exc.errno]
    text = exc.strerror or str(exc) or type(exc).__name__
    return " ".join(text.split()).lower()


def _fail(
    error: type[CoverageOptError], what: str, path: str | os.PathLike[str], reason: str
) -> CoverageOptError:
    return error(f"{what} {os.fspath(path)!r}: {reason}")


def read_bytes(
    path: str | os.PathLike[str], what: str, *, error: type[CoverageOptError] = FileAccessError
) -> bytes:
    """The bytes of a file; an OS failure is an ``error`` naming ``what`` and the path."""
    try:
        return Path(path).read_bytes()
    except OSError as exc:
        raise _fail(error, f"cannot read {what}", path, os_reason(exc)) from exc


def read_text(
    path: str | os.PathLike[str], what: str, *, error: type[CoverageOptError] = FileAccessError
) -> str:
    """The UTF-8 text of a file.

    Parameters
    ----------
    path : path
        The file.
    what : str
        What the file is, for the message (``"scenario file"``).
    error : CoverageOptError subclass
        The class raised (the reader's own: ``ScenarioError``, ``InvalidRegionError``, ...).

    Raises
    ------
    CoverageOptError
        ``cannot read scenario file 'x.toml': is a directory, expected a file``; text that is not
        UTF-8: ``scenario file 'x.toml' is not UTF-8 text (byte 0xff at offset 1)``.
    """
    data = read_bytes(path, what, error=error)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise _fail(
            error,
            what,
            path,
            f"not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})",
        ) from exc


def loads_json(text: str | bytes, where: str, *, error: type[CoverageOptError]) -> Any:
    """``json.loads`` whose failures (syntax, nesting too deep) are one-line ``error``\\ s."""
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise error(f"{where}: not valid JSON ({exc.msg} at line {exc.lineno})") from exc
    except UnicodeDecodeError as exc:
        raise error(f"{where}: not UTF-8 text (offset {exc.start})") from exc
    except RecursionError as exc:
        raise error(f"{where}: JSON nested too deeply to read") from exc


def read_json(
    path: str | os.PathLike[str], what: str, *, error: type[CoverageOptError] = FileAccessError
) -> Any:
    """The JSON document of a UTF-8 file (see :func:`read_text`, :func:`loads_json`)."""
    text = read_text(path, what, error=error)
    return loads_json(text, f"{what} {os.fspath(path)!r}", error=error)


def read_toml(
    path: str | os.PathLike[str], what: str, *, error: type[CoverageOptError] = FileAccessError
) -> dict[str, Any]:
    """The TOML document of a UTF-8 file (see :func:`read_text`)."""
    text = read_text(path, what, error=error)
    where = f"{what} {os.fspath(path)!r}"
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{where} is not valid TOML: {exc}") from exc
    except RecursionError as exc:
        raise error(f"{where}: TOML nested too deeply to read") from exc


def _same_file(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:  # one of them does not exist (yet): compare the resolved paths
        try:
            return a.resolve() == b.resolve()
        except (OSError, RuntimeError):
            return False


def check_outputs(
    outputs: Mapping[str, str | os.PathLike[str]],
    inputs: Iterable[str | os.PathLike[str] | None] = (),
) -> None:
    """Refuse an output path that is an input file or another output (after symlinks).

    Parameters
    ----------
    outputs : mapping
        ``{"--json": path, ...}``: how the message names each output, and its path.
    inputs : iterable of path or None
        Files the command reads (``None`` entries are skipped).

    Raises
    ------
    FileAccessError
        ``--json 's.toml' is the input file 's.toml': refusing to overwrite an input``.

    Examples
    --------
    >>> check_outputs({"--out": "a.gif"}, ["b.json"])
    >>> check_outputs({"--out": "x/../b.json"}, ["b.json"])
    Traceback (most recent call last):
    ...
    coverage_opt.errors.FileAccessError: --out 'x/../b.json' is the input file 'b.json': \
refusing to overwrite an input
    """
    ins = [Path(p) for p in inputs if p is not None]
    seen: list[tuple[str, Path]] = []
    for name, raw in outputs.items():
        out = Path(raw)
        for inp in ins:
            if _same_file(out, inp):
                raise FileAccessError(
                    f"{name} {os.fspath(raw)!r} is the input file {os.fspath(inp)!r}: refusing to "
                    "overwrite an input"
                )
        for other, path in seen:
            if _same_file(out, path):
                raise FileAccessError(
                    f"{name} {os.fspath(raw)!r} is the same file as {other} {os.fspath(path)!r}"
                )
        seen.append((name, out))


def prepare_output(path: str | os.PathLike[str], what: str) -> Path:
    """Make the parent folder of an output file; refuse a directory at the path itself.

    Raises
    ------
    FileAccessError
        ``cannot write --out 'x/y.gif': permission denied`` (parent not creatable), ``... is a
        directory, expected a file``.
    """
    p = Path(path)
    if p.is_dir():
        raise _fail(FileAccessError, f"cannot write {what}", p, _REASONS[errno.EISDIR])
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
    except FileExistsError as exc:  # a parent of the path is a file
        blocker = next((q for q in p.parents if q.exists() and not q.is_dir()), p.parent)
        raise _fail(
            FileAccessError, f"cannot write {what}", p, f"{os.fspath(blocker)!r} is not a directory"
        ) from exc
    except OSError as exc:
        raise _fail(FileAccessError, f"cannot write {what}", p, os_reason(exc)) from exc
    return p


def prepare_dir(path: str | os.PathLike[str], what: str) -> Path:
    """Make an output folder (and its parents); a clear error when that is impossible."""
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except FileExistsError as exc:
        raise _fail(FileAccessError, f"cannot use {what}", p, "exists and is not a directory") \
            from exc
    except OSError as exc:
        raise _fail(FileAccessError, f"cannot create {what}", p, os_reason(exc)) from exc
    return p


def _tmp_name(p: Path) -> Path:
    """``dir/.name.tmpPID.ext``: hidden, per process, and with the target's extension (writers
    such as Pillow choose the format from it)."""
    return p.with_name(f".{p.stem}.tmp{os.getpid()}{p.suffix}")


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike[str], what: str) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it over ``path`` when the block succeeds.

    The temporary file is removed on every exit path (exception, Ctrl-C); an OS failure while
    writing or renaming is a :class:`~coverage_opt.errors.FileAccessError` naming ``what``.
    """
    target = prepare_output(path, what)
    tmp = _tmp_name(target)
    try:
        try:
            yield tmp
            os.replace(tmp, target)
        except OSError as exc:
            raise _fail(FileAccessError, f"cannot write {what}", target, os_reason(exc)) from exc
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def write_text(path: str | os.PathLike[str], text: str, what: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically (see :func:`atomic_output`); return the path."""
    with atomic_output(path, what) as tmp:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
    return Path(path)
