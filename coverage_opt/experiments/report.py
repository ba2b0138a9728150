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
``safety``       collisions per cell by the oracle's class, R_m trend         -- kind ``simulate``
``corrections``  the corrections to the seed (package data, from ERRATA.md)   -- always
``environment``  appendix: versions, host, runs per kind, elapsed and worker time -- always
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
    "report_figures",
    "run_time_summary",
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


def _parse_time(stamp: Any) -> float | None:
    """UTC ISO 8601 stamp of a record's timings -> POSIX seconds (``None`` if absent/bad)."""
    import datetime as dt

    if not isinstance(stamp, str) or not stamp:
        return None
    try:
        return dt.datetime.fromisoformat(stamp).timestamp()
    except ValueError:
        return None


def run_time_summary(records: Sequence[dict[str, Any]]) -> dict[str, float]:
    """Elapsed and worker time of recorded runs [s].

    ``elapsed_s`` is the length of the union of the runs' ``[started, finished]`` intervals
    (the time during which at least one run was executing: the real duration of one
    invocation, without the gaps between resumed ones); ``worker_s`` is the sum of the runs'
    ``wall_s`` (more than ``elapsed_s`` when runs executed in parallel).
    """
    spans = []
    worker = 0.0
    for r in records:
        t = r.get("timings") or {}
        worker += float(t.get("wall_s") or 0.0)
        a, b = _parse_time(t.get("started")), _parse_time(t.get("finished"))
        if a is not None and b is not None and b >= a:
            spans.append((a, b))
    spans.sort()
    elapsed = 0.0
    cur_a = cur_b = None
    for a, b in spans:
        if cur_b is None or a > cur_b:
            if cur_b is not None and cur_a is not None:
                elapsed += cur_b - cur_a
            cur_a, cur_b = a, b
        else:
            cur_b = max(cur_b, b)
    if cur_a is not None and cur_b is not None:
        elapsed += cur_b - cur_a
    return {"elapsed_s": elapsed, "worker_s": worker}


def _section_environment(ctx: ReportContext) -> list[Any]:
    """Appendix: versions and host (one column per distinct environment), runs per kind."""
    from coverage_opt.experiments.pages import Column, Paragraph, Table, flow_pages, fmt
    from coverage_opt.experiments.progress import format_duration

    envs: dict[str, dict[str, Any]] = {}
    for rec in ctx.records:
        env = rec.get("env")
        if env:
            envs.setdefault(json.dumps(env, sort_keys=True), env)
    env_list = list(envs.values())
    keys: list[tuple[str, str]] = []
    for env in env_list:
        for group in ("versions", "host"):
            for k in env.get(group, {}):
                if (group, k) not in keys:
                    keys.append((group, k))
    env_rows = [
        [k if group == "versions" else f"host: {k}"]
        + [fmt(env.get(group, {}).get(k)) for env in env_list]
        for group, k in keys
    ]
    env_cols = [Column("item", key=True)] + [
        Column(f"environment {i + 1}" if len(env_list) > 1 else "value", wrap=60)
        for i in range(len(env_list))
    ]
    groups: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in ctx.records:
        groups[(str(r.get("kind", "?")), fmt(r.get("solver")))].append(r)
    run_rows = []
    for (kind, solver), recs in sorted(groups.items()):
        seeds = sorted({int(r["seed"]) for r in recs if r.get("seed") is not None})
        times = run_time_summary(recs)
        finished = [str((r.get("timings") or {}).get("finished", ""))[:19] for r in recs]
        run_rows.append(
            [
                kind,
                solver,
                len(recs),
                ", ".join(map(str, seeds)) if seeds else "–",
                format_duration(times["worker_s"]),
                max(finished).replace("T", " ") if finished else "–",
            ]
        )
    total = run_time_summary(ctx.records)
    summary = (
        f"Experiment {ctx.experiment!r}: {len(ctx.records)} recorded runs. Elapsed time "
        f"{format_duration(total['elapsed_s'])} (first start to last finish, gaps between "
        f"invocations left out); worker time {format_duration(total['worker_s'])} (the runs' "
        "wall times added up: more than the elapsed time when runs executed in parallel)."
    )
    return flow_pages(
        "Appendix: environment, runs and timings",
        [
            Paragraph(summary),
            Table(
                env_cols,
                env_rows,
                heading="Package versions and host of the recorded runs",
            ),
            Table(
                [
                    Column("kind", key=True),
                    Column("solver"),
                    Column("runs", align="right"),
                    Column("seeds", wrap=40),
                    Column("worker time", align="right"),
                    Column("last finished (UTC)"),
                ],
                run_rows,
                heading="Runs by kind and solver",
                notes=[
                    "Every run record (JSON lines) holds its id, seed, parameters, scenario, "
                    "versions, host and timings; this report is built from those records only. "
                    "The list of every run (id, kind, solver, seed, wall time) is in report.json "
                    "beside this PDF."
                ],
            ),
        ],
    )


def _run_list(records: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per run: id, kind, solver, seed, wall time and finish time (for report.json)."""
    return [
        {
            "run_id": r.get("run_id"),
            "kind": r.get("kind"),
            "solver": r.get("solver"),
            "seed": r.get("seed"),
            "wall_s": (r.get("timings") or {}).get("wall_s"),
            "finished": (r.get("timings") or {}).get("finished"),
        }
        for r in records
    ]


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
        ("environment", "Appendix: environment, runs and timings", _section_environment),
    ]


_OMITTED_WHY = {
    "density": "no density record",
    "cover": "no cover_modes / square_cover record",
    "patrol": "no patrol record",
    "trajectory": "no segment record",
    "solvers": "no compare record",
    "dynamic": "no simulate record",
    "lanes": "no lanes_compare record (experiments/lanes_comparison.toml)",
    "bench": "no result of coverage-opt bench in OUT/bench/ (run it to add the section)",
}


def _title_page(ctx: ReportContext, built: Sequence[BuiltSection], omitted: Sequence[str]) -> Any:
    from coverage_opt import __version__
    from coverage_opt.experiments.pages import Paragraph, flow_pages

    intro = (
        "Pipeline: region -> hexagonal disk cover with an exact certificate -> spiral patrol "
        "through the disk centres -> chained-form polynomial legs with one free coefficient a6, "
        "chosen by three solvers (closed-form interval method, CasADi/IPOPT, cvxpy/Clarabel "
        "SOCP) and re-planned every Ts among moving obstacles -> closed-loop simulation. Every "
        "number in this report comes from the recorded runs; the corrected forms of the seed "
        "paper's equations are used throughout (see 'Corrections')."
    )
    contents = [Paragraph(intro, fontsize=10), Paragraph("Contents", fontsize=13, bold=True)]
    for s in built:
        pages = f"{s.first_page}" + (f"-{s.first_page + s.pages - 1}" if s.pages > 1 else "")
        contents.append(Paragraph(f"p. {pages}   {s.title}", fontsize=11))
    if omitted:
        contents.append(
            Paragraph(
                "Not in this report: "
                + "; ".join(f"{k} ({_OMITTED_WHY.get(k, 'no records')})" for k in omitted)
                + ".",
                fontsize=9,
                color="0.3",
            )
        )
    figs = flow_pages(
        "coverage_opt: coverage patrol of a car-like robot among moving obstacles",
        contents,
        subtitle=f"Report built {time.strftime('%Y-%m-%d %H:%M:%S %Z')} by coverage-opt "
        f"{__version__} from the {len(ctx.records)} recorded runs of experiment "
        f"{ctx.experiment!r}.",
    )
    return figs[0]


def report_figures(
    ctx: ReportContext,
) -> tuple[list[BuiltSection], list[str], list[Any]]:
    """Build every page of the report: ``(sections built, sections omitted, figures)``.

    The figures are in page order, title page first, each with its page footer drawn.
    """
    from coverage_opt.errors import CoverageOptError
    from coverage_opt.experiments.pages import FOOTER_Y
    from coverage_opt.experiments.records import RecordsError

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
                f"the records of experiment {ctx.experiment!r} for section {key!r} do not have "
                f"the fields it needs ({type(exc).__name__}: {' '.join(str(exc).split())[:200]})"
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
    all_figs = [_title_page(ctx, built, omitted)] + [f for _, _, figs in built_pages for f in figs]
    for i, fig in enumerate(all_figs, start=1):
        fig.text(
            0.97,
            FOOTER_Y,
            f"coverage_opt report - page {i}/{total}",
            fontsize=7,
            ha="right",
            color="0.4",
        )
    return built, omitted, all_figs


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
        Where to write the PDF; ``report.json`` (the manifest of built sections and the list of
        runs) goes beside it.
    experiment : str, optional
        Name shown in the report (default: the records file's stem).

    Returns
    -------
    ReportResult
    """
    from matplotlib.backends.backend_pdf import PdfPages

    from coverage_opt.errors import InvalidParameterError
    from coverage_opt.experiments.records import read_records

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
    built, omitted, all_figs = report_figures(ctx)
    out_pdf = Path(out_pdf)
    out_pdf.parent.mkdir(parents=True, exist_ok=True)
    tmp = out_pdf.with_name(out_pdf.name + ".tmp")
    with PdfPages(tmp) as pdf:
        for fig in all_figs:
            pdf.savefig(fig)
        info = pdf.infodict()
        info["Title"] = "coverage_opt report"
        info["Subject"] = f"experiment {ctx.experiment}"
    os.replace(tmp, out_pdf)
    result = ReportResult(
        pdf=out_pdf,
        manifest=out_pdf.with_suffix(".json"),
        pages=len(all_figs),
        sections=tuple(built),
        omitted=tuple(omitted),
        build_s=time.perf_counter() - t0,
    )
    with open(result.manifest, "w") as fh:
        json.dump(
            result.as_dict()
            | {"records": str(records_file), "runs": _run_list(records)}
            | {"run_time": run_time_summary(records)},
            fh,
            indent=2,
        )
        fh.write("\n")
    return result
