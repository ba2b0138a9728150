"""Page helpers for the PDF report: figure pages, and tables laid out by measured text widths.

Every function returns :class:`matplotlib.figure.Figure` objects (no pyplot, no global state);
the report writes them with ``PdfPages.savefig``.

* :func:`new_page` -- a blank A4-landscape page with its title and subtitle;
  :func:`figure_page` -- the same with a one-sentence caption at the bottom and a constrained
  layout restricted to the space between them, so that axes, their labels and the page texts
  never overlap.
* :func:`flow_pages` -- tables (:class:`Table`) and paragraphs (:class:`Paragraph`) flowed onto
  as many pages as they need. Column widths come from the measured widths of the cells (the
  Agg renderer's text metrics), so cells never run into each other; a table wider than the page
  is split into column groups (the ``key`` columns repeated in each group); a table longer than
  the page continues on the next one with its header repeated. Several small tables share a page.
* :func:`table_pages` -- one table (and its notes) as pages.
"""

from __future__ import annotations

import enum
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

__all__ = [
    "PAGE_SIZE",
    "FOOTER_Y",
    "Column",
    "Table",
    "Paragraph",
    "fmt",
    "word",
    "new_page",
    "figure_page",
    "flow_pages",
    "table_pages",
    "text_page",
    "wrap_width",
]

PAGE_SIZE = (11.69, 8.27)
"""A4 landscape [in]."""

FOOTER_Y = 0.02
"""Height of the page footer's baseline [figure fraction]; content stays above ``_BOTTOM``."""

_TOP = 0.90
_BOTTOM = 0.075
_LEFT = 0.05
_RIGHT = 0.97
_MIN_FONT = 7.5
"""Smallest table font [pt]: below it a table is split into column groups instead."""


def word(value: Any) -> str:
    """An enum (or its ``str()``, e.g. ``'SolverStatus.INFEASIBLE'``) as a lower-case word.

    Examples
    --------
    >>> word("SolverStatus.INFEASIBLE"), word("optimal"), word("no_feasible_a6")
    ('infeasible', 'optimal', 'no feasible a6')
    """
    if isinstance(value, enum.Enum):
        value = value.value if isinstance(value.value, str) else value.name
    text = str(value)
    head, dot, tail = text.partition(".")
    if dot and head[:1].isupper() and head.isidentifier() and tail.isidentifier():
        text = tail  # 'SolverStatus.INFEASIBLE' -> 'INFEASIBLE'
    if text.isupper() or "_" in text:
        text = text.lower().replace("_", " ")
    return text


def fmt(value: Any, digits: int = 4) -> str:
    """Format a table cell: floats to ``digits`` significant digits, ``None`` as a dash.

    Examples
    --------
    >>> fmt(1.23456789), fmt(None), fmt(3), fmt(True), fmt(1.5e-7)
    ('1.235', '–', '3', 'yes', '1.5e-07')
    """
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, enum.Enum):
        return word(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if value != value:
            return "nan"
        return f"{value:.{digits}g}"
    return str(value)


def wrap_width(fontsize: float, width: float = _RIGHT - _LEFT) -> int:
    """Characters of running text that fit ``width`` (figure fraction) at ``fontsize`` [pt]."""
    return max(int(width * PAGE_SIZE[0] * 72.0 / (0.56 * fontsize)), 20)


def _subtitle_lines(subtitle: str | None, fontsize: float = 9.0) -> list[str]:
    return textwrap.wrap(subtitle, wrap_width(fontsize)) if subtitle else []


def _content_top(subtitle: str | None) -> float:
    """Figure-fraction height below the title and subtitle."""
    n = len(_subtitle_lines(subtitle))
    return 0.925 - n * 9.0 * 1.3 / 72.0 / PAGE_SIZE[1] - 0.012


def new_page(title: str, subtitle: str | None = None) -> Any:
    """A blank A4-landscape figure with the section title (and subtitle) drawn at the top."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=PAGE_SIZE)
    fig.text(_LEFT, 0.962, title, fontsize=15, fontweight="bold", va="top")
    lines = _subtitle_lines(subtitle)
    if lines:
        fig.text(
            _LEFT, 0.925, "\n".join(lines), fontsize=9, va="top", color="0.3", linespacing=1.3
        )
    return fig


def figure_page(
    title: str,
    caption: str,
    subtitle: str | None = None,
    *,
    caption_size: float = 9.0,
) -> Any:
    """A figure page: title, optional subtitle, and a caption (what to see) above the footer.

    The page uses matplotlib's constrained layout inside the band between the subtitle and the
    caption: add axes with ``fig.add_gridspec`` / ``fig.subplots`` (not ``add_axes``) and their
    titles, labels and tick labels are kept apart and off the page texts.
    """
    from matplotlib.layout_engine import ConstrainedLayoutEngine

    fig = new_page(title, subtitle)
    lines = textwrap.wrap(caption, wrap_width(caption_size))
    line_h = caption_size * 1.3 / 72.0 / PAGE_SIZE[1]
    top_of_caption = _BOTTOM + line_h * len(lines)
    fig.text(
        _LEFT, _BOTTOM - 0.01, "\n".join(lines), fontsize=caption_size, va="bottom",
        linespacing=1.3, style="italic",
    )
    top = _content_top(subtitle)
    bottom = top_of_caption + 0.005
    fig.set_layout_engine(
        ConstrainedLayoutEngine(
            rect=(0.02, bottom, 0.96, max(top - bottom, 0.2)), w_pad=0.06, h_pad=0.06
        )
    )
    return fig


# ------------------------------------------------------------------------------------ tables
@dataclass(frozen=True, slots=True)
class Column:
    """A table column.

    Attributes
    ----------
    header : str
        Header text (``\\n`` for a line break).
    width : float
        Unused by the layout (widths are measured); kept so that existing column lists read
        as before.
    wrap : int
        Wrap cells longer than this many characters (0: never).
    align : str
        ``"left"`` or ``"right"``.
    key : bool
        Repeated in every column group when the table is split (the row's name).
    """

    header: str
    width: float = 1.0
    wrap: int = 0
    align: str = "left"
    key: bool = False


@dataclass(frozen=True, slots=True)
class Table:
    """A table to flow onto pages: columns, rows, an optional heading and notes under it."""

    columns: Sequence[Column]
    rows: Sequence[Sequence[Any]]
    heading: str | None = None
    notes: Sequence[str] = ()
    fontsize: float = 9.0


@dataclass(frozen=True, slots=True)
class Paragraph:
    """Running text in a page flow (``bold`` for a heading)."""

    text: str
    fontsize: float = 9.0
    bold: bool = False
    color: str = "0.15"


@lru_cache(maxsize=1)
def _renderer() -> Any:
    from matplotlib.backends.backend_agg import RendererAgg

    return RendererAgg(10, 10, 72.0)  # 72 dpi: text metrics in points


@lru_cache(maxsize=20000)
def _text_width(text: str, fontsize: float, bold: bool) -> float:
    """Width of one line of text [pt] with the default font."""
    from matplotlib.font_manager import FontProperties

    if not text:
        return 0.0
    prop = FontProperties(size=fontsize, weight="bold" if bold else "normal")
    w, _, _ = _renderer().get_text_width_height_descent(text, prop, ismath=False)
    return float(w)


@lru_cache(maxsize=64)
def _ascent(fontsize: float) -> float:
    """Height of a line's tallest letters above its baseline at ``fontsize`` [figure fraction]."""
    from matplotlib.font_manager import FontProperties

    _, h, d = _renderer().get_text_width_height_descent(
        "lp", FontProperties(size=fontsize), ismath=False
    )
    return (h - d) / 72.0 / PAGE_SIZE[1]


def _cell_lines(col: Column, value: Any) -> list[str]:
    text = value if isinstance(value, str) else fmt(value)
    out: list[str] = []
    for part in text.split("\n"):
        if col.wrap and len(part) > col.wrap:
            out.extend(textwrap.wrap(part, col.wrap) or [""])
        else:
            out.append(part)
    return out or [""]


@dataclass(slots=True)
class _Block:
    """A laid-out piece of a flow: draw(fig, y) draws it with its top at ``y``."""

    height: float
    draw: Any
    keep_with_next: bool = False
    header: Any = None  # for table rows: redraws the header on a new page
    header_height: float = 0.0
    lines: list[Any] = field(default_factory=list)


def _page_width_pt() -> float:
    return (_RIGHT - _LEFT) * PAGE_SIZE[0] * 72.0


def _layout_columns(
    columns: Sequence[Column], cells: list[list[list[str]]], fontsize: float
) -> list[float]:
    """Measured width of every column [pt], padding included."""
    pad = 1.1 * fontsize
    widths = []
    for k, col in enumerate(columns):
        w = max(_text_width(ln, fontsize, True) for ln in col.header.split("\n"))
        for row in cells:
            for ln in row[k]:
                w = max(w, _text_width(ln, fontsize, False))
        widths.append(w + pad)
    return widths


def _groups(columns: Sequence[Column], widths: list[float], avail: float) -> list[list[int]]:
    """Split column indices into groups that fit ``avail`` [pt], key columns in every group."""
    keys = [k for k, c in enumerate(columns) if c.key] or [0]
    key_w = sum(widths[k] for k in keys)
    groups: list[list[int]] = []
    current: list[int] = []
    used = key_w
    for k in range(len(columns)):
        if k in keys:
            continue
        if current and used + widths[k] > avail:
            groups.append(current)
            current, used = [], key_w
        current.append(k)
        used += widths[k]
    if current or not groups:
        groups.append(current)
    return [sorted(set(keys) | set(g)) for g in groups]


def _table_blocks(table: Table) -> list[_Block]:
    """The blocks of one table: heading, then per column group a header and its rows, notes."""
    columns = list(table.columns)
    cells = [[_cell_lines(c, v) for c, v in zip(columns, row, strict=True)] for row in table.rows]
    avail = _page_width_pt()
    fontsize = table.fontsize
    widths = _layout_columns(columns, cells, fontsize)
    while sum(widths) > avail and fontsize > _MIN_FONT:
        fontsize = max(fontsize - 0.5, _MIN_FONT)
        widths = _layout_columns(columns, cells, fontsize)
    groups = _groups(columns, widths, avail)
    page_w = PAGE_SIZE[0] * 72.0
    line_h = fontsize * 1.32 / 72.0 / PAGE_SIZE[1]
    blocks: list[_Block] = []
    if table.heading:
        blocks += _paragraph_blocks(Paragraph(table.heading, fontsize=10.5, bold=True))
        blocks[-1].keep_with_next = True
    for g_index, group in enumerate(groups):
        used = sum(widths[k] for k in group)
        spare = max(avail - used, 0.0)
        gap = min(spare / max(len(group), 1), 2.5 * fontsize)
        xs: list[float] = []
        x = _LEFT
        for k in group:
            xs.append(x)
            x += (widths[k] + gap) / page_w
        pad = 1.1 * fontsize
        text_right = [xs[i] + (widths[k] - pad) / page_w for i, k in enumerate(group)]
        right_edges = [xs[i] + (widths[k] + gap) / page_w for i, k in enumerate(group)]

        def draw_cell(
            fig: Any, i: int, k: int, y: float, text: str, bold: bool,
            xs: list[float] = xs, text_right: list[float] = text_right,
        ) -> None:
            col = columns[k]
            right = col.align == "right"
            x_text = text_right[i] if right else xs[i]
            # one text per line on a common baseline: va="top" would put words with and
            # without descenders at different heights
            base = y - _ascent(fontsize)
            for n, line in enumerate(text.split("\n")):
                if line:
                    fig.text(
                        x_text, base - n * line_h, line, fontsize=fontsize, va="baseline",
                        ha="right" if right else "left",
                        fontweight="bold" if bold else "normal",
                    )

        n_head = max(len(columns[k].header.split("\n")) for k in group)
        head_h = line_h * (n_head + 0.35)
        x_end = right_edges[-1] if right_edges else _RIGHT

        def draw_header(fig: Any, y: float, group=group, draw_cell=draw_cell,
                        head_h=head_h, x_end=x_end) -> None:
            from matplotlib.lines import Line2D

            for i, k in enumerate(group):
                draw_cell(fig, i, k, y, columns[k].header, True)
            yl = y - head_h + line_h * 0.15
            fig.add_artist(
                Line2D([_LEFT, x_end], [yl, yl], transform=fig.transFigure, color="0.5", lw=0.6)
            )

        if len(groups) > 1:
            names = ", ".join(columns[k].header.replace("\n", " ") for k in group if
                              not (columns[k].key or (k == 0 and not any(c.key for c in columns))))
            blocks += _paragraph_blocks(
                Paragraph(f"columns {g_index + 1}/{len(groups)}: {names}", fontsize=8,
                          color="0.35")
            )
            blocks[-1].keep_with_next = True
        blocks.append(_Block(head_h, draw_header, keep_with_next=True))
        for row in cells:
            n = max(len(row[k]) for k in group)
            height = n * line_h + line_h * 0.22

            def draw_row(fig: Any, y: float, row=row, group=group, draw_cell=draw_cell) -> None:
                for i, k in enumerate(group):
                    draw_cell(fig, i, k, y, "\n".join(row[k]), False)

            blocks.append(_Block(height, draw_row, header=draw_header, header_height=head_h))
        if g_index < len(groups) - 1:
            blocks.append(_Block(line_h * 0.8, lambda fig, y: None))
    if table.notes and blocks and blocks[-1].header is not None:
        blocks[-1].keep_with_next = True  # a note never ends up alone on a page
    for note in table.notes:
        blocks += _paragraph_blocks(Paragraph(note, fontsize=max(fontsize - 0.5, 7.5),
                                              color="0.25"))
    return blocks


def _paragraph_blocks(p: Paragraph) -> list[_Block]:
    lines = textwrap.wrap(p.text, wrap_width(p.fontsize)) or [""]
    line_h = p.fontsize * 1.35 / 72.0 / PAGE_SIZE[1]
    out = []
    for ln in lines:
        def draw(fig: Any, y: float, ln=ln) -> None:
            fig.text(_LEFT, y, ln, fontsize=p.fontsize, va="top", color=p.color,
                     fontweight="bold" if p.bold else "normal")

        out.append(_Block(line_h, draw))
    out[-1].height += line_h * 0.4
    return out


def flow_pages(
    title: str,
    items: Sequence[Table | Paragraph],
    subtitle: str | None = None,
) -> list[Any]:
    """Flow tables and paragraphs onto pages (continuation pages titled ``'... (cont.)'``).

    A table row never splits; a page break inside a table repeats its header on the new page;
    a heading stays with the first rows under it.
    """
    blocks: list[_Block] = []
    for item in items:
        if isinstance(item, Table):
            blocks += _table_blocks(item)
        else:
            blocks += _paragraph_blocks(item)
        blocks.append(_Block(0.012, lambda fig, y: None))
    figs: list[Any] = []
    fig = new_page(title, subtitle)
    figs.append(fig)
    top = _content_top(subtitle)
    y = top
    i = 0
    while i < len(blocks):
        b = blocks[i]
        # keep a heading / header with the first row that follows it
        need = b.height
        j = i
        while blocks[j].keep_with_next and j + 1 < len(blocks):
            j += 1
            need += blocks[j].height
        if y - need < _BOTTOM and y < top - 1e-9:
            fig = new_page(f"{title} (cont.)")
            figs.append(fig)
            top = _content_top(None)
            y = top
            if b.header is not None:  # a table continues: its header again
                b.header(fig, y)
                y -= b.header_height
        b.draw(fig, y)
        y -= b.height
        i += 1
    return figs


def table_pages(
    title: str,
    columns: Sequence[Column],
    rows: Sequence[Sequence[Any]],
    subtitle: str | None = None,
    notes: Sequence[str] = (),
    fontsize: float = 9.0,
) -> list[Any]:
    """One table (measured column widths, split into column groups if too wide) and its notes."""
    return flow_pages(title, [Table(columns, rows, notes=notes, fontsize=fontsize)], subtitle)


def text_page(
    title: str,
    paragraphs: Sequence[str],
    subtitle: str | None = None,
    fontsize: float = 10.0,
) -> list[Any]:
    """Pages of wrapped paragraphs (a paragraph starting with ``"# "`` is a bold heading)."""
    items = [
        Paragraph(p[2:], fontsize=fontsize + 1, bold=True) if p.startswith("# ")
        else Paragraph(p, fontsize=fontsize)
        for p in paragraphs
    ]
    return flow_pages(title, items, subtitle)
