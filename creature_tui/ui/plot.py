"""The plot view (`g`): several series on a time axis, each motor's target against its position,
a pause that freezes the drawing, a cursor that reads every series, an export of what is shown."""

from __future__ import annotations

import asyncio
import datetime as dt
import shutil
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from rich.text import Text
from textual import events
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import Screen
from textual.strip import Strip
from textual.widget import Widget
from textual.widgets import OptionList, Static
from textual.widgets.option_list import Option

from creature_tui.config.model import Safety
from creature_tui.session.telemetry import ModuleTelemetry
from creature_tui.ui.canvas import Chart, Row, render
from creature_tui.ui.footer import KeyFooter
from creature_tui.ui.plotcommands import PlotCommands
from creature_tui.ui.plotdata import PlotSeries, catalogue
from creature_tui.ui.plotdraw import Frame, Wall, draw, legend, readout_time
from creature_tui.ui.slider import MotorSpec

WINDOWS_S = (10.0, 30.0, 60.0, 300.0)  # `t` steps through them
WINDOW_S = 30.0  # a step response shows at this span; five minutes is two `t` away
REFRESH_S = 1.0  # a draw and its repaint: ~20 ms of CPU on a loaded 2-core host, once a second
MAX_SHOWN = 6


class PlotCanvas(Widget):
    """The chart, drawn at the widget's size: a row of segments a line, nothing to parse."""

    DEFAULT_CSS = "PlotCanvas { height: 1fr; }"
    chart: Chart | None = None
    _rows: list[Row] | None = None
    _drawn_at = (0, 0)  # the size the rows were made for

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._strips: dict[int, Strip] = {}  # a row as Textual paints it, once a drawing

    def show(self, chart: Chart) -> None:
        self.chart, self._rows = chart, None
        self.refresh()

    def rows(self) -> list[Row]:
        """The chart's rows at the widget's size (made once a drawing and a size)."""
        size = (self.size.width, self.size.height)
        if self._rows is None or size != self._drawn_at:
            self._drawn_at = size
            self._rows = render(self.chart, *size) if self.chart is not None else []
            self._strips = {}
        return self._rows

    def render_line(self, y: int) -> Strip:
        rows, style = self.rows(), self.rich_style
        strip = self._strips.get(y)
        if strip is None:
            width = self.size.width
            row = rows[y] if y < len(rows) else []
            strip = self._strips[y] = Strip(row).apply_style(style).extend_cell_length(width, style)
        return strip


class GraphScreen(Screen[None]):
    """The series on the left (● shown), the shown ones plotted together, a legend under them."""

    DEFAULT_CSS = """
    GraphScreen #plot-state { height: 1; padding: 0 1; }
    GraphScreen OptionList { width: 28; height: 1fr; }
    GraphScreen.-cramped OptionList { width: 24; }
    GraphScreen #plot-legend { height: auto; max-height: 12; padding: 0 1; }
    """
    # Only keys a creature's controls cannot take (config/_controls.py RESERVED_KEYS); on
    # this screen `t` is the span and ctrl+s saves the plot, in place of the console's.
    BINDINGS = [
        Binding("escape", "leave", "Back", show=False),
        Binding("g", "app.pop_screen", "Back"),
        Binding("p", "pause", "Pause"),
        Binding("left", "cursor(-1)", "Cursor", key_display="← →"),
        Binding("right", "cursor(1)", "Cursor", show=False),
        Binding("t", "span", "Span"),
        Binding("ctrl+s", "export('svg')", "SVG", key_display="^s"),
        Binding("ctrl+p", "app.command_palette", "palette", show=False, priority=True),
    ]
    COMMANDS = {PlotCommands}

    def __init__(self, snapshots: Callable[[], list[ModuleTelemetry]], safety: Safety,
                 motors: Sequence[MotorSpec], clock: Callable[[], float], *,
                 wall: Wall | None = None, export_dir: Path | str = ".") -> None:  # fmt: skip
        super().__init__()
        self.snapshots, self.safety, self.motors, self.clock = snapshots, safety, motors, clock
        self.wall, self.export_dir = wall, Path(export_dir)
        self.series: list[PlotSeries] = []
        self.shown: list[str] = []  # series keys, in the order they were added
        self.span = WINDOW_S
        self.frozen: tuple[float, dict[str, ModuleTelemetry]] | None = None  # paused: what it saw
        self.cursor: float | None = None  # seconds before the right edge
        self.frame: Frame | None = None  # the latest drawing, as drawn
        self.draws = 0  # drawings made, and timer ticks seen (a paused plot draws none)
        self.ticks = 0
        self._legend_lines = -1

    def compose(self) -> ComposeResult:
        yield Static(id="plot-state")
        with Horizontal():
            yield OptionList(id="plot-series")
            with Vertical():
                yield PlotCanvas(id="plot-canvas")
                yield Static(id="plot-legend")
        yield KeyFooter()

    def on_mount(self) -> None:
        self.refresh_series()
        first = next((s.key for s in self.series if s.tracking), None)
        if first or self.series:
            self.show(first or self.series[0].key)
        self.set_interval(REFRESH_S, self.tick)  # dies with the screen: only while shown

    def on_resize(self, event: events.Resize) -> None:
        self.set_class(event.size.width < 100, "-cramped")  # not the app's -narrow (< 160)

    # ------------------------------------------------------------------ what is shown
    @property
    def paused(self) -> bool:
        return self.frozen is not None

    def by_key(self, key: str) -> PlotSeries | None:
        return next((s for s in self.series if s.key == key), None)

    def show(self, key: str) -> None:
        """Add a series to the plot (the oldest goes past MAX_SHOWN)."""
        if key not in self.shown and self.by_key(key) is not None:
            self.shown = [*self.shown, key][-MAX_SHOWN:]
            self._changed()

    def hide(self, key: str) -> None:
        if key in self.shown:
            self.shown = [k for k in self.shown if k != key]
            self._changed()

    def toggle(self, key: str) -> None:
        (self.hide if key in self.shown else self.show)(key)

    def on_option_list_option_selected(self, event: OptionList.OptionSelected) -> None:
        if event.option.id is not None:
            self.toggle(event.option.id)

    def _changed(self) -> None:
        self._mark_options()
        self.redraw()

    def refresh_series(self) -> None:
        """The list from what the store holds now: a series appears once its first point does."""
        snaps = self.frozen[1].values() if self.frozen else self.snapshots()
        series = catalogue(snaps, self.safety, self.motors)
        if [(s.key, s.title, s.note) for s in series] != [
            (s.key, s.title, s.note) for s in self.series
        ]:
            self.series = series
            options = self.query_one(OptionList)
            highlighted = options.highlighted
            options.set_options([Option(self._prompt(s), id=s.key) for s in series])
            if series:
                options.highlighted = min(highlighted or 0, len(series) - 1)

    def _prompt(self, s: PlotSeries) -> Text:
        on = s.key in self.shown
        return Text.assemble(("● " if on else "  ", "bold"), (s.title, "bold" if on else ""))

    def _mark_options(self) -> None:
        options = self.query_one(OptionList)
        for s in self.series:
            options.replace_option_prompt(s.key, self._prompt(s))

    # ------------------------------------------------------------------ pause and cursor
    def action_pause(self) -> None:
        """Freeze the drawing (the store goes on filling underneath), or go live again."""
        if self.frozen is None:
            self.frozen = (self.clock(), {s.module: s for s in self.snapshots()})
        else:
            self.frozen, self.cursor = None, None
        self.redraw()

    def action_cursor(self, cells: int) -> None:
        """Move the cursor by plot columns along the time axis; it pauses the plot first."""
        if self.frozen is None:
            self.action_pause()
        step = self.span / max(20, self.query_one(PlotCanvas).size.width - 10)
        now = self.cursor if self.cursor is not None else 0.0
        self.cursor = min(self.span, max(0.0, now - cells * step))
        self.redraw()

    def action_leave(self) -> None:
        if self.cursor is not None:
            self.cursor = None
            self.redraw()
        else:
            self.app.pop_screen()

    def action_span(self) -> None:
        i = WINDOWS_S.index(self.span) if self.span in WINDOWS_S else 0
        self.span = WINDOWS_S[(i + 1) % len(WINDOWS_S)]
        if self.cursor is not None:
            self.cursor = min(self.cursor, self.span)
        self.redraw()

    # ------------------------------------------------------------------ drawing
    def tick(self) -> None:
        self.ticks += 1
        if self.frozen is None:  # paused: nothing moves until a key does
            self.refresh_series()
            self.redraw()

    def redraw(self) -> None:
        now, snaps = self.frozen or (self.clock(), {s.module: s for s in self.snapshots()})
        shown = [s for s in map(self.by_key, self.shown) if s is not None]
        widget = self.query_one(PlotCanvas)
        self.frame = draw(shown, snaps, now, self.span, self.cursor, self.wall,
                          max(20, widget.size.width))  # fmt: skip
        self.draws += 1
        widget.show(self.frame.chart)
        text = legend(self.frame)
        lines = text.plain.count("\n")
        # Same number of lines: no layout (it would reflow the whole screen at every draw).
        self.query_one("#plot-legend", Static).update(text, layout=lines != self._legend_lines)
        self._legend_lines = lines
        self.query_one("#plot-state", Static).update(self._state_text(), layout=False)

    def _state_text(self) -> Text:
        span = f"{self.span:g} s" if self.span < 120 else f"{self.span / 60:g} min"
        text = Text.assemble(("Plot ", "bold"), f"last {span}  ")
        if self.frozen is not None:
            text.append(" PAUSED ", "bold reverse")
            text.append("  ")
        if self.frame is not None and self.frame.cursor is not None:
            text.append(f"cursor {readout_time(self.frame, self.frame.cursor)}", "bold")
        elif not self.shown:
            text.append("enter adds the highlighted series", "dim")
        else:
            text.append("enter adds or removes; ← → read values; palette: PNG", "dim")
        return text

    # ------------------------------------------------------------------ export
    async def action_export(self, kind: str = "svg") -> None:
        """Save the screen as it is shown (SVG, as the console's screenshots; PNG from it)."""
        stamp = dt.datetime.now().strftime("%Y%m%d-%H%M%S")
        try:
            svg = Path(self.app.save_screenshot(f"plot-{stamp}.svg", str(self.export_dir)))
        except OSError as err:
            self.notify(f"plot not saved in {self.export_dir}: {err.strerror or err}",
                        severity="error")  # fmt: skip
            return
        if kind != "png":
            self.notify(f"plot saved: {svg}")
            return
        png = svg.with_suffix(".png")
        error = await to_png(svg, png)
        if error:
            self.notify(f"{error}; the SVG is saved: {svg}", severity="warning")
        else:
            svg.unlink(missing_ok=True)
            self.notify(f"plot saved: {png}")


async def to_png(svg: Path, png: Path) -> str | None:
    """Convert with rsvg-convert (librsvg2-bin) or ImageMagick; what went wrong, or None."""
    if tool := shutil.which("rsvg-convert"):
        args = [tool, "-w", "1600", str(svg), "-o", str(png)]
    elif tool := shutil.which("convert"):
        args = [tool, str(svg), str(png)]
    else:
        return "PNG needs rsvg-convert (librsvg2-bin) or ImageMagick"
    proc = await asyncio.create_subprocess_exec(
        *args, stdout=asyncio.subprocess.DEVNULL, stderr=asyncio.subprocess.PIPE
    )
    _, err = await proc.communicate()
    if proc.returncode != 0 or not png.exists():
        return f"PNG not written: {err.decode(errors='replace').strip()[:120] or proc.returncode}"
    return None


def recorded_wall(started: str, t0: float) -> Wall | None:
    """A recording's times as the wall time they were (its header's `started` is at `t0`)."""
    try:
        start = dt.datetime.fromisoformat(started).astimezone()
    except ValueError:
        return None

    def wall(t: float) -> str:
        return (start + dt.timedelta(seconds=t - t0)).strftime("%H:%M:%S.%f")[:10]

    return wall
