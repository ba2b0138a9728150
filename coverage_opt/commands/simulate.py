"""``coverage-opt simulate --scenario FILE --json OUT``: one closed-loop patrol run, exported."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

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
    p.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
    p.add_argument(
        "--json",
        dest="json_out",
        default=None,
        metavar="OUT",
        help="write the run document here ('-' = stdout)",
    )
    p.add_argument("--csv", default=None, help="trajectory CSV (default: OUT with .csv)")
    p.add_argument("--geojson", default=None, help="GeoJSON (default: OUT with .geojson)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from coverage_opt.commands._util import print_json
    from coverage_opt.experiments.paths import resolve_path
    from coverage_opt.jsonable import dumps
    from coverage_opt.scenario.spec import load_scenario
    from coverage_opt.sim.export import run_geojson, run_to_dict, trajectory_csv
    from coverage_opt.sim.simulation import patrol_config, simulate

    path = resolve_path(args.scenario, None)
    config = patrol_config(load_scenario(path))
    result = simulate(config, solver=args.solver, seed=args.seed)
    doc = run_to_dict(result)
    if args.json_out in (None, "-"):
        if args.json_out == "-":
            print_json(doc)
        else:
            print_json(result.metrics)
        return 0
    out = Path(args.json_out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_bytes(dumps(doc))
    csv_path = Path(args.csv) if args.csv else out.with_suffix(".csv")
    csv_path.write_text(trajectory_csv(doc))
    geo_path = Path(args.geojson) if args.geojson else out.with_suffix(".geojson")
    geo_path.write_bytes(dumps(run_geojson(doc)))
    m = result.metrics
    print(
        f"{config.name}: {m['collisions']} collisions, min clearance "
        f"{m['min_clearance'] if m['min_clearance'] is not None else 'n/a'}, coverage "
        f"{100 * m['final_coverage']:.2f} % (complete: {m['coverage_complete']}), "
        f"{m['duration_s']:.1f} s simulated, real-time factor {m['real_time_factor']:.4f}; "
        f"wrote {out}, {csv_path}, {geo_path}",
        file=sys.stderr,
    )
    return 0
