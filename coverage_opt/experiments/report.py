"""The PDF report, built from recorded results only (so it can be rebuilt without re-running).

:func:`build_report` reads the records of one experiment (JSON lines written by
:func:`~coverage_opt.experiments.runner.run_experiment`, plus their artifacts) and writes a PDF
with :class:`matplotlib.backends.backend_pdf.PdfPages`. Each section is built only when the
records it needs are present; the returned :class:`ReportResult` (and the ``report.json`` written
beside the PDF) lists the sections built, their pages and the page count.

Sections, in order (builders listed by :func:`sections`):

``density``      Theorem 1 density table and figure (finite-size gap)        -- kind ``density``
``cover``        cover modes comparison, unit-square table   -- ``cover_modes``, ``square_cover``
``patrol``       patrol figure and metrics                                    -- kind ``patrol``
``trajectory``   a leg with obstacles, executed through the model             -- kind ``segment``
``solvers``      the three-solver comparison tables and plots                 -- kind ``compare``
``dynamic``      dynamic patrol runs: snapshots, coverage and clearance       -- kind ``simulate``
``corrections``  the corrections to the seed (package data, from ERRATA.md)   -- always
``environment``  versions, host, seeds and timings of the recorded runs      -- always
"""

from __future__ import annotations

import json
import os
import time
from collections import defaultdict
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = [
    "BuiltSection",
    "ReportResult",
    "ReportContext",
    "sections",
    "build_report",
    "load_corrections",
]


@dataclass(frozen=True, slots=True)
class BuiltSection:
    """One section of a built report: key, title, first page (1-based) and number of pages."""

    key: str
    title: str
    first_page: int
    pages: int


@dataclass(frozen=True, slots=True)
class ReportResult:
    """What :func:`build_report` wrote."""

    pdf: Path
    manifest: Path
    pages: int
    sections: tuple[BuiltSection, ...]
    omitted: tuple[str, ...]
    build_s: float

    def as_dict(self) -> dict[str, Any]:
        return {
            "pdf": str(self.pdf),
            "pages": self.pages,
            "sections": [
                {"key": s.key, "title": s.title, "first_page": s.first_page, "pages": s.pages}
                for s in self.sections
            ],
            "omitted": list(self.omitted),
            "build_s": self.build_s,
        }


@dataclass(slots=True)
class ReportContext:
    """The recorded results a section builder may use."""

    records: list[dict[str, Any]]
    base_dir: Path
    experiment: str
    by_kind: dict[str, list[dict[str, Any]]] = field(default_factory=dict)
    _cache: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        groups: dict[str, list[dict[str, Any]]] = defaultdict(list)
        for rec in self.records:
            groups[rec.get("kind", "?")].append(rec)
        self.by_kind = dict(groups)

    def kind(self, name: str) -> list[dict[str, Any]]:
        """Records of one kind, in file order."""
        return self.by_kind.get(name, [])

    def artifact(self, record: dict[str, Any]) -> dict[str, Any] | None:
        """The artifact of a record (``None`` if it has none or the file is missing)."""
        rel = record.get("artifact")
        if not rel:
            return None
        if rel not in self._cache:
            from coverage_opt.experiments.records import RecordsError
            from coverage_opt.fileio import read_json

            path = self.base_dir / rel
            if not path.is_file():
                return None
            self._cache[rel] = read_json(path, "artifact", error=RecordsError)
        return self._cache[rel]


SectionBuilder = Callable[[ReportContext], list[Any] | None]


# --------------------------------------------------------------------------------------------
# always-present sections


def load_corrections() -> dict[str, Any]:
    """The corrections table shipped as package data (``coverage_opt/data/corrections.toml``)."""
    import tomllib
    from importlib import resources

    text = (resources.files("coverage_opt") / "data" / "corrections.toml").read_text()
    return tomllib.loads(text)


def _section_corrections(ctx: ReportContext) -> list[Any]:
    from coverage_opt.experiments.pages import Column, table_pages

    data = load_corrections()
    rows = [(c["where"], c["printed"], c["corrected"], c["why"]) for c in data["correction"]]
    notes = ["Other readings:"] + [f"- {r['text']}" for r in data.get("reading", [])]
    notes.append(
        f"Source: {data['source']} (the project's errata of the seed paper); the table is shipped "
        "in coverage_opt/data/corrections.toml and every stage implements the corrected form."
    )
    return table_pages(
        "Corrections to the seed paper",
        [
            Column("where", 1.1, 18),
            Column("as printed", 2.4, 42),
            Column("corrected (implemented)", 3.6, 62),
            Column("why", 2.9, 50),
        ],
        rows,
        subtitle="Every formula below is implemented in its corrected form.",
        notes=notes,
    )


def _section_environment(ctx: ReportContext) -> list[Any]:
    from coverage_opt.experiments.pages import Column, fmt, table_pages
    from coverage_opt.experiments.progress import format_duration

    envs: dict[str, dict[str, Any]] = {}
    for rec in ctx.records:
        env = rec.get("env")
        if env:
            envs.setdefault(json.dumps(env, sort_keys=True), env)
    pages: list[Any] = []
    env_rows: list[tuple[str, str]] = []
    for k, env in enumerate(envs.values()):
        tag = f"[{k + 1}] " if len(envs) > 1 else ""
        for pkg, ver in env.get("versions", {}).items():
            env_rows.append((f"{tag}{pkg}", fmt(ver)))
        for key, val in env.get("host", {}).items():
            env_rows.append((f"{tag}host.{key}", fmt(val)))
    wall = sum(float(r.get("timings", {}).get("wall_s", 0.0)) for r in ctx.records)
    by_kind: dict[str, float] = defaultdict(float)
    for r in ctx.records:
        by_kind[r.get("kind", "?")] += float(r.get("timings", {}).get("wall_s", 0.0))
    notes = [
        f"Experiment {ctx.experiment!r}: {len(ctx.records)} recorded runs, "
        f"{format_duration(wall)} of run wall time in total ("
        + ", ".join(f"{k}: {v:.1f} s" for k, v in sorted(by_kind.items()))
        + ").",
        "Every run record (JSON lines) holds its seed, parameters, scenario, versions, host and "
        "timings; this report is built from those records only.",
    ]
    pages += table_pages(
        "Environment",
        [Column("item", 1.0, 40), Column("value", 3.0, 110)],
        env_rows,
        subtitle="Package versions and host of the recorded runs.",
        notes=notes,
    )
    seed_rows = [
        (
            r["run_id"],
            r.get("kind"),
            fmt(r.get("solver")),
            fmt(r.get("seed")),
            fmt(r.get("timings", {}).get("wall_s")),
            r.get("timings", {}).get("finished", "")[:19],
        )
        for r in ctx.records
    ]
    pages += table_pages(
        "Runs, seeds and timings",
        [
            Column("run id", 4.6, 80),
            Column("kind", 1.0),
            Column("solver", 0.8),
            Column("seed", 0.6, align="right"),
            Column("wall [s]", 0.8, align="right"),
            Column("finished (UTC)", 1.5),
        ],
        seed_rows,
        fontsize=7.0,
    )
    return pages


# --------------------------------------------------------------------------------------------
# assembly


def _stage_sections() -> list[tuple[str, str, SectionBuilder]]:
    from coverage_opt.experiments.sections import STAGE_SECTIONS

    return STAGE_SECTIONS


def sections() -> list[tuple[str, str, SectionBuilder]]:
    """All section builders in report order: ``(key, title, builder)``."""
    return [
        *_stage_sections(),
        ("corrections", "Corrections to the seed paper", _section_corrections),
        ("environment", "Environment, seeds and timings", _section_environment),
    ]


def _title_page(ctx: ReportContext, built: Sequence[BuiltSection], omitted: Sequence[str]) -> Any:
    from coverage_opt import __version__
    from coverage_opt.experiments.pages import new_page

    fig = new_page(
        "coverage_opt: coverage patrol of a car-like robot among moving obstacles",
        f"Report built {time.strftime('%Y-%m-%d %H:%M:%S %Z')} by coverage-opt {__version__} "
        f"from the {len(ctx.records)} recorded runs of experiment {ctx.experiment!r}.",
    )
    intro = (
        "Pipeline: region -> hexagonal disk cover with an exact certificate -> spiral patrol "
        "through the disk centres -> chained-form polynomial legs with one free coefficient a6, "
        "chosen by three solvers (closed-form interval method, CasADi/IPOPT, cvxpy/Clarabel "
        "SOCP) and re-planned every Ts among moving obstacles -> closed-loop simulation. Every "
        "number in this report comes from the recorded runs; the corrected forms of the seed "
        "paper's equations are used throughout (see 'Corrections')."
    )
    import textwrap

    y = 0.86
    for line in textwrap.wrap(intro, 140):
        fig.text(0.05, y, line, fontsize=10, va="top")
        y -= 0.03
    y -= 0.03
    fig.text(0.05, y, "Contents", fontsize=13, fontweight="bold", va="top")
    y -= 0.045
    for s in built:
        fig.text(0.07, y, s.title, fontsize=11, va="top")
        fig.text(
            0.75,
            y,
            f"page {s.first_page}" + (f"-{s.first_page + s.pages - 1}" if s.pages > 1 else ""),
            fontsize=11,
            va="top",
        )
        y -= 0.035
    return fig


def build_report(
    records_file: str | os.PathLike[str],
    out_pdf: str | os.PathLike[str],
    *,
    experiment: str | None = None,
) -> ReportResult:
    """Build the PDF report from a records file (and its ``artifacts/`` folder).

    Parameters
    ----------
    records_file : path
        JSON-lines records of one experiment.
    out_pdf : path
        Where to write the PDF; ``report.json`` (the manifest of built sections) goes beside it.
    experiment : str, optional
        Name shown in the report (default: the records file's stem).

    Returns
    -------
    ReportResult
    """
    from matplotlib.backends.backend_pdf import PdfPages

    from coverage_opt.errors import CoverageOptError, InvalidParameterError
    from coverage_opt.experiments.records import RecordsError, read_records

    t0 = time.perf_counter()
    records_file = Path(records_file)
    if not records_file.is_file():
        raise InvalidParameterError(
            f"no records file {records_file}: run the experiment first (coverage-opt run / report "
            "without --rebuild-only)"
        )
    records = read_records(records_file)
    ctx = ReportContext(
        records=records,
        base_dir=records_file.parent,
        experiment=experiment or records_file.stem,
    )
    built_pages: list[tuple[str, str, list[Any]]] = []
    omitted: list[str] = []
    for key, title, builder in sections():
        try:
            figs = builder(ctx)
        except (KeyError, TypeError, ValueError, IndexError, AttributeError) as exc:
            if isinstance(exc, CoverageOptError):
                raise
            # records are input: a field of the wrong type or shape is a records error
            raise RecordsError(
                f"{records_file}: the records of section {key!r} do not have the fields it "
                f"needs ({type(exc).__name__}: {' '.join(str(exc).split())[:200]})"
            ) from exc
        if figs:
            built_pages.append((key, title, figs))
        else:
            omitted.append(key)
    built: list[BuiltSection] = []
    page = 2  # page 1: title and contents
    for key, title, figs in built_pages:
        built.append(BuiltSection(key=key, title=title, first_page=page, pages=len(figs)))
        page += len(figs)
    total = page - 1
    out_pdf = Path(out_pdf)
    out_pdf.parent.mkdir(parents=True, exist_ok=True)
    tmp = out_pdf.with_name(out_pdf.name + ".tmp")
    all_figs = [_title_page(ctx, built, omitted)] + [f for _, _, figs in built_pages for f in figs]
    with PdfPages(tmp) as pdf:
        for i, fig in enumerate(all_figs, start=1):
            fig.text(
                0.97,
                0.02,
                f"coverage_opt report - page {i}/{total}",
                fontsize=7,
                ha="right",
                color="0.4",
            )
            pdf.savefig(fig)
        info = pdf.infodict()
        info["Title"] = "coverage_opt report"
        info["Subject"] = f"experiment {ctx.experiment}"
    os.replace(tmp, out_pdf)
    result = ReportResult(
        pdf=out_pdf,
        manifest=out_pdf.with_suffix(".json"),
        pages=total,
        sections=tuple(built),
        omitted=tuple(omitted),
        build_s=time.perf_counter() - t0,
    )
    with open(result.manifest, "w") as fh:
        json.dump(result.as_dict() | {"records": str(records_file)}, fh, indent=2)
        fh.write("\n")
    return result
