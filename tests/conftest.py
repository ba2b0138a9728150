"""Test configuration shared by the whole suite.

Hypothesis: local runs draw fresh random examples every time (so property tests keep looking for
new counter-examples); CI (``CI`` set in the environment, as `.ci/run` is run) uses the
``ci`` profile, which derandomises the examples so that a landing does not depend on the luck
of the draw. A counter-example found locally is a bug to fix or to record as a strict xfail
regression test, never a reason to loosen a property.
"""

from __future__ import annotations

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
