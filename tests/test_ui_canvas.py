"""The braille chart and the plot's data: sizes kept exactly, held targets, errors, decimation."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st
from rich.segment import Segment

from creature_tui.ui.canvas import Axis, Chart, Mark, Trace, plain, render
from creature_tui.ui.plotdata import decimate, max_error, steps, value_at, window


def chart(cursor: float | None = None, right: bool = True) -> Chart:
    left = Axis(0, 100, [(0, "0"), (50, "50"), (100, "100")], "%")
    side = Axis(0, 30, [(0, "0"), (30, "30")], "W") if right else None
    traces = [Trace([-30, -20, -10, 0], [0, 100, 20, 50], (0, 175, 255)),
              Trace([-25, -5], [10, 10], (255, 95, 215), right)]  # fmt: skip
    return Chart(-30, 0, [(-30, "30"), (-15, "15"), (0, "0")], "seconds ago", left, side,
                 traces, [Mark(80, "red", "limit 80")], cursor)  # fmt: skip


@given(st.integers(20, 240), st.integers(6, 70), st.booleans(), st.booleans())
def test_every_row_is_as_wide_as_asked(width: int, height: int, cursor: bool, right: bool) -> None:
    rows = render(chart(-12.0 if cursor else None, right), width, height)
    assert len(rows) == height
    assert all(sum(Segment.get_line_length([s]) for s in row) == width for row in rows)


def test_ticks_names_and_marks_are_whole() -> None:
    text = plain(render(chart(-12.0), 60, 14))
    lines = text.splitlines()
    assert lines[1].startswith("100┤") and lines[1].endswith("├30")
    assert "─ limit 80 ─" in text  # on its row, inside the frame
    assert lines[-2].split() == ["30", "15", "0"]
    assert lines[-1].startswith("%") and "seconds ago" in lines[-1] and lines[-1].endswith("W")
    assert sum(line.count("│") for line in lines[1:-3]) > 2 * 10  # frame and the cursor


def test_a_target_holds_its_value_across_the_window() -> None:
    points = [(1.0, 10.0), (5.0, 20.0)]
    assert window(points, 2.0, 9.0, held=True) == [(2.0, 10.0), (5.0, 20.0), (9.0, 20.0)]
    assert window(points, 2.0, 9.0) == [(5.0, 20.0)]
    assert steps([(2.0, 10.0), (5.0, 20.0)]) == [(2.0, 10.0), (5.0, 10.0), (5.0, 20.0)]
    assert value_at(points, 4.9) == (1.0, 10.0) and value_at(points, 0.5) is None


def test_the_tracking_error_is_each_reading_against_the_target_then() -> None:
    target = [(0.0, 100.0), (1.0, 200.0)]
    position = [(0.5, 100.0), (1.2, 120.0), (1.8, 190.0), (3.0, 200.0)]
    assert max_error(target, position, 0.0, 2.0) == 80.0
    assert max_error(target, position, 2.5, 4.0) == 0.0
    assert max_error([], position, 0.0, 4.0) is None


def test_decimation_keeps_each_cells_extremes() -> None:
    points = [(i / 100, float(i % 7)) for i in range(1000)]
    kept = decimate(points, 0.0, 10.0, 50)
    assert len(kept) <= 100 and max(v for _, v in kept) == 6.0 and min(v for _, v in kept) == 0.0
    assert kept == sorted(kept)
