"""Timing and peak-memory measurement for the benchmarks.

Time
    :func:`time_call` runs a callable ``warmup`` times unmeasured, then ``repeats`` times, each
    timed with :func:`time.perf_counter` (monotonic, highest available resolution, includes
    time spent sleeping or waiting on other processes -- the right clock for "how long does the
    user wait"). It reports every sample and their median (robust to one-off hiccups from the
    scheduler or the garbage collector); min and max are kept for the spread. Very fast calls can
    be batched (``number`` calls per sample) so that one sample is well above the timer's
    resolution.

Memory
    Two complementary measures, because neither alone is right:

    * :func:`traced_peak` -- ``tracemalloc`` peak of the Python heap during the call, which
      includes numpy's array buffers (numpy reports its allocations to tracemalloc) but **not**
      memory allocated directly by C libraries (GEOS inside shapely, Qhull inside scipy's
      Voronoi, IPOPT). It is attributable to the call exactly (``reset_peak`` before it), but
      tracing slows allocation-heavy code by 2--5x, so it runs separately from the timed runs.
    * :func:`rss_high_water` -- ``resource.getrusage(RUSAGE_SELF).ru_maxrss``, the process's
      resident-set high-water mark, which sees *every* allocation (C libraries too) but is
      process-wide and monotone: it cannot be reset. :func:`run_isolated` therefore runs a
      measurement in a fresh child process and reports ``ru_maxrss`` after the call minus the
      resident size just before it (after imports), i.e. the extra peak the call caused.

    The scaling suite reports both; the RSS figure is the one that matters for "does 10^6 disks
    fit in memory", the tracemalloc figure is the one that tells which Python/numpy code
    allocates.
"""

from __future__ import annotations

import gc
import multiprocessing
import os
import resource
import statistics
import time
import tracemalloc
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from coverage_opt.errors import InvalidParameterError

__all__ = [
    "Timing",
    "time_call",
    "traced_peak",
    "rss_high_water",
    "current_rss",
    "run_isolated",
    "summarize",
]


@dataclass(frozen=True, slots=True)
class Timing:
    """Wall-clock samples of one measured call.

    Parameters
    ----------
    samples : tuple of float
        Seconds per call of each repeat [s] (a batched sample is divided by ``number``).
    number : int
        Calls per sample.
    """

    samples: tuple[float, ...]
    number: int = 1

    @property
    def median(self) -> float:
        """Median seconds per call [s]."""
        return float(statistics.median(self.samples))

    @property
    def min(self) -> float:
        """Fastest sample [s]."""
        return float(min(self.samples))

    @property
    def max(self) -> float:
        """Slowest sample [s]."""
        return float(max(self.samples))

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON form: median, min, max, repeats, number and all samples [s]."""
        return {
            "median_s": self.median,
            "min_s": self.min,
            "max_s": self.max,
            "repeats": len(self.samples),
            "number": self.number,
            "samples_s": list(self.samples),
        }


def time_call(
    fn: Callable[[], Any], *, repeats: int = 5, warmup: int = 1, number: int = 1
) -> tuple[Timing, Any]:
    """Time ``fn()`` with :func:`time.perf_counter`.

    Parameters
    ----------
    fn : callable
        Called without arguments.
    repeats : int
        Number of timed samples (>= 1).
    warmup : int
        Unmeasured calls first (>= 0): imports, caches, JIT-like first-call costs.
    number : int
        Calls per sample (>= 1); the sample is the mean over them.

    Returns
    -------
    (Timing, object)
        The samples and the return value of the last call.

    Raises
    ------
    InvalidParameterError
        If ``repeats < 1``, ``warmup < 0`` or ``number < 1``.

    Examples
    --------
    >>> t, value = time_call(lambda: sum(range(100)), repeats=3, warmup=0)
    >>> value, len(t.samples), t.min <= t.median <= t.max
    (4950, 3, True)
    """
    if repeats < 1 or warmup < 0 or number < 1:
        raise InvalidParameterError(
            f"time_call needs repeats >= 1, warmup >= 0, number >= 1; "
            f"got repeats={repeats}, warmup={warmup}, number={number}"
        )
    result: Any = None
    for _ in range(warmup):
        result = fn()
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(number):
            result = fn()
        samples.append((time.perf_counter() - start) / number)
    return Timing(tuple(samples), number), result


def traced_peak(fn: Callable[[], Any]) -> tuple[int, Any]:
    """Peak Python-heap bytes (``tracemalloc``) allocated while ``fn()`` runs.

    Counts Python objects and numpy buffers, not memory C libraries allocate themselves (see the
    module docstring). If tracemalloc was already tracing, the caller's tracing is left running.

    Returns
    -------
    (int, object)
        Peak traced bytes above the level at the start of the call, and ``fn()``'s value.

    Examples
    --------
    >>> import numpy as np
    >>> peak, _ = traced_peak(lambda: np.ones(1_000_000).sum())
    >>> peak >= 8_000_000
    True
    """
    was_tracing = tracemalloc.is_tracing()
    gc.collect()
    if not was_tracing:
        tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        before, _ = tracemalloc.get_traced_memory()
        result = fn()
        _, peak = tracemalloc.get_traced_memory()
    finally:
        if not was_tracing:
            tracemalloc.stop()
    return max(0, peak - before), result


def _vm_hwm() -> int | None:
    """``VmHWM`` of ``/proc/self/status`` [bytes], ``None`` where there is no such file."""
    try:
        with open("/proc/self/status") as fh:
            lines = fh.read().splitlines()
    except OSError:
        return None
    for line in lines:
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) * 1024  # kB
    return None


def rss_high_water() -> int:
    """This process's resident-set high-water mark [bytes].

    ``VmHWM`` of ``/proc/self/status`` where it exists (Linux): the mark of this process image,
    reset by ``exec``. ``ru_maxrss`` (the fallback elsewhere) is not: on Linux a spawned child
    inherits the resident size its parent had at the fork, so a child of a large parent (a test
    run that imported every stage) would report the parent's size as its own peak.
    """
    hwm = _vm_hwm()
    if hwm is not None:
        return hwm
    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024


def current_rss() -> int:
    """This process's current resident set size [bytes] (``/proc/self/statm``; Linux only).

    Falls back to :func:`rss_high_water` where ``/proc`` is missing.
    """
    try:
        with open("/proc/self/statm") as fh:
            pages = int(fh.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return rss_high_water()


def _child(target: Callable[..., Any], kwargs: Mapping[str, Any], queue: Any) -> None:
    try:
        gc.collect()
        rss_before = current_rss()
        high_before = rss_high_water()
        value = target(**kwargs)
        high_after = rss_high_water()
        queue.put(
            {
                "ok": True,
                "value": value,
                "rss_before_bytes": rss_before,
                "rss_peak_bytes": high_after,
                # Extra peak of the call: high-water mark after it minus the resident size just
                # before it. Exact when the call set a new mark (``new_high_water``); otherwise
                # an upper bound (the mark was set during the imports).
                "rss_peak_delta_bytes": max(0, high_after - rss_before),
                "new_high_water": high_after > high_before,
            }
        )
    except BaseException as exc:  # noqa: BLE001 - reported to the parent, re-raised there
        queue.put({"ok": False, "error": f"{type(exc).__name__}: {exc}"})


def run_isolated(
    target: Callable[..., Any], kwargs: Mapping[str, Any] | None = None, *, timeout: float = 3600
) -> dict[str, Any]:
    """Run ``target(**kwargs)`` in a fresh ``spawn`` child process and measure its RSS peak.

    The child imports what ``target``'s module imports, records its resident size, runs the
    call, and reports ``ru_maxrss``. The call's ``value`` must be picklable (plain data).

    Parameters
    ----------
    target : callable
        A module-level function (it is pickled by reference).
    kwargs : mapping, optional
        Keyword arguments (picklable).
    timeout : float
        Seconds to wait for the child [s].

    Returns
    -------
    dict
        ``value``, ``rss_before_bytes``, ``rss_peak_bytes`` and ``rss_peak_delta_bytes``.

    Raises
    ------
    RuntimeError
        If the child fails (its exception is named in the message) or times out.
    """
    ctx = multiprocessing.get_context("spawn")
    queue = ctx.Queue()
    proc = ctx.Process(target=_child, args=(target, dict(kwargs or {}), queue))
    proc.start()
    try:
        report = queue.get(timeout=timeout)
    except Exception as exc:  # queue.Empty on timeout
        proc.kill()
        proc.join()
        raise RuntimeError(
            f"isolated run of {target.__name__} timed out after {timeout} s"
        ) from exc
    proc.join()
    if not report["ok"]:
        raise RuntimeError(f"isolated run of {target.__name__} failed: {report['error']}")
    del report["ok"]
    return report


def summarize(values: list[float] | tuple[float, ...]) -> dict[str, float | int]:
    """Distribution summary: count, min, p05, p25, median, p75, p95, max, mean.

    Non-finite values are dropped and counted in ``dropped``.

    Examples
    --------
    >>> s = summarize([1.0, 2.0, 3.0, 4.0, 5.0])
    >>> s["median"], s["min"], s["max"], s["count"]
    (3.0, 1.0, 5.0, 5)
    """
    import numpy as np

    arr = np.asarray([v for v in values if v is not None], dtype=float)
    finite = arr[np.isfinite(arr)]
    out: dict[str, float | int] = {
        "count": int(finite.size),
        "dropped": int(len(values) - finite.size),
    }
    if finite.size == 0:
        return out
    q = np.quantile(finite, [0.0, 0.05, 0.25, 0.5, 0.75, 0.95, 1.0])
    for key, value in zip(("min", "p05", "p25", "median", "p75", "p95", "max"), q, strict=True):
        out[key] = float(value)
    out["mean"] = float(finite.mean())
    return out
