"""Helpers shared by the subcommands."""

from __future__ import annotations

from typing import Any

from coverage_opt import jsonable


def print_json(obj: Any) -> None:
    """Print ``obj`` as one JSON document on stdout (:func:`coverage_opt.jsonable.print_json`)."""
    jsonable.print_json(obj)
