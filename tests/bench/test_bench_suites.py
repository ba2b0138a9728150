"""Small, fast checks of the suites' building blocks and of the report/plot functions.

The suites themselves are run by ``coverage-opt bench`` (marked ``bench`` where a test runs one).
"""

from __future__ import annotations

import importlib.util
import json
import math

import numpy as np
import pytest

from coverage_opt.bench import dubins as dub
from coverage_opt.bench import limits, scaling
from coverage_opt.bench.report import bench_pages, bench_tables, summary_text
from coverage_opt.bench.run import SCHEMA
from coverage_opt.bench.timing import Timing

needs_ompl = pytest.mark.skipif(not dub.ompl_available(), reason="ompl not installed")
needs_region = pytest.mark.skipif(
    importlib.util.find_spec("coverage_opt.cover.region") is None, reason="region stage not merged"
)


def test_growth_per_decade() -> None:
    assert scaling.growth_per_decade(1e3, 1.0, 1e4, 10.0) == pytest.approx(10.0)
    assert scaling.growth_per_decade(1e4, 1.0, 1e5, 100.0) == pytest.approx(100.0)
    # 2 decades of N log N: (100 * log(1e5)/log(1e3)) ** 0.5
    t2 = 100 * math.log(1e5) / math.log(1e3)
    assert scaling.growth_per_decade(1e3, 1.0, 1e5, t2) == pytest.approx(math.sqrt(t2))
    assert math.isnan(scaling.growth_per_decade(1e3, 0.0, 1e4, 1.0))


@needs_region
def test_bench_region_has_the_target_area() -> None:
    reg = scaling.bench_region(1000)
    assert reg.area == pytest.approx(1000 * 1.5 * math.sqrt(3.0))
    assert reg.is_convex


@needs_region
def test_unit_regions_have_the_target_area() -> None:
    for name in limits.REGIONS:
        assert limits.unit_region(name, 123.0).area == pytest.approx(123.0)
    assert not limits.unit_region("L_shape", 10.0).is_convex


def test_path_length_of_a_dense_arc() -> None:
    t = np.linspace(0.0, math.pi / 2, 2001)
    pts = np.column_stack([np.cos(t), np.sin(t)]) * 3.0
    assert dub.path_length(pts) == pytest.approx(1.5 * math.pi, rel=1e-6)


@needs_ompl
def test_leg_ratios_of_minimum_radius_arc_and_straight() -> None:
    # A quarter circle of the minimum radius r, driven by the rear axle: as short as Dubins.
    r, wb = 1.5, 1.0
    t = np.linspace(0.0, math.pi / 2, 4001)
    rear = np.column_stack([r * np.sin(t), r * (1 - np.cos(t)), t])
    guide = rear.copy()
    guide[:, 0] += 0.5 * wb * np.cos(t)
    guide[:, 1] += 0.5 * wb * np.sin(t)
    out = dub.leg_ratios(guide, wb, r)
    assert out["dubins"] == pytest.approx(math.pi * r / 2)
    assert out["ratio_dubins"] == pytest.approx(1.0, abs=1e-6)
    # The same arc on a larger radius 2r (curvature allowed): longer than the Dubins path.
    out2 = dub.leg_ratios(
        np.column_stack([2 * r * np.sin(t), 2 * r * (1 - np.cos(t)), t]), 0.0, r
    )
    assert out2["ratio_dubins"] > 1.0
    assert out2["ratio_reeds_shepp"] >= out2["ratio_dubins"] - 1e-12
    x = np.linspace(0.0, 7.0, 50)
    straight = np.column_stack([x, np.zeros_like(x), np.zeros_like(x), np.zeros_like(x)])
    assert dub.leg_ratios(straight, wb, r)["ratio_dubins"] == pytest.approx(1.0)


def _timing(median: float) -> dict:
    return Timing((median, median), 1).to_dict()


def _fake_doc() -> dict:
    decades = []
    for n, t in ((1000, 0.01), (10000, 0.1)):
        decades.append(
            {
                "target_disks": n,
                "disks": n + 3,
                "timing": {s: _timing(t) for s in scaling.STAGES},
                "total_s": 2 * t,
                "traced_peak_bytes": {"cover": 10 * n, "patrol": 20 * n},
                "rss_peak_delta_bytes": 100 * n,
                "complete": False,
            }
        )
    scaling_res = {
        "decades": decades,
        "growth": [{"decade": 10000, "total": 10.0, "cover": 10.0, "patrol": 10.0}],
    }
    cell = {
        "obstacles": 5,
        "samples": 200,
        "build_s": {"median": 1e-4},
        "solvers": {
            name: {"replan_s": {"median": m}, "statuses": {"optimal": 20}}
            for name, m in (("interval", 1e-4), ("ipopt", 1e-2), ("socp", 5e-3))
        },
        "ratios": {"ipopt_over_interval.replan": 100.0, "socp_over_interval.replan": 50.0},
    }
    solvers_res = {"solvers": ["interval", "ipopt", "socp"], "cells": [cell]}
    kers = [
        {
            "mode": "paper",
            "region": "square",
            "area_rc2": a,
            "count": 10,
            "ratio_to_kershner": 1.0 + 1 / a,
            "complete": a > 50,
            "coverage_radius_rc": 1.0,
        }
        for a in (30.0, 300.0)
    ]
    patrol = [
        {
            "region": "square",
            "area_rc2": 300.0,
            "count": 126,
            "ratio": 1.0,
            "jumps": 0,
            "paper_visited_fraction": 1.0,
        }
    ]
    summ = {"count": 2, "min": 1.0, "median": 1.1, "max": 1.2}
    dubins = {
        "region": "octagon",
        "radius": 2.0,
        "vehicle": {"wheelbase": 1.0, "max_steer": 0.7, "min_turning_radius": 1.19},
        "forward_legs": 2,
        "reverse_legs_skipped": 0,
        "planning_failures": [],
        "alpha_from": ["interval"],
        "legs_over_steer_limit": 0,
        "legs_below_dubins": 0,
        "summary": {
            k: summ for k in ("dubins", "reeds_shepp", "dubins_all_legs", "max_steer_ratio")
        },
        "legs": [
            {"ratio_dubins": 1.0, "ratio_reeds_shepp": 1.0},
            {"ratio_dubins": 1.2, "ratio_reeds_shepp": 1.3},
        ],
    }
    from coverage_opt.bench.machine import describe_machine

    return {
        "schema": SCHEMA,
        "profile": "quick",
        "machine": describe_machine(),
        "suites": {
            "scaling": {"results": scaling_res, "elapsed_s": 1.0},
            "solvers": {"results": solvers_res, "elapsed_s": 1.0},
            "limits": {
                "results": {"kershner": kers, "patrol": patrol, "dubins": dubins},
                "elapsed_s": 1.0,
            },
        },
        "ratios": {},
        "targets": [
            {"name": "x", "value": 1.0, "op": "<=", "bound": 2.0, "unit": "s", "met": True}
        ],
        "skipped": {"solvers.realtime_factor": "simulate missing"},
    }


def test_tables_and_summary_from_a_document() -> None:
    doc = json.loads(json.dumps(_fake_doc()))  # plain JSON round trip
    titles = [t.title for t in bench_tables(doc)]
    assert any(t.startswith("Scaling") for t in titles)
    assert any(t.startswith("Solvers") for t in titles)
    assert any("Kershner" in t for t in titles) and "Targets" in titles and "Skipped" in titles
    text = summary_text(doc)
    assert "1e+04" in text and "100" in text
    md = bench_tables(doc)[0].to_markdown()
    assert md.count("\n|") >= 3


def test_pages_render() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pages = bench_pages(_fake_doc())
    assert len(pages) >= 3
    assert any(ax.has_data() for ax in pages[-2].axes)
    for fig in pages:
        plt.close(fig)


def test_find_results_prefers_full(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from coverage_opt.bench.report import find_results

    assert find_results(tmp_path) is None
    doc = _fake_doc()
    (tmp_path / "bench-quick.json").write_text(json.dumps(doc))
    (tmp_path / "bench-other.json").write_text("{broken")
    assert find_results(tmp_path)["profile"] == "quick"
    (tmp_path / "bench-full.json").write_text(json.dumps(dict(doc, profile="full")))
    found = find_results(tmp_path / "missing", tmp_path)
    assert found["profile"] == "full" and found["source_file"].endswith("bench-full.json")


def test_section_builder_finds_results_or_omits(tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from coverage_opt.bench.report import section_bench

    class Ctx:
        base_dir = tmp_path / "run"

    assert section_bench(Ctx()) is None
    (tmp_path / "run" / "bench").mkdir(parents=True)
    (tmp_path / "run" / "bench" / "bench-quick.json").write_text(json.dumps(_fake_doc()))
    pages = section_bench(Ctx())
    assert pages and len(pages) >= 3
    for fig in pages:
        plt.close(fig)


def test_solver_cell_records_cold_first_call_and_per_replan_ratios() -> None:
    from coverage_opt.bench import solvers as suite

    names = ("interval", "socp") if importlib.util.find_spec("cvxpy") else ("interval",)
    cell = suite.measure_cell(1, 30, 1, 3, {n: suite._new_solver(n) for n in names})
    assert cell["replans"] == suite.REPLANS and cell["legs_measured"] == 1
    for name in names:
        rec = cell["solvers"][name]
        assert rec["replan_s"]["count"] == suite.REPLANS  # the cold call is not among them
        assert rec["cold_first_call_s"] > 0.0
    if "socp" in names:
        ratio = cell["per_replan_ratio_median"]["socp"]
        assert math.isfinite(ratio) and ratio > 0.0
    else:
        assert cell["per_replan_ratio_median"] == {}
    tables = bench_tables({"suites": {"solvers": {"results": {"solvers": list(names),
                                                                "cells": [cell]}}}})
    assert any("cold first call" in t.title for t in tables)


def test_route_suite_measures_the_smooth_states_of_a_scaled_field() -> None:
    from coverage_opt.bench.report import route_tables
    from coverage_opt.bench.route import measure_route

    res = measure_route(40, 1)
    assert 25 <= res["waypoints"] <= 70  # the field scaled to about 40 waypoints
    assert res["states"] >= res["waypoints"]  # via poses only add states
    assert res["feasible"] and res["infeasible_legs"] == 0
    assert res["smooth_s"] > 0 and res["paper_s"] > 0
    (table,) = route_tables({"route": res})
    assert str(res["waypoints"]) in table.title
