"""JSON output for the records, the run artifacts and every ``--json``: one fast encoder.

:func:`dumps` encodes with `orjson <https://github.com/ijl/orjson>`_, which writes numpy arrays
and scalars directly (``OPT_SERIALIZE_NUMPY``, C code, no intermediate Python lists), so a
10^5-waypoint patrol is written in a tenth of a second instead of the seconds that the recursive
conversion took. :func:`to_jsonable` is the plain-Python conversion it replaced: it stays as the
*reference* the tests compare :func:`dumps` against, and as the path for the few values orjson
does not take (see below).

What comes out, and how it relates to the reference (``json.dumps(to_jsonable(obj),
allow_nan=False)``): the same JSON values, written compactly (or indented by 2 spaces).

* **Non-finite floats** (NaN, +inf, -inf) become ``null``, in Python floats, numpy scalars and
  inside arrays alike -- what :func:`to_jsonable` always did (JSON has no inf/nan; a caller that
  must keep an infinity encodes it explicitly, e.g. as a string).
* numpy arrays become nested lists, numpy scalars numbers/booleans, tuples lists, dataclasses
  objects. Arrays orjson cannot read in place (not C-contiguous, 0-d, object dtype) are
  converted by the ``default`` hook first; anything else unsupported raises ``TypeError`` as
  before.
* **ASCII only**, as ``json.dumps`` with its default ``ensure_ascii``: non-ASCII characters in
  strings are written as ``\\uXXXX`` escapes, so a file reads the same under any locale.
* Floats are written in their shortest round-trip form (``1e-05`` may come out as
  ``0.00001``): the same float64 values. One difference from the reference: a ``float32`` value
  is written in float32's shortest form (``0.1``) where the reference wrote its float64 widening
  (``0.10000000149011612``); the package writes no float32 data.
* **Fallback to the reference encoder** only for what orjson refuses but the standard library
  accepts: Python integers beyond 64 bits (e.g. a ``SeedSequence`` entropy), dict keys that
  are not strings (the reference writes ``str(key)``) and arrays in foreign byte order. Such a
  document is encoded by ``json.dumps(to_jsonable(obj))`` -- today's output, at today's
  speed. The package's own documents never take it (checked in ``tests/test_jsonable.py``).
"""

from __future__ import annotations

import json
import math
import re
import sys
from typing import IO, Any

import numpy as np
import orjson

__all__ = ["dumps", "dumps_text", "print_json", "to_jsonable"]

_OPTIONS = orjson.OPT_SERIALIZE_NUMPY
_NON_ASCII = re.compile(r"[^\x00-\x7f]")


def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays, tuples and non-finite floats to plain JSON values.

    The reference conversion (plain Python, recursive); :func:`dumps` gives the same JSON
    values much faster. Non-finite floats become ``None`` (JSON has no inf/nan) -- callers
    that need to keep infinities must encode them explicitly.
    """
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        value = float(obj)
        return value if math.isfinite(value) else None
    return obj


def _default(obj: Any) -> Any:
    """orjson's hook for the values it does not encode natively (see the module docstring)."""
    if isinstance(obj, np.ndarray):
        if obj.ndim == 0 or obj.dtype.kind not in "biuf":
            return obj.tolist()
        return np.ascontiguousarray(obj)  # not C-contiguous: a C-contiguous copy
    if isinstance(obj, np.generic):  # numpy scalars orjson does not take (e.g. float128)
        return to_jsonable(obj.item())
    if isinstance(obj, tuple):  # NamedTuple and other tuple subclasses
        return list(obj)
    if isinstance(obj, float):  # float subclasses
        value = float(obj)
        return value if math.isfinite(value) else None
    if isinstance(obj, int):  # int subclasses that are not enums
        return int(obj)
    raise TypeError(f"Type is not JSON serializable: {type(obj).__name__}")


def _escape(match: re.Match[str]) -> str:
    code = ord(match.group())
    if code < 0x10000:
        return f"\\u{code:04x}"
    code -= 0x10000
    return f"\\u{0xD800 + (code >> 10):04x}\\u{0xDC00 + (code & 0x3FF):04x}"


def dumps(obj: Any, *, indent: bool = False) -> bytes:
    """Encode ``obj`` as ASCII JSON bytes (compact, or indented by 2 spaces).

    Parameters
    ----------
    obj : any
        Dicts, lists, tuples, strings, numbers, booleans, ``None``, numpy arrays and scalars,
        dataclasses.
    indent : bool
        Indent nested values by 2 spaces (for files meant to be read by people).

    Returns
    -------
    bytes
        Valid JSON (no NaN/Infinity tokens: non-finite floats are ``null``), ASCII only.

    Raises
    ------
    TypeError
        A value that is not JSON-able (as ``json.dumps`` would).
    """
    option = _OPTIONS | (orjson.OPT_INDENT_2 if indent else 0)
    try:
        data = orjson.dumps(obj, default=_default, option=option)
    except orjson.JSONEncodeError:
        # ints beyond 64 bits, non-string keys (and the errors the reference raises too)
        text = json.dumps(
            to_jsonable(obj), allow_nan=False, indent=2 if indent else None,
            separators=(",", ": ") if indent else (",", ":"),
        )
        return text.encode("ascii")
    if not data.isascii():
        data = _NON_ASCII.sub(_escape, data.decode("utf-8")).encode("ascii")
    return data


def dumps_text(obj: Any, *, indent: bool = False) -> str:
    """:func:`dumps` as a ``str`` (for text files and streams)."""
    return dumps(obj, indent=indent).decode("ascii")


def print_json(obj: Any, stream: IO[str] | None = None) -> None:
    """Write ``obj`` as one JSON document and a newline on ``stream`` (default stdout).

    The bytes go straight to the stream's binary buffer when it has one (after flushing what
    was written as text before), so a large document is not copied into a ``str`` first.
    """
    out = sys.stdout if stream is None else stream
    data = dumps(obj) + b"\n"
    buffer = getattr(out, "buffer", None)
    if buffer is None:
        out.write(data.decode("ascii"))
        out.flush()
        return
    out.flush()
    buffer.write(data)
    buffer.flush()
