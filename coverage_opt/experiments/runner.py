"""Experiment runner: run an experiment's specs in parallel and record each as it finishes.

The specs come from :mod:`.spec` (an experiment TOML expanded to :class:`~.spec.RunSpec` values
with stable ids), each run's function from :mod:`.kinds`; the records file is handled by
:mod:`.records`.

:func:`run_experiment` appends one JSON line per finished run to ``OUT/<name>.jsonl`` as soon
as it finishes (flush + fsync), so a killed sweep loses at most the runs in flight; on restart,
the ids already recorded are skipped (a truncated last line, from a kill mid-write, is cut off
first). Runs that raise are not recorded as results: their tracebacks go to
``OUT/<name>.errors.jsonl`` and they are tried again on the next invocation.

**Faults.** The records file is locked by the runner process itself (an OS lock on the file,
:class:`~.records.RecordsWriter`). The local pool's worker processes are *spawned* (not
forked), so they never inherit the lock, and each one watches its parent: a worker whose runner
died (killed alone, by ``kill -9 PID``) removes its temporary artifact and exits within a
fraction of a second, so a resumed run is never blocked by orphans. Ctrl-C / SIGTERM stop the
workers (SIGTERM, then SIGKILL after :data:`STOP_GRACE_S`); Dask workers belong to their
cluster and never touch the records. Artifacts are written to ``artifacts/<id>.json.tmp<pid>``
and renamed into place; the temporary file is removed on every exit path (an exception such as
a full disk, SIGTERM, a dead parent), and a run that starts removes the ones of dead processes
for its own run ids (left by SIGKILL).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import re
import signal
import socket
import threading
import time
import traceback
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from types import FrameType
from typing import Any, TextIO

from coverage_opt.errors import CoverageOptError
from coverage_opt.experiments.records import (
    ERROR_RECORDS,
    RUN_RECORDS,
    SCHEMA_VERSION,
    RecordsWriter,
    records_path,
)
from coverage_opt.experiments.spec import (
    MAX_RUNS,
    Experiment,
    RunSpec,
    artifact_name,
    load_experiment,
)
from coverage_opt.fileio import check_outputs, prepare_dir
from coverage_opt.jsonable import dumps
from coverage_opt.validate import integer_at_least

__all__ = [
    "RunSummary",
    "RunnerError",
    "STOP_GRACE_S",
    "execute",
    "run_experiment",
    "summary_line",
]

STOP_GRACE_S = 5.0
"""Seconds a worker gets after SIGTERM before it is killed (Ctrl-C or an error in the runner)."""

_WATCH_PERIOD_S = 0.2
"""How often a worker checks that its runner is still alive [s]."""


class RunnerError(CoverageOptError, RuntimeError):
    """The runner cannot go on (a worker process died); what is recorded stays recorded."""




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


_CURRENT_TMP: Path | None = None
"""The temporary artifact this process is writing (removed by the worker's exit paths)."""


def _drop_tmp() -> None:
    tmp = _CURRENT_TMP
    if tmp is not None:
        with contextlib.suppress(OSError):
            tmp.unlink()


def _tmp_path(target: Path) -> Path:
    return target.with_name(f"{target.name}.tmp{os.getpid()}")


_TMP_NAME = re.compile(r"(?P<name>.+\.json)\.tmp(?P<pid>\d+)")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return True


def _remove_stale_tmp(out_dir: Path, run_ids: Iterable[str]) -> int:
    """Remove ``artifacts/<id>.json.tmp<pid>`` of the given runs whose process is gone."""
    folder = out_dir / "artifacts"
    if not folder.is_dir():
        return 0
    names = {Path(artifact_name(r)).name for r in run_ids}
    removed = 0
    for entry in folder.iterdir():
        m = _TMP_NAME.fullmatch(entry.name)
        if m is None or m["name"] not in names or _alive(int(m["pid"])):
            continue
        with contextlib.suppress(FileNotFoundError):
            entry.unlink()
            removed += 1
    return removed


def execute(spec: RunSpec, out_dir: str | None) -> dict[str, Any]:
    """Run one spec in this process and return its record (without the environment block).

    The run kind returns a JSON-able dict; an optional ``"artifact"`` entry (bulky data such as
    trajectories) is written to ``out_dir/artifacts/<run_id>.json`` (atomically: a temporary
    file renamed into place, removed if anything fails, :func:`write_artifact`) and replaced in
    the record by its relative path. Exceptions propagate (the caller records them as failures).
    """
    record, artifact = _compute(spec)
    if artifact is not None and out_dir is not None:
        record["artifact"] = artifact_name(spec.run_id)
        write_artifact(Path(out_dir) / record["artifact"], dumps(artifact))
    return record


def write_artifact(target: Path, data: bytes) -> None:
    """Write ``data`` to ``target`` atomically (temporary file, fsync, rename); the temporary
    file is removed on every exit path (an error such as a full disk, SIGTERM in a worker)."""
    global _CURRENT_TMP
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = _tmp_path(target)
    _CURRENT_TMP = tmp
    try:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    finally:
        _drop_tmp()
        _CURRENT_TMP = None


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
            "error": f"{type(exc).__name__}: {' '.join(str(exc).split())}",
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


def _worker_exit(signum: int, frame: FrameType | None) -> None:
    """SIGTERM in a worker: remove the temporary artifact and exit at once."""
    _drop_tmp()
    os._exit(128 + signum)


def _watch_parent(parent: int) -> None:
    """Exit this worker (removing its temporary artifact) once its runner process is gone."""
    while True:
        time.sleep(_WATCH_PERIOD_S)
        if os.getppid() != parent:
            _drop_tmp()
            os._exit(1)


def _worker_init(parent: int) -> None:
    """Initializer of every pool worker: Ctrl-C is the runner's to handle, SIGTERM exits
    cleanly, and a watcher thread ends the worker when the runner dies."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _worker_exit)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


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
    max_total: int = MAX_RUNS,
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
    max_total : int
        Largest number of runs the experiment may define
        (:data:`~coverage_opt.experiments.spec.MAX_RUNS`), checked before any list of runs is
        built.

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
    experiment = (
        spec_path
        if isinstance(spec_path, Experiment)
        else load_experiment(spec_path, max_total=max_total)
    )
    out = prepare_dir(out_dir, "the output folder")
    rec_path = records_path(out, experiment)
    err_path = out / f"{experiment.name}.errors.jsonl"
    check_outputs({"records file": rec_path, "errors file": err_path}, experiment.sources)
    t_start = time.perf_counter()
    env = environment()
    failures: list[tuple[str, str]] = []
    completed = 0

    with RecordsWriter.open(rec_path, RUN_RECORDS) as writer, contextlib.ExitStack() as stack:
        done_ids = {rec["run_id"] for rec in writer.records}
        todo = [spec for spec in experiment.runs if spec.run_id not in done_ids]
        resumed = len(experiment.runs) - len(todo)
        _remove_stale_tmp(out, (spec.run_id for spec in todo))
        if max_runs is not None:
            todo = todo[:max_runs]
        bar = None
        if progress:
            stream = progress if not isinstance(progress, bool) else None
            bar = ProgressBar(len(experiment.runs), resumed, stream=stream, label=experiment.name)
            bar.start()
        errors: list[RecordsWriter] = []

        def handle(ok: bool, payload: dict[str, Any]) -> None:
            nonlocal completed
            if ok:
                payload["env"] = env
                writer.append(payload)
                completed += 1
                if on_record is not None:
                    on_record(payload)
            else:
                failures.append((payload["run_id"], payload["error"]))
                if not errors:  # opened (and checked) at the first failure
                    errors.append(
                        stack.enter_context(RecordsWriter.open(err_path, ERROR_RECORDS, lock=False))
                    )
                errors[0].append(payload)
            if bar is not None:
                bar.update(done=resumed + completed, failed=len(failures))

        if executor != "local" and todo:  # (nothing to run: no cluster started)
            _run_detached(todo, out, executor, scheduler, jobs, handle)
        elif jobs == 1 or len(todo) <= 1:
            for spec in todo:
                handle(*_execute_safely(spec, str(out)))
        else:
            try:
                _run_pool(todo, str(out), jobs, handle)
            finally:
                _remove_stale_tmp(out, (spec.run_id for spec in todo))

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
    """Keep at most ``2 * jobs`` runs queued so a kill leaves little work in flight.

    The workers are spawned (a fresh interpreter each: no inherited lock, no inherited state),
    ignore Ctrl-C and watch their parent (:func:`_worker_init`). Any exception here -- Ctrl-C,
    SIGTERM, a records error -- stops them (:func:`_stop_workers`) before it propagates.
    """
    pending: set[Future[tuple[bool, dict[str, Any]]]] = set()
    queue = iter(todo)
    window = 2 * jobs
    pool = ProcessPoolExecutor(
        max_workers=jobs,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_worker_init,
        initargs=(os.getpid(),),
    )
    try:
        for spec in queue:
            pending.add(pool.submit(_execute_safely, spec, out_dir))
            if len(pending) >= window:
                break
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                try:
                    outcome = fut.result()
                except BrokenProcessPool as exc:
                    raise RunnerError(
                        "a worker process died while running (killed by a signal, or out of "
                        "memory); the finished runs are recorded: run the same command again to "
                        "resume"
                    ) from exc
                handle(*outcome)
            for spec in queue:
                pending.add(pool.submit(_execute_safely, spec, out_dir))
                if len(pending) >= window:
                    break
    except BaseException:
        _stop_workers(pool)
        raise
    pool.shutdown(wait=True)


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """Cancel queued runs and end the workers: SIGTERM, then SIGKILL after the grace time."""
    # ProcessPoolExecutor has no public way to end running workers before Python 3.14
    # (terminate_workers); its process table is the documented-by-use ``_processes``
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        with contextlib.suppress(Exception):
            proc.terminate()
    deadline = time.monotonic() + STOP_GRACE_S
    for proc in procs:
        with contextlib.suppress(Exception):
            proc.join(max(0.0, deadline - time.monotonic()))
            if proc.is_alive():
                proc.kill()
                proc.join(1.0)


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
