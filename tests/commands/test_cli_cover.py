"""CLI smoke tests for ``coverage-opt cover`` and ``coverage-opt density``."""

from __future__ import annotations

import json

import pytest

from coverage_opt.cli import main


def _run(capsys: pytest.CaptureFixture[str], argv: list[str]) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_cover_rect_json(capsys) -> None:
    code, out, _ = _run(capsys, ["cover", "--rect", "10", "6", "--radius", "1", "--json"])
    assert code == 0
    d = json.loads(out)
    assert (d["n"], d["m"], d["count"], d["mode"]) == (4, 7, 28, "paper")
    assert len(d["centers"]) == d["n"] * d["m"] == d["count"]
    assert d["complete"] is True and d["uncovered_area"] == 0.0
    assert d["coverage_radius"] == pytest.approx(1.0)
    assert d["centers"][0] == [0.5, 0.0]


@pytest.mark.parametrize("suffix", [".geojson", ".wkt", ".toml"])
def test_cover_region_files(capsys, tmp_path, suffix) -> None:
    path = tmp_path / f"r{suffix}"
    if suffix == ".geojson":
        path.write_text(json.dumps({"type": "Feature", "properties": {}, "geometry": {
            "type": "Polygon", "coordinates": [[[0, 0], [8, 1], [7, 6], [1, 5], [0, 0]]]}}))
    elif suffix == ".wkt":
        path.write_text("POLYGON ((0 0, 8 1, 7 6, 1 5, 0 0))")
    else:
        path.write_text("[region]\npolygon = [[0, 0], [8, 1], [7, 6], [1, 5]]\n")
    code, out, _ = _run(capsys, ["cover", "--region", str(path), "--radius", "1", "--json"])
    assert code == 0
    d = json.loads(out)
    assert d["count"] == len(d["centers"]) and d["mode"] == "paper"
    assert set(d["rectangle"]) == {"center", "width", "height", "angle"}
    assert d["region_area"] == pytest.approx(35.0)
    code, out, _ = _run(capsys, ["cover", "--region", str(path), "--radius", "1",
                                 "--augment-vertices"])
    assert code == 0 and "mode paper" in out


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["cover", "--rect", "1", "0", "--radius", "1"], "--rect YW must be finite and > 0"),
        (["cover", "--rect", "1", "1", "--radius", "abc"], "--radius must be a number"),
        (["cover", "--region", "nope.geojson", "--radius", "1"], "not found"),
        (["density", "--sizes", "-3"], "--sizes must be finite and > 0"),
    ],
)
def test_invalid_input_exits_2_with_one_line(capsys, argv, needle) -> None:
    code, out, err = _run(capsys, argv)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and needle in err and "Traceback" not in err


def test_bad_region_file_exits_2(capsys, tmp_path) -> None:
    path = tmp_path / "bow.wkt"
    path.write_text("POLYGON ((0 0, 1 1, 1 0, 0 1, 0 0))")
    code, _, err = _run(capsys, ["cover", "--region", str(path), "--radius", "1"])
    assert code == 2 and "self-intersecting" in err and err.count("\n") == 1


def test_density_json(capsys, tmp_path) -> None:
    out_file = tmp_path / "d.json"
    code, out, _ = _run(capsys, ["density", "--sizes", "5", "1000", "--aspects", "1", "--json",
                                 "--output", str(out_file)])
    assert code == 0
    rows = json.loads(out)
    assert len(rows) == 2
    for key in ("x_w", "y_w", "radius", "n", "m", "count", "density"):
        assert all(key in r for r in rows)
    assert rows[-1]["count"] == 385526
    assert json.loads(out_file.read_text()) == rows
    code, out, _ = _run(capsys, ["density", "--sizes", "10"])
    assert code == 0 and "1.2092" in out


@pytest.mark.parametrize("mode", ["certified", "min"])
def test_cover_modes_through_the_cli(capsys, tmp_path, mode) -> None:
    path = tmp_path / "holed.geojson"
    path.write_text(json.dumps({"type": "Polygon", "coordinates": [
        [[0, 0], [8, 0], [8, 6], [4, 6], [4, 3], [0, 3], [0, 0]],
        [[1, 1], [2, 1], [2, 2], [1, 2], [1, 1]],
    ]}))
    code, out, _ = _run(capsys, ["cover", "--region", str(path), "--radius", "1", "--mode",
                                 mode, "--json"])
    assert code == 0
    d = json.loads(out)
    assert d["mode"] == mode and d["complete"] is True and d["uncovered_area"] == 0.0
    assert d["coverage_radius"] <= 1.0 + 1e-9 and d["count"] == len(d["centers"])
    assert d["convex"] is False
    code, out, _ = _run(capsys, ["cover", "--rect", "6", "4", "--radius", "1", "--mode", mode,
                                 "--json"])
    assert code == 0 and json.loads(out)["complete"] is True


def test_parts_each_and_mode_options(capsys, tmp_path) -> None:
    path = tmp_path / "two.geojson"
    path.write_text(json.dumps({"type": "MultiPolygon", "coordinates": [
        [[[0, 0], [3, 0], [3, 2], [0, 2], [0, 0]]],
        [[[5, 0], [7, 0], [6, 2], [5, 0]]],
    ]}))
    code, _, err = _run(capsys, ["cover", "--region", str(path), "--radius", "1"])
    assert code == 2 and "--parts each" in err
    code, out, _ = _run(capsys, ["cover", "--region", str(path), "--radius", "1", "--parts",
                                 "each", "--mode", "certified", "--json"])
    d = json.loads(out)
    assert code == 0 and len(d["parts"]) == 2 and d["complete"] is True
    assert d["count"] == sum(p["count"] for p in d["parts"])
    code, _, err = _run(capsys, ["cover", "--rect", "2", "2", "--radius", "1", "--mode", "min",
                                 "--augment-vertices"])
    assert code == 2 and "paper mode only" in err
    code, _, err = _run(capsys, ["cover", "--rect", "2", "2", "--radius", "1", "--outside",
                                 "allow"])
    assert code == 2 and "certified and min" in err


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["cover", "--rect", "10", "10", "--radius", "1e-5"], "needs 384900859117 points"),
        (["cover", "--rect", "1e300", "1", "--radius", "1"], "needs 1.333e+300 points"),
        (["cover", "--rect", "10", "10", "--radius", "1", "--max-points", "48"], "needs 49"),
        (["cover", "--rect", "10", "10", "--radius", "1", "--max-points", "0"], ">= 1"),
    ],
)
def test_too_many_disks_exit_2(capsys, argv, needle) -> None:
    # regression: MemoryError (2.8 TiB) and "Maximum allowed size exceeded" tracebacks
    code, out, err = _run(capsys, argv)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and needle in err and "Traceback" not in err


def test_patrol_with_too_many_disks_exits_2(capsys, tmp_path) -> None:
    # regression: patrol at R_c = 1e-4 on a 10 m square hung (3.8e9 lattice points)
    path = tmp_path / "sq.toml"
    path.write_text("[region]\npolygon = [[0, 0], [10, 0], [10, 10], [0, 10]]\n")
    code, out, err = _run(capsys, ["patrol", "--region", str(path), "--radius", "1e-4"])
    assert code == 2 and out == "" and "max_points" in err and err.count("\n") == 1


def test_cli_mode_lists_follow_modes(monkeypatch) -> None:
    # regression: patrol --cover had its own hard-coded list of cover modes
    import coverage_opt.cover.modes as cover_mod
    from coverage_opt.cli import build_parser

    def choices(parser, command: str, flag: str) -> tuple[str, ...]:
        sub = next(a for a in parser._actions if a.dest == "command" or a.choices)
        action = next(a for a in sub.choices[command]._actions if flag in a.option_strings)
        return tuple(action.choices)

    assert set(cover_mod.MODE_SUMMARY) == set(cover_mod.MODES)
    parser = build_parser()
    assert choices(parser, "cover", "--mode") == cover_mod.MODES
    assert choices(parser, "patrol", "--cover") == cover_mod.MODES
    for command in ("cover", "patrol"):
        text = next(a for a in parser._actions if a.choices).choices[command].description
        assert all(f"{m} ({cover_mod.MODE_SUMMARY[m]})" in text for m in cover_mod.MODES)
    monkeypatch.setattr(cover_mod, "MODES", (*cover_mod.MODES, "future"))
    monkeypatch.setitem(cover_mod.MODE_SUMMARY, "future", "a later mode")
    parser = build_parser()
    assert choices(parser, "cover", "--mode")[-1] == "future"
    assert choices(parser, "patrol", "--cover")[-1] == "future"


@pytest.mark.parametrize("mode", ["certified", "min"])
def test_patrol_with_the_complete_cover_modes(capsys, tmp_path, mode) -> None:
    path = tmp_path / "room.toml"
    path.write_text("[region]\npolygon = [[0, 0], [6, 0], [6, 4], [2, 4], [2, 2], [0, 2]]\n")
    # the cover modes, not the waypoint states, are under test: the paper states skip the route
    # search (R_c = 1 m is below the default car's 1.19 m turning radius: a long search)
    argv = ["patrol", "--region", str(path), "--radius", "1", "--cover", mode,
            "--waypoint-states", "paper"]
    code, out, err = _run(capsys, [*argv, "--json"])
    assert code == 0 and err == ""
    d = json.loads(out)
    assert d["cover_mode"] == mode and d["check"] == [] and d["visited_fraction"] == 1.0
    assert sorted(set(d["route"])) == list(range(len(d["centers"])))
    from coverage_opt.cover.certificate import certify
    from coverage_opt.cover.region import load_region

    assert certify(load_region(path), d["centers"], 1.0).complete  # complete modes
    code, out, _ = _run(capsys, argv)
    assert code == 0 and f"cover {mode}" in out


@pytest.mark.parametrize("value", ["-1", "-20000", "x", "2.5"])
def test_density_rejects_a_negative_check_limit(capsys, value) -> None:
    # regression: --check-limit -1 was silently accepted
    code, out, err = _run(capsys, ["density", "--sizes", "3", f"--check-limit={value}"])
    assert code == 2 and out == "" and "--check-limit must be an integer >= 0" in err
    assert err.count("\n") == 1
    code, out, _ = _run(capsys, ["density", "--sizes", "3", "--check-limit", "0", "--json"])
    assert code == 0 and json.loads(out)[0]["complete"] is None


def test_patrol_max_centers_exits_2(capsys, tmp_path) -> None:
    path = tmp_path / "sq.toml"
    path.write_text("[region]\npolygon = [[0, 0], [10, 0], [10, 10], [0, 10]]\n")
    argv = ["patrol", "--region", str(path), "--radius", "1", "--waypoint-states", "paper",
            "--max-centers", "5"]
    code, out, err = _run(capsys, argv)
    assert code == 2 and out == "" and "max_centers = 5" in err and err.count("\n") == 1
    code, out, err = _run(capsys, [*argv[:-1], "1e4", "--json"])
    assert code == 0 and json.loads(out)["metrics"]["visited_fraction"] == 1.0
    code, out, err = _run(capsys, [*argv[:-1], "ten"])
    assert code == 2 and "--max-centers must be an integer" in err
