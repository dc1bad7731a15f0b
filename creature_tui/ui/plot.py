"""The graph view (`g`): one series as a real plot, time and value axes, warning and limit."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal
from textual.screen import Screen
from textual.widgets import OptionList, Static
from textual.widgets.option_list import Option
from textual_plotext import PlotextPlot

from creature_tui.config.model import Safety
from creature_tui.session.telemetry import ModuleTelemetry
from creature_tui.ui.board import TEMP_FLOOR_F, rail_scale, threshold_scale
from creature_tui.ui.footer import KeyFooter
from creature_tui.ui.graph import Scale

WINDOW_S = 300.0  # five minutes of history
REFRESH_S = 1.0  # plotext rebuilds the whole plot per render (~13 ms): once a second


@dataclass(frozen=True, slots=True)
class Series:
    """One plottable series: its module and telemetry name, a title, its scale."""

    module: str
    name: str
    title: str
    scale: Scale
    factor: float = 1.0  # raw Dynamixel load -> % of full scale


def series_for(snap: ModuleTelemetry, safety: Safety, names: dict[str, str]) -> list[Series]:
    """What `snap` can plot, in a fixed order; `names` maps a Dynamixel id to its motor's name."""
    out: list[Series] = []
    m = snap.module
    if "temp" in snap.series:
        scale = threshold_scale(TEMP_FLOOR_F, safety.board_temp_f, "°F", 212)
        out.append(Series(m, "temp", f"{m} board temperature", scale))
    for key in sorted(k for k in snap.series if k.endswith((".V", ".W"))):
        rail, unit = key.rsplit(".", 1)
        if unit == "W" and rail == "MP_IN":
            scale = threshold_scale(0, safety.motor_power_w, "W", 30)
        elif unit == "V":
            last = snap.series[key][-1][1] if snap.series[key] else 0.0
            scale = rail_scale(rail, last)
        else:
            continue
        out.append(Series(m, key, f"{m} {rail} {'power' if unit == 'W' else 'voltage'}", scale))
    for key in sorted(k for k in snap.series if k.endswith((".temp", ".load"))):
        dxl, what = key.rsplit(".", 1)
        who = f"{names.get(f'{m}/{dxl}', dxl)} ({m}/{dxl})"
        if what == "temp":
            scale = threshold_scale(TEMP_FLOOR_F, safety.dynamixel_temp_f, "°F", 212)
            out.append(Series(m, key, f"{who} temperature", scale))
        else:
            t = safety.dynamixel_load_pct
            scale = Scale(0, 100, "%", t.warning if t else None, t.limit if t else None)
            factor = 100 / max(1, safety.dynamixel_full_scale_load)
            out.append(Series(m, key, f"{who} load", scale, factor))
    return out


class GraphScreen(Screen[None]):
    """A list of series on the left, the chosen one plotted over the last five minutes."""

    DEFAULT_CSS = """
    GraphScreen OptionList { width: 36; height: 1fr; }
    GraphScreen #graph-note { height: 1; padding: 0 1; color: $text-muted; }
    """
    BINDINGS = [Binding("escape,g", "app.pop_screen", "Back to the console")]

    def __init__(self, snapshots: Callable[[], list[ModuleTelemetry]], safety: Safety,
                 names: dict[str, str], clock: Callable[[], float]) -> None:  # fmt: skip
        super().__init__()
        self.snapshots, self.safety, self.names, self.clock = snapshots, safety, names, clock
        self.series: list[Series] = []
        self.chosen = 0

    def compose(self) -> ComposeResult:
        yield Static("Graphs: ↑ ↓ choose a series; escape or g goes back", id="graph-note")
        with Horizontal():
            yield OptionList(id="graph-series")
            yield PlotextPlot(id="graph-plot")
        yield KeyFooter()

    def on_mount(self) -> None:
        self.redraw()
        self.set_interval(REFRESH_S, self.redraw)  # dies with the screen: only while shown

    def on_option_list_option_highlighted(self, event: OptionList.OptionHighlighted) -> None:
        self.chosen = event.option_index
        self.redraw()

    def redraw(self) -> None:
        snaps = {s.module: s for s in self.snapshots()}
        series = [x for s in snaps.values() for x in series_for(s, self.safety, self.names)]
        if [s.title for s in series] != [s.title for s in self.series]:
            self.series = series
            options = self.query_one(OptionList)
            options.set_options([Option(s.title) for s in series])
            if series:
                options.highlighted = min(self.chosen, len(series) - 1)
        if series:
            chosen = series[min(self.chosen, len(series) - 1)]
            self._plot(chosen, snaps[chosen.module])

    def _plot(self, s: Series, snap: ModuleTelemetry) -> None:
        widget = self.query_one(PlotextPlot)
        now, width = self.clock(), max(20, widget.size.width)
        load = s.factor != 1  # a Dynamixel's signed load, as a percentage
        points = [(t - now, abs(v) * s.factor if load else v)
                  for t, v in snap.series.get(s.name, ()) if now - t <= WINDOW_S]  # fmt: skip
        step = max(1, len(points) // (2 * width))  # two points per column are plenty
        points = points[::step]
        plt = widget.plt
        plt.clear_data()
        plt.clear_figure()
        plt.title(f"{s.title}  ({s.scale.label()})")
        plt.xlabel("seconds ago")
        plt.ylabel(s.scale.unit)
        plt.xlim(-WINDOW_S, 0)
        plt.ylim(s.scale.low, s.scale.high)
        if points:
            plt.plot([p[0] for p in points], [p[1] for p in points], marker="braille")
        if s.scale.warning is not None:
            plt.hline(s.scale.warning, "orange")
            plt.text("warning", -WINDOW_S * 0.98, s.scale.warning, color="orange")
        if s.scale.limit is not None:
            plt.hline(s.scale.limit, "red")
            plt.text("limit", -WINDOW_S * 0.98, s.scale.limit, color="red")
        widget.refresh()
