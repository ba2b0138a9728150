"""Experiment runner: run an experiment's specs in parallel and record each as it finishes.

The specs come from :mod:`.spec` (an experiment TOML expanded to :class:`~.spec.RunSpec` values
with stable ids), each run's function from :mod:`.kinds`; the records file is handled by
:mod:`.records`.

:func:`run_experiment` appends one JSON line per finished run to ``OUT/<name>.jsonl`` as soon
as it finishes (flush + fsync), so a killed sweep loses at most the runs in flight; on restart,
the ids already recorded are skipped (a truncated last line, from a kill mid-write, is cut off
first). Runs that raise are not recorded as results: their tracebacks go to
``OUT/<name>.errors.jsonl`` and they are tried again on the next invocation.
"""

from __future__ import annotations

import json
import os
import time
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, TextIO

from coverage_opt.experiments.records import (
    SCHEMA_VERSION,
    append_line,
    lock,
    records_path,
    repair,
)
from coverage_opt.experiments.spec import (
    Experiment,
    RunSpec,
    artifact_name,
    load_experiment,
)
from coverage_opt.jsonable import to_jsonable
from coverage_opt.validate import integer_at_least

__all__ = [
    "RunSummary",
    "execute",
    "run_experiment",
    "summary_line",
]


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


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def execute(spec: RunSpec, out_dir: str | None) -> dict[str, Any]:
    """Run one spec in this process and return its record (without the environment block).

    The run kind returns a JSON-able dict; an optional ``"artifact"`` entry (bulky data such as
    trajectories) is written to ``out_dir/artifacts/<run_id>.json`` (atomically) and replaced in
    the record by its relative path. Exceptions propagate (the caller records them as failures).
    """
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

    with lock(rec_path):
        done_ids = {rec["run_id"] for rec in repair(rec_path)}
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
                    append_line(fh, payload)
                    completed += 1
                    if on_record is not None:
                        on_record(payload)
                else:
                    failures.append((payload["run_id"], payload["error"]))
                    with open(err_path, "a") as efh:
                        append_line(efh, payload)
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
