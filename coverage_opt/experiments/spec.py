"""Experiment files: expand an experiment TOML to run specs with stable ids.

Experiment file format (full reference in ``docs/experiments.md``)::

    [experiment]
    name = "patrol-sweep"              # default: the file's stem
    description = "..."

    [[sweep]]                          # one or more; each is scenarios x solvers x seeds
    kind = "simulate"                  # what one run computes (see coverage_opt.experiments.kinds)
    scenarios = ["patrol_small.toml"]  # relative to this file, or "builtin:NAME" (package data)
    solvers = ["interval", "socp"]     # optional: omitted -> the scenario's own choice
    seeds = [0, 1, 2]                  # or {start = 0, count = 3}; omitted -> scenario's seed
    params = {dt = 0.05}               # optional: passed to every run of the sweep
    grid = {case = {start = 0, count = 12}}  # optional: one run per value (product of keys),
                                       # each value merged into params

A file without ``[experiment]`` / ``[[sweep]]`` is a *single scenario*: one run whose kind follows
from its content (``[segment]`` -> ``segment``, ``[region]`` -> ``simulate``).

Every run gets a **stable id** ``<kind>-<scenario>-<solver>-<seed>-<digest>``, where the digest
is a hash of the canonical JSON of everything that defines the run (kind, scenario content,
solver, seed, params): the same definition always has the same id, a changed scenario gets a new
one.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from coverage_opt.errors import CoverageOptError, LimitError, ScenarioError
from coverage_opt.experiments.paths import resolve_path

__all__ = [
    "MAX_RUNS",
    "RunSpec",
    "Experiment",
    "make_run_id",
    "artifact_name",
    "load_experiment",
    "expand_experiment",
]

_EXPERIMENT_KEYS = {"name", "description"}
_SWEEP_KEYS = {"kind", "scenarios", "solvers", "seeds", "params", "grid"}


def _table(value: Any, where: str, allowed: set[str]) -> dict[str, Any]:
    """``value`` if it is a TOML table with keys among ``allowed``; else a ScenarioError."""
    if not isinstance(value, dict):
        raise ScenarioError(f"{where} must be a table, got {value!r}")
    bad = set(value) - allowed
    if bad:
        raise ScenarioError(f"unknown key(s) {sorted(bad)} in {where}; allowed: {sorted(allowed)}")
    return value
_SAFE = re.compile(r"[^A-Za-z0-9._-]+")

MAX_RUNS = 100_000
"""Default largest number of runs one experiment may define (``max_total``; ``coverage-opt run
--max-total N``). Checked from the sweeps' sizes before any list of runs is built: a sweep of
``seeds = {count = 100000000}`` is refused at once instead of filling the memory."""

_SOLVER_KINDS = {"simulate", "segment", "compare"}
"""Built-in kinds whose ``solvers`` are names of the a6 solver registry."""


@dataclass(frozen=True, slots=True)
class RunSpec:
    """One run: a kind applied to (scenario, solver, seed, params).

    Attributes
    ----------
    run_id : str
        Stable id (see module docstring).
    kind : str
        Run kind: a name in :data:`coverage_opt.experiments.kinds.KINDS` or ``"module:function"``.
    scenario_name : str or None
        The scenario's ``name`` key, else its file stem; ``None`` for kinds without a scenario.
    scenario_path : str or None
        The path as written in the experiment (``builtin:...`` kept), for information.
    scenario : dict or None
        The parsed scenario document (plain TOML data): the record keeps it, so a run can be
        replayed without the file.
    solver : str or None
        Solver name, or ``None`` for the scenario's own choice.
    seed : int or None
        Seed, or ``None`` for the scenario's own.
    params : dict
        Extra parameters of the run kind.
    """

    run_id: str
    kind: str
    scenario_name: str | None
    scenario_path: str | None
    scenario: Mapping[str, Any] | None
    solver: str | None
    seed: int | None
    params: Mapping[str, Any] = field(default_factory=dict)

    def describe(self) -> dict[str, Any]:
        """The spec as plain data (what a record repeats)."""
        return {
            "run_id": self.run_id,
            "kind": self.kind,
            "scenario_name": self.scenario_name,
            "scenario_path": self.scenario_path,
            "scenario": self.scenario,
            "solver": self.solver,
            "seed": self.seed,
            "params": dict(self.params),
        }


@dataclass(frozen=True, slots=True)
class Experiment:
    """An expanded experiment: its name, its runs in file order, and the files it was read from
    (``sources``: the experiment and scenario files, which the runner never writes over)."""

    name: str
    description: str
    path: str | None
    runs: tuple[RunSpec, ...]
    sources: tuple[str, ...] = ()


def _read_toml(path: Path, what: str) -> dict[str, Any]:
    from coverage_opt.fileio import read_toml

    return read_toml(path, f"{what} file", error=ScenarioError)


def _name(value: Any, where: str) -> str:
    """A name used in file names (records, errors), checked by
    :func:`coverage_opt.validate.path_name`; a :class:`ScenarioError` otherwise."""
    from coverage_opt.validate import path_name

    try:
        return path_name(value, where)
    except CoverageOptError as exc:
        raise ScenarioError(str(exc)) from exc


def _limit(count: int, limit: int, what: str) -> None:
    if count > limit:
        raise LimitError(
            f"{what} gives {count} runs, more than the limit of {limit} runs per experiment "
            "(MAX_RUNS; pass --max-total N to coverage-opt run / report to allow more)"
        )


def _absolute_files(doc: dict[str, Any], path: Path) -> dict[str, Any]:
    """Make a scenario's file references (``region.geojson``) absolute, so the recorded
    scenario document can be run without knowing where it was read from."""
    region = doc.get("region")
    if isinstance(region, dict) and isinstance(region.get("geojson"), str):
        ref = Path(region["geojson"]).expanduser()
        if not ref.is_absolute():
            doc = {**doc, "region": {**region, "geojson": str((path.parent / ref).resolve())}}
    return doc


def _canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False, default=str)


def _digest(obj: Any) -> str:
    return hashlib.sha256(_canonical(obj).encode()).hexdigest()[:10]


def make_run_id(
    kind: str,
    scenario_name: str | None,
    scenario: Mapping[str, Any] | None,
    solver: str | None,
    seed: int | None,
    params: Mapping[str, Any],
) -> str:
    """The stable id of a run (see the module docstring).

    Examples
    --------
    >>> a = make_run_id("simulate", "demo", {"x": 1}, "interval", 3, {})
    >>> a == make_run_id("simulate", "demo", {"x": 1}, "interval", 3, {})
    True
    >>> a.startswith("simulate-demo-interval-s3-"), a == make_run_id("simulate", "demo", {"x": 2},
    ...     "interval", 3, {})
    (True, False)
    """
    digest = _digest(
        {"kind": kind, "scenario": scenario, "solver": solver, "seed": seed, "params": params}
    )
    parts = [
        kind.replace(":", "."),
        scenario_name or "none",
        solver or "default",
        "default" if seed is None else f"s{seed}",
        digest,
    ]
    return "-".join(_SAFE.sub("_", p) for p in parts)


def _seed_count(value: Any, where: str) -> int:
    """Number of seeds a ``seeds`` value names (checked before the list is built)."""
    if isinstance(value, dict) and isinstance(value.get("count"), int):
        return max(0, int(value["count"]))
    return len(value) if isinstance(value, list) else 1


def _seeds(value: Any, where: str, limit: int = MAX_RUNS) -> list[int | None]:
    if value is None:
        return [None]
    if isinstance(value, list):
        if not value or not all(isinstance(v, int) and not isinstance(v, bool) for v in value):
            raise ScenarioError(
                f"{where}.seeds must be a non-empty list of integers, got {value!r}"
            )
        if any(v < 0 for v in value):
            raise ScenarioError(f"{where}.seeds must be integers >= 0, got {value!r}")
        if len(set(value)) != len(value):
            raise ScenarioError(f"{where}.seeds has repeated values: {value!r}")
        return list(value)
    if isinstance(value, dict):
        unknown = set(value) - {"start", "count"}
        if unknown or "count" not in value:
            raise ScenarioError(
                f"{where}.seeds as a table needs 'count' (and optional 'start'), got {value!r}"
            )
        start, count = value.get("start", 0), value["count"]
        for key, v in (("start", start), ("count", count)):
            if not isinstance(v, int) or isinstance(v, bool):
                raise ScenarioError(f"{where}.seeds.{key} must be an integer, got {v!r}")
        if count < 1:
            raise ScenarioError(f"{where}.seeds.count must be >= 1, got {count}")
        if start < 0:
            raise ScenarioError(f"{where}.seeds.start must be >= 0, got {start}")
        _limit(count, limit, f"{where}.seeds.count = {count}")
        return list(range(start, start + count))
    raise ScenarioError(
        f"{where}.seeds must be a list of integers or {{start, count}}, got {value!r}"
    )


def _grid(
    value: Any, where: str, limit: int = MAX_RUNS, factor: int = 1, before: int = 0
) -> list[dict[str, Any]]:
    """Points of a sweep's ``grid`` table: the product of its keys' value lists (``factor``
    runs each, after ``before`` runs of earlier sweeps: refused beyond ``limit`` runs before
    the product is built)."""
    import itertools

    if value is None:
        return [{}]
    if not isinstance(value, dict) or not value:
        raise ScenarioError(f"{where}.grid must be a non-empty table of value lists, got {value!r}")
    axes: list[list[Any]] = []
    for key, vals in value.items():
        if isinstance(vals, dict):
            vals = _seeds(vals, f"{where}.grid.{key}", limit)
        if not isinstance(vals, list) or not vals:
            raise ScenarioError(
                f"{where}.grid.{key} must be a non-empty list (or {{start, count}}), got {vals!r}"
            )
        axes.append(vals)
        _limit(before + factor * math.prod(len(a) for a in axes), limit, f"{where}.grid")
    return [dict(zip(value, combo, strict=True)) for combo in itertools.product(*axes)]


def _strings(value: Any, where: str) -> list[str]:
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        raise ScenarioError(f"{where} must be a non-empty list of strings, got {value!r}")
    return list(value)


def _single_scenario_kind(doc: Mapping[str, Any], path: Path) -> str:
    if "segment" in doc:
        return "segment"
    if "region" in doc:
        return "simulate"
    raise ScenarioError(
        f"{path} is neither an experiment (no [experiment] or [[sweep]] table) nor a scenario "
        f"(no [segment] or [region] table); top-level keys: {sorted(doc)}"
    )


def expand_experiment(
    doc: Mapping[str, Any],
    base_dir: Path | None,
    default_name: str,
    path: str | None = None,
    *,
    max_total: int = MAX_RUNS,
) -> Experiment:
    """Expand a parsed experiment document into its runs (see the module docstring).

    Raises
    ------
    ScenarioError
        Unknown keys, wrong types, missing scenario files, a name that cannot be part of a file
        name (:func:`coverage_opt.validate.path_name`), solver names outside the registry (for
        the built-in kinds that use solvers), or two runs with the same id.
    LimitError
        More than ``max_total`` runs (:data:`MAX_RUNS`), found before the runs are listed.
    """
    from coverage_opt.experiments.kinds import check_kind

    if "experiment" not in doc and "sweep" not in doc:
        if base_dir is not None:
            doc = _absolute_files(dict(doc), base_dir / f"{default_name}.toml")
        kind = _single_scenario_kind(doc, Path(path or default_name))
        check_kind(kind)
        if "name" in doc:
            name = _name(doc["name"], "the scenario's name (the records file is <name>.jsonl)")
        else:  # the file stem, made safe: it names the records file
            name = _SAFE.sub("_", default_name).lstrip(".") or "scenario"
            name = _name(name[:120], "the scenario file's name")
        spec = RunSpec(
            run_id=make_run_id(kind, name, doc, None, None, {}),
            kind=kind,
            scenario_name=name,
            scenario_path=path,
            scenario=dict(doc),
            solver=None,
            seed=None,
            params={},
        )
        return Experiment(name=name, description="single scenario", path=path, runs=(spec,))

    unknown = set(doc) - {"experiment", "sweep"}
    if unknown:
        raise ScenarioError(
            f"unknown top-level key(s) {sorted(unknown)} in experiment {path or default_name}; "
            "expected [experiment] and [[sweep]]"
        )
    head = _table(doc.get("experiment", {}), "[experiment]", _EXPERIMENT_KEYS)
    name = _name(head.get("name", default_name), "experiment.name")
    description = head.get("description", "")
    if not isinstance(description, str):
        raise ScenarioError(f"experiment.description must be a string, got {description!r}")
    sweeps = doc.get("sweep")
    if not isinstance(sweeps, list) or not sweeps:
        raise ScenarioError("an experiment needs at least one [[sweep]] table")

    runs: list[RunSpec] = []
    seen: dict[str, str] = {}
    scenario_cache: dict[Path, dict[str, Any]] = {}
    sources: list[str] = []
    for i, sweep in enumerate(sweeps):
        where = f"sweep[{i}]"
        _table(sweep, where, _SWEEP_KEYS)
        kind = sweep.get("kind", "simulate")
        if not isinstance(kind, str):
            raise ScenarioError(f"{where}.kind must be a string, got {kind!r}")
        check_kind(kind)
        params = sweep.get("params", {})
        if not isinstance(params, dict):
            raise ScenarioError(f"{where}.params must be a table, got {params!r}")
        solvers: list[str | None] = (
            list(_strings(sweep["solvers"], f"{where}.solvers")) if "solvers" in sweep else [None]
        )
        if kind in _SOLVER_KINDS:
            from coverage_opt.trajectory.solvers import SOLVER_NAMES

            bad = [s for s in solvers if s is not None and s not in SOLVER_NAMES]
            if bad:
                raise ScenarioError(
                    f"{where}.solvers: unknown solver(s) {bad}; valid: {', '.join(SOLVER_NAMES)}"
                )
        n_scen = len(sweep["scenarios"]) if isinstance(sweep.get("scenarios"), list) else 1
        per_point = n_scen * len(solvers) * _seed_count(sweep.get("seeds"), where)
        _limit(len(runs) + per_point, max_total, f"{where} (with the sweeps before it)")
        seeds = _seeds(sweep.get("seeds"), where, max_total)
        grid = _grid(sweep.get("grid"), where, max_total, per_point, len(runs))
        _limit(len(runs) + per_point * len(grid), max_total, f"{where} (with the sweeps before it)")
        entries: list[tuple[str | None, str | None, dict[str, Any] | None]] = []
        if "scenarios" in sweep:
            for entry in _strings(sweep["scenarios"], f"{where}.scenarios"):
                spath = resolve_path(entry, base_dir)
                if spath not in scenario_cache:
                    scenario_cache[spath] = _absolute_files(_read_toml(spath, "scenario"), spath)
                    sources.append(str(spath))
                cached = scenario_cache[spath]
                entries.append((str(cached.get("name", spath.stem)), entry, cached))
        else:
            entries.append((None, None, None))
        for sname, spath_s, sdoc in entries:
            for point in grid:
                run_params = {**params, **point}
                label = sname
                if point:
                    tag = "-".join(f"{k}{v}" for k, v in point.items())
                    label = f"{sname}-{tag}" if sname else tag
                for solver in solvers:
                    for seed in seeds:
                        run_id = make_run_id(kind, label, sdoc, solver, seed, run_params)
                        if run_id in seen:
                            raise ScenarioError(
                                f"{where} repeats run {run_id} (first defined in {seen[run_id]})"
                            )
                        seen[run_id] = where
                        runs.append(
                            RunSpec(
                                run_id=run_id,
                                kind=kind,
                                scenario_name=sname,
                                scenario_path=spath_s,
                                scenario=sdoc,
                                solver=solver,
                                seed=seed,
                                params=run_params,
                            )
                        )
    return Experiment(
        name=name, description=description, path=path, runs=tuple(runs), sources=tuple(sources)
    )


def load_experiment(spec_path: str | os.PathLike[str], *, max_total: int = MAX_RUNS) -> Experiment:
    """Read and expand an experiment (or single-scenario) TOML file; ``builtin:NAME`` allowed.

    ``max_total`` is the largest number of runs the experiment may define (:data:`MAX_RUNS`).
    """
    entry = os.fspath(spec_path)
    path = resolve_path(entry, None)
    doc = _read_toml(path, "experiment")
    exp = expand_experiment(doc, path.parent, path.stem, path=entry, max_total=max_total)
    files = [str(path)] + [f for f in exp.sources if f != str(path)]
    return Experiment(exp.name, exp.description, exp.path, exp.runs, tuple(files))


def artifact_name(run_id: str) -> str:
    """File name of a run's artifact (``artifacts/<run_id>.json``)."""
    return f"artifacts/{_SAFE.sub('_', run_id)}.json"
