"""Lane patrol (coverage_opt/patrol/lanes.py, lane_cells.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely import affinity

from coverage_opt.cover.path_certificate import path_covers
from coverage_opt.errors import InvalidParameterError
from coverage_opt.experiments.stage_runs import load_named_regions
from coverage_opt.patrol.lane_cells import convex_cells, is_convex, transfer_path
from coverage_opt.patrol.lanes import (
    ARC_STEP,
    LEG_LANE,
    LEG_TRANSFER,
    plan_lanes,
    ring_depth,
)

FIELD = affinity.rotate(shapely.box(0.0, 0.0, 100.0, 60.0), 30.0, origin=(0.0, 0.0))


def _design(poses: np.ndarray, step: float = 0.05) -> np.ndarray:
    """The designed polyline sampled every ``step`` metres (its chords are the design)."""
    out = [poses[:1, :2]]
    for a, b in zip(poses[:-1, :2], poses[1:, :2], strict=True):
        n = max(int(math.ceil(math.hypot(*(b - a)) / step)), 1)
        s = np.linspace(0.0, 1.0, n + 1)[1:, None]
        out.append(a + s * (b - a))
    return np.vstack(out)


def test_field_lanes_follow_the_long_side_and_the_design_covers_it():
    p = plan_lanes(FIELD, 2.5, min_turning_radius=2.5)
    cell = p.cells[0]
    assert math.degrees(cell.angle) == pytest.approx(30.0, abs=1e-6)
    assert cell.spacing <= 2.0 * p.plan_radius + 1e-12
    assert cell.pattern == "skip"  # lanes < 2 r_t apart: two passes, turns over two gaps
    # every waypoint inside the field, and the designed path covers it with R_c plus the
    # sagitta of the chords that replace its arcs here (the driven legs follow the arcs)
    assert np.all(shapely.contains_xy(FIELD.buffer(1e-9), p.poses[:, 0], p.poses[:, 1]))
    sagitta = p.turn_radius * (1.0 - math.cos(0.5 * ARC_STEP))
    assert path_covers(FIELD, _design(p.poses), 2.5 + sagitta)
    # ... but not with the planning radius minus the slack: the design has no spare metres
    assert not path_covers(FIELD, _design(p.poses), 0.9 * p.plan_radius)
    lane = np.hypot(*np.diff(p.poses[:, :2], axis=0).T)[np.asarray(p.kinds) == LEG_LANE].sum()
    assert p.length > lane > 0.6 * p.length
    fixed = np.isfinite(p.fixed_states[:, 1])
    assert np.all(p.fixed_states[fixed, 1] == 0.0) and fixed.sum() >= 2 * cell.lanes


@pytest.mark.parametrize("name", ["rectangle-30x20", "rotated-rect", "pentagon"])
def test_convex_builtin_regions_are_covered_by_the_design(name):
    region = load_named_regions([name])[name]
    p = plan_lanes(region, 3.0, min_turning_radius=0.71)
    assert len(p.cells) == 1
    sagitta = p.turn_radius * (1.0 - math.cos(0.5 * ARC_STEP))
    assert path_covers(region.polygon, _design(p.poses), 3.0 + sagitta)
    assert np.all(shapely.contains_xy(region.polygon.buffer(1e-9), p.poses[:, 0], p.poses[:, 1]))


@pytest.mark.parametrize("name", ["L-shape", "U-courtyard", "field-with-pond"])
def test_non_convex_regions_are_split_into_convex_cells(name):
    poly = load_named_regions([name])[name].polygon
    cells = convex_cells(poly)
    assert len(cells) >= 2
    assert all(is_convex(c) for c in cells)
    assert sum(c.area for c in cells) == pytest.approx(poly.area, rel=1e-9)
    assert shapely.union_all(cells).symmetric_difference(poly).area < 1e-6 * poly.area
    p = plan_lanes(poly, 3.0, min_turning_radius=0.71)
    assert len(p.cells) == len(cells)
    # transfers stay inside the region
    tr = np.flatnonzero(np.asarray(p.kinds) == LEG_TRANSFER)
    for k in tr:
        seg = shapely.LineString(p.poses[k : k + 2, :2])
        assert poly.buffer(1e-9).covers(seg)


def test_transfer_goes_around_a_notch():
    u = shapely.Polygon([(0, 0), (30, 0), (30, 24), (21, 24), (21, 9), (9, 9), (9, 24), (0, 24)])
    pts = transfer_path(u, np.array([4.0, 20.0]), np.array([26.0, 20.0]), 1.0)
    assert pts.shape[0] >= 4
    assert u.buffer(1e-9).covers(shapely.LineString(pts))
    assert np.allclose(pts[0], [4, 20]) and np.allclose(pts[-1], [26, 20])


def test_ring_depth_formula_and_sharp_corners():
    assert ring_depth(shapely.box(0, 0, 10, 10), 1.0, 0.5) == pytest.approx(
        1.5 * math.sin(math.pi / 4) - 0.5
    )
    sharp = shapely.Polygon([(0, 0), (20, 0), (0, 3)])  # about 8.5 degrees
    assert ring_depth(sharp, 1.0, 1.0) < 0.0


def test_closed_patrol_returns_to_its_start():
    p = plan_lanes(shapely.box(0, 0, 30, 20), 2.0, min_turning_radius=0.7, closed=True)
    assert np.allclose(p.poses[0], p.poses[-1], atol=1e-9)
    assert p.closed
    sagitta = p.turn_radius * (1.0 - math.cos(0.5 * ARC_STEP))
    assert path_covers(shapely.box(0, 0, 30, 20), _design(p.poses), 2.0 + sagitta)


def test_bad_input_is_a_clear_error():
    with pytest.raises(InvalidParameterError, match="radius"):
        plan_lanes(FIELD, 0.0)
    with pytest.raises(InvalidParameterError, match="slack"):
        plan_lanes(FIELD, 2.5, slack=0.7)
    with pytest.raises(InvalidParameterError, match="min_turning_radius"):
        plan_lanes(FIELD, 2.5, min_turning_radius=-1.0)
    with pytest.raises(InvalidParameterError, match="region"):
        plan_lanes("field", 2.5)
