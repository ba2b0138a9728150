"""Layout checks of a drawn figure: overlapping text and unlabelled axes (used by the report tests).

:func:`layout_problems` draws a figure with the Agg renderer and returns one line per problem:
two visible text artists whose window extents intersect (tick labels, axis labels, titles,
legend entries, annotations and figure texts: everything a reader reads), or an Axes without
both an x and a y label. It is a check of what matplotlib lays out, not a screenshot diff.
"""

from __future__ import annotations

from typing import Any

__all__ = ["text_artists", "text_overlaps", "unlabelled_axes", "layout_problems"]


def _visible_text(t: Any) -> bool:
    return bool(t.get_visible() and t.get_text().strip())


def text_artists(fig: Any) -> list[Any]:
    """Every visible, non-empty text artist of ``fig`` (figure texts, titles, labels, ticks)."""
    from matplotlib.text import Text

    found: list[Any] = []
    seen: set[int] = set()
    for artist in fig.findobj(Text):
        if id(artist) in seen or not _visible_text(artist):
            continue
        if artist.axes is not None and not artist.axes.get_visible():
            continue  # the texts of a hidden Axes are not drawn
        seen.add(id(artist))
        found.append(artist)
    return found


def _extent(t: Any, renderer: Any) -> Any | None:
    try:
        box = t.get_window_extent(renderer)
    except (RuntimeError, ValueError):  # a text without a position (never drawn)
        return None
    if box.width <= 0 or box.height <= 0 or not all(map(_finite, box.bounds)):
        return None
    return box


def _finite(v: float) -> bool:
    return v == v and abs(v) != float("inf")


def _drawn_ticklabels(fig: Any) -> set[int]:
    """ids of the tick labels matplotlib actually draws (ticks inside the view interval)."""
    drawn: set[int] = set()
    for ax in fig.get_axes():
        if not ax.get_visible():
            continue
        for axis in (ax.xaxis, ax.yaxis):
            for tick in axis._update_ticks():  # the ticks drawn at this view
                for lab in (tick.label1, tick.label2):
                    if _visible_text(lab):
                        drawn.add(id(lab))
    return drawn


def text_overlaps(fig: Any, tolerance_px: float = 0.5) -> list[tuple[str, str]]:
    """Pairs of drawn text artists whose window extents intersect by more than ``tolerance_px``.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    tolerance_px : float
        Boxes are shrunk by this much on every side before testing [px], so that texts that
        only touch are not reported.

    Returns
    -------
    list of (str, str)
        The two texts of every overlapping pair.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = fig.canvas if hasattr(fig.canvas, "get_renderer") else FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    ticks = _drawn_ticklabels(fig)
    tick_ids = {
        id(lab)
        for ax in fig.get_axes()
        for axis in (ax.xaxis, ax.yaxis)
        for tick in axis.get_major_ticks() + axis.get_minor_ticks()
        for lab in (tick.label1, tick.label2)
    }
    boxes = []
    for t in text_artists(fig):
        if id(t) in tick_ids and id(t) not in ticks:
            continue  # a tick outside the view: not drawn
        box = _extent(t, renderer)
        if box is not None:
            boxes.append((t, box.padded(-tolerance_px)))
    pairs: list[tuple[str, str]] = []
    for i in range(len(boxes)):
        ti, bi = boxes[i]
        for j in range(i + 1, len(boxes)):
            tj, bj = boxes[j]
            if bi.x0 < bj.x1 and bj.x0 < bi.x1 and bi.y0 < bj.y1 and bj.y0 < bi.y1:
                pairs.append((ti.get_text(), tj.get_text()))
    return pairs


def unlabelled_axes(fig: Any) -> list[str]:
    """Visible Axes of ``fig`` that lack an x label or a y label (by title or index)."""
    out = []
    for k, ax in enumerate(fig.get_axes()):
        if not ax.get_visible() or not ax.axison:
            continue
        missing = [n for n, lab in (("x", ax.get_xlabel()), ("y", ax.get_ylabel())) if not lab]
        if missing:
            name = ax.get_title() or f"axes {k}"
            out.append(f"{name!r}: no {' and no '.join(missing)} label")
    return out


def layout_problems(fig: Any, tolerance_px: float = 0.5) -> list[str]:
    """Every overlap and missing axis label of ``fig``, one line each (empty when clean)."""
    lines = [f"text overlap: {a!r} / {b!r}" for a, b in text_overlaps(fig, tolerance_px)]
    return lines + [f"axes {s}" for s in unlabelled_axes(fig)]
