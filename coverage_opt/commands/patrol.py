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
            "waypoint gets a heading (bisector of the incoming and outgoing legs). Cover modes: "
            f"{modes_text()}."
        ),
    )
    parser.add_argument("--region", required=True, metavar="FILE", help="GeoJSON, WKT or TOML")
    parser.add_argument("--radius", required=True, type=float, metavar="RC", help="R_c [m]")
    parser.add_argument(
        "--mode", choices=("paper", "complete"), default="complete", help="default: complete"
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
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.set_defaults(func=run)


def patrol_document(path: Any) -> dict[str, Any]:
    """The JSON object of a :class:`~coverage_opt.patrol.path.PatrolPath`.

    Keys: ``waypoints`` (``[x, y, theta]`` per waypoint, in driving order, re-visits included),
    ``route`` (the centre index of each waypoint), ``order`` (centres in the order of their first
    visit), ``centers``, ``length``, ``visited_fraction``, ``jumps``, ``jump_length``, ``gears``,
    ``kinds``, ``closed``, ``mode``, ``radius``, ``cover_mode``, ``metrics`` and ``check`` (the
    problems :func:`~coverage_opt.patrol.check.check_patrol` found; empty when the path is valid).
    """
    from coverage_opt.patrol.check import check_patrol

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
    cover = cover_region(region, args.radius, mode=args.cover)
    path = plan_patrol(
        cover, start, mode=args.mode, closed=args.closed, wheelbase=args.wheelbase, **limit
    )
    doc = patrol_document(path)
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
    print("\n".join(lines))
    return 0
