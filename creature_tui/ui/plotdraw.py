"""One drawing of the plot view: its chart, and what its legend and cursor read."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

from rich.text import Text

from creature_tui.session.telemetry import ModuleTelemetry
from creature_tui.ui.canvas import RGB, Axis, Chart, Mark, Trace
from creature_tui.ui.graph import DASH, Scale
from creature_tui.ui.plotdata import (
    Line,
    PlotSeries,
    decimate,
    max_error,
    steps,
    value_at,
    window,
)

Wall = Callable[[float], str]  # a recorded time -> the wall time it was, e.g. "21:04:10.5"
# Distinct on the dark, light and high-contrast themes; none is the warning's or limit's.
COLOURS: tuple[RGB, ...] = ((0, 175, 255), (255, 95, 215), (95, 200, 0), (175, 135, 255),
                            (215, 175, 0), (0, 200, 175))  # fmt: skip
CURSOR: RGB = (150, 150, 150)
TICK_STEPS_S = (1, 2, 5, 10, 15, 30, 60, 120, 300)


@dataclass(frozen=True, slots=True)
class Reading:
    """A line's value at the cursor (or the newest), the time it was stored, its colour."""

    line: Line
    colour: RGB
    value: float | None
    at: float | None


@dataclass(slots=True)
class Entry:
    """One shown series as drawn: its readings, its tracking error, what is read beside it."""

    series: PlotSeries
    readings: list[Reading] = field(default_factory=list)
    beside: list[Reading] = field(default_factory=list)
    error: float | None = None  # the largest |target - position| in the window


@dataclass(slots=True)
class Frame:
    """What one drawing showed: the time at its right edge, its span, the cursor, the axes."""

    now: float
    span: float
    cursor: float | None  # seconds before `now`
    wall: Wall | None
    entries: list[Entry]
    axes: str  # "one" scale, "two" (left and right), or "scaled" (% of each series' scale)
    chart: Chart


def _group(s: PlotSeries) -> tuple[str, float, float]:
    return (s.scale.unit, s.scale.low, s.scale.high)


def draw(shown: Sequence[PlotSeries], snaps: Mapping[str, ModuleTelemetry], now: float,
         span: float, cursor: float | None, wall: Wall | None, cells: int) -> Frame:  # fmt: skip
    """`shown` over the `span` seconds before `now` as a Chart `cells` wide; the Frame also
    says what the cursor (or, without one, the newest point) reads."""
    groups = list(dict.fromkeys(map(_group, shown)))
    axes = "one" if len(groups) <= 1 else "two" if len(groups) == 2 else "scaled"
    start, at = now - span, now - (cursor or 0.0)
    entries: list[Entry] = []
    chart = _chart(shown, groups, axes, span, now, wall, cells)
    colours = iter(COLOURS * 4)
    for s in shown:
        right = axes == "two" and _group(s) == groups[1]
        entry = Entry(s)
        traces = []
        for line in s.lines:
            colour = next(colours)
            points = _points(snaps, line)
            entry.readings.append(_read(line, colour, points, at))
            drawn = window(points, start, now, line.held)
            drawn = decimate(steps(drawn) if line.held else drawn, start, now, cells)
            ys = [_y(s.scale, line.value(v), axes) for _, v in drawn]
            traces.append(Trace([t - now for t, _ in drawn], ys, colour, right))
        chart.traces += traces[::-1]  # a motor's target on top: where they part, the lag shows
        entry.beside = [_read(line, CURSOR, _points(snaps, line), at) for line in s.beside]
        if s.tracking:
            target, position = (_points(snaps, line) for line in s.lines)
            entry.error = max_error(target, position, start, now)
        entries.append(entry)
    chart.cursor = None if cursor is None else -cursor
    return Frame(now, span, cursor, wall, entries, axes, chart)


def _points(snaps: Mapping[str, ModuleTelemetry], line: Line) -> list[tuple[float, float]]:
    snap = snaps.get(line.module)  # a list: bisection and slices (a deque has neither cheaply)
    return list(snap.series.get(line.name, ())) if snap is not None else []


def _read(line: Line, colour: RGB, points: Sequence[tuple[float, float]], at: float) -> Reading:
    point = value_at(points, at)
    if point is None:
        return Reading(line, colour, None, None)
    return Reading(line, colour, line.value(point[1]), point[0])


def _y(scale: Scale, value: float, axes: str) -> float:
    if axes != "scaled":
        return value
    span = scale.high - scale.low
    return (value - scale.low) / span * 100 if span else 0.0


def _chart(shown: Sequence[PlotSeries], groups: list[tuple[str, float, float]], axes: str,
           span: float, now: float, wall: Wall | None, cells: int) -> Chart:  # fmt: skip
    most = max(2, cells // 11)  # ticks that fit: a wall time is 8 characters
    every: float = next((s for s in TICK_STEPS_S if span / s <= most), TICK_STEPS_S[-1])
    at = [-i * every for i in range(int(span // every), -1, -1)]  # whole seconds
    if wall is None:
        x_ticks, x_name = [(t, f"{-t:g}") for t in at], "seconds ago"
    else:
        x_ticks, x_name = [(t, wall(now + t)[:8]) for t in at], "time of day, as recorded"
    chart = Chart(-span, 0.0, x_ticks, x_name, None, cursor_colour=CURSOR)
    if axes == "scaled":
        chart.left = Axis(0, 100, [(v, f"{v}") for v in (0, 25, 50, 75, 100)], "% of each scale")
        return chart
    sides = [Axis(low, high, [(v, number(v)) for v in (low + (high - low) * i / 4
                                                       for i in range(5))], unit)
             for unit, low, high in groups]  # fmt: skip
    chart.left = sides[0] if sides else Axis(0, 1, [], "")
    chart.right = sides[1] if len(sides) > 1 else None
    if groups:
        scale = next(s.scale for s in shown if _group(s) == groups[0])
        for value, colour, name in ((scale.warning, "dark_orange", "warning"),
                                    (scale.limit, "red", "limit")):  # fmt: skip
            if value is not None:
                chart.marks.append(Mark(value, colour, f"{name} {value:g}"))
    return chart


def number(value: float) -> str:
    """A reading as the legend writes it: whole ticks and µs, a tenth of a degree or a %."""
    a = abs(value)
    if a >= 100 or value == int(value):
        return f"{value:.0f}"
    return f"{value:.1f}" if a >= 1 else f"{value:.2f}"


def readout_time(frame: Frame, cursor: float) -> str:
    """Where the cursor is: seconds ago, or the wall time in a replay."""
    if frame.wall is not None:
        return frame.wall(frame.now - cursor)
    return f"{cursor:.1f} s ago"


def legend(frame: Frame) -> Text:
    """Per shown series: its name and scale, each line's colour and reading; then, indented,
    its tracking error and what is read beside it. Short lines: they wrap at spaces."""
    out = Text()
    if not frame.entries:
        out.append("nothing shown: ↑ ↓ choose a series, enter adds it", "dim")
    for i, e in enumerate(frame.entries):
        s = e.series
        if i:
            out.append("\n")
        out.append(s.title, "bold")
        if "/" in s.key:
            out.append(f" {s.key}")
        out.append(f" {number(s.scale.low)}{DASH}{number(s.scale.high)} {s.scale.unit}", "dim")
        for r in e.readings:
            out.append(" ■", "rgb({},{},{})".format(*r.colour))
            value = DASH if r.value is None else number(r.value)
            unit = "" if r.line.label or r.value is None else f" {s.scale.unit}"
            out.append(f"{' ' + r.line.label if r.line.label else ''} {value}{unit}")
        more = _more(frame, e)
        if more:
            out.append("\n  " + " · ".join(more))
    return out


def _more(frame: Frame, e: Entry) -> list[str]:
    s = e.series
    more = [s.note] if s.note else []
    if s.tracking:
        error = DASH if e.error is None else number(e.error)
        more.append(f"max error {error} {s.scale.unit} in {frame.span:g} s")
    more += [f"{number(r.value)} {r.line.label}" for r in e.beside if r.value is not None]
    marks = [f"{n} {v:g}" for n, v in (("warning", s.scale.warning), ("limit", s.scale.limit))
             if v is not None]  # fmt: skip
    if marks:
        more.append(", ".join(marks) + f" {s.scale.unit}")
    return more
