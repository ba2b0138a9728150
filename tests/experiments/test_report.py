"""Report: built from records only, sections listed in report.json; the report command."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from coverage_opt.cli import main
from coverage_opt.experiments.report import build_report, load_corrections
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
"""


@pytest.fixture(scope="module")
def small_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    exp = out / "small.toml"
    exp.write_text(SMALL)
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
    assert keys == ["density", "cover", "patrol", "trajectory", "corrections", "environment"]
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
    # rebuilding elsewhere from the same records gives the same sections
    res = build_report(out / "records" / "small.jsonl", tmp_path / "copy.pdf")
    assert [s.key for s in res.sections] == [
        "density",
        "cover",
        "patrol",
        "trajectory",
        "corrections",
        "environment",
    ]


def test_rebuild_only_without_records_is_a_clear_error(tmp_path, capsys):
    exp = tmp_path / "e.toml"
    exp.write_text(SMALL)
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
