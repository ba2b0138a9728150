"""Smoke tests of the cover drawings (Agg backend, no files written)."""

from __future__ import annotations

import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

from coverage_opt.cover.density import density_table  # noqa: E402
from coverage_opt.cover.modes import cover_region  # noqa: E402
from coverage_opt.cover.region import Region  # noqa: E402
from coverage_opt.plotting.cover import draw_cover, draw_density, draw_region  # noqa: E402


def test_draw_functions_return_artists() -> None:
    region = Region.from_vertices(
        [[0, 0], [9, 0.5], [4, 3.7]], holes=[[[3, 1], [4, 1], [3.5, 1.8]]]
    )
    fig, (a, b, c) = plt.subplots(1, 3)
    try:
        assert len(draw_region(a, region)) == 1
        cover = cover_region(region, 1.0, augment_vertices=True)
        artists = draw_cover(b, cover)
        assert len(artists) >= 4  # region, disks, rectangle, centres (+ witness)
        assert "paper" in b.get_title()
        rows = density_table(sizes=(1, 10, 100), aspects=(1, 2), check_limit=0)
        assert len(draw_density(c, rows)) == 5  # two curves x (paper, trimmed) + limit line
    finally:
        plt.close(fig)
