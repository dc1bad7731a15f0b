"""A line plot in braille cells, made as Rich segments: framed axes on stated scales,
labelled levels across it, a cursor.

Ours rather than plotext's for what it costs: with four series open, the console drew by
textual-plotext (the plot rebuilt as ANSI text, which Textual then parsed again) took
5.7 % of a core at one draw a second; drawn here, 2.9 % (docs/console.md has the run).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

from rich.segment import Segment
from rich.style import Style

RGB = tuple[int, int, int]
_BRAILLE = 0x2800
# The dot of each (row, column) of a cell's 4x2 grid, as Unicode numbers them.
_DOT = ((0x01, 0x08), (0x02, 0x10), (0x04, 0x20), (0x40, 0x80))


@dataclass(frozen=True, slots=True)
class Axis:
    """A value axis: its range, its ticks (value, label) and its name (a unit)."""

    low: float
    high: float
    ticks: Sequence[tuple[float, str]]
    name: str


@dataclass(frozen=True, slots=True)
class Trace:
    """One line: points in data units, its colour, and the value axis it is read on."""

    xs: Sequence[float]
    ys: Sequence[float]
    colour: RGB
    right: bool = False


class Mark(NamedTuple):
    """A labelled level across the plot (a warning, a limit) on the left axis."""

    value: float
    colour: str
    label: str


@dataclass(slots=True)
class Chart:
    """Everything one drawing needs; `render(width, height)` makes its rows."""

    x_low: float
    x_high: float
    x_ticks: Sequence[tuple[float, str]]
    x_name: str
    left: Axis | None
    right: Axis | None = None
    traces: list[Trace] = field(default_factory=list)
    marks: list[Mark] = field(default_factory=list)
    cursor: float | None = None  # an x
    cursor_colour: RGB = (150, 150, 150)


Row = list[Segment]


def plain(rows: Sequence[Row]) -> str:
    """The rows as text, one line each (what a terminal shows, without its colours)."""
    return "\n".join("".join(seg.text for seg in row) for row in rows)


def render(chart: Chart, width: int, height: int) -> list[Row]:
    """The chart as `height` rows of `width` cells: ticks left (and right), the plot framed,
    the time ticks and the axes' names under it; segments, so Textual has nothing to parse."""
    left_w = max((len(s) for _, s in chart.left.ticks), default=0) if chart.left else 0
    right_w = max((len(s) for _, s in chart.right.ticks), default=0) if chart.right else 0
    cols, rows = width - left_w - right_w - 2, height - 4  # the frame, then three rows under
    if cols < 4 or rows < 2:
        return [[Segment("(too small to plot)"[: max(width, 0)])]]
    dots = [[0] * cols for _ in range(rows)]
    colour: list[list[RGB | None]] = [[None] * cols for _ in range(rows)]
    for trace in chart.traces:
        axis = chart.right if trace.right else chart.left
        if axis is not None:
            _trace(chart, axis, trace, dots, colour, cols, rows)
    cells = [[chr(_BRAILLE + d) if d else " " for d in row] for row in dots]
    styles: list[list[Style | None]] = [[_rgb(c) if c else None for c in row] for row in colour]
    if chart.left is not None:
        for mark in chart.marks:
            _mark(chart.left, mark, cells, styles, dots, rows)
    if chart.cursor is not None and chart.x_high > chart.x_low:
        col = round((chart.cursor - chart.x_low) / (chart.x_high - chart.x_low) * (cols - 1))
        cursor = _rgb(chart.cursor_colour)
        for r in range(rows):
            if 0 <= col < cols and not dots[r][col]:
                cells[r][col], styles[r][col] = "│", cursor
    return _frame(chart, cells, styles, left_w, right_w, cols, rows)


_STYLES: dict[RGB, Style] = {}


def _rgb(c: RGB) -> Style:
    """One Style a colour, made once: the runs of a row are told apart by identity."""
    style = _STYLES.get(c)
    if style is None:
        style = _STYLES[c] = Style(color=f"rgb({c[0]},{c[1]},{c[2]})")
    return style


def _trace(chart: Chart, axis: Axis, trace: Trace, dots: list[list[int]],
           colour: list[list[RGB | None]], cols: int, rows: int) -> None:  # fmt: skip
    xw, yh = 2 * cols - 1, 4 * rows - 1
    xspan = (chart.x_high - chart.x_low) or 1.0
    yspan = (axis.high - axis.low) or 1.0
    pts = [(round((x - chart.x_low) / xspan * xw),
            round(min(max((axis.high - y) / yspan, 0.0), 1.0) * yh))
           for x, y in zip(trace.xs, trace.ys, strict=True)]  # fmt: skip
    prev = None
    for x, y in pts:
        if prev is None:
            prev = (x, y)
        x0, y0 = prev
        n = max(abs(x - x0), abs(y - y0), 1)
        for i in range(n + 1):  # every dot between two points: a line, never gaps
            px, py = x0 + (x - x0) * i // n, y0 + (y - y0) * i // n
            if 0 <= px <= xw and 0 <= py <= yh:
                r, c = py >> 2, px >> 1
                dots[r][c] |= _DOT[py & 3][px & 1]
                colour[r][c] = trace.colour
        prev = (x, y)


def _row(axis: Axis, value: float, rows: int) -> int:
    span = (axis.high - axis.low) or 1.0
    return round(min(max((axis.high - value) / span, 0.0), 1.0) * (4 * rows - 1)) >> 2


def _mark(axis: Axis, mark: Mark, cells: list[list[str]], styles: list[list[Style | None]],
          dots: list[list[int]], rows: int) -> None:  # fmt: skip
    r = _row(axis, mark.value, rows)
    style = Style(color=mark.colour)
    for c, d in enumerate(dots[r]):
        if not d:
            cells[r][c], styles[r][c] = "─", style
    label = f" {mark.label} "
    for i, ch in enumerate(label[: len(cells[r]) - 1], start=1):  # inside the frame, whole
        cells[r][i], styles[r][i] = ch, style


def _frame(chart: Chart, cells: list[list[str]], styles: list[list[Style | None]],
           left_w: int, right_w: int, cols: int, rows: int) -> list[Row]:  # fmt: skip
    # The frame and its labels are segments of their own: an SVG of the screen places each
    # at its column, so a viewer whose font has other widths cannot shift them.
    left = {_row(chart.left, v, rows): s for v, s in chart.left.ticks} if chart.left else {}
    right = {_row(chart.right, v, rows): s for v, s in chart.right.ticks} if chart.right else {}
    width = left_w + cols + right_w + 2
    out: list[Row] = [[Segment(" " * left_w), Segment("┌" + "─" * cols + "┐", _FRAME),
                       Segment(" " * right_w)]]  # fmt: skip
    for r in range(rows):
        row = [Segment(left.get(r, "").rjust(left_w), _LABEL),
               Segment("┤" if r in left else "│", _FRAME)]  # fmt: skip
        run: list[str] = []
        run_style = styles[r][0]
        for ch, st in zip(cells[r], styles[r], strict=True):
            if st is not run_style:
                row.append(Segment("".join(run), run_style))
                run, run_style = [], st
            run.append(ch)
        row.append(Segment("".join(run), run_style))
        row.append(Segment("├" if r in right else "│", _FRAME))
        row.append(Segment(right.get(r, "").ljust(right_w), _LABEL))
        out.append(row)
    span = (chart.x_high - chart.x_low) or 1.0
    axis = ["─"] * cols
    labels: Row = []
    end = 0
    for x, s in chart.x_ticks:
        c = round((x - chart.x_low) / span * (cols - 1))
        if 0 <= c < cols:
            axis[c] = "┬"
            start = min(max(left_w + 1 + c - len(s) // 2, 0), width - len(s))
            if start >= end + (1 if end else 0):  # one that would touch the last is left out
                labels += [Segment(" " * (start - end)), Segment(s, _LABEL)]
                end = start + len(s)
    out.append([Segment(" " * left_w), Segment("└" + "".join(axis) + "┘", _FRAME),
                Segment(" " * right_w)])  # fmt: skip
    out.append([*labels, Segment(" " * (width - end))])
    names = chart.left.name if chart.left else ""
    right_name = chart.right.name if chart.right else ""
    middle = max(len(names) + 1, (width - len(chart.x_name)) // 2)
    line = (names.ljust(middle) + chart.x_name).ljust(width - len(right_name))
    out.append([Segment(line[: width - len(right_name)] + right_name, _LABEL)])
    return out


_FRAME = Style(dim=True)
_LABEL = Style(italic=False)  # not the null style: a span of its own, apart from the spaces
