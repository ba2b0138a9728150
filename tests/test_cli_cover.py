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
