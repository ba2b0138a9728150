"""Plain JSON values from numpy data: :func:`to_jsonable`, shared by the library and the CLI.

The experiment records (:mod:`coverage_opt.experiments.records`), the run artifacts and the
subcommands' ``--json`` output all write JSON through it, so numpy scalars and arrays, tuples
and non-finite floats are converted the same way everywhere.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["to_jsonable"]


def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays, tuples and non-finite floats to plain JSON values.

    Non-finite floats become ``None`` (JSON has no inf/nan) -- callers that need to keep
    infinities must encode them explicitly.
    """
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        value = float(obj)
        return value if math.isfinite(value) else None
    return obj
