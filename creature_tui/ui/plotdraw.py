"""One drawing of the plot view: its lines into plotext, and what its legend and cursor read."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from rich.text import Text

from creature_tui.session.telemetry import ModuleTelemetry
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
RGB = tuple[int, int, int]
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


def _group(s: PlotSeries) -> tuple[str, float, float]:
    return (s.scale.unit, s.scale.low, s.scale.high)


def draw(plt: Any, shown: Sequence[PlotSeries], snaps: Mapping[str, ModuleTelemetry], now: float,
         span: float, cursor: float | None, wall: Wall | None, cells: int) -> Frame:  # fmt: skip
    """Draw `shown` over the `span` seconds before `now` into plotext's `plt`; the Frame says
    what was drawn and what the cursor (or, without one, the newest point) reads."""
    plt.clear_data()
    plt.clear_figure()
    groups = list(dict.fromkeys(map(_group, shown)))
    axes = "one" if len(groups) <= 1 else "two" if len(groups) == 2 else "scaled"
    start, at = now - span, now - (cursor or 0.0)
    entries: list[Entry] = []
    colours = iter(COLOURS * 4)
    lines: list[tuple[list[float], list[float], RGB, str]] = []
    for s in shown:
        side = "right" if axes == "two" and _group(s) == groups[1] else "left"
        entry = Entry(s)
        for line in s.lines:
            colour = next(colours)
            points = _points(snaps, line)
            entry.readings.append(_read(line, colour, points, at))
            drawn = window(points, start, now, line.held)
            drawn = decimate(steps(drawn) if line.held else drawn, start, now, cells)
            if drawn:
                ys = [_y(s.scale, line.value(v), axes) for _, v in drawn]
                lines.append(([t - now for t, _ in drawn], ys, colour, side))
        # A motor's target goes on top of its position: where they part, the lag shows.
        for xs, ys, colour, side in lines[::-1]:
            plt.plot(xs, ys, marker="braille", color=colour, yside=side)
        lines.clear()
        entry.beside = [_read(line, CURSOR, _points(snaps, line), at) for line in s.beside]
        if s.tracking:
            target, position = (_points(snaps, line) for line in s.lines)
            entry.error = max_error(target, position, start, now)
        entries.append(entry)
    _axes(plt, shown, groups, axes, span, now, wall, cells)
    if cursor is not None:
        plt.vline(-cursor, CURSOR)
    return Frame(now, span, cursor, wall, entries, axes)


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


def _axes(plt: Any, shown: Sequence[PlotSeries], groups: list[tuple[str, float, float]],
          axes: str, span: float, now: float, wall: Wall | None, cells: int) -> None:  # fmt: skip
    plt.xlim(-span, 0)
    most = max(2, cells // 11)  # ticks that fit: a wall time is 8 characters
    every: float = next((s for s in TICK_STEPS_S if span / s <= most), TICK_STEPS_S[-1])
    ticks = [-i * every for i in range(int(span // every), -1, -1)]  # whole seconds
    if wall is None:
        plt.xticks(ticks, [f"{-t:g}" for t in ticks])
        plt.xlabel("seconds ago")
    else:
        plt.xticks(ticks, [wall(now + t)[:8] for t in ticks])
        plt.xlabel("time of day, as recorded")
    if axes == "scaled":
        plt.ylim(0, 100)
        plt.yticks([0, 25, 50, 75, 100])
        plt.ylabel("% of each scale")
        return
    for (unit, low, high), side in zip(groups, ("left", "right"), strict=False):
        plt.ylim(low, high, yside=side)
        plt.ylabel(unit, yside=side)
        ticks = [low + (high - low) * i / 4 for i in range(5)]  # plotext's own: 2730.7
        plt.yticks(ticks, [number(t) for t in ticks], yside=side)
    if not groups:
        return
    scale = next(s.scale for s in shown if _group(s) == groups[0])
    label_x = -span * 0.97  # inside the frame: text at its very edge is drawn over by the axis
    marks = ((scale.warning, "orange", "warning"), (scale.limit, "red", "limit"))
    for value, colour, name in marks:
        if value is not None:
            plt.hline(value, colour)
            plt.text(f"{name} {value:g}", label_x, value, color=colour, alignment="left")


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
