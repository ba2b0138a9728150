"""The built-in run kinds: thin adapters from a run spec to the pipeline stages.

Each function has the run-kind signature of :mod:`coverage_opt.experiments.kinds`::

    fn(scenario: dict | None, *, solver, seed, params) -> dict

and returns plain JSON-able data (bulky parts under ``"artifact"``). They hold no algorithm:
they call the stage functions and record what the report needs.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

from coverage_opt.errors import ScenarioError

__all__ = [
    "run_density",
    "run_cover_modes",
    "run_square_cover",
    "run_patrol",
    "run_segment",
    "run_simulate",
    "run_compare",
    "load_named_regions",
]


def _params(params: Mapping[str, Any], allowed: Mapping[str, Any], kind: str) -> dict[str, Any]:
    """Merge ``params`` over the defaults ``allowed``; unknown keys are errors."""
    unknown = set(params) - set(allowed)
    if unknown:
        raise ScenarioError(
            f"run kind {kind!r}: unknown params {sorted(unknown)}; allowed: {sorted(allowed)}"
        )
    return {**allowed, **params}


def run_density(scenario, *, solver=None, seed=None, params) -> dict[str, Any]:
    """Theorem 1 experiment: the paper pattern's density over rectangle sizes and aspects.

    ``params``: ``sizes`` (heights in units of R_c), ``aspects`` (x_w / y_w), ``radius`` [m],
    ``check_limit`` (certify patterns up to this many disks).
    """
    from coverage_opt.cover.density import DEFAULT_ASPECTS, DEFAULT_SIZES, density_table

    p = _params(
        params,
        {
            "sizes": list(DEFAULT_SIZES),
            "aspects": list(DEFAULT_ASPECTS),
            "radius": 1.0,
            "check_limit": 20000,
        },
        "density",
    )
    t0 = time.perf_counter()
    rows = density_table(p["sizes"], p["aspects"], p["radius"], check_limit=p["check_limit"])
    return {"rows": rows, "params": p, "elapsed_s": time.perf_counter() - t0}


def load_named_regions(names: list[str] | None = None, source: str = "builtin:regions.toml"):
    """Named regions of a regions TOML (``[[region]] name, polygon, holes``), in file order.

    Returns ``{name: Region}``; ``names`` selects (and orders) a subset.
    """
    import tomllib

    import shapely

    from coverage_opt.cover.region import Region
    from coverage_opt.experiments.paths import resolve_path

    with open(resolve_path(source, None), "rb") as fh:
        doc = tomllib.load(fh)
    table = {}
    for entry in doc.get("region", []):
        poly = shapely.Polygon(entry["polygon"], entry.get("holes", []))
        table[entry["name"]] = Region(poly)
    if names is None:
        return table
    missing = [n for n in names if n not in table]
    if missing:
        raise ScenarioError(f"unknown region(s) {missing}; available: {sorted(table)}")
    return {n: table[n] for n in names}


def _region_doc(region) -> dict[str, Any]:
    return {"exterior": region.vertices, "holes": list(region.holes)}


def run_cover_modes(scenario, *, solver=None, seed=None, params) -> dict[str, Any]:
    """Cover modes comparison (issue 3) on named regions: count, coverage radius, uncovered area.

    ``params``: ``regions`` (names in ``coverage_opt/data/regions.toml``; default all),
    ``radius`` [m], ``min_options`` (options of the ``min`` mode), ``figure_region`` (the region
    whose four covers are drawn; default the first).
    """
    from coverage_opt.cover.modes import cover_region
    from coverage_opt.cover.tables import cover_comparison

    p = _params(
        params,
        {"regions": None, "radius": 2.0, "min_options": {}, "figure_region": None},
        "cover_modes",
    )
    regions = load_named_regions(p["regions"])
    t0 = time.perf_counter()
    rows = cover_comparison(regions, p["radius"], min_options=p["min_options"])
    elapsed = time.perf_counter() - t0
    name = p["figure_region"] or next(iter(regions))
    region = regions[name]
    covers = {
        "paper": cover_region(region, p["radius"]),
        "paper+vertices": cover_region(region, p["radius"], augment_vertices=True),
        "certified": cover_region(region, p["radius"], "certified"),
        "min": cover_region(region, p["radius"], "min", **p["min_options"]),
    }
    artifact = {
        "region_name": name,
        "region": _region_doc(region),
        "radius": p["radius"],
        "covers": {
            mode: {
                "centers": c.centers,
                "count": c.count,
                "complete": c.complete,
                "coverage_radius": c.certificate.coverage_radius,
                "witness": getattr(c.certificate, "witness", None),
            }
            for mode, c in covers.items()
        },
    }
    return {"rows": rows, "params": p, "elapsed_s": elapsed, "artifact": artifact}


def run_square_cover(scenario, *, solver=None, seed=None, params) -> dict[str, Any]:
    """Unit square, n = 1..12: disks each cover mode needs at the best-known radius r(n)."""
    from coverage_opt.cover.tables import square_table

    p = _params(params, {"ns": list(range(1, 13)), "min_options": {}}, "square_cover")
    t0 = time.perf_counter()
    rows = square_table(p["ns"], min_options=p["min_options"])
    return {"rows": rows, "params": p, "elapsed_s": time.perf_counter() - t0}


def run_patrol(scenario, *, solver=None, seed=None, params) -> dict[str, Any]:
    """Patrol (issue 4) of named regions: paper and complete modes on one cover per region.

    ``params``: ``regions`` (names; default all), ``radius`` [m], ``cover`` (cover mode),
    ``closed``.
    """
    from coverage_opt.cover.modes import cover_region
    from coverage_opt.patrol.path import plan_patrol

    p = _params(
        params,
        {"regions": None, "radius": 2.0, "cover": "certified", "closed": False},
        "patrol",
    )
    regions = load_named_regions(p["regions"])
    rows = []
    paths = {}
    t0 = time.perf_counter()
    for name, region in regions.items():
        cover = cover_region(region, p["radius"], p["cover"])
        paper = plan_patrol(cover, None, "paper", False)
        complete = plan_patrol(cover, None, "complete", p["closed"])
        rows.append(
            {
                "region": name,
                "convex": region.is_convex,
                "holes": len(region.holes),
                "cover": p["cover"],
                "radius": p["radius"],
                "paper": paper.metrics(),
                "complete": complete.metrics(),
            }
        )
        paths[name] = {
            "region": _region_doc(region),
            "centers": cover.centers,
            "paper": {"poses": paper.poses, "route": paper.route},
            "complete": {
                "poses": complete.poses,
                "route": complete.route,
                "gears": complete.gears,
                "kinds": complete.kinds,
            },
        }
    return {
        "rows": rows,
        "params": p,
        "elapsed_s": time.perf_counter() - t0,
        "artifact": {"radius": p["radius"], "paths": paths},
    }


def run_segment(scenario, *, solver=None, seed=None, params) -> dict[str, Any]:
    """One leg of a segment scenario, planned with a solver (issues 5 and 6).

    The result is what :func:`coverage_opt.trajectory.segment.run_segment` returns (the executed
    trajectory goes to the artifact, the rest into the record), plus the scenario's obstacles
    with their true motion sampled over the leg for the report's figure. ``params``: ``dt``
    [s] (output sample period).
    """
    import numpy as np

    from coverage_opt.scenario.spec import scenario_from_dict
    from coverage_opt.trajectory.segment import run_segment as segment_run

    p = _params(params, {"dt": 0.02}, "segment")
    sc = scenario_from_dict(scenario or {}, default_name="segment")
    out = segment_run(sc, solver=solver, dt=p["dt"])
    assert sc.segment is not None  # run_segment raised a ScenarioError otherwise
    trajectory = out.pop("trajectory")
    t = np.asarray(trajectory["t"], dtype=float)
    obstacles = [
        {
            "radius": ob.radius,
            "t": t,
            "xy": ob.position(t),
            "center": ob.center,
            "velocity": ob.velocity,
            "schedule": ob.schedule,
        }
        for ob in sc.obstacles
    ]
    return {
        **out,
        "params": p,
        "artifact": {
            "trajectory": trajectory,
            "obstacles": obstacles,
            "robot_radius": sc.vehicle.radius,
            "start": list(sc.segment.start.as_array()),
            "goal": list(sc.segment.goal.as_array()),
        },
    }


_SIMULATE_PARAMS = {
    "waypoint_states": ("patrol", "waypoint_states"),
    "margin": ("patrol", "margin"),
    "coverage_radius": ("coverage", "radius"),
    "inset": ("coverage", "inset"),
}
"""``simulate`` run parameters that go to other scenario tables than ``[simulation]``."""


def _with_movers(obstacles: Any, values: dict[str, Any]) -> Any:
    """The scenario's ``obstacles`` value with ``values`` set in ``[obstacles.random]`` (both
    TOML forms: a table ``{random = ...}`` or ``[[obstacles]]`` entries whose last one carries
    ``random``); the input is not modified."""
    if isinstance(obstacles, list):
        if obstacles and isinstance(obstacles[-1], dict) and "random" in obstacles[-1]:
            last = dict(obstacles[-1])
            last["random"] = {**last["random"], **values}
            return [*obstacles[:-1], last]
    elif isinstance(obstacles, dict) and "random" in obstacles:
        return {**obstacles, "random": {**obstacles["random"], **values}}
    raise ScenarioError(
        "run kind 'simulate': params.movers and params.mover_speed need a scenario with an "
        "[obstacles.random] table"
    )


def run_simulate(scenario, *, solver=None, seed=None, params) -> dict[str, Any]:
    """The closed-loop patrol of a patrol scenario (:func:`coverage_opt.sim.simulation.simulate`).

    The record gets the metrics; the artifact is the full replayable run document
    (:func:`coverage_opt.sim.export.run_to_dict`, the same JSON ``coverage-opt simulate --json``
    writes and ``coverage-opt animate`` reads). ``params`` may override ``[simulation]`` keys,
    the ``[patrol]`` keys ``waypoint_states`` and ``margin`` and the ``[coverage]`` keys
    ``radius`` (as ``coverage_radius``) and ``inset`` (e.g. ``params = {waypoint_states =
    "paper"}`` for the seed's waypoints), ``sensing_radius`` (``robot.sensing_radius`` [m]) and
    ``movers`` (``obstacles.random.count``: the safety sweep's mover counts) and
    ``mover_speed`` (``obstacles.random.speed``, ``[min, max]`` [m/s]).
    """
    from coverage_opt.scenario.spec import scenario_from_dict
    from coverage_opt.sim.export import run_to_dict
    from coverage_opt.sim.simulation import patrol_config, simulate

    doc = dict(scenario or {})
    if params:
        rest = dict(params)
        sections: dict[str, dict[str, Any]] = {"patrol": {}, "coverage": {}}
        for key, (section, name) in _SIMULATE_PARAMS.items():
            if key in rest:
                sections[section][name] = rest.pop(key)
        for section, values in sections.items():
            if values:
                doc[section] = {**doc.get(section, {}), **values}
        if "sensing_radius" in rest:
            doc["robot"] = {**doc.get("robot", {}), "sensing_radius": rest.pop("sensing_radius")}
        movers = {k: rest.pop(p) for p, k in (("movers", "count"), ("mover_speed", "speed"))
                  if p in rest}
        if movers:
            doc["obstacles"] = _with_movers(doc.get("obstacles"), movers)
        if rest:
            doc["simulation"] = {**doc.get("simulation", {}), **rest}
    config = patrol_config(scenario_from_dict(doc, default_name="patrol"))
    run = simulate(config, solver=solver, seed=seed)
    return {**run.metrics, "artifact": run_to_dict(run)}


def run_compare(scenario, *, solver=None, seed=None, params) -> dict[str, Any]:
    """One case of the issue-6 solver comparison suite with one solver.

    ``params``: ``suite`` (suite TOML, default the built-in copy of
    ``experiments/solver_comparison.toml``), ``case`` (index into the suite's cases: generated
    first, then named), ``dt`` [s]. The result is
    :func:`coverage_opt.experiments.comparison.run_case`'s
    record plus ``case_index`` and ``suite``.
    """
    from coverage_opt.experiments.comparison import load_suite, run_case
    from coverage_opt.experiments.paths import resolve_path

    p = _params(
        params, {"suite": "builtin:solver_comparison.toml", "case": 0, "dt": 0.05}, "compare"
    )
    suite = load_suite(resolve_path(p["suite"], None))
    index = p["case"]
    if not isinstance(index, int) or not 0 <= index < len(suite.cases):
        raise ScenarioError(
            f"run kind 'compare': case must be an index in [0, {len(suite.cases)}), got {index!r}"
        )
    name = solver or suite.solvers[0]
    record = run_case(suite.cases[index], name, dt=p["dt"])
    return {**record, "case_index": index, "suite": suite.name}
