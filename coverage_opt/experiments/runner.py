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

import contextlib
import os
import socket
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
from coverage_opt.jsonable import dumps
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
    record, artifact = _compute(spec)
    if artifact is not None and out_dir is not None:
        record["artifact"] = artifact_name(spec.run_id)
        write_artifact(Path(out_dir) / record["artifact"], dumps(artifact))
    return record


def write_artifact(target: Path, data: bytes) -> None:
    """Write ``data`` to ``target`` atomically (temporary file, fsync, rename)."""
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(target.name + f".tmp{os.getpid()}")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, target)


def _compute(spec: RunSpec) -> tuple[dict[str, Any], Any]:
    """Run one spec: (record with ``artifact`` None, the run's artifact or None)."""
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
    record = {"schema": SCHEMA_VERSION, **spec.describe()}
    record.update(
        status="ok",
        result=result,
        artifact=None,
        timings={"started": started, "finished": _now(), "wall_s": wall, "cpu_s": cpu},
        worker={"pid": os.getpid(), "host": socket.gethostname()},
    )
    return record, artifact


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


def _execute_detached(spec: RunSpec) -> tuple[bool, dict[str, Any], bytes | None]:
    """Worker entry point of remote executors: the artifact comes back as JSON bytes.

    (True, record, artifact bytes or None) or (False, failure description, None); the driver
    writes the artifact (:func:`write_artifact`) before the record that points at it.
    """
    try:
        record, artifact = _compute(spec)
        data = None
        if artifact is not None:
            data = dumps(artifact)
            record["artifact"] = artifact_name(spec.run_id)
        return True, record, data
    except Exception as exc:  # recorded in the errors file and retried on the next invocation
        return False, _failure(spec, f"{type(exc).__name__}: {exc}", traceback.format_exc()), None


def _failure(spec: RunSpec, error: str, trace: str) -> dict[str, Any]:
    """A failure description (the errors file's line) for a detached run."""
    return {"run_id": spec.run_id, "kind": spec.kind, "time": _now(), "error": error,
            "traceback": trace}


def run_experiment(
    spec_path: str | os.PathLike[str] | Experiment,
    out_dir: str | os.PathLike[str],
    jobs: int = 1,
    progress: bool | TextIO = False,
    *,
    max_runs: int | None = None,
    on_record: Callable[[dict[str, Any]], None] | None = None,
    executor: str = "local",
    scheduler: str | None = None,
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
        Worker processes (``concurrent.futures.ProcessPoolExecutor``, or the workers of the
        embedded Dask ``LocalCluster``); ``1`` runs in this process (``local``); ``0`` uses
        every usable CPU.
    progress : bool or text stream
        Draw a progress bar on stderr (or on the given stream).
    max_runs : int, optional
        Stop after this many new runs finished (the rest stays for the next invocation).
    on_record : callable, optional
        Called with each record after it is written (e.g. for tests).
    executor : {"local", "dask"}
        Where the runs are computed (:mod:`coverage_opt.experiments.executors`): this machine's
        process pool, or Dask -- an embedded ``LocalCluster``, or the cluster at ``scheduler``.
        With ``dask`` the artifacts come back to this process, which writes them.
    scheduler : str, optional
        Address (``tcp://HOST:8786``) or scheduler file of an existing Dask cluster.

    Returns
    -------
    RunSummary
    """
    from coverage_opt.experiments.executors import check_executor
    from coverage_opt.experiments.meta import environment
    from coverage_opt.experiments.progress import ProgressBar

    check_executor(executor, scheduler)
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

            if executor != "local" and todo:  # (nothing to run: no cluster started)
                _run_detached(todo, out, executor, scheduler, jobs, handle)
            elif jobs == 1 or len(todo) <= 1:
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


def _run_detached(
    todo: Sequence[RunSpec],
    out: Path,
    executor: str,
    scheduler: str | None,
    jobs: int,
    handle: Callable[[bool, dict[str, Any]], None],
) -> None:
    """Run on a remote executor; artifacts come back as bytes and are written here."""
    from coverage_opt.experiments.executors import map_unordered

    outcomes = map_unordered(
        _execute_detached, todo, executor=executor, scheduler=scheduler, jobs=jobs
    )
    with contextlib.closing(outcomes):
        for outcome in outcomes:
            if outcome.lost is not None:  # its workers kept dying: a failure, retried next time
                handle(False, _failure(outcome.item, outcome.lost, ""))
                continue
            ok, payload, data = outcome.value
            if ok and data is not None:
                write_artifact(out / payload["artifact"], data)
            handle(ok, payload)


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
