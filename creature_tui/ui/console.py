"""The live console's screen: the monitor's panels and every key that drives the board (arm,
re-arm, ports, connect, the workshop), each turned into a session intent."""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING, Any, ClassVar

from textual.binding import Binding, BindingType
from textual.widget import Widget

from creature_tui.errors import CreatureError
from creature_tui.ui.connection import ConnectionPanel, PortScreen
from creature_tui.ui.estop import HALTED_TEXT, POWER_CYCLE
from creature_tui.ui.monitor import (
    FOLLOW_BINDING,
    LOOK_BINDINGS,
    LOOKING,
    TAIL_BINDINGS,
    MonitorScreen,
)
from creature_tui.ui.show import ShowScreen
from creature_tui.ui.slider import MotorSlider
from creature_tui.ui.workshop import POSE_BINDINGS, Workbench

if TYPE_CHECKING:
    from textual.app import SystemCommand

    from creature_tui.session.api import SessionLike

OPERATOR = "operator (console)"

# (title, help, action name): the palette's entries for what only a live console does.
DRIVING = [
    ("Arm", "Allow motion once a module is READY (a)", "arm"),
    ("Disarm", "Stop sending motion, hold positions (z)", "disarm"),
    ("Re-arm after ESTOP", "Once the board is back and READY: reset the watchdog (r)", "rearm"),
    ("Ports", "Put a module on another port or URL (ctrl+o)", "ports"),
    ("Connect", "Open the chosen module's port, or every module's (c)", "connect"),
    ("Disconnect", "Close the chosen module's port, or every module's (x)", "disconnect"),
    ("Flush", "Send the bell: the board drops its partial input line (b)", "flush"),
    ("Toggle recording", "Start or stop recording the session (ctrl+r)", "toggle_recording"),
]


class ConsoleScreen(MonitorScreen):
    """The console over a live session: the only screen where motors move by hand."""

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("a", "arm", "Arm"),
        Binding("z", "disarm", "Disarm"),
        Binding("r", "rearm", "Re-arm"),
        *LOOK_BINDINGS,
        Binding("ctrl+o", "ports", "Ports", key_display="^o"),
        Binding("c", "connect", "Connect", show=False),
        Binding("x", "disconnect", "Disconnect", show=False),
        Binding("b", "flush", "Flush", show=False),
        FOLLOW_BINDING,
        *POSE_BINDINGS,  # poses 1-9 and stop (ui/workshop.py)
        Binding("m", "workshop_capture", "Capture", show=False),
        Binding("ctrl+g", "workshop_show", "Show mode", show=False),
        *TAIL_BINDINGS,
        Binding("ctrl+r", "toggle_recording", "Record", show=False),
    ]

    def __init__(self, session: SessionLike, workbench: Workbench | None) -> None:
        super().__init__(session)
        self.session = session  # one for the whole run: another port is a command to it
        self.workbench = workbench
        if workbench is not None:
            workbench.bind_controls(self)

    def extra_panels(self) -> Iterator[Widget]:
        if self.workbench is not None and (panel := self.workbench.make_panel()) is not None:
            yield panel

    def draw_telemetry(self, now: float) -> None:
        super().draw_telemetry(now)
        if self.workbench is not None:
            self.workbench.refresh()

    def commands(self) -> Iterator[tuple[str, str, str]]:
        yield from DRIVING[:3]
        if self.console.demo:
            yield (POWER_CYCLE, "What unplugging a real board's power does (demo only)",
                   "power_cycle")  # fmt: skip
        yield from LOOKING[:3]
        yield from DRIVING[3:]
        yield from LOOKING[3:]

    def palette(self) -> Iterator[SystemCommand]:
        yield from super().palette()
        if self.workbench is not None:
            yield from self.workbench.commands(self.action_workshop_show)

    # ------------------------------------------------------------------ safety
    def action_arm(self) -> None:
        view = self.console.view
        if view.estopped:
            what = "re-arm (r) first" if view.board_back else "power-cycle the board first"
            self.notify(f"ESTOP is active: {what}", severity="warning")
            return
        self.session.arm(OPERATOR)

    def action_disarm(self) -> None:
        self.session.disarm(OPERATOR)

    def action_rearm(self) -> None:
        """Offered once every halted module is back and READY: clear the stop, stay disarmed."""
        view = self.console.view
        if view.estopped and not view.board_back:
            self.notify(HALTED_TEXT, severity="warning")
            return
        watchdog = self.console.watchdog
        if watchdog is not None:
            watchdog.reset()  # the operator's re-arm is the explicit answer to a tripped limit
        self.session.rearm()
        view.rearmed()
        self.show_safety()

    def action_power_cycle(self) -> None:
        """The demo's simulated board loses power and comes back (the session's method)."""
        self.session.power_cycle_simulated(module=None)
        self.notify("simulated board power-cycled: it handshakes again, disarmed")

    def on_motor_slider_changed(self, event: MotorSlider.Changed) -> None:
        # The session keeps only the latest target; its engine sends the frames. The slider
        # shows it again: a redraw between the move and this message showed the older one.
        module, pin = event.key
        if (module, pin) in self.session.motors:
            self.session.set_target(module, pin, event.value)
            event.slider.set_value(self.session.target(module, pin))

    def action_toggle_recording(self) -> None:
        """Start or stop the recorder (a RecordingControl: `toggle()`, `active`, `path`)."""
        recorder: Any = self.console.recorder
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

    # ------------------------------------------------------------------ links
    def _chosen(self) -> str | None:
        return self.query_one(ConnectionPanel).chosen_module

    def action_connect(self) -> None:
        """Open the chosen module's port (every module's, when the choice is "all")."""
        self.session.connect(self._chosen())

    def action_disconnect(self) -> None:
        self.session.disconnect(self._chosen())

    def action_flush(self) -> None:
        self.session.flush(self._chosen())

    def action_ports(self) -> None:
        def chosen(result: tuple[str, str] | None) -> None:
            if result is not None:  # the same session, the module on another port
                module, url = result
                self.query_one(ConnectionPanel).chosen_module = module
                self.session.set_port(module, url)
                self.notify(f"module {module} now on {url}")

        self.app.push_screen(PortScreen(self.ports(), self._chosen()), chosen)

    # ------------------------------------------------------------------ the workshop
    def action_workshop_pose(self, index: int) -> None:
        if self.workbench is not None:
            self.workbench.pose(index)

    def action_workshop_stop(self) -> None:
        self.session.stop_motion()

    def action_workshop_key(self, key: str) -> None:
        if self.workbench is not None:
            self.workbench.key(key)

    def action_workshop_capture(self) -> None:
        if self.workbench is not None:
            self.workbench.toggle_capture()

    def action_workshop_show(self) -> None:
        if self.workbench is not None:
            self.app.push_screen(ShowScreen(self))
