"""Report sections of the trajectory stage: legs among moving obstacles, the three a6 solvers.

Each builder takes a :class:`~coverage_opt.experiments.report.ReportContext` and returns the
section's pages (matplotlib figures), or ``None`` when the records it needs (kinds ``segment``,
``compare``) are absent.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from coverage_opt.experiments.pages import (
    Column,
    Table,
    figure_page,
    flow_pages,
    fmt,
    table_pages,
    word,
)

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


_STYLES = (
    {"ls": "-", "lw": 2.4, "marker": None, "alpha": 0.55},
    {"ls": "--", "lw": 1.3, "marker": "o", "alpha": 1.0},
    {"ls": ":", "lw": 1.5, "marker": "s", "alpha": 1.0},
    {"ls": "-.", "lw": 1.2, "marker": "^", "alpha": 1.0},
)
"""Line style per solver of one leg: each stays visible where the curves coincide (a wide pale
solid line under dashed and dotted ones with sparse markers)."""


def coincidence(paths: dict[str, np.ndarray]) -> list[tuple[str, str, float]]:
    """Pairs of paths ``(n, 2)`` that coincide: ``(a, b, max distance [m])`` below 1 cm.

    Paths are compared on their common prefix of samples (the runs share the time grid ``dt``).
    """
    names = list(paths)
    out = []
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            pa, pb = paths[a], paths[b]
            n = min(len(pa), len(pb))
            if n == 0 or abs(len(pa) - len(pb)) > max(2, 0.01 * n):
                continue
            d = float(np.max(np.hypot(*(pa[:n] - pb[:n]).T)))
            if d < 0.01:
                out.append((a, b, d))
    return out


def _u2_note(arts: dict[str, dict[str, Any]], ts: float | None) -> str:
    """Where the steering rate peaks, measured from the executed trajectories."""
    parts = []
    for name, art in arts.items():
        tr = art["trajectory"]
        t = np.asarray(tr["t"], dtype=float)
        u2 = np.abs(np.asarray(tr["u2"], dtype=float))
        if not u2.size:
            continue
        k = int(np.argmax(u2))
        last = ts is not None and t[-1] - t[k] <= ts + 1e-9
        parts.append(
            f"{name} {u2[k]:.3g} rad/s at t = {t[k]:.2f} s"
            + (" (last sampling period)" if last else "")
        )
    return "peak |u2|: " + "; ".join(parts) if parts else ""


def section_trajectory(ctx: Any) -> list[Any] | None:
    """Legs among obstacles: executed path, obstacle motion, clearance, steering and inputs."""
    from matplotlib.patches import Circle

    from coverage_opt.plotting.solvers import SOLVER_COLORS

    recs = [r for r in ctx.kind("segment") if r.get("status") == "ok"]
    if not recs:
        return None
    pages: list[Any] = []
    by_scenario: dict[str, list[dict[str, Any]]] = {}
    for r in recs:
        by_scenario.setdefault(r.get("scenario_name") or "?", []).append(r)
    for name, group in by_scenario.items():
        arts: dict[str, dict[str, Any]] = {}
        statuses: dict[str, str] = {}
        for rec in group:
            art = ctx.artifact(rec)
            if art is None:
                continue
            label = rec.get("solver") or rec["result"].get("solver") or "a6*"
            arts[label] = art
            statuses[label] = word(rec["result"].get("status"))
        if not arts:
            continue
        robot = (group[0].get("scenario") or {}).get("robot") or {}
        planner = (group[0].get("scenario") or {}).get("planner") or {}
        max_steer = robot.get("max_steer", 0.7)
        max_rate = robot.get("max_steer_rate")
        ts = planner.get("sample_period", 0.5)
        paths = {
            k: np.column_stack([a["trajectory"]["x"], a["trajectory"]["y"]]).astype(float)
            for k, a in arts.items()
        }
        same = coincidence(paths)
        same_text = (
            "; ".join(f"{a} and {b} coincide (max distance {d:.1g} m)" for a, b, d in same)
            + ": drawn wide-solid / dashed / dotted so each stays visible. "
            if same
            else "The solvers' paths differ by more than 1 cm. "
        )
        rate_text = (
            f"Red dashed lines: +-max_steer = {fmt(max_steer)} rad and +-max_steer_rate = "
            f"{fmt(max_rate)} rad/s"
            if max_rate is not None
            else f"Red dashed lines: +-max_steer = {fmt(max_steer)} rad; this scenario sets no "
            "steering-rate limit (robot.max_steer_rate), so u2 is not bounded and "
            + _u2_note(arts, ts)
            + ", where the re-planned leg must bring phi back to 0 at the goal"
        )
        fig = figure_page(
            f"Trajectory among obstacles: {name}",
            same_text + rate_text + ".",
            "Guide-point path executed through model (12), body disk r0 every 1.5 s, and the "
            "obstacles' true motion at the same instants (same shade); below: clearance "
            "|O - O_i| - (r0 + r_i), steering angle phi and the inputs u1, u2 against time. "
            "Solvers: " + ", ".join(f"{k} ({v})" for k, v in statuses.items()) + ".",
        )
        gs = fig.add_gridspec(2, 4, height_ratios=(1.35, 1.0))
        ax = fig.add_subplot(gs[0, :])
        sig = [fig.add_subplot(gs[1, k]) for k in range(4)]
        cmap = __import__("matplotlib").colormaps["viridis"]
        for j, (label, art) in enumerate(arts.items()):
            tr = art["trajectory"]
            t = np.asarray(tr["t"], dtype=float)
            col = SOLVER_COLORS.get(label, f"C{j}")
            st = _STYLES[j % len(_STYLES)]
            every = max(len(t) // 12, 1)
            kw = dict(color=col, ls=st["ls"], lw=st["lw"], alpha=st["alpha"],
                      marker=st["marker"], ms=3.5, markevery=(j * every // 3, every))
            ax.plot(tr["x"], tr["y"], label=f"{label}: {statuses[label]}", **kw)
            if j == 0:
                stamps = np.arange(0.0, t[-1] + 1e-9, 1.5)
                idx = np.clip(np.searchsorted(t, stamps), 0, t.size - 1)
                for k, i in enumerate(idx):
                    shade = cmap(k / max(len(idx) - 1, 1))
                    for o in art["obstacles"]:
                        oxy = np.asarray(o["xy"], dtype=float)
                        ax.add_patch(
                            Circle(tuple(oxy[i]), float(o["radius"]), fc=shade, ec="none",
                                   alpha=0.35)
                        )
                    ax.add_patch(
                        Circle((tr["x"][i], tr["y"][i]), float(art["robot_radius"]),
                               fill=False, ec=shade, lw=0.8)
                    )
                for o in art["obstacles"]:
                    oxy = np.asarray(o["xy"], dtype=float)
                    ax.plot(oxy[:, 0], oxy[:, 1], ":", color="0.4", lw=0.8)
            clr = _clearance_series(art)
            if clr is not None:
                sig[0].plot(t, clr, **kw)
            sig[1].plot(t, tr["phi"], **kw)
            sig[2].plot(t, tr["u1"], **kw)
            sig[3].plot(t, tr["u2"], **kw)
        ax.set_aspect("equal", adjustable="datalim")
        ax.legend(fontsize=8, loc="best")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title("executed guide-point paths and obstacle motion", fontsize=9)
        for a, lab, title in zip(
            sig,
            ("clearance [m]", "phi [rad]", "u1 [rad/s]", "u2 [rad/s]"),
            ("clearance to the nearest obstacle", "steering angle", "driving input",
             "steering rate"),
            strict=True,
        ):
            a.set_ylabel(lab, fontsize=8)
            a.set_xlabel("t [s]", fontsize=8)
            a.set_title(title, fontsize=8)
            a.tick_params(labelsize=7)
            a.grid(True, lw=0.3)
        sig[0].axhline(0.0, color="r", ls="--", lw=0.8)
        for sign in (1.0, -1.0):
            sig[1].axhline(sign * max_steer, color="r", ls="--", lw=0.8)
            if max_rate is not None:
                sig[3].axhline(sign * max_rate, color="r", ls="--", lw=0.8)
        pages.append(fig)
    rows = []
    for r in recs:
        res = r["result"]
        ver = res.get("verification") or {}
        fbs = res.get("fallbacks")
        kinds: dict[str, int] = {}
        for f in fbs if isinstance(fbs, list) else []:
            kinds[word(f.get("kind"))] = kinds.get(word(f.get("kind")), 0) + 1
        rows.append(
            [
                r.get("scenario_name"),
                r.get("solver") or "–",
                word(res.get("status")),
                fmt(res.get("a6")),
                fmt(res.get("objective")),
                fmt(res.get("min_clearance"), 3),
                fmt(res.get("collision")),
                len(res.get("replans") or [])
                if isinstance(res.get("replans"), list)
                else fmt(res.get("replans")),
                ", ".join(f"{v} {k}" for k, v in sorted(kinds.items())) or "0",
                fmt(ver.get("max_abs_phi"), 3),
                fmt(ver.get("max_abs_u2"), 3),
                fmt(ver.get("max_deviation"), 2),
                fmt(ver.get("end_error"), 2),
            ]
        )
    pages += table_pages(
        "Trajectory legs: summary",
        [
            Column("scenario", key=True),
            Column("solver", key=True),
            Column("status"),
            Column("a6\n[1/m^5]", align="right"),
            Column("objective", align="right"),
            Column("min clear.\n[m]", align="right"),
            Column("collision"),
            Column("re-plans", align="right"),
            Column("fallbacks", wrap=24),
            Column("max |phi|\n[rad]", align="right"),
            Column("max |u2|\n[rad/s]", align="right"),
            Column("max deviation\n[m]", align="right"),
            Column("end error\n[m]", align="right"),
        ],
        rows,
        notes=[
            "status: the final plan's solver status (fallback: the re-planning loop used one of "
            "its documented fallbacks, listed by kind). max deviation / end error: model (12) "
            "integrated under the computed inputs against the planned guide-point path (the "
            "independent check of the legs). max |phi|, max |u2|: over the executed trajectory."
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
    summary_table = Table(
        [
            Column("solver", 0.8, key=True),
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
        heading=f"Summary over {summary['scenarios']} scenarios",
        notes=[
            "1st plan feasible: over the scenarios whose first plan interval solved. cost / "
            "best: first-plan index over the best verified first plan of any solver on the "
            "same scenario. SOCP gap: (objective - lower bound) / max(1, |objective|) of "
            "every verified call with a bound. min clear.: smallest true clearance of the "
            "executed trajectories (negative = collision). verifier disagr.: solver "
            "reported success, verifier rejected (never driven)."
        ],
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
    kind_table = Table(
        [Column("kind", key=True), Column("scen.", align="right")]
        + [Column(f"{sv}\n1st ok | arrived | coll. | fallb.") for sv in solvers],
        krows,
        heading="By scenario kind",
        notes=[
            "1st ok: first plan verified / runs; arrived: runs that reached the goal; coll.: "
            "runs with a collision; fallb.: fallbacks used. blocked: an obstacle parked on the "
            "goal (no feasible a6 until it leaves, or ever); tight_steering: small max_steer "
            "with an obstacle on the leg."
        ],
    )
    pages += flow_pages(
        "Three solvers on one problem",
        [summary_table, kind_table],
        subtitle="Every case of the comparison suite driven through the re-planning loop with "
        "each solver (interval: the paper's closed form; ipopt: CasADi NLP; socp: "
        "cvxpy/Clarabel relaxation + restriction). Feasible = solver success confirmed "
        "by the independent verifier.",
    )
    best: dict[str, float] = {}
    for r in recs:
        if r["first_verified"] and r["first_objective"] is not None:
            best[r["scenario"]] = min(best.get(r["scenario"], math.inf), r["first_objective"])
    scen = sorted(best)
    floor = 1e-12
    excess: dict[str, list[tuple[int, float]]] = {}
    for sv in solvers:
        excess[sv] = [
            (scen.index(r["scenario"]), r["first_objective"] / best[r["scenario"]] - 1.0)
            for r in recs
            if r["solver"] == sv
            and r["first_verified"]
            and r["scenario"] in best
            and best[r["scenario"]] > 0
        ]
    worst = {sv: max((e for _, e in v), default=None) for sv, v in excess.items()}
    medians = {}
    bounded = []
    for sv in solvers:
        solve_ms = [
            c["solve_time_s"] * 1e3
            for r in recs
            if r["solver"] == sv
            for c in r["calls"]
            if c["solve_time_s"] is not None
        ]
        medians[sv] = float(np.median(solve_ms)) if solve_ms else None
        if sv != "interval" and any(
            c["lower_bound"] is not None for r in recs if r["solver"] == sv for c in r["calls"]
        ):
            bounded.append(sv)
    fig = figure_page(
        "Three solvers: solve times, cost and gap",
        "Median solve time per call: "
        + ", ".join(f"{sv} {fmt(medians[sv], 3)} ms" for sv in solvers)
        + "; the first plans' index is within "
        + ", ".join(f"{fmt(worst[sv], 2)} ({sv})" for sv in solvers if worst[sv] is not None)
        + " of the best solver's (relative excess; exact ties are drawn at 1e-12); the gap is "
        "drawn for "
        + (", ".join(bounded) if bounded else "no solver")
        + " (interval's bound is its exact objective, ipopt reports none).",
        "Left: solve time of every planning call (build excluded); middle: first-plan index "
        "relative to the best verified first plan of any solver, per scenario; right: SOCP "
        "relaxation gap of every verified call.",
    )
    ax_t, ax_c, ax_g = fig.subplots(1, 3)
    for j, sv in enumerate(solvers):
        col = _SOLVER_COLORS.get(sv)
        st = _STYLES[j % len(_STYLES)]
        cdf = np.sort(
            [
                c["solve_time_s"] * 1e3
                for r in recs
                if r["solver"] == sv
                for c in r["calls"]
                if c["solve_time_s"] is not None
            ]
        )
        if cdf.size:
            ax_t.plot(cdf, np.linspace(0, 1, cdf.size), color=col, ls=st["ls"], label=sv)
        pts = excess[sv]
        if pts:
            ax_c.scatter(
                [k + 1 + (j - 1) * 0.18 for k, _ in pts],
                [max(e, floor) for _, e in pts],
                s=22,
                marker="osD^"[j % 4],
                facecolors="none" if j else col,
                edgecolors=col,
                label=sv,
            )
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
            ax_g.plot(np.maximum(gaps, floor), np.linspace(0, 1, gaps.size), color=col, label=sv)
    ax_t.set_xscale("log")
    ax_t.set_xlabel("solve time per call [ms]")
    ax_t.set_ylabel("fraction of calls [-]")
    ax_t.set_title("solve time (CDF)", fontsize=9)
    ax_c.set_yscale("log")
    from matplotlib.ticker import MaxNLocator

    ax_c.xaxis.set_major_locator(MaxNLocator(nbins=10, integer=True))  # scenarios 1..N
    ax_c.set_xlabel("scenario (number) [-]")
    ax_c.set_ylabel("first-plan index / best - 1 [-]")
    ax_c.set_title("cost above the best solver", fontsize=9)
    ax_g.set_xscale("log")
    ax_g.set_xlabel("relative gap (objective - lower bound) [-]")
    ax_g.set_ylabel("fraction of calls [-]")
    ax_g.set_title("SOCP relaxation gap (CDF)", fontsize=9)
    for ax in (ax_t, ax_c, ax_g):
        ax.grid(True, lw=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
        ax.xaxis.set_minor_formatter(__import__("matplotlib").ticker.NullFormatter())
    pages.append(fig)
    return pages
