"""Executors: where the runs of a sweep are computed -- this machine's processes or a Dask cluster.

:func:`map_unordered` calls a picklable top-level function on every item and yields a
:class:`TaskOutcome` per item **in the driver, in completion order**; the caller (the experiment
runner, ``coverage-opt compare``) is the only writer of records and artifacts, so no shared
filesystem is needed and a killed driver loses only the runs in flight.

Executors (:data:`EXECUTORS`):

``local``
    ``jobs == 1``: in this process, one item after the other. ``jobs > 1``: a
    ``concurrent.futures.ProcessPoolExecutor`` of ``jobs`` processes.
``dask``
    A ``distributed`` cluster (optional dependency: ``pip install 'coverage-opt[dask]'``).
    Without ``scheduler`` an embedded ``distributed.LocalCluster`` of ``jobs`` single-threaded
    worker processes is started for the call and closed after it; with ``scheduler`` (an address
    such as ``tcp://10.0.0.5:8786``, or a scheduler file written by ``dask scheduler
    --scheduler-file``) the items go to that cluster, whose workers need coverage-opt (and the
    modules of any custom run kind) installed.

The local pool keeps at most ``window_factor x jobs`` items submitted, so a killed driver
leaves little work in flight. Dask gets the items in batches of :data:`DASK_BATCH`: its
scheduler holds them and hands each worker about one per thread at a time (its task queuing,
``distributed.scheduler.worker-saturation``), so there too only the runs being computed are
lost with the driver (the scheduler forgets the tasks of a client that went away), and
workers that join later get work at once. The results of the runs that finished since the
last look are gathered together (``as_completed(...).batches()``: one round trip per batch,
not per run). A Dask worker that dies (killed, out of memory, machine lost) loses only the items
it was running: the scheduler runs them again on another worker, up to its
``distributed.scheduler.allowed-failures`` (3 by default); an item that killed that many
workers comes back with :attr:`TaskOutcome.lost` set instead of a value.

This module knows nothing about experiments: the runner passes its worker function in (the
runner imports this module, never the reverse).
"""

from __future__ import annotations

import contextlib
import itertools
import os
import uuid
from collections.abc import Callable, Generator, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import Any

from coverage_opt.errors import InvalidParameterError
from coverage_opt.validate import integer_at_least

__all__ = [
    "EXECUTORS",
    "TaskOutcome",
    "check_executor",
    "map_unordered",
    "usable_cpus",
]

EXECUTORS: tuple[str, ...] = ("local", "dask")
"""Executor names accepted by :func:`map_unordered` (and ``--executor``)."""

DASK_INSTALL = "pip install 'coverage-opt[dask]'"

DASK_BATCH = 1000
"""Items submitted to a Dask scheduler at once (the next batch when half are done)."""


@dataclass(frozen=True, slots=True)
class TaskOutcome:
    """What came back for one item.

    Attributes
    ----------
    item : any
        The item as given.
    value : any
        ``fn(item)``; ``None`` when the item was lost.
    lost : str or None
        Why no value came back (a Dask item whose workers kept dying); ``None`` otherwise.
        Exceptions raised by ``fn`` itself are not caught here: the worker function should
        turn them into values (the runner's does).
    """

    item: Any
    value: Any
    lost: str | None = None


def usable_cpus() -> int:
    """CPUs this process may run on (``os.sched_getaffinity``; ``os.cpu_count`` elsewhere)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def check_executor(executor: str, scheduler: str | None = None) -> str:
    """Validate an executor name and scheduler address; return the name.

    Raises
    ------
    InvalidParameterError
        Unknown executor, a scheduler given with ``local``, an empty scheduler address, or
        ``dask`` without the ``distributed`` package installed.
    """
    if executor not in EXECUTORS:
        raise InvalidParameterError(
            f"executor must be one of {list(EXECUTORS)}, got {executor!r}"
        )
    if scheduler is not None:
        if executor != "dask":
            raise InvalidParameterError(
                f"a scheduler address needs executor 'dask', got executor {executor!r} "
                f"with scheduler {scheduler!r}"
            )
        if (
            not isinstance(scheduler, str)
            or not scheduler.strip()
            or (":" not in scheduler and not os.path.isfile(scheduler))
        ):
            raise InvalidParameterError(
                f"scheduler must be an address like 'tcp://HOST:8786' or an existing scheduler "
                f"file, got {scheduler!r}"
            )
    if executor == "dask":
        try:
            import distributed  # noqa: F401
        except ImportError as exc:
            raise InvalidParameterError(
                f"executor 'dask' needs the optional dependency dask[distributed] "
                f"({DASK_INSTALL}); importing it failed: {exc}"
            ) from None
    return executor


def map_unordered(
    fn: Callable[[Any], Any],
    items: Iterable[Any],
    *,
    executor: str = "local",
    scheduler: str | None = None,
    jobs: int = 1,
    window_factor: int = 2,
) -> Generator[TaskOutcome, None, None]:
    """Yield ``fn(item)`` for every item, as each finishes, computed by ``executor``.

    Parameters
    ----------
    fn : callable
        A module-level function (it is pickled by reference for the worker processes).
    items : iterable
        Picklable items; consumed lazily (at most the window is submitted ahead).
    executor : {"local", "dask"}
    scheduler : str, optional
        Dask only: address or scheduler file of an existing cluster; default an embedded
        ``LocalCluster``.
    jobs : int
        Worker processes of the local pool or of the embedded ``LocalCluster``; ``0`` = every
        usable CPU. Ignored with ``scheduler`` (the cluster has the workers it has).
    window_factor : int
        Local pool: items submitted ahead, per worker process.

    Yields
    ------
    TaskOutcome
        In completion order (``local`` with ``jobs == 1``: in item order).

    Notes
    -----
    Use the generator in a ``with contextlib.closing(...)`` block (or exhaust it): closing it
    early cancels what is still queued and shuts the pool / cluster connection down.
    """
    check_executor(executor, scheduler)
    jobs = integer_at_least(jobs, "jobs", 0)
    window_factor = integer_at_least(window_factor, "window_factor", 1)
    if jobs == 0:
        jobs = usable_cpus()
    if executor == "dask":
        return _dask(fn, items, scheduler, jobs)
    if jobs == 1:
        return (TaskOutcome(item, fn(item)) for item in items)
    return _pool(fn, items, jobs, window_factor)


def _pool(
    fn: Callable[[Any], Any], items: Iterable[Any], jobs: int, window_factor: int
) -> Generator[TaskOutcome, None, None]:
    """The local process pool, ``window_factor * jobs`` futures at a time."""
    queue = iter(items)
    window = window_factor * jobs
    pending: dict[Future[Any], Any] = {}
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        try:
            while True:
                for item in queue:
                    pending[pool.submit(fn, item)] = item
                    if len(pending) >= window:
                        break
                if not pending:
                    return
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in finished:
                    yield TaskOutcome(pending.pop(fut), fut.result())
        except BaseException:
            for fut in pending:
                fut.cancel()
            pool.shutdown(wait=False, cancel_futures=True)
            raise


LOCAL_CLUSTER_CONFIG: dict[str, Any] = {
    # the embedded cluster's housekeeping, made cheaper: on 2 cores every CPU-second the
    # scheduler, nannies and workers spend on it is taken from the runs
    "distributed.worker.profile.enabled": False,  # statistical profiler: a sample every 10 ms
    "distributed.admin.tick.interval": "1s",  # event-loop blocking monitor (default 20 ms)
    "distributed.admin.system-monitor.interval": "2s",  # CPU/memory/network sampling (500 ms)
    "distributed.worker.memory.monitor-interval": "1s",  # nanny's memory check (100 ms)
    "distributed.scheduler.work-stealing": False,  # queued on the scheduler: nothing to steal
}
"""Dask settings of the embedded ``LocalCluster`` (an external cluster keeps its own)."""


@contextlib.contextmanager
def dask_client(scheduler: str | None, jobs: int) -> Iterator[Any]:
    """A ``distributed.Client`` on ``scheduler`` or on a new ``LocalCluster`` of ``jobs`` workers.

    The embedded cluster has ``jobs`` worker processes of one thread each (numpy-bound runs:
    threads would share one GIL), listens on 127.0.0.1 only (its dashboard on a random port),
    runs with :data:`LOCAL_CLUSTER_CONFIG`, and is closed on exit.
    """
    import logging

    import dask
    from distributed import Client, LocalCluster

    if scheduler is None:
        with (
            dask.config.set(LOCAL_CLUSTER_CONFIG),
            LocalCluster(
                n_workers=jobs,
                threads_per_worker=1,
                processes=True,
                dashboard_address="127.0.0.1:0",  # no fixed port 8787 to collide on
                silence_logs=logging.ERROR,
            ) as cluster,
            Client(cluster) as client,
        ):
            yield client
        return
    try:  # the connect timeout is Dask's distributed.comm.timeouts.connect (30 s)
        if os.path.isfile(scheduler):
            client = Client(scheduler_file=scheduler)
        else:
            client = Client(scheduler)
    except (OSError, ValueError) as exc:
        raise InvalidParameterError(
            f"cannot connect to the Dask scheduler {scheduler!r}: {exc}"
        ) from None
    with client:
        yield client


def _dask(
    fn: Callable[[Any], Any],
    items: Iterable[Any],
    scheduler: str | None,
    jobs: int,
    batch: int = DASK_BATCH,
) -> Generator[TaskOutcome, None, None]:
    """Submit to a Dask cluster in batches; results gathered in the background as they finish."""
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    queue = iter(items)
    tag = uuid.uuid4().hex[:8]
    count = 0
    with dask_client(scheduler, jobs) as client:
        pending: dict[str, tuple[Any, Any]] = {}  # key -> (future, item)

        def submit() -> list[Any]:
            nonlocal count
            chunk = list(itertools.islice(queue, batch))
            keys = [f"coverage-opt-{tag}-{count + k}" for k in range(len(chunk))]
            count += len(chunk)
            futures = client.map(fn, chunk, key=keys, pure=False) if chunk else []
            for fut, item in zip(futures, chunk, strict=True):
                pending[fut.key] = (fut, item)
            return futures

        ac = as_completed(submit())
        try:
            for done in ac.batches():  # whatever finished since the last batch
                finished = [f for f in done if f.status == "finished"]
                values = client.gather(finished) if finished else []  # one round trip
                for fut, value in zip(finished, values, strict=True):
                    yield TaskOutcome(pending.pop(fut.key)[1], value)
                for fut in done:
                    if fut.status == "finished":
                        continue
                    _, item = pending.pop(fut.key)
                    error = fut.exception() if fut.status == "error" else None
                    if isinstance(error, BaseException) and not isinstance(error, KilledWorker):
                        raise error  # fn raised: not caught here (see TaskOutcome)
                    reason = f"KilledWorker: {error}" if error is not None else fut.status
                    yield TaskOutcome(item, None, lost=reason)
                del done, finished, values
                if len(pending) <= batch // 2:
                    ac.update(submit())
        finally:
            ac.clear()  # forget what is still queued (the driver closing early) ...
            if pending:  # ... and cancel it on the cluster
                client.cancel([f for f, _ in pending.values()])
