"""The report's lane-patrol section and the lanes_compare helpers."""

from __future__ import annotations

import math

import numpy as np

from coverage_opt.experiments.kinds import KINDS, resolve_kind
from coverage_opt.experiments.lane_runs import FIELD_POLYGON, turn_count
from coverage_opt.experiments.sections.lanes import FIELDS2COVER, comparison_rows, section_lanes


def _rec(region, patrol, t, planned=100.0):
    return {"status": "ok", "result": {
        "region": region, "patrol": patrol, "radius": 3.0, "min_turning_radius": 0.71,
        "planned_length": planned, "executed_length": planned * 1.1,
        "time_to_full_coverage": t, "turns": 4, "peak_steer_rate": 1.2, "max_outside": 0.0,
    }}


class _Ctx:
    def __init__(self, recs):
        self.recs = recs

    def kind(self, name):
        return self.recs if name == "lanes_compare" else []


def test_rows_compare_with_the_smooth_hex_spiral():
    recs = [_rec("b", "lanes", 80.0), _rec("b", "hex-smooth", 100.0), _rec("b", "hex-paper", None),
            _rec("a", "lanes", None)]
    rows = comparison_rows(recs)
    assert [r[:2] for r in rows] == [("a", "lanes"), ("b", "hex-paper"), ("b", "hex-smooth"),
                                     ("b", "lanes")]
    assert rows[0][4] == "never" and rows[3][5] == "0.800" and rows[2][5] == "–"


def test_section_pages_and_reference():
    assert section_lanes(_Ctx([])) is None
    pages = section_lanes(_Ctx([_rec("b", "lanes", 80.0), _rec("b", "hex-smooth", 100.0)]))
    assert pages and len(pages) >= 1
    assert "Fields2Cover 2.1" in FIELDS2COVER and "1287.5" in FIELDS2COVER
    import matplotlib.pyplot as plt

    for p in pages:
        plt.close(p)


def test_kind_is_registered_and_the_field_is_100_by_60():
    assert KINDS["lanes_compare"].endswith(":run_lanes_compare")
    assert callable(resolve_kind("lanes_compare"))
    p = np.array(FIELD_POLYGON)
    sides = np.hypot(*np.diff(np.vstack([p, p[:1]]), axis=0).T)
    assert np.allclose(sides, [100, 60, 100, 60])
    assert abs(math.degrees(math.atan2(p[1, 1], p[1, 0])) - 30.0) < 1e-9


def test_turn_count_counts_sharp_direction_changes():
    sq = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0.5, 0], [0, 0.4, 0]]
    assert turn_count(sq) == 3  # three 90 degree turns; the straight continuation is none
    assert turn_count([[0, 0, 0], [1, 0, 0]]) == 0
