"""Fallback suite (issue 14): the safe fallback's planning time against the sampling period.

The safe fallback (:func:`coverage_opt.trajectory.fallback.choose_fallback`) must decide
within one sampling period ``Ts``: the loop calls it at the planning instant and drives its
first piece for ``Ts``. The suite times one decision (wall clock, :func:`time_call` medians and
the largest sample) on seeded random scenes around a robot at the origin: ``M`` sensed movers
(radius 0.3-0.7 m, speed 0.1-1.0 m/s, at 1.5-8 m in random directions), a region ``Omega``
(a 30 m square), the sensor noise and velocity-change inflation of the built-in courtyard, the
robot of the built-in scenarios and the default tree (25 commands per level, beam 16, horizon
6 ``Ts``). Targets: the largest decision time at every ``M`` within ``Ts = 0.5 s``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from coverage_opt.bench.targets import target
from coverage_opt.bench.timing import time_call

__all__ = ["REQUIRES", "SAMPLE_PERIOD", "run", "scene"]

REQUIRES: tuple[str, ...] = ("coverage_opt.trajectory.fallback",)

SAMPLE_PERIOD = 0.5
"""``Ts`` of the built-in scenarios [s]."""


def scene(count: int, seed: int) -> list[Any]:
    """``count`` sensed movers around the origin (seeded)."""
    from coverage_opt.trajectory.escape import PredictedObstacle

    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        d = rng.uniform(1.5, 8.0)
        a = rng.uniform(0.0, 2.0 * math.pi)
        b = rng.uniform(0.0, 2.0 * math.pi)
        s = rng.uniform(0.1, 1.0)
        out.append(
            PredictedObstacle(
                (d * math.cos(a), d * math.sin(a)),
                (s * math.cos(b), s * math.sin(b)),
                float(rng.uniform(0.3, 0.7)),
            )
        )
    return out


def run(profile: str, progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Time the fallback decision per number of movers (see the module docstring)."""
    import shapely

    from coverage_opt.motion.vehicle import Vehicle
    from coverage_opt.trajectory.fallback import PredictionError, choose_fallback

    say = progress or (lambda _m: None)
    vehicle = Vehicle(wheelbase=0.6, wheel_radius=0.15, radius=0.4, max_steer=0.7, speed=1.0)
    region = shapely.box(-15.0, -15.0, 15.0, 15.0)
    pred = PredictionError(0.02, 0.02, 1.0 / 15.0, 0.5)
    counts = (4, 16) if profile == "quick" else (4, 8, 16, 32)
    repeats = 5 if profile == "quick" else 15
    rows, targets = [], []
    for m in counts:
        obstacles = scene(m, seed=m)
        q0 = np.array([0.0, 0.0, 0.3, 0.2])

        def decide(obstacles=obstacles, q0=q0):
            return choose_fallback(
                q0, obstacles, vehicle, SAMPLE_PERIOD, goal=(4.0, 1.0), region=region,
                prediction=pred,
            )

        timing, dec = time_call(decide, repeats=repeats, warmup=1)
        rows.append(
            {
                "movers": m,
                "evaluated": dec.evaluated,
                "median_s": timing.median,
                "max_s": timing.max,
                "over_ts": timing.max / SAMPLE_PERIOD,
                "kind": dec.kind,
                "unsafe": dec.unsafe,
            }
        )
        say(f"fallback: {m} movers, {dec.evaluated} sequences, median {timing.median:.4f} s")
        targets.append(
            target(f"fallback decision, {m} movers (max)", timing.max, "<=", SAMPLE_PERIOD, "s")
        )
    return {"results": {"rows": rows, "sample_period": SAMPLE_PERIOD}, "ratios": {},
            "targets": targets}
