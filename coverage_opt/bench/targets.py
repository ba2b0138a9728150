"""Target records of the bench suites: a measured value against the issue's bound.

A suite returns ``targets``, a list of :func:`target` records (``value op bound`` and whether it
is met); :func:`coverage_opt.bench.run.run_suites` collects them into the result document.
"""

from __future__ import annotations

from coverage_opt.errors import InvalidParameterError

__all__ = ["target"]


def target(name: str, value: float | None, op: str, bound: float, unit: str = "") -> dict:
    """A target record: ``value op bound`` (op ``"<="`` or ``">="``) and whether it is met.

    Examples
    --------
    >>> target("cover+patrol at 1e5 disks", 1.4, "<=", 2.0, "s")["met"]
    True
    """
    if op not in ("<=", ">="):
        raise InvalidParameterError(f"target op must be '<=' or '>=', got {op!r}")
    met = None if value is None else (value <= bound if op == "<=" else value >= bound)
    return {"name": name, "value": value, "op": op, "bound": bound, "unit": unit, "met": met}
