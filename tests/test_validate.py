"""Tests of the shared number checks (coverage_opt.validate)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from coverage_opt.errors import CoverageOptError, InvalidParameterError
from coverage_opt.validate import finite, finite_array, integer_at_least, nonnegative, positive


@pytest.mark.parametrize("value", [2, 2.5, np.float32(2.5), np.int64(3), np.array(4.0)])
def test_numbers_of_any_real_type_come_back_as_float(value: object) -> None:
    for check in (finite, positive, nonnegative):
        out = check(value, "x")
        assert type(out) is float and out == float(value)  # type: ignore[arg-type]


@pytest.mark.parametrize("value", [True, False, "1.5", None, [1.0], (1.0, 2.0), {"a": 1}])
def test_non_numbers_are_named_as_such(value: object) -> None:
    for check in (finite, positive, nonnegative):
        with pytest.raises(InvalidParameterError) as info:
            check(value, "Vehicle.radius")
        assert str(info.value) == f"Vehicle.radius must be a number, got {value!r}"


def test_text_mode_parses_command_line_strings() -> None:
    assert positive("2.5", "--radius", text=True) == 2.5
    assert finite("-1e3", "--x", text=True) == -1000.0
    assert nonnegative(" 0 ", "--margin", text=True) == 0.0
    with pytest.raises(InvalidParameterError, match=r"^--radius must be a number, got 'abc'$"):
        positive("abc", "--radius", text=True)


@pytest.mark.parametrize(
    ("check", "value", "message"),
    [
        (finite, math.nan, "a must be finite [m], got nan"),
        (finite, -math.inf, "a must be finite [m], got -inf"),
        (positive, 0.0, "a must be finite and > 0 [m], got 0.0"),
        (positive, -1, "a must be finite and > 0 [m], got -1"),
        (positive, math.inf, "a must be finite and > 0 [m], got inf"),
        (positive, math.nan, "a must be finite and > 0 [m], got nan"),
        (nonnegative, -1e-300, "a must be finite and >= 0 [m], got -1e-300"),
        (nonnegative, math.inf, "a must be finite and >= 0 [m], got inf"),
    ],
)
def test_range_errors_say_what_was_expected_and_what_was_given(check, value, message) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(InvalidParameterError) as info:
        check(value, "a", unit="m")
    assert str(info.value) == message


def test_bounds_are_inclusive_or_exclusive_as_named() -> None:
    assert nonnegative(0.0, "a") == 0.0 and nonnegative(-0.0, "a") == 0.0
    assert positive(5e-324, "a") == 5e-324
    assert finite(-1e308, "a") == -1e308


def test_positive_may_admit_infinity() -> None:
    assert positive(math.inf, "sensing radius", allow_inf=True) == math.inf
    for bad in (0.0, -math.inf, math.nan):
        with pytest.raises(InvalidParameterError, match=r"must be > 0 \[m\] \(or inf\), got"):
            positive(bad, "sensing radius", unit="m", allow_inf=True)


def test_integer_at_least() -> None:
    assert integer_at_least(3, "n", 3) == 3 and type(integer_at_least(np.int32(7), "n", 0)) is int
    for bad in (2, -5, 3.0, 3.5, "3", True, None):
        with pytest.raises(InvalidParameterError) as info:
            integer_at_least(bad, "n", 3)
        assert str(info.value) == f"n must be an integer >= 3, got {bad!r}"
    noted = r"^k must be an integer >= 0 \(0: off\), got -1$"
    with pytest.raises(InvalidParameterError, match=noted):
        integer_at_least(-1, "k", 0, note="0: off")


def test_integer_at_least_from_text() -> None:
    assert integer_at_least("12", "--n", 1, text=True) == 12
    assert integer_at_least("1e7", "--n", 1, text=True) == 10_000_000
    assert integer_at_least("123456789012345678901", "--n", 1, text=True) == 123456789012345678901
    for bad in ("0", "2.5", "abc", "inf", "nan", ""):
        with pytest.raises(InvalidParameterError, match=r"^--n must be an integer >= 1, got"):
            integer_at_least(bad, "--n", 1, text=True)


def test_finite_array() -> None:
    arr = finite_array([[1, 2, 3, 4]], "state q", last=4)
    assert arr.dtype == float and arr.shape == (1, 4)
    assert finite_array(5, "t").shape == ()
    shape = r"last dimension 4, got an array of shape \(3,\)"
    with pytest.raises(InvalidParameterError, match=shape):
        finite_array([1.0, 2.0, 3.0], "state q", last=4)
    with pytest.raises(InvalidParameterError, match="state q must be finite"):
        finite_array([1.0, 2.0, math.nan, 4.0], "state q", last=4)
    with pytest.raises(InvalidParameterError, match="points must be numeric"):
        finite_array(["a", "b"], "points")


def test_errors_are_library_errors_and_value_errors() -> None:
    with pytest.raises(CoverageOptError):
        positive(-1, "a")
    with pytest.raises(ValueError):
        integer_at_least(0, "a", 1)


def test_integer_text_is_exact_beyond_float_precision() -> None:
    # digits are read by int(), not through float (2**53 + 1 would round)
    assert integer_at_least("9007199254740993", "n", 0, text=True) == 2**53 + 1
    assert integer_at_least(" 1_000 ", "n", 0, text=True) == 1000
    assert integer_at_least("1e7", "n", 0, text=True) == 10**7
