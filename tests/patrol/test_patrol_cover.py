"""End-to-end tests of the patrol stage on covers from ``cover_region`` and of its CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import connected_components

from coverage_opt.cli import main
from coverage_opt.cover.modes import cover_region
from coverage_opt.cover.region import Region
from coverage_opt.errors import InvalidParameterError
from coverage_opt.patrol import (
    LEG_STEP,
    check_patrol,
    drop_edges_outside,
    lattice_neighbours,
    plan_patrol,
)
from coverage_opt.types import Pose

S3 = math.sqrt(3.0)


def def1(a, b) -> bool:
    """Def. 1 (corrected) straight from the indices: an independent statement of the rule."""
    (la, ka), (lb, kb) = a, b
    if la == lb:
        return abs(ka - kb) == 1
    if abs(la - lb) != 1:
        return False
    return kb - ka in ((0, -1) if la % 2 == 1 else (0, 1))


@st.composite
def random_regions(draw):
    """Convex hulls and star-shaped polygons, some with a hole; about 5-15 R_c across."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    kind = draw(st.sampled_from(["convex", "star", "holed"]))
    scale = draw(st.floats(5.0, 15.0))
    if kind == "convex":
        pts = rng.uniform(-1, 1, size=(draw(st.integers(3, 12)), 2)) * [scale, scale / 2]
        poly = shapely.MultiPoint(pts).convex_hull
        assume(poly.geom_type == "Polygon")
        region = Region.from_vertices(np.asarray(poly.exterior.coords)[:-1])
    else:
        n = draw(st.integers(5, 12))
        ang = np.sort(rng.uniform(0, 2 * np.pi - 1e-2, n)) + np.linspace(0, 1e-2, n)
        rad = scale * rng.uniform(0.45, 1.0, n)
        shell = np.c_[rad * np.cos(ang), rad * np.sin(ang)]
        # sorted angles do not make a simple polygon when a gap exceeds pi (or the angles wrap
        # past 2 pi): such shells are invalid inputs, rejected before Region raises on them
        assume(shapely.Polygon(shell).is_valid)
        holes = None
        if kind == "holed":
            holes = [0.15 * scale * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1.0]])]
            assume(shapely.Polygon(shell).contains(shapely.Polygon(holes[0]).buffer(0.1)))
        region = Region.from_vertices(shell, holes=holes)
    assume(region.polygon.is_valid and region.polygon.area > 4.0)
    return region


@settings(max_examples=60, deadline=None)
@given(region=random_regions(), mode=st.sampled_from(["paper", "complete"]), closed=st.booleans())
def test_property_waypoints_in_region_and_steps_between_neighbours(region, mode, closed):
    cover = cover_region(region, 1.0)
    assume(cover.count >= 1)
    path = plan_patrol(cover, mode=mode, closed=closed)
    assert check_patrol(path) == ()
    poly = region.polygon
    # every waypoint in the region or on its boundary
    assert np.all(shapely.distance(poly, shapely.points(path.poses[:, :2])) <= 1e-9)
    lat = cover.lattice
    graph = lattice_neighbours(lat, cover.centers, cover.radius)
    # the planner drives only Def. 1 pairs whose segment stays in the region
    graph = drop_edges_outside(
        graph, cover.centers, poly, region.distance_to_boundary(cover.centers)
    )
    connected = connected_components(graph, directed=False)[0] == 1
    for i, (a, b) in enumerate(zip(path.route[:-1], path.route[1:], strict=True)):
        on = lat[a, 0] > 0 and lat[b, 0] > 0
        if on and def1(lat[a], lat[b]):
            assert math.dist(cover.centers[a], cover.centers[b]) == pytest.approx(S3)
            continue
        # not a Def. 1 step: only a jump over a bridge, when the neighbour graph is disconnected
        assert mode == "complete" and path.kinds[i] != LEG_STEP and not connected
        seg = shapely.LineString([cover.centers[a], cover.centers[b]])
        assert poly.buffer(1e-9).covers(seg)
    if mode == "complete" and region.is_convex:
        assert path.visited_fraction == 1.0
        assert sorted(path.order.tolist()) == list(range(cover.count))


def test_determinism_on_a_cover():
    region = Region.from_vertices([[0, 0], [14, 0], [14, 5], [5, 5], [5, 12], [0, 12]])
    cover = cover_region(region, 1.0)
    a = plan_patrol(cover, Pose(1, 1, 0), closed=True)
    b = plan_patrol(cover_region(region, 1.0), Pose(1, 1, 0), closed=True)
    np.testing.assert_array_equal(a.route, b.route)
    np.testing.assert_array_equal(a.poses, b.poses)


@pytest.mark.parametrize(
    "vertices",
    [
        [[0, 0], [12, 0], [12, 9], [0, 9]],
        [[0, 0], [16, 2], [9, 11]],
        [[3 * math.cos(t) * 4, 3 * math.sin(t) * 2] for t in np.linspace(0, 2 * np.pi, 13)[:-1]],
    ],
)
def test_complete_on_convex_covers_visits_each_centre_once(vertices):
    cover = cover_region(Region.from_vertices(vertices), 1.0)
    path = plan_patrol(cover)
    assert check_patrol(path) == ()
    assert sorted(path.order.tolist()) == list(range(cover.count))
    first = path.route[np.r_[True, path.kinds == LEG_STEP]]
    assert len(set(first.tolist())) == first.size  # steps never repeat a centre
    assert path.metrics()["length_ratio"] >= 1.0 - 1e-12


def test_augmented_vertices_are_reached():
    region = Region.from_vertices([[0, 0], [10, 0], [10, 0.8], [0, 3]])
    cover = cover_region(region, 1.0, augment_vertices=True)
    assert np.any(cover.lattice[:, 0] < 0)  # some vertex was added off the lattice
    path = plan_patrol(cover)
    assert check_patrol(path) == () and path.visited_fraction == 1.0


# ------------------------------------------------------------------------------------------
# CLI
# ------------------------------------------------------------------------------------------


@pytest.fixture
def region_file(tmp_path):
    p = tmp_path / "l.toml"
    p.write_text("[region]\npolygon = [[0, 0], [12, 0], [12, 4], [4, 4], [4, 10], [0, 10]]\n")
    return p


# The patrol (walk, order, jumps) is under test here, not the waypoint states: the paper states
# skip the route search (R_c = 1 m is below the default car's 1.19 m turning radius).
PAPER_STATES = ["--waypoint-states", "paper"]


def test_cli_patrol_json(region_file, capsys):
    argv = ["patrol", "--region", str(region_file), "--radius", "1", *PAPER_STATES, "--json"]
    assert main(argv) == 0
    doc = json.loads(capsys.readouterr().out)
    for key in ("waypoints", "order", "centers", "length", "visited_fraction", "jumps"):
        assert key in doc
    wp = np.array(doc["waypoints"])
    centers = np.array(doc["centers"])
    route = np.array(doc["route"])
    assert wp.shape == (route.size, 3)
    np.testing.assert_allclose(wp[:, :2], centers[route])
    assert sorted(doc["order"]) == list(range(len(centers)))
    assert doc["visited_fraction"] == 1.0 and doc["check"] == []
    legs = np.hypot(*np.diff(wp[:, :2], axis=0).T)
    assert doc["length"] == pytest.approx(legs.sum())
    assert doc["jumps"] == doc["metrics"]["jumps"]


def test_cli_patrol_paper_mode_and_start(region_file, capsys):
    argv = ["patrol", "--region", str(region_file), "--radius", "1", "--mode", "paper",
            *PAPER_STATES]
    assert main([*argv, "--start", "11", "0.5", "3.1", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    centers = np.array(doc["centers"])
    nearest = int(np.argmin(np.hypot(*(centers - [11, 0.5]).T)))
    assert doc["order"][0] == nearest and doc["jumps"] == 0
    assert doc["visited_fraction"] == pytest.approx(len(doc["order"]) / len(centers))
    assert main(argv) == 0  # the text summary
    assert "visited" in capsys.readouterr().out


def test_cli_patrol_bad_input(region_file, tmp_path, capsys):
    assert main(["patrol", "--region", str(region_file), "--radius", "-1", "--json"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("coverage-opt patrol: error:") and err.count("\n") == 1
    missing = tmp_path / "nope.toml"
    assert main(["patrol", "--region", str(missing), "--radius", "1"]) == 2
    assert "nope.toml" in capsys.readouterr().err
    argv = ["patrol", "--region", str(region_file), "--radius", "1", "--start", "nan", "0", "0"]
    assert main(argv) == 2
    assert "--start" in capsys.readouterr().err


def test_cover_without_centres_is_a_clear_error(tmp_path, capsys):
    tiny = Region.from_vertices([[0.0, 0.1], [0.3, 0.1], [0.1, 0.3]])
    cover = cover_region(tiny, 1.0)
    assert cover.count == 0  # Step 4 drops the only centre, which lies outside the triangle
    with pytest.raises(InvalidParameterError, match="the cover has no disk centres"):
        plan_patrol(cover)
    f = tmp_path / "tiny.toml"
    f.write_text("[region]\npolygon = [[0, 0.1], [0.3, 0.1], [0.1, 0.3]]\n")
    assert main(["patrol", "--region", str(f), "--radius", "1"]) == 2
    err = capsys.readouterr().err
    assert "no disk centres" in err and "smaller radius" in err and len(err.splitlines()) == 1


def test_complete_visits_every_centre_on_a_thin_triangle():
    # Found by the property test above (hypothesis); full-precision vertices.
    region = Region.from_vertices(
        [
            [-11.274874615927784, -3.5808164278350967],
            [8.19796064307719, 1.1178530141101288],
            [-11.044140149036638, -0.9098393248295381],
        ]
    )
    assert region.is_convex
    cov = cover_region(region, 1.0)
    for wheelbase in (0.0, 0.5):
        for closed in (False, True):
            path = plan_patrol(cov, mode="complete", closed=closed, wheelbase=wheelbase)
            assert path.visited_fraction == 1.0
            assert check_patrol(path) == ()
            # the graph is a chain 0-...-4 =5-6= 7 =8 (=: bridges); the walk starts at the
            # isolated 7, jumps to the end 8 and backs out along the straight corridor 8-7-6
            assert path.route[:4].tolist() == [7, 8, 7, 6]
            assert path.gears[:3].tolist() == [1, -1, -1]
