"""Declarative TOML schemas: field kinds and :func:`validate_table`, independent of any stage.

A schema is a mapping from key to a field description (:class:`Number`, :class:`Integer`,
:class:`String`, :class:`Boolean`, :class:`Vector`, :class:`Rows`, :class:`Table`,
:class:`Tables`) with its type, bounds and default; :func:`validate_table` checks a table
against it. Unknown keys, wrong types, missing required keys and out-of-range values are
:class:`~coverage_opt.errors.ScenarioError`\\ s naming the key, e.g.
``robot.max_steer: expected a number, got 'abc'``. A field kind is any object with ``default``,
``expected`` and ``parse(value, path)``, so a file format can add its own (the scenario sections
of :mod:`coverage_opt.scenario.spec` do).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from coverage_opt.errors import ScenarioError

__all__ = [
    "REQUIRED",
    "got",
    "Number",
    "Integer",
    "String",
    "Boolean",
    "Vector",
    "Rows",
    "Table",
    "Tables",
    "validate_table",
]


class _Required:
    """Sentinel type of :data:`REQUIRED`."""

    def __repr__(self) -> str:
        return "REQUIRED"


REQUIRED: Any = _Required()
"""Default of a field that must be present."""


def got(value: Any) -> str:
    """How a wrong value is shown in a message."""
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return f"an array of {len(value)} element{'s' if len(value) != 1 else ''}"
    return repr(value)


# ====================================================================== field kinds
@dataclass(frozen=True, slots=True)
class Number:
    """A finite real number (TOML integer or float, not a boolean), returned as ``float``.

    ``gt``/``ge``/``lt``/``le`` are optional bounds; ``unit`` is shown in messages.
    """

    default: Any = REQUIRED
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    unit: str = ""

    @property
    def expected(self) -> str:
        parts = []
        if self.gt is not None:
            parts.append(f"> {self.gt:g}")
        if self.ge is not None:
            parts.append(f">= {self.ge:g}")
        if self.lt is not None:
            parts.append(f"< {self.lt:g}")
        if self.le is not None:
            parts.append(f"<= {self.le:g}")
        bounds = (" " + " and ".join(parts)) if parts else ""
        unit = f" {self.unit}" if self.unit else ""
        return f"a number{bounds}{unit}"

    def parse(self, value: Any, path: str) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ScenarioError(f"{path}: expected {self.expected}, got {got(value)}")
        try:
            out = float(value)
        except OverflowError:  # a TOML integer beyond the float range (tomllib allows it)
            raise ScenarioError(
                f"{path}: expected {self.expected}, got an integer of {len(str(abs(value)))} "
                "digits, too large for a float"
            ) from None
        ok = math.isfinite(out)
        ok = ok and (self.gt is None or out > self.gt) and (self.ge is None or out >= self.ge)
        ok = ok and (self.lt is None or out < self.lt) and (self.le is None or out <= self.le)
        if not ok:
            raise ScenarioError(f"{path}: expected {self.expected}, got {value!r}")
        return out


@dataclass(frozen=True, slots=True)
class Integer:
    """A TOML integer (not a float, not a boolean) with optional bounds ``ge``/``le``."""

    default: Any = REQUIRED
    ge: int | None = None
    le: int | None = None

    @property
    def expected(self) -> str:
        parts = [f">= {self.ge}"] if self.ge is not None else []
        parts += [f"<= {self.le}"] if self.le is not None else []
        return "an integer" + ((" " + " and ".join(parts)) if parts else "")

    def parse(self, value: Any, path: str) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ScenarioError(f"{path}: expected {self.expected}, got {got(value)}")
        if (self.ge is not None and value < self.ge) or (self.le is not None and value > self.le):
            raise ScenarioError(f"{path}: expected {self.expected}, got {value!r}")
        return int(value)


@dataclass(frozen=True, slots=True)
class String:
    """A TOML string, optionally one of ``choices``; must not be empty."""

    default: Any = REQUIRED
    choices: tuple[str, ...] | None = None

    @property
    def expected(self) -> str:
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        return "a non-empty string"

    def parse(self, value: Any, path: str) -> str:
        if not isinstance(value, str) or not value.strip():
            raise ScenarioError(f"{path}: expected {self.expected}, got {got(value)}")
        if self.choices is not None and value not in self.choices:
            raise ScenarioError(f"{path}: expected {self.expected}, got {value!r}")
        return value


@dataclass(frozen=True, slots=True)
class Boolean:
    """A TOML boolean."""

    default: Any = REQUIRED

    @property
    def expected(self) -> str:
        return "true or false"

    def parse(self, value: Any, path: str) -> bool:
        if not isinstance(value, bool):
            raise ScenarioError(f"{path}: expected {self.expected}, got {got(value)}")
        return value


@dataclass(frozen=True, slots=True)
class Vector:
    """An array of ``length`` finite numbers, returned as a tuple of floats.

    ``names`` label the components in messages (e.g. ``("x [m]", "y [m]", "theta [rad]")``).
    """

    length: int
    default: Any = REQUIRED
    names: tuple[str, ...] = ()

    @property
    def expected(self) -> str:
        label = f" [{', '.join(self.names)}]" if self.names else ""
        return f"an array of {self.length} numbers{label}"

    def parse(self, value: Any, path: str) -> tuple[float, ...]:
        if not isinstance(value, list) or len(value) != self.length:
            raise ScenarioError(f"{path}: expected {self.expected}, got {got(value)}")
        return tuple(Number().parse(v, f"{path}[{i}]") for i, v in enumerate(value))


@dataclass(frozen=True, slots=True)
class Rows:
    """An array of arrays of ``length`` numbers each (a table of rows), as a tuple of tuples."""

    length: int
    default: Any = REQUIRED
    names: tuple[str, ...] = ()

    @property
    def expected(self) -> str:
        return f"an array of rows, each {Vector(self.length, names=self.names).expected}"

    def parse(self, value: Any, path: str) -> tuple[tuple[float, ...], ...]:
        if not isinstance(value, list):
            raise ScenarioError(f"{path}: expected {self.expected}, got {got(value)}")
        row = Vector(self.length, names=self.names)
        return tuple(row.parse(v, f"{path}[{i}]") for i, v in enumerate(value))


@dataclass(frozen=True, slots=True)
class Table:
    """A TOML table validated against ``schema``; returns the dict of validated values."""

    schema: Mapping[str, Any]
    default: Any = REQUIRED

    @property
    def expected(self) -> str:
        return "a table"

    def parse(self, value: Any, path: str) -> dict[str, Any]:
        return validate_table(value, self.schema, path)


@dataclass(frozen=True, slots=True)
class Tables:
    """An array of TOML tables (``[[name]]``), each validated against ``schema``."""

    schema: Mapping[str, Any]
    default: Any = REQUIRED

    @property
    def expected(self) -> str:
        return "an array of tables"

    def parse(self, value: Any, path: str) -> tuple[dict[str, Any], ...]:
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise ScenarioError(f"{path}: expected {self.expected}, got {got(value)}")
        return tuple(validate_table(v, self.schema, f"{path}[{i}]") for i, v in enumerate(value))


def validate_table(table: Any, schema: Mapping[str, Any], path: str = "") -> dict[str, Any]:
    """Validate one TOML table against a schema ``{key: field}``.

    Parameters
    ----------
    table : Any
        The parsed TOML value (must be a ``dict``).
    schema : mapping of str to field
        Field descriptions (:class:`Number`, :class:`Vector`, ...). A field whose ``default`` is
        :data:`REQUIRED` must be present; otherwise a missing key takes its default.
    path : str
        Dotted location of the table, used as the prefix of every message (``""`` = top level).

    Returns
    -------
    dict
        Every schema key mapped to its validated value (or default).

    Raises
    ------
    ScenarioError
        Naming the key: not a table, unknown key (with the expected keys and a close match),
        missing required key, wrong type or out-of-range value.

    Examples
    --------
    >>> validate_table({"speed": 2}, {"speed": Number(gt=0.0), "name": String(default="x")})
    {'speed': 2.0, 'name': 'x'}
    >>> validate_table({"sped": 2}, {"speed": Number(gt=0.0)}, "robot")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    coverage_opt.errors.ScenarioError: robot.sped: unknown key (...; did you mean 'speed'?)
    """
    where = path or "scenario"
    if not isinstance(table, dict):
        raise ScenarioError(f"{where}: expected a table, got {got(table)}")
    prefix = f"{path}." if path else ""
    for key in table:
        if key not in schema:
            close = difflib.get_close_matches(str(key), list(schema), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ScenarioError(
                f"{prefix}{key}: unknown key (expected one of: {', '.join(sorted(schema))}{hint})"
            )
    out: dict[str, Any] = {}
    for key, spec in schema.items():
        if key in table:
            out[key] = spec.parse(table[key], f"{prefix}{key}")
        elif spec.default is REQUIRED:
            raise ScenarioError(f"{prefix}{key}: missing required key (expected {spec.expected})")
        else:
            default = spec.default
            if isinstance(spec, Table) and isinstance(default, dict):
                default = spec.parse(default, f"{prefix}{key}")  # absent table: its defaults
            out[key] = default
    return out
