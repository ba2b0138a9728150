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

from coverage_opt.experiments.pages import Column, fmt, new_page, table_pages

__all__ = ["DENSITY_LIMIT", "section_density", "section_cover", "section_patrol"]

DENSITY_LIMIT = 2.0 * math.pi * math.sqrt(3.0) / 9.0


def _axes(fig: Any, rect: tuple[float, float, float, float]) -> Any:
    return fig.add_axes(rect)


def _notes(fig: Any, lines: list[str], y: float = 0.12, fontsize: float = 9.0) -> None:
    import textwrap

    for para in lines:
        for ln in textwrap.wrap(para, 150):
            fig.text(0.05, y, ln, fontsize=fontsize, va="top")
            y -= 0.025


# --------------------------------------------------------------------------------- density
def section_density(ctx: Any) -> list[Any] | None:
    """Theorem 1: density of the paper's pattern against rectangle size, with the limit."""
    recs = [r for r in ctx.kind("density") if r.get("status") == "ok"]
    if not recs:
        return None
    rows = recs[-1]["result"]["rows"]
    fig = new_page(
        "Theorem 1: density of the paper's hexagonal cover",
        "Density N pi R_c^2 / (x_w y_w) of the n x m pattern of eq. (3)-(5) on rectangles, "
        "against the plane's thinnest-covering density 2 pi sqrt(3)/9 = 1.2092 (eq. (8)).",
    )
    ax1 = _axes(fig, (0.07, 0.22, 0.40, 0.62))
    ax2 = _axes(fig, (0.56, 0.22, 0.40, 0.62))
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
    ax2.set_xlabel("rectangle height y_w / R_c")
    ax2.set_ylabel("density / 1.2092 - 1")
    ax2.set_title("finite-size gap", fontsize=9)
    ax2.legend(fontsize=8)
    ax2.grid(True, which="both", lw=0.3)
    biggest = max(rows, key=lambda r: r["x_w"] * r["y_w"])
    smallest = min(rows, key=lambda r: r["x_w"] * r["y_w"])
    checked = [r for r in rows if r.get("complete") is not None]
    _notes(
        fig,
        [
            f"Largest rectangle {fmt(biggest['x_w'])} x {fmt(biggest['y_w'])} (R_c = "
            f"{fmt(biggest['radius'])}): N = {biggest['count']}, density {biggest['density']:.4f}, "
            f"{100 * (biggest['density'] / DENSITY_LIMIT - 1):.2f} % above the limit. Smallest "
            f"{fmt(smallest['x_w'])} x {fmt(smallest['y_w'])}: N = {smallest['count']}, density "
            f"{smallest['density']:.3f} ({smallest['density'] / DENSITY_LIMIT:.2f} x the limit).",
            "Theorem 1's 'minimum number of disks' holds only asymptotically (Kershner 1939); "
            "eq. (6) "
            "drops the rounding of eq. (4)/(5). "
            f"{sum(1 for r in checked if r['complete'])}/{len(checked)} patterns were certified to "
            "cover W exactly (coverage radius <= R_c); larger ones were not checked.",
        ],
    )
    table = table_pages(
        "Theorem 1: density table",
        [
            Column("x_w [m]", 1),
            Column("y_w [m]", 1),
            Column("R_c [m]", 0.8),
            Column("n", 0.7),
            Column("m", 0.7),
            Column("N = n m", 1.0),
            Column("N eq. (6)", 1.1),
            Column("density", 1.0),
            Column("gap [%]", 0.9),
            Column("N trimmed", 1.0),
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
        notes=[
            "gap = density / 1.2092 - 1. 'N trimmed': even columns with their own count "
            "(ERRATA eq. (4)/(5)). certified: exact coverage radius <= R_c ('-': not checked)."
        ],
        fontsize=7.0,
    )
    return [fig, *table]


# --------------------------------------------------------------------------------- drawing
_GRID4 = (
    (0.05, 0.48, 0.42, 0.36),
    (0.55, 0.48, 0.42, 0.36),
    (0.05, 0.05, 0.42, 0.36),
    (0.55, 0.05, 0.42, 0.36),
)
"""Axes rectangles of a 2 x 2 grid of drawings on a page."""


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
    if modes_recs:
        rec = modes_recs[-1]
        art = ctx.artifact(rec)
        if art is not None:
            fig = new_page(
                f"Cover modes on '{art['region_name']}' (R_c = {fmt(art['radius'])} m)",
                "paper: centres inside (Step 4); paper+vertices: with vertex augmentation; "
                "certified: every lattice disk meeting the region, moved inside, pruned; min: "
                "orientation/offset search + set-cover MILP. Red star: farthest uncovered point.",
            )
            for i, mode in enumerate(_MODES):
                c = art["covers"][mode]
                ax = fig.add_axes(_GRID4[i])
                _draw_region_doc(ax, art["region"])
                _draw_disks(ax, c["centers"], art["radius"])
                if not c["complete"] and c.get("witness") is not None:
                    ax.plot(*c["witness"], "*", color="tab:red", ms=9)
                ax.set_title(
                    f"{mode}: N = {c['count']}\ncoverage radius "
                    f"{c['coverage_radius'] / art['radius']:.3f} R_c",
                    fontsize=8,
                )
                ax.tick_params(labelsize=6)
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
        pages += table_pages(
            f"Cover modes comparison (R_c = {fmt(rec['result']['params']['radius'])} m)",
            [
                Column("region", 1.5),
                Column("convex", 0.6),
                Column("holes", 0.5),
                Column("area [m2]", 0.8),
                Column("n m", 0.5),
            ]
            + [Column(f"{m}\nN / r/R_c / uncov. [m2]", 1.7) for m in _MODES]
            + [Column("min MILP", 0.9)],
            rows,
            subtitle="Each mode cell: disk count N / exact coverage radius over R_c (<= 1 means "
            "complete) / uncovered area [m^2].",
            notes=[
                "certified and min are complete by the exact certificate on every region; the "
                "paper mode (Step 4: centres inside only) leaves boundary slivers uncovered, as "
                "the seed admits. 'opt': the last set-cover MILP was solved to optimality "
                "(minimum over the candidate set, not a global optimum)."
            ],
            fontsize=7.0,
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
        pages += table_pages(
            "Unit square: disks needed at the best-known radius r(n)",
            [
                Column("n", 0.4),
                Column("r(n)", 0.9),
                Column("source of r(n)", 2.2),
                Column("n m", 0.5),
            ]
            + [Column(m, 1.1) for m in _MODES]
            + [Column("min / n", 0.7), Column("min MILP optimal", 1.1)],
            rows,
            subtitle="The optimum covers the unit square with n disks of radius r(n) (method notes "
            "section 8, sourced rows only); our modes need this many disks of that radius.",
            notes=[
                "This shows how far the hexagonal pattern is from optimal on small regions; no "
                "optimality is claimed for our modes."
            ],
            fontsize=8.0,
        )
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
        fig = new_page(
            f"Patrol paths (R_c = {fmt(art['radius'])} m, complete mode)",
            "Spiral through the disk centres (Def. 1 corrected neighbours, Def. 2 boundary "
            "distance); dashed: jumps to the nearest unvisited centre; S = start, E = end.",
        )
        for i, name in enumerate(names):
            pth = art["paths"][name]
            ax = fig.add_axes(_GRID4[i])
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
            row = next(r for r in rec["result"]["rows"] if r["region"] == name)
            ax.set_title(
                f"{name}\nN = {row['complete']['centers']}, length "
                f"{row['complete']['length']:.0f} m",
                fontsize=8,
            )
            ax.tick_params(labelsize=6)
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
            Column("region", 1.6),
            Column("convex", 0.6),
            Column("holes", 0.5),
            Column("N", 0.5),
            Column("paper: visited", 1.0),
            Column("complete: jumps", 1.0),
            Column("jump length [m]", 1.0),
            Column("reverse legs", 0.9),
            Column("length [m]", 0.9),
            Column("(N-1) sqrt3 R_c [m]", 1.2),
            Column("length / bound", 1.0),
        ],
        rows,
        subtitle=f"Cover mode '{rec['result']['params']['cover']}', R_c = "
        f"{fmt(rec['result']['params']['radius'])} m.",
        notes=[
            "paper: the seed's greedy spiral stops at its first dead end (visited fraction). "
            "complete: jumps to the nearest unvisited centre through visited ones until every "
            "centre is visited."
        ],
        fontsize=8.0,
    )
    return pages
