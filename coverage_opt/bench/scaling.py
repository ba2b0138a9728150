"""Scaling suite (issue 8, item 1): cover + certificate and the complete patrol, 10^3..10^6 disks.

For each decade the suite builds one region needing about that many disks of radius
``R_c = 1 m`` -- an irregular convex octagon (so the minimum-area rectangle is not axis-aligned
and Step 4 of the paper mode drops centres), scaled so that ``area / (3 sqrt(3)/2 R_c^2)`` (the
area of one hexagonal cell) equals the target -- and measures, **in a fresh child process**
(:func:`coverage_opt.bench.timing.run_isolated`, so one decade's memory cannot inflate the next):

* ``rectangle``: :func:`coverage_opt.cover.geometry.min_area_rectangle`;
* ``cover``: :func:`coverage_opt.cover.modes.cover_region` in ``paper`` mode -- rectangle, hexagonal
  pattern, Step 4, **and** the exact certificate, which ``cover_region`` always computes;
* ``certificate``: :func:`coverage_opt.cover.certificate.certify` alone on the same centres (the
  part
  of ``cover`` spent proving coverage);
* ``delaunay``: the Qhull Delaunay triangulation (:class:`scipy.spatial.Delaunay`) of the
  certificate's sites alone -- the part of ``certificate`` that cProfile cannot see (it runs
  inside a compiled constructor and is booked as the Python caller's own time);
* ``patrol``: :func:`coverage_opt.patrol.path.plan_patrol` in ``complete`` mode.

Times are medians of ``repeats`` runs (:func:`~coverage_opt.bench.timing.time_call`; the
growth ratios stored for the regression check use the fastest repeat instead, the least
disturbed by other load) after a
warm-up on a small region (imports and first-call costs are not counted). Memory: the
``tracemalloc`` peak of ``cover`` and of ``patrol`` (Python heap incl. numpy, separate runs),
and the child's ``ru_maxrss`` high-water mark after each stage (all allocations, C libraries
included). The total of interest, ``cover + patrol``, is compared with the issue's targets:
under 2 s at 10^5 disks and a growth per decade of at most 12x, where the growth from size
``N1`` to ``N2`` is ``(t2 / t1) ** (1 / log10(N2 / N1))`` (the realised disk counts are not
exact powers of ten).

With ``hotspots=True`` the largest decade is also run once under :mod:`cProfile`; the functions
with the largest own time are recorded.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from typing import Any

import numpy as np

from coverage_opt.bench.targets import target
from coverage_opt.bench.timing import rss_high_water, run_isolated, time_call, traced_peak

__all__ = ["REQUIRES", "run", "bench_region", "measure_decade", "growth_per_decade"]

REQUIRES: tuple[str, ...] = (
    "coverage_opt.cover.region",
    "coverage_opt.cover.geometry",
    "coverage_opt.cover.modes",
    "coverage_opt.cover.certificate",
    "coverage_opt.patrol.path",
)

RADIUS = 1.0
"""Disk radius R_c of every scaling case [m]."""

DECADES: dict[str, tuple[int, ...]] = {
    # quick (the --check profile) skips 10^3: its millisecond timings are too noisy to give a
    # stable growth ratio on a shared machine
    "quick": (10_000, 100_000),
    "full": (1_000, 10_000, 100_000, 1_000_000),
}
REPEATS: dict[int, int] = {1_000: 7, 10_000: 5, 100_000: 3, 1_000_000: 1}

STAGES: tuple[str, ...] = ("rectangle", "cover", "certificate", "delaunay", "patrol")

# An irregular convex octagon (angles [deg], radii): not symmetric, no side axis-aligned.
_ANGLES = np.radians([0.0, 40.0, 95.0, 150.0, 200.0, 240.0, 290.0, 330.0])
_RADII = np.array([1.0, 0.9, 1.1, 0.95, 1.05, 0.9, 1.0, 1.1])
_HEX_CELL = 1.5 * math.sqrt(3.0)  # area of one hexagonal cell per R_c^2


def bench_region(target_disks: float, radius: float = RADIUS) -> Any:
    """The convex octagon whose area is ``target_disks`` hexagonal cells of radius ``radius``.

    Parameters
    ----------
    target_disks : float
        Wanted number of disks (the realised count differs by the boundary effects).
    radius : float
        Disk radius R_c [m].

    Returns
    -------
    coverage_opt.cover.region.Region
    """
    from coverage_opt.cover.region import Region

    unit = np.column_stack([_RADII * np.cos(_ANGLES), _RADII * np.sin(_ANGLES)])
    x, y = unit[:, 0], unit[:, 1]
    unit_area = 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
    scale = math.sqrt(target_disks * _HEX_CELL * radius**2 / unit_area)
    return Region.from_vertices(unit * scale)


def _top_functions(profile: Any, limit: int = 12) -> list[dict[str, Any]]:
    import pstats

    stats = pstats.Stats(profile)
    rows = []
    for (filename, line, func), (cc, nc, tt, ct, _callers) in stats.stats.items():  # type: ignore[attr-defined]
        rows.append(
            {
                "function": func,
                "where": f"{filename.rsplit('site-packages/', 1)[-1]}:{line}",
                "calls": int(nc),
                "primitive_calls": int(cc),
                "tottime_s": float(tt),
                "cumtime_s": float(ct),
            }
        )
    rows.sort(key=lambda r: r["tottime_s"], reverse=True)
    return rows[:limit]


def _load() -> float | None:
    """1-minute load average: other processes on the machine inflate long timings."""
    try:
        return round(os.getloadavg()[0], 2)
    except (AttributeError, OSError):
        return None


def _certificate_sites(region: Any, centers: np.ndarray) -> np.ndarray:
    """The sites the certificate triangulates: unique centres plus four far dummies.

    Mirrors :func:`coverage_opt.cover.certificate.certify`'s construction so that the Qhull
    triangulation -- invisible to cProfile, which sees only the Python caller -- can be timed
    on its own.
    """
    pts = np.unique(np.asarray(centers, dtype=float), axis=0)
    verts = np.asarray(region.all_vertices, dtype=float)
    lo = np.minimum(verts.min(axis=0), pts.min(axis=0))
    hi = np.maximum(verts.max(axis=0), pts.max(axis=0))
    mid, diag = (lo + hi) / 2, float(np.hypot(*(hi - lo)))
    dummies = mid + 10.0 * diag * np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
    return np.concatenate([pts, dummies])


def measure_decade(
    target_disks: int, repeats: int = 3, traced: bool = True, hotspots: bool = False
) -> dict[str, Any]:
    """Measure the four stages on the ``target_disks`` region (run in a child process).

    Returns
    -------
    dict
        ``target_disks``, ``disks``, ``region_area`` [m^2], per-stage ``timing`` (see
        :meth:`~coverage_opt.bench.timing.Timing.to_dict`), ``total_s`` (median cover + median
        patrol) [s], ``traced_peak_bytes`` (cover, patrol), ``rss_high_water_bytes`` after each
        stage, cover facts (``complete``, ``coverage_radius``, ``lattice_count``) and patrol facts
        (``length``, ``length_ratio``, ``visited_fraction``, ``jumps``), optional ``hotspots``.
    """
    from scipy.spatial import Delaunay

    from coverage_opt.cover.certificate import certify
    from coverage_opt.cover.geometry import min_area_rectangle
    from coverage_opt.cover.modes import cover_region
    from coverage_opt.patrol.path import plan_patrol

    small = bench_region(200)  # warm-up: imports, first-call caches
    plan_patrol(cover_region(small, RADIUS, "paper"), mode="complete")

    region = bench_region(target_disks)
    load_start = _load()
    rss: dict[str, int] = {"start": rss_high_water()}
    timings: dict[str, dict[str, Any]] = {}
    t, _ = time_call(lambda: min_area_rectangle(region), repeats=repeats, warmup=0)
    timings["rectangle"] = t.to_dict()
    t, cover = time_call(lambda: cover_region(region, RADIUS, "paper"), repeats=repeats, warmup=0)
    timings["cover"] = t.to_dict()
    rss["cover"] = rss_high_water()
    t, cert = time_call(lambda: certify(region, cover.centers, RADIUS), repeats=repeats, warmup=0)
    timings["certificate"] = t.to_dict()
    rss["certificate"] = rss_high_water()
    sites = _certificate_sites(region, cover.centers)
    t, _ = time_call(lambda: Delaunay(sites), repeats=repeats, warmup=0)
    timings["delaunay"] = t.to_dict()
    t, path = time_call(lambda: plan_patrol(cover, mode="complete"), repeats=repeats, warmup=0)
    timings["patrol"] = t.to_dict()
    rss["patrol"] = rss_high_water()
    out: dict[str, Any] = {
        "target_disks": int(target_disks),
        "disks": int(cover.count),
        "region_area": float(region.area),
        "radius": RADIUS,
        "repeats": int(repeats),
        "timing": timings,
        "total_s": timings["cover"]["median_s"] + timings["patrol"]["median_s"],
        "rss_high_water_bytes": rss,
        "load_average": {"start": load_start, "end": _load()},
        "complete": bool(cover.complete),
        "coverage_radius": float(cert.coverage_radius),
        "lattice_count": int(cover.n * cover.m),
    }
    metrics = path.metrics()
    out["patrol"] = {
        k: metrics.get(k)
        for k in ("length", "length_ratio", "visited_fraction", "jumps", "jump_length", "waypoints")
    }
    if traced:
        peak_cover, _ = traced_peak(lambda: cover_region(region, RADIUS, "paper"))
        peak_patrol, _ = traced_peak(lambda: plan_patrol(cover, mode="complete"))
        out["traced_peak_bytes"] = {"cover": int(peak_cover), "patrol": int(peak_patrol)}
    if hotspots:
        import cProfile

        prof = cProfile.Profile()
        prof.enable()
        plan_patrol(cover_region(region, RADIUS, "paper"), mode="complete")
        prof.disable()
        out["hotspots"] = _top_functions(prof)
    return out


def growth_per_decade(n1: float, t1: float, n2: float, t2: float) -> float:
    """Time growth per decade of size: ``(t2 / t1) ** (1 / log10(n2 / n1))``.

    Examples
    --------
    >>> round(growth_per_decade(1e3, 0.01, 1e4, 0.1), 12)  # linear
    10.0
    >>> round(growth_per_decade(1e3, 1.0, 1e5, 10000.0), 9)  # quadratic
    100.0
    """
    if not (n2 > n1 > 0 and t1 > 0 and t2 > 0):
        return float("nan")
    return float((t2 / t1) ** (1.0 / math.log10(n2 / n1)))


def run(
    profile: str,
    progress: Callable[[str], None] | None = None,
    max_disks: int | None = None,
    hotspots: bool = False,
    traced: bool = True,
) -> dict[str, Any]:
    """Run the scaling suite (see the module docstring).

    Parameters
    ----------
    profile : {"quick", "full"}
        Decades 10^3..10^5 (quick) or 10^3..10^6 (full).
    progress : callable, optional
    max_disks : int, optional
        Drop the decades above this.
    hotspots : bool
        Profile the largest decade.
    traced : bool
        Measure tracemalloc peaks.
    """
    say = progress or (lambda _m: None)
    decades = [d for d in DECADES[profile] if max_disks is None or d <= max_disks]
    rows = []
    for i, n in enumerate(decades):
        say(f"  scaling: {n:.0e} disks")
        rep = run_isolated(
            measure_decade,
            {
                "target_disks": n,
                "repeats": REPEATS.get(n, 1),
                "traced": traced,
                "hotspots": hotspots and i == len(decades) - 1,
            },
        )
        row = rep["value"]
        row["rss_peak_delta_bytes"] = rep["rss_peak_delta_bytes"]
        row["rss_before_bytes"] = rep["rss_before_bytes"]
        rows.append(row)
    growth = []
    ratios: dict[str, float] = {}
    for a, b in zip(rows, rows[1:], strict=False):
        g = {"from": a["disks"], "to": b["disks"], "decade": b["target_disks"]}
        for stage in STAGES:
            g[stage] = growth_per_decade(
                a["disks"],
                a["timing"][stage]["median_s"],
                b["disks"],
                b["timing"][stage]["median_s"],
            )
        g["total"] = growth_per_decade(a["disks"], a["total_s"], b["disks"], b["total_s"])
        # The regression baseline uses the fastest repeat: on a shared machine the minimum is
        # the least disturbed estimate of the uncontended time (the tables show medians).
        fastest = {}
        for stage in STAGES:
            fastest[stage] = growth_per_decade(
                a["disks"], a["timing"][stage]["min_s"], b["disks"], b["timing"][stage]["min_s"]
            )
        ta = a["timing"]["cover"]["min_s"] + a["timing"]["patrol"]["min_s"]
        tb = b["timing"]["cover"]["min_s"] + b["timing"]["patrol"]["min_s"]
        fastest["total"] = growth_per_decade(a["disks"], ta, b["disks"], tb)
        g["fastest"] = fastest
        growth.append(g)
        tag = f"{b['target_disks']:.0e}".replace("+0", "")
        for stage in ("cover", "certificate", "delaunay", "patrol", "total"):
            ratios[f"scaling.growth.{stage}.{tag}"] = fastest[stage]
    targets = []
    at_1e5 = next((r for r in rows if r["target_disks"] == 100_000), None)
    if at_1e5 is not None:
        targets.append(target("cover + patrol at 1e5 disks", at_1e5["total_s"], "<=", 2.0, "s"))
    for g in growth:
        targets.append(
            target(f"growth of cover + patrol into {g['decade']:.0e} disks", g["total"], "<=", 12.0)
        )
        targets.append(
            target(f"growth of cover into {g['decade']:.0e} disks", g["cover"], "<=", 12.0)
        )
        targets.append(
            target(f"growth of patrol into {g['decade']:.0e} disks", g["patrol"], "<=", 12.0)
        )
    results = {
        "radius": RADIUS,
        "region": "irregular convex octagon",
        "decades": rows,
        "growth": growth,
    }
    return {"results": results, "ratios": ratios, "targets": targets}
