"""Page helpers for the PDF report: text pages and paginated, wrapped tables drawn by matplotlib.

Every function returns :class:`matplotlib.figure.Figure` objects (no pyplot, no global state);
the report writes them with ``PdfPages.savefig``.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

__all__ = ["PAGE_SIZE", "Column", "new_page", "text_page", "table_pages", "fmt"]

PAGE_SIZE = (11.69, 8.27)
"""A4 landscape [in]."""

_TOP = 0.90
_BOTTOM = 0.07
_LEFT = 0.05
_RIGHT = 0.97


@dataclass(frozen=True, slots=True)
class Column:
    """A table column: header, relative width and the wrap width of its cells [characters]."""

    header: str
    width: float
    wrap: int = 0
    align: str = "left"


def fmt(value: Any, digits: int = 4) -> str:
    """Format a table cell: floats to ``digits`` significant digits, ``None`` as a dash.

    Examples
    --------
    >>> fmt(1.23456789), fmt(None), fmt(3), fmt(True), fmt(1.5e-7)
    ('1.235', '-', '3', 'yes', '1.5e-07')
    """
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if value != value:
            return "nan"
        return f"{value:.{digits}g}"
    return str(value)


def new_page(title: str, subtitle: str | None = None):
    """A blank A4-landscape figure with the section title drawn at the top."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=PAGE_SIZE)
    fig.text(_LEFT, 0.955, title, fontsize=15, fontweight="bold", va="top")
    if subtitle:
        fig.text(
            _LEFT,
            0.915,
            "\n".join(textwrap.wrap(subtitle, 150)),
            fontsize=9,
            va="top",
            color="0.3",
            linespacing=1.3,
        )
    return fig


def text_page(
    title: str,
    paragraphs: Sequence[str],
    subtitle: str | None = None,
    fontsize: float = 10.0,
    wrap: int = 130,
) -> list[Any]:
    """Pages of wrapped paragraphs (a paragraph starting with ``"# "`` is a bold heading)."""
    lines: list[tuple[str, bool]] = []
    for para in paragraphs:
        if para.startswith("# "):
            lines.append(("", False))
            lines.append((para[2:], True))
            continue
        wrapped = textwrap.wrap(para, wrap) or [""]
        lines.extend((ln, False) for ln in wrapped)
        lines.append(("", False))
    step = fontsize * 1.45 / 72.0 / PAGE_SIZE[1]
    per_page = max(int((_TOP - _BOTTOM) / step), 1)
    figs = []
    for start in range(0, max(len(lines), 1), per_page):
        fig = new_page(
            title if start == 0 else f"{title} (cont.)", subtitle if start == 0 else None
        )
        y = _TOP - 0.01
        for text, bold in lines[start : start + per_page]:
            fig.text(
                _LEFT, y, text, fontsize=fontsize, va="top", fontweight="bold" if bold else "normal"
            )
            y -= step
        figs.append(fig)
    return figs


def table_pages(
    title: str,
    columns: Sequence[Column],
    rows: Sequence[Sequence[Any]],
    subtitle: str | None = None,
    notes: Sequence[str] = (),
    fontsize: float = 8.0,
    top: float = _TOP,
) -> list[Any]:
    """Paginated table: cells wrapped to each column's width, header repeated on every page.

    ``notes`` are printed under the table on its last page.
    """
    total_w = sum(c.width for c in columns)
    xs: list[float] = []
    x = _LEFT
    for c in columns:
        xs.append(x)
        x += c.width / total_w * (_RIGHT - _LEFT)
    line_h = fontsize * 1.35 / 72.0 / PAGE_SIZE[1]

    def cell_lines(col: Column, value: Any) -> list[str]:
        text = value if isinstance(value, str) else fmt(value)
        if col.wrap and len(text) > col.wrap:
            return textwrap.wrap(text, col.wrap) or [""]
        return text.split("\n")

    wrapped = [[cell_lines(c, v) for c, v in zip(columns, row, strict=True)] for row in rows]
    note_lines: list[str] = []
    for n in notes:
        note_lines.extend(textwrap.wrap(n, 150) or [""])

    figs: list[Any] = []
    i, n_rows = 0, len(wrapped)
    sub_lines = len(textwrap.wrap(subtitle, 150)) if subtitle else 0
    y = top
    while True:
        first = not figs
        fig = new_page(title if first else f"{title} (cont.)", subtitle if first else None)
        y = top - 0.01 - (0.022 * max(sub_lines - 1, 0) if first else 0.0)
        header_lines = max(len(c.header.split("\n")) for c in columns)
        for c, xc in zip(columns, xs, strict=True):
            _cell(fig, xc, y, c, c.header, fontsize, bold=True, col_width=c.width / total_w)
        y -= line_h * (header_lines + 0.2)
        fig.add_artist(_hline(fig, y + line_h * 0.35))
        on_page = 0
        while i < n_rows:
            height = max(len(cl) for cl in wrapped[i]) * line_h + line_h * 0.35
            if y - height < _BOTTOM and on_page > 0:
                break
            for c, xc, cl in zip(columns, xs, wrapped[i], strict=True):
                _cell(fig, xc, y, c, "\n".join(cl), fontsize, col_width=c.width / total_w)
            y -= height
            i += 1
            on_page += 1
        figs.append(fig)
        if i >= n_rows:
            break
    if note_lines:
        y -= line_h * 0.5
        if y - (len(note_lines) + 1) * line_h < _BOTTOM:
            fig = new_page(f"{title} (notes)")
            figs.append(fig)
            y = top - 0.01
        for ln in note_lines:
            fig.text(_LEFT, y, ln, fontsize=fontsize, va="top", color="0.25")
            y -= line_h
    return figs


def _cell(
    fig: Any,
    x: float,
    y: float,
    col: Column,
    text: str,
    fontsize: float,
    bold: bool = False,
    col_width: float = 0.1,
) -> None:
    right = col.align == "right"
    fig.text(
        x + col_width * (_RIGHT - _LEFT) - 0.006 if right else x,  # right-aligned: the cell's end
        y,
        text,
        fontsize=fontsize,
        va="top",
        ha="right" if right else "left",
        fontweight="bold" if bold else "normal",
        linespacing=1.2,
    )


def _hline(fig: Any, y: float) -> Any:
    from matplotlib.lines import Line2D

    return Line2D([_LEFT, _RIGHT], [y, y], transform=fig.transFigure, color="0.5", lw=0.6)
