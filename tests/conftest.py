"""Test configuration shared by the whole suite.

Hypothesis: the default profile (``ci``) derandomises the examples, so that the outcome of
``python -m pytest`` does not depend on the luck of the draw on any machine (CI or a developer's
fresh clone). A developer who wants property tests to keep looking for new counter-examples
asks for it: ``HYPOTHESIS_PROFILE=explore python -m pytest``. A counter-example found that way
is a bug to fix or to record as a strict xfail regression test, never a reason to loosen a
property.
"""

from __future__ import annotations

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
