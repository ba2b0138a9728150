"""Closed-loop patrol simulation: region -> cover -> patrol -> re-planned legs -> metrics.

The seed's patrolling control problem, put together from the stages:

1. cover the region with disks of radius ``R_c`` (:func:`coverage_opt.cover.modes.cover_region`);
2. order the centres into a patrol (:func:`coverage_opt.patrol.path.plan_patrol`): the waypoints;
3. drive one leg per consecutive pair of waypoints (from the robot's start pose to the first
   waypoint first). Each leg is executed by the issue-6 re-planning loop
   (:func:`coverage_opt.trajectory.replan.execute_leg`): every ``Ts`` the planner measures the
   obstacles it can sense, re-plans from the current state with the chosen ``a6`` solver and
   the robot executes the inputs through the integrated model (12);
4. measure the run independently (:mod:`coverage_opt.sim.metrics`): collisions (true constraint (2)
   on the guide point, densely), clearance, coverage over time (eq. (1) corrected), time to
   full coverage, lengths, planning time against simulated time.

**Sensing (Assumption 3).** An obstacle is known only while its centre is within ``R_m`` of the
guide point (:class:`coverage_opt.sim.world.Sensor`); the planner gets its current centre and
velocity (optionally noisy) and predicts at constant velocity. Obstacles move by their *true*
piecewise-constant schedules (explicit ``[[obstacles]]`` and seeded random movers).

**Replay.** The result holds the scenario, the seed, every obstacle's schedule, the waypoints,
each re-plan (time, sensed obstacles, status, ``a6``, objective, times) and the executed states
and inputs. Within one re-planning step the inputs are smooth; at each step boundary the
trajectory holds the instant twice (end of one step, start of the next, with each side's
inputs) so that integrating the exported inputs step by step reproduces the exported states.

This module holds the entry points: :func:`patrol_config` (scenario -> :class:`PatrolConfig`)
and :func:`simulate` (:class:`PatrolConfig` -> :class:`PatrolRun`, the executed run and its
metrics). The pieces below them: the configuration records (:mod:`coverage_opt.sim.config`), the
leg geometry and the leg executors (:mod:`coverage_opt.sim.legs`), the patrol-level loop with
the fallback and skip policy (:mod:`coverage_opt.sim.patrol_loop`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from coverage_opt.sim.config import PatrolConfig, SimulationOptions
from coverage_opt.sim.legs import LegExecutor, LegRequest, LegRun, replan_executor
from coverage_opt.sim.patrol_loop import SimulationResult, run_patrol
from coverage_opt.sim.world import Sensor
from coverage_opt.trajectory.obstacles import Obstacle
from coverage_opt.types import FloatArray, Pose

__all__ = ["PatrolRun", "simulate", "patrol_config", "FINAL_RADIUS_SPACING", "EXACT_SPACING"]

FINAL_RADIUS_SPACING = 0.05
"""Path spacing of the samples kept for the final coverage radius, in ``R_c`` (the exact
certificate is slow on the nearly collinear samples of long straight legs)."""

EXACT_SPACING = 0.005
"""Path spacing of the samples kept, in ``R_c``, when the chord buffers do not prove the cover
and the exact certificate decides (about every sample: thinning to ``FINAL_RADIUS_SPACING``
overstates the radius by up to ``0.025 R_c``, more than a tight cover's spare)."""


@dataclass(frozen=True, slots=True, eq=False)  # arrays: compared by identity
class PatrolRun:
    """A simulated patrol with its inputs, the executed run and its metrics.

    Attributes
    ----------
    config : PatrolConfig
        The configuration actually run (solver and seed overrides applied).
    cover : DiskCover
    patrol : PatrolPath
    obstacles : tuple of Obstacle
        Every obstacle of the world (explicit, then random), with its true schedule.
    start : numpy.ndarray, shape (4,)
        Initial state.
    result : SimulationResult
    clearance : ClearanceReport
    coverage_t, coverage_fraction : numpy.ndarray
        Covered fraction of the region against time (shapely buffers, see
        :func:`coverage_opt.sim.metrics.coverage_timeline`).
    time_to_full : float or None
        First time the executed samples prove the region covered
        (:func:`coverage_opt.sim.metrics.certified_cover_time`), ``None`` if never.
    final_coverage_radius : float
        Upper bound of the coverage radius of the region by the whole executed path [m]
        (:func:`coverage_opt.sim.metrics.final_radius_bound`).
    metrics : dict
        Summary numbers (see :func:`simulate`).
    collision_events : tuple of dict
        Every collision classified by the oracle (:mod:`coverage_opt.sim.oracle`): ``t``,
        ``obstacle``, ``threat_t``, ``class`` (``"avoidable"`` / ``"unavoidable"``),
        ``witness`` (the avoiding inputs, or ``None``) and the search's details.
    """

    config: PatrolConfig
    cover: Any
    patrol: Any
    obstacles: tuple[Obstacle, ...]
    start: FloatArray
    result: SimulationResult
    clearance: Any
    coverage_t: FloatArray
    coverage_fraction: FloatArray
    time_to_full: float | None
    final_coverage_radius: float
    metrics: dict[str, Any]
    collision_events: tuple[dict[str, Any], ...] = ()


def _percentile(values: Sequence[float], q: float) -> float | None:
    return float(np.percentile(values, q)) if len(values) else None


def _reporting(
    executor: LegExecutor, poses: np.ndarray, progress: Callable[[int, int, float], None]
) -> LegExecutor:
    """``executor`` that reports the waypoints reached so far after every leg."""
    done: set[int] = set()
    xy = np.asarray(poses, dtype=float)[:, :2]

    def run(req: LegRequest) -> LegRun:
        out = executor(req)
        if out.reached:
            hit = np.flatnonzero(np.hypot(xy[:, 0] - req.goal.x, xy[:, 1] - req.goal.y) < 1e-9)
            done.update(int(k) for k in hit)
        t_end = float(out.t[-1]) if out.t.size else float(req.t_start)
        progress(len(done), len(xy), t_end)
        return out

    return run


def simulate(
    config: PatrolConfig,
    *,
    solver: str | None = None,
    seed: int | None = None,
    executor: LegExecutor | None = None,
    progress: Callable[[int, int, float], None] | None = None,
) -> PatrolRun:
    """Run the closed-loop patrol of a configuration and measure it.

    Parameters
    ----------
    config : PatrolConfig
    solver : str, optional
        Overrides ``config.solver``.
    seed : int, optional
        Overrides ``config.seed`` (random movers and noise).
    executor : callable, optional
        Leg executor; default the issue-6 re-planning loop with the configured solver
        (:func:`~coverage_opt.sim.legs.replan_executor`).
    progress : callable, optional
        Called after every executed leg as ``progress(waypoints_reached, waypoints,
        t_simulated)`` (for a command's progress bar; the library itself never prints).

    Returns
    -------
    PatrolRun
        ``metrics`` holds: ``collisions`` (number of intervals with constraint (2) violated),
        ``collision``, ``collision_time_s``, ``collisions_avoidable`` and
        ``collisions_unavoidable`` (the oracle's classes), ``collision_events`` (the oracle's
        events), ``min_clearance`` [m] and its time,
        ``final_coverage`` (proved fraction, buffers), ``coverage_complete`` (certified by the
        executed samples), ``time_to_full_coverage`` [s], ``final_coverage_radius`` [m],
        ``patrol_length`` (planned) and ``path_length`` (executed guide point) [m],
        ``duration_s`` (simulated), ``waypoints``, ``visited``, ``skipped``, ``legs``,
        ``replans``, ``planning_time_s`` (total, build + solve), ``replan_time_median_s``,
        ``replan_time_p95_s``, ``replan_time_max_s``, ``real_time_factor`` (planning time /
        simulated time: below 1 the planner keeps up), ``max_replan_over_ts``, ``fallbacks``
        (count and by kind), ``unsafe_fallbacks`` (the loop drove or held without a verified
        safe plan: its ``unsafe`` flag, aborts not counted), ``statuses`` (re-plan statuses),
        the drivability numbers of :func:`coverage_opt.sim.metrics.drive_metrics`
        (``path_ratio``, ``peak_steer`` / ``max_steer``, ``peak_steer_rate`` /
        ``max_steer_rate``, ``infeasible_replan_fraction``, ``holds``, ``hold_time_s``,
        ``max_outside``, the route's planned states ``route_*``, ...) and ``wall_s``.
    """
    from coverage_opt.cover.modes import cover_region
    from coverage_opt.patrol.path import plan_patrol
    from coverage_opt.sim.approach import plan_route, smooth_approach
    from coverage_opt.sim.metrics import (
        clearance_check,
        coverage_timeline,
        drive_metrics,
    )
    from coverage_opt.sim.metrics import path_length as polyline_length
    from coverage_opt.sim.oracle import OracleOptions, classify_collisions
    from coverage_opt.sim.sweep_up import sweep_up
    from coverage_opt.sim.world import random_obstacles

    t_wall = time.perf_counter()
    from dataclasses import replace

    config = replace(
        config,
        solver=config.solver if solver is None else solver,
        seed=config.seed if seed is None else int(seed),
    )
    opts = config.options
    region = config.region
    inset = config.inset
    if inset > 0.0:
        cover = cover_region(region, config.coverage_radius, config.cover_mode, inset=inset)
    else:
        cover = cover_region(region, config.coverage_radius, config.cover_mode)
    if config.patrol_mode == "lanes":
        from coverage_opt.patrol.lanes import plan_lanes

        patrol: Any = plan_lanes(
            region,
            config.coverage_radius,
            min_turning_radius=config.vehicle.min_turning_radius,
            closed=config.closed,
            start=config.start,
        )
    else:
        patrol = plan_patrol(
            cover, config.start, config.patrol_mode, config.closed,
            wheelbase=config.vehicle.wheelbase,
        )
    route = plan_route(config, patrol, config.start)
    smooth = config.waypoint_states == "smooth"
    poses = np.asarray(route.waypoints if smooth else patrol.poses, dtype=float)
    start = np.array(route.start, dtype=float)
    start_pose = Pose(float(start[0]), float(start[1]), float(start[2]))

    world_rng, noise_rng = np.random.default_rng(config.seed).spawn(2)
    obstacles = tuple(config.obstacles)
    if config.random_obstacles is not None and config.random_obstacles.count > 0:
        estimate = 3.0 * float(patrol.length) / config.vehicle.speed + 120.0
        obstacles += random_obstacles(
            config.random_obstacles,
            region.bounds,
            min(opts.max_time, estimate),
            world_rng,
            start=(start_pose.x, start_pose.y),
        )
    sensor = Sensor(config.sensing_radius)
    if executor is None:
        executor = replan_executor(config, obstacles)
    if progress is not None:
        executor = _reporting(executor, poses, progress)
    result = run_patrol(
        poses,
        [int(g) for g in patrol.gears],
        start,
        config.vehicle,
        obstacles,
        sensor,
        executor,
        opts,
        rng=noise_rng,
        index=config.index,
        approach=smooth_approach(route, opts) if smooth else None,
    )

    def _more(wps: Any, gears: Any, state: Any, t0: float, approach: Any) -> Any:
        return run_patrol(
            wps, [int(g) for g in gears], state, config.vehicle, obstacles, sensor, executor,
            opts, rng=noise_rng, index=config.index, approach=approach, t_start=t0,
        )

    last: list[Any] = []  # [run, its coverage times]: the final run's are asked for again

    def _cover(res: Any) -> tuple[float | None, float]:
        """Time to certified 100 % (None: never) and the final coverage radius bound."""
        if not last or last[0] is not res:
            last[:] = [res, _coverage_times(region, res, config.coverage_radius)]
        return last[1]

    result, sweep_targets, sweep_rounds = sweep_up(
        result, config, _more, lambda res: _cover(res)[0] is not None,
        EXACT_SPACING * config.coverage_radius,
    )
    xy = np.asarray(result.states[:, :2])
    clearance = clearance_check(result.t, xy, obstacles, config.vehicle.radius)
    events = tuple(
        ev.to_dict()
        for ev in classify_collisions(
            result.t,
            result.states,
            obstacles,
            config.vehicle,
            config.sensing_radius,
            clearance.collision_intervals,
            region=region,
            options=OracleOptions(seed=int(config.seed)),
            instants=result.t[np.asarray(result.steps, dtype=int)[:-1]],
        )
    )
    cov_t, cov_f = coverage_timeline(region.polygon, result.t, xy, config.coverage_radius)
    full_t, final_r = _cover(result)
    solve_times = [r.get("solve_time_s", 0.0) + r.get("build_time_s", 0.0) for r in result.replans]
    duration = result.duration
    fb_kinds: dict[str, int] = {}
    for f in result.fallbacks:
        fb_kinds[str(f.get("kind"))] = fb_kinds.get(str(f.get("kind")), 0) + 1
    statuses: dict[str, int] = {}
    for r in result.replans:
        statuses[str(r.get("status"))] = statuses.get(str(r.get("status")), 0) + 1
    visited = {v for v, _ in result.visits}
    metrics = {
        "name": config.name,
        "solver": config.solver,
        "seed": config.seed,
        "cover_mode": config.cover_mode,
        "patrol_mode": config.patrol_mode,
        "coverage_radius": float(config.coverage_radius),
        "centers": int(cover.count),
        "obstacles": len(obstacles),
        "collisions": clearance.collisions,
        "collision": clearance.collision,
        "collision_time_s": clearance.collision_time,
        "collisions_avoidable": sum(1 for ev in events if ev["class"] == "avoidable"),
        "collisions_unavoidable": sum(1 for ev in events if ev["class"] == "unavoidable"),
        "collision_events": list(events),
        "min_clearance": clearance.min_clearance if obstacles else None,
        "min_clearance_time": clearance.min_time if obstacles else None,
        "final_coverage": float(cov_f[-1]),
        "coverage_complete": full_t is not None,
        "time_to_full_coverage": full_t,
        "final_coverage_radius": final_r,
        "patrol_length": float(patrol.length),
        "path_length": polyline_length(_unique_rows(xy)),
        "duration_s": duration,
        "waypoints": int(poses.shape[0]),
        "visited": len(visited),
        "skipped": len(result.skipped),
        "skipped_waypoints": list(result.skipped),
        "legs": len(result.legs),
        "replans": len(result.replans),
        "planning_time_s": float(sum(solve_times)),
        "replan_time_median_s": _percentile(solve_times, 50),
        "replan_time_p95_s": _percentile(solve_times, 95),
        "replan_time_max_s": max(solve_times) if solve_times else None,
        "real_time_factor": float(sum(solve_times)) / duration if duration > 0 else None,
        "max_replan_over_ts": (max(solve_times) / config.sample_period) if solve_times else None,
        "fallbacks": len(result.fallbacks),
        "unsafe_fallbacks": sum(
            1 for f in result.fallbacks if f.get("unsafe") and f.get("kind") != "abort"
        ),
        "fallback_kinds": fb_kinds,
        "statuses": statuses,
        "stopped": result.stopped,
        "sweep_up_targets": sweep_targets,
        "sweep_up_rounds": sweep_rounds,
        **drive_metrics(result, config, patrol, route),
        "wall_s": time.perf_counter() - t_wall,
    }
    return PatrolRun(
        config=config,
        cover=cover,
        patrol=patrol,
        obstacles=obstacles,
        start=start,
        result=result,
        clearance=clearance,
        coverage_t=cov_t,
        coverage_fraction=cov_f,
        time_to_full=full_t,
        final_coverage_radius=final_r,
        metrics=metrics,
        collision_events=events,
    )


def _coverage_times(region: Any, result: Any, radius: float) -> tuple[float | None, float]:
    """Time to certified 100 % coverage by the executed path [s] (None: never) and the final
    coverage radius bound [m]."""
    from coverage_opt.sim.metrics import (
        certified_cover_time,
        exact_cover_time,
        final_radius_bound,
    )

    xy = np.asarray(result.states[:, :2])
    full_t = certified_cover_time(region, result.t, xy, radius)
    final_r = final_radius_bound(region, xy, FINAL_RADIUS_SPACING * radius)
    if full_t is None:
        # the chord buffers give away c/2 and the polygon rounding, the thinned bound up to
        # 0.025 R_c: a patrol through a tight cover can have less spare than that. The exact
        # certificate on (about) every sample decides, and finds when (sound, slower).
        # (one certificate on all kept samples gives both the bound and the early "never")
        when, r_all = exact_cover_time(region, result.t, xy, radius, EXACT_SPACING * radius)
        final_r = min(final_r, r_all)
        full_t = when if final_r <= radius else None
    return full_t, final_r


def _unique_rows(xy: FloatArray) -> FloatArray:
    """Drop consecutive duplicate rows (the doubled step-boundary instants)."""
    if xy.shape[0] < 2:
        return xy
    keep = np.ones(xy.shape[0], dtype=bool)
    keep[1:] = np.any(np.diff(xy, axis=0) != 0.0, axis=1)
    return xy[keep]


def patrol_config(scenario: Any) -> PatrolConfig:
    """Build the :class:`PatrolConfig` of a patrol scenario (a ``Scenario`` with ``[region]``).

    The region is built here (:class:`coverage_opt.cover.region.Region`), so its geometric
    validation
    errors (self-intersection, zero area, ...) name the scenario's ``[region]`` table.

    Raises
    ------
    ScenarioError
        The scenario has no ``[region]`` (not a patrol scenario), or its region is invalid.
    """
    from pathlib import Path

    from coverage_opt.errors import CoverageOptError, ScenarioError
    from coverage_opt.sim.world import RandomObstacleSpec

    if getattr(scenario, "region", None) is None:
        raise ScenarioError(
            f"scenario {scenario.name!r} has no [region] table: simulate needs a patrol scenario"
        )
    spec = scenario.region
    try:
        from coverage_opt.cover.region import Region, load_region

        if spec.geojson is not None:
            gpath = Path(spec.geojson)
            if not gpath.is_absolute() and scenario.source:  # relative to the scenario file
                gpath = (Path(scenario.source).parent / gpath).resolve()
            region = load_region(gpath)
        else:
            import shapely

            region = Region(shapely.Polygon(spec.polygon, [list(h) for h in spec.holes]))
    except ScenarioError:
        raise
    except CoverageOptError as exc:
        where = ""
        if spec.geojson is not None and scenario.source:
            where = f" (geojson = {spec.geojson!r} in {scenario.source})"
        raise ScenarioError(f"region: {exc}{where}") from exc
    random_spec = None
    seed = 0
    if scenario.random_obstacles is not None:
        r = dict(scenario.random_obstacles)
        seed = int(r.pop("seed"))
        try:
            random_spec = RandomObstacleSpec(**r)
        except CoverageOptError as exc:
            raise ScenarioError(f"obstacles.random: {exc}") from exc
    try:
        options = SimulationOptions(**scenario.simulation)
    except CoverageOptError as exc:
        raise ScenarioError(f"simulation: {exc}") from exc
    if scenario.start is not None:  # a start the robot cannot leave within max_time
        import shapely

        far = float(region.polygon.distance(shapely.Point(scenario.start.x, scenario.start.y)))
        reach = options.max_time * scenario.vehicle.speed
        if not far <= reach:
            raise ScenarioError(
                f"robot.start is {far:.6g} m from the region: at robot.speed = "
                f"{scenario.vehicle.speed:g} m/s it cannot reach it within simulation.max_time = "
                f"{options.max_time:g} s ({reach:.6g} m)"
            )
    planner = scenario.planner
    patrol = scenario.patrol
    return PatrolConfig(
        name=scenario.name,
        region=region,
        coverage_radius=scenario.coverage.radius,
        vehicle=scenario.vehicle,
        cover_mode=scenario.coverage.mode,
        patrol_mode=patrol.mode,
        closed=patrol.closed,
        start=scenario.start,
        sensing_radius=scenario.sensing_radius,
        index=planner.index,
        sample_period=planner.sample_period,
        samples=planner.samples,
        solver=planner.solver,
        obstacles=tuple(scenario.obstacles),
        random_obstacles=random_spec,
        seed=seed,
        options=options,
        waypoint_states=patrol.waypoint_states,
        margin=patrol.margin,
        via_paths=patrol.via_paths,
        cover_inset=scenario.coverage.inset,
        free_coefficients=int(getattr(planner, "free_coefficients", 1)),
    )
