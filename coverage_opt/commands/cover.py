"""``coverage-opt cover``: cover a rectangle or a region file with disks and certify the cover."""

from __future__ import annotations

import argparse
from typing import Any

from coverage_opt.commands._util import print_json
from coverage_opt.errors import InvalidParameterError
from coverage_opt.validate import integer_at_least, positive

__all__ = ["register", "run"]


def _only(opts: dict[str, Any], *keys: str) -> dict[str, Any]:
    return {k: opts[k] for k in keys if k in opts}


def modes_text() -> str:
    """``"paper (...), certified (...), min (...)"`` from
    :data:`~coverage_opt.cover.modes.MODES`."""
    from coverage_opt.cover.modes import MODE_SUMMARY, MODES

    return ", ".join(f"{m} ({MODE_SUMMARY[m]})" for m in MODES)


def register(subparsers: Any) -> None:
    """Add the ``cover`` subcommand."""
    p = subparsers.add_parser(
        "cover",
        help="cover a rectangle or a region with disks of radius R_c and certify the cover",
        description=(
            "Cover a rectangle (--rect XW YW, centres in the rectangle's frame) or a region file "
            "(--region FILE: .geojson/.json, .wkt or .toml with [region] polygon = [[x, y], ...]) "
            f"with disks of radius R_c. Modes: {modes_text()}. The result is always checked by "
            "the exact coverage certificate."
        ),
    )
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--rect", nargs=2, metavar=("XW", "YW"), help="rectangle sides [m]")
    src.add_argument("--region", metavar="FILE", help="region file (.geojson/.json, .wkt, .toml)")
    p.add_argument("--radius", required=True, metavar="RC", help="disk radius R_c [m]")
    from coverage_opt.cover.modes import MODES

    p.add_argument("--mode", default="paper", choices=MODES)
    p.add_argument(
        "--keep-outside", action="store_true",
        help="paper mode: skip Step 4 (keep the centres outside the region)",
    )
    p.add_argument(
        "--augment-vertices", action="store_true",
        help="paper mode: add the region's vertices farther than R_c from every centre",
    )
    p.add_argument(
        "--outside", choices=("project", "allow"), default="project",
        help="certified/min: move kept centres outside the region onto it (default) or allow them",
    )
    p.add_argument(
        "--parts", choices=("single", "each"), default="single",
        help="a MultiPolygon region is an error (single) or each part is covered (each)",
    )
    p.add_argument("--time-limit", default="20", metavar="S", help="min mode: MILP time [s]")
    p.add_argument(
        "--max-points", default=None, metavar="N",
        help="largest number of lattice/witness points a mode may allocate (default 1e7)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def _options(args: argparse.Namespace) -> dict[str, Any]:
    if args.mode == "paper":
        if args.outside != "project":
            raise InvalidParameterError("--outside applies to the certified and min modes only")
        return {"drop_outside": not args.keep_outside, "augment_vertices": args.augment_vertices}
    if args.keep_outside or args.augment_vertices:
        raise InvalidParameterError(
            "--keep-outside and --augment-vertices apply to the paper mode only"
        )
    opts: dict[str, Any] = {"outside": args.outside}
    if args.mode == "min":
        opts["time_limit"] = positive(args.time_limit, "--time-limit", text=True)
    return opts


def run(args: argparse.Namespace) -> int:
    """Run ``coverage-opt cover``."""
    from coverage_opt.cover.geometry import OrientedRect
    from coverage_opt.cover.modes import cover_region
    from coverage_opt.cover.paper import cover_rectangle
    from coverage_opt.cover.region import Region, load_regions

    radius = positive(args.radius, "--radius", text=True)
    opts = _options(args)
    if args.max_points is not None:
        opts["max_points"] = integer_at_least(args.max_points, "--max-points", 1, text=True)
    if args.rect is not None:
        x_w = positive(args.rect[0], "--rect XW", text=True)
        y_w = positive(args.rect[1], "--rect YW", text=True)
        if args.mode == "paper" and opts["drop_outside"] is True and not opts["augment_vertices"]:
            # Theorem 1: all n m disks
            covers = [cover_rectangle(x_w, y_w, radius, **_only(opts, "max_points"))]
        else:
            from shapely.geometry import box

            region = Region(box(0.0, 0.0, x_w, y_w))
            rect = OrientedRect((x_w / 2, y_w / 2), x_w, y_w, 0.0)
            covers = [cover_region(region, radius, args.mode, rect=rect, **opts)]
    else:
        regions = load_regions(args.region, parts=args.parts)
        covers = [cover_region(r, radius, args.mode, **opts) for r in regions]

    if args.json:
        if len(covers) == 1:
            print_json(covers[0].to_dict())
        else:
            print_json({
                "mode": args.mode,
                "radius": radius,
                "count": sum(c.count for c in covers),
                "complete": all(c.complete for c in covers),
                "coverage_radius": max(c.certificate.coverage_radius for c in covers),
                "uncovered_area": sum(c.certificate.uncovered_area for c in covers),
                "parts": [c.to_dict() for c in covers],
            })
        return 0
    for i, c in enumerate(covers):
        cert = c.certificate
        label = f"part {i + 1}: " if len(covers) > 1 else ""
        print(
            f"{label}mode {c.mode}: {c.count} disks of radius {radius:g} (pattern n={c.n}, "
            f"m={c.m}); coverage radius {cert.coverage_radius:.6g}; uncovered area "
            f"{cert.uncovered_area:.6g}; {'complete' if cert.complete else 'INCOMPLETE'}"
        )
    return 0
