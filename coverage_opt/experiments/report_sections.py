"""Report sections of the pipeline stages (density, cover, patrol, trajectory, solvers, dynamic).

Each builder takes a :class:`~coverage_opt.experiments.report.ReportContext` and returns the
section's pages (matplotlib figures), or ``None`` when the records it needs are absent. Builders
read recorded results only; drawing reuses the stages' ``coverage_opt.plotting`` functions.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from coverage_opt.experiments.pages import Column, fmt, new_page, table_pages

__all__ = ["STAGE_SECTIONS", "section_density", "section_cover", "section_patrol"]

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


# --------------------------------------------------------------------------------- trajectory
def _clearance_series(art: dict[str, Any]) -> np.ndarray | None:
    tr = art["trajectory"]
    obs = art.get("obstacles") or []
    if not obs:
        return None
    xy = np.column_stack([tr["x"], tr["y"]]).astype(float)
    r0 = float(art["robot_radius"])
    c = [
        np.hypot(*(xy - np.asarray(o["xy"], dtype=float)).T) - (r0 + float(o["radius"]))
        for o in obs
    ]
    return np.min(np.asarray(c), axis=0)


def section_trajectory(ctx: Any) -> list[Any] | None:
    """Legs among obstacles: executed path, obstacle motion, steering and inputs."""
    from matplotlib.patches import Circle

    recs = [r for r in ctx.kind("segment") if r.get("status") == "ok"]
    if not recs:
        return None
    pages: list[Any] = []
    by_scenario: dict[str, list[dict[str, Any]]] = {}
    for r in recs:
        by_scenario.setdefault(r.get("scenario_name") or "?", []).append(r)
    for name, group in by_scenario.items():
        fig = new_page(
            f"Trajectory among obstacles: {name}",
            "Guide-point path executed through model (12) (body disk r0 drawn every 1.5 s) and the "
            "obstacles' true motion (same instants, same colours); right: clearance "
            "|O - O_i| - (r0 + r_i), steering angle and inputs against time.",
        )
        ax = fig.add_axes((0.05, 0.10, 0.55, 0.75))
        sig = [fig.add_axes((0.67, 0.10 + 0.195 * k, 0.30, 0.15)) for k in range(4)]
        colors = ["tab:blue", "tab:green", "tab:purple", "tab:brown"]
        for j, rec in enumerate(group):
            art = ctx.artifact(rec)
            if art is None:
                continue
            tr = art["trajectory"]
            t = np.asarray(tr["t"], dtype=float)
            label = rec.get("solver") or rec["result"].get("solver") or "a6*"
            col = colors[j % len(colors)]
            ax.plot(
                tr["x"],
                tr["y"],
                "-",
                color=col,
                lw=1.3,
                label=f"{label}: {rec['result'].get('status')}",
            )
            stamps = np.arange(0.0, t[-1] + 1e-9, 1.5)
            idx = np.clip(np.searchsorted(t, stamps), 0, t.size - 1)
            cmap = __import__("matplotlib").colormaps["viridis"]
            if j == 0:
                for k, i in enumerate(idx):
                    shade = cmap(k / max(len(idx) - 1, 1))
                    for o in art["obstacles"]:
                        oxy = np.asarray(o["xy"], dtype=float)
                        ax.add_patch(
                            Circle(
                                tuple(oxy[i]), float(o["radius"]), fc=shade, ec="none", alpha=0.35
                            )
                        )
                    ax.add_patch(
                        Circle(
                            (tr["x"][i], tr["y"][i]),
                            float(art["robot_radius"]),
                            fill=False,
                            ec=shade,
                            lw=0.8,
                        )
                    )
                for o in art["obstacles"]:
                    oxy = np.asarray(o["xy"], dtype=float)
                    ax.plot(oxy[:, 0], oxy[:, 1], ":", color="0.4", lw=0.8)
            clr = _clearance_series(art)
            if clr is not None:
                sig[3].plot(t, clr, color=col, lw=0.9)
            sig[2].plot(t, tr["phi"], color=col, lw=0.9)
            sig[1].plot(t, tr["u1"], color=col, lw=0.9)
            sig[0].plot(t, tr["u2"], color=col, lw=0.9)
        ax.set_aspect("equal")
        ax.legend(fontsize=7, loc="best")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        for a, lab in zip(
            sig, ("u2 [rad/s]", "u1 [rad/s]", "phi [rad]", "clearance [m]"), strict=True
        ):
            a.set_ylabel(lab, fontsize=7)
            a.tick_params(labelsize=6)
            a.grid(True, lw=0.3)
        sig[3].axhline(0.0, color="k", lw=0.7)
        sig[0].set_xlabel("t [s]", fontsize=7)
        pages.append(fig)
    rows = []
    for r in recs:
        res = r["result"]
        ver = res.get("verification") or {}
        rows.append(
            [
                r.get("scenario_name"),
                r.get("solver") or "-",
                res.get("status"),
                fmt(res.get("a6")),
                fmt(res.get("objective")),
                fmt(res.get("min_clearance")),
                fmt(res.get("collision")),
                len(res.get("replans") or [])
                if isinstance(res.get("replans"), list)
                else fmt(res.get("replans")),
                len(res.get("fallbacks") or [])
                if isinstance(res.get("fallbacks"), list)
                else fmt(res.get("fallbacks")),
                fmt(ver.get("max_deviation")),
                fmt(ver.get("end_error")),
            ]
        )
    pages += table_pages(
        "Trajectory legs: summary",
        [
            Column("scenario", 1.4),
            Column("solver", 0.8),
            Column("status", 1.2),
            Column("a6", 1.0),
            Column("objective", 0.9),
            Column("min clear.\n[m]", 0.9),
            Column("collision", 0.7),
            Column("re-plans", 0.7),
            Column("fallbacks", 0.7),
            Column("max deviation\n[m]", 1.0),
            Column("end error\n[m]", 0.9),
        ],
        rows,
        notes=[
            "max deviation / end error: integrating model (12) under the computed inputs "
            "against the planned guide-point path (issue 5 verification)."
        ],
    )
    return pages


# --------------------------------------------------------------------------------- solvers
_SOLVER_COLORS = {"interval": "tab:blue", "ipopt": "tab:orange", "socp": "tab:green"}


def section_solvers(ctx: Any) -> list[Any] | None:
    """The three-solver comparison (issue 6 suite): summary table, per-kind table, plots."""
    recs = [r["result"] for r in ctx.kind("compare") if r.get("status") == "ok"]
    if not recs:
        return None
    from coverage_opt.experiments.comparison import summarize

    summary = summarize(recs)
    solvers = [row["solver"] for row in summary["solvers"]]
    pages: list[Any] = []
    rows = []
    for row in summary["solvers"]:
        rows.append(
            [
                row["solver"],
                row["scenarios"],
                f"{fmt(row['first_feasible_rate'], 3)} ({row['first_feasible']}/"
                f"{row['first_eligible']})",
                fmt(row["call_feasible_rate"], 3),
                fmt(row["cost_rel_best_mean"], 5),
                fmt(row["cost_rel_best_max"], 4),
                fmt(row["gap_median"], 2),
                fmt(row["gap_max"], 2),
                row["replans"],
                row["fallbacks"],
                row["unsafe_fallbacks"],
                row["collisions"],
                row["arrived"],
                fmt(row["min_clearance"], 3),
                fmt(row["solve_ms_median"], 3),
                fmt(row["solve_ms_p95"], 3),
                row["verifier_disagreements"],
            ]
        )
    pages += table_pages(
        f"Three solvers on one problem: summary ({summary['scenarios']} scenarios)",
        [
            Column("solver", 0.8),
            Column("scen.", 0.5),
            Column("1st plan\nfeasible", 1.2),
            Column("calls\nfeasible", 0.8),
            Column("cost/best\nmean", 0.9),
            Column("cost/best\nmax", 0.9),
            Column("SOCP gap\nmedian", 0.9),
            Column("SOCP gap\nmax", 0.8),
            Column("re-plans", 0.7),
            Column("fall-\nbacks", 0.6),
            Column("unsafe", 0.6),
            Column("colli-\nsions", 0.6),
            Column("arrived", 0.6),
            Column("min clear.\n[m]", 0.8),
            Column("solve ms\nmedian", 0.8),
            Column("solve ms\np95", 0.8),
            Column("verifier\ndisagr.", 0.7),
        ],
        rows,
        subtitle="Every case of the comparison suite driven through the re-planning loop with "
        "each solver (interval: the paper's closed form; ipopt: CasADi NLP; socp: "
        "cvxpy/Clarabel relaxation + restriction). Feasible = solver success confirmed "
        "by the independent verifier.",
        notes=[
            "1st plan feasible: over the scenarios whose first plan interval solved. cost / "
            "best: first-plan index over the best verified first plan of any solver on the "
            "same scenario. SOCP gap: (objective - lower bound) / max(1, |objective|) of "
            "every verified call with a bound. min clear.: smallest true clearance of the "
            "executed trajectories (negative = collision). verifier disagr.: solver "
            "reported success, verifier rejected (never driven)."
        ],
        fontsize=6.8,
    )
    kinds = sorted({r["kind"] for r in recs})
    krows = []
    for kind in kinds:
        cells: list[Any] = [kind, len({r["scenario"] for r in recs if r["kind"] == kind})]
        for sv in solvers:
            sel = [r for r in recs if r["kind"] == kind and r["solver"] == sv]
            ok = sum(1 for r in sel if r["first_verified"])
            arrived = sum(1 for r in sel if r["arrived"])
            coll = sum(1 for r in sel if r["collision"])
            fb = sum(r["n_fallbacks"] for r in sel)
            cells.append(f"{ok}/{len(sel)} | {arrived} | {coll} | {fb}")
        krows.append(cells)
    pages += table_pages(
        "Three solvers by scenario kind",
        [Column("kind", 1.2), Column("scen.", 0.5)]
        + [Column(f"{sv}: 1st ok | arrived | collisions | fallbacks", 2.2) for sv in solvers],
        krows,
        notes=[
            "blocked: an obstacle parked on the goal (no feasible a6 until it leaves, or ever); "
            "tight_steering: small max_steer with an obstacle on the leg."
        ],
        fontsize=7.5,
    )
    fig = new_page(
        "Three solvers: solve times, cost and gap",
        "Left: solve time of every planning call (build excluded); middle: first-plan "
        "index relative to the best solver per scenario; right: SOCP relaxation gap.",
    )
    ax_t = fig.add_axes((0.05, 0.12, 0.27, 0.70))
    ax_c = fig.add_axes((0.38, 0.12, 0.27, 0.70))
    ax_g = fig.add_axes((0.71, 0.12, 0.26, 0.70))
    best: dict[str, float] = {}
    for r in recs:
        if r["first_verified"] and r["first_objective"] is not None:
            best[r["scenario"]] = min(best.get(r["scenario"], math.inf), r["first_objective"])
    for sv in solvers:
        col = _SOLVER_COLORS.get(sv)
        times = np.sort(
            [
                c["solve_time_s"] * 1e3
                for r in recs
                if r["solver"] == sv
                for c in r["calls"]
                if c["solve_time_s"] is not None
            ]
        )
        if times.size:
            ax_t.plot(times, np.linspace(0, 1, times.size), color=col, label=sv)
        rel = np.sort(
            [
                r["first_objective"] / best[r["scenario"]]
                for r in recs
                if r["solver"] == sv
                and r["first_verified"]
                and r["scenario"] in best
                and best[r["scenario"]] > 0
            ]
        )
        if rel.size:
            ax_c.plot(rel, np.linspace(0, 1, rel.size), color=col, label=sv)
        gaps = np.sort(
            [
                (c["objective"] - c["lower_bound"]) / max(1.0, abs(c["objective"]))
                for r in recs
                if r["solver"] == sv
                for c in r["calls"]
                if c["objective"] is not None and c["lower_bound"] is not None and c["verified"]
            ]
        )
        if gaps.size and sv != "interval":
            ax_g.plot(np.maximum(gaps, 1e-12), np.linspace(0, 1, gaps.size), color=col, label=sv)
    ax_t.set_xscale("log")
    ax_t.set_xlabel("solve time per call [ms]")
    ax_t.set_ylabel("fraction of calls")
    ax_c.set_xlabel("first-plan index / best")
    ax_c.set_ylabel("fraction of scenarios")
    ax_g.set_xscale("log")
    ax_g.set_xlabel("relative gap (objective - lower bound)")
    ax_g.set_ylabel("fraction of calls")
    for ax in (ax_t, ax_c, ax_g):
        ax.grid(True, lw=0.3)
        ax.legend(fontsize=8)
    pages.append(fig)
    return pages


# --------------------------------------------------------------------------------- dynamic
def _pct(v: Any) -> str:
    return "-" if v is None else f"{100 * float(v):.2f}"


def section_dynamic(ctx: Any) -> list[Any] | None:
    """Dynamic patrol runs: snapshots, coverage over time, clearance over time, metrics."""
    from coverage_opt.plotting.simulate import (
        draw_clearance_curve,
        draw_coverage_curve,
        draw_snapshot,
    )

    recs = [r for r in ctx.kind("simulate") if r.get("status") == "ok"]
    if not recs:
        return None
    pages: list[Any] = []
    shown: set[str] = set()
    for rec in recs:  # one page of snapshots per scenario (its first recorded run)
        name = rec.get("scenario_name") or "?"
        if name in shown:
            continue
        doc = ctx.artifact(rec)
        if doc is None:
            continue
        shown.add(name)
        m = rec["result"]
        fig = new_page(
            f"Dynamic patrol: {name} (solver {m['solver']}, seed {m['seed']})",
            f"{m['obstacles']} obstacles, sensing radius "
            f"{fmt(doc.get('sensing_radius')) if doc.get('sensing_radius') else 'unlimited'} m; "
            f"{m['collisions']} collisions, min clearance {fmt(m['min_clearance'])} m, final "
            f"coverage {_pct(m['final_coverage'])} %, real-time factor "
            f"{fmt(m['real_time_factor'])}. Green: covered so far; red: sensed obstacles; grey "
            "outline: unsensed; dashed circle: sensing radius.",
        )
        t_end = float(doc["trajectory"]["t"][-1])
        times = [0.0, t_end / 3.0, 2.0 * t_end / 3.0, t_end]
        for i, t in enumerate(times):
            ax = fig.add_axes((0.04 + 0.24 * i, 0.44, 0.21, 0.40))
            draw_snapshot(ax, doc, t)
            ax.tick_params(labelsize=6)
        ax_c = fig.add_axes((0.06, 0.07, 0.40, 0.27))
        draw_coverage_curve(ax_c, doc)
        ax_c.set_title("covered fraction of the region (dotted: exact time to 100 %)", fontsize=8)
        ax_k = fig.add_axes((0.56, 0.07, 0.40, 0.27))
        draw_clearance_curve(ax_k, doc, clip=5.0)
        ax_k.set_title(
            "clearance to the nearest obstacle (true constraint (2), clipped at 5 m)", fontsize=8
        )
        pages.append(fig)
    if len(recs) > 1:
        fig = new_page(
            "Dynamic patrol: all runs",
            "Covered fraction against time and clearance against time, every recorded "
            "run (one colour per run).",
        )
        ax_c = fig.add_axes((0.06, 0.15, 0.40, 0.68))
        ax_k = fig.add_axes((0.56, 0.15, 0.40, 0.68))
        for rec in recs:
            doc = ctx.artifact(rec)
            if doc is None:
                continue
            label = f"{rec.get('scenario_name')} {rec['result']['solver']} s{rec['result']['seed']}"
            draw_coverage_curve(ax_c, doc, label=label)
            draw_clearance_curve(ax_k, doc, label=label, clip=5.0)
        ax_c.legend(fontsize=6)
        ax_k.set_ylim(bottom=min(-0.2, ax_k.get_ylim()[0]))
        pages.append(fig)
    rows = []
    for rec in recs:
        m = rec["result"]
        rows.append(
            [
                rec.get("scenario_name"),
                m["solver"],
                m["seed"],
                m["obstacles"],
                m["collisions"],
                fmt(m["min_clearance"], 3),
                _pct(m["final_coverage"]),
                "yes" if m["coverage_complete"] else "no",
                fmt(m["time_to_full_coverage"], 4),
                f"{m['duration_s']:.1f}",
                f"{m['path_length']:.1f}",
                f"{m['visited']}/{m['waypoints']}",
                m["skipped"],
                m["replans"],
                f"{m['planning_time_s']:.2f}",
                fmt(m["replan_time_median_s"], 2),
                fmt(m["replan_time_p95_s"], 2),
                fmt(m["real_time_factor"], 3),
                f"{m['fallbacks']} ({m.get('unsafe_fallbacks', '-')})",
            ]
        )
    pages += table_pages(
        "Dynamic patrol: metrics",
        [
            Column("scenario", 1.3),
            Column("solver", 0.7),
            Column("seed", 0.4),
            Column("obst.", 0.45),
            Column("coll.", 0.45),
            Column("min clr [m]", 0.75),
            Column("coverage [%]", 0.8),
            Column("complete", 0.65),
            Column("t 100% [s]", 0.75),
            Column("duration [s]", 0.8),
            Column("path [m]", 0.7),
            Column("visited", 0.65),
            Column("skip", 0.4),
            Column("re-plans", 0.6),
            Column("plan time [s]", 0.8),
            Column("median [s]", 0.7),
            Column("p95 [s]", 0.6),
            Column("RTF", 0.55),
            Column("fallb.\n(unsafe)", 0.6),
        ],
        rows,
        subtitle="Collisions: intervals where the true constraint (2) |O - O_i| >= r0 + r_i fails "
        "on the guide point (closest approach between samples). Coverage: shapely "
        "buffers of the executed path (eq. (1) corrected); complete / t 100 %: exact "
        "coverage radius of the region by the path samples <= R_c (certificate).",
        notes=[
            "RTF (real-time factor) = total planning time (problem build + solve, every "
            "re-plan) / simulated time: below 1 the planner needs less compute than the time "
            "it plans for. median / p95: per re-plan. Fallbacks: re-plans with no feasible "
            "a6 handled by the re-planning loop's fallback (unsafe: driven or held without a "
            "verified safe plan); skip: waypoints never reached.",
            _collision_note(recs),
        ],
        fontsize=6.5,
    )
    return pages


def _collision_note(recs: list[dict[str, Any]]) -> str:
    """What the recorded runs say about collisions and unsafe fallbacks."""
    hit = [r["result"] for r in recs if r["result"]["collisions"]]
    if not hit:
        return f"No collision in the {len(recs)} recorded runs."
    unsafe = sum(1 for m in hit if m.get("unsafe_fallbacks"))
    return (
        f"{len(hit)} of the {len(recs)} runs had collisions; {unsafe} of those {len(hit)} also "
        "had unsafe fallbacks (the loop found no verified plan and holding was not safe)."
    )
def section_bench(ctx: Any) -> list[Any] | None:
    """Benchmarks (issue 8) from the newest ``coverage-opt bench`` result, if there is one."""
    from coverage_opt.bench.report import section_bench as build

    return build(ctx)


STAGE_SECTIONS: list[tuple[str, str, Any]] = [
    ("density", "Theorem 1: density and the finite-size gap", section_density),
    ("cover", "Cover modes: paper, certified, min", section_cover),
    ("patrol", "Patrol path through the disk centres", section_patrol),
    ("trajectory", "Trajectories among moving obstacles", section_trajectory),
    ("solvers", "Three a6 solvers: comparison", section_solvers),
    ("dynamic", "Dynamic patrol in an uncertain world", section_dynamic),
    ("bench", "Benchmarks: scaling, solver ratios, distance to the limits", section_bench),
]
"""``(key, title, builder)`` in report order."""
