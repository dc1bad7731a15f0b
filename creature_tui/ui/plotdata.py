"""What the plot view can draw, as plain data: its series, their points in a window, readouts."""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from operator import itemgetter

from creature_tui.config.model import Safety
from creature_tui.session.telemetry import ModuleTelemetry
from creature_tui.ui.board import TEMP_FLOOR_F, rail_scale, threshold_scale
from creature_tui.ui.graph import Scale
from creature_tui.ui.slider import MotorSpec

Point = tuple[float, float]
NO_POSITION = "no position reported"
_time = itemgetter(0)


@dataclass(frozen=True, slots=True)
class Line:
    """One line of a series: a store series of one module, how it reads, how it is drawn."""

    module: str
    name: str  # the store's series name: "D1.pos", "MP_IN.W"
    label: str  # "target", "position", "" for a series of one line
    held: bool = False  # a commanded target: its value holds until its next point
    factor: float = 1.0  # raw Dynamixel load -> % of full scale
    absolute: bool = False  # a Dynamixel's signed load, read as its size

    def value(self, raw: float) -> float:
        return abs(raw) * self.factor if self.absolute else raw * self.factor


@dataclass(frozen=True, slots=True)
class PlotSeries:
    """One entry of the plot's list: a motor (target and position) or one board reading."""

    key: str  # stable across redraws: "A/D1", "A:MP_IN.W"
    title: str
    scale: Scale
    lines: tuple[Line, ...]
    beside: tuple[Line, ...] = ()  # read out, not drawn: a Dynamixel's temperature and load
    note: str = ""  # said in the legend: "no position reported"

    @property
    def tracking(self) -> bool:
        """A motor whose board reports its position: target and position, an error between."""
        return len(self.lines) == 2 and self.lines[0].held


def motor_series(spec: MotorSpec, snap: ModuleTelemetry | None, safety: Safety) -> PlotSeries:
    """A motor on its own range: its target, and what the board reports of its position."""
    module, pin = spec.key
    store_pin = pin if pin.startswith("D") else f"M{pin}"
    target = Line(module, f"{store_pin}.target", "target", held=True)
    position = Line(module, f"{store_pin}.pos", "position")
    scale = Scale(spec.min, spec.max, spec.unit)
    dxl = pin.startswith("D")
    if not dxl and (snap is None or position.name not in snap.series):
        return PlotSeries(spec.where, spec.name, scale, (target,), note=NO_POSITION)
    beside: tuple[Line, ...] = ()
    if dxl:
        full = 100 / max(1, safety.dynamixel_full_scale_load)
        beside = (Line(module, f"{pin}.temp", "°F"),
                  Line(module, f"{pin}.load", "% load", factor=full, absolute=True))  # fmt: skip
    return PlotSeries(spec.where, spec.name, scale, (target, position), beside)


def board_series(snap: ModuleTelemetry, safety: Safety, names: dict[str, str]) -> list[PlotSeries]:
    """What a module's board reports, in a fixed order; `names` maps `A/D1` to a motor's name."""
    out: list[PlotSeries] = []
    m = snap.module

    def add(name: str, title: str, scale: Scale, line: Line | None = None) -> None:
        out.append(PlotSeries(f"{m}:{name}", title, scale, (line or Line(m, name, ""),)))

    if "temp" in snap.series:
        scale = threshold_scale(TEMP_FLOOR_F, safety.board_temp_f, "°F", 212)
        add("temp", f"{m} board temp", scale)
    for key in sorted(k for k in snap.series if k.endswith((".V", ".W"))):
        rail, unit = key.rsplit(".", 1)
        if unit == "W" and rail == "MP_IN":
            add(key, f"{m} {rail} power", threshold_scale(0, safety.motor_power_w, "W", 30))
        elif unit == "V":
            last = snap.series[key][-1][1] if snap.series[key] else 0.0
            add(key, f"{m} {rail} voltage", rail_scale(rail, last))
    for key in sorted(k for k in snap.series if k.endswith((".temp", ".load"))):
        dxl, what = key.rsplit(".", 1)
        who = names.get(f"{m}/{dxl}", f"{m}/{dxl}")
        if what == "temp":
            scale = threshold_scale(TEMP_FLOOR_F, safety.dynamixel_temp_f, "°F", 212)
            add(key, f"{who} temp", scale)
        else:
            t = safety.dynamixel_load_pct
            scale = Scale(0, 100, "%", t.warning if t else None, t.limit if t else None)
            full = 100 / max(1, safety.dynamixel_full_scale_load)
            add(key, f"{who} load", scale, Line(m, key, "", factor=full, absolute=True))
    return out


def catalogue(
    snaps: Iterable[ModuleTelemetry], safety: Safety, motors: Sequence[MotorSpec]
) -> list[PlotSeries]:
    """Every series the plot offers: each motor first (in file order), then each board's."""
    by_module = {s.module: s for s in snaps}
    out = [motor_series(spec, by_module.get(spec.module), safety) for spec in motors]
    names = {spec.where: spec.name for spec in motors}
    for snap in by_module.values():
        out += board_series(snap, safety, names)
    return out


def window(points: Sequence[Point], start: float, end: float, held: bool = False) -> list[Point]:
    """The points from `start` to `end`. A held series also starts at `start` with the value
    it held then, and runs on to `end` with its last value (it is what was commanded)."""
    lo, hi = bisect_left(points, start, key=_time), bisect_right(points, end, key=_time)
    out = list(points[lo:hi]) if hi > lo else []
    if held:
        if lo > 0:
            out.insert(0, (start, points[lo - 1][1]))
        if out:
            out.append((end, out[-1][1]))
    return out


def steps(points: Sequence[Point]) -> list[Point]:
    """A held series drawn as steps: each value runs flat until the next point."""
    out: list[Point] = []
    for t, v in points:
        if out and out[-1][1] != v:
            out.append((t, out[-1][1]))
        out.append((t, v))
    return out


def decimate(points: Sequence[Point], start: float, end: float, cells: int) -> list[Point]:
    """At most two points a cell (its lowest and highest, in time order): a plot of `cells`
    columns shows no more, and short spikes stay visible."""
    if cells <= 0 or len(points) <= 2 * cells:
        return list(points)
    span = (end - start) / cells or 1.0
    out: list[Point] = []
    i, n = 0, len(points)
    while i < n:
        cell = int((points[i][0] - start) / span)
        j = i
        lo = hi = i
        while j < n and int((points[j][0] - start) / span) == cell:
            if points[j][1] < points[lo][1]:
                lo = j
            if points[j][1] > points[hi][1]:
                hi = j
            j += 1
        out += [points[k] for k in sorted({lo, hi})]
        i = j
    return out


def value_at(points: Sequence[Point], t: float) -> Point | None:
    """The stored point at or last before `t` (what was known then), None before the first."""
    i = bisect_right(points, t, key=_time)
    return points[i - 1] if i else None


def max_error(target: Sequence[Point], position: Sequence[Point], start: float,
              end: float) -> float | None:  # fmt: skip
    """The largest distance from a position reading to the target held at its time, for the
    readings from `start` to `end`; None when there is no reading with a target before it."""
    lo, hi = bisect_left(position, start, key=_time), bisect_right(position, end, key=_time)
    worst: float | None = None
    for t, v in position[lo:hi]:
        held = value_at(target, t)
        if held is not None:
            error = abs(v - held[1])
            worst = error if worst is None or error > worst else worst
    return worst
