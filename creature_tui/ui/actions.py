"""The console's actions: each turns a key, button or palette entry into a session intent."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from textual.screen import Screen
from textual.widgets import Input, TextArea

from creature_tui.config.model import Safety
from creature_tui.errors import CreatureError
from creature_tui.ui.connection import ConnectionPanel, PortScreen
from creature_tui.ui.estop import (
    BACK_TEXT,
    COMING_BACK_TEXT,
    ESTOP_KEY,
    ESTOP_KEY_ALT,
    HALTED_TEXT,
    POWER_CYCLE,
    Banner,
    StateLine,
    state_text,
)
from creature_tui.ui.help import HelpScreen
from creature_tui.ui.logpane import LogPane
from creature_tui.ui.replay_actions import ReplayActions
from creature_tui.ui.replaybar import REPLAY_PALETTE
from creature_tui.ui.slider import MotorSlider
from creature_tui.ui.sliders import SlidersPanel
from creature_tui.ui.stats import StatsScreen

if TYPE_CHECKING:
    from creature_tui.config.model import Creature
    from creature_tui.session.api import SessionLike
    from creature_tui.session.telemetry import ModuleTelemetry
    from creature_tui.ui.bridge import Bridge
    from creature_tui.ui.view_state import ViewState

OPERATOR = "operator (console)"


class ConsoleActions(ReplayActions):
    """CreatureApp's actions, kept apart so that app.py stays composition and refreshing."""

    session: SessionLike
    creature: Creature | None
    view: ViewState
    bridge: Bridge
    recorder: Any
    watchdog: Any  # a safety.handle.SafetyHandle (tripped, reset()), or None
    screenshot_dir: Path
    demo: bool
    safety: Safety
    clock: Any

    def ports(self) -> dict[str, str]:
        return {p.module: p.port for p in self.session.plans}

    def snapshots(self) -> list[ModuleTelemetry]:
        return [self.session.telemetry.snapshot(m) for m in self.session.modules]

    def _replay_title(self) -> str:
        return f"REPLAY {getattr(self.session, 'path', '')}"

    @property
    def typing(self) -> bool:
        """A text field has focus: space types, and ESTOP is ctrl+e."""
        return isinstance(self.focused, Input | TextArea)

    @property
    def estop_key(self) -> str:
        """The ESTOP key that works right now, as the state line shows it."""
        return ESTOP_KEY_ALT if self.typing else f"{ESTOP_KEY}/{ESTOP_KEY_ALT}"

    @property
    def main(self) -> Screen[Any]:
        """The console's screen, even while help or the palette is on top of it."""
        return self.screen_stack[0]

    # (title, help, action name): the command palette lists each of these.
    PALETTE = [
        ("ESTOP", "Emergency stop every module now (space, or ctrl+e in a text field)", "estop"),
        ("Arm", "Allow motion once a module is READY (a)", "arm"),
        ("Disarm", "Stop sending motion, hold positions (z)", "disarm"),
        ("Re-arm after ESTOP", "Once the board is back and READY: reset the watchdog (r)", "rearm"),
        (POWER_CYCLE, "What unplugging a real board's power does (demo only)", "power_cycle"),
        ("Motors", "Move the focus to the first motor's slider (v)", "focus_motors"),
        ("Graphs", "Plot a series over the last five minutes (g)", "graphs"),
        ("STATS", "Every counter the board reports (t)", "stats"),
        ("Ports", "Put a module on another port or URL (ctrl+o)", "ports"),
        ("Connect", "Open the chosen module's port, or every module's (c)", "connect"),
        ("Disconnect", "Close the chosen module's port, or every module's (x)", "disconnect"),
        ("Flush", "Send the bell: the board drops its partial input line (b)", "flush"),
        ("Follow or pause the log", "Toggle log auto-scroll (p)", "toggle_follow"),
        ("Toggle recording", "Start or stop recording the session (ctrl+r)", "toggle_recording"),
        ("Save screenshot", "Write an SVG of the screen to the current folder", "screenshot"),
        ("Help", "Keys and panels (?)", "help"),
        *REPLAY_PALETTE,  # listed only in a replay
    ]

    # ------------------------------------------------------------------ safety
    def action_estop(self) -> None:
        # The session's estop() is a pipe write to the engine: it leaves before the redraw.
        self.session.estop(OPERATOR)
        if self.typing and self.screen is self.main:
            self.main.set_focus(None)  # out of the text field: the next space is ESTOP too
        self.view.estopped = True
        self.view.estop_reason = OPERATOR
        self.show_safety()

    def action_estop_key(self) -> None:
        self.action_estop()  # space: the app's check_action lets a text field have it

    def action_arm(self) -> None:
        if self.view.estopped:
            what = "re-arm (r) first" if self.view.board_back else "power-cycle the board first"
            self.notify(f"ESTOP is active: {what}", severity="warning")
            return
        self.session.arm(OPERATOR)

    def action_disarm(self) -> None:
        self.session.disarm(OPERATOR)

    def action_rearm(self) -> None:
        """Offered once every halted module is back and READY: clear the stop, stay disarmed."""
        if self.view.estopped and not self.view.board_back:
            self.notify(HALTED_TEXT, severity="warning")
            return
        if self.watchdog is not None:
            self.watchdog.reset()  # the operator's re-arm is the explicit answer to a tripped limit
        self.session.rearm()
        self.view.rearmed()
        self.show_safety()

    def action_power_cycle(self) -> None:
        """The demo's simulated board loses power and comes back (the session's method)."""
        self.session.power_cycle_simulated(module=None)
        self.notify("simulated board power-cycled: it handshakes again, disarmed")

    def _tripped(self) -> str | None:
        return self.watchdog.tripped if self.watchdog is not None else None

    def show_safety(self) -> None:
        """State line, banners and slider locks from the view state."""
        if not self.screen_stack:
            return  # the console is closing: a focus message can still arrive
        view, main = self.view, self.main
        tripped = self._tripped()
        stopped = view.estopped or tripped is not None
        main.query_one(StateLine).show(self.state_line(), stopped and view.board_back)
        banner = main.query_one("#estop-banner", Banner)
        if stopped:
            reason = tripped or view.estop_reason  # the watchdog's reason names itself
            banner.show(f"EMERGENCY STOP ({reason}): {self.estop_advice()}", "estop",
                        power_cycle=not view.board_back)  # fmt: skip
        else:
            banner.hide()
        alert = main.query_one("#alert-banner", Banner)
        if view.alert is not None:
            alert.show(f"SAFETY: {view.alert.text}", view.alert.severity)
        else:
            alert.hide()
        main.query_one(SlidersPanel).update_locks(view.ready, stopped, view.replay)

    def estop_advice(self) -> str:
        view = self.view
        if view.board_back:
            return BACK_TEXT
        if any(view.states.get(m) == "ESTOP" for m in view.halted):
            return HALTED_TEXT
        return COMING_BACK_TEXT

    def state_line(self) -> Any:
        name = self.creature.name if self.creature else "no creature file"
        if self.view.replay:
            name = f"{name} │ {self._replay_title()}"
        modules = [
            (m, self.view.word(m, self.view.lost.get(m, False))) for m in self.session.modules
        ]
        recorder = self.recorder
        recording = None
        if recorder is not None and getattr(recorder, "active", False):
            recording = Path(str(getattr(recorder, "path", "") or "")).name
        width = self.main.query_one("#state-text").content_size.width or 200
        return state_text(name, modules, self.view.armed, self.estop_key, recording, width)

    def connection_hint(self) -> str:
        """The line under the module table: what to do now, if anything."""
        view = self.view
        if view.estopped and not view.board_back:
            return HALTED_TEXT
        hints = [view.hint(m) for m in self.session.modules]
        return "  ".join(h for h in hints if h)

    # ------------------------------------------------------------------ links
    def _chosen(self) -> str | None:
        return self.main.query_one(ConnectionPanel).chosen_module

    def action_connect(self) -> None:
        """Open the chosen module's port (every module's, when the choice is "all")."""
        self.session.connect(self._chosen())

    def action_disconnect(self) -> None:
        self.session.disconnect(self._chosen())

    def action_flush(self) -> None:
        self.session.flush(self._chosen())

    def action_ports(self) -> None:
        if self.view.replay:
            self.notify("a replay has no ports to change", severity="warning")
            return

        def chosen(result: tuple[str, str] | None) -> None:
            if result is not None:  # the same session, the module on another port
                module, url = result
                self.main.query_one(ConnectionPanel).chosen_module = module
                self.session.set_port(module, url)
                self.notify(f"module {module} now on {url}")

        self.push_screen(PortScreen(self.ports(), self._chosen()), chosen)

    def on_motor_slider_changed(self, event: MotorSlider.Changed) -> None:
        # The session keeps only the latest target; its engine sends the frames.
        module, pin = event.key
        if (module, pin) in self.session.motors:
            self.session.set_target(module, pin, event.value)

    # ------------------------------------------------------------------ views
    def action_focus_motors(self) -> None:
        sliders = self.main.query(MotorSlider)
        if sliders:
            sliders.first().focus()
        else:
            self.notify("no motors: start with --config CREATURE.yaml", severity="warning")

    def action_stats(self) -> None:
        if not isinstance(self.screen, StatsScreen):
            stale = sorted(m for m, kinds in self.view.stale.items() if "STATS" in kinds)
            self.push_screen(StatsScreen(self.snapshots, stale))

    def action_graphs(self) -> None:
        from creature_tui.ui.plot import GraphScreen  # plotext loads when first asked for

        if isinstance(self.screen, GraphScreen):
            return
        names = {s.where: s.name for s in self.main.query_one(SlidersPanel).specs}
        self.push_screen(GraphScreen(self.snapshots, self.safety, names, self.clock))

    # ------------------------------------------------------------------ the rest
    def action_toggle_follow(self) -> None:
        pane = self.main.query_one(LogPane)
        pane.set_follow(not pane.follow)

    def action_help(self) -> None:
        if not isinstance(self.screen, HelpScreen):
            self.push_screen(HelpScreen(replay=self.view.replay))

    def action_toggle_recording(self) -> None:
        """Start or stop the recorder (a RecordingControl: `toggle()`, `active`, `path`)."""
        recorder: Any = self.recorder
        if recorder is None:
            self.notify("recording is not available in this session", severity="warning")
            return
        try:
            path = recorder.toggle()
        except CreatureError as err:
            self.notify(f"recording failed: {err}", severity="error")
            return
        on = bool(getattr(recorder, "active", path is not None))
        self.notify(f"recording to {path}" if on else f"recording stopped: {path} kept")
        self.show_safety()

    def action_screenshot(self, filename: str | None = None, path: str | None = None) -> None:
        """Save an SVG of the screen (by default into `screenshot_dir`) and say where."""
        folder = path or str(self.screenshot_dir)
        try:
            saved = self.save_screenshot(filename, folder)
        except OSError as err:  # a folder that is gone or may not be written
            self.notify(
                f"screenshot not saved in {folder}: {err.strerror or err}", severity="error"
            )
            return
        self.notify(f"screenshot saved: {saved}")

    async def action_quit(self) -> None:
        """Stop frames and close the ports, then leave."""
        self.session.stop()
        self.exit(0)
