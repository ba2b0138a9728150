"""The README's commands hold on a fresh clone.

Every ``coverage-opt`` line of a ```` ```bash ```` block of README.md is an example: it must parse,
read only files that ship with the repository (or that an earlier example wrote), and write only
into directories that a fresh clone does not have. The quick ones are run in full from a fresh
directory holding a copy of the shipped ``experiments/`` folder; the long ones (simulations,
reports, benchmarks) are checked through the argument parser only.
"""

from __future__ import annotations

import re
import shlex
import shutil
import subprocess
from pathlib import Path

import pytest

from coverage_opt.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"

INPUTS = ("--region", "--scenario", "--suite", "--experiment")  # --suite: a file of `compare` only
OUTPUTS = ("--out", "--json", "--output", "--csv", "--geojson")
POSITIONAL_INPUT = {"run": 0, "animate": 0}
RUN_IN_FULL = {"cover", "density", "patrol", "segment"}


def _bash_blocks() -> list[str]:
    return re.findall(r"```bash\n(.*?)```", README.read_text(), re.S)


def readme_examples() -> list[list[str]]:
    """Arguments (without the program name) of every ``coverage-opt`` example line."""
    out = []
    for block in _bash_blocks():
        for line in block.splitlines():
            if line.startswith("coverage-opt "):
                out.append(shlex.split(line)[1:])
    return out


def _option(argv: list[str], name: str) -> str | None:
    if name in argv:
        i = argv.index(name)
        if i + 1 < len(argv) and not argv[i + 1].startswith("--"):
            return argv[i + 1]
    return None


def _tracked_top_level() -> set[str]:
    """Top-level names of a fresh clone (git's tracked files; the checkout's listing without)."""
    try:
        files = subprocess.run(
            ["git", "-C", str(ROOT), "ls-files"], capture_output=True, text=True, check=True,
            timeout=10,
        ).stdout.split()
    except (OSError, subprocess.SubprocessError):
        return {p.name for p in ROOT.iterdir()}
    return {f.split("/", 1)[0] for f in files}


def test_the_readme_has_examples_of_every_command():
    commands = {argv[0] for argv in readme_examples()}
    assert commands >= {
        "cover", "density", "patrol", "segment", "compare", "simulate", "animate", "run",
        "report", "bench",
    }


def test_every_example_parses():
    parser = build_parser()
    for argv in readme_examples():
        try:
            parser.parse_args(argv)
        except SystemExit as exc:  # argparse exits on a bad command line
            pytest.fail(f"README example does not parse ({exc}): coverage-opt {shlex.join(argv)}")


def test_examples_read_shipped_files_and_write_new_directories():
    fresh = _tracked_top_level()
    written: set[str] = set()
    for argv in readme_examples():
        names = [o for o in INPUTS if not (o == "--suite" and argv[0] != "compare")]
        inputs = [v for v in (_option(argv, o) for o in names) if v]
        if argv[0] in POSITIONAL_INPUT:
            inputs.append(argv[1 + POSITIONAL_INPUT[argv[0]]])
        for path in inputs:
            if path.startswith("builtin:"):
                continue
            assert (ROOT / path).is_file() or path in written, (
                f"coverage-opt {shlex.join(argv)}: {path} is neither shipped nor written by an "
                "earlier example"
            )
        for opt in OUTPUTS:
            path = _option(argv, opt)
            if path is None or path == "-" or (opt == "--json" and argv[0] != "simulate"):
                continue
            top = Path(path).parts[0]
            assert top not in fresh, (
                f"coverage-opt {shlex.join(argv)}: writes into {top}/, which a fresh clone has"
            )
            written.add(path)


def test_region_examples_use_the_shipped_region_files():
    regions = [_option(a, "--region") for a in readme_examples() if "--region" in a]
    assert regions and all(r.startswith("experiments/regions/") for r in regions)


def test_quick_examples_run_from_a_fresh_directory(tmp_path, monkeypatch, capsys):
    shutil.copytree(ROOT / "experiments", tmp_path / "experiments")
    monkeypatch.chdir(tmp_path)
    ran = 0
    for argv in readme_examples():
        if argv[0] not in RUN_IN_FULL:
            continue
        status = main(argv)
        out = capsys.readouterr()
        assert status == 0, f"coverage-opt {shlex.join(argv)}: exit {status}: {out.err}"
        assert out.out.strip(), f"coverage-opt {shlex.join(argv)} printed nothing"
        ran += 1
    assert ran >= 6


def test_quick_start_commands_are_self_contained_and_measured():
    text = README.read_text()
    start = text.index("## Quick start")
    block = _bash_blocks()[0]
    assert text.index(block) > start  # the first bash block is the quick start
    lines = [ln for ln in block.splitlines() if ln.strip()]
    envs = [re.search(r"python3 -m venv (\S+)", ln).group(1) for ln in lines]
    assert len(set(envs)) == len(envs) == len(lines)  # one environment per command
    for ln, env in zip(lines, envs, strict=True):
        used = set(re.findall(r"(\.venv[\w-]*)/", ln))
        assert used == {env}, ln
    # every duration was filled in from a measurement (no placeholder left)
    assert "@" not in text[start : text.index("## Pipeline")]


def test_shipped_region_files_are_the_named_regions():
    """experiments/regions/*.geojson are the report's named regions (same rings, same holes)."""
    import tomllib

    from coverage_opt.cover.region import load_region

    named = {
        r["name"]: r
        for r in tomllib.loads((ROOT / "coverage_opt" / "data" / "regions.toml").read_text())[
            "region"
        ]
    }
    files = sorted((ROOT / "experiments" / "regions").glob("*.geojson"))
    assert len(files) >= 4
    for path in files:
        region = load_region(path)
        ref = named[path.stem]
        from shapely.geometry import Polygon

        expected = Polygon(ref["polygon"], ref.get("holes", []))
        assert region.polygon.symmetric_difference(expected).area < 1e-9, path.name
        assert len(region.holes) == len(ref.get("holes", []))
