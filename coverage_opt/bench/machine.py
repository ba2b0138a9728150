"""Description of the machine a benchmark ran on.

Every result file carries one, so that absolute times can be read in context: CPU model and
frequency, logical and physical cores (and how many this process may use), RAM, OS, Python and
package versions, the BLAS thread settings (``OPENBLAS_NUM_THREADS``, ``OMP_NUM_THREADS``, ...),
and the git commit of the checkout when there is one.
"""

from __future__ import annotations

import datetime as _dt
import os
import platform
import sys
from pathlib import Path
from typing import Any

from coverage_opt.experiments.meta import PACKAGES as _RECORD_PACKAGES
from coverage_opt.experiments.meta import git_commit
from coverage_opt.experiments.meta import package_versions as _record_versions

__all__ = ["describe_machine", "cpu_info", "memory_total_bytes", "package_versions"]

PACKAGES: tuple[str, ...] = (*_RECORD_PACKAGES, "ompl")
"""Distributions whose versions are recorded (``None`` when not installed): those of every run
record (:data:`coverage_opt.experiments.meta.PACKAGES`) plus OMPL."""

THREAD_ENV: tuple[str, ...] = (
    "OPENBLAS_NUM_THREADS",
    "OMP_NUM_THREADS",
    "MKL_NUM_THREADS",
    "BLIS_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
    "NUMEXPR_NUM_THREADS",
)
"""Environment variables that set BLAS/OpenMP thread counts (recorded verbatim, or ``None``)."""


def cpu_info(path: str | Path = "/proc/cpuinfo") -> dict[str, Any]:
    """CPU model, nominal MHz, logical and physical core counts.

    Parameters
    ----------
    path : str or Path
        The ``/proc/cpuinfo`` file (a parameter so the parser can be tested on a copy).

    Returns
    -------
    dict
        ``model`` (str or None), ``mhz`` (float or None, of the first CPU listed),
        ``logical_cores`` (int), ``physical_cores`` (int or None: distinct
        (physical id, core id) pairs), ``usable_cores`` (CPUs this process may run on).
    """
    model: str | None = None
    mhz: float | None = None
    cores: set[tuple[str, str]] = set()
    physical = core = None
    logical_from_file = 0
    try:
        text = Path(path).read_text()
    except OSError:
        text = ""
    for line in text.splitlines():
        key, _, value = line.partition(":")
        key, value = key.strip(), value.strip()
        if key == "processor":
            logical_from_file += 1
            physical = core = None
        elif key == "model name" and model is None:
            model = value
        elif key == "cpu MHz" and mhz is None:
            try:
                mhz = float(value)
            except ValueError:
                mhz = None
        elif key == "physical id":
            physical = value
        elif key == "core id":
            core = value
        if physical is not None and core is not None:
            cores.add((physical, core))
    if model is None:
        model = platform.processor() or None
    try:
        usable = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        usable = os.cpu_count() or 1
    return {
        "model": model,
        "mhz": mhz,
        "logical_cores": os.cpu_count() or logical_from_file or 1,
        "physical_cores": len(cores) or None,
        "usable_cores": usable,
    }


def memory_total_bytes(path: str | Path = "/proc/meminfo") -> int | None:
    """Total RAM [bytes] from ``MemTotal`` in ``/proc/meminfo`` (None if unavailable)."""
    try:
        for line in Path(path).read_text().splitlines():
            if line.startswith("MemTotal:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def package_versions(names: tuple[str, ...] = PACKAGES) -> dict[str, str | None]:
    """Installed versions of ``names`` (``None`` for a missing distribution) and ``python``.

    The run records' function: :func:`coverage_opt.experiments.meta.package_versions`.
    """
    return _record_versions(names)


def _blas() -> dict[str, Any]:
    """numpy's BLAS/LAPACK library name and version, as numpy reports them."""
    try:
        import numpy as np

        config = np.show_config(mode="dicts")  # numpy >= 1.26
        deps = config.get("Build Dependencies", {})
        return {
            name: {k: deps[name].get(k) for k in ("name", "version") if k in deps[name]}
            for name in ("blas", "lapack")
            if name in deps
        }
    except Exception as exc:  # noqa: BLE001 - informative only; older numpy lacks mode="dicts"
        return {"error": f"{type(exc).__name__}: {exc}"}


def _load_average() -> list[float] | None:
    """1, 5 and 15 minute load averages: other work on the machine skews absolute times."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except (AttributeError, OSError):
        return None


def describe_machine() -> dict[str, Any]:
    """Everything needed to read a benchmark's absolute numbers in context.

    Returns
    -------
    dict
        ``cpu`` (see :func:`cpu_info`), ``memory_total_bytes``, ``platform``, ``python``,
        ``packages``, ``blas``, ``thread_env``, ``load_average``, ``git_commit``,
        ``timestamp`` (UTC, ISO 8601).

    Examples
    --------
    >>> m = describe_machine()
    >>> m["cpu"]["logical_cores"] >= 1 and "numpy" in m["packages"]
    True
    """
    return {
        "cpu": cpu_info(),
        "memory_total_bytes": memory_total_bytes(),
        "platform": platform.platform(),
        "python": sys.version.split()[0],
        "python_implementation": platform.python_implementation(),
        "packages": package_versions(),
        "blas": _blas(),
        "thread_env": {name: os.environ.get(name) for name in THREAD_ENV},
        "load_average": _load_average(),
        "git_commit": git_commit(),
        "timestamp": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
    }
