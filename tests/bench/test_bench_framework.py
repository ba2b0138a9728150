"""The bench machinery itself: timing, memory, machine description, baseline check, CLI.

Small and fast; the benchmarks proper are run by ``coverage-opt bench``, never by the tests.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest

from coverage_opt.bench import baseline as bl
from coverage_opt.bench import machine, timing
from coverage_opt.bench.run import SCHEMA, SUITES, run_suites, suite_available
from coverage_opt.bench.targets import target
from coverage_opt.cli import main
from coverage_opt.errors import InvalidParameterError, ScenarioError


def test_time_call_counts_and_orders_samples() -> None:
    calls = []
    t, value = timing.time_call(lambda: calls.append(1) or len(calls), repeats=4, warmup=2)
    assert len(calls) == 6 and value == 6
    assert len(t.samples) == 4 and t.min <= t.median <= t.max
    d = t.to_dict()
    assert d["repeats"] == 4 and d["median_s"] == t.median


def test_time_call_measures_sleep() -> None:
    t, _ = timing.time_call(lambda: time.sleep(0.01), repeats=3, warmup=0)
    assert 0.009 <= t.median < 0.2


def test_time_call_batches() -> None:
    t, _ = timing.time_call(lambda: time.sleep(0.002), repeats=2, warmup=0, number=5)
    assert t.number == 5 and 0.0018 <= t.median < 0.05


@pytest.mark.parametrize("kw", [{"repeats": 0}, {"warmup": -1}, {"number": 0}])
def test_time_call_rejects_bad_counts(kw: dict) -> None:
    with pytest.raises(InvalidParameterError, match="repeats >= 1"):
        timing.time_call(lambda: None, **kw)


def test_traced_peak_sees_numpy_buffers_and_not_freed_history() -> None:
    big = 8 * 2_000_000
    peak, _ = timing.traced_peak(lambda: np.zeros(2_000_000) + 1.0)
    assert big <= peak < 4 * big
    small, _ = timing.traced_peak(lambda: np.zeros(1000).sum())
    assert small < big / 10


def _allocate(n: int) -> int:
    arr = np.ones(n)  # touched pages count in RSS
    return int(arr.size)


def test_run_isolated_reports_child_rss_peak() -> None:
    n = 50_000_000  # 400 MB
    rep = timing.run_isolated(_allocate, {"n": n}, timeout=120)
    assert rep["value"] == n
    assert rep["new_high_water"]
    assert 0.9 * 8 * n <= rep["rss_peak_delta_bytes"] < 2 * 8 * n


def _fail() -> None:
    raise ValueError("boom")


def test_run_isolated_names_child_failure() -> None:
    with pytest.raises(RuntimeError, match="ValueError: boom"):
        timing.run_isolated(_fail, timeout=120)


def test_summarize_drops_non_finite() -> None:
    s = timing.summarize([1.0, float("nan"), 3.0, float("inf")])
    assert s["count"] == 2 and s["dropped"] == 2 and s["median"] == 2.0


def test_cpu_info_parses_a_cpuinfo_copy(tmp_path: Path) -> None:
    text = "".join(
        f"processor\t: {i}\nmodel name\t: Test CPU 9000\ncpu MHz\t\t: 2400.5\n"
        f"physical id\t: 0\ncore id\t\t: {i // 2}\n\n"
        for i in range(4)
    )
    path = tmp_path / "cpuinfo"
    path.write_text(text)
    info = machine.cpu_info(path)
    assert info["model"] == "Test CPU 9000" and info["mhz"] == 2400.5
    assert info["physical_cores"] == 2  # 4 threads on 2 cores


def test_memory_total(tmp_path: Path) -> None:
    path = tmp_path / "meminfo"
    path.write_text("MemTotal:       16384 kB\nMemFree: 1 kB\n")
    assert machine.memory_total_bytes(path) == 16384 * 1024
    assert machine.memory_total_bytes(tmp_path / "missing") is None


def test_describe_machine_has_the_essentials(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "1")
    m = machine.describe_machine()
    assert m["thread_env"]["OPENBLAS_NUM_THREADS"] == "1"
    assert m["packages"]["numpy"] == np.__version__
    assert m["cpu"]["usable_cores"] >= 1
    json.dumps(m)  # plain JSON


def test_rules_cover_every_prefix() -> None:
    assert bl.rule_for("scaling.growth.cover.max") == ("lower", 1.0)
    assert bl.rule_for("limits.kershner.paper.square_100") == ("lower", 0.01)
    with pytest.raises(InvalidParameterError, match="no baseline rule"):
        bl.rule_for("wallclock.seconds")


def test_check_directions_and_statuses() -> None:
    base = bl.make_baseline(
        {
            "solvers.speedup.ipopt_over_interval": 100.0,
            "limits.patrol.square": 1.1,
            "limits.dubins.median": 1.05,
            "scaling.growth.total.max": 9.0,
        }
    )
    current = {
        "solvers.speedup.ipopt_over_interval": 45.0,  # 100/2 = 50 is the limit: regressed
        "limits.patrol.square": 1.0,  # 1.1/1.01 = 1.089: improved
        "scaling.growth.total.max": 17.0,  # limit 18: ok
        "limits.kershner.paper.x": 1.3,  # not in the baseline: new
    }
    checks = {c.name: c for c in bl.check_ratios(current, base, skipped_prefixes=["limits.dubins"])}
    assert checks["solvers.speedup.ipopt_over_interval"].status == "regressed"
    assert checks["solvers.speedup.ipopt_over_interval"].limit == pytest.approx(100 / 2)
    assert checks["limits.patrol.square"].status == "improved"
    assert checks["scaling.growth.total.max"].status == "ok"
    assert checks["limits.dubins.median"].status == "skipped"
    assert checks["limits.kershner.paper.x"].status == "new"
    assert [c.name for c in checks.values() if c.failed] == ["solvers.speedup.ipopt_over_interval"]
    # Without the skip the missing ratio fails.
    again = bl.check_ratios(current, base)
    assert {c.name for c in again if c.failed} == {
        "solvers.speedup.ipopt_over_interval",
        "limits.dubins.median",
    }
    text = bl.format_checks(again)
    assert "regressed" in text and "2 failed" in text


def test_baseline_round_trip_and_validation(tmp_path: Path) -> None:
    doc = bl.make_baseline({"limits.patrol.a": 1.2, "limits.patrol.nan": float("nan")}, {"x": 1})
    assert list(doc["ratios"]) == ["limits.patrol.a"]
    path = tmp_path / "b.json"
    bl.save_baseline(doc, path)
    assert bl.load_baseline(path) == doc
    path.write_text('{"schema": "other", "ratios": {}}')
    with pytest.raises(ScenarioError, match="not a bench baseline"):
        bl.load_baseline(path)
    path.write_text("{not json")
    with pytest.raises(ScenarioError, match="not valid JSON"):
        bl.load_baseline(path)
    with pytest.raises(ScenarioError, match="cannot read"):
        bl.load_baseline(tmp_path / "absent.json")


def test_packaged_baseline_is_valid() -> None:
    doc = bl.load_baseline()
    assert doc["ratios"], "the packaged baseline holds ratios"
    assert doc["source"]["profile"] == "quick"
    for name, entry in doc["ratios"].items():
        assert (entry["better"], entry["tolerance"]) == bl.rule_for(name)


def test_target_records() -> None:
    assert target("t", 3.0, "<=", 2.0)["met"] is False
    assert target("t", None, ">=", 2.0)["met"] is None
    with pytest.raises(InvalidParameterError, match="op"):
        target("t", 1.0, "<", 2.0)


def test_run_suites_rejects_unknown_names() -> None:
    with pytest.raises(InvalidParameterError, match="unknown bench suite"):
        run_suites(["nope"])
    with pytest.raises(InvalidParameterError, match="profile"):
        run_suites([], profile="huge")


def test_every_suite_reports_availability() -> None:
    for name in SUITES:
        ok, why = suite_available(name)
        assert ok or why


def _results_doc(ratios: dict) -> dict:
    return {
        "schema": SCHEMA,
        "profile": "quick",
        "machine": machine.describe_machine(),
        "suites": {},
        "ratios": ratios,
        "targets": [],
        "skipped": {},
    }


def test_cli_check_exit_status(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    base = tmp_path / "base.json"
    bl.save_baseline(bl.make_baseline({"limits.patrol.a": 1.2}, {"profile": "quick"}), base)
    good = tmp_path / "good.json"
    good.write_text(json.dumps(_results_doc({"limits.patrol.a": 1.205})))
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(_results_doc({"limits.patrol.a": 1.3})))
    assert main(["bench", "--results", str(good), "--check", "--baseline", str(base)]) == 0
    assert main(["bench", "--results", str(bad), "--check", "--baseline", str(base)]) == 1
    out = capsys.readouterr().out
    assert "regressed" in out and "limits.patrol.a" in out


def test_cli_update_baseline(tmp_path: Path) -> None:
    res = tmp_path / "res.json"
    res.write_text(json.dumps(_results_doc({"limits.patrol.a": 1.25})))
    base = tmp_path / "new.json"
    assert main(["bench", "--results", str(res), "--update-baseline", "--baseline", str(base)]) == 0
    assert bl.load_baseline(base)["ratios"]["limits.patrol.a"]["value"] == 1.25


def test_cli_bad_results_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "x.json"
    path.write_text("[]")
    assert main(["bench", "--results", str(path)]) == 2
    assert "not a bench result file" in capsys.readouterr().err


def test_cli_check_refuses_profile_mismatch(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    base = tmp_path / "base.json"
    bl.save_baseline(bl.make_baseline({"limits.patrol.a": 1.2}, {"profile": "full"}), base)
    res = tmp_path / "res.json"
    res.write_text(json.dumps(_results_doc({"limits.patrol.a": 1.2})))
    assert main(["bench", "--results", str(res), "--check", "--baseline", str(base)]) == 2
    assert "profile" in capsys.readouterr().err


def test_merge_documents_combines_suites(tmp_path: Path) -> None:
    from coverage_opt.bench.run import merge_documents

    a = _results_doc({"scaling.growth.total.1e4": 9.0})
    a["suites"] = {"scaling": {"results": {}, "elapsed_s": 1.0}}
    a["skipped"] = {"limits": "not run"}
    b = _results_doc({"limits.patrol.a": 1.1})
    b["suites"] = {"limits": {"results": {}, "elapsed_s": 2.0}}
    merged = merge_documents([a, b])
    assert set(merged["suites"]) == {"scaling", "limits"}
    assert merged["ratios"] == {"scaling.growth.total.1e4": 9.0, "limits.patrol.a": 1.1}
    assert "limits" not in merged["skipped"]
    with pytest.raises(InvalidParameterError, match="profiles"):
        merge_documents([a, dict(b, profile="full")])
    pa, pb = tmp_path / "a.json", tmp_path / "b.json"
    pa.write_text(json.dumps(a))
    pb.write_text(json.dumps(b))
    assert main(["bench", "--results", str(pa), str(pb), "--out", str(tmp_path / "o")]) == 0
    assert set(json.loads((tmp_path / "o" / "bench-quick.json").read_text())["suites"]) == {
        "scaling",
        "limits",
    }


def test_run_isolated_peak_is_the_childs_own_under_a_large_parent() -> None:
    # regression: ru_maxrss of a spawned child starts at the parent's resident size (Linux keeps
    # it across exec), so under a large parent (a full test run) the child set no new mark
    held = np.ones(75_000_000)  # 600 MB resident in this (parent) process
    n = 50_000_000  # 400 MB in the child
    rep = timing.run_isolated(_allocate, {"n": n}, timeout=120)
    assert held.size and rep["new_high_water"]
    assert 0.9 * 8 * n <= rep["rss_peak_delta_bytes"] < 2 * 8 * n
