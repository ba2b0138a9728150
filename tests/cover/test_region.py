"""Regions: constructors, validation messages, orientation, distances, containment."""

from __future__ import annotations

import json

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Point, Polygon

from coverage_opt.cover.region import (
    NUMPY_DISTANCE_MAX_SEGMENTS,
    Region,
    load_region,
    load_regions,
    segment_distances,
)
from coverage_opt.errors import InvalidRegionError
from tests.cover_strategies import regions

SQUARE = [[0, 0], [4, 0], [4, 4], [0, 4]]
HOLE = [[1, 1], [2, 1], [2, 2], [1, 2]]


@pytest.mark.parametrize(
    ("vertices", "message"),
    [
        ([], "empty"),
        ([[0, 0], [1, 0]], "at least 3 distinct vertices, got 2"),
        ([[0, 0], [1, 0], [0, 0], [1, 0]], "at least 3 distinct vertices, got 2"),
        ([[0, 0], [1, 0], [2, 0]], "zero area"),
        ([[0, 0], [1, 1], [1, 0], [0, 1]], "self-intersecting"),
        ([[0, 0], [1, 0], [np.inf, 1]], "non-finite"),
        ([[0, 0], [1, 0], [np.nan, 1]], "non-finite"),
        ([0, 1, 2], "shape"),
        ("abc", "pairs"),
    ],
)
def test_invalid_vertices_are_rejected_with_a_clear_message(vertices, message) -> None:
    with pytest.raises(InvalidRegionError, match=message):
        Region.from_vertices(vertices)


def test_invalid_error_is_also_a_value_error() -> None:
    with pytest.raises(ValueError):
        Region.from_vertices([[0, 0], [1, 0]])


def test_orientation_vertices_and_holes() -> None:
    cw = SQUARE[::-1]
    r = Region.from_vertices(cw + [cw[0]], holes=[HOLE])  # closing point accepted
    assert r.polygon.exterior.is_ccw
    assert not r.polygon.interiors[0].is_ccw
    assert r.vertices.shape == (4, 2)
    assert len(r.holes) == 1 and r.holes[0].shape == (4, 2)
    assert r.area == pytest.approx(15.0)
    assert not r.is_convex  # a region with a hole is not convex
    assert r.all_vertices.shape == (8, 2)
    assert r.boundary_segments.shape == (8, 2, 2)


def test_convexity_flag() -> None:
    assert Region.from_vertices(SQUARE).is_convex
    # collinear vertex on an edge keeps it convex
    assert Region.from_vertices([[0, 0], [2, 0], [4, 0], [4, 4], [0, 4]]).is_convex
    assert not Region.from_vertices([[0, 0], [4, 0], [4, 4], [2, 1], [0, 4]]).is_convex


def test_hole_outside_shell_is_invalid() -> None:
    with pytest.raises(InvalidRegionError, match="not a valid polygon"):
        Region.from_vertices(SQUARE, holes=[[[5, 5], [6, 5], [6, 6]]])


def test_distances_include_holes_and_containment_is_closed() -> None:
    r = Region.from_vertices(SQUARE, holes=[HOLE])
    pts = np.array([[1.5, 1.3], [3.0, 3.0], [5.0, 2.0], [1.5, 0.5], [2.0, 1.5]])
    np.testing.assert_allclose(r.distance_to_boundary(pts), [0.3, 1.0, 1.0, 0.5, 0.0])
    np.testing.assert_array_equal(r.contains(pts), [False, True, False, True, True])
    np.testing.assert_allclose(r.distance(pts), [0.3, 0.0, 1.0, 0.0, 0.0])
    near = r.nearest_points(pts)
    np.testing.assert_allclose(near[0], [1.5, 1.0])  # from inside the hole to its edge
    np.testing.assert_allclose(near[2], [4.0, 2.0])
    np.testing.assert_allclose(near[1], pts[1])


@settings(max_examples=40, deadline=None)
@given(regions())
def test_distance_to_boundary_matches_shapely_pointwise(region: Region) -> None:
    rng = np.random.default_rng(0)
    x0, y0, x1, y1 = region.bounds
    pts = rng.uniform([x0 - 1, y0 - 1], [x1 + 1, y1 + 1], size=(50, 2))
    expected = [region.polygon.boundary.distance(Point(p)) for p in pts]
    np.testing.assert_allclose(region.distance_to_boundary(pts), expected, atol=1e-12)
    inside = [region.polygon.covers(Point(p)) for p in pts]
    np.testing.assert_array_equal(region.contains(pts), inside)
    near = region.nearest_points(pts)
    assert np.all(region.contains(near))
    assert np.all(region.distance(near) <= 1e-9)
    np.testing.assert_allclose(np.hypot(*(near - pts).T), region.distance(pts), atol=1e-9)


ACUTE = (
    "POLYGON ((-0.7441692958650105 -1.1237368148525735, 1.3050368733521696 -0.8161332810933128, "
    "0.7756559609708761 1.1078130945300013, 0.6589731354209297 1.4794022494225616, "
    "-0.6381458386944895 0.4759252101307325, -0.7441692958650105 -1.1237368148525735))"
)


def test_nearest_point_at_an_acute_corner_is_inside() -> None:
    # Found by hypothesis through cover_region(..., "certified"): GEOS's projection of this point
    # lands ~7e-10 m outside the acute corner at vertex 0, and a nudge along one edge's inward
    # normal only leaves through the other edge; the corner itself is the nearest point.
    region = Region.from_wkt(ACUTE)
    q = np.array([[-0.7057230370000949, -1.3798597204852636]])
    near = region.nearest_points(q)
    assert region.contains(near).all()
    np.testing.assert_array_equal(near[0], region.vertices[0])


@settings(max_examples=40, deadline=None)
@given(regions(), st.floats(0.01, 3.0), st.floats(-1.0, 1.0))
def test_nearest_points_from_each_corner_cone_are_inside(region: Region, dist, mix) -> None:
    # points just off every corner, between the extensions of its two edges: their nearest point
    # is the corner or a point of an adjacent edge near it, where GEOS's rounding bites
    for ring in (region.vertices, *region.holes):
        prev, nxt = np.roll(ring, 1, axis=0), np.roll(ring, -1, axis=0)
        a = (ring - prev) / np.hypot(*(ring - prev).T)[:, None]
        b = (ring - nxt) / np.hypot(*(ring - nxt).T)[:, None]
        d = (1 + mix) * a + (1 - mix) * b
        length = np.hypot(*d.T)
        ok = length > 1e-9
        q = ring[ok] + dist * d[ok] / length[ok, None]
        near = region.nearest_points(q)
        assert np.all(region.contains(near))
        np.testing.assert_allclose(np.hypot(*(near - q).T), region.distance(q), atol=1e-9)


def test_wkt_round_trip_and_errors() -> None:
    r = Region.from_vertices(SQUARE, holes=[HOLE])
    r2 = Region.from_wkt(r.polygon.wkt)
    assert r2.polygon.equals(r.polygon)
    with pytest.raises(InvalidRegionError, match="cannot parse WKT"):
        Region.from_wkt("POLYGON((0 0, 1 0")
    with pytest.raises(InvalidRegionError, match="must hold a POLYGON, got LineString"):
        Region.from_wkt("LINESTRING(0 0, 1 1)")
    with pytest.raises(InvalidRegionError, match="MultiPolygon with 2 parts"):
        Region.from_wkt("MULTIPOLYGON(((0 0,1 0,1 1,0 0)),((2 2,3 2,3 3,2 2)))")


def _geo_polygon(rings):
    return {"type": "Polygon", "coordinates": rings}


def test_geojson_geometry_feature_and_collection() -> None:
    rings = [SQUARE + [SQUARE[0]], HOLE + [HOLE[0]]]
    geom = _geo_polygon(rings)
    feature = {"type": "Feature", "properties": {}, "geometry": geom}
    coll = {"type": "FeatureCollection", "features": [feature]}
    for obj in (geom, feature, coll, json.dumps(coll)):
        r = Region.from_geojson(obj)
        assert r.area == pytest.approx(15.0)
        assert len(r.holes) == 1


@pytest.mark.parametrize(
    ("obj", "message"),
    [
        ({"type": "Point", "coordinates": [0, 0]}, "must be a Polygon, got 'Point'"),
        ({"type": "LineString", "coordinates": [[0, 0], [1, 1]]}, "must be a Polygon"),
        ({"type": "FeatureCollection", "features": []}, "exactly one feature, got 0"),
        ({"type": "Feature", "geometry": None}, "no geometry"),
        ({"coordinates": []}, "'type' member"),
        (
            {"type": "MultiPolygon", "coordinates": [[SQUARE], [[[5, 5], [6, 5], [6, 6]]]]},
            "not connected",
        ),
        (_geo_polygon([]), "non-empty list of rings"),
        (_geo_polygon([[[0, 0], [1, 1], [1, 0], [0, 1]]]), "self-intersecting"),
    ],
)
def test_geojson_errors(obj, message) -> None:
    with pytest.raises(InvalidRegionError, match=message):
        Region.from_geojson(obj)


def test_files_dispatch_on_extension(tmp_path) -> None:
    r = Region.from_vertices(SQUARE, holes=[HOLE])
    (tmp_path / "a.wkt").write_text(r.polygon.wkt)
    (tmp_path / "a.geojson").write_text(json.dumps(shapely.geometry.mapping(r.polygon)))
    (tmp_path / "a.toml").write_text(
        "[region]\npolygon = [[0, 0], [4, 0], [4, 4], [0, 4]]\n"
        "holes = [[[1, 1], [2, 1], [2, 2], [1, 2]]]\n"
    )
    for name in ("a.wkt", "a.geojson", "a.toml"):
        loaded = load_region(tmp_path / name)
        assert loaded.polygon.equals(r.polygon), name
    (tmp_path / "a.txt").write_text("x")
    with pytest.raises(InvalidRegionError, match="unknown region file type '.txt'"):
        load_region(tmp_path / "a.txt")
    with pytest.raises(InvalidRegionError, match="not found"):
        load_region(tmp_path / "missing.wkt")
    (tmp_path / "b.toml").write_text("[area]\nx = 1\n")
    with pytest.raises(InvalidRegionError, match=r"\[region\] table"):
        load_region(tmp_path / "b.toml")
    (tmp_path / "c.toml").write_text("[region]\npolygon = [[0, 0], [1, 0], [1, 1]]\nfoo = 1\n")
    with pytest.raises(InvalidRegionError, match="unknown key"):
        load_region(tmp_path / "c.toml")
    (tmp_path / "d.json").write_text("{not json")
    with pytest.raises(InvalidRegionError, match="not valid JSON"):
        load_region(tmp_path / "d.json")


def test_multipolygon_parts_each(tmp_path) -> None:
    mp = {"type": "MultiPolygon", "coordinates": [[SQUARE], [[[5, 5], [6, 5], [6, 6]]]]}
    (tmp_path / "m.geojson").write_text(json.dumps(mp))
    with pytest.raises(InvalidRegionError, match="parts='each'"):
        load_region(tmp_path / "m.geojson")
    parts = load_regions(tmp_path / "m.geojson", parts="each")
    assert [p.area for p in parts] == pytest.approx([16.0, 0.5])
    (tmp_path / "m.wkt").write_text("MULTIPOLYGON(((0 0,1 0,1 1,0 0)),((2 2,3 2,3 3,2 2)))")
    assert len(load_regions(tmp_path / "m.wkt", parts="each")) == 2


def test_from_curve_simplifies_within_tolerance() -> None:
    t = np.linspace(0, 2 * np.pi, 2000, endpoint=False)
    pts = np.c_[3 * np.cos(t), 2 * np.sin(t)]
    dense = Region.from_curve(pts)
    assert len(dense.vertices) == 2000
    coarse = Region.from_curve(pts, tolerance=1e-2)
    assert len(coarse.vertices) < 200
    assert shapely.hausdorff_distance(coarse.polygon.exterior, dense.polygon.exterior) <= 1e-2
    assert coarse.area == pytest.approx(np.pi * 6, rel=1e-2)
    with pytest.raises(InvalidRegionError, match="crosses itself"):
        Region.from_curve(np.c_[np.cos(t), np.sin(2 * t)])
    with pytest.raises(InvalidRegionError, match="tolerance"):
        Region.from_curve(pts, tolerance=-1)


def test_plain_constructor_rejects_other_geometries() -> None:
    with pytest.raises(InvalidRegionError, match="must be a Polygon, got LineString"):
        Region(shapely.LineString([(0, 0), (1, 1)]))
    with pytest.raises(InvalidRegionError, match="empty"):
        Region(Polygon())


@pytest.mark.parametrize(
    ("suffix", "text"),
    [
        (".geojson", '{"type": "Polygon", "name": "Z\xfcrich", "coordinates": '
                     "[[[0, 0], [1, 0], [1, 1], [0, 0]]]}"),
        (".wkt", "POLYGON ((0 0, 1 0, 1 1, 0 0)) -- Gr\xfcn"),
        (".toml", '# M\xfcnchen\n[region]\npolygon = [[0, 0], [1, 0], [1, 1]]\n'),
    ],
)
def test_non_utf8_files_are_a_region_error(tmp_path, suffix, text) -> None:
    # regression: latin-1 files crashed with a UnicodeDecodeError traceback
    path = tmp_path / f"latin1{suffix}"
    path.write_bytes(text.encode("latin-1"))
    with pytest.raises(InvalidRegionError, match=r"latin1.*not UTF-8 text \(byte 0xfc at offset"):
        load_region(path)
    with pytest.raises(InvalidRegionError, match="not UTF-8"):
        load_regions(path, parts="each")
    from coverage_opt.cli import main

    assert main(["cover", "--region", str(path), "--radius", "1"]) == 2


@pytest.mark.parametrize("offset", [0.0, 1e3, 5e6, 1e9])
def test_convexity_is_translation_invariant(offset: float) -> None:
    # regression: the tolerance grew with the square of the coordinates, so a 10 m square with
    # a 1 cm notch was "convex" at offset 5e6
    notch = np.array([[0, 0], [4.9, 0], [5, 0.01], [5.1, 0], [10, 0], [10, 10], [0, 10]])
    assert not Region.from_vertices(notch + offset).is_convex
    # a 1 mm notch on a 10 m edge too (a turn of 2e-4 rad)
    fine = np.array([[0, 0], [5, 0], [5, 0.001], [5.001, 0], [10, 0], [10, 10], [0, 10]])
    assert not Region.from_vertices(fine + offset).is_convex
    # collinear vertices given in decimals stay convex at any offset despite input rounding
    ring = [[0.1 * k, 0.0] for k in range(101)] + [[10.0, 10.0], [0.0, 10.0]]
    assert Region.from_vertices(np.array(ring) + offset).is_convex
    assert Region.from_vertices(np.array(SQUARE, dtype=float) + offset).is_convex


def test_geojson_positions_with_altitude(tmp_path) -> None:
    # regression: [x, y, z] positions (RFC 7946 section 3.1.1) were rejected as shape (n, 3)
    shell = [[0, 0, 12.5], [5, 0, 13.0], [5, 3, 12.0], [0, 3, 11.0], [0, 0, 12.5]]
    hole = [[1, 1], [2, 1, 7.0], [2, 2, 7.0], [1, 2], [1, 1]]  # mixed 2D and 3D positions
    r = Region.from_geojson({"type": "Polygon", "coordinates": [shell, hole]})
    assert r.area == pytest.approx(14.0) and r.vertices.shape == (4, 2)
    path = tmp_path / "z.geojson"
    path.write_text(json.dumps({"type": "MultiPolygon", "coordinates": [[shell]]}))
    assert load_regions(path, parts="each")[0].area == pytest.approx(15.0)
    with pytest.raises(InvalidRegionError, match=r"\[x, y\] pairs"):
        Region.from_geojson({"type": "Polygon", "coordinates": [[[0, 0], [1], [1, 1]]]})


@settings(max_examples=60, deadline=None)
@given(regions(), st.floats(1e-3, 1e6), st.floats(-1e6, 1e6))
def test_numpy_boundary_distance_is_bit_identical_to_shapely(
    region: Region, scale: float, offset: float
) -> None:
    """`segment_distances` reproduces GEOS's point-to-segment formula bit for bit: random
    points inside and around the region, its vertices, points on its edges and a hair off
    them, for scaled and shifted copies (the patrol's tie-breaks compare these values)."""
    geom = shapely.transform(region.polygon, lambda c: c * scale + offset)
    reg = Region(geom)
    assert len(reg.boundary_segments) <= NUMPY_DISTANCE_MAX_SEGMENTS
    rng = np.random.default_rng(7)
    x0, y0, x1, y1 = reg.bounds
    w = max(x1 - x0, y1 - y0)
    segs = reg.boundary_segments
    t = rng.uniform(0.0, 1.0, size=(len(segs), 1))
    on_edges = segs[:, 0] + t * (segs[:, 1] - segs[:, 0])
    pts = np.vstack(
        [
            rng.uniform([x0 - 0.2 * w, y0 - 0.2 * w], [x1 + 0.2 * w, y1 + 0.2 * w], (400, 2)),
            reg.all_vertices,
            on_edges,
            on_edges + rng.normal(size=on_edges.shape) * 1e-9 * w,
        ]
    )
    expected = shapely.distance(geom.boundary, shapely.points(pts))
    got = reg.distance_to_boundary(pts)
    np.testing.assert_array_equal(got, expected)
    np.testing.assert_array_equal(segment_distances(pts, segs), expected)


def test_boundary_distance_of_many_edges_uses_shapely_and_agrees() -> None:
    ang = np.linspace(0.0, 2.0 * np.pi, NUMPY_DISTANCE_MAX_SEGMENTS + 20, endpoint=False)
    reg = Region.from_vertices(np.column_stack([np.cos(ang), np.sin(ang)]) * 10.0)
    pts = np.random.default_rng(3).uniform(-12.0, 12.0, (300, 2))
    expected = shapely.distance(reg.polygon.boundary, shapely.points(pts))
    np.testing.assert_array_equal(reg.distance_to_boundary(pts), expected)
    np.testing.assert_array_equal(segment_distances(pts, reg.boundary_segments), expected)
    assert np.all(np.isinf(segment_distances(pts, np.zeros((0, 2, 2)))))


def test_vertex_and_coordinate_limits_are_checked_first() -> None:
    # issue 16: limits named in the message, before the geometry is built
    from coverage_opt.cover.region import MAX_COORDINATE, MAX_RING_VERTICES

    a = np.linspace(0.0, 2 * np.pi, MAX_RING_VERTICES + 1, endpoint=False)
    with pytest.raises(InvalidRegionError, match="MAX_RING_VERTICES"):
        Region.from_vertices(np.c_[np.cos(a), np.sin(a)])
    with pytest.raises(InvalidRegionError, match="MAX_COORDINATE"):
        Region.from_vertices([[0, 0], [10 * MAX_COORDINATE, 0], [0, 1]])
