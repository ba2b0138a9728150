"""The default test run is deterministic on every machine (issue 16): tests/conftest.py loads
the derandomised hypothesis profile "ci" unless a developer asks for another one."""

from __future__ import annotations

import os

import pytest
from hypothesis import settings


def test_hypothesis_is_derandomised_unless_asked_otherwise() -> None:
    profile = os.environ.get("HYPOTHESIS_PROFILE", "ci")
    if profile != "ci":
        pytest.skip(f"HYPOTHESIS_PROFILE={profile} asked for")
    assert settings.default.derandomize is True
    assert settings.default.database is None  # no replay of examples saved by an earlier run
