"""The Theorem 1 experiment: density of the paper's pattern approaches 2 pi sqrt(3)/9."""

from __future__ import annotations

import math

import pytest

from coverage_opt.cover.density import density_row, density_table
from coverage_opt.cover.lattice import DENSITY_LIMIT
from coverage_opt.errors import InvalidParameterError


def test_limit_value() -> None:
    assert DENSITY_LIMIT == pytest.approx(2 * math.pi / math.sqrt(27))
    assert round(DENSITY_LIMIT, 4) == 1.2092


def test_density_approaches_the_limit_from_above() -> None:
    rows = density_table(sizes=(1, 10, 100, 1000), aspects=(1, 3), check_limit=5000)
    for aspect in (1, 3):
        sel = [r for r in rows if r["x_w"] == aspect * r["y_w"]]
        dens = [r["density"] for r in sel]
        assert all(d > DENSITY_LIMIT for d in dens)
        assert dens == sorted(dens, reverse=True)
        assert sel[-1]["excess"] < 0.005  # within 0.5 % at 1000 R_c
        assert sel[0]["excess"] > 1.0  # more than twice the limit for y_w = R_c
    for r in rows:
        assert r["count"] == r["n"] * r["m"]
        assert r["count_eq6"] == pytest.approx(2 * math.sqrt(3) / 9 * r["x_w"] * r["y_w"])
        assert r["count"] >= r["count_eq6"]
        assert r["count_trimmed"] <= r["count"]
        if r["count"] <= 5000:
            assert r["complete"] is True and r["coverage_radius"] <= r["radius"] * (1 + 1e-9)
        else:
            assert r["complete"] is None


def test_row_at_1000_rc_square() -> None:
    row = density_row(1000.0, 1000.0, 1.0, check=False)
    assert (row["n"], row["m"], row["count"]) == (578, 667, 385526)
    assert row["density"] == pytest.approx(385526 * math.pi / 1e6)


def test_density_table_rejects_bad_input() -> None:
    with pytest.raises(InvalidParameterError, match="sizes"):
        density_table(sizes=(), aspects=(1,))
    with pytest.raises(InvalidParameterError, match="aspects"):
        density_table(sizes=(1,), aspects=(0,))
    with pytest.raises(InvalidParameterError, match="radius"):
        density_table(radius=-1.0)


def test_check_limit_must_be_a_non_negative_integer() -> None:
    # regression: check_limit = -1 was silently accepted (and meant the same as 0)
    for bad in (-1, -20000, 2.5, True, "10"):
        with pytest.raises(InvalidParameterError, match="check_limit must be an integer >= 0"):
            density_table(sizes=(1,), aspects=(1,), check_limit=bad)
    rows = density_table(sizes=(1,), aspects=(1,), check_limit=0)  # 0: never certify
    assert rows[0]["complete"] is None
