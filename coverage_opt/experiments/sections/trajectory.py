"""Report sections of the trajectory stage: legs among moving obstacles, the three a6 solvers.

Each builder takes a :class:`~coverage_opt.experiments.report.ReportContext` and returns the
section's pages (matplotlib figures), or ``None`` when the records it needs (kinds ``segment``,
``compare``) are absent.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from coverage_opt.experiments.pages import Column, fmt, new_page, table_pages

__all__ = ["section_trajectory", "section_solvers"]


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
