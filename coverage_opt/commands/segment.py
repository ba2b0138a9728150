"""``coverage-opt segment``: plan one leg of a scenario file and verify it by integration."""

from __future__ import annotations

import argparse
from typing import Any

from coverage_opt.commands._util import print_json

SOLVERS: tuple[str, ...] = ("interval", "ipopt", "socp")
"""``--solver`` choices: ``coverage_opt.trajectory.solvers.SOLVER_NAMES``, written out so that
building the parser does not import the trajectory stage (every command would pay for it;
tests/commands/test_cli_startup.py checks the two agree)."""


def register(subparsers: Any) -> None:
    """Add the ``segment`` parser."""
    parser = subparsers.add_parser(
        "segment",
        help="plan the [segment] leg of a scenario and verify it by integrating the model",
        description=(
            "Plan the scenario's [segment] leg as a chained-form polynomial, choose a6 "
            "(without a solver: the unconstrained minimiser of planner.index; obstacles are "
            "then ignored and the output says so), sample the guide-point trajectory every dt "
            "and verify it by integrating the kinematic model (12)."
        ),
    )
    parser.add_argument("--scenario", required=True, metavar="FILE", help="scenario TOML file")
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.add_argument(
        "--solver",
        choices=list(SOLVERS),
        default=None,
        help="choose a6 with this solver and re-plan every planner.sample_period among the "
        "obstacles (default: no solver, unconstrained a6*, obstacles ignored)",
    )
    parser.add_argument(
        "--dt", type=float, default=0.01, help="trajectory sample period [s] (default 0.01)"
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the command; return the exit status."""
    from coverage_opt.scenario.spec import load_scenario
    from coverage_opt.trajectory.segment import run_segment

    result = run_segment(load_scenario(args.scenario), solver=args.solver, dt=args.dt)
    if args.json:
        print_json(result)
        return 0
    if args.solver is not None:
        return _print_solved(result, args)
    check = result["verification"]
    traj = result["trajectory"]
    lines = [
        f"scenario      {result['scenario']}",
        f"status        {result['status']}",
        f"message       {result['message']}",
        f"index         {result['index']}  objective {result['objective']:.6g}",
        f"a6            {result['a6']:.6e} 1/m^5 (leg frame)  alpha {result['alpha']:.6g} m",
        f"leg           length {result['frame']['length']:.6g} m, "
        f"t = {result['t_start']:g} .. {result['t_arrival']:g} s, v1 = {result['v1']:.6g} m/s",
        f"samples       {len(traj['t'])} (dt = {args.dt:g} s)",
        f"max deviation {check['max_deviation']:.3e} m (model (12) integrated vs plan)",
        f"end error     {check['end_error']:.3e} m, heading {check['end_heading_error']:.3e} rad",
        f"max |phi|     {check['max_abs_phi']:.6g} rad (limit {check['max_steer']:.6g})",
        f"max |u2|      {check['max_abs_u2']:.6g} rad/s (limit {check['max_steer_rate']})",
    ]
    print("\n".join(lines))
    return 0


def _print_solved(result: dict[str, Any], args: argparse.Namespace) -> int:
    check = result["verification"]
    a6 = "none" if result["a6"] is None else f"{result['a6']:.6e} 1/m^5 (first plan)"
    lines = [
        f"scenario      {result['scenario']}",
        f"solver        {result['solver']}",
        f"status        {result['status']}",
        f"message       {result['message']}",
        f"a6            {a6}",
        f"arrival       {result['t_arrival']:g} s (planned {result['t_arrival_planned']:g} s)",
        f"min clearance {result['min_clearance']:.4g} m (executed vs true obstacle paths)",
        f"collision     {result['collision']}",
        f"end error     {check['end_error']:.3e} m, heading {check['end_heading_error']:.3e} rad",
        f"max |phi|     {check['max_abs_phi']:.6g} rad (limit {check['max_steer']:.6g})",
        f"max |u2|      {check['max_abs_u2']:.6g} rad/s",
    ]
    print("\n".join(lines))
    return 0
