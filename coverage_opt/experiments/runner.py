"""Experiment runner: expand an experiment TOML to run specs, run them in parallel, record each.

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

:func:`run_experiment` appends one JSON line per finished run to ``OUT/<name>.jsonl`` as soon
as it finishes (flush + fsync), so a killed sweep loses at most the runs in flight; on restart,
the ids already recorded are skipped (a truncated last line, from a kill mid-write, is cut off
first). Runs that raise are not recorded as results: their tracebacks go to
``OUT/<name>.errors.jsonl`` and they are tried again on the next invocation.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import time
import tomllib
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from datetime import UTC, datetime
from importlib import resources
from pathlib import Path
from typing import Any, TextIO

from coverage_opt.errors import CoverageOptError, InvalidParameterError, ScenarioError
from coverage_opt.validate import integer_at_least

__all__ = [
    "SCHEMA_VERSION",
    "BUILTIN_PREFIX",
    "RecordsError",
    "RunSpec",
    "Experiment",
    "RunSummary",
    "resolve_path",
    "load_experiment",
    "expand_experiment",
    "records_path",
    "read_records",
    "recorded_ids",
    "execute",
    "run_experiment",
]

SCHEMA_VERSION = 1
"""Version of the record layout (``schema`` key of every record)."""

BUILTIN_PREFIX = "builtin:"
"""Prefix of paths that name a file shipped in ``coverage_opt/data/``."""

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


class RecordsError(CoverageOptError, ValueError):
    """A records file is corrupt (a line other than the last is not a JSON object)."""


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
    """An expanded experiment: its name and its runs in file order."""

    name: str
    description: str
    path: str | None
    runs: tuple[RunSpec, ...]


@dataclass(frozen=True, slots=True)
class RunSummary:
    """What one invocation of :func:`run_experiment` did.

    Attributes
    ----------
    experiment : str
    records : pathlib.Path
        The JSON-lines file holding the results.
    total, resumed, completed, failed : int
        Runs in the experiment; already recorded before this call; finished now; raised now.
    wall_s : float
        Wall time of this invocation [s].
    failures : tuple of (run_id, message)
    """

    experiment: str
    records: Path
    total: int
    resumed: int
    completed: int
    failed: int
    wall_s: float
    failures: tuple[tuple[str, str], ...] = ()

    @property
    def ok(self) -> bool:
        """True when every run of the experiment is recorded."""
        return self.resumed + self.completed == self.total


# --------------------------------------------------------------------------------------------
# expansion


def resolve_path(entry: str, base_dir: Path | None) -> Path:
    """Resolve a scenario/experiment path: ``builtin:NAME`` or relative to ``base_dir``.

    Examples
    --------
    >>> resolve_path("builtin:corrections.toml", None).name
    'corrections.toml'
    """
    if entry.startswith(BUILTIN_PREFIX):
        name = entry[len(BUILTIN_PREFIX) :]
        if not name or "/" in name or "\\" in name or name.startswith("."):
            raise ScenarioError(f"builtin file name must be a plain file name, got {entry!r}")
        path = Path(str(resources.files("coverage_opt") / "data" / name))
        if not path.is_file():
            available = sorted(p.name for p in path.parent.glob("*.toml"))
            raise ScenarioError(f"no builtin file {name!r}; available: {', '.join(available)}")
        return path
    path = Path(entry).expanduser()
    if not path.is_absolute() and base_dir is not None:
        path = base_dir / path
    return path


def _read_toml(path: Path, what: str) -> dict[str, Any]:
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError as exc:
        raise ScenarioError(f"{what} file not found: {path}") from exc
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{what} file {path} is not valid TOML: {exc}") from exc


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


def _seeds(value: Any, where: str) -> list[int | None]:
    if value is None:
        return [None]
    if isinstance(value, list):
        if not value or not all(isinstance(v, int) and not isinstance(v, bool) for v in value):
            raise ScenarioError(
                f"{where}.seeds must be a non-empty list of integers, got {value!r}"
            )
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
        return list(range(start, start + count))
    raise ScenarioError(
        f"{where}.seeds must be a list of integers or {{start, count}}, got {value!r}"
    )


def _grid(value: Any, where: str) -> list[dict[str, Any]]:
    """Points of a sweep's ``grid`` table: the product of its keys' value lists."""
    import itertools

    if value is None:
        return [{}]
    if not isinstance(value, dict) or not value:
        raise ScenarioError(f"{where}.grid must be a non-empty table of value lists, got {value!r}")
    axes: list[list[Any]] = []
    for key, vals in value.items():
        if isinstance(vals, dict):
            vals = _seeds(vals, f"{where}.grid.{key}")
        if not isinstance(vals, list) or not vals:
            raise ScenarioError(
                f"{where}.grid.{key} must be a non-empty list (or {{start, count}}), got {vals!r}"
            )
        axes.append(vals)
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
    doc: Mapping[str, Any], base_dir: Path | None, default_name: str, path: str | None = None
) -> Experiment:
    """Expand a parsed experiment document into its runs (see the module docstring).

    Raises
    ------
    ScenarioError
        Unknown keys, wrong types, missing scenario files, or two runs with the same id.
    """
    from coverage_opt.experiments.kinds import check_kind

    if "experiment" not in doc and "sweep" not in doc:
        if base_dir is not None:
            doc = _absolute_files(dict(doc), base_dir / f"{default_name}.toml")
        kind = _single_scenario_kind(doc, Path(path or default_name))
        check_kind(kind)
        name = str(doc.get("name", default_name))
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
    name = head.get("name", default_name)
    description = head.get("description", "")
    if not isinstance(name, str) or not name or _SAFE.sub("", name) != name:
        raise ScenarioError(
            "experiment.name must be a non-empty string of letters, digits, '.', '_', '-'; "
            f"got {name!r}"
        )
    if not isinstance(description, str):
        raise ScenarioError(f"experiment.description must be a string, got {description!r}")
    sweeps = doc.get("sweep")
    if not isinstance(sweeps, list) or not sweeps:
        raise ScenarioError("an experiment needs at least one [[sweep]] table")

    runs: list[RunSpec] = []
    seen: dict[str, str] = {}
    scenario_cache: dict[Path, dict[str, Any]] = {}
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
        seeds = _seeds(sweep.get("seeds"), where)
        grid = _grid(sweep.get("grid"), where)
        entries: list[tuple[str | None, str | None, dict[str, Any] | None]] = []
        if "scenarios" in sweep:
            for entry in _strings(sweep["scenarios"], f"{where}.scenarios"):
                spath = resolve_path(entry, base_dir)
                if spath not in scenario_cache:
                    scenario_cache[spath] = _absolute_files(_read_toml(spath, "scenario"), spath)
                sdoc = scenario_cache[spath]
                sname = sdoc.get("name", spath.stem)
                entries.append((str(sname), entry, sdoc))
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
    return Experiment(name=name, description=description, path=path, runs=tuple(runs))


def load_experiment(spec_path: str | os.PathLike[str]) -> Experiment:
    """Read and expand an experiment (or single-scenario) TOML file; ``builtin:NAME`` allowed."""
    entry = os.fspath(spec_path)
    path = resolve_path(entry, None)
    doc = _read_toml(path, "experiment")
    return expand_experiment(doc, path.parent, path.stem, path=entry)


# --------------------------------------------------------------------------------------------
# records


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


def _repair(path: Path) -> list[dict[str, Any]]:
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


def _append_line(fh: TextIO, obj: Mapping[str, Any]) -> None:
    from coverage_opt.commands._util import to_jsonable

    fh.write(json.dumps(to_jsonable(obj), allow_nan=False, separators=(",", ":")) + "\n")
    fh.flush()
    os.fsync(fh.fileno())


@contextlib.contextmanager
def _lock(path: Path) -> Iterator[None]:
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


# --------------------------------------------------------------------------------------------
# execution


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def artifact_name(run_id: str) -> str:
    """File name of a run's artifact (``artifacts/<run_id>.json``)."""
    return f"artifacts/{_SAFE.sub('_', run_id)}.json"


def execute(spec: RunSpec, out_dir: str | None) -> dict[str, Any]:
    """Run one spec in this process and return its record (without the environment block).

    The run kind returns a JSON-able dict; an optional ``"artifact"`` entry (bulky data such as
    trajectories) is written to ``out_dir/artifacts/<run_id>.json`` (atomically) and replaced in
    the record by its relative path. Exceptions propagate (the caller records them as failures).
    """
    from coverage_opt.commands._util import to_jsonable
    from coverage_opt.experiments.kinds import resolve_kind

    fn = resolve_kind(spec.kind)
    started = _now()
    t0, c0 = time.perf_counter(), time.process_time()
    result = fn(
        dict(spec.scenario) if spec.scenario is not None else None,
        solver=spec.solver,
        seed=spec.seed,
        params=dict(spec.params),
    )
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    if not isinstance(result, dict):
        raise TypeError(f"run kind {spec.kind!r} returned {type(result).__name__}, not a dict")
    result = dict(result)
    artifact = result.pop("artifact", None)
    artifact_rel = None
    if artifact is not None and out_dir is not None:
        artifact_rel = artifact_name(spec.run_id)
        target = Path(out_dir) / artifact_rel
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = target.with_name(target.name + f".tmp{os.getpid()}")
        with open(tmp, "w") as fh:
            json.dump(to_jsonable(artifact), fh, allow_nan=False, separators=(",", ":"))
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    record = {"schema": SCHEMA_VERSION, **spec.describe()}
    record.update(
        status="ok",
        result=result,
        artifact=artifact_rel,
        timings={"started": started, "finished": _now(), "wall_s": wall, "cpu_s": cpu},
        worker={"pid": os.getpid()},
    )
    return record


def _execute_safely(spec: RunSpec, out_dir: str | None) -> tuple[bool, dict[str, Any]]:
    """Worker entry point: (True, record) or (False, failure description)."""
    try:
        return True, execute(spec, out_dir)
    except Exception as exc:  # recorded in the errors file and retried on the next invocation
        return False, {
            "run_id": spec.run_id,
            "kind": spec.kind,
            "time": _now(),
            "error": f"{type(exc).__name__}: {exc}",
            "traceback": traceback.format_exc(),
        }


def run_experiment(
    spec_path: str | os.PathLike[str] | Experiment,
    out_dir: str | os.PathLike[str],
    jobs: int = 1,
    progress: bool | TextIO = False,
    *,
    max_runs: int | None = None,
    on_record: Callable[[dict[str, Any]], None] | None = None,
) -> RunSummary:
    """Run every not-yet-recorded run of an experiment, appending a record as each finishes.

    Parameters
    ----------
    spec_path : path or Experiment
        Experiment or single-scenario TOML (``builtin:NAME`` allowed), or an expanded experiment.
    out_dir : path
        Output folder: ``<name>.jsonl`` (records), ``<name>.errors.jsonl`` (failures),
        ``artifacts/`` (bulky per-run data).
    jobs : int
        Worker processes (``concurrent.futures.ProcessPoolExecutor``); ``1`` runs in this
        process; ``0`` uses every usable CPU.
    progress : bool or text stream
        Draw a progress bar on stderr (or on the given stream).
    max_runs : int, optional
        Stop after this many new runs finished (the rest stays for the next invocation).
    on_record : callable, optional
        Called with each record after it is written (e.g. for tests).

    Returns
    -------
    RunSummary
    """
    from coverage_opt.experiments.meta import environment
    from coverage_opt.experiments.progress import ProgressBar

    jobs = integer_at_least(jobs, "jobs", 0)
    if jobs == 0:
        try:
            jobs = len(os.sched_getaffinity(0))
        except AttributeError:  # pragma: no cover
            jobs = os.cpu_count() or 1
    if max_runs is not None:
        max_runs = integer_at_least(max_runs, "max_runs", 0)
    experiment = spec_path if isinstance(spec_path, Experiment) else load_experiment(spec_path)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rec_path = records_path(out, experiment)
    err_path = out / f"{experiment.name}.errors.jsonl"
    t_start = time.perf_counter()
    env = environment()
    failures: list[tuple[str, str]] = []
    completed = 0

    with _lock(rec_path):
        done_ids = {rec["run_id"] for rec in _repair(rec_path)}
        todo = [spec for spec in experiment.runs if spec.run_id not in done_ids]
        resumed = len(experiment.runs) - len(todo)
        if max_runs is not None:
            todo = todo[:max_runs]
        bar = None
        if progress:
            stream = progress if not isinstance(progress, bool) else None
            bar = ProgressBar(len(experiment.runs), resumed, stream=stream, label=experiment.name)
            bar.start()

        with open(rec_path, "a") as fh:

            def handle(ok: bool, payload: dict[str, Any]) -> None:
                nonlocal completed
                if ok:
                    payload["env"] = env
                    _append_line(fh, payload)
                    completed += 1
                    if on_record is not None:
                        on_record(payload)
                else:
                    failures.append((payload["run_id"], payload["error"]))
                    with open(err_path, "a") as efh:
                        _append_line(efh, payload)
                if bar is not None:
                    bar.update(done=resumed + completed, failed=len(failures))

            if jobs == 1 or len(todo) <= 1:
                for spec in todo:
                    handle(*_execute_safely(spec, str(out)))
            else:
                _run_pool(todo, str(out), jobs, handle)

    return RunSummary(
        experiment=experiment.name,
        records=rec_path,
        total=len(experiment.runs),
        resumed=resumed,
        completed=completed,
        failed=len(failures),
        wall_s=time.perf_counter() - t_start,
        failures=tuple(failures),
    )


def _run_pool(
    todo: Sequence[RunSpec],
    out_dir: str,
    jobs: int,
    handle: Callable[[bool, dict[str, Any]], None],
) -> None:
    """Keep at most ``2 * jobs`` runs queued so a kill leaves little work in flight."""
    pending: set[Future[tuple[bool, dict[str, Any]]]] = set()
    queue = iter(todo)
    window = 2 * jobs
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        try:
            for spec in queue:
                pending.add(pool.submit(_execute_safely, spec, out_dir))
                if len(pending) >= window:
                    break
            while pending:
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in finished:
                    handle(*fut.result())
                for spec in queue:
                    pending.add(pool.submit(_execute_safely, spec, out_dir))
                    if len(pending) >= window:
                        break
        except BaseException:
            for fut in pending:
                fut.cancel()
            pool.shutdown(wait=False, cancel_futures=True)
            raise


def summary_line(summary: RunSummary) -> str:
    """One human line about a :class:`RunSummary`."""
    from coverage_opt.experiments.progress import format_duration

    parts = [
        f"{summary.experiment}: {summary.resumed + summary.completed}/{summary.total} recorded",
        f"{summary.completed} new",
        f"{summary.resumed} resumed",
    ]
    if summary.failed:
        parts.append(f"{summary.failed} failed")
    parts.append(f"in {format_duration(summary.wall_s)}")
    return ", ".join(parts) + f" -> {summary.records}"
