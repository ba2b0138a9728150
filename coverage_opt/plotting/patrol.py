"""Drawing of the patrol stage: region, disks, the path with its headings, numbered ends."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from coverage_opt.patrol.path import PatrolPath

__all__ = ["draw_patrol"]


def _rings(polygon: Any) -> list[np.ndarray]:
    return [np.asarray(polygon.exterior.coords)] + [
        np.asarray(r.coords) for r in polygon.interiors
    ]


def draw_patrol(
    ax: Any,
    path: PatrolPath,
    *,
    disks: bool = True,
    headings: bool = True,
    numbers: bool = False,
    color: str = "C0",
) -> list[Any]:
    """Draw the region, the cover's disks and the patrol path on ``ax``.

    Greedy steps are solid, jump legs dashed, the closing return dotted, reverse legs red.
    The start is marked ``1`` and the end with its waypoint number.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Target axes.
    path : PatrolPath
        The patrol.
    disks : bool, optional
        Draw the coverage disks (light).
    headings : bool, optional
        Draw each waypoint's heading as a short arrow.
    numbers : bool, optional
        Number every waypoint, not only the start and the end.
    color : str, optional
        Colour of the path.

    Returns
    -------
    list
        The matplotlib artists created.
    """
    from matplotlib.collections import LineCollection, PatchCollection
    from matplotlib.patches import Circle

    from coverage_opt.patrol.common import LEG_JUMP, LEG_RETURN

    artists: list[Any] = []
    cover = path.cover
    for ring in _rings(cover.region.polygon):
        artists += ax.plot(ring[:, 0], ring[:, 1], color="k", lw=1.0)
    r = float(cover.radius)
    if disks:
        patches = [Circle((float(x), float(y)), r) for x, y in np.asarray(cover.centers)]
        coll = PatchCollection(patches, facecolor="C2", edgecolor="C2", alpha=0.08, lw=0.5)
        ax.add_collection(coll)
        artists.append(coll)
    pts = np.asarray(path.poses)[:, :2]
    if pts.shape[0] > 1:
        segs = np.stack([pts[:-1], pts[1:]], axis=1)
        kinds = np.asarray(path.kinds)
        gears = np.asarray(path.gears)
        styles = {0: "solid", LEG_JUMP: "dashed", LEG_RETURN: "dotted"}
        for kind, style in styles.items():
            for gear, col in ((1, color), (-1, "C3")):
                sel = (kinds == kind) & (gears == gear)
                if np.any(sel):
                    lc = LineCollection(segs[sel], colors=col, linestyles=style, lw=1.4)
                    ax.add_collection(lc)
                    artists.append(lc)
    if headings and pts.shape[0] > 0:
        th = np.asarray(path.poses)[:, 2]
        q = ax.quiver(
            pts[:, 0], pts[:, 1], np.cos(th), np.sin(th),
            angles="xy", scale_units="xy", scale=1.0 / (0.45 * r), width=0.003, color=color,
        )
        artists.append(q)
    if pts.shape[0] > 0:
        artists += ax.plot(*pts[0], marker="o", color="C1", ms=7, zorder=5)
        artists += ax.plot(*pts[-1], marker="s", color="C3", ms=7, zorder=5)
        labels = range(pts.shape[0]) if numbers else sorted({0, pts.shape[0] - 1})
        for i in labels:
            artists.append(
                ax.annotate(
                    str(i + 1), pts[i], xytext=(4, 4), textcoords="offset points", fontsize=8
                )
            )
    ax.set_aspect("equal")
    ax.autoscale_view()
    return artists
