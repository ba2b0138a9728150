"""Figures of the benchmark results (a result document of ``coverage-opt bench``, plain JSON).

Each ``draw_*(ax, results)`` takes an Axes and the ``results`` of one suite
(``doc["suites"][name]["results"]``), returns the artists it made, and never calls ``show`` or
``savefig``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["draw_scaling", "draw_solver_times", "draw_speedups", "draw_kershner", "draw_dubins"]

_STAGE_STYLE = {
    "rectangle": ("0.6", ":"),
    "cover": ("C0", "-"),
    "certificate": ("C1", "--"),
    "delaunay": ("C3", ":"),
    "patrol": ("C2", "-"),
    "total": ("k", "-"),
}


def _null_formatter() -> Any:
    from matplotlib.ticker import NullFormatter

    return NullFormatter()


def draw_scaling(ax: Any, results: Mapping[str, Any], what: str = "time") -> list[Any]:
    """Scaling suite: median time per stage (``what="time"``) or memory (``"memory"``) vs N.

    A dotted line of slope 1 through the first total shows linear growth.
    """
    rows = results["decades"]
    n = [r["disks"] for r in rows]
    artists: list[Any] = []
    if what == "time":
        for stage in ("rectangle", "cover", "certificate", "delaunay", "patrol"):
            color, ls = _STAGE_STYLE[stage]
            if not all(stage in r["timing"] for r in rows):
                continue
            y = [r["timing"][stage]["median_s"] for r in rows]
            artists += ax.loglog(n, y, marker="o", ms=3, color=color, ls=ls, label=stage)
        total = [r["total_s"] for r in rows]
        artists += ax.loglog(n, total, marker="s", ms=4, color="k", label="cover + patrol")
        artists += ax.loglog(
            n, [total[0] * x / n[0] for x in n], color="k", ls=":", lw=0.8, label="linear"
        )
        artists.append(ax.axhline(2.0, color="r", lw=0.6, ls="--", label="2 s target"))
        ax.set_ylabel("median time [s]")
    elif what == "memory":
        mib = 2.0**20
        if all("traced_peak_bytes" in r for r in rows):
            for stage, color in (("cover", "C0"), ("patrol", "C2")):
                y = [r["traced_peak_bytes"][stage] / mib for r in rows]
                artists += ax.loglog(n, y, marker="o", ms=3, color=color, label=f"{stage} (traced)")
        y = [max(r["rss_peak_delta_bytes"], 1) / mib for r in rows]
        artists += ax.loglog(n, y, marker="s", ms=4, color="k", label="RSS peak above start")
        ax.set_ylabel("peak memory [MiB]")
    else:
        raise ValueError(f"what must be 'time' or 'memory', got {what!r}")
    ax.set_xlabel("disks N")
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=7)
    return artists


def draw_solver_times(ax: Any, results: Mapping[str, Any], obstacles: int = 5) -> list[Any]:
    """Solver suite: median per-re-plan time (build + solve) against samples, one line each."""
    cells = sorted(
        (c for c in results["cells"] if c["obstacles"] == obstacles), key=lambda c: c["samples"]
    )
    artists: list[Any] = []
    for i, name in enumerate(results["solvers"]):
        x = [c["samples"] for c in cells if name in c["solvers"]]
        y = [c["solvers"][name]["replan_s"]["median"] for c in cells if name in c["solvers"]]
        artists += ax.loglog(x, y, marker="o", ms=3, color=f"C{i}", label=name)
    ax.set_xlabel("samples per obstacle window")
    ax.set_ylabel("median time per re-plan [s]")
    ax.set_title(f"{obstacles} obstacles", fontsize=9)
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=7)
    return artists


def draw_speedups(ax: Any, results: Mapping[str, Any]) -> list[Any]:
    """Solver suite: per-re-plan time of ipopt and socp over interval, per obstacle count."""
    artists: list[Any] = []
    counts = sorted({c["obstacles"] for c in results["cells"]})
    for j, other in enumerate(("ipopt", "socp")):
        key = f"{other}_over_interval.replan"
        for i, k in enumerate(counts):
            cells = sorted(
                (c for c in results["cells"] if c["obstacles"] == k and key in c["ratios"]),
                key=lambda c: c["samples"],
            )
            if not cells:
                continue
            artists += ax.loglog(
                [c["samples"] for c in cells],
                [c["ratios"][key] for c in cells],
                marker="os"[j],
                ms=3,
                ls=("-", "--")[j],
                color=f"C{i}",
                label=f"{other}/interval, {k} obst.",
            )
    samples = sorted({c["samples"] for c in results["cells"]})
    ax.set_xticks(samples, [str(n) for n in samples])
    ax.xaxis.set_minor_formatter(_null_formatter())
    ax.set_xlabel("samples per obstacle window [-]")
    ax.set_ylabel("time per re-plan / interval's [-]")
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=6, ncol=2)
    return artists


def draw_kershner(ax: Any, results: Mapping[str, Any]) -> list[Any]:
    """Limits suite: N pi R_c^2 / area over Kershner's 1.2092 against region size.

    Filled markers: certified complete covers; hollow: incomplete (density may fall below 1).
    """
    artists: list[Any] = []
    rows = results["kershner"]
    modes = list(dict.fromkeys(r["mode"] for r in rows))
    regions = list(dict.fromkeys(r["region"] for r in rows))
    for i, mode in enumerate(modes):
        for j, region in enumerate(regions):
            sel = sorted(
                (r for r in rows if r["mode"] == mode and r["region"] == region),
                key=lambda r: r["area_rc2"],
            )
            if not sel:
                continue
            x = [r["area_rc2"] for r in sel]
            y = [r["ratio_to_kershner"] for r in sel]
            artists += ax.semilogx(x, y, color=f"C{i}", lw=0.8, ls="-:--"[j % 3] if j < 3 else "-.")
            for xx, yy, r in zip(x, y, sel, strict=True):
                artists.append(
                    ax.scatter(
                        [xx],
                        [yy],
                        s=14,
                        marker="osD^"[j % 4],
                        facecolors=f"C{i}" if r["complete"] else "none",
                        edgecolors=f"C{i}",
                    )
                )
        artists += ax.plot([], [], color=f"C{i}", label=mode)
    for j, region in enumerate(regions):
        artists.append(
            ax.scatter(
                [], [], marker="osD^"[j % 4], facecolors="none", edgecolors="k", label=region
            )
        )
    artists.append(ax.axhline(1.0, color="k", lw=0.6, ls=":"))
    ax.set_xlabel("area(region) / R_c^2")
    ax.set_ylabel("N pi R_c^2 / area / 1.2092")
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=6, ncol=2)
    return artists


def draw_dubins(ax: Any, results: Mapping[str, Any], bins: int = 30) -> list[Any]:
    """Limits suite: histogram of executed rear-axle leg length over Dubins / Reeds--Shepp."""
    legs = results["dubins"]["legs"]
    artists: list[Any] = []
    for key, color, label in (
        ("ratio_dubins", "C0", "/ Dubins"),
        ("ratio_reeds_shepp", "C3", "/ Reeds-Shepp"),
    ):
        values = [leg[key] for leg in legs if leg[key] is not None]
        if values:
            _, _, patches = ax.hist(
                values, bins=bins, histtype="step", color=color, label=f"length {label}"
            )
            artists.extend(patches)
    artists.append(ax.axvline(1.0, color="k", lw=0.6, ls=":"))
    ax.set_xlabel("executed rear-axle length / shortest car path")
    ax.set_ylabel("legs")
    ax.legend(fontsize=7)
    return artists
