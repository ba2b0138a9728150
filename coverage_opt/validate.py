"""Number checks shared by every stage: finite, positive, non-negative, integer at least ``k``.

Each function returns the value converted (``float`` or ``int``) or raises
:class:`~coverage_opt.errors.InvalidParameterError` with a one-line message that names the
parameter, says what was expected and repeats what was given, e.g.
``radius must be finite and > 0 [m], got -1.0``. A wrong *type* gets its own message
(``... must be a number, got '1.5'``), so the two failures are never confused.

Library calls take numbers: any real number (Python or numpy scalars, 0-d arrays), never a
``bool``, a string or ``None``. ``text=True`` is for the command line, whose values are strings:
then anything :func:`float` parses is accepted (``"2.5"``, ``"1e3"``).
"""

from __future__ import annotations

import math
import numbers
import re
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from coverage_opt.errors import InvalidParameterError, LimitError
from coverage_opt.types import FloatArray

__all__ = [
    "finite",
    "positive",
    "nonnegative",
    "integer_at_least",
    "finite_array",
    "seed",
    "at_most",
    "path_name",
    "MAX_NAME_LENGTH",
]


def _suffix(unit: str, note: str) -> str:
    return (f" [{unit}]" if unit else "") + (f" ({note})" if note else "")


def _number(value: Any, name: str, text: bool) -> float:
    """``value`` as a float (possibly non-finite); raise if it is not a number."""
    if isinstance(value, bool) or (isinstance(value, str) and not text):
        raise InvalidParameterError(f"{name} must be a number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(f"{name} must be a number, got {value!r}") from exc


def finite(value: Any, name: str, *, unit: str = "", text: bool = False) -> float:
    """``value`` as a finite float.

    Parameters
    ----------
    value : float
        The value to check.
    name : str
        How the message names it (``"Vehicle.radius"``, ``"--radius"``).
    unit : str, optional
        Unit shown in brackets after the requirement (``"m"``, ``"s"``).
    text : bool, optional
        Also accept strings that :func:`float` parses (command-line values).

    Returns
    -------
    float

    Raises
    ------
    InvalidParameterError
        If ``value`` is not a number or not finite.

    Examples
    --------
    >>> finite(2, "x")
    2.0
    >>> finite(float("nan"), "LegFrame.angle", unit="rad")
    Traceback (most recent call last):
    ...
    coverage_opt.errors.InvalidParameterError: LegFrame.angle must be finite [rad], got nan
    """
    v = _number(value, name, text)
    if not math.isfinite(v):
        raise InvalidParameterError(f"{name} must be finite{_suffix(unit, '')}, got {value!r}")
    return v


def positive(
    value: Any,
    name: str,
    *,
    unit: str = "",
    text: bool = False,
    allow_inf: bool = False,
) -> float:
    """``value`` as a float ``> 0``: finite, or ``+inf`` too when ``allow_inf``.

    Parameters are those of :func:`finite`; ``allow_inf`` admits ``+inf`` (an unlimited sensing
    radius, a schedule that never changes).

    Examples
    --------
    >>> positive("2.5", "--radius", text=True)
    2.5
    >>> positive(0.0, "Vehicle.wheelbase", unit="m")
    Traceback (most recent call last):
    ...
    coverage_opt.errors.InvalidParameterError: Vehicle.wheelbase must be finite and > 0 [m], got 0.0
    >>> positive(0, "mean_change", unit="s", allow_inf=True)
    Traceback (most recent call last):
    ...
    coverage_opt.errors.InvalidParameterError: mean_change must be > 0 [s] (or inf), got 0
    """
    v = _number(value, name, text)
    if allow_inf:
        if not v > 0.0:  # also rejects nan
            raise InvalidParameterError(
                f"{name} must be > 0{_suffix(unit, 'or inf')}, got {value!r}"
            )
    elif not (math.isfinite(v) and v > 0.0):
        raise InvalidParameterError(
            f"{name} must be finite and > 0{_suffix(unit, '')}, got {value!r}"
        )
    return v


def nonnegative(value: Any, name: str, *, unit: str = "", text: bool = False) -> float:
    """``value`` as a finite float ``>= 0``; parameters as in :func:`finite`.

    Examples
    --------
    >>> nonnegative(0, "Vehicle.radius", unit="m")
    0.0
    >>> nonnegative(-0.5, "horizon", unit="s")
    Traceback (most recent call last):
    ...
    coverage_opt.errors.InvalidParameterError: horizon must be finite and >= 0 [s], got -0.5
    """
    v = _number(value, name, text)
    if not (math.isfinite(v) and v >= 0.0):
        raise InvalidParameterError(
            f"{name} must be finite and >= 0{_suffix(unit, '')}, got {value!r}"
        )
    return v


def integer_at_least(
    value: Any, name: str, minimum: int, *, text: bool = False, note: str = ""
) -> int:
    """``value`` as an ``int`` ``>= minimum``.

    Library calls need an integer (Python or numpy, not a ``bool``, not a float such as ``3.0``).
    With ``text=True`` any string :func:`float` parses to a whole number is accepted (``"1e7"``).

    Parameters
    ----------
    value : int
        The value to check.
    name : str
        How the message names it.
    minimum : int
        Smallest value allowed.
    text : bool, optional
        Accept command-line strings.
    note : str, optional
        Shown in parentheses after the requirement (``"0: never certify"``).

    Returns
    -------
    int

    Raises
    ------
    InvalidParameterError
        If ``value`` is not an integer or below ``minimum``.

    Examples
    --------
    >>> integer_at_least("1e3", "--max-points", 1, text=True)
    1000
    >>> integer_at_least(2.0, "samples", 2)
    Traceback (most recent call last):
    ...
    coverage_opt.errors.InvalidParameterError: samples must be an integer >= 2, got 2.0
    """
    msg = f"{name} must be an integer >= {minimum}{_suffix('', note)}, got {value!r}"
    if isinstance(value, bool):
        raise InvalidParameterError(msg)
    if isinstance(value, numbers.Integral):
        out = int(value)
    elif text and isinstance(value, str):
        out = _parse_integer(value, msg)
    else:
        raise InvalidParameterError(msg)
    if out < minimum:
        raise InvalidParameterError(msg)
    return out


_INTEGER_TEXT = re.compile(r"\s*[+-]?\d+(?:_\d+)*\s*")
"""Base-10 integer text as :func:`int` reads it (sign, digits, underscores between digits)."""


def _parse_integer(text: str, msg: str) -> int:
    """A whole number from command-line text: ``"12"`` exactly, ``"1e7"`` through float."""
    if _INTEGER_TEXT.fullmatch(text):
        return int(text)  # exact, also beyond float precision
    try:
        v = float(text)
    except ValueError as exc:
        raise InvalidParameterError(msg) from exc
    if not (math.isfinite(v) and v == int(v)):
        raise InvalidParameterError(msg)
    return int(v)


def finite_array(value: ArrayLike, name: str, *, last: int | None = None) -> FloatArray:
    """``value`` as a float array of finite entries, with last dimension ``last`` if given.

    Examples
    --------
    >>> finite_array([[0, 1], [2, 3]], "points", last=2).shape
    (2, 2)
    >>> finite_array([0.0, 1.0, 2.0], "state q", last=4)
    Traceback (most recent call last):
    ...
    coverage_opt.errors.InvalidParameterError: state q must have last dimension 4, got an array \
of shape (3,)
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidParameterError(f"{name} must be numeric, got {value!r}") from exc
    if last is not None and arr.shape[-1:] != (last,):
        raise InvalidParameterError(
            f"{name} must have last dimension {last}, got an array of shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise InvalidParameterError(f"{name} must be finite, got {arr!r}")
    return arr


def seed(value: Any, name: str, *, text: bool = False) -> int:
    """A random seed: an integer ``>= 0`` (what :func:`numpy.random.default_rng` accepts).

    Examples
    --------
    >>> seed(3, "--seed")
    3
    >>> seed("-1", "--seed", text=True)
    Traceback (most recent call last):
    ...
    coverage_opt.errors.InvalidParameterError: --seed must be an integer >= 0, got '-1'
    """
    return integer_at_least(value, name, 0, text=text)


def at_most(count: int | float, limit: int | float, what: str, *, limit_name: str,
            hint: str = "") -> None:
    """Raise :class:`~coverage_opt.errors.LimitError` if ``count`` exceeds ``limit``.

    Called *before* allocating or looping over ``count`` items; the message names the limit and
    how to raise it (``hint``: ``"--max-frames N"``).

    Examples
    --------
    >>> at_most(10, 100, "frames", limit_name="MAX_FRAMES")
    >>> at_most(1e8, 1e5, "--frames 100000000", limit_name="MAX_FRAMES = 100000",
    ...         hint="pass --max-frames N to allow more")
    Traceback (most recent call last):
    ...
    coverage_opt.errors.LimitError: --frames 100000000 exceeds the limit MAX_FRAMES = 100000 \
(pass --max-frames N to allow more)
    """
    if not count <= limit:  # also catches nan
        raise LimitError(
            f"{what} exceeds the limit {limit_name}" + (f" ({hint})" if hint else "")
        )


MAX_NAME_LENGTH = 120
"""Longest name that becomes part of a file name (experiment and single-scenario names); the
file names built from it (``<name>.errors.jsonl``) stay below the usual 255-byte limit."""

_PATH_NAME = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9._-]*")


def path_name(value: Any, name: str) -> str:
    """A name that is used inside a file name: letters, digits, ``.``, ``_``, ``-``.

    No path separators, no NUL, no leading ``.`` (so neither ``..`` nor hidden files), at most
    :data:`MAX_NAME_LENGTH` characters: a name can never make a path leave its folder.

    Examples
    --------
    >>> path_name("patrol-sweep", "experiment.name")
    'patrol-sweep'
    >>> path_name("../../x", "experiment.name")
    Traceback (most recent call last):
    ...
    coverage_opt.errors.InvalidParameterError: experiment.name must be a non-empty string of \
letters, digits, '.', '_', '-' not starting with '.' (at most 120 characters; it is part of a \
file name), got '../../x'
    """
    if (
        not isinstance(value, str)
        or len(value) > MAX_NAME_LENGTH
        or not _PATH_NAME.fullmatch(value)
    ):
        shown = value if not isinstance(value, str) or len(value) <= 80 else value[:77] + "..."
        raise InvalidParameterError(
            f"{name} must be a non-empty string of letters, digits, '.', '_', '-' not starting "
            f"with '.' (at most {MAX_NAME_LENGTH} characters; it is part of a file name), "
            f"got {shown!r}"
        )
    return value
