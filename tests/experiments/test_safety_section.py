"""The report's safety section (issue 14): cells, Wilson intervals, oracle classes."""

from __future__ import annotations

import math

import pytest

from coverage_opt.experiments.sections.safety import safety_cells, safety_table, wilson


def _rec(seed, movers, rm, *, collisions=0, avoidable=None, unavoidable=None, clear=0.2,
         solver="interval"):
    res = {
        "name": "patrol-small", "solver": solver, "seed": seed, "collisions": collisions,
        "min_clearance": clear, "coverage_complete": collisions == 0,
        "time_to_full_coverage": 250.0 + seed if collisions == 0 else None,
        "unsafe_fallbacks": 0,
    }
    if avoidable is not None:
        res["collisions_avoidable"] = avoidable
        res["collisions_unavoidable"] = unavoidable
        res["collision_events"] = [
            {"class": "avoidable", "after_change": {"t_change": 1.0, "avoidable": k > 0}}
            for k in range(avoidable)
        ] + [{"class": "unavoidable", "after_change": None}] * unavoidable
    return {
        "kind": "simulate", "status": "ok", "scenario_name": "patrol-small", "solver": solver,
        "seed": seed, "params": {"movers": movers, "sensing_radius": rm},
        "scenario": {"robot": {"sensing_radius": 8.0}}, "result": res,
    }


def test_wilson_matches_the_closed_form_and_is_proper():
    lo, hi = wilson(3, 30)
    p, n, z = 0.1, 30, 1.959963984540054
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    assert (lo, hi) == pytest.approx((centre - half, centre + half))
    assert wilson(0, 0) == (0.0, 1.0)
    for k in range(0, 11):
        lo, hi = wilson(k, 10)
        assert 0.0 <= lo <= k / 10 <= hi <= 1.0


def test_cells_group_runs_and_count_classes():
    recs = [
        _rec(0, 8, 3.0, collisions=1, avoidable=0, unavoidable=1, clear=-0.3),
        _rec(1, 8, 3.0, collisions=2, avoidable=1, unavoidable=1, clear=-0.1),
        _rec(2, 8, 3.0),
        _rec(0, 8, None),  # the scenario's own R_m (8 m)
        _rec(1, 8, None, collisions=1, clear=-0.05),  # recorded before the oracle
        {"kind": "simulate", "status": "error", "params": {}, "result": None},
    ]
    cells = safety_cells(recs)
    assert [(c.movers, c.sensing_radius, c.runs) for c in cells] == [
        ("8", 3.0, 3), ("8", 8.0, 2)
    ]
    a, b = cells
    assert (a.collided, a.avoidable, a.unavoidable, a.unclassified) == (2, 1, 1, 0)
    assert (a.events_avoidable, a.events_unavoidable, a.events_foreknowledge) == (1, 2, 1)
    assert a.complete == 1 and a.t_full_median == 252.0
    assert a.clearance_q[1] == pytest.approx(-0.1)
    assert (b.collided, b.unclassified) == (1, 1)
    cols, rows = safety_table(cells)
    assert len(rows) == 2 and all(len(r) == len(cols) for r in rows)
    assert rows[0][4].startswith("2/3 [")
