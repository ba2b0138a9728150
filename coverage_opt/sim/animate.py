"""Animation of a recorded patrol run (matplotlib ``FuncAnimation``).

:func:`animate_run` builds the animation from an exported run document
(:func:`coverage_opt.sim.export.run_to_dict`): the region, the covered area growing (shapely buffer
of the path so far, updated incrementally), the path, the robot with its sensing circle, and the
obstacles, filled red while sensed and grey outlines otherwise. The ``animate`` command saves it
as a GIF with ``PillowWriter``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from coverage_opt.errors import InvalidParameterError
from coverage_opt.validate import integer_at_least

__all__ = ["animate_run", "frame_times"]


def frame_times(doc: dict[str, Any], frames: int) -> np.ndarray:
    """``frames`` equally spaced instants over the run [s]."""
    frames = integer_at_least(frames, "frames", 2)
    t = np.asarray(doc["trajectory"]["t"], dtype=float)
    return np.linspace(float(t[0]), float(t[-1]), frames)


def animate_run(
    doc: dict[str, Any],
    *,
    frames: int = 120,
    interval_ms: int = 80,
    figsize: tuple[float, float] = (7.0, 6.0),
):
    """Build the animation of an exported run; returns ``(figure, FuncAnimation)``."""
    import shapely
    from matplotlib.animation import FuncAnimation
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    from coverage_opt.plotting.simulate import (
        COVERED,
        PATH,
        SENSED,
        UNSENSED,
        _fill_geometry,
        _region_polygon,
        snapshot_state,
    )

    for key in ("trajectory", "obstacles", "region", "coverage", "coverage_radius"):
        if key not in doc:
            raise InvalidParameterError(f"not a run document: missing key {key!r}")
    times = frame_times(doc, frames)
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    region = _region_polygon(doc)
    _fill_geometry(ax, region, facecolor="0.93", edgecolor="k", lw=1.0)
    centers = np.asarray(doc["centers"], dtype=float).reshape(-1, 2)
    ax.plot(centers[:, 0], centers[:, 1], ".", color="0.3", ms=3)
    minx, miny, maxx, maxy = region.bounds
    pad = 0.08 * max(maxx - minx, maxy - miny)
    ax.set_xlim(minx - pad, maxx + pad)
    ax.set_ylim(miny - pad, maxy + pad)
    ax.set_aspect("equal")
    tr = doc["trajectory"]
    xy = np.column_stack([tr["x"], tr["y"]]).astype(float)
    rc = float(doc["coverage_radius"])
    r0 = float(doc["robot"]["radius"])
    rm = doc.get("sensing_radius")
    (path_line,) = ax.plot([], [], "-", color=PATH, lw=1.0)
    body = Circle((0, 0), r0, facecolor=PATH, edgecolor="k", lw=0.8, zorder=5)
    ax.add_patch(body)
    (heading,) = ax.plot([], [], "k-", lw=1.2, zorder=6)
    ring = Circle(
        (0, 0),
        float(rm) if rm is not None else 0.0,
        fill=False,
        ls="--",
        edgecolor=SENSED,
        lw=0.8,
        visible=rm is not None,
    )
    ax.add_patch(ring)
    obs_patches = []
    for ob in doc["obstacles"]:
        c = Circle((0, 0), float(ob["radius"]), lw=1.0, alpha=0.8, zorder=4)
        ax.add_patch(c)
        obs_patches.append(c)
    title = ax.set_title("", fontsize=9)
    state: dict[str, Any] = {"covered": None, "row": -1, "patches": []}

    def update(i: int) -> list[Any]:
        st = snapshot_state(doc, float(times[i]))
        if st.row > state["row"]:
            lo = max(state["row"], 0)
            seg = xy[lo : st.row + 1]
            piece = (
                (shapely.Point(seg[0]) if len(seg) == 1 else shapely.LineString(seg))
                .buffer(rc, quad_segs=12)
                .intersection(region)
            )
            state["covered"] = piece if state["covered"] is None else state["covered"].union(piece)
            state["row"] = st.row
            for p in state["patches"]:
                p.remove()
            state["patches"] = _fill_geometry(
                ax, state["covered"], facecolor=COVERED, alpha=0.35, lw=0
            )
        path_line.set_data(xy[: st.row + 1, 0], xy[: st.row + 1, 1])
        x, y, th = st.pose
        body.center = (x, y)
        ring.center = (x, y)
        heading.set_data([x, x + 2 * r0 * math.cos(th)], [y, y + 2 * r0 * math.sin(th)])
        for c, (ox, oy), seen in zip(obs_patches, st.obstacles, st.sensed, strict=True):
            c.center = (ox, oy)
            c.set_facecolor(SENSED if seen else "none")
            c.set_edgecolor(SENSED if seen else UNSENSED)
        title.set_text(
            f"{doc.get('name', '')}  t = {st.t:6.1f} s   covered "
            f"{100 * st.coverage:5.1f} %   sensed {int(st.sensed.sum())}/"
            f"{len(st.sensed)}"
        )
        return [path_line, body, heading, ring, title, *obs_patches, *state["patches"]]

    anim = FuncAnimation(fig, update, frames=len(times), interval=interval_ms, blit=False)
    return fig, anim
