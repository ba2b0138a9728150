"""Drawings of the cover stage: regions, disk covers and the Theorem 1 density curve.

Each function takes a matplotlib ``Axes``, draws on it and returns the artists it made; none
calls ``show`` or ``savefig``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

    from coverage_opt.cover.disk_cover import DiskCover
    from coverage_opt.cover.region import Region

__all__ = ["draw_region", "draw_cover", "draw_density"]


def draw_region(
    ax: Axes, region: Region, *, facecolor: str = "0.92", edgecolor: str = "k", **kwargs: Any
) -> list[Any]:
    """Fill the region (holes left empty) and outline its exterior and holes.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    region : Region
    facecolor, edgecolor : str
        Fill and outline colours; other keyword arguments go to the ``PathPatch``.

    Returns
    -------
    list of Artist
    """
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path

    verts, codes = [], []
    for ring in (region.vertices, *region.holes):
        closed = np.vstack([ring, ring[:1]])
        verts.append(closed)
        codes += [Path.MOVETO] + [Path.LINETO] * (len(ring) - 1) + [Path.CLOSEPOLY]
    patch = PathPatch(
        Path(np.concatenate(verts), codes), facecolor=facecolor, edgecolor=edgecolor,
        lw=kwargs.pop("lw", 1.2), **kwargs,
    )
    ax.add_patch(patch)
    ax.set_aspect("equal")
    ax.autoscale_view()
    return [patch]


def draw_cover(
    ax: Axes,
    cover: DiskCover,
    *,
    region: bool = True,
    disks: bool = True,
    centers: bool = True,
    rect: bool = True,
    witness: bool = True,
    color: str = "tab:blue",
) -> list[Any]:
    """Draw a disk cover: region, disks, centres, rectangle and the certificate's witness.

    Lattice centres are dots; centres that are not lattice points (added vertices, moved
    centres) are crosses. For an incomplete cover the witness (the point farthest from every
    centre) is marked in red.

    Returns
    -------
    list of Artist
    """
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle, Polygon

    artists: list[Any] = []
    if region:
        artists += draw_region(ax, cover.region)
    if disks and cover.count:
        circles = [Circle((float(x), float(y)), cover.radius) for x, y in cover.centers]
        coll = PatchCollection(circles, facecolor=color, edgecolor=color, alpha=0.15, lw=0.6)
        ax.add_collection(coll)
        artists.append(coll)
    if rect:
        poly = Polygon(cover.rect.corners(), closed=True, fill=False, ls="--", ec="0.4", lw=0.8)
        ax.add_patch(poly)
        artists.append(poly)
    if centers and cover.count:
        on = cover.on_lattice
        if np.any(on):
            artists += ax.plot(*cover.centers[on].T, ".", color=color, ms=3)
        if np.any(~on):
            artists += ax.plot(*cover.centers[~on].T, "x", color="tab:orange", ms=4)
    if witness and not cover.complete:
        artists += ax.plot(*cover.certificate.witness, "*", color="tab:red", ms=9)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_title(
        f"{cover.mode}: N = {cover.count}, coverage radius "
        f"{cover.certificate.coverage_radius / cover.radius:.3f} R_c", fontsize=9,
    )
    return artists


def draw_density(ax: Axes, rows: Sequence[dict[str, Any]]) -> list[Any]:
    """Density of the paper's pattern against rectangle size, one curve per aspect ratio.

    Parameters
    ----------
    rows : sequence of dict
        Rows of :func:`coverage_opt.cover.density.density_table`.

    Returns
    -------
    list of Artist
    """
    from coverage_opt.cover.lattice import DENSITY_LIMIT

    artists: list[Any] = []
    aspects = sorted({r["x_w"] / r["y_w"] for r in rows})
    for a in aspects:
        sel = sorted(
            (r for r in rows if abs(r["x_w"] / r["y_w"] - a) <= 1e-9 * a), key=lambda r: r["y_w"]
        )
        size = [r["y_w"] / r["radius"] for r in sel]
        artists += ax.plot(size, [r["density"] for r in sel], "o-", ms=3,
                           label=f"paper, x_w = {a:g} y_w")
        artists += ax.plot(size, [r["density_trimmed"] for r in sel], ":", lw=1,
                           color=artists[-1].get_color())
    artists.append(ax.axhline(DENSITY_LIMIT, color="k", lw=0.8, ls="--",
                              label=f"limit 2π√3/9 = {DENSITY_LIMIT:.4f}"))
    ax.set_xscale("log")
    ax.set_xlabel("y_w / R_c")
    ax.set_ylabel("density N π R_c² / (x_w y_w)")
    ax.legend(fontsize=8)
    return artists
