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
from coverage_opt.patrol.lane_cells import (
    cell_width,
    convex_cells,
    is_convex,
    sweep_angles,
    transfer_path,
)
from coverage_opt.patrol.lanes import (
    ARC_STEP,
    LEG_LANE,
    LEG_RING,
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
    for sweep in [None, *sweep_angles(poly)]:  # every candidate sweep is a partition
        cells = convex_cells(poly, sweep)
        assert len(cells) >= 2
        assert sum(c.area for c in cells) == pytest.approx(poly.area, rel=1e-9)
        assert shapely.union_all(cells).symmetric_difference(poly).area < 1e-6 * poly.area
    assert all(is_convex(c) for c in convex_cells(poly))
    p = plan_lanes(poly, 3.0, min_turning_radius=0.71)
    assert len(p.cells) >= 2 and all(is_convex(c.polygon) for c in p.cells)
    # transfers stay inside the region
    tr = np.flatnonzero(np.asarray(p.kinds) == LEG_TRANSFER)
    for k in tr:
        seg = shapely.LineString(p.poses[k : k + 2, :2])
        assert poly.buffer(1e-9).covers(seg)


def test_the_pond_is_cut_along_its_edges_into_cells_no_thinner_than_two_lanes():
    """The default sweep (along x) cuts two 1 m slivers along the pond (6 cells, rings and
    transfers the route needed 14 via poses for); the sweep along the pond's short edges cuts
    4 cells at least 8 m wide, the shortest design without thin cells."""
    poly = load_named_regions(["field-with-pond"])["field-with-pond"].polygon
    default = convex_cells(poly)
    assert len(default) == 6 and min(cell_width(c) for c in default) < 1.0 + 1e-9
    p = plan_lanes(poly, 3.0, min_turning_radius=0.71)
    widths = [cell_width(c.polygon) for c in p.cells]
    assert len(widths) == 4 and min(widths) >= 2.0 * p.plan_radius
    # the sweep along the pond's edges (1, 6): those edges bound the cells
    along = convex_cells(poly, math.atan2(6.0, 1.0))
    assert sorted(round(c.polygon.area, 6) for c in p.cells) == sorted(
        round(c.area, 6) for c in along
    )
    assert p.length < 230.0  # the 6-cell design: 224.8 m


@pytest.mark.parametrize("name", ["L-shape", "U-courtyard"])
def test_wide_default_cells_are_kept(name):
    poly = load_named_regions([name])[name].polygon
    default = convex_cells(poly)
    p = plan_lanes(poly, 3.0, min_turning_radius=0.71)
    assert min(cell_width(c) for c in default) >= 2.0 * p.plan_radius
    got = sorted(round(c.polygon.area, 6) for c in p.cells)
    assert got == sorted(round(c.area, 6) for c in default)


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


def _field_context():
    from coverage_opt.cover.region import Region
    from coverage_opt.motion.route_eval import RouteContext
    from coverage_opt.motion.vehicle import Vehicle

    veh = Vehicle(wheelbase=1.0, radius=0.5, max_steer=math.atan(0.4), max_steer_rate=1.5)
    return veh, RouteContext(veh, region=Region(FIELD), index="curvature")


def test_every_leg_of_the_field_route_passes_the_route_check_from_the_arc_headings():
    """The field's turns (r_t = 1.25 r_min = 3.125 m, wheelbase 1 m) are drivable as designed:
    the route search from :meth:`LanePatrol.route_headings` leaves no leg over a limit and
    needs no via pose (from the guide point's tangents it left 3 turn legs at 0.3995 rad
    against the 0.3805 rad steering limit)."""
    from coverage_opt.motion.route import route_states

    veh, ctx = _field_context()
    p = plan_lanes(FIELD, 2.5, min_turning_radius=veh.min_turning_radius)
    s = route_states(p.poses[:, :2], p.gears, ctx, theta=p.route_headings(veh.wheelbase),
                     fixed=p.fixed_states)
    assert s.feasible and s.vias == 0
    assert float(s.legs.peak_steer.max()) <= veh.max_steer
    assert float(s.legs.peak_steer_rate.max()) <= veh.max_steer_rate
    assert float(s.legs.outside.max()) <= 0.0
    # the planned legs are the design: within 0.1 % of its length
    assert float(s.legs.length.sum()) == pytest.approx(p.length, rel=1e-3)


def test_route_headings_are_the_robot_headings_on_a_designed_arc():
    """Inside a designed arc of radius r_t the guide point (l / 2 ahead of the rear axle) runs
    on that circle: the robot's heading is the tangent turned by asin(l / 2 r_t) towards the
    outside of the turn."""
    p = plan_lanes(shapely.box(0, 0, 30, 20), 3.0, min_turning_radius=0.71)
    l = 0.6  # noqa: E741
    k = np.asarray(p.curvature)
    inside = np.flatnonzero(np.isclose(np.abs(k), 1.0 / p.turn_radius, rtol=1e-6))
    assert inside.size >= 4
    off = np.asarray(p.route_headings(l)) - p.poses[:, 2]
    off = (off + np.pi) % (2 * np.pi) - np.pi
    want = -np.sign(k[inside]) * math.asin(0.5 * l / p.turn_radius)
    assert np.allclose(off[inside], want, atol=1e-9)
    assert np.allclose(off[k == 0.0], 0.0)


def test_lane_ring_joins_are_one_arc_of_the_turn_radius():
    """Every join between a lane and the ring on the field: the waypoints from the lane's end
    to the ring (or from the ring to the lane's start) lie on one circle of radius r_t tangent
    to the lane, its centre r_t to the left of the lane end."""
    p = plan_lanes(FIELD, 2.5, min_turning_radius=2.5)
    kinds = np.asarray(p.kinds)
    poses = np.asarray(p.poses)
    rt = p.turn_radius
    joins = 0
    for i in range(1, kinds.size):
        out = kinds[i - 1] == LEG_LANE and kinds[i] == LEG_RING
        into = kinds[i - 1] == LEG_RING and kinds[i] == LEG_LANE
        if not (out or into):
            continue
        joins += 1
        e = poses[i]  # the lane end (out) / start (into)
        h = e[2]
        c = e[:2] + rt * np.array([-math.sin(h), math.cos(h)])
        arc = poses[i : i + 4] if out else poses[i - 3 : i + 1]
        assert np.allclose(np.hypot(*(arc[:, :2] - c).T), rt, atol=1e-6)
        turn = (arc[-1, 2] - arc[0, 2] + np.pi) % (2 * np.pi) - np.pi
        assert turn == pytest.approx(0.5 * math.pi, abs=1e-6)  # the ring is across the lanes
    assert joins == 2  # out of the even pass onto the ring, off the ring into the odd pass


def test_convex_cells_cut_at_the_vertices_own_ordinates():
    """An L whose coordinates are not round to 12 digits: two rectangles (the slabs were cut at
    rounded ordinates, leaving a 1e-14 m sliver along the arm that the merge joined to the
    other rectangle: a 'cell' 20.7 m wide of 43.4 m^2)."""
    e = 4.643505656472988
    f = 7.356494343527012
    poly = shapely.Polygon([(e, e), (e, 23.35649434352701), (f, 23.35649434352701), (f, f),
                            (25.35649434352701, f), (25.35649434352701, e)])
    cells = convex_cells(poly)
    assert len(cells) == 2
    assert sum(c.area for c in cells) == pytest.approx(poly.area, rel=1e-12)
    for c in cells:  # each is its own bounding box
        assert shapely.box(*c.bounds).area == pytest.approx(c.area, rel=1e-9)


def _ring_arc_radii(p) -> set[float]:
    """Radii [m] of the ring's designed arcs (legs that turn), rounded to 1 mm."""
    poses = np.asarray(p.poses)
    kinds = np.asarray(p.kinds)
    out = set()
    for i in np.flatnonzero(kinds == LEG_RING):
        turn = abs((poses[i + 1, 2] - poses[i, 2] + np.pi) % (2 * np.pi) - np.pi)
        if turn > 1e-6:
            chord = math.hypot(*(poses[i + 1, :2] - poses[i, :2]))
            out.add(round(chord / (2.0 * math.sin(0.5 * turn)), 3))
    return out


@pytest.mark.parametrize(("name", "factor"), [("rectangle-30x20", 1.6), ("rotated-rect", 1.0)])
def test_ring_corners_are_as_gentle_as_the_lane_count_allows(name, factor):
    """The ring's corner arcs get 1.6 r_t where that leaves the cell's lanes as with r_t
    corners (the 30 x 20 rectangle), r_t where 1.3 r_t would already cost a lane (the rotated
    rectangle)."""
    from coverage_opt.patrol.lanes import RING_CORNER_FACTORS, _plan_cell_with

    region = load_named_regions([name])[name]
    p = plan_lanes(region, 3.0, min_turning_radius=0.6 / math.tan(0.7))
    radii = _ring_arc_radii(p)  # the corner arcs, and the lane-ring joins (one leg each)
    for f in RING_CORNER_FACTORS:
        near = any(r == pytest.approx(f * p.turn_radius, abs=2e-3) for r in radii)
        assert near == (f == factor), (f, radii)
    cell = p.cells[0]
    tight = _plan_cell_with(cell.polygon, p.plan_radius, p.turn_radius, None, False,
                            p.turn_radius)
    assert cell.lanes == tight.lanes
    if factor < RING_CORNER_FACTORS[0]:
        gentler = _plan_cell_with(cell.polygon, p.plan_radius, p.turn_radius, None, False,
                                  RING_CORNER_FACTORS[-2] * p.turn_radius)
        assert gentler.lanes > tight.lanes


def test_ring_only_cells_are_entered_where_the_robot_arrives():
    """U-courtyard: three ring-only cells; entered at their ends the transfers cross the
    courtyard (design 190.6 m), entered at the ring waypoint nearest to the robot 161.5 m."""
    from coverage_opt.patrol.lane_cells import order_cells
    from coverage_opt.patrol.lanes import _plan_cell

    poly = load_named_regions(["U-courtyard"])["U-courtyard"].polygon
    p = plan_lanes(poly, 3.0, min_turning_radius=0.71)
    assert [c.pattern for c in p.cells] == ["ring"] * 3
    assert p.length < 170.0
    designed = [_plan_cell(c, p.plan_radius, p.turn_radius, None, False)
                for c in convex_cells(poly)]
    ends = order_cells(designed, poly, None)
    anywhere = order_cells(designed, poly, None, rings=True)
    for c in anywhere:  # each still a closed ring, its waypoints those of a designed cell
        ps = np.asarray(c.poses)
        assert np.hypot(*(ps[0, :2] - ps[-1, :2])) < 1e-9
        assert any(
            {tuple(np.round(q, 9)) for q in ps[:, :2]}
            == {tuple(np.round(q, 9)) for q in np.asarray(d.poses)[:, :2]}
            for d in designed
        )

    def hops(order):
        return sum(
            math.hypot(*(np.asarray(b.poses)[0, :2] - np.asarray(a.poses)[-1, :2]))
            for a, b in zip(order[:-1], order[1:], strict=True)
        )

    assert hops(anywhere) < hops(ends) - 10.0  # 24.5 m against 36.0 m (straight hops)


def test_without_a_start_the_cell_order_with_the_shortest_hops_is_kept():
    """L-shape: from the first cell's first waypoint the greedy order's hop between its two
    cells is long (design 171.1 m); started from the best way to drive either cell, 152.7 m."""
    from coverage_opt.patrol.lane_cells import order_cells
    from coverage_opt.patrol.lanes import _plan_cell
    from coverage_opt.types import Pose

    poly = load_named_regions(["L-shape"])["L-shape"].polygon
    p = plan_lanes(poly, 3.0, min_turning_radius=0.71)
    assert p.length < 160.0
    designed = [_plan_cell(c, p.plan_radius, p.turn_radius, None, False)
                for c in convex_cells(poly)]

    def hops(order):
        return sum(
            math.hypot(*(np.asarray(b.poses)[0, :2] - np.asarray(a.poses)[-1, :2]))
            for a, b in zip(order[:-1], order[1:], strict=True)
        )

    free = hops(order_cells(designed, poly, None))
    for d in designed:  # started at either end of either cell: never shorter
        for q in (np.asarray(d.poses)[0], np.asarray(d.poses)[-1]):
            fixed = order_cells(designed, poly, Pose(float(q[0]), float(q[1]), float(q[2])))
            assert free <= hops(fixed) + 1e-9
    first = np.asarray(designed[0].poses)[0]
    assert free < hops(order_cells(designed, poly, Pose(*map(float, first)))) - 5.0
