"""``coverage-opt patrol``: cover a region with disks and plan the patrol through their centres."""

from __future__ import annotations

import argparse
from typing import Any

from coverage_opt.commands._util import print_json
from coverage_opt.errors import InvalidParameterError
from coverage_opt.types import Pose


def register(subparsers: Any) -> None:
    """Add the ``patrol`` parser."""
    from coverage_opt.commands.cover import modes_text
    from coverage_opt.cover.modes import MODES

    parser = subparsers.add_parser(
        "patrol",
        help="cover a region with disks and plan the spiral patrol through their centres",
        description=(
            "Cover the region with R_c-disks (the cover stage, --cover mode), then order the disk "
            "centres into a patrol path (seed Sec. III-B): the paper's greedy spiral (--mode "
            "paper, stops at the first dead end) or the complete patrol (--mode complete, jumps "
            "from dead ends along the neighbour graph until every centre is visited). Each "
            "waypoint gets a heading (bisector of the incoming and outgoing legs) and, with "
            "--waypoint-states smooth, a heading and steering angle chosen over the route for the "
            "car of --wheelbase/--max-steer/--max-steer-rate/--speed. Cover modes: "
            f"{modes_text()}."
        ),
    )
    parser.add_argument("--region", required=True, metavar="FILE", help="GeoJSON, WKT or TOML")
    parser.add_argument("--radius", required=True, type=float, metavar="RC", help="R_c [m]")
    parser.add_argument(
        "--mode", choices=("paper", "complete", "lanes"), default="complete",
        help="default: complete; lanes: a boundary ring and parallel lanes (no disk cover, "
        "turns for the car of --wheelbase/--max-steer; docs/patrol.md)"
    )
    parser.add_argument(
        "--cover",
        choices=MODES,
        default="paper",
        help="cover mode passed to the cover stage (default: paper)",
    )
    parser.add_argument(
        "--start",
        nargs=3,
        type=float,
        metavar=("X", "Y", "THETA"),
        help="robot start pose [m, m, rad]; default: a corner of the pattern",
    )
    parser.add_argument("--closed", action="store_true", help="return to the start at the end")
    parser.add_argument(
        "--inset", type=float, default=None, metavar="D",
        help="keep the disk centres at least D inside the region [m] (certified cover; default: "
        "half the wheelbase plus half the turning radius, at most R_c/2, for smooth states)",
    )
    parser.add_argument(
        "--wheelbase",
        type=float,
        default=0.0,
        metavar="L",
        help="refine headings for legs planned in rear-axle frames of this wheelbase [m]",
    )
    parser.add_argument(
        "--max-centers", default=None, metavar="N",
        help="largest number of disk centres the patrol accepts (default 4e6)",
    )
    parser.add_argument(
        "--waypoint-states",
        choices=("smooth", "paper"),
        default="smooth",
        help="heading and steering of every waypoint: chosen over the route for a car with "
        "the limits below (smooth, default) or the bisectors with zero steering (paper)",
    )
    parser.add_argument(
        "--max-steer", type=float, default=None, metavar="RAD",
        help="steering limit of the car for the smooth states [rad] (default 0.7)",
    )
    parser.add_argument(
        "--max-steer-rate", type=float, default=None, metavar="RAD_S",
        help="steering-rate limit at the nominal speed [rad/s] (default: the robot default)",
    )
    parser.add_argument(
        "--speed", type=float, default=None, metavar="M_S",
        help="nominal speed of the time law [m/s] (default 1)",
    )
    parser.add_argument(
        "--index", choices=("length", "curvature"), default="curvature",
        help="performance index whose optimal member each leg is (default curvature)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.set_defaults(func=run)


def patrol_document(path: Any, states: Any = None) -> dict[str, Any]:
    """The JSON object of a :class:`~coverage_opt.patrol.path.PatrolPath`.

    Keys: ``waypoints`` (``[x, y, theta]`` per waypoint, in driving order, re-visits included;
    ``theta`` is the patrol's bisector heading), ``route`` (the centre index of each waypoint),
    ``order`` (centres in the order of their first visit), ``centers``, ``length``,
    ``visited_fraction``, ``jumps``, ``jump_length``, ``gears``, ``kinds``, ``closed``, ``mode``,
    ``radius``, ``cover_mode``, ``metrics`` and ``check`` (the problems
    :func:`~coverage_opt.patrol.check.check_patrol` found; empty when the path is valid); with
    ``states`` (:class:`~coverage_opt.motion.route.RouteStates`) also ``states``: the driven
    ``points`` (via poses included), their ``theta``, ``phi``, ``gears``, ``waypoint`` (index
    of each point among the waypoints, -1 for a via pose), the per-leg ``peak_steer``,
    ``peak_steer_rate``, ``outside``, ``feasible`` and the ``summary``.
    """
    from coverage_opt.patrol.check import check_patrol

    extra: dict[str, Any] = {}
    if states is not None:
        legs = states.legs
        extra["states"] = {
            "mode": states.mode,
            "points": states.points,
            "theta": states.theta,
            "phi": states.phi,
            "gears": states.gears,
            "waypoint": states.waypoint,
            "peak_steer": legs.peak_steer,
            "peak_steer_rate": legs.peak_steer_rate,
            "outside": legs.outside,
            "feasible": legs.feasible,
            "summary": states.summary(),
        }
    return {
        "waypoints": path.poses,
        "route": path.route,
        "order": path.order,
        "centers": path.cover.centers,
        "length": path.length,
        "visited_fraction": path.visited_fraction,
        "jumps": path.jumps,
        "jump_length": path.jump_length,
        "gears": path.gears,
        "kinds": path.kinds,
        "closed": path.closed,
        "mode": path.mode,
        "radius": float(path.cover.radius),
        "cover_mode": str(path.cover.mode),
        "metrics": path.metrics(),
        "check": list(check_patrol(path)),
        **extra,
    }


def run(args: argparse.Namespace) -> int:
    """Run the command; return the exit status."""
    from coverage_opt.cover.modes import cover_region
    from coverage_opt.cover.region import load_region
    from coverage_opt.patrol.path import plan_patrol

    start = None
    if args.start is not None:
        try:
            start = Pose(*args.start)
        except InvalidParameterError as exc:
            raise InvalidParameterError(f"--start: {exc}") from None
    limit: dict[str, int] = {}
    if args.max_centers is not None:
        from coverage_opt.validate import integer_at_least

        limit["max_centers"] = integer_at_least(args.max_centers, "--max-centers", 1, text=True)
    region = load_region(args.region)
    vehicle = _vehicle(args)
    inset = args.inset
    if inset is None:
        from coverage_opt.sim.config import default_inset

        smooth_certified = args.waypoint_states == "smooth" and args.cover == "certified"
        inset = default_inset(vehicle, args.radius) if smooth_certified else 0.0
    options: dict[str, Any] = {}
    if inset:
        from coverage_opt.validate import nonnegative

        options["inset"] = nonnegative(inset, "--inset", unit="m")
        if args.cover != "certified":
            raise InvalidParameterError(
                f"--inset needs --cover certified (centres moved inside), got --cover {args.cover}"
            )
    if args.mode == "lanes":
        return _run_lanes(args, region, vehicle, start)
    cover = cover_region(region, args.radius, mode=args.cover, **options)
    path = plan_patrol(
        cover, start, mode=args.mode, closed=args.closed, wheelbase=args.wheelbase, **limit
    )
    doc = patrol_document(path, _states(args, path, region, vehicle))
    if args.json:
        print_json(doc)
        return 0
    m = doc["metrics"]
    lines = [
        f"region        {args.region}  (cover {doc['cover_mode']}, R_c = {doc['radius']:g} m)",
        f"centres       {m['centers']}",
        f"mode          {m['mode']}{'  closed' if m['closed'] else ''}",
        f"waypoints     {m['waypoints']}  (visited {m['visited']}, "
        f"fraction {m['visited_fraction']:.4f})",
        f"length        {m['length']:.6g} m  = {m['length_ratio']:.4f} x (N-1) sqrt(3) R_c",
        f"jumps         {m['jumps']}  ({m['jump_length']:.6g} m)",
        f"reverse legs  {m['reverse_legs']}",
        f"check         {'ok' if not doc['check'] else '; '.join(doc['check'])}",
    ]
    st = doc["states"]["summary"]
    lines.append(
        f"states        {st['mode']}: {'feasible' if st['feasible'] else 'INFEASIBLE'} "
        f"({st['infeasible_legs']} legs over a limit), peak |phi| {st['peak_steer']:.3f} rad, "
        f"peak |u2| {st['peak_steer_rate']:.3f} rad/s, {st['vias']} via poses, "
        f"outside {st['max_outside']:.3g} m"
    )
    print("\n".join(lines))
    return 0


def _vehicle(args: argparse.Namespace) -> Any:
    """The car of the command-line limits (the defaults of ``Vehicle`` otherwise)."""
    from dataclasses import replace

    from coverage_opt.motion.vehicle import Vehicle
    from coverage_opt.validate import positive

    car: dict[str, Any] = {}
    if args.wheelbase:
        car["wheelbase"] = positive(args.wheelbase, "--wheelbase", unit="m")
    for flag, key in (("max_steer", "max_steer"), ("max_steer_rate", "max_steer_rate"),
                      ("speed", "speed")):
        value = getattr(args, flag)
        if value is not None:
            car[key] = value
    try:
        return replace(Vehicle(), **car)
    except InvalidParameterError as exc:
        raise InvalidParameterError(f"robot limits: {exc}") from None


def _states(args: argparse.Namespace, path: Any, region: Any, vehicle: Any) -> Any:
    """The waypoint states of ``--waypoint-states`` for ``vehicle``."""
    from coverage_opt.motion.route_eval import RouteContext
    from coverage_opt.sim.approach import best_route_states

    ctx = RouteContext(vehicle, region=region, index=args.index)
    guesses = [path.poses[:, 2]]
    guess = getattr(path, "route_headings", None)  # lane patrols: headings on their arcs
    if guess is not None and args.waypoint_states == "smooth":
        guesses.append(guess(vehicle.wheelbase))
    return best_route_states(
        path.poses[:, :2], path.gears, ctx, guesses, mode=args.waypoint_states,
        fixed=getattr(path, "fixed_states", None),
    )


def lanes_document(path: Any, states: Any) -> dict[str, Any]:
    """The JSON object of a :class:`~coverage_opt.patrol.lanes.LanePatrol`: ``waypoints``,
    ``gears``, ``kinds`` (0 lane, 1 turn, 2 ring, 3 transfer), ``length`` (design), ``closed``,
    ``mode``, ``radius``, ``metrics`` (:meth:`LanePatrol.metrics`), ``cells`` (per cell:
    ``polygon``, ``angle`` [rad], ``lanes``, ``spacing``, ``ring_depth``, ``pattern``) and
    ``states`` (as for the hex patrol)."""
    doc = patrol_document_states(states)
    return {
        "waypoints": path.poses,
        "gears": path.gears,
        "kinds": path.kinds,
        "length": path.length,
        "closed": path.closed,
        "mode": path.mode,
        "radius": path.radius,
        "metrics": path.metrics(),
        "cells": [
            {"polygon": [list(c) for c in cell.polygon.exterior.coords], "angle": cell.angle,
             "lanes": cell.lanes, "spacing": cell.spacing, "ring_depth": cell.ring_depth,
             "pattern": cell.pattern}
            for cell in path.cells
        ],
        **doc,
    }


def patrol_document_states(states: Any) -> dict[str, Any]:
    """The ``states`` entry of the patrol documents."""
    legs = states.legs
    return {"states": {
        "mode": states.mode, "points": states.points, "theta": states.theta, "phi": states.phi,
        "gears": states.gears, "waypoint": states.waypoint, "peak_steer": legs.peak_steer,
        "peak_steer_rate": legs.peak_steer_rate, "outside": legs.outside,
        "feasible": legs.feasible, "summary": states.summary(),
    }}


def _run_lanes(args: argparse.Namespace, region: Any, vehicle: Any, start: Any) -> int:
    """``--mode lanes``: plan the lanes, choose the route's states, print or write JSON."""
    from coverage_opt.patrol.lanes import plan_lanes

    if args.waypoint_states != "smooth":
        raise InvalidParameterError(
            "--mode lanes needs --waypoint-states smooth (designed turns need steering at the "
            f"waypoints), got {args.waypoint_states}"
        )
    path = plan_lanes(region, args.radius, min_turning_radius=vehicle.min_turning_radius,
                      closed=args.closed, start=start)
    doc = lanes_document(path, _states(args, path, region, vehicle))
    if args.json:
        print_json(doc)
        return 0
    m = doc["metrics"]
    st = doc["states"]["summary"]
    print("\n".join([
        f"region        {args.region}  (lanes, R_c = {args.radius:g} m, r_min = "
        f"{vehicle.min_turning_radius:.4g} m)",
        f"cells         {m['cells']}  ({', '.join(m['patterns'])})",
        f"lanes         {m['lanes']}  angle(s) {', '.join(f'{a:.1f}' for a in m['angles'])} deg, "
        f"spacing {', '.join(f'{w:.3f}' for w in m['spacing'])} m",
        f"turns         {m['turns']}",
        f"length        {m['length']:.6g} m designed ({m['lane_length']:.6g} m of lanes), "
        f"{st['length']:.6g} m of legs",
        f"planning      {m['seconds']:.3f} s (lanes), {st['seconds']:.3f} s (states)",
        f"states        {st['mode']}: {'feasible' if st['feasible'] else 'INFEASIBLE'} "
        f"({st['infeasible_legs']} legs over a limit), peak |phi| {st['peak_steer']:.3f} rad, "
        f"peak |u2| {st['peak_steer_rate']:.3f} rad/s, {st['vias']} via poses, "
        f"outside {st['max_outside']:.3g} m",
    ]))
    return 0
