"""Report section of the closed loop: dynamic patrol runs (snapshots, coverage, clearance).

:func:`section_dynamic` takes a :class:`~coverage_opt.experiments.report.ReportContext` and
returns the section's pages (matplotlib figures), or ``None`` when no ``simulate`` record is
present.

The metrics table is declarative: :data:`METRIC_COLUMNS` lists one :class:`MetricColumn` per
column, each reading the record's metrics dict (``record["result"]``, the ``metrics`` of
:func:`coverage_opt.sim.simulation.simulate`). A key missing from a record shows as "–"; a
column whose keys no record has is left out of the table and named under it. Adding a metric
to the report is one line in :data:`METRIC_COLUMNS` (or in :data:`DRIVABLE_PATROL_COLUMNS`,
the list kept for the metrics of the drivable-patrol and lane-patrol issues).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from coverage_opt.experiments.pages import (
    Column,
    Table,
    figure_page,
    flow_pages,
    fmt,
    word,
)

__all__ = [
    "MetricColumn",
    "METRIC_COLUMNS",
    "DRIVABLE_PATROL_COLUMNS",
    "metrics_table",
    "section_dynamic",
]


# --------------------------------------------------------------------------------- columns
def _num(digits: int = 3) -> Callable[[Any], str]:
    return lambda v: fmt(float(v), digits) if isinstance(v, int | float) else fmt(v)


def _pct(v: Any) -> str:
    return "–" if v is None else f"{100 * float(v):.2f}"


def _fixed(digits: int) -> Callable[[Any], str]:
    return lambda v: "–" if v is None else f"{float(v):.{digits}f}"


def _counts(v: Any) -> str:
    if isinstance(v, Mapping):
        return ", ".join(f"{n} {word(k)}" for k, n in sorted(v.items())) or "0"
    return fmt(v)


@dataclass(frozen=True, slots=True)
class MetricColumn:
    """One column of the dynamic-patrol metrics table.

    Attributes
    ----------
    header : str
        Column header with its unit (``\\n`` for a line break).
    keys : tuple of str
        Metric keys read from the record's metrics dict, in order; the cell is
        ``show(*values)``. A record missing any of them shows "–".
    show : callable
        Formats the values (one argument per key).
    align : str
        ``"left"`` or ``"right"``.
    wrap : int
        Wrap width of the cells [characters] (0: never).
    """

    header: str
    keys: tuple[str, ...]
    show: Callable[..., str] = fmt
    align: str = "right"
    wrap: int = 0

    def cell(self, metrics: Mapping[str, Any]) -> str:
        """The formatted cell of one record (``"–"`` when a key is missing or ``None``)."""
        if any(metrics.get(k) is None for k in self.keys):
            return "–"
        return self.show(*(metrics[k] for k in self.keys))


def _ratio(a: Any, b: Any) -> str:
    return "–" if not b else f"{float(a) / float(b):.2f}"


def _infeasible(statuses: Any) -> str:
    """Share of re-plans whose status is not a verified plan (``optimal`` / ``feasible``) [%]."""
    if not isinstance(statuses, Mapping) or not statuses:
        return "–"
    total = sum(int(n) for n in statuses.values())
    ok = sum(int(n) for k, n in statuses.items() if word(k) in ("optimal", "feasible"))
    return f"{100 * (total - ok) / total:.1f}"


def _against(value: Any, limit: Any) -> str:
    """``value / limit`` as ``0.62 / 0.70``."""
    return f"{float(value):.3g} / {float(limit):.3g}"


METRIC_COLUMNS: list[MetricColumn] = [
    MetricColumn("scenario", ("name",), str, align="left"),
    MetricColumn("solver", ("solver",), str, align="left"),
    MetricColumn("R_c\n[m]", ("coverage_radius",), _num(3)),
    MetricColumn("seed", ("seed",)),
    MetricColumn("obst.", ("obstacles",)),
    MetricColumn("coll.", ("collisions",)),
    MetricColumn("min clear.\n[m]", ("min_clearance",), _num(3)),
    MetricColumn("coverage\n[%]", ("final_coverage",), _pct),
    MetricColumn("complete", ("coverage_complete",), fmt, align="left"),
    MetricColumn("t 100 %\n[s]", ("time_to_full_coverage",), _fixed(1)),
    MetricColumn("duration\n[s]", ("duration_s",), _fixed(1)),
    MetricColumn("planned\n[m]", ("patrol_length",), _fixed(1)),
    MetricColumn("executed\n[m]", ("path_length",), _fixed(1)),
    MetricColumn("executed /\nplanned", ("path_length", "patrol_length"), _ratio),
    MetricColumn("visited", ("visited", "waypoints"), lambda v, w: f"{v}/{w}"),
    MetricColumn("skip", ("skipped",)),
    MetricColumn("re-plans", ("replans",)),
    MetricColumn("plan time\n[s]", ("planning_time_s",), _fixed(2)),
    MetricColumn("re-plan\nmedian [ms]", ("replan_time_median_s",), lambda v: f"{1e3 * v:.2g}"),
    MetricColumn("re-plan\np95 [ms]", ("replan_time_p95_s",), lambda v: f"{1e3 * v:.2g}"),
    MetricColumn("RTF", ("real_time_factor",), _num(2)),
    MetricColumn("infeasible\nre-plans [%]", ("statuses",), lambda st: _infeasible(st)),
    MetricColumn("fallbacks\n(unsafe)", ("fallbacks", "unsafe_fallbacks"),
                 lambda f, u: f"{f} ({u})"),
    MetricColumn("fallback kinds", ("fallback_kinds",), _counts, align="left", wrap=22),
    MetricColumn("re-plan statuses", ("statuses",), _counts, align="left", wrap=22),
]
"""The metrics table's columns (metrics that :func:`~coverage_opt.sim.simulation.simulate`
records today)."""

DRIVABLE_PATROL_COLUMNS: list[MetricColumn] = [
    MetricColumn("states", ("waypoint_states",), str, align="left"),
    MetricColumn("executed /\nplanned legs", ("path_length", "planned_arc_length"), _ratio),
    MetricColumn("Dubins ref.\n[m]", ("dubins_length",), _fixed(1)),
    MetricColumn("executed /\nDubins ref.", ("path_length", "dubins_length"), _ratio),
    MetricColumn("peak |phi| /\nmax_steer [rad]", ("peak_steer", "max_steer"), _against),
    MetricColumn("peak |u2| /\nmax rate [rad/s]", ("peak_steer_rate", "max_steer_rate"),
                 _against),
    MetricColumn("holds", ("holds",)),
    MetricColumn("hold time\n[s]", ("hold_time_s",), _fixed(1)),
    MetricColumn("max outside\nregion [m]", ("max_outside",), _num(3)),
    MetricColumn("sweep-up\ntargets", ("sweep_up_targets",)),
]
"""Columns of the drivable-patrol metrics (issue 13: the keys of
:func:`coverage_opt.sim.metrics.drive_metrics`), one line each: they appear as soon as the
records carry their keys (records of older runs lack them; the table then names them under it
as not measured). The steering and rate peaks are shown against the vehicle's limits."""


_KEY_METRICS = ("name", "solver", "coverage_radius", "seed")
"""Metrics that identify a run: repeated in every column group of a split table."""


def metrics_table(
    records: Sequence[Mapping[str, Any]],
    columns: Sequence[MetricColumn] | None = None,
) -> tuple[list[Column], list[list[str]], list[str]]:
    """Header, rows and the columns left out (no record has their keys) of the metrics table.

    Parameters
    ----------
    records : sequence of dict
        The metrics dicts (``record["result"]``) of ``simulate`` runs.
    columns : sequence of MetricColumn, optional
        Default :data:`METRIC_COLUMNS` + :data:`DRIVABLE_PATROL_COLUMNS`.
    """
    cols = list(columns) if columns is not None else METRIC_COLUMNS + DRIVABLE_PATROL_COLUMNS
    shown = [c for c in cols if any(all(k in m for k in c.keys) for m in records)]
    missing = [c.header.replace("\n", " ") for c in cols if c not in shown]
    header = [
        Column(c.header, align=c.align, wrap=c.wrap, key=c.keys[0] in _KEY_METRICS)
        for c in shown
    ]
    rows = [[c.cell(m) for c in shown] for m in records]
    return header, rows, missing


# --------------------------------------------------------------------------------- figures
def run_styles(labels: Sequence[str]) -> dict[str, dict[str, Any]]:
    """A distinct style per run label: up to 10 qualitative colours, beyond that a colormap.

    Never a repeating colour cycle: with more than 10 runs the colours are sampled from
    ``viridis`` (one shade per run, in order).
    """
    import matplotlib

    n = len(labels)
    if n <= 10:
        colors = [matplotlib.colormaps["tab10"](k) for k in range(n)]
    else:
        colors = [matplotlib.colormaps["viridis"](k / (n - 1)) for k in range(n)]
    styles = ("-", "--", ":", "-.")
    return {lab: {"color": colors[k], "ls": styles[k % 4]} for k, lab in enumerate(labels)}


def _snapshot_page(ctx: Any, rec: dict[str, Any], doc: dict[str, Any]) -> Any:
    from coverage_opt.plotting.simulate import draw_snapshot, snapshot_limits

    m = rec["result"]
    name = rec.get("scenario_name") or "?"
    t_end = float(doc["trajectory"]["t"][-1])
    times = [0.0, t_end / 3.0, 2.0 * t_end / 3.0, t_end]
    limits = snapshot_limits(doc, times)
    sensing = doc.get("sensing_radius")
    fig = figure_page(
        f"Dynamic patrol: {name} (solver {m['solver']}, seed {m['seed']})",
        f"The covered area (green) grows from {100 * _coverage_at(doc, 0.0):.0f} % to "
        f"{100 * float(m['final_coverage']):.1f} % over {float(m['duration_s']):.0f} s "
        f"({'certified complete' if m.get('coverage_complete') else 'not certified complete'}"
        + (f"), with {m['collisions']} collisions and a smallest clearance of "
           f"{fmt(m['min_clearance'], 3)} m to the {m['obstacles']} moving obstacles."
           if m.get("obstacles") else "), in free space (no obstacles)."),
        f"Sensing radius {fmt(sensing) + ' m' if sensing else 'unlimited'} (dashed circle); "
        "red filled disks with a cross: sensed obstacles; grey outlines: unsensed; blue: the "
        "executed guide-point path and the robot's body disk; dots: disk centres.",
    )
    for ax, t in zip(fig.subplots(2, 2).ravel(), times, strict=True):
        draw_snapshot(ax, doc, t, limits=limits)
        ax.tick_params(labelsize=7)
        ax.xaxis.label.set_fontsize(8)
        ax.yaxis.label.set_fontsize(8)
        ax.title.set_fontsize(8)
    return fig


def _coverage_at(doc: dict[str, Any], t: float) -> float:
    ct = np.asarray(doc["coverage"]["t"], dtype=float)
    cf = np.asarray(doc["coverage"]["fraction"], dtype=float)
    if not cf.size:
        return 0.0
    k = max(int(np.searchsorted(ct, t, side="right")) - 1, 0)
    return float(cf[k])


def _curves_page(ctx: Any, recs: list[dict[str, Any]], clip: float = 3.0) -> Any | None:
    """Coverage and clearance against time: one row per scenario, runs as distinct styles."""
    from coverage_opt.plotting.simulate import draw_clearance_curve, draw_coverage_curve

    scenarios: dict[str, list[tuple[dict[str, Any], dict[str, Any]]]] = {}
    for rec in recs:
        doc = ctx.artifact(rec)
        if doc is not None:
            scenarios.setdefault(rec.get("scenario_name") or "?", []).append((rec, doc))
    if not scenarios:
        return None
    lows = [float(r["result"]["min_clearance"]) for r in recs
            if r["result"].get("min_clearance") is not None]
    fulls = [r["result"].get("time_to_full_coverage") for r in recs]
    reached = [f for f in fulls if f is not None]
    fig = figure_page(
        "Dynamic patrol: coverage and clearance over time",
        f"{len(reached)} of {len(recs)} runs reach certified 100 % coverage"
        + (
            ""
            if not reached
            else f" (after {min(reached):.0f} s)"
            if round(min(reached)) == round(max(reached))
            else f" (after {min(reached):.0f}-{max(reached):.0f} s)"
        )
        + "; the smallest clearance over all runs is "
        + (f"{min(lows):.3f} m" if lows else "not recorded")
        + (" (below the red zero line: a collision)." if lows and min(lows) < 0 else
           " (never below the red zero line: no collision)."),
        "Left: covered fraction of the region against time (dotted vertical: the exact time "
        "to 100 % by the certificate); right: clearance |O - O_i| - (r0 + r_i) to the nearest "
        f"obstacle (true constraint (2)), drawn at {clip:g} m when larger. One row per "
        "scenario, one line style per run.",
    )
    axes = fig.subplots(len(scenarios), 2, squeeze=False)
    for (name, runs), (ax_c, ax_k) in zip(scenarios.items(), axes, strict=True):
        labels = [f"{r['result']['solver']} seed {r['result']['seed']}" for r, _ in runs]
        styles = run_styles(labels)
        for (_rec, doc), label in zip(runs, labels, strict=True):
            draw_coverage_curve(ax_c, doc, label=label, **styles[label])
            draw_clearance_curve(ax_k, doc, label=label, clip=clip, **styles[label])
        ax_c.set_title(f"{name}: covered area", fontsize=9)
        ax_k.set_title(f"{name}: clearance to the nearest obstacle", fontsize=9)
        ax_k.set_ylim(min(-0.2, ax_k.get_ylim()[0]), clip * 1.05)
        for ax in (ax_c, ax_k):
            ax.tick_params(labelsize=7)
        ax_c.legend(fontsize=7, ncol=2 if len(runs) > 4 else 1, loc="lower right")
    return fig


def section_dynamic(ctx: Any) -> list[Any] | None:
    """Dynamic patrol runs: snapshots, coverage and clearance over time, metrics table."""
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
        pages.append(_snapshot_page(ctx, rec, doc))
    curves = _curves_page(ctx, recs)
    if curves is not None:
        pages.append(curves)
    metrics = [r["result"] | {"name": r["result"].get("name") or r.get("scenario_name")}
               for r in recs]
    header, rows, missing = metrics_table(metrics)
    notes = [
        "RTF (real-time factor) = total planning time (problem build + solve, every re-plan) / "
        "simulated time: below 1 the planner needs less compute than the time it plans for. "
        "Fallbacks: re-plans with no feasible a6 handled by the re-planning loop's fallback "
        "(unsafe: driven or held without a verified safe plan); skip: waypoints never reached. "
        "executed / planned: guide-point path length over the planned patrol length.",
        _collision_note(recs),
    ]
    if missing:
        notes.append("Not measured by these records (no such metric yet): " + "; ".join(missing)
                     + ".")
    pages += flow_pages(
        "Dynamic patrol: metrics",
        [Table(header, rows, notes=notes)],
        subtitle="Collisions: intervals where the true constraint (2) |O - O_i| >= r0 + r_i "
        "fails on the guide point (closest approach between samples). Coverage: shapely "
        "buffers of the executed path (eq. (1) corrected); complete / t 100 %: exact "
        "coverage radius of the region by the path samples <= R_c (certificate).",
    )
    return pages


def _collision_note(recs: list[dict[str, Any]]) -> str:
    """What the recorded runs say about collisions and unsafe fallbacks."""
    hit = [r["result"] for r in recs if r["result"].get("collisions")]
    if not hit:
        return f"No collision in the {len(recs)} recorded runs."
    unsafe = sum(1 for m in hit if m.get("unsafe_fallbacks"))
    return (
        f"{len(hit)} of the {len(recs)} runs had collisions; {unsafe} of those {len(hit)} also "
        "had unsafe fallbacks (the loop found no verified plan and holding was not safe)."
    )
