"""``coverage-opt simulate --scenario FILE --json OUT``: one closed-loop patrol run, exported."""

from __future__ import annotations

import argparse
import json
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
    p.set_defaults(func=run)


def _region_file(scenario: object) -> Path | None:
    """The GeoJSON region file a patrol scenario reads (an input too), if any."""
    spec = getattr(scenario, "region", None)
    if spec is None or spec.geojson is None:
        return None
    gpath = Path(spec.geojson)
    source = getattr(scenario, "source", None)
    return gpath if gpath.is_absolute() or not source else Path(source).parent / gpath


def run(args: argparse.Namespace) -> int:
    from coverage_opt.commands._util import print_json
    from coverage_opt.experiments.paths import resolve_path
    from coverage_opt.fileio import check_outputs, prepare_output, write_text
    from coverage_opt.jsonable import to_jsonable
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
    result = simulate(config, solver=args.solver, seed=seed)
    doc = run_to_dict(result)
    if args.json_out in (None, "-"):
        if args.json_out == "-":
            print_json(doc)
        else:
            print_json(result.metrics)
        return 0
    out, csv_path, geo_path = outputs["--json"], outputs["--csv"], outputs["--geojson"]
    write_text(out, json.dumps(to_jsonable(doc), allow_nan=False), "--json")
    write_text(csv_path, trajectory_csv(doc), "--csv")
    write_text(geo_path, json.dumps(to_jsonable(run_geojson(doc)), allow_nan=False), "--geojson")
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
