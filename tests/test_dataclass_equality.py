"""Every frozen dataclass of the package either compares arrays explicitly or by identity.

The ``__eq__`` a dataclass generates compares its fields as a tuple; a numpy array field makes
that raise ("truth value of an array ... is ambiguous") as soon as two distinct instances are
compared. A class holding compared array fields must therefore declare ``eq=False`` (identity:
result records) or define its own ``__eq__`` (value objects such as ``PolynomialFamily``).
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil

import coverage_opt

ARRAY_HINTS = ("Array", "ndarray")


def _dataclasses() -> list[type]:
    found = []
    for info in pkgutil.walk_packages(coverage_opt.__path__, "coverage_opt."):
        if info.name.endswith("__main__"):
            continue
        mod = importlib.import_module(info.name)
        for obj in vars(mod).values():
            own = inspect.isclass(obj) and obj.__module__ == mod.__name__
            if own and dataclasses.is_dataclass(obj):
                found.append(obj)
    return found


def _generated_eq(cls: type) -> bool:
    """Whether ``cls`` uses the ``__eq__`` that ``@dataclass`` writes (not one of its own)."""
    return bool(cls.__dataclass_params__.eq) and "def __eq__" not in inspect.getsource(cls)


def test_the_scan_finds_the_package_dataclasses() -> None:
    names = {c.__name__ for c in _dataclasses()}
    assert {"PatrolPath", "TrajectoryProblem", "PolynomialFamily", "DiskCover", "Pose"} <= names


def test_no_generated_equality_over_array_fields() -> None:
    offenders = []
    for cls in _dataclasses():
        arrays = [
            f.name for f in dataclasses.fields(cls)
            if f.compare and any(h in str(f.type) for h in ARRAY_HINTS)
        ]
        if arrays and _generated_eq(cls):
            offenders.append(f"{cls.__module__}.{cls.__qualname__} {arrays}")
    assert not offenders, "generated __eq__ over array fields: " + "; ".join(offenders)
