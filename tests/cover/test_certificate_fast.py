"""The hexagonal-interior fast path of ``certify`` against the full triangulation."""

from __future__ import annotations

from unittest import mock

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull, cKDTree

import coverage_opt.cover.certificate as certificate
from coverage_opt.cover.certificate import certify
from coverage_opt.cover.modes import cover_region
from coverage_opt.cover.region import Region
from tests.cover_strategies import regions


def _assert_same(fast: certificate.CoverageCertificate, full: certificate.CoverageCertificate,
                 centers: np.ndarray) -> None:
    assert fast.coverage_radius == pytest.approx(full.coverage_radius, rel=1e-12, abs=0)
    assert fast.complete == full.complete
    # the witness attains the radius
    d, _ = cKDTree(centers).query(fast.witness)
    assert d == pytest.approx(fast.coverage_radius, rel=1e-12)
    if np.isnan(full.uncovered_area):
        assert np.isnan(fast.uncovered_area)
    else:
        assert fast.uncovered_area == pytest.approx(full.uncovered_area, rel=1e-9, abs=1e-12)
    a, b = fast.uncovered_points, full.uncovered_points
    assert (len(a) == 0) == (len(b) == 0)
    if len(a):
        tol = 1e-9 * max(1.0, float(np.abs(centers).max()))
        assert np.all(cKDTree(b).query(a)[0] <= tol)
        assert np.all(cKDTree(a).query(b)[0] <= tol)


class _Counting:
    """Wraps scipy's Delaunay in the certificate module to record the triangulated site counts."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.sizes: list[int] = []
        real = certificate.Delaunay

        def counted(points, *args, **kwargs):  # type: ignore[no-untyped-def]
            self.sizes.append(len(points))
            return real(points, *args, **kwargs)

        monkeypatch.setattr(certificate, "Delaunay", counted)


@settings(max_examples=40, deadline=None)
@given(
    region=regions(scale=(3.0, 6.0)),
    mode=st.sampled_from(["paper", "certified"]),
    rel=st.floats(0.03, 0.07),
    n_extra=st.integers(0, 6),
    check=st.sampled_from([0.97, 1.0, 1.2]),
    seed=st.integers(0, 2**32 - 1),
)
def test_fast_path_matches_full(
    region: Region, mode: str, rel: float, n_extra: int, check: float, seed: int
) -> None:
    """Random regions (holes, non-convex), paper/certified covers, off-lattice centres added."""
    x0, y0, x1, y1 = region.polygon.bounds
    radius = rel * max(x1 - x0, y1 - y0)
    centers = cover_region(region, radius, mode).centers
    rng = np.random.default_rng(seed)
    extra = rng.uniform([x0, y0], [x1, y1], size=(n_extra, 2))
    centers = np.concatenate([centers, extra])
    r = radius * check
    _assert_same(certify(region, centers, r, fast=True), certify(region, centers, r, fast=False),
                 centers)


def test_fast_path_on_min_covers_with_holes() -> None:
    rng = np.random.default_rng(7)
    taken = 0
    for _ in range(4):
        s = rng.uniform(5.0, 8.0)
        corners = np.array([[0, 0], [1, 0], [1, 1], [0, 1]])
        hole = rng.uniform(0.3, 0.5) * s + rng.uniform(0.5, 1.5, size=(4, 2)) * corners
        region = Region.from_vertices([[0, 0], [s, 0], [s, s], [0, s]], holes=[hole])
        centers = cover_region(region, 0.4, "min").centers
        sizes = _record_sizes(lambda c=centers, g=region: certify(g, c, 0.4, fast=True))
        taken += sizes[0] < len(centers)
        for r in (0.4, 0.35):
            _assert_same(certify(region, centers, r, fast=True),
                         certify(region, centers, r, fast=False), centers)
    assert taken >= 1


def _record_sizes(call) -> list[int]:  # type: ignore[no-untyped-def]
    mp = pytest.MonkeyPatch()
    try:
        counter = _Counting(mp)
        call()
    finally:
        mp.undo()
    return counter.sizes


def test_fast_path_triangulates_far_fewer_sites(monkeypatch: pytest.MonkeyPatch) -> None:
    region = Region.from_vertices([[0, 0], [100, 0], [100, 100], [0, 100]])
    cover = cover_region(region, 1.0)
    n = len(cover.centers)
    assert n > 3500
    counter = _Counting(monkeypatch)
    fast = certify(region, cover.centers, 1.0)  # default: fast path from FAST_MIN_CENTERS on
    assert len(counter.sizes) == 1 and counter.sizes[0] < 0.2 * n
    full = certify(region, cover.centers, 1.0, fast=False)
    assert counter.sizes[1] == n + 4  # all centres and the four dummies
    _assert_same(fast, full, cover.centers)
    # an off-lattice centre inside removes only its neighbours from the interior
    moved = np.concatenate([cover.centers, [[50.3, 50.1]]])
    _assert_same(certify(region, moved, 1.0), certify(region, moved, 1.0, fast=False), moved)
    assert counter.sizes[2] < 0.2 * n


def test_fast_path_falls_back_when_it_cannot_prove() -> None:
    """Checked with a radius below the interior cells' bound: the full triangulation runs."""
    region = Region.from_vertices([[0, 0], [30, 0], [30, 30], [0, 30]])
    centers = cover_region(region, 1.0).centers
    sizes = _record_sizes(lambda: certify(region, centers, 0.9, fast=True))
    assert sizes[-1] == len(centers) + 4
    _assert_same(certify(region, centers, 0.9, fast=True),
                 certify(region, centers, 0.9, fast=False), centers)


def _fast_subset_reference(centers: np.ndarray, tree: cKDTree) -> tuple[np.ndarray, float]:
    """``_fast_subset`` as it was before the (n, 6)-array rewrite (commit 311ea51), kept here
    only as the oracle of the bit-for-bit test below."""
    n = len(centers)
    every = np.arange(n)
    if n < 7:
        return every, float("inf")
    d, j = tree.query(centers, k=7)
    q = centers[j[:, 1:]] - centers[:, None, :]
    ang = np.arctan2(q[..., 1], q[..., 0])
    order = np.argsort(ang, axis=1)
    q = np.take_along_axis(q, order[..., None], axis=1)
    ang = np.take_along_axis(ang, order, axis=1)
    gaps = np.diff(np.concatenate([ang, ang[:, :1] + 2.0 * np.pi], axis=1), axis=1)
    nd = d[:, 1:]
    s = nd.mean(axis=1)
    interior = (
        (nd[:, 0] > 0)
        & np.all(np.abs(nd - s[:, None]) <= 1e-6 * s[:, None], axis=1)
        & np.all(np.abs(gaps - np.pi / 3.0) <= 1e-6, axis=1)
    )
    if not np.any(interior) or np.all(interior):
        return every, float("inf")
    b, c = q[interior], np.roll(q[interior], -1, axis=1)
    den = 2.0 * certificate._cross(b, c)
    bb, cc = np.einsum("ijk,ijk->ij", b, b), np.einsum("ijk,ijk->ij", c, c)
    ux = (c[..., 1] * bb - b[..., 1] * cc) / den
    uy = (b[..., 0] * cc - c[..., 0] * bb) / den
    bound = float(np.max(np.hypot(ux, uy)))
    ring = every[~interior]
    inner = every[interior]
    near, _ = cKDTree(centers[ring]).query(
        centers[inner], distance_upper_bound=2.0 * bound * (1.0 + 1e-6)
    )
    return np.sort(np.concatenate([ring, inner[np.isfinite(near)]])), bound


@settings(max_examples=30, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.floats(0.2, 3.0),
    st.floats(-1e4, 1e4),
    st.sampled_from([0.0, 1e-9, 1e-3]),
    st.sampled_from([5, 64, certificate._FAST_CHUNK]),
)
def test_fast_subset_and_unique_rows_are_bit_identical_to_the_reference(
    seed: int, radius: float, offset: float, jitter: float, chunk: int
) -> None:
    """The rewritten ``_fast_subset`` returns the same sites and the same bound U (to the bit)
    as the original, and ``_unique_rows`` the same array as ``np.unique(axis=0)``, on lattice
    covers (some rotated, shifted, jittered, with duplicates and extra random centres)."""
    rng = np.random.default_rng(seed)
    ang = np.sort(rng.uniform(0.0, 2.0 * np.pi, 9))
    rad = rng.uniform(6.0, 14.0, 9) * radius
    ring = np.column_stack([rad * np.cos(ang), rad * np.sin(ang)])
    region = Region.from_vertices(ring[ConvexHull(ring).vertices])  # always a valid polygon
    pts = np.asarray(cover_region(region, radius, "paper").centers) + offset
    pts = pts + jitter * radius * rng.normal(size=pts.shape) * (rng.random(len(pts)) < 0.1)[:, None]
    extra = rng.uniform(pts.min(axis=0), pts.max(axis=0), (rng.integers(0, 5), 2))
    pts = np.vstack([pts, extra, pts[rng.integers(0, len(pts), 3)]])
    uniq = certificate._unique_rows(pts)
    np.testing.assert_array_equal(uniq, np.unique(pts, axis=0))
    moved = uniq - (uniq.mean(axis=0) + 0.1 * radius)  # sorted input: the sort is skipped
    np.testing.assert_array_equal(certificate._unique_rows(moved), np.unique(moved, axis=0))
    twice = np.repeat(uniq, 2, axis=0)  # sorted with adjacent duplicates
    np.testing.assert_array_equal(certificate._unique_rows(twice), uniq)
    tree = cKDTree(uniq)
    with mock.patch.object(certificate, "_FAST_CHUNK", chunk):  # blocks of `chunk` centres
        got_sites, got_bound = certificate._fast_subset(uniq, tree)
    ref_sites, ref_bound = _fast_subset_reference(uniq, tree)
    np.testing.assert_array_equal(got_sites, ref_sites)
    assert got_bound == ref_bound or (np.isinf(got_bound) and np.isinf(ref_bound))
