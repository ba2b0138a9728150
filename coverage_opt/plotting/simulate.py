"""Drawings of a simulated patrol, from its exported document (``export.run_to_dict``).

Each ``draw_*`` takes a matplotlib ``Axes`` and the document, draws, and returns the artists; none
calls ``show`` or ``savefig``. :func:`snapshot_state` computes what a frame shows at time ``t``
(also used by the animation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "SnapshotState",
    "snapshot_state",
    "covered_geometry",
    "snapshot_limits",
    "draw_snapshot",
    "draw_coverage_curve",
    "draw_clearance_curve",
]

SENSED = "tab:red"
UNSENSED = "0.55"
COVERED = "tab:green"
PATH = "tab:blue"


@dataclass(frozen=True, slots=True, eq=False)
class SnapshotState:
    """What a frame at time ``t`` shows; states compare by identity (they hold arrays).

    Attributes
    ----------
    t : float
    row : int
        Last trajectory row at or before ``t``.
    pose : (x, y, theta)
    obstacles : numpy.ndarray, shape (M, 2)
        True obstacle centres at ``t``.
    sensed : numpy.ndarray of bool, shape (M,)
        Within the sensing radius of the guide point.
    coverage : float
        Covered fraction at ``t`` (from the recorded coverage curve).
    """

    t: float
    row: int
    pose: tuple[float, float, float]
    obstacles: np.ndarray
    sensed: np.ndarray
    coverage: float


def _region_polygon(doc: dict[str, Any]):
    import shapely

    reg = doc["region"]
    return shapely.Polygon(
        np.asarray(reg["exterior"], dtype=float), [np.asarray(h, dtype=float) for h in reg["holes"]]
    )


def _obstacle_positions(doc: dict[str, Any], t: float) -> np.ndarray:
    """Exact true centres at ``t`` from the exported schedules."""
    from coverage_opt.trajectory.obstacles import Obstacle

    out = []
    for ob in doc["obstacles"]:
        o = Obstacle(
            tuple(ob["center"]),
            ob["radius"],
            tuple(ob["velocity"]),
            tuple(tuple(s) for s in ob["schedule"]),
        )
        out.append(o.position(t))
    return np.asarray(out, dtype=float).reshape(-1, 2)


def snapshot_state(doc: dict[str, Any], t: float) -> SnapshotState:
    """The robot, obstacles and coverage at time ``t`` of an exported run."""
    tr = doc["trajectory"]
    times = np.asarray(tr["t"], dtype=float)
    row = max(int(np.searchsorted(times, t, side="right")) - 1, 0)
    pose = (float(tr["x"][row]), float(tr["y"][row]), float(tr["theta"][row]))
    obs = _obstacle_positions(doc, t)
    rm = doc.get("sensing_radius")
    if rm is None:
        sensed = np.ones(len(obs), dtype=bool)
    else:
        sensed = np.hypot(obs[:, 0] - pose[0], obs[:, 1] - pose[1]) <= float(rm)
    ct = np.asarray(doc["coverage"]["t"], dtype=float)
    cf = np.asarray(doc["coverage"]["fraction"], dtype=float)
    k = max(int(np.searchsorted(ct, t, side="right")) - 1, 0)
    return SnapshotState(
        t=float(t),
        row=row,
        pose=pose,
        obstacles=obs,
        sensed=sensed,
        coverage=float(cf[k]) if cf.size else 0.0,
    )


def covered_geometry(doc: dict[str, Any], row: int, quad_segs: int = 16):
    """Region covered by the path up to trajectory row ``row`` (shapely geometry)."""
    import shapely

    tr = doc["trajectory"]
    xy = np.column_stack([tr["x"][: row + 1], tr["y"][: row + 1]]).astype(float)
    r = float(doc["coverage_radius"])
    geom = (shapely.Point(xy[0]) if len(xy) == 1 else shapely.LineString(xy)).buffer(
        r, quad_segs=quad_segs
    )
    return geom.intersection(_region_polygon(doc))


def _fill_geometry(ax: Any, geom: Any, **kwargs: Any) -> list[Any]:
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path

    artists = []
    polys = getattr(geom, "geoms", [geom])
    for poly in polys:
        if poly.is_empty or poly.geom_type != "Polygon":
            continue
        verts, codes = [], []
        for ring in (poly.exterior, *poly.interiors):
            c = np.asarray(ring.coords)
            verts.append(c)
            codes += [Path.MOVETO] + [Path.LINETO] * (len(c) - 2) + [Path.CLOSEPOLY]
        patch = PathPatch(Path(np.concatenate(verts), codes), **kwargs)
        ax.add_patch(patch)
        artists.append(patch)
    return artists


def snapshot_limits(
    doc: dict[str, Any], times: Any, reach: float = 0.5
) -> tuple[float, float, float, float]:
    """View ``(x0, y0, x1, y1)`` [m] holding the region and the obstacles near it at ``times``.

    Obstacles whose disk lies within ``reach`` x the region's larger extent of its bounding box
    are kept whole in the view (none is cut at the axes edge); farther ones are left out.
    """
    minx, miny, maxx, maxy = _region_polygon(doc).bounds
    size = max(maxx - minx, maxy - miny)
    lo = np.array([minx, miny])
    hi = np.array([maxx, maxy])
    radii = np.asarray([float(o["radius"]) for o in doc["obstacles"]], dtype=float)
    for t in times:
        pts = _obstacle_positions(doc, float(t))
        for p, r in zip(pts, radii, strict=True):
            if np.all(p >= np.array([minx, miny]) - reach * size) and np.all(
                p <= np.array([maxx, maxy]) + reach * size
            ):
                lo = np.minimum(lo, p - r)
                hi = np.maximum(hi, p + r)
    pad = 0.05 * size
    return (float(lo[0] - pad), float(lo[1] - pad), float(hi[0] + pad), float(hi[1] + pad))


def draw_snapshot(
    ax: Any,
    doc: dict[str, Any],
    t: float,
    *,
    show_covered: bool = True,
    title: bool = True,
    limits: tuple[float, float, float, float] | None = None,
) -> list[Any]:
    """The run at time ``t``: region, covered area, path so far, robot, sensed obstacles.

    Sensed obstacles (centre within ``R_m``) are filled red with a cross, unsensed ones grey
    outlines with a small cross (markers of fixed size, so small obstacles stay visible); the
    dashed circle is the sensing radius; the robot is its body disk with a heading tick.
    ``limits`` ``(x0, y0, x1, y1)`` [m] fixes the view (default :func:`snapshot_limits` at
    ``t``: the region and the obstacles near it, none cut at the edge).
    """
    from matplotlib.patches import Circle

    st = snapshot_state(doc, t)
    region = _region_polygon(doc)
    artists: list[Any] = []
    artists += _fill_geometry(ax, region, facecolor="0.93", edgecolor="k", lw=1.0)
    if show_covered:
        artists += _fill_geometry(
            ax, covered_geometry(doc, st.row), facecolor=COVERED, alpha=0.35, lw=0
        )
    centers = np.asarray(doc["centers"], dtype=float).reshape(-1, 2)
    artists += ax.plot(centers[:, 0], centers[:, 1], ".", color="0.3", ms=3)
    tr = doc["trajectory"]
    artists += ax.plot(tr["x"][: st.row + 1], tr["y"][: st.row + 1], "-", color=PATH, lw=1.0)
    x, y, th = st.pose
    r0 = float(doc["robot"]["radius"])
    body = Circle((x, y), r0, facecolor=PATH, edgecolor="k", lw=0.8, zorder=5)
    ax.add_patch(body)
    artists.append(body)
    artists += ax.plot(
        [x, x + 2 * r0 * math.cos(th)], [y, y + 2 * r0 * math.sin(th)], "k-", lw=1.2, zorder=6
    )
    rm = doc.get("sensing_radius")
    if rm is not None:
        ring = Circle((x, y), float(rm), fill=False, ls="--", edgecolor=SENSED, lw=0.8)
        ax.add_patch(ring)
        artists.append(ring)
    for (ox, oy), seen, ob in zip(st.obstacles, st.sensed, doc["obstacles"], strict=True):
        c = Circle(
            (ox, oy),
            float(ob["radius"]),
            facecolor=SENSED if seen else "none",
            edgecolor=SENSED if seen else UNSENSED,
            lw=1.2,
            alpha=0.9,
            zorder=4,
        )
        ax.add_patch(c)
        artists.append(c)
        # a marker of fixed screen size, so that small obstacles stay visible on a large map
        artists += ax.plot(
            [ox], [oy], marker="X" if seen else "x", ms=6 if seen else 5, zorder=4,
            color=SENSED if seen else UNSENSED, ls="none",
        )
    ax.set_aspect("equal")
    x0, y0, x1, y1 = snapshot_limits(doc, [t]) if limits is None else limits
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if title:
        ax.set_title(
            f"t = {st.t:.1f} s, covered {100 * st.coverage:.1f} %\n"
            f"{int(st.sensed.sum())}/{len(st.sensed)} obstacles sensed",
            fontsize=7,
        )
    return artists


def draw_coverage_curve(
    ax: Any, doc: dict[str, Any], label: str | None = None, **style: Any
) -> list[Any]:
    """Covered fraction of the region [%] against time, with the exact time to 100 %.

    ``style`` (``color``, ``ls``, ``lw``, ...) goes to the curve's ``plot``.
    """
    c = doc["coverage"]
    style = {"lw": 1.2} | style
    artists = ax.plot(c["t"], 100.0 * np.asarray(c["fraction"], dtype=float), label=label, **style)
    full = doc.get("time_to_full_coverage")
    if full is not None:
        artists.append(ax.axvline(full, color=artists[0].get_color(), ls=":", lw=0.8))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("covered area [%]")
    ax.set_ylim(0, 101)
    ax.grid(True, lw=0.3)
    return artists


def draw_clearance_curve(
    ax: Any,
    doc: dict[str, Any],
    label: str | None = None,
    clip: float | None = None,
    **style: Any,
) -> list[Any]:
    """Clearance ``min_i |O - O_i| - (r0 + r_i)`` [m] against time (red zero line = contact).

    Values above ``clip`` are drawn at ``clip``; ``style`` goes to the curve's ``plot``.
    """
    tr = doc["trajectory"]
    clr = doc.get("clearance")
    if clr is None:
        return []
    values = np.asarray([np.inf if v is None else v for v in clr], dtype=float)
    if clip is not None:
        values = np.minimum(values, clip)
    style = {"lw": 0.9} | style
    artists = ax.plot(tr["t"], values, label=label, **style)
    artists.append(ax.axhline(0.0, color="tab:red", ls="--", lw=0.8))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("clearance [m]")
    ax.grid(True, lw=0.3)
    return artists
