"""The one clamp and the one rounding rule: every input, huge, negative, nan or infinite."""

from __future__ import annotations

import ast
import math
from pathlib import Path

from hypothesis import given
from hypothesis import strategies as st

from creature_tui.protocol.positions import clamp, lround

PACKAGE = Path(__file__).resolve().parents[1] / "creature_tui"
ranges = st.tuples(st.integers(0, 20000), st.integers(0, 20000)).map(sorted)
anything = (
    st.floats(allow_nan=True, allow_infinity=True)
    | st.integers(-(10**400), 10**400)
    | st.sampled_from([math.nan, math.inf, -math.inf, -0.0, 10**400, -(10**400), 1e308, -1e308])
)


@given(ranges, anything, st.integers(0, 20000))
def test_clamp_always_gives_a_whole_unit_in_range(
    bounds: list[int], value: float, default: int
) -> None:
    low, high = bounds
    default = min(max(default, low), high)
    out = clamp(value, low, high, default)
    assert type(out) is int and low <= out <= high


@given(ranges, anything)
def test_clamp_is_the_nearest_whole_unit_of_the_range(bounds: list[int], value: float) -> None:
    low, high = bounds
    out = clamp(value, low, high, low)
    if isinstance(value, float) and math.isnan(value):
        assert out == low  # the default
    elif value <= low:
        assert out == low
    elif value >= high:
        assert out == high
    else:
        assert abs(out - value) <= 0.5


@given(st.integers(-(10**6), 10**6))
def test_halves_round_away_from_zero_as_lround_does(n: int) -> None:
    half = n + 0.5 if n >= 0 else n - 0.5
    assert lround(half) == (n + 1 if n >= 0 else n - 1)
    assert lround(n + 0.25) == n and lround(float(n)) == n


def test_the_edges() -> None:
    assert clamp(math.nan, 1000, 2000, 1500) == 1500  # nan holds the default
    assert (clamp(math.inf, 1000, 2000, 1500), clamp(-math.inf, 1000, 2000, 1500)) == (2000, 1000)
    assert clamp(10**400, 1000, 2000, 1500) == 2000  # no OverflowError from a huge int
    assert clamp(-(10**400), 1000, 2000, 1500) == 1000
    assert clamp(1500.5, 1000, 2000, 1500) == 1501  # not 1500 (Python's round: to even)
    assert clamp(1999.5, 1000, 2000, 1500) == 2000 and clamp(999.5, 1000, 2000, 1500) == 1000
    assert clamp(True, 0, 1, 0) == 1  # a bool is an int


def test_the_package_has_one_clamp() -> None:
    clamps = [
        str(path.relative_to(PACKAGE))
        for path in sorted(PACKAGE.rglob("*.py"))
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and node.name == "clamp"
    ]
    assert clamps == ["protocol/positions.py"]
