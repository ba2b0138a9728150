"""Tables (and, through :mod:`coverage_opt.plotting.bench`, figures) from a bench result document.

The report of issue 7 calls :func:`bench_tables` / :func:`add_bench_section` with a result JSON
written by ``coverage-opt bench``; nothing here runs a benchmark.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

__all__ = ["Table", "load_results", "bench_tables", "summary_text", "machine_text"]


def load_results(path: str | Path) -> dict[str, Any]:
    """Read a bench result JSON (see :mod:`coverage_opt.bench.run`)."""
    return json.loads(Path(path).read_text())


class Table:
    """A titled table of strings: ``title``, ``header`` (list), ``rows`` (list of lists)."""

    __slots__ = ("title", "header", "rows", "note")

    def __init__(self, title: str, header: list[str], rows: list[list[str]], note: str = ""):
        self.title, self.header, self.rows, self.note = title, header, rows, note

    def to_text(self) -> str:
        """Fixed-width plain text."""
        cols = [self.header, *self.rows]
        widths = [max(len(str(r[i])) for r in cols) for i in range(len(self.header))]
        line = lambda r: "  ".join(str(c).rjust(w) for c, w in zip(r, widths, strict=True))  # noqa: E731
        out = [self.title, line(self.header), "  ".join("-" * w for w in widths)]
        out += [line(r) for r in self.rows]
        if self.note:
            out.append(self.note)
        return "\n".join(out)

    def to_markdown(self) -> str:
        """GitHub-flavoured Markdown."""
        out = [f"**{self.title}**", "", "| " + " | ".join(self.header) + " |"]
        out.append("|" + "---|" * len(self.header))
        out += ["| " + " | ".join(str(c) for c in r) + " |" for r in self.rows]
        if self.note:
            out += ["", self.note]
        return "\n".join(out)


def _fmt(x: Any, spec: str = ".3g") -> str:
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int | float):
        return format(x, spec)
    return str(x)


def _mib(b: Any) -> str:
    return "-" if b is None else f"{b / 2**20:.1f}"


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
        + f"; commit {machine.get('git_commit')}; {machine.get('timestamp')}"
    )


def bench_tables(doc: Mapping[str, Any]) -> list[Table]:
    """Every table of a result document, in report order (suites that did not run are absent)."""
    tables: list[Table] = []
    suites = doc.get("suites", {})
    for name, builder in _BUILDERS:
        if name in suites:
            tables.extend(builder(suites[name]["results"]))
    targets = doc.get("targets", [])
    if targets:
        tables.append(
            Table(
                "Targets",
                ["target", "value", "bound", "met"],
                [
                    [t["name"], _fmt(t["value"]), f"{t['op']} {_fmt(t['bound'])}", _fmt(t["met"])]
                    for t in targets
                ],
            )
        )
    if doc.get("skipped"):
        tables.append(
            Table("Skipped", ["part", "reason"], [[k, v] for k, v in doc["skipped"].items()])
        )
    return tables


def summary_text(doc: Mapping[str, Any]) -> str:
    """Plain-text summary of a result document: machine, every table."""
    parts = [f"bench ({doc.get('profile')} profile) on " + machine_text(doc.get("machine", {}))]
    parts += [t.to_text() for t in bench_tables(doc)]
    return "\n\n".join(parts)


_BUILDERS: list[tuple[str, Any]] = []
