"""Helpers shared by the subcommands."""

from __future__ import annotations

import json
import sys
from typing import Any

from coverage_opt.jsonable import to_jsonable


def print_json(obj: Any) -> None:
    """Print ``obj`` as one JSON document on stdout."""
    json.dump(to_jsonable(obj), sys.stdout, allow_nan=False)
    sys.stdout.write("\n")
