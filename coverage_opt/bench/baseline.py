"""The baseline of benchmark *ratios* and the regression check of ``coverage-opt bench --check``.

Only ratios are stored, never absolute times: absolute times depend on the machine, ratios
measured in one run on one machine mostly do not (a solver's speed relative to another, the
growth of run time per decade of problem size, a disk count relative to Kershner's limit, a path
length relative to its lower bound or to the Dubins distance).

Each baseline entry is ``{"value": v, "better": "lower" | "higher", "tolerance": tol}``. A
current value ``c`` **regresses** when it is worse than the baseline by more than the relative
tolerance:

* ``better == "lower"``:  ``c > v * (1 + tol)``;
* ``better == "higher"``: ``c < v / (1 + tol)``.

Tolerances (see :data:`RULES`, chosen by name prefix):

* solver timing ratios (``solvers.speedup.*``, ``solvers.realtime_factor*``): ``1.0``. Ratios
  of two timings taken in one run are steady on an idle machine, but on a shared 2-core
  machine they grow with the load (ipopt / interval at 5 x 200: 16x at load 3, 28--37x at load
  5--7); what we want to catch -- a solver rebuilt on every re-plan, a lost vectorisation --
  costs well over a factor 2 (an IPOPT rebuild is ~50x a warm solve).
* growth per decade (``scaling.growth.*``, from the fastest repeat of each decade): ``1.0``.
  It compares timings of *different* sizes taken seconds apart, which other load on the machine
  disturbs more (we measured 5x--20x for the same code at load 3--5 on 2 cores); what it is
  there to catch is a change of complexity (linear -> quadratic is 10x -> 100x per decade).
* deterministic quality ratios (``limits.kershner.*``, ``limits.patrol.*``): ``0.01``. They are
  exact functions of the code and the fixed inputs; any change of more than 1 % is an
  algorithmic change to be looked at (and, if intended, accepted with ``--update-baseline``).
* the Dubins/Reeds--Shepp length ratios (``limits.dubins.*``, ``limits.reeds_shepp.*``):
  ``0.02`` -- deterministic too, but they go through numerical integration of every leg.
* the throughput ratios (``throughput.executor.*``: Dask over the local pool;
  ``throughput.json.*``: ``patrol --json`` over the library call, the reference JSON encoder
  over orjson): ``1.0``, timing ratios like the solvers'; what they catch (runs shipped to Dask
  one at a time, a return to the recursive JSON conversion) costs well over a factor 2.

Improvements beyond the tolerance are reported (status ``improved``) but do not fail the check;
a ratio in the baseline that the current run lacks is ``missing`` and fails it unless its suite
was skipped (e.g. OMPL not installed), in which case it is ``skipped``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Literal

from coverage_opt.errors import InvalidParameterError, ScenarioError

__all__ = [
    "RULES",
    "Check",
    "rule_for",
    "make_baseline",
    "load_baseline",
    "save_baseline",
    "check_ratios",
    "format_checks",
    "DEFAULT_BASELINE",
]

Better = Literal["lower", "higher"]
Status = Literal["ok", "improved", "regressed", "missing", "skipped", "new"]

RULES: tuple[tuple[str, Better, float], ...] = (
    ("scaling.growth.", "lower", 1.0),
    ("solvers.speedup.", "higher", 1.0),
    ("solvers.realtime_factor", "lower", 1.0),
    ("limits.kershner.", "lower", 0.01),
    ("limits.patrol.", "lower", 0.01),
    ("limits.dubins.", "lower", 0.02),
    ("limits.reeds_shepp.", "lower", 0.02),
    ("throughput.executor.", "higher", 1.0),
    ("throughput.json.command_over_library", "lower", 1.0),
    ("throughput.json.speedup", "higher", 1.0),
)
"""(name prefix, better direction, relative tolerance); the first matching prefix applies."""

DEFAULT_BASELINE = "bench_baseline.json"
"""File name of the packaged baseline in ``coverage_opt/data/``."""

SCHEMA = "coverage_opt.bench.baseline/1"


def rule_for(name: str) -> tuple[Better, float]:
    """Direction and tolerance for a ratio name (see :data:`RULES`).

    Raises
    ------
    InvalidParameterError
        If no rule matches: every stored ratio must have a documented direction and tolerance.

    Examples
    --------
    >>> rule_for("solvers.speedup.ipopt_over_interval")
    ('higher', 1.0)
    """
    for prefix, better, tol in RULES:
        if name.startswith(prefix):
            return better, tol
    raise InvalidParameterError(
        f"no baseline rule for ratio {name!r}; known prefixes: {[r[0] for r in RULES]}"
    )


@dataclass(frozen=True, slots=True)
class Check:
    """Outcome of comparing one ratio with the baseline.

    Parameters
    ----------
    name : str
    status : {"ok", "improved", "regressed", "missing", "skipped", "new"}
    baseline, current : float or None
    limit : float or None
        The value beyond which ``current`` counts as a regression.
    better : {"lower", "higher"}
    tolerance : float
    """

    name: str
    status: Status
    baseline: float | None
    current: float | None
    limit: float | None
    better: Better
    tolerance: float

    @property
    def failed(self) -> bool:
        """True for ``regressed`` and ``missing``."""
        return self.status in ("regressed", "missing")


def make_baseline(ratios: Mapping[str, float], source: Mapping[str, Any] | None = None) -> dict:
    """A baseline document from measured ratios (non-finite values are left out).

    Parameters
    ----------
    ratios : mapping of str to float
    source : mapping, optional
        Where the numbers came from (machine, configuration), stored for the reader.
    """
    entries = {}
    for name in sorted(ratios):
        value = ratios[name]
        if value is None or not math.isfinite(float(value)):
            continue
        better, tol = rule_for(name)
        entries[name] = {"value": float(value), "better": better, "tolerance": tol}
    return {"schema": SCHEMA, "source": dict(source or {}), "ratios": entries}


def _validate(doc: Any, where: str) -> dict:
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA or "ratios" not in doc:
        raise ScenarioError(f"{where} is not a bench baseline (expected schema {SCHEMA!r})")
    for name, entry in doc["ratios"].items():
        if not isinstance(entry, dict) or {"value", "better", "tolerance"} - entry.keys():
            raise ScenarioError(f"{where}: entry {name!r} needs value, better and tolerance")
        if entry["better"] not in ("lower", "higher"):
            raise ScenarioError(f"{where}: entry {name!r} has better={entry['better']!r}")
        if not (float(entry["tolerance"]) >= 0 and float(entry["value"]) > 0):
            raise ScenarioError(f"{where}: entry {name!r} needs value > 0 and tolerance >= 0")
    return doc


def load_baseline(path: str | Path | None = None) -> dict:
    """Read a baseline file (default: the packaged ``coverage_opt/data/bench_baseline.json``).

    Raises
    ------
    ScenarioError
        If the file is missing or malformed.
    """
    if path is None:
        ref = resources.files("coverage_opt").joinpath("data", DEFAULT_BASELINE)
        where = f"packaged {DEFAULT_BASELINE}"
        try:
            text = ref.read_text()
        except (OSError, FileNotFoundError) as exc:
            raise ScenarioError(f"{where} not found: {exc}") from exc
    else:
        from coverage_opt.fileio import read_text

        where = str(path)
        text = read_text(path, "baseline", error=ScenarioError)
    from coverage_opt.fileio import loads_json

    doc = loads_json(text, where, error=ScenarioError)
    return _validate(doc, where)


def save_baseline(doc: Mapping[str, Any], path: str | Path) -> None:
    """Write a baseline document (validated first) as indented JSON."""
    from coverage_opt.fileio import write_text

    _validate(dict(doc), str(path))
    write_text(path, json.dumps(doc, indent=2, sort_keys=True) + "\n", "baseline")


def check_ratios(
    current: Mapping[str, float | None],
    baseline: Mapping[str, Any],
    skipped_prefixes: Iterable[str] = (),
) -> list[Check]:
    """Compare current ratios with a baseline document.

    Parameters
    ----------
    current : mapping of str to float
        Ratios of the current run.
    baseline : mapping
        A document from :func:`load_baseline` / :func:`make_baseline`.
    skipped_prefixes : iterable of str
        Name prefixes of suites the current run skipped (their missing ratios are ``skipped``).

    Returns
    -------
    list of Check
        One per baseline entry, then one ``new`` per current ratio the baseline lacks.

    Examples
    --------
    >>> base = make_baseline({"limits.patrol.square": 1.10})
    >>> [c.status for c in check_ratios({"limits.patrol.square": 1.105}, base)]
    ['ok']
    >>> [c.status for c in check_ratios({"limits.patrol.square": 1.2}, base)]
    ['regressed']
    """
    skipped = tuple(skipped_prefixes)
    out: list[Check] = []
    entries = baseline["ratios"]
    for name in sorted(entries):
        entry = entries[name]
        value, better, tol = float(entry["value"]), entry["better"], float(entry["tolerance"])
        limit = value * (1 + tol) if better == "lower" else value / (1 + tol)
        cur = current.get(name)
        if cur is None or not math.isfinite(float(cur)):
            status: Status = "skipped" if name.startswith(skipped) and skipped else "missing"
            out.append(Check(name, status, value, None, limit, better, tol))
            continue
        cur = float(cur)
        if better == "lower":
            worse, improved = cur > limit, cur < value / (1 + tol)
        else:
            worse, improved = cur < limit, cur > value * (1 + tol)
        status = "regressed" if worse else ("improved" if improved else "ok")
        out.append(Check(name, status, value, cur, limit, better, tol))
    for name in sorted(set(current) - set(entries)):
        cur = current[name]
        if cur is None or not math.isfinite(float(cur)):
            continue
        try:
            better, tol = rule_for(name)
        except InvalidParameterError:
            continue
        out.append(Check(name, "new", None, float(cur), None, better, tol))
    return out


def format_checks(checks: Iterable[Check]) -> str:
    """A plain-text table of checks, one line each, with a summary line."""
    checks = list(checks)
    lines = [f"{'ratio':<58} {'baseline':>10} {'current':>10} {'limit':>10}  status"]

    def num(x: float | None) -> str:
        return "-" if x is None else f"{x:10.4g}"

    for c in checks:
        lines.append(
            f"{c.name:<58} {num(c.baseline):>10} {num(c.current):>10} {num(c.limit):>10}  "
            f"{c.status}{' (' + c.better + ' is better)' if c.failed else ''}"
        )
    failed = sum(c.failed for c in checks)
    lines.append(
        f"{len(checks)} ratios: {failed} failed, "
        f"{sum(c.status == 'improved' for c in checks)} improved, "
        f"{sum(c.status in ('skipped', 'new') for c in checks)} skipped/new"
    )
    return "\n".join(lines)
