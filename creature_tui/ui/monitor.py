"""What the console and a replay both show: the panels, drawn from the telemetry store and the
view state, and the keys that only look (motors, graphs, STATS, log, help, quit)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from textual.app import ComposeResult, SystemCommand
from textual.binding import ActiveBinding, Binding
from textual.containers import Horizontal, Vertical
from textual.screen import ModalScreen, Screen
from textual.widget import Widget
from textual.widgets import Input, TextArea

from creature_tui.session.telemetry import ModuleTelemetry
from creature_tui.ui.board import WIRE_NAME, BoardBlock, stale_kinds
from creature_tui.ui.connection import ConnectionPanel
from creature_tui.ui.estop import (
    ESTOP_GROUP,
    ESTOP_KEY,
    ESTOP_KEY_ALT,
    Banner,
    StateLine,
    state_text,
)
from creature_tui.ui.footer import KeyFooter
from creature_tui.ui.health import HealthStrip
from creature_tui.ui.help import HelpScreen
from creature_tui.ui.logpane import LogPane
from creature_tui.ui.slider import MotorSlider
from creature_tui.ui.sliders import SlidersPanel, motor_specs
from creature_tui.ui.stats import StatsScreen, StatsTable

if TYPE_CHECKING:
    from creature_tui.session.api import EventSource
    from creature_tui.session.events import Event
    from creature_tui.ui.bridge import Drained, LogLine
    from creature_tui.ui.view_state import Console

# The keys that only look, which the console and a replay both bind (each screen lists its
# own in the footer's order). Clear of the workshop's keys (s stops motion, m captures, 1-9
# are poses) and of the letters creature files give their controls (the demo's: h i j k l n o).
LOOK_BINDINGS = [
    Binding("v", "focus_motors", "Motors"),
    Binding("g", "graphs", "Graphs"),
    Binding("t", "stats", "STATS"),
]
FOLLOW_BINDING = Binding("p", "toggle_follow", "Follow")
TAIL_BINDINGS = [
    Binding("slash", "focus_filter", "Filter", show=False),
    Binding("escape", "leave_field", "Leave the field", show=False),
    Binding("question_mark,f1", "help", "Help"),
    Binding("ctrl+s", "screenshot", "Screenshot", show=False),
    Binding("ctrl+p", "app.command_palette", "palette", show=False, priority=True),
    Binding("ctrl+q", "quit", "Quit", priority=True),
]

# (title, help, action name): the palette entries every monitor screen has.
LOOKING = [
    ("Motors", "Move the focus to the first motor's slider (v)", "focus_motors"),
    ("Graphs", "Plot a series over the last five minutes (g)", "graphs"),
    ("STATS", "Every counter the board reports (t)", "stats"),
    ("Follow or pause the log", "Toggle log auto-scroll (p)", "toggle_follow"),
    ("Save screenshot", "Write an SVG of the screen to the current folder", "screenshot"),
    ("Help", "Keys and panels (?)", "help"),
]


class MonitorScreen(Screen[None]):
    """The panels over one event source; ConsoleScreen and ReplayScreen add their own keys."""

    SCOPED_CSS = False  # the layout follows the screen's own -narrow and -wide classes
    DEFAULT_CSS = """
    #main { height: 1fr; }
    #left { width: 62%; max-width: 124; height: 100%; }
    #main > LogPane { width: 1fr; height: 100%; margin-left: 1; }
    .-narrow #main > LogPane { margin-left: 0; }
    #stats-inline { height: 1fr; min-height: 6; }
    .-narrow #stats-inline { display: none; }
    .-narrow #main { layout: vertical; }
    .-narrow #left { width: 100%; max-width: 100%; height: auto; }
    .-narrow #left > SlidersPanel { border: none; border-top: round $primary; padding: 0; }
    .-narrow BoardBlock { border: none; border-top: round $primary; padding: 0; }
    .-narrow #main > LogPane { height: 1fr; min-height: 4; border: none;
                               border-top: round $primary; }
    """
    LIVE = True  # a live session: Arm/Disarm on the state line, the connection buttons
    HELP_REPLAY = False  # the help lists the replay's keys

    def __init__(self, source: EventSource) -> None:
        super().__init__(id="console")
        self.source = source
        self._redraw_on_resume = False

    @property
    def console(self) -> Console:
        return cast("Console", self.app)

    # ------------------------------------------------------------------ composition
    def compose(self) -> ComposeResult:
        app = self.console
        yield StateLine(live=self.LIVE, id="safety")
        yield HealthStrip(id="health")
        yield Banner(with_power_cycle=app.demo, id="estop-banner")
        yield Banner(id="alert-banner")
        yield ConnectionPanel(self.ports(), live=self.LIVE, id="connection")
        with Horizontal(id="main"):
            # The left column: motors, then the board; a workshop panel may follow them.
            with Vertical(id="left"):
                yield SlidersPanel(motor_specs(app.creature), app.safety, id="sliders")
                yield BoardBlock(self.source.modules, app.safety, id="board")
                yield from self.extra_panels()
                yield StatsTable(id="stats-inline")  # where there is room; else `t`
            yield LogPane(id="logpane", **app.log_level)
        yield from self.bars()
        yield KeyFooter()

    def extra_panels(self) -> Iterator[Widget]:
        """Panels under the board (the workshop's, on a live console)."""
        yield from ()

    def bars(self) -> Iterator[Widget]:
        """Lines above the footer (a replay's bar)."""
        yield from ()

    def on_mount(self) -> None:
        # Its panels are mounted now (the app's own on_mount came before them).
        for module in self.source.modules:
            self.console.view.states[module] = self.source.telemetry.snapshot(module).state
        self.console.refresh_now()

    def covered(self) -> bool:
        """Another full screen is on top (a dialog lets this one show through, dimmed)."""
        top = self.app.screen
        return top is not self and not isinstance(top, ModalScreen)

    def on_screen_resume(self) -> None:
        if self._redraw_on_resume:  # back from the plot: now, not at the next rest redraw
            self._redraw_on_resume = False
            self.console.refresh_now()

    def ports(self) -> dict[str, str]:
        return {p.module: p.port for p in self.source.plans}

    def snapshots(self) -> list[ModuleTelemetry]:
        return [self.source.telemetry.snapshot(m) for m in self.source.modules]

    @property
    def active_bindings(self) -> dict[str, ActiveBinding]:
        """The screen's keys after quit and the app's ESTOP, the footer's order when the app
        held every key (the screen's own come first in Textual's)."""
        keys = super().active_bindings
        first = {k: b for k, b in keys.items() if b.binding.action == "quit"}
        first |= {k: b for k, b in keys.items() if b.binding.group == ESTOP_GROUP}
        return first | keys

    @property
    def brisk(self) -> bool:
        """Telemetry is redrawn at the armed rate (motion to follow)."""
        return self.console.view.armed

    # ------------------------------------------------------------------ drawing
    def take(self, batch: Drained) -> None:
        """A drained batch: its log lines to the log, its events folded into the view."""
        self.show_batch(batch.logs, batch.events, batch.dropped)

    def show_batch(self, logs: list[LogLine], events: list[Event], dropped: int) -> None:
        if logs or dropped:
            self.query_one(LogPane).add(logs, dropped)
        view = self.console.view
        for event in events:
            view.apply(event)
        if events:
            self.show_safety()

    def draw_telemetry(self, now: float) -> None:
        snaps, view = self.snapshots(), self.console.view
        lost = {s.module: s.lost for s in snaps}
        if lost != view.lost:
            view.lost = lost
            self.show_safety()
        if self.covered():  # under the plot or the show screen: nobody sees these panels
            self._redraw_on_resume = True
            return
        words = {s.module: view.word(s.module, s.lost) for s in snaps}
        self.query_one(ConnectionPanel).show(
            snaps, self.ports(), words, view.connection_hint(self.source.modules)
        )
        self.query_one(HealthStrip).show(snaps, now, self._stale_words(snaps, now))
        board, sliders = self.query_one(BoardBlock), self.query_one(SlidersPanel)
        for snap in snaps:
            flagged = view.stale.get(snap.module, ())
            board.show(snap, now, flagged)
            sliders.show(snap, now, flagged)
        self.sync_sliders(sliders)
        inline = self.query_one("#stats-inline", StatsTable)
        if self.has_class("-wide"):  # shown beside the board only where there is room
            stale = sorted(m for m, kinds in view.stale.items() if "STATS" in kinds)
            inline.show_all(snaps, stale)

    def _stale_words(self, snaps: list[ModuleTelemetry], now: float) -> list[str]:
        out = set()
        for snap in snaps:
            kinds = stale_kinds(snap, now, self.console.view.stale.get(snap.module, ()))
            out |= {f"{snap.module}.{WIRE_NAME.get(k, k)}" for k in kinds}
        return sorted(out)

    def sync_sliders(self, sliders: SlidersPanel) -> None:
        # The sliders show the targets: after an ESTOP or a board reset they are back at the
        # defaults (TargetsReset); in a replay, the recorded commanded positions (a value
        # outside the motor's range, none recorded yet, keeps the default).
        for s in sliders.sliders():
            value = self.source.target(*s.spec.key)
            if s.spec.min <= value <= s.spec.max and value != s.value:
                s.set_value(value)

    @property
    def typing(self) -> bool:
        """A text field has focus: space types, and ESTOP is ctrl+e."""
        return isinstance(self.app.focused, Input | TextArea)

    def show_safety(self) -> None:
        """State line, banners and slider locks from the view state."""
        if not (self.is_mounted and self.is_attached):
            return  # the console is closing: a focus message can still arrive
        view = self.console.view
        tripped = self.console.tripped()
        stopped = view.estopped or tripped is not None
        self.query_one(StateLine).show(self.state_line(), stopped and view.board_back)
        banner = self.query_one("#estop-banner", Banner)
        if stopped:
            reason = tripped or view.estop_reason  # the watchdog's reason names itself
            banner.show(f"EMERGENCY STOP ({reason}): {view.estop_advice()}", "estop",
                        power_cycle=not view.board_back)  # fmt: skip
        else:
            banner.hide()
        alert = self.query_one("#alert-banner", Banner)
        if view.alert is not None:
            alert.show(f"SAFETY: {view.alert.text}", view.alert.severity)
        else:
            alert.hide()
        self.query_one(SlidersPanel).update_locks(view.ready, stopped, view.replay)

    def name_line(self) -> str:
        app = self.console
        return app.creature.name if app.creature else "no creature file"

    def state_line(self) -> Any:
        view, recorder = self.console.view, self.console.recorder
        modules = [(m, view.word(m, view.lost.get(m, False))) for m in self.source.modules]
        recording = None
        if recorder is not None and getattr(recorder, "active", False):
            recording = Path(str(getattr(recorder, "path", "") or "")).name
        key = ESTOP_KEY_ALT if self.typing else f"{ESTOP_KEY}/{ESTOP_KEY_ALT}"
        width = self.query_one("#state-text").content_size.width or 200
        return state_text(self.name_line(), modules, view.armed, key, recording, width)

    def on_descendant_focus(self) -> None:
        self.show_safety()  # the state line names the ESTOP key that works now

    def on_descendant_blur(self) -> None:
        self.call_after_refresh(self.show_safety)

    # ------------------------------------------------------------------ palette
    def commands(self) -> Iterator[tuple[str, str, str]]:
        """(title, help, action) for this screen's palette entries."""
        yield from LOOKING

    def palette(self) -> Iterator[SystemCommand]:
        for title, help_text, action in self.commands():
            yield SystemCommand(title, help_text, getattr(self, f"action_{action}"))

    # ------------------------------------------------------------------ looking
    def action_focus_motors(self) -> None:
        sliders = self.query(MotorSlider)
        if sliders:
            sliders.first().focus()
        else:
            self.notify("no motors: start with --config CREATURE.yaml", severity="warning")

    def action_stats(self) -> None:
        if isinstance(self.app.screen, StatsScreen):
            return  # the palette, over it
        stale = sorted(m for m, kinds in self.console.view.stale.items() if "STATS" in kinds)
        self.app.push_screen(StatsScreen(self.snapshots, stale))

    def action_graphs(self) -> None:
        from creature_tui.ui.plot import GraphScreen, recorded_wall

        if isinstance(self.app.screen, GraphScreen):
            return
        specs = self.query_one(SlidersPanel).specs
        app = self.console
        header = getattr(self.source, "header", None)  # a replay's: its times are wall times
        wall = recorded_wall(header.started, header.t0) if header is not None else None
        folder = getattr(self.app, "screenshot_dir", ".")  # where the console's SVGs go
        self.app.push_screen(GraphScreen(self.snapshots, app.safety, specs, app.clock, wall=wall,
                                         export_dir=folder))  # fmt: skip

    def action_toggle_follow(self) -> None:
        pane = self.query_one(LogPane)
        pane.set_follow(not pane.follow)

    def action_focus_filter(self) -> None:
        self.query_one("#log-filter", Input).focus()

    def action_leave_field(self) -> None:
        if self.typing:  # out of the text field: space is ESTOP again, keys are keys
            self.set_focus(None)

    def action_help(self) -> None:
        if not isinstance(self.app.screen, HelpScreen):
            self.app.push_screen(HelpScreen(replay=self.HELP_REPLAY))

    def action_screenshot(self) -> None:
        self.console.action_screenshot()

    async def action_quit(self) -> None:
        await self.console.action_quit()
