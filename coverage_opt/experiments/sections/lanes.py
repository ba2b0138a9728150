"""Report section of the lane patrol (issue 15): hex spiral against lanes, and Fields2Cover.

:func:`section_lanes` reads the ``lanes_compare`` records
(:mod:`coverage_opt.experiments.lane_runs`) and returns one comparison table per robot setting
(the built-in regions, the reference field), with the Fields2Cover figures of the issue as the
external reference, or ``None`` when no such record is present.
"""

from __future__ import annotations

from typing import Any

from coverage_opt.experiments.pages import Column, fmt, table_pages

__all__ = ["FIELDS2COVER", "section_lanes", "comparison_rows"]

FIELDS2COVER = (
    "External reference (issue 15, measured with Fields2Cover 2.1, not a dependency): the "
    "100 m x 60 m field rotated 30 deg, swath 5 m (R_c = 2.5 m), no headland: Dubins turns of "
    "radius 2.5 m 1287.5 m for 98.56 % of the field covered, 87 m of it driven outside the "
    "field; continuous-curvature turns 1332.9 m."
)

_ORDER = {"hex-paper": 0, "hex-smooth": 1, "lanes": 2}


def _t(v: Any) -> str:
    return "never" if v is None else f"{float(v):.1f}"


def comparison_rows(records: list[dict[str, Any]]) -> list[tuple[Any, ...]]:
    """Table rows (region, patrol, planned, executed, time to certified 100 %, vs hex-smooth,
    turns, peak steering rate, max outside) of ``lanes_compare`` results, sorted."""
    res = [r["result"] for r in records]
    hex_time = {r["region"]: r["time_to_full_coverage"] for r in res if r["patrol"] == "hex-smooth"}
    rows = []
    for r in sorted(res, key=lambda r: (r["region"], _ORDER.get(r["patrol"], 9))):
        ref = hex_time.get(r["region"])
        t = r["time_to_full_coverage"]
        ratio = "–" if (ref is None or t is None or r["patrol"] == "hex-smooth") else (
            f"{t / ref:.3f}")
        rows.append((
            r["region"], r["patrol"], f"{r['planned_length']:.1f}",
            f"{r['executed_length']:.1f}", _t(t), ratio, r["turns"],
            f"{r['peak_steer_rate']:.3f}", fmt(r["max_outside"], 3),
        ))
    return rows


def section_lanes(ctx: Any) -> list[Any] | None:
    """Hex spiral (paper, smooth states) vs lanes: one table per radius / robot."""
    recs = [r for r in ctx.kind("lanes_compare") if r.get("status") == "ok"]
    if not recs:
        return None
    groups: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for r in recs:
        res = r["result"]
        key = (res["radius"], round(res["min_turning_radius"], 6))
        groups.setdefault(key, []).append(r)
    cols = [
        Column("region", key=True), Column("patrol", key=True),
        Column("planned\n[m]", align="right"), Column("executed\n[m]", align="right"),
        Column("certified\n100 % [s]", align="right"), Column("/ hex\nsmooth", align="right"),
        Column("turns", align="right"), Column("peak |u2|\n[rad/s]", align="right"),
        Column("outside\n[m]", align="right"),
    ]
    pages: list[Any] = []
    for (radius, rmin), group in sorted(groups.items()):
        res = [g["result"] for g in group]
        lanes = [r for r in res if r["patrol"] == "lanes" and r["time_to_full_coverage"]]
        hexs = {r["region"]: r["time_to_full_coverage"] for r in res
                if r["patrol"] == "hex-smooth"}
        sooner = sum(1 for r in lanes if hexs.get(r["region"]) and
                     r["time_to_full_coverage"] < hexs[r["region"]])
        pages += table_pages(
            f"Lane patrol against the hex spiral (R_c = {fmt(radius)} m, r_min = {fmt(rmin, 3)} m)",
            cols,
            comparison_rows(group),
            subtitle=(
                f"Free space, closed-loop simulation at 1 m/s. Lanes reach certified 100 % "
                f"sooner than the smooth hex spiral on {sooner} of {len(hexs)} regions."
            ),
            notes=[
                "planned: the patrol's designed length (hex: polyline through the centres; "
                "lanes: lanes, arcs and ring); executed: the guide point's path. certified "
                "100 %: first time the executed samples prove every point within R_c "
                "(cover/path_certificate.py, sound); 'never': not proved within the run. "
                "turns: hex, waypoints turning > 45 deg; lanes, lane-to-lane turns and ring "
                "joins. outside: largest distance of the guide point outside the region.",
                FIELDS2COVER,
            ],
            fontsize=8.0,
        )
    return pages
