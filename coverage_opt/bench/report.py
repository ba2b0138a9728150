"""Tables (and, through :mod:`coverage_opt.plotting.bench`, figures) from a bench result document.

The report of issue 7 calls :func:`bench_tables` / :func:`add_bench_section` with a result JSON
written by ``coverage-opt bench``; nothing here runs a benchmark.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from coverage_opt.bench.tables import (
    BUILDERS,
    Table,
    fmt,
    limits_tables,
    route_tables,
    scaling_tables,
    solver_tables,
)

__all__ = [
    "Table",
    "load_results",
    "find_results",
    "bench_tables",
    "bench_pages",
    "section_bench",
    "summary_text",
    "markdown_text",
    "machine_text",
    "scaling_tables",
    "solver_tables",
    "limits_tables",
    "route_tables",
]


def load_results(path: str | Path) -> dict[str, Any]:
    """Read a bench result JSON (see :mod:`coverage_opt.bench.run`)."""
    return json.loads(Path(path).read_text())


def find_results(*dirs: str | Path) -> dict[str, Any] | None:
    """The newest bench result in ``dirs`` (default ``reports/bench``), or None.

    Every ``bench-*.json`` with the result schema is a candidate; the newest by its recorded
    ``machine.timestamp`` (file modification time when absent) is returned, with
    ``source_file`` set to its path and ``source_candidates`` to the number of candidates. After
    ``coverage-opt bench`` has run on this machine its result is the newest, so the report shows
    this machine's numbers instead of the committed reference run.
    """
    from coverage_opt.bench.run import SCHEMA

    found: list[tuple[str, float, Path, dict[str, Any]]] = []
    for d in dirs or ("reports/bench",):
        d = Path(d)
        if not d.is_dir():
            continue
        for path in d.glob("bench-*.json"):
            try:
                doc = load_results(path)
            except (OSError, UnicodeDecodeError, json.JSONDecodeError):
                continue
            if isinstance(doc, dict) and doc.get("schema") == SCHEMA:
                stamp = str((doc.get("machine") or {}).get("timestamp") or "")
                found.append((stamp, path.stat().st_mtime, path, doc))
    if not found:
        return None
    found.sort(key=lambda f: (f[0], f[1]))
    _, _, path, doc = found[-1]
    doc.setdefault("source_file", str(path))
    doc["source_candidates"] = len(found)
    return doc


def _committed(path: Path) -> bool | None:
    """Whether ``path`` is tracked by git and unmodified (``None``: not in a git checkout)."""
    import subprocess

    try:
        tracked = subprocess.run(
            ["git", "-C", str(path.parent), "ls-files", "--error-unmatch", path.name],
            capture_output=True, text=True, timeout=5,
        )
        if tracked.returncode != 0:
            return False if "not a git repository" not in tracked.stderr else None
        diff = subprocess.run(
            ["git", "-C", str(path.parent), "diff", "--quiet", "HEAD", "--", path.name],
            capture_output=True, timeout=5,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return diff.returncode == 0


def source_line(doc: Mapping[str, Any]) -> str:
    """The bench section's first line: which machine and commit, and whether it is this one.

    Compares the result's CPU model, logical core count and RAM with this machine's; names the
    file and says whether it is the reference run committed with the repository.
    """
    from coverage_opt.bench.machine import cpu_info, memory_total_bytes

    m = doc.get("machine", {})
    cpu = m.get("cpu", {})
    here = cpu_info()
    ram = m.get("memory_total_bytes")
    here_ram = memory_total_bytes()
    same = (
        cpu.get("model") == here.get("model")
        and cpu.get("logical_cores") == here.get("logical_cores")
        and (ram is None or here_ram is None or abs(ram - here_ram) <= 0.02 * max(ram, 1))
    )
    commit = str(m.get("git_commit") or "unknown")
    src = doc.get("source_file")
    committed = _committed(Path(src)) if src else None
    what = (
        "the reference run committed with the repository"
        if committed
        else "a result of coverage-opt bench"
    )
    where = (
        "the same CPU model, core count and RAM as this machine"
        if same
        else "NOT this machine: run `coverage-opt bench` to measure this one"
    )
    return (
        f"Measured on {cpu.get('model') or 'an unknown CPU'} ({cpu.get('logical_cores')} "
        f"logical cores, {'-' if ram is None else f'{ram / 2**30:.0f} GiB'}) at commit "
        f"{commit[:12]}, {m.get('timestamp')} ({doc.get('profile')} profile): {what} "
        f"({src}, newest of {doc.get('source_candidates', 1)} result files), {where}."
    )


def machine_text(machine: Mapping[str, Any]) -> str:
    """One paragraph describing the machine of a result document."""
    cpu = machine.get("cpu", {})
    pk = machine.get("packages", {})
    ram = machine.get("memory_total_bytes")
    threads = {k: v for k, v in machine.get("thread_env", {}).items() if v is not None}
    blas = machine.get("blas", {}).get("blas", {})
    return (
        f"{cpu.get('model')} ({cpu.get('mhz')} MHz), {cpu.get('usable_cores')} usable of "
        f"{cpu.get('logical_cores')} logical cores, "
        f"{'-' if ram is None else f'{ram / 2**30:.1f} GiB'} RAM; {machine.get('platform')}; "
        f"Python {machine.get('python')}; "
        + ", ".join(f"{k} {v}" for k, v in pk.items() if v is not None)
        + f"; BLAS {blas.get('name', '?')} {blas.get('version', '')}; thread env "
        + (", ".join(f"{k}={v}" for k, v in threads.items()) or "unset")
        + f"; load average {machine.get('load_average')}"
        + f"; commit {machine.get('git_commit')}; {machine.get('timestamp')}"
    )


def bench_tables(doc: Mapping[str, Any]) -> list[Table]:
    """Every table of a result document, in report order (suites that did not run are absent)."""
    tables: list[Table] = []
    suites = doc.get("suites", {})
    for name, builder in BUILDERS:
        if name in suites:
            tables.extend(builder(suites[name]["results"]))
    targets = doc.get("targets", [])
    if targets:
        tables.append(
            Table(
                "Targets",
                ["target", "value", "bound", "met"],
                [
                    [t["name"], fmt(t["value"]), f"{t['op']} {fmt(t['bound'])}", fmt(t["met"])]
                    for t in targets
                ],
            )
        )
    if doc.get("skipped"):
        tables.append(
            Table("Skipped", ["part", "reason"], [[k, v] for k, v in doc["skipped"].items()])
        )
    return tables


def markdown_text(doc: Mapping[str, Any]) -> str:
    """The machine paragraph and every table in Markdown (for ``docs/benchmarks.md``)."""
    parts = [f"Machine ({doc.get('profile')} profile): " + machine_text(doc.get("machine", {}))]
    parts += [t.to_markdown() for t in bench_tables(doc)]
    return "\n\n".join(parts)


def summary_text(doc: Mapping[str, Any]) -> str:
    """Plain-text summary of a result document: machine, every table."""
    parts = [f"bench ({doc.get('profile')} profile) on " + machine_text(doc.get("machine", {}))]
    parts += [t.to_text() for t in bench_tables(doc)]
    return "\n\n".join(parts)


def section_bench(ctx: Any) -> list[Any] | None:
    """Report section builder (issue 7's ``SectionBuilder`` signature): the benchmark pages.

    Looks for a result document (:func:`find_results`) in ``<base_dir>/bench`` and
    ``<base_dir>/../bench`` (the records' folder, e.g. ``reports/<experiment>/``, and its
    parent: ``coverage-opt bench`` writes ``reports/bench/`` by default); returns ``None`` when
    there is none (the section is then omitted). Register it in
    ``coverage_opt.experiments.sections.STAGE_SECTIONS`` as
    ``("bench", "Benchmarks: scaling, solver ratios, limits", section_bench)``.
    """
    base = Path(getattr(ctx, "base_dir", "."))
    doc = find_results(base / "bench", base.parent / "bench")
    return None if doc is None else bench_pages(doc)


def _numeric(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _page_table(t: Table) -> Any:
    """A :class:`Table` as a report table (first column repeated in column groups)."""
    from coverage_opt.experiments.pages import Column
    from coverage_opt.experiments.pages import Table as PageTable

    columns = []
    for k, h in enumerate(t.header):
        cells = [str(r[k]) for r in t.rows]
        numeric = bool(cells) and all(_numeric(c) or c == "-" for c in cells)
        columns.append(
            Column(
                h.replace(" [", "\n[", 1) if len(h) > 12 else h,
                key=k == 0,
                align="right" if numeric and k > 0 else "left",
                wrap=48,
            )
        )
    return PageTable(columns, t.rows, heading=t.title, notes=[t.note] if t.note else ())


def _figures_caption(suites: Mapping[str, Any]) -> str:
    """What the figure page shows, from the numbers."""
    parts = []
    growth = [g.get("total") for g in suites.get("scaling", {}).get("results", {}).get(
        "growth", []) if g.get("total") is not None]
    if growth:
        parts.append(
            f"cover + patrol time grows by {min(growth):.3g}-{max(growth):.3g} x per decade of "
            "disks (10 x = linear, dotted)"
        )
    cells = suites.get("solvers", {}).get("results", {}).get("cells", [])
    for other in ("ipopt", "socp"):
        vals = [c["ratios"].get(f"{other}_over_interval.replan") for c in cells]
        vals = [v for v in vals if v is not None]
        if vals:
            parts.append(f"{other} takes {min(vals):.3g}-{max(vals):.3g} x interval's time "
                         "per re-plan")
    dub = suites.get("limits", {}).get("results", {}).get("dubins")
    if dub:
        med = (dub.get("summary", {}).get("dubins") or {}).get("median")
        if med is not None:
            parts.append(f"the median executed leg is {med:.3g} x its shortest Dubins path")
    if not parts:
        return "Benchmark figures."
    text = "; ".join(parts) + "."
    return text[0].upper() + text[1:]


def _kershner_caption(rows: Sequence[Mapping[str, Any]]) -> str:
    complete = [r["ratio_to_kershner"] for r in rows if r["complete"]]
    incomplete = [r["ratio_to_kershner"] for r in rows if not r["complete"]]
    text = (
        f"Complete covers (filled markers, {len(complete)}) lie at "
        f"{min(complete):.3f}-{max(complete):.3f} x Kershner's density (1, dotted)"
        if complete
        else "No complete cover"
    )
    if incomplete:
        below = sum(1 for v in incomplete if v < 1.0)
        text += (f"; {below} of the {len(incomplete)} incomplete covers (hollow) fall below it, "
                 "which only an incomplete cover can")
    return text + "."


def bench_pages(doc: Mapping[str, Any]) -> list[Any]:
    """Report pages (matplotlib Figures, A4 landscape) of a result document: tables, figures.

    The first line (the subtitle) says which machine and commit the numbers come from
    (:func:`source_line`). For the PDF report: ``for fig in bench_pages(load_results(path)):
    pdf.savefig(fig)``.
    """
    import matplotlib.ticker as mticker

    from coverage_opt.experiments.pages import Paragraph, figure_page, flow_pages
    from coverage_opt.plotting import bench as pb

    suites = doc.get("suites", {})
    first = source_line(doc)
    items: list[Any] = [
        Paragraph("Machine: " + machine_text(doc.get("machine", {})), fontsize=8, color="0.3")
    ]
    items += [_page_table(t) for t in bench_tables(doc)]
    pages = flow_pages("Benchmarks: scaling, solver ratios, distance to the limits", items,
                       subtitle=first)
    panels: list[tuple[str, Any]] = []
    if "scaling" in suites:
        res = suites["scaling"]["results"]
        panels.append(("time per stage against the number of disks",
                       lambda ax, r=res: pb.draw_scaling(ax, r, "time")))
        panels.append(("peak memory against the number of disks",
                       lambda ax, r=res: pb.draw_scaling(ax, r, "memory")))
    if "solvers" in suites and suites["solvers"]["results"].get("cells"):
        res = suites["solvers"]["results"]
        panels.append(("ipopt and socp time per re-plan over interval's",
                       lambda ax, r=res: pb.draw_speedups(ax, r)))
    if "limits" in suites:
        res = suites["limits"]["results"]
        if res.get("dubins"):
            panels.append(("executed leg length over the shortest car path",
                           lambda ax, r=res: pb.draw_dubins(ax, r)))
    if panels:
        fig = figure_page("Benchmarks: figures", _figures_caption(suites), first)
        n = len(panels)
        axes = fig.subplots(2 if n > 2 else 1, 2 if n > 1 else 1, squeeze=False).ravel()
        for ax, (title, draw) in zip(axes, panels, strict=False):
            draw(ax)
            ax.set_title(title, fontsize=9)
            for axis in (ax.xaxis, ax.yaxis):
                if axis.get_scale() == "log":
                    axis.set_minor_formatter(mticker.NullFormatter())
        for ax in axes[len(panels):]:
            ax.set_visible(False)
        pages.append(fig)
    if "limits" in suites and suites["limits"]["results"].get("kershner"):
        fig = figure_page(
            "Benchmarks: disk count against Kershner's limit",
            _kershner_caption(suites["limits"]["results"]["kershner"]),
            first,
        )
        ax = fig.subplots()
        pb.draw_kershner(ax, suites["limits"]["results"])
        ax.set_title("N pi R_c^2 / area / 1.2092 against region size, per mode and region",
                     fontsize=9)
        ax.xaxis.set_minor_formatter(mticker.NullFormatter())
        pages.append(fig)
    return pages
