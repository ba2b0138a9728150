"""The JSON encoder (issue 18): orjson output has the values of the reference conversion."""

from __future__ import annotations

import io
import json
import math
from typing import NamedTuple

import numpy as np
import orjson
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from coverage_opt import jsonable
from coverage_opt.jsonable import dumps, dumps_text, print_json, to_jsonable


def reference(obj) -> str:
    """What every writer produced before issue 18."""
    return json.dumps(to_jsonable(obj), allow_nan=False, separators=(",", ":"))


def strict_loads(data):
    """json.loads that refuses NaN/Infinity tokens."""

    def bad(token):
        raise AssertionError(f"non-JSON token {token}")

    return json.loads(data, parse_constant=bad)


def fast_path(obj) -> bytes:
    """orjson alone (raises instead of falling back)."""
    return orjson.dumps(obj, default=jsonable._default, option=jsonable._OPTIONS)


class Pair(NamedTuple):
    a: float
    b: int


def test_values_like_the_reference_on_awkward_inputs() -> None:
    grid = np.arange(12.0).reshape(3, 4)
    doc = {
        "nan": float("nan"),
        "inf": [float("inf"), -np.inf, np.float64("nan"), np.float32("inf")],
        "array": np.array([1.0, np.nan, np.inf, -np.inf, -0.0, 5e-324, 1e308]),
        "ints": np.array([[1, -2], [3, 2**62]], dtype=np.int64),
        "small": np.arange(4, dtype=np.uint8),
        "bools": np.array([True, False]),
        "scalars": [np.int32(-3), np.uint64(2**64 - 1), np.bool_(False), np.float64(0.1)],
        "strided": grid[:, ::2],
        "fortran": np.asfortranarray(grid),
        "zero_d": np.array(3.5),
        "objects": np.array([1, "a", None], dtype=object),
        "empty": np.zeros((0, 3)),
        "tuple": (1, (2.5, "x")),
        "named": Pair(1.5, 2),
        "text": "R_c \u2264 2 m, \u03a9, \U0001f916",
        "none": None,
    }
    data = dumps(doc)
    assert data.isascii()
    assert strict_loads(data) == json.loads(reference(doc))
    assert fast_path(doc)  # all of it without the fallback
    # non-ASCII characters are escaped exactly as json.dumps does by default
    assert dumps({"t": doc["text"]}) == reference({"t": doc["text"]}).encode()


def test_fallback_for_what_orjson_refuses_is_the_reference_output() -> None:
    big_endian = np.array([1.5, -2.25], dtype=">f8")
    for doc in ({"seed": 2**70}, {1: "a", 2.5: [np.arange(3)]}, {None: 1, True: 2},
                {"x": big_endian}):
        with pytest.raises(orjson.JSONEncodeError):
            fast_path(doc)
        assert dumps(doc) == reference(doc).encode()


@pytest.mark.parametrize("value", [1j, {1, 2}, object(), np.complex128(1 + 2j)])
def test_unsupported_values_are_a_type_error(value) -> None:
    with pytest.raises(TypeError):
        dumps({"x": value})


def test_float32_is_written_in_float32_shortest_form() -> None:
    """The documented difference from the reference (the package writes no float32 data)."""
    assert dumps(np.float32(0.1)) == b"0.1"
    assert reference(np.float32(0.1)) == "0.10000000149011612"
    assert np.float32(json.loads(dumps(np.float32(0.1)))) == np.float32(0.1)


def test_indent_and_text() -> None:
    doc = {"a": [1, 2], "b": {"c": np.array([0.5])}}
    pretty = dumps(doc, indent=True)
    assert b"\n  " in pretty and json.loads(pretty) == {"a": [1, 2], "b": {"c": [0.5]}}
    assert dumps_text(doc) == '{"a":[1,2],"b":{"c":[0.5]}}'


def test_print_json_keeps_the_order_of_text_already_written() -> None:
    raw = io.BytesIO()
    stream = io.TextIOWrapper(raw, encoding="utf-8")
    stream.write("before\n")
    print_json({"x": np.arange(2)}, stream)
    stream.write("after\n")
    stream.flush()
    assert raw.getvalue() == b'before\n{"x":[0,1]}\nafter\n'
    text = io.StringIO()  # no binary buffer
    print_json({"y": float("nan")}, text)
    assert text.getvalue() == '{"y":null}\n'


def test_package_documents_take_the_fast_path() -> None:
    from coverage_opt.commands.patrol import patrol_document
    from coverage_opt.cover.modes import cover_region
    from coverage_opt.cover.region import Region
    from coverage_opt.experiments.stage_runs import run_patrol
    from coverage_opt.patrol.path import plan_patrol

    region = Region.from_vertices([(0.0, 0.0), (12.0, 0.0), (12.0, 7.0), (5.0, 9.0), (0.0, 6.0)])
    doc = patrol_document(plan_patrol(cover_region(region, 1.0), None))
    assert strict_loads(fast_path(doc)) == json.loads(reference(doc))
    run = run_patrol(None, params={"regions": ["L-shape"], "radius": 3.0})
    assert strict_loads(fast_path(run)) == json.loads(reference(run))


# ------------------------------------------------------------------ property: any nesting
_finite_or_not = st.floats(allow_nan=True, allow_infinity=True)
_arrays = st.one_of(
    hnp.arrays(np.float64, hnp.array_shapes(min_dims=1, max_dims=3, max_side=4),
               elements=_finite_or_not),
    hnp.arrays(np.int64, hnp.array_shapes(min_dims=1, max_dims=2, max_side=4)),
    hnp.arrays(np.bool_, hnp.array_shapes(min_dims=1, max_dims=2, max_side=4)),
)
_leaves = st.one_of(
    st.none(), st.booleans(), _finite_or_not,
    st.integers(min_value=-(2**63), max_value=2**64 - 1),
    st.integers(min_value=2**64, max_value=2**80),  # beyond orjson: the fallback
    st.text(max_size=8), _arrays,
    _finite_or_not.map(np.float64), st.integers(-(2**31), 2**31 - 1).map(np.int32),
)
_docs = st.recursive(
    _leaves,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4),
        st.lists(inner, max_size=3).map(tuple),
        st.dictionaries(st.text(max_size=5), inner, max_size=4),
        st.dictionaries(st.integers(-5, 5), inner, max_size=2),  # non-str keys: the fallback
    ),
    max_leaves=12,
)


@given(_docs)
def test_dumps_has_the_values_of_the_reference(doc) -> None:
    data = dumps(doc)
    assert data.isascii()
    got = strict_loads(data)
    assert got == json.loads(reference(doc))
    assert all(math.isfinite(x) for x in _floats(got))


def _floats(obj):
    if isinstance(obj, float):
        yield obj
    elif isinstance(obj, list):
        for v in obj:
            yield from _floats(v)
    elif isinstance(obj, dict):
        for v in obj.values():
            yield from _floats(v)
