"""Row graphs: cells by time on fixed boundaries, found by bisection as a plain loop finds them."""

from __future__ import annotations

import math

from hypothesis import given
from hypothesis import strategies as st

from creature_tui.ui.graph import by_time


def by_time_loop(points: list[tuple[float, float]], now: float, width: int,
                 span: float = 60.0) -> list[float | None]:  # fmt: skip
    """Every point visited once: what by_time must equal."""
    cells: list[float | None] = [None] * max(width, 0)
    if width <= 0:
        return cells
    cell = span / width
    end = (math.floor(now / cell) + 1) * cell
    start = end - span
    for t, v in points:
        if start <= t <= end:
            i = min(width - 1, int((t - start) / span * width))
            old = cells[i]
            cells[i] = v if old is None or v > old else old
    return cells


times = st.floats(0, 200, allow_nan=False)
values = st.floats(-1e3, 1e3, allow_nan=False)


@given(st.lists(st.tuples(times, values), max_size=300), st.floats(0, 260), st.integers(0, 50),
       st.booleans())  # fmt: skip
def test_by_time_finds_each_cells_largest_value(
    points: list[tuple[float, float]], now: float, width: int, on_boundaries: bool
) -> None:
    if on_boundaries and width:  # times exactly on cell edges: the edge cases of bisection
        points = [(round(t / (60 / width)) * (60 / width), v) for t, v in points]
    points.sort(key=lambda p: p[0])
    assert by_time(points, now, width) == by_time_loop(points, now, width)


def test_a_steady_reading_fills_the_minute_it_was_seen_in() -> None:
    points = [(t / 10, 5.0) for t in range(600)]  # ten a second for a minute
    assert by_time(points, 59.95, 12) == [5.0] * 12
    assert by_time(points, 89.95, 12) == [5.0] * 6 + [None] * 6
