"""``coverage-opt simulate --scenario FILE [--json OUT]``: one closed-loop patrol run, exported.

Without ``--json`` it prints the run's metrics, rounded and with units (:func:`summary_lines`);
``--json -`` prints the whole run document (JSON) instead; ``--json OUT`` writes the document, the
trajectory CSV and the GeoJSON and prints the metrics. Progress goes to stderr (a bar on a
terminal, a line per quarter otherwise) unless ``--no-progress``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

__all__ = ["register", "run"]


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "simulate",
        help="closed-loop patrol of a scenario among moving obstacles; export JSON/CSV/GeoJSON",
        description=(
            "Cover the scenario's region, plan the patrol and drive it leg by leg, re-planning "
            "every Ts with the chosen solver among the (sensed) moving obstacles. Writes the "
            "replayable run (JSON), the trajectory (CSV) and region/centres/path (GeoJSON)."
        ),
    )
    p.add_argument("--scenario", required=True, help="patrol scenario TOML (or builtin:NAME)")
    p.add_argument(
        "--solver",
        choices=("interval", "ipopt", "socp"),
        default=None,
        help="override the scenario's planner.solver",
    )
    p.add_argument("--seed", default=None, help="override the scenario's seed (integer >= 0)")
    p.add_argument(
        "--json",
        dest="json_out",
        default=None,
        metavar="OUT",
        help="write the run document here ('-' = stdout)",
    )
    p.add_argument("--csv", default=None, help="trajectory CSV (default: OUT with .csv)")
    p.add_argument("--geojson", default=None, help="GeoJSON (default: OUT with .geojson)")
    p.add_argument(
        "--no-progress", action="store_true", help="no progress on stderr (default: shown)"
    )
    p.set_defaults(func=run)


def _opt(v: Any, spec: str, unit: str = "") -> str:
    return "n/a" if v is None else f"{format(float(v), spec)}{unit}"


def _ms(seconds: Any) -> str:
    return "n/a" if seconds is None else f"{1e3 * float(seconds):.2g} ms"


def summary_lines(name: str, m: dict[str, Any]) -> list[str]:
    """The metrics of a run as rounded lines with units (what ``simulate`` prints)."""
    from coverage_opt.experiments.pages import word

    st = m.get("statuses") or {}
    total = sum(int(v) for v in st.values())
    bad = sum(int(v) for k, v in st.items() if word(k) not in ("optimal", "feasible"))
    kinds = ", ".join(f"{v} {word(k)}" for k, v in sorted((m.get("fallback_kinds") or {}).items()))
    full = m.get("time_to_full_coverage")
    planned, executed = m.get("patrol_length"), m.get("path_length")
    rows = [
        ("coverage", f"{_opt(100 * float(m['final_coverage']), '.2f', ' %')} of the region, "
         + (f"certified complete at t = {_opt(full, '.1f', ' s')}" if m.get("coverage_complete")
            else "not certified complete")),
        ("collisions", f"{m.get('collisions')} (min clearance "
         f"{_opt(m.get('min_clearance'), '.3f', ' m')} at t = "
         f"{_opt(m.get('min_clearance_time'), '.1f', ' s')})"),
        ("duration", f"{_opt(m.get('duration_s'), '.1f', ' s')} simulated ({m.get('stopped')})"),
        ("path", f"{_opt(executed, '.1f', ' m')} executed / {_opt(planned, '.1f', ' m')} planned"
         + (f" (x {float(executed) / float(planned):.2f})" if executed and planned else "")
         + (f"; {_opt(m['planned_length'], '.1f', ' m')} planned with the route's manoeuvres"
            f" (x {_opt(m.get('planned_ratio'), '.2f', '')})" if m.get("planned_length") else "")
         + (f"; {_opt(m['planned_arc_length'], '.1f', ' m')} along the planned legs"
            f" (x {_opt(m.get('arc_ratio'), '.2f', '')})" if m.get("planned_arc_length") else "")
         + (f"; {_opt(m['dubins_length'], '.1f', ' m')} Dubins reference through the waypoints"
            f" (x {_opt(m.get('dubins_ratio'), '.2f', '')})" if m.get("dubins_length") else "")),
        ("waypoints", f"{m.get('visited')}/{m.get('waypoints')} visited, "
         f"{m.get('skipped')} skipped"
         + (f"; then {m['sweep_up_targets']} sweep-up targets for what the path missed"
            if m.get("sweep_up_targets") else "")),
        ("re-plans", f"{m.get('replans')}"
         + (f" ({100 * bad / total:.1f} % without a verified plan)" if total else "")
         + (f", {m['change_replans']} on a sensed velocity change"
            if m.get("change_replans") else "")
         + f", planning {_opt(m.get('planning_time_s'), '.2f', ' s')} in all, median "
         f"{_ms(m.get('replan_time_median_s'))}, p95 {_ms(m.get('replan_time_p95_s'))}"),
        ("real-time factor", f"{_opt(m.get('real_time_factor'), '.3g')} (planning time / "
         "simulated time)"),
        ("fallbacks", f"{m.get('fallbacks')} ({m.get('unsafe_fallbacks')} unsafe)"
         + (f": {kinds}" if kinds else "")),
    ]
    if "peak_steer" in m:  # the drivability metrics (issue 13), against the car's limits
        rate = m.get("max_steer_rate")
        rows += [
            ("waypoint states", f"{m.get('waypoint_states')}, {m.get('holds')} holds "
             f"({_opt(m.get('hold_time_s'), '.1f', ' s')} standing)"),
            ("steering", f"peak |phi| {_opt(m.get('peak_steer'), '.3f')} / "
             f"{_opt(m.get('max_steer'), '.3f')} rad, peak |u2| "
             f"{_opt(m.get('peak_steer_rate'), '.3f')} / "
             + ("no limit" if rate is None else f"{_opt(rate, '.3f')} rad/s")),
            ("outside region", f"up to {_opt(m.get('max_outside'), '.3f', ' m')} "
             f"(margin {_opt(m.get('margin'), '.2f', ' m')}), "
             f"{_opt(100 * float(m.get('outside_fraction') or 0.0), '.1f', ' %')} of samples "
             "beyond it"),
        ]
    rows.append(("wall time", _opt(m.get("wall_s"), ".1f", " s")))
    head = (
        f"{name} (solver {m.get('solver')}, seed {m.get('seed')}, "
        f"{m.get('obstacles')} obstacles)"
    )
    return [head] + [f"  {k:<17}{v}" for k, v in rows]


def _region_file(scenario: object) -> Path | None:
    """The GeoJSON region file a patrol scenario reads (an input too), if any."""
    spec = getattr(scenario, "region", None)
    if spec is None or spec.geojson is None:
        return None
    gpath = Path(spec.geojson)
    source = getattr(scenario, "source", None)
    return gpath if gpath.is_absolute() or not source else Path(source).parent / gpath


def run(args: argparse.Namespace) -> int:
    from coverage_opt.commands._progress import StepProgress
    from coverage_opt.commands._util import print_json
    from coverage_opt.experiments.paths import resolve_path
    from coverage_opt.fileio import check_outputs, prepare_output, write_text
    from coverage_opt.jsonable import dumps_text
    from coverage_opt.scenario.spec import load_scenario
    from coverage_opt.sim.export import run_geojson, run_to_dict, trajectory_csv
    from coverage_opt.sim.simulation import patrol_config, simulate
    from coverage_opt.validate import seed as validate_seed

    path = resolve_path(args.scenario, None)
    seed = None if args.seed is None else validate_seed(args.seed, "--seed", text=True)
    scenario = load_scenario(path)
    outputs: dict[str, Path] = {}
    if args.json_out not in (None, "-"):
        out = Path(args.json_out)
        outputs = {
            "--json": out,
            "--csv": Path(args.csv) if args.csv else out.with_suffix(".csv"),
            "--geojson": Path(args.geojson) if args.geojson else out.with_suffix(".geojson"),
        }
        # before the run: an output over an input (the scenario, its region file) or in a
        # folder that cannot be made is refused without simulating anything
        check_outputs(outputs, [path, _region_file(scenario)])
        for name, target in outputs.items():
            prepare_output(target, name)
    config = patrol_config(scenario)
    bar = StepProgress(
        0, f"simulate {config.name}", "waypoints", enabled=not args.no_progress
    )

    def progress(done: int, total: int, t_sim: float) -> None:
        bar.total = max(total, 1)
        bar.update(done, f"t = {t_sim:.0f} s simulated")

    result = simulate(config, solver=args.solver, seed=seed, progress=progress)
    m = result.metrics
    bar.close(int(m.get("visited") or 0), f"t = {float(m['duration_s']):.0f} s simulated")
    doc = run_to_dict(result)
    if args.json_out == "-":
        print_json(doc)
        return 0
    lines = summary_lines(config.name, m)
    if args.json_out is None:
        print("\n".join(lines))
        return 0
    out, csv_path, geo_path = outputs["--json"], outputs["--csv"], outputs["--geojson"]
    write_text(out, dumps_text(doc), "--json")
    write_text(csv_path, trajectory_csv(doc), "--csv")
    write_text(geo_path, dumps_text(run_geojson(doc)), "--geojson")
    print("\n".join(lines + [f"wrote {out}, {csv_path}, {geo_path}"]))
    return 0
