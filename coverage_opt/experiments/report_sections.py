"""Report sections of the pipeline stages (density, cover, patrol, trajectory, solvers, dynamic).

Each builder takes a :class:`~coverage_opt.experiments.report.ReportContext` and returns the
section's pages (matplotlib figures), or ``None`` when the records it needs are absent. Builders
read recorded results only; drawing reuses the stages' ``coverage_opt.plotting`` functions.
"""

from __future__ import annotations

import math
from typing import Any

from coverage_opt.experiments.pages import Column, fmt, new_page, table_pages, text_page

__all__ = ["STAGE_SECTIONS", "section_density"]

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
    aspects = sorted({r["x_w"] / r["y_w"] for r in rows})
    for a in aspects:
        sel = sorted(
            (r for r in rows if abs(r["x_w"] / r["y_w"] - a) < 1e-9), key=lambda r: r["y_w"]
        )
        size = [r["y_w"] / r["radius"] for r in sel]
        ax1.plot(size, [r["density"] for r in sel], "o-", ms=3, label=f"x_w/y_w = {a:g}")
        if "density_trimmed" in sel[0]:
            ax1.plot(size, [r["density_trimmed"] for r in sel], "--", lw=0.8, color="0.5")
        ax2.loglog(
            size,
            [max(r["density"] / DENSITY_LIMIT - 1.0, 1e-6) for r in sel],
            "o-",
            ms=3,
            label=f"x_w/y_w = {a:g}",
        )
    ax1.axhline(DENSITY_LIMIT, color="k", lw=0.8, ls=":", label="limit 1.2092")
    ax1.set_xscale("log")
    ax1.set_xlabel("rectangle height y_w / R_c")
    ax1.set_ylabel("density")
    ax1.set_title("density (dashed: even columns one disk fewer)", fontsize=9)
    ax1.legend(fontsize=8)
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


STAGE_SECTIONS: list[tuple[str, str, Any]] = [
    ("density", "Theorem 1: density and the finite-size gap", section_density),
]
"""``(key, title, builder)`` in report order."""

_ = text_page  # used by later sections
