"""Run kinds: what one run of an experiment computes.

A run kind is a function::

    fn(scenario: dict | None, *, solver: str | None, seed: int | None, params: dict) -> dict

returning a JSON-able result. An optional ``"artifact"`` entry holds bulky data (trajectories,
polygons) that the runner stores in a separate file beside the records. Kinds are named in
:data:`KINDS` (``"name" -> "module:function"``, imported only when run); an experiment may also
name any importable ``"package.module:function"`` directly.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

from coverage_opt.errors import ScenarioError

__all__ = ["KINDS", "RunFunction", "check_kind", "resolve_kind"]

RunFunction = Callable[..., dict[str, Any]]

KINDS: dict[str, str] = {
    "simulate": "coverage_opt.experiments.stage_runs:run_simulate",
    "segment": "coverage_opt.experiments.stage_runs:run_segment",
    "density": "coverage_opt.experiments.stage_runs:run_density",
    "cover_modes": "coverage_opt.experiments.stage_runs:run_cover_modes",
    "square_cover": "coverage_opt.experiments.stage_runs:run_square_cover",
    "patrol": "coverage_opt.experiments.stage_runs:run_patrol",
    "compare": "coverage_opt.experiments.stage_runs:run_compare",
    "lanes_compare": "coverage_opt.experiments.lane_runs:run_lanes_compare",
}
"""Built-in run kinds (name -> ``module:function``)."""


def check_kind(kind: str) -> None:
    """Raise :class:`ScenarioError` unless ``kind`` is a built-in name or ``module:function``."""
    if kind in KINDS:
        return
    if ":" in kind:
        module, _, func = kind.partition(":")
        if module and func and all(part.isidentifier() for part in module.split(".")):
            if func.isidentifier():
                return
    raise ScenarioError(
        f"unknown run kind {kind!r}; expected one of {sorted(KINDS)} or 'package.module:function'"
    )


def resolve_kind(kind: str) -> RunFunction:
    """Import and return the run function of ``kind``."""
    check_kind(kind)
    target = KINDS.get(kind, kind)
    module_name, _, func_name = target.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ScenarioError(f"run kind {kind!r}: cannot import {module_name!r} ({exc})") from exc
    try:
        fn = getattr(module, func_name)
    except AttributeError as exc:
        raise ScenarioError(f"run kind {kind!r}: {module_name} has no {func_name!r}") from exc
    if not callable(fn):
        raise ScenarioError(f"run kind {kind!r}: {target} is not callable")
    return fn
