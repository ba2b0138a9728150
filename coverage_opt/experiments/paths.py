"""Paths of experiment and scenario files: ``builtin:NAME`` (package data) or relative paths.

:func:`resolve_path` turns an entry as written in an experiment (or on the command line) into a
file path: ``builtin:NAME`` names a file shipped in ``coverage_opt/data/``, anything else is
taken relative to the folder of the file that names it. It sits below the expander
(:mod:`.spec`) and the run kinds (:mod:`.stage_runs`), which both resolve paths with it.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from coverage_opt.errors import ScenarioError

__all__ = ["BUILTIN_PREFIX", "resolve_path"]

BUILTIN_PREFIX = "builtin:"
"""Prefix of paths that name a file shipped in ``coverage_opt/data/``."""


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
