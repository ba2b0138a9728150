"""Report section on safety among movers (issue 14): collision rates per cell, by oracle class.

:func:`section_safety` takes a :class:`~coverage_opt.experiments.report.ReportContext` and
returns its pages, or ``None`` when no ``simulate`` record is present. It reads the records
only (``record["result"]``: the metrics of :func:`coverage_opt.sim.simulation.simulate`, with
the collision oracle's ``collision_events``, ``collisions_avoidable`` and
``collisions_unavoidable``).

A **cell** is one (scenario, solver, number of random movers, sensing radius); per cell the
table gives the runs, the share of runs with a collision, with an avoidable and with an
unavoidable one (each with its 95 % Wilson score interval, :func:`wilson`), the quantiles of
the runs' least clearance, the runs with certified complete coverage and the median time to
100 %. Records without the oracle's numbers (runs recorded before it existed) count as
*unclassified*. The figure shows the unavoidable-collision rate against the sensing radius.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from coverage_opt.experiments.pages import Column, Table, figure_page, flow_pages

__all__ = ["wilson", "Cell", "safety_cells", "safety_table", "section_safety"]


def wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval of a proportion ``k / n`` (default 95 %).

    Examples
    --------
    >>> [round(v, 4) for v in wilson(0, 100)]
    [0.0, 0.037]
    >>> [round(v, 4) for v in wilson(5, 10)]
    [0.2366, 0.7634]
    """
    if n <= 0:
        return (0.0, 1.0)
    p = k / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    lo = 0.0 if k == 0 else max(0.0, centre - half)
    hi = 1.0 if k == n else min(1.0, centre + half)
    return (lo, hi)


@dataclass(frozen=True, slots=True)
class Cell:
    """Figures of one cell of the safety sweep (see the module docstring)."""

    scenario: str
    solver: str
    movers: str | None
    sensing_radius: float | None
    runs: int
    collided: int
    avoidable: int
    unavoidable: int
    unclassified: int
    events_avoidable: int
    events_unavoidable: int
    events_foreknowledge: int
    clearance_q: tuple[float, float, float]
    complete: int
    t_full_median: float | None
    unsafe_fallbacks: int


def _cell_key(rec: Mapping[str, Any]) -> tuple[str, str, str | None, float | None]:
    res = rec.get("result") or {}
    params = rec.get("params") or {}
    scen = rec.get("scenario") or {}
    movers = params.get("movers")
    if movers is None:
        obs = scen.get("obstacles")
        table = obs.get("random") if isinstance(obs, dict) else (
            obs[-1].get("random") if isinstance(obs, list) and obs and isinstance(obs[-1], dict)
            else None
        )
        movers = None if table is None else table.get("count")
    rm = params.get("sensing_radius")
    if rm is None:
        rm = (scen.get("robot") or {}).get("sensing_radius")
    label = None if movers is None else str(int(movers))
    speed = params.get("mover_speed")
    if label is not None and speed is not None:
        label += f" ({float(speed[0]):g}-{float(speed[1]):g} m/s)"
    return (
        str(rec.get("scenario_name") or res.get("name") or "?"),
        str(res.get("solver") or rec.get("solver") or "?"),
        label,
        None if rm is None else float(rm),
    )


def safety_cells(records: Sequence[Mapping[str, Any]]) -> list[Cell]:
    """Group ``simulate`` records (status ok) into cells, in order of first appearance."""
    groups: dict[tuple[str, str, str | None, float | None], list[Mapping[str, Any]]] = {}
    for rec in records:
        if rec.get("kind") != "simulate" or rec.get("status") != "ok":
            continue
        groups.setdefault(_cell_key(rec), []).append(rec["result"])
    cells = []
    for (scen, solver, movers, rm), res in groups.items():
        collided = [m for m in res if m.get("collisions")]
        classified = [m for m in collided if "collisions_avoidable" in m]
        lows = [float(m["min_clearance"]) for m in res if m.get("min_clearance") is not None]
        fulls = [float(m["time_to_full_coverage"]) for m in res
                 if m.get("time_to_full_coverage") is not None]
        q = tuple(float(v) for v in np.quantile(lows, [0.05, 0.5, 0.95])) if lows else (
            math.nan, math.nan, math.nan)
        cells.append(
            Cell(
                scenario=scen,
                solver=solver,
                movers=movers,
                sensing_radius=rm,
                runs=len(res),
                collided=len(collided),
                avoidable=sum(1 for m in classified if m["collisions_avoidable"]),
                unavoidable=sum(
                    1 for m in classified
                    if m["collisions_unavoidable"] and not m["collisions_avoidable"]
                ),
                unclassified=len(collided) - len(classified),
                events_avoidable=sum(int(m.get("collisions_avoidable", 0)) for m in res),
                events_unavoidable=sum(int(m.get("collisions_unavoidable", 0)) for m in res),
                events_foreknowledge=sum(
                    1 for m in res for ev in m.get("collision_events") or ()
                    if ev.get("class") == "avoidable" and ev.get("after_change") is not None
                    and not ev["after_change"].get("avoidable")
                ),
                clearance_q=q,  # type: ignore[arg-type]
                complete=sum(1 for m in res if m.get("coverage_complete")),
                t_full_median=float(np.median(fulls)) if fulls else None,
                unsafe_fallbacks=sum(int(m.get("unsafe_fallbacks", 0)) for m in res),
            )
        )
    return cells


def _rate(k: int, n: int) -> str:
    lo, hi = wilson(k, n)
    return f"{k}/{n} [{100 * lo:.0f}, {100 * hi:.0f}] %"


def safety_table(cells: Sequence[Cell]) -> tuple[list[Column], list[list[str]]]:
    """Columns and rows of the per-cell table."""
    cols = [
        Column("scenario", key=True),
        Column("solver"),
        Column("movers", align="right"),
        Column("R_m\n[m]", align="right"),
        Column("runs with a collision\n(95 % Wilson)", align="right"),
        Column("avoidable\nruns (events)", align="right"),
        Column("of which only\nforeseeing a turn", align="right"),
        Column("unavoidable\nruns (events)", align="right"),
        Column("unclass-\nified", align="right"),
        Column("min clearance [m]\nq05 / q50 / q95", align="right"),
        Column("complete", align="right"),
        Column("t 100 %\nmedian [s]", align="right"),
        Column("unsafe\nfallbacks", align="right"),
    ]
    rows = []
    for c in cells:
        rows.append(
            [
                c.scenario,
                c.solver,
                "–" if c.movers is None else c.movers,
                "–" if c.sensing_radius is None else f"{c.sensing_radius:g}",
                _rate(c.collided, c.runs),
                f"{_rate(c.avoidable, c.runs)} ({c.events_avoidable})",
                str(c.events_foreknowledge),
                f"{_rate(c.unavoidable, c.runs)} ({c.events_unavoidable})",
                str(c.unclassified),
                " / ".join(f"{v:.3f}" for v in c.clearance_q),
                f"{c.complete}/{c.runs}",
                "–" if c.t_full_median is None else f"{c.t_full_median:.0f}",
                str(c.unsafe_fallbacks),
            ]
        )
    return cols, rows


def _trend_page(cells: Sequence[Cell]) -> Any | None:
    """Unavoidable-collision rate against the sensing radius (cells differing only in R_m)."""
    series: dict[tuple[str, str, str | None], list[Cell]] = {}
    for c in cells:
        if c.sensing_radius is not None:
            series.setdefault((c.scenario, c.solver, c.movers), []).append(c)
    series = {k: v for k, v in series.items() if len({c.sensing_radius for c in v}) >= 2}
    if not series:
        return None
    fig = figure_page(
        "Safety: unavoidable collisions against the sensing radius",
        "Share of runs with an unavoidable collision (the oracle found no admissible motion "
        "avoiding it from the moment the obstacle entered the sensing radius) and with any "
        "collision, against the sensing radius R_m; bars: 95 % Wilson intervals. One line per "
        "scenario, solver and number of movers.",
    )
    ax = fig.subplots(1, 1)
    for (scen, solver, movers), cs in series.items():
        cs = sorted(cs, key=lambda c: float(c.sensing_radius or 0.0))
        x = np.array([float(c.sensing_radius or 0.0) for c in cs])
        for attr, style in (("unavoidable", "-o"), ("collided", ":s")):
            k = np.array([getattr(c, attr) for c in cs])
            n = np.array([c.runs for c in cs])
            p = k / n
            lo_hi = np.array([wilson(int(a), int(b)) for a, b in zip(k, n, strict=True)])
            label = f"{scen} {solver} {movers} movers: " + (
                "unavoidable" if attr == "unavoidable" else "any collision"
            )
            ax.errorbar(x, 100 * p, yerr=100 * np.abs(lo_hi.T - p), fmt=style, capsize=3,
                        label=label)
    ax.set_xlabel("sensing radius R_m [m]")
    ax.set_ylabel("runs [%]")
    ax.legend(fontsize=7)
    return fig


def section_safety(ctx: Any) -> list[Any] | None:
    """Safety among movers: the per-cell table and the sensing-radius trend."""
    cells = safety_cells(ctx.kind("simulate"))
    if not cells:
        return None
    cols, rows = safety_table(cells)
    total = sum(c.events_avoidable for c in cells)
    notes = [
        "A collision is a maximal interval with the true constraint (2) violated on the "
        "guide point. The collision oracle (coverage_opt/sim/oracle.py) classifies each: "
        "avoidable when a verified admissible motion of the car (speed, steering and steering-"
        "rate limits, inside Omega), started at or after the moment the obstacle entered the "
        "sensing radius, stays clear of every true obstacle disk; unavoidable when its search "
        "finds none. Runs with both count as avoidable. 'Only foreseeing a turn': avoidable "
        "events whose obstacle changed velocity after threat_t and for which no witness starts "
        "at a sampling instant after that change (the robot could not have seen the turn in "
        "time: a constant-velocity prediction, Assumption 4, does not foresee it).",
        f"Avoidable collision events over all cells: {total}.",
        "Unsafe fallbacks: fallback steps predicted (inflated prediction) to violate the "
        "clearance within the fallback horizon. complete: certified 100 % coverage.",
    ]
    pages = flow_pages(
        "Safety among movers: collisions per cell",
        [Table(cols, rows, notes=notes, fontsize=8.0)],
        subtitle="Per cell (scenario, solver, random movers, sensing radius): runs with a "
        "collision with the 95 % Wilson interval, by oracle class; least clearance over each "
        "run (quantiles over the runs); coverage.",
    )
    trend = _trend_page(cells)
    if trend is not None:
        pages.append(trend)
    return pages
