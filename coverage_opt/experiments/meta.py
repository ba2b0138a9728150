"""The environment block stored with every run record: package versions, host and commit.

Versions are read from the installed distributions' metadata (:mod:`importlib.metadata`), so
nothing heavy (casadi, cvxpy) is imported to learn them.
"""

from __future__ import annotations

import functools
import os
import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

__all__ = ["PACKAGES", "package_versions", "host_info", "environment", "git_commit"]

PACKAGES: tuple[str, ...] = (
    "coverage-opt",
    "numpy",
    "scipy",
    "shapely",
    "casadi",
    "cvxpy",
    "clarabel",
    "matplotlib",
)
"""Distributions whose versions every record holds (plus ``python``)."""


def package_versions(packages: tuple[str, ...] = PACKAGES) -> dict[str, str | None]:
    """Installed version of each distribution (``None`` if not installed), and ``python``.

    ``coverage-opt`` falls back to :data:`coverage_opt.__version__` when the package is used from
    a checkout without being installed.

    Examples
    --------
    >>> v = package_versions(("numpy",))
    >>> sorted(v) == ["numpy", "python"] and v["python"] == platform.python_version()
    True
    """
    out: dict[str, str | None] = {"python": platform.python_version()}
    for name in packages:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    if "coverage-opt" in packages and out.get("coverage-opt") is None:
        from coverage_opt import __version__

        out["coverage-opt"] = f"{__version__} (checkout)"
    return out


def host_info() -> dict[str, Any]:
    """Host name, OS, machine, processor, CPU count and Python implementation."""
    try:
        usable: int | None = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        usable = os.cpu_count()
    return {
        "hostname": platform.node(),
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor() or None,
        "cpu_count": os.cpu_count(),
        "cpu_usable": usable,
        "python_implementation": platform.python_implementation(),
        "python_executable": sys.executable,
    }


def environment() -> dict[str, Any]:
    """The full environment block: ``{"versions": ..., "host": ..., "commit": ...}``
    (``commit``: :func:`git_commit`, the code the records come from when it runs from a
    checkout)."""
    return {"versions": package_versions(), "host": host_info(), "commit": git_commit()}


@functools.cache
def git_commit() -> str | None:
    """Commit of the checkout this package runs from (``-dirty`` if tracked files changed).

    ``None`` when the package is not the top of a git checkout (an installed wheel, also one
    in a virtual environment inside some repository) or git is missing. Read once per process:
    the code that runs is the code imported at the start, whatever is committed later.
    """
    root = Path(__file__).resolve().parents[2]
    try:
        out = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "--show-toplevel", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    lines = out.stdout.split()
    if len(lines) != 2 or Path(lines[0]).resolve() != root:
        return None
    commit = lines[1]
    try:
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        dirty = ""
    return commit + ("-dirty" if dirty else "")
