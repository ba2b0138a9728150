"""The built-in run kinds: thin adapters from a run spec to the pipeline stages.

Each function has the run-kind signature of :mod:`coverage_opt.experiments.kinds`::

    fn(scenario: dict | None, *, solver, seed, params) -> dict

and returns plain JSON-able data (bulky parts under ``"artifact"``). They hold no algorithm:
they call the stage functions and record what the report needs.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

from coverage_opt.errors import ScenarioError

__all__ = ["run_density"]


def _params(params: Mapping[str, Any], allowed: Mapping[str, Any], kind: str) -> dict[str, Any]:
    """Merge ``params`` over the defaults ``allowed``; unknown keys are errors."""
    unknown = set(params) - set(allowed)
    if unknown:
        raise ScenarioError(
            f"run kind {kind!r}: unknown params {sorted(unknown)}; allowed: {sorted(allowed)}"
        )
    return {**allowed, **params}


def run_density(scenario, *, solver=None, seed=None, params) -> dict[str, Any]:
    """Theorem 1 experiment: the paper pattern's density over rectangle sizes and aspects.

    ``params``: ``sizes`` (heights in units of R_c), ``aspects`` (x_w / y_w), ``radius`` [m],
    ``check_limit`` (certify patterns up to this many disks).
    """
    from coverage_opt.density import DEFAULT_ASPECTS, DEFAULT_SIZES, density_table

    p = _params(
        params,
        {
            "sizes": list(DEFAULT_SIZES),
            "aspects": list(DEFAULT_ASPECTS),
            "radius": 1.0,
            "check_limit": 20000,
        },
        "density",
    )
    t0 = time.perf_counter()
    rows = density_table(p["sizes"], p["aspects"], p["radius"], check_limit=p["check_limit"])
    return {"rows": rows, "params": p, "elapsed_s": time.perf_counter() - t0}
