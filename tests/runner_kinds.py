"""Run kinds used by the runner tests (referenced as ``tests.runner_kinds:<name>``)."""

from __future__ import annotations

import time

import numpy as np


def square(scenario, *, solver, seed, params):
    """A deterministic, seeded result with an artifact; optional delay [s]."""
    delay = float(params.get("delay", 0.0))
    if delay:
        time.sleep(delay)
    rng = np.random.default_rng(seed)
    value = float(rng.normal())
    return {
        "value": value,
        "square": value * value,
        "solver": solver,
        "artifact": {"samples": rng.normal(size=5).tolist()},
    }


def flaky(scenario, *, solver, seed, params):
    """Raises for odd seeds unless the marker file named in params exists."""
    import os

    if seed % 2 == 1 and not os.path.exists(params["marker"]):
        raise RuntimeError(f"seed {seed} fails")
    return {"seed_echo": seed}


def gate(scenario, *, solver, seed, params):
    """Seed 0 returns at once; every other seed waits until the file ``params["gate"]`` exists
    (at most ``params["timeout"]`` s, default 60): lets a test hold a runner mid-experiment."""
    import os

    if seed != 0:
        deadline = time.monotonic() + float(params.get("timeout", 60.0))
        while not os.path.exists(params["gate"]):
            if time.monotonic() > deadline:
                raise TimeoutError("the gate was never opened")
            time.sleep(0.02)
    return {"seed_echo": seed, "artifact": {"seed": seed}}


def die_once(scenario, *, solver, seed, params):
    """Kills its own process on the first attempt (marker file absent), succeeds on the retry.

    For the Dask tests only: a worker that dies must lose only this run, which the scheduler
    runs again on a (restarted or other) worker.
    """
    import os

    marker = params["marker"]
    if not os.path.exists(marker):
        with open(marker, "w") as fh:
            fh.write(str(os.getpid()))
        os._exit(17)
    return {"seed_echo": seed, "first_attempt_pid": int(open(marker).read())}


def die_always(scenario, *, solver, seed, params):
    """Kills every worker that runs it (Dask tests: the run comes back as lost)."""
    import os

    os._exit(17)
