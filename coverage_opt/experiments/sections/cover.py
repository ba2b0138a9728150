"""Report sections of the cover and patrol stages: density (Theorem 1), cover modes, patrol.

Each builder takes a :class:`~coverage_opt.experiments.report.ReportContext` and returns the
section's pages (matplotlib figures), or ``None`` when the records it needs (kinds ``density``,
``cover_modes`` / ``square_cover``, ``patrol``) are absent. The cover and patrol pages draw the
recorded regions and disks with the helpers here.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from coverage_opt.experiments.pages import Column, Table, figure_page, flow_pages, fmt, table_pages

__all__ = ["DENSITY_LIMIT", "section_density", "section_cover", "section_patrol"]

DENSITY_LIMIT = 2.0 * math.pi * math.sqrt(3.0) / 9.0


# --------------------------------------------------------------------------------- density
def section_density(ctx: Any) -> list[Any] | None:
    """Theorem 1: density of the paper's pattern against rectangle size, with the limit."""
    recs = [r for r in ctx.kind("density") if r.get("status") == "ok"]
    if not recs:
        return None
    rows = recs[-1]["result"]["rows"]
    biggest = max(rows, key=lambda r: r["x_w"] * r["y_w"])
    smallest = min(rows, key=lambda r: r["x_w"] * r["y_w"])
    checked = [r for r in rows if r.get("complete") is not None]
    fig = figure_page(
        "Theorem 1: density of the paper's hexagonal cover",
        f"The density falls towards the limit 1.2092 as the rectangle grows, and the gap to it "
        f"shrinks roughly like 1/size: the largest rectangle ({fmt(biggest['x_w'])} x "
        f"{fmt(biggest['y_w'])}, R_c = {fmt(biggest['radius'])}, N = {biggest['count']}) is "
        f"{100 * (biggest['density'] / DENSITY_LIMIT - 1):.2f} % above it, the smallest "
        f"({fmt(smallest['x_w'])} x {fmt(smallest['y_w'])}, N = {smallest['count']}) "
        f"{smallest['density'] / DENSITY_LIMIT:.2f} x the limit; "
        f"{sum(1 for r in checked if r['complete'])}/{len(checked)} patterns were certified "
        "to cover W exactly (larger ones not checked).",
        "Density N pi R_c^2 / (x_w y_w) of the n x m pattern of eq. (3)-(5) on rectangles, "
        "against the plane's thinnest-covering density 2 pi sqrt(3)/9 = 1.2092 (eq. (8)). "
        "Theorem 1's 'minimum number of disks' holds only asymptotically (Kershner 1939); "
        "eq. (6) drops the rounding of eq. (4)/(5).",
    )
    ax1, ax2 = fig.subplots(1, 2)
    from coverage_opt.plotting.cover import draw_density

    draw_density(ax1, rows)
    ax1.set_title("density (dotted: even columns with their own count)", fontsize=9)
    aspects = sorted({r["x_w"] / r["y_w"] for r in rows})
    for a in aspects:
        sel = sorted(
            (r for r in rows if abs(r["x_w"] / r["y_w"] - a) < 1e-9), key=lambda r: r["y_w"]
        )
        size = [r["y_w"] / r["radius"] for r in sel]
        ax2.loglog(
            size,
            [max(r["density"] / DENSITY_LIMIT - 1.0, 1e-6) for r in sel],
            "o-",
            ms=3,
            label=f"x_w/y_w = {a:g}",
        )
    ax2.set_xlabel("rectangle height y_w / R_c [-]")
    ax2.set_ylabel("density / 1.2092 - 1 [-]")
    ax2.set_title("finite-size gap to the limit", fontsize=9)
    ax2.legend(fontsize=8)
    ax2.grid(True, which="both", lw=0.3)
    table = table_pages(
        "Theorem 1: density table",
        [
            Column("x_w [m]", 1, key=True, align="right"),
            Column("y_w [m]", 1, key=True, align="right"),
            Column("R_c [m]", 0.8, align="right"),
            Column("n", 0.7, align="right"),
            Column("m", 0.7, align="right"),
            Column("N = n m", 1.0, align="right"),
            Column("N eq. (6)", 1.1, align="right"),
            Column("density", 1.0, align="right"),
            Column("gap [%]", 0.9, align="right"),
            Column("N trimmed", 1.0, align="right"),
            Column("certified", 0.9),
        ],
        [
            (
                r["x_w"],
                r["y_w"],
                r["radius"],
                r["n"],
                r["m"],
                r["count"],
                round(r["count_eq6"], 1),
                f"{r['density']:.4f}",
                f"{100 * (r['density'] / DENSITY_LIMIT - 1):.2f}",
                r.get("count_trimmed"),
                r.get("complete"),
            )
            for r in rows
        ],
        subtitle="gap = density / 1.2092 - 1. 'N trimmed': even columns with their own count "
        "(ERRATA eq. (4)/(5)). certified: exact coverage radius <= R_c ('–': not checked).",
        fontsize=8.0,
    )
    return [fig, *table]


# --------------------------------------------------------------------------------- drawing
def _map_axes(ax: Any) -> None:
    """Equal-aspect map axes in metres."""
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]", fontsize=8)
    ax.set_ylabel("y [m]", fontsize=8)
    ax.tick_params(labelsize=7)


def _draw_region_doc(ax: Any, region: dict[str, Any], **kwargs: Any) -> None:
    """Region from recorded coordinates (exterior + holes)."""
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path

    verts, codes = [], []
    for ring in (region["exterior"], *region["holes"]):
        r = np.asarray(ring, dtype=float)
        closed = np.vstack([r, r[:1]])
        verts.append(closed)
        codes += [Path.MOVETO] + [Path.LINETO] * (len(r) - 1) + [Path.CLOSEPOLY]
    ax.add_patch(
        PathPatch(
            Path(np.concatenate(verts), codes),
            facecolor=kwargs.get("fc", "0.93"),
            edgecolor="k",
            lw=1.0,
        )
    )
    ax.set_aspect("equal")
    ax.autoscale_view()


def _draw_disks(ax: Any, centers: Any, radius: float, color: str = "tab:blue") -> None:
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    c = np.asarray(centers, dtype=float).reshape(-1, 2)
    if len(c):
        ax.add_collection(
            PatchCollection(
                [Circle((x, y), radius) for x, y in c],
                facecolor=color,
                edgecolor=color,
                alpha=0.12,
                lw=0.5,
            )
        )
        ax.plot(c[:, 0], c[:, 1], ".", color=color, ms=2.5)


# --------------------------------------------------------------------------------- cover
_MODES = ("paper", "paper+vertices", "certified", "min")


def section_cover(ctx: Any) -> list[Any] | None:
    """Cover modes comparison (counts, coverage radius, uncovered area) and the unit square."""
    modes_recs = [r for r in ctx.kind("cover_modes") if r.get("status") == "ok"]
    square_recs = [r for r in ctx.kind("square_cover") if r.get("status") == "ok"]
    if not modes_recs and not square_recs:
        return None
    pages: list[Any] = []
    tables: list[Any] = []
    if modes_recs:
        rec = modes_recs[-1]
        art = ctx.artifact(rec)
        if art is not None:
            covs = art["covers"]
            ratios = ", ".join(
                f"{m} {covs[m]['coverage_radius'] / art['radius']:.3f}" for m in _MODES
            )
            fig = figure_page(
                f"Cover modes on '{art['region_name']}' (R_c = {fmt(art['radius'])} m)",
                f"Coverage radius over R_c: {ratios} (<= 1: complete; a red star marks the "
                "farthest uncovered point of an incomplete cover); min needs "
                f"{covs['min']['count']} disks, certified {covs['certified']['count']}.",
                "paper: centres inside (Step 4); paper+vertices: with vertex augmentation; "
                "certified: every lattice disk meeting the region, moved inside, pruned; min: "
                "orientation/offset search + set-cover MILP. Disks of radius R_c in blue.",
            )
            for i, ax in enumerate(fig.subplots(2, 2).ravel()):
                mode = _MODES[i]
                c = art["covers"][mode]
                _draw_region_doc(ax, art["region"])
                _draw_disks(ax, c["centers"], art["radius"])
                if not c["complete"] and c.get("witness") is not None:
                    ax.plot(*c["witness"], "*", color="tab:red", ms=9)
                ax.set_title(
                    f"{mode}: N = {c['count']}, coverage radius "
                    f"{c['coverage_radius'] / art['radius']:.3f} R_c",
                    fontsize=9,
                )
                _map_axes(ax)
            pages.append(fig)
        rows = []
        for row in rec["result"]["rows"]:
            cells = [
                row["region"],
                "yes" if row["convex"] else "no",
                row["holes"],
                round(row["area"], 1),
                row["lattice"],
            ]
            for mode in _MODES:
                m = row[mode]
                cells.append(f"{m['count']} / {m['ratio']:.3f} / {m['uncovered_area']:.3g}")
            cells.append(
                f"{'opt' if row.get('min_optimal') else 'heur'} {row.get('min_seconds', 0):.1f} s"
            )
            rows.append(cells)
        tables.append(
            Table(
                [
                    Column("region", key=True),
                    Column("convex"),
                    Column("holes", align="right"),
                    Column("area [m²]", align="right"),
                    Column("n m", align="right"),
                ]
                + [Column(f"{m}\nN / r/R_c / uncov. [m²]") for m in _MODES]
                + [Column("min MILP")],
                rows,
                heading=f"Cover modes on {len(rows)} regions (R_c = "
                f"{fmt(rec['result']['params']['radius'])} m)",
                notes=[
                    "Each mode cell: disk count N / exact coverage radius over R_c (<= 1 means "
                    "complete) / uncovered area [m²]. certified and min are complete by the "
                    "exact certificate on every region; the paper mode (Step 4: centres inside "
                    "only) leaves boundary slivers uncovered, as the seed admits. 'opt': the last "
                    "set-cover MILP was solved to optimality (minimum over the candidate set, not "
                    "a global optimum); 'heur': stopped at its time limit."
                ],
            )
        )
    if square_recs:
        rows = []
        for row in square_recs[-1]["result"]["rows"]:
            rows.append(
                [row["n"], f"{row['r']:.6f}", row["status"], row["lattice"]]
                + [
                    f"{row[m]['count']}{'' if row[m]['complete'] else ' (incomplete)'}"
                    for m in _MODES
                ]
                + [
                    f"{row['min']['count'] / row['n']:.2f}",
                    "yes" if row.get("min_optimal") else "no (time limit)",
                ]
            )
        tables.append(
            Table(
                [
                    Column("n", key=True, align="right"),
                    Column("r(n)", key=True),
                    Column("source of r(n)", wrap=45),
                    Column("n m", align="right"),
                ]
                + [Column(m, align="right") for m in _MODES]
                + [Column("min / n", align="right"), Column("min MILP\noptimal")],
                rows,
                heading="Unit square: disks needed at the best-known radius r(n)",
                notes=[
                    "The optimum covers the unit square with n disks of radius r(n) (method notes "
                    "section 8, sourced rows only); the columns give how many disks of that radius "
                    "our modes need. This shows how far the hexagonal pattern is from optimal on "
                    "small regions; no optimality is claimed for our modes."
                ],
            )
        )
    if tables:
        pages += flow_pages("Cover modes: counts, coverage radius, uncovered area", tables)
    return pages


# --------------------------------------------------------------------------------- patrol
def section_patrol(ctx: Any) -> list[Any] | None:
    """Patrol figure (region, disks, numbered path) and metrics per region."""
    recs = [r for r in ctx.kind("patrol") if r.get("status") == "ok"]
    if not recs:
        return None
    rec = recs[-1]
    art = ctx.artifact(rec)
    pages: list[Any] = []
    if art is not None:
        names = list(art["paths"])[:4]
        rows_by_name = {r["region"]: r for r in rec["result"]["rows"]}
        jumps = sum(int(rows_by_name[n]["complete"]["jumps"]) for n in names if n in rows_by_name)
        fracs = [float(rows_by_name[n]["complete"]["visited_fraction"]) for n in names]
        visits = (
            "visits every disk centre"
            if all(f >= 1.0 for f in fracs)
            else f"visits {100 * min(fracs):.0f}-{100 * max(fracs):.0f} % of the disk centres"
        )
        fig = figure_page(
            f"Patrol paths (R_c = {fmt(art['radius'])} m, complete mode)",
            f"Each path {visits} (grey disks: the cover) along the greedy spiral, "
            f"with {jumps} jumps (dashed orange) out of dead ends over the {len(names)} regions "
            "shown; S = start, E = end, arrows = waypoint headings.",
            "Spiral through the disk centres (Def. 1 corrected neighbours, Def. 2 boundary "
            "distance); dashed: jumps to the nearest unvisited centre through visited ones.",
        )
        for ax, name in zip(fig.subplots(2, 2).ravel(), names + [None] * (4 - len(names)),
                            strict=True):
            if name is None:
                ax.set_visible(False)
                continue
            pth = art["paths"][name]
            _draw_region_doc(ax, pth["region"])
            _draw_disks(ax, pth["centers"], art["radius"], color="0.6")
            poses = np.asarray(pth["complete"]["poses"], dtype=float)
            kinds = np.asarray(pth["complete"].get("kinds", []), dtype=int)
            for k in range(len(poses) - 1):
                jump = len(kinds) > k and kinds[k] != 0
                ax.plot(
                    poses[k : k + 2, 0],
                    poses[k : k + 2, 1],
                    "--" if jump else "-",
                    color="tab:orange" if jump else "tab:blue",
                    lw=1.0,
                )
            ax.quiver(
                poses[:, 0],
                poses[:, 1],
                np.cos(poses[:, 2]),
                np.sin(poses[:, 2]),
                angles="xy",
                scale=30,
                width=0.004,
                color="tab:blue",
                alpha=0.6,
            )
            ax.annotate("S", poses[0, :2], fontsize=9, color="tab:green", fontweight="bold")
            ax.annotate("E", poses[-1, :2], fontsize=9, color="tab:red", fontweight="bold")
            row = rows_by_name[name]
            ax.set_title(
                f"{name}: N = {row['complete']['centers']}, length "
                f"{row['complete']['length']:.0f} m",
                fontsize=9,
            )
            _map_axes(ax)
        pages.append(fig)
    rows = []
    for row in rec["result"]["rows"]:
        pm, cm = row["paper"], row["complete"]
        rows.append(
            [
                row["region"],
                "yes" if row["convex"] else "no",
                row["holes"],
                cm["centers"],
                f"{pm['visited_fraction']:.3f}",
                cm["jumps"],
                f"{cm['jump_length']:.1f}",
                cm.get("reverse_legs", "-"),
                f"{cm['length']:.1f}",
                f"{cm['lower_bound']:.1f}",
                f"{cm['length_ratio']:.3f}",
            ]
        )
    pages += table_pages(
        "Patrol metrics",
        [
            Column("region", key=True),
            Column("convex"),
            Column("holes", align="right"),
            Column("N", align="right"),
            Column("paper:\nvisited", align="right"),
            Column("complete:\njumps", align="right"),
            Column("jump\nlength [m]", align="right"),
            Column("reverse\nlegs", align="right"),
            Column("length\n[m]", align="right"),
            Column("(N-1) sqrt3 R_c\n[m]", align="right"),
            Column("length /\nbound", align="right"),
        ],
        rows,
        subtitle=f"Cover mode '{rec['result']['params']['cover']}', R_c = "
        f"{fmt(rec['result']['params']['radius'])} m.",
        notes=[
            "paper: the seed's greedy spiral stops at its first dead end (visited fraction). "
            "complete: jumps to the nearest unvisited centre through visited ones until every "
            "centre is visited."
        ],
    )
    return pages
