"""The dense leg check is sound between its samples: a leg that cuts a hole's corner between
two samples is reported outside (the field-with-pond's sweep-up leg of issue 15), one that
passes the corner a few millimetres away is not."""

from __future__ import annotations

import numpy as np
import shapely
from shapely import affinity

from coverage_opt.cover.region import Region
from coverage_opt.motion.route_eval import (
    RouteContext,
    check_legs,
    evaluate_legs,
    leg_basis,
    signed_distance,
)
from coverage_opt.motion.vehicle import Vehicle

CAR = Vehicle(wheelbase=0.6, wheel_radius=0.15, radius=0.4, max_steer=0.7, max_steer_rate=1.5)
FIELD = [[0, 0], [32, 0], [34, 18], [16, 24], [0, 20]]
POND = [[12, 8], [20, 7], [21, 13], [13, 14]]
# the leg the closed loop drove 6 mm into the pond past its corner (13, 14): 20.6 m long
A = np.array([9.137, 9.549, 0.608, 0.229])
B = np.array([28.882, 15.334, -0.162, -0.228])


def _pond(dx: float = 0.0, dy: float = 0.0) -> Region:
    hole = affinity.translate(shapely.Polygon(POND), dx, dy)
    return Region(shapely.Polygon(FIELD, [list(hole.exterior.coords)]))


def _reference_depth(region: Region, n: int = 40_001) -> float:
    """Smallest signed distance of the leg's guide point to ∂Omega over n samples [m]."""
    ctx = RouteContext(CAR, region=region)
    seen: list[float] = []

    def sd(x, y):
        d = signed_distance(region, np.column_stack([np.ravel(x), np.ravel(y)]))
        seen.append(float(d.min()))
        return np.zeros(np.shape(x))

    s = np.linspace(0.0, 1.0, n)
    evaluate_legs(ctx, A[None, :2], A[None, 2], A[None, 3], B[None, :2], B[None, 2],
                  B[None, 3], np.zeros(1), s=s, basis=leg_basis(s), outside=sd)
    return min(seen)


def _check(region: Region, inset: float = 0.0):
    ctx = RouteContext(CAR, region=region).with_inset(inset)
    pts = np.array([A[:2], B[:2]])
    return check_legs(ctx, pts, [1], [A[2], B[2]], [A[3], B[3]])


def test_a_leg_that_cuts_a_hole_corner_between_samples_is_outside():
    region = _pond()
    depth = _reference_depth(region)
    assert depth < -0.015  # the leg cuts the corner by more than 15 mm
    legs = _check(region)
    assert not legs.feasible[0]
    assert legs.outside[0] >= -depth  # a bound: never less than the true excursion
    assert legs.outside[0] <= -depth + 0.002  # and tight (second pass every 2 mm)
    inset = _check(region, inset=0.03)
    assert inset.outside[0] >= 0.03 - depth


def test_a_leg_that_clears_the_corner_by_millimetres_is_inside():
    region = _pond(0.03, -0.03)  # the pond moved away from the leg
    depth = _reference_depth(region)
    assert 0.003 < depth < 0.05
    legs = _check(region)
    assert legs.feasible[0] and legs.outside[0] == 0.0
    # with an inset deeper than the clearance it is not
    deeper = _check(region, inset=depth + 0.002)
    assert not deeper.feasible[0] and deeper.outside[0] >= 0.002
