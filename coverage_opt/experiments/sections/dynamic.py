"""Report section of the closed loop: dynamic patrol runs (snapshots, coverage, clearance).

:func:`section_dynamic` takes a :class:`~coverage_opt.experiments.report.ReportContext` and
returns the section's pages (matplotlib figures), or ``None`` when no ``simulate`` record is
present.
"""

from __future__ import annotations

from typing import Any

from coverage_opt.experiments.pages import Column, fmt, new_page, table_pages

__all__ = ["section_dynamic"]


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
