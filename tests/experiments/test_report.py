"""Report: built from records only, sections listed in report.json; the report command."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from coverage_opt.cli import main
from coverage_opt.experiments.report import load_corrections
from coverage_opt.experiments.spec import load_experiment

ROOT = Path(__file__).resolve().parents[2]
ERRATA = ROOT.parent / "shared" / "seed" / "ERRATA.md"

SMALL = """
[experiment]
name = "small"

[[sweep]]
kind = "density"
params = {sizes = [1, 3, 10, 30], aspects = [1, 2], check_limit = 500}

[[sweep]]
kind = "cover_modes"
params = {regions = ["triangle", "L-shape"], radius = 6.0, min_options = {time_limit = 2.0}}

[[sweep]]
kind = "square_cover"
params = {ns = [1, 2, 3], min_options = {time_limit = 2.0}}

[[sweep]]
kind = "patrol"
params = {regions = ["triangle", "L-shape"], radius = 6.0}

[[sweep]]
kind = "segment"
scenarios = ["builtin:segment_movers.toml"]
params = {dt = 0.05}

[[sweep]]
kind = "compare"
solvers = ["interval"]
grid = {case = [0]}

[[sweep]]
kind = "simulate"
scenarios = ["field.toml"]
seeds = [0, 1]
"""

FIELD = """
name = "tiny-field"
[robot]
wheelbase = 0.6
radius = 0.4
max_steer = 0.7
speed = 1.0
sensing_radius = 6.0
start = [1.0, 1.0, 0.0]
[region]
polygon = [[0, 0], [12, 0], [12, 8], [0, 8]]
[coverage]
radius = 4.0
mode = "certified"
[planner]
index = "curvature"
samples = 60
[simulation]
dt = 0.05
max_time = 60.0
[[obstacles]]
center = [6.0, -3.0]
radius = 0.4
velocity = [0.0, 0.25]
"""

SECTIONS = [
    "density",
    "cover",
    "patrol",
    "trajectory",
    "solvers",
    "dynamic",
    "safety",
    "corrections",
    "environment",
]
"""Sections of the small report (no bench result beside its records: the bench section is tested
on its own below, with the committed reference run)."""
BENCH = ROOT / "reports" / "bench" / "bench-full.json"


@pytest.fixture(scope="module")
def small_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    exp = out / "small.toml"
    exp.write_text(SMALL)
    (out / "field.toml").write_text(FIELD)
    status = main(
        ["report", "--experiment", str(exp), "--out", str(out), "--no-progress", "--jobs", "1"]
    )
    return out, status


def test_report_has_the_sections_of_its_records(small_report):
    out, status = small_report
    assert status == 0
    pdf = out / "report.pdf"
    assert pdf.is_file() and pdf.read_bytes().startswith(b"%PDF")
    manifest = json.loads((out / "report.json").read_text())
    keys = [s["key"] for s in manifest["sections"]]
    assert keys == SECTIONS
    assert manifest["omitted"] == ["lanes", "bench"]  # no lanes_compare records, no bench
    # every run is listed in report.json (not in the PDF)
    assert len(manifest["runs"]) == len((out / "records" / "small.jsonl").read_text().splitlines())
    assert manifest["pages"] == 1 + sum(s["pages"] for s in manifest["sections"])
    # sections follow each other without gaps, after the title page
    page = 2
    for s in manifest["sections"]:
        assert s["first_page"] == page and s["pages"] >= 1
        page += s["pages"]
    # the PDF really has that many pages
    assert _pdf_pages(pdf) == manifest["pages"]


def _pdf_pages(path: Path) -> int:
    import re

    data = path.read_bytes()
    counts = [int(m) for m in re.findall(rb"/Type\s*/Pages\b[^>]*?/Count\s+(\d+)", data)]
    if not counts:
        counts = [int(m) for m in re.findall(rb"/Count\s+(\d+)", data)]
    return max(counts)


def test_rebuild_only_uses_the_records_without_running(small_report, tmp_path):
    out, _ = small_report
    before = (out / "records" / "small.jsonl").read_text()
    status = main(
        ["report", "--experiment", str(out / "small.toml"), "--out", str(out), "--rebuild-only"]
    )
    assert status == 0
    assert (out / "records" / "small.jsonl").read_text() == before
    manifest = json.loads((out / "report.json").read_text())
    assert [s["key"] for s in manifest["sections"]] == SECTIONS


def test_rebuild_only_without_records_is_a_clear_error(tmp_path, capsys):
    exp = tmp_path / "e.toml"
    exp.write_text(SMALL)
    (tmp_path / "field.toml").write_text(FIELD)
    status = main(
        ["report", "--experiment", str(exp), "--out", str(tmp_path / "none"), "--rebuild-only"]
    )
    assert status == 2
    assert "no records file" in capsys.readouterr().err


def test_corrections_are_package_data_matching_the_errata():
    data = load_corrections()
    rows = data["correction"]
    assert len(rows) == 12 and all(r["where"] and r["corrected"] for r in rows)
    if ERRATA.is_file():  # the project's errata, when the checkout has the shared folder
        table = [ln for ln in ERRATA.read_text().splitlines() if ln.startswith("| ")]
        wheres = [ln.split("|")[1].strip() for ln in table[1:]]  # skip the header
        assert wheres == [r["where"] for r in rows]


def test_default_experiments_are_shipped_and_cover_every_section():
    kinds = {"density", "cover_modes", "square_cover", "patrol", "segment", "simulate", "compare"}
    for name in ("builtin:report_quick.toml", "builtin:report_full.toml"):
        exp = load_experiment(name)
        assert kinds <= {r.kind for r in exp.runs}, name


@pytest.mark.slow
def test_quick_report_from_any_directory(tmp_path):
    """The README's main job, from a directory outside the checkout (package data only)."""
    out = tmp_path / "reports"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "coverage_opt",
            "report",
            "--quick",
            "--out",
            str(out),
            "--no-progress",
            "--json",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=600,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
    )
    assert proc.returncode == 0, proc.stderr
    manifest = json.loads((out / "report.json").read_text())
    keys = [s["key"] for s in manifest["sections"]]
    for key in (
        "density",
        "cover",
        "patrol",
        "trajectory",
        "solvers",
        "dynamic",
        "corrections",
        "environment",
    ):
        assert key in keys
    assert _pdf_pages(out / "report.pdf") == manifest["pages"]


def test_builtin_suite_copy_matches_the_experiments_suite():
    """The report's package-data suite is experiments/solver_comparison.toml, file cases inlined."""
    from dataclasses import replace

    from coverage_opt.experiments import comparison
    from coverage_opt.experiments.paths import resolve_path

    ours = comparison.load_suite(resolve_path("builtin:solver_comparison.toml", None))
    theirs = comparison.load_suite(ROOT / "experiments" / "solver_comparison.toml")
    assert ours.solvers == theirs.solvers
    assert [c.name for c in ours.cases] == [c.name for c in theirs.cases]
    for a, b in zip(ours.cases, theirs.cases, strict=True):
        assert replace(a.scenario, source=None) == replace(b.scenario, source=None), a.name


# ----------------------------------------------------------------------------- layout
def _report_pages(out: Path) -> list:
    from coverage_opt.experiments.records import read_records
    from coverage_opt.experiments.report import ReportContext, report_figures

    rec = out / "records" / "small.jsonl"
    ctx = ReportContext(records=read_records(rec), base_dir=rec.parent, experiment="small")
    return report_figures(ctx)[2]


def test_no_report_page_has_overlapping_text_or_unlabelled_axes(small_report, tmp_path):
    """Every page drawn: no two texts intersect, every Axes has an x and a y label.

    The pages of every section of the small report, and the benchmark pages of the committed
    reference run (the bench section's builder, as the report calls it).
    """
    from coverage_opt.plotting.checks import layout_problems

    out, _ = small_report
    figs = _report_pages(out)
    assert len(figs) >= 15
    figs += _bench_pages(tmp_path)
    problems = [f"page {i}: {p}" for i, fig in enumerate(figs, 1) for p in layout_problems(fig)]
    assert problems == []


def test_layout_check_catches_overlaps_and_missing_labels():
    """The checker is not vacuous: it sees two texts on top of each other and a bare Axes."""
    from matplotlib.figure import Figure

    from coverage_opt.plotting.checks import layout_problems

    fig = Figure(figsize=(4, 3))
    ax = fig.add_subplot()
    ax.set_xlabel("x [m]")
    fig.text(0.1, 0.95, "coverage [%]", fontsize=10)
    fig.text(0.12, 0.95, "complete", fontsize=10)
    problems = layout_problems(fig)
    assert any("overlap" in p and "complete" in p for p in problems)
    assert any("no y label" in p for p in problems)
    ax.set_ylabel("y [m]")
    fig.texts[1].set_position((0.6, 0.95))
    assert layout_problems(fig) == []


def test_tables_continue_with_their_header_and_keep_every_row():
    """A table longer than a page continues on the next page with its header again."""
    from coverage_opt.experiments.pages import Column, table_pages

    rows = [[f"row {i}", i, 2.5 * i] for i in range(90)]
    figs = table_pages("Long", [Column("name"), Column("n"), Column("value [m]")], rows,
                       notes=["the footnote"])
    texts = [[t.get_text() for t in f.texts] for f in figs]
    assert len(figs) >= 2
    assert all("value [m]" in page for page in texts)  # header on every page
    drawn = [t for page in texts for t in page if t.startswith("row ")]
    assert drawn == [f"row {i}" for i in range(90)]
    assert "the footnote" in texts[-1]


def test_wide_tables_split_into_column_groups_with_the_key_column():
    from coverage_opt.experiments.pages import Column, table_pages

    cols = [Column("scenario", key=True)] + [Column(f"metric {k} [unit]") for k in range(30)]
    rows = [["case-a"] + [123456.789] * 30, ["case-b"] + [1.0] * 30]
    figs = table_pages("Wide", cols, rows)
    texts = [t.get_text() for f in figs for t in f.texts]
    assert texts.count("case-a") >= 2  # the key column is repeated in each group
    assert all(f"metric {k} [unit]" in texts for k in range(30))
    from coverage_opt.plotting.checks import layout_problems

    assert all(layout_problems(f) == [] for f in figs)


def test_enums_print_as_words():
    from coverage_opt.experiments.pages import fmt, word
    from coverage_opt.trajectory.result import SolverStatus

    assert word("SolverStatus.INFEASIBLE") == "infeasible"
    assert fmt(SolverStatus.INFEASIBLE) == "infeasible"
    assert word(str(SolverStatus.OPTIMAL)) == "optimal"


def _bench_pages(out: Path) -> list:
    """The bench section as the report builds it with a result in OUT/bench/."""
    from types import SimpleNamespace

    from coverage_opt.experiments.sections import section_bench

    (out / "bench").mkdir()
    shutil.copy(BENCH, out / "bench")
    pages = section_bench(SimpleNamespace(base_dir=out / "records"))
    assert pages, "the bench section was not built from OUT/bench/"
    return pages


def test_bench_section_says_where_its_numbers_come_from(tmp_path):
    from coverage_opt.bench.report import find_results, source_line

    out = tmp_path
    (out / "bench").mkdir()
    shutil.copy(BENCH, out / "bench")
    doc = find_results(out / "bench")
    line = source_line(doc)
    assert line.startswith("Measured on ") and "commit 429e9bb92b3d" in line
    assert "bench-full.json" in line
    # a newer result (as `coverage-opt bench` writes on this machine) replaces the reference
    newer = json.loads((out / "bench" / "bench-full.json").read_text())
    newer["machine"]["timestamp"] = "2099-01-01T00:00:00+00:00"
    newer["machine"]["git_commit"] = "f" * 40
    (out / "bench" / "bench-quick.json").write_text(json.dumps(newer))
    doc = find_results(out / "bench")
    assert doc["source_file"].endswith("bench-quick.json")
    assert "commit ffffffffffff" in source_line(doc) and "of 2 result files" in source_line(doc)


def test_metric_columns_tolerate_missing_keys():
    from coverage_opt.experiments.sections.dynamic import MetricColumn, metrics_table

    cols = [
        MetricColumn("scenario", ("name",), str, align="left"),
        MetricColumn("executed /\nplanned", ("path_length", "patrol_length"),
                     lambda a, b: f"{a / b:.2f}"),
        MetricColumn("peak |u2|", ("max_abs_u2",)),
    ]
    header, rows, missing = metrics_table(
        [{"name": "a", "path_length": 3.0, "patrol_length": 2.0}, {"name": "b"}], cols
    )
    assert [c.header for c in header] == ["scenario", "executed /\nplanned"]
    assert rows == [["a", "1.50"], ["b", "–"]]
    assert missing == ["peak |u2|"]


def test_run_styles_never_repeat():
    from coverage_opt.experiments.sections.dynamic import run_styles

    for n in (3, 10, 12, 40):
        styles = run_styles([f"run {k}" for k in range(n)])
        colors = [tuple(s["color"]) for s in styles.values()]
        assert len(set(colors)) == n


def test_elapsed_time_is_the_union_of_run_intervals():
    from coverage_opt.experiments.report import run_time_summary

    def rec(a, b):
        return {"timings": {"started": f"2026-01-01T00:00:{a:02d}+00:00",
                            "finished": f"2026-01-01T00:00:{b:02d}+00:00", "wall_s": b - a}}

    # two workers in parallel (0-10 s and 2-12 s), then a later invocation (30-35 s)
    summary = run_time_summary([rec(0, 10), rec(2, 12), rec(30, 35)])
    assert summary == {"elapsed_s": 17.0, "worker_s": 25.0}
