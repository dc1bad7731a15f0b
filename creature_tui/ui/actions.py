"""The console's actions: each turns a key, button or palette entry into a session intent."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from textual import work
from textual.app import App
from textual.screen import Screen
from textual.widgets import Static

from creature_tui.errors import CreatureError
from creature_tui.ui.connection import ConnectionPanel
from creature_tui.ui.estop import ESTOP_TEXT, ArmedIndicator, Banner
from creature_tui.ui.estop_driver import EstopSender
from creature_tui.ui.help import HelpScreen
from creature_tui.ui.logpane import LogPane
from creature_tui.ui.replaybar import REPLAY_PALETTE, SEEK_SHORT, ReplayBar, faster, slower
from creature_tui.ui.slider import MotorSlider
from creature_tui.ui.sliders import SlidersPanel

if TYPE_CHECKING:
    from creature_tui.session import Session
    from creature_tui.ui.bridge import Bridge
    from creature_tui.ui.view_state import ViewState


class ConsoleActions(App[int]):
    """CreatureApp's actions, kept apart so that app.py stays composition and refreshing."""

    session: Session
    view: ViewState
    bridge: Bridge
    recorder: Any
    watchdog: Any  # a safety.handle.SafetyHandle (tripped, reset()), or None
    estop_sender: EstopSender
    screenshot_dir: Path

    @property
    def main(self) -> Screen[Any]:
        """The console's screen, even while help or the palette is on top of it."""
        return self.screen_stack[0]

    # (title, help, action name): the command palette lists each of these.
    PALETTE = [
        ("ESTOP", "Emergency stop every module now (space)", "estop"),
        ("Arm", "Allow motion once a module is READY (a)", "arm"),
        ("Disarm", "Stop sending motion, hold positions (z)", "disarm"),
        ("Re-arm after ESTOP", "Reset the watchdog, reconnect for a fresh handshake (r)", "rearm"),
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
        # Lock the UI first: the banner shows even before the engine confirms. The space
        # bar's ESTOP usually left already, from the input thread (estop_driver.py).
        self.estop_sender.from_app()
        self.view.estopped = True
        self.view.estop_reason = "operator (console)"
        self.show_safety()

    def action_arm(self) -> None:
        if self.view.estopped:
            self.notify("ESTOP is active: re-arm (r) first", severity="warning")
            return
        self.session.arm("operator (console)")

    def action_disarm(self) -> None:
        self.session.disarm("operator (console)")

    def action_rearm(self) -> None:
        if self.watchdog is not None:
            self.watchdog.reset()  # the operator's re-arm is the explicit answer to a tripped limit
        self.session.rearm()
        self.view.rearmed()
        self.show_safety()

    def show_safety(self) -> None:
        """Banner, ARMED word and slider locks from the view state."""
        view = self.view
        self.main.query_one(ArmedIndicator).armed = view.armed
        banner = self.main.query_one("#estop-banner", Banner)
        tripped = self.watchdog.tripped if self.watchdog is not None else None
        if view.estopped or tripped:
            reason = tripped or view.estop_reason  # the watchdog's reason names itself
            banner.show(f"{ESTOP_TEXT}  ({reason})", "estop")
        else:
            banner.hide()
        alert = self.main.query_one("#alert-banner", Banner)
        if view.alert is not None:
            alert.show(f"SAFETY: {view.alert.text}", view.alert.severity)
        else:
            alert.hide()
        locked = view.estopped or tripped is not None
        self.main.query_one(SlidersPanel).update_locks(view.ready, locked, view.replay)
        title = self.main.query_one("#safety-title", Static)
        if str(title.content) != view.last_notice:
            title.update(view.last_notice, layout=False)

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

    def on_motor_slider_changed(self, event: MotorSlider.Changed) -> None:
        # The session keeps only the latest target; its engine sends the frames.
        module, pin = event.key
        if (module, pin) in self.session.motors:
            event.slider.set_value(self.session.set_target(module, pin, event.value))

    @work(thread=True, exclusive=True, group="port")
    def switch_port(self, module: str, url: str) -> None:
        """Put `module` on another port: a new session with the new port map.

        A session's ports are fixed when it is built, so the old one is stopped (frames
        stop, ports close) and a new one started on the same creature and options.
        """
        old = self.session
        if getattr(old, "replay", False):
            self.call_from_thread(
                self.notify, "a replay has no ports to change", severity="warning"
            )
            return
        ports = {p.module: p.port for p in old.plans} | {module: url}
        old.stop()
        new = type(old)(old.creature, ports, old.options)
        new.subscribe(self.bridge)
        self._carry_listeners(new)
        try:
            new.start(wait_open=False)  # a port that fails keeps retrying and says why in the log
        except CreatureError as err:
            self.call_from_thread(self.notify, str(err), severity="error")
            return
        self.session = new
        self.call_from_thread(self._adopted, f"module {module} now on {url}")

    def _carry_listeners(self, new: Any) -> None:
        """What the command line hung on the old session, hung on the new one before start.

        The safety listeners (watchdog, stale data) are installed afresh, since they hold
        their session; the recording control is subscribed and pointed at the new session.
        """
        if self.watchdog is not None:
            from creature_tui.safety.handle import install_safety

            self.watchdog = install_safety(new)
        if self.recorder is not None and hasattr(self.recorder, "on_event"):
            new.subscribe(self.recorder)
            if hasattr(self.recorder, "session"):
                self.recorder.session = new

    def _adopted(self, note: str) -> None:
        # A new session starts disarmed, with its motors at their defaults.
        self.view.armed = self.session.armed
        for slider in self.main.query_one(SlidersPanel).sliders():
            if slider.spec.key in self.session.motors:
                slider.set_value(self.session.target(*slider.spec.key))
        self.show_safety()
        self.notify(note)

    # ------------------------------------------------------------------ replay
    # Only reachable in a replay (CreatureApp.check_action): `session` is a ReplaySession.
    def action_replay_toggle(self) -> None:
        self.session.toggle_pause()  # type: ignore[attr-defined]
        self.show_replay()

    def action_replay_seek(self, seconds: float) -> None:
        replay: Any = self.session
        replay.seek(replay.position + seconds)
        self.show_replay()

    def action_replay_back(self) -> None:
        self.action_replay_seek(-SEEK_SHORT)

    def action_replay_forward(self) -> None:
        self.action_replay_seek(SEEK_SHORT)

    def action_replay_start(self) -> None:
        self.session.seek(0.0)  # type: ignore[attr-defined]
        self.show_replay()

    def _replay_speed(self, speed: float) -> None:
        self.session.set_speed(speed)  # type: ignore[attr-defined]
        self.show_replay()

    def action_replay_slower(self) -> None:
        self._replay_speed(slower(self.session.speed))  # type: ignore[attr-defined]

    def action_replay_faster(self) -> None:
        self._replay_speed(faster(self.session.speed))  # type: ignore[attr-defined]

    def action_replay_realtime(self) -> None:
        self._replay_speed(1.0)

    def action_replay_fastest(self) -> None:
        self._replay_speed(0.0)

    def show_replay(self) -> None:
        """Redraw the replay bar from the replay (a live session has none: nothing to do)."""
        if self.view.replay:
            self.main.query_one(ReplayBar).show(self.session)  # type: ignore[arg-type]

    # ------------------------------------------------------------------ the rest
    def action_toggle_follow(self) -> None:
        pane = self.main.query_one(LogPane)
        pane.set_follow(not pane.follow)

    def action_help(self) -> None:
        if not isinstance(self.screen, HelpScreen):
            self.push_screen(HelpScreen(replay=self.view.replay))

    def action_toggle_recording(self) -> None:
        """Start or stop the lead's recorder (a RecordingControl: `toggle()`, `active`)."""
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
        self.notify(f"recording to {path}" if on else "recording stopped")
        self.main.query_one("#safety-title", Static).update("● REC" if on else "", layout=False)

    def action_screenshot(self, filename: str | None = None, path: str | None = None) -> None:
        """Save an SVG of the screen (by default into `screenshot_dir`) and say where."""
        path = self.save_screenshot(filename, path or str(self.screenshot_dir))
        self.notify(f"screenshot saved: {path}")

    async def action_quit(self) -> None:
        """Stop frames and close the ports, then leave."""
        self.session.stop()
        self.exit(0)
