"""The console app: composes the panels and wires them to one session through the bridge."""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from textual.app import ComposeResult, SystemCommand
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import Screen
from textual.widgets import Input

from creature_tui.config.model import Safety
from creature_tui.session.api import ReplayControls
from creature_tui.session.telemetry import ModuleTelemetry
from creature_tui.ui.board import BoardBlock, stale_kinds
from creature_tui.ui.bridge import Bridge
from creature_tui.ui.connection import ConnectionPanel
from creature_tui.ui.estop import ESTOP_KEY_ALT, Banner, StateLine
from creature_tui.ui.footer import KeyFooter
from creature_tui.ui.health import HealthStrip
from creature_tui.ui.logpane import LogPane
from creature_tui.ui.replaybar import INERT_IN_REPLAY, REPLAY_BINDINGS, ReplayBar, split_at_seek
from creature_tui.ui.show import SHOW_ALLOWED
from creature_tui.ui.sliders import SlidersPanel, motor_specs
from creature_tui.ui.stats import StatsScreen, StatsTable
from creature_tui.ui.themes import DEFAULT_THEME, Settings, load_themes, resolve_theme_name
from creature_tui.ui.view_state import ViewState
from creature_tui.ui.workshop import WORKSHOP_BINDINGS, WorkshopActions

if TYPE_CHECKING:
    from creature_tui.config.model import Creature
    from creature_tui.session.api import SessionLike

# One timer drains the bridge (logs, control events), a second, half a period later,
# redraws telemetry when due: each is a callback and a frame of its own, so a key waits
# for one at most. At rest the console stays near idle (issue 17's figure 9: <= 2 %).
LOG_HZ = 5
ARMED_S = 0.2  # telemetry redraw period while armed (motion to follow)
REST_S = 3.0  # ...and while disarmed (BSENSE comes once a second)
_ESTOP = Binding.Group("ESTOP")

CSS = """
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
.-narrow #main > LogPane { height: 1fr; min-height: 4; border: none; border-top: round $primary; }
"""


class CreatureApp(WorkshopActions):
    """The console. It never starts the session; `run_console` does (and stops it)."""

    TITLE = "creature-tui"
    CSS = CSS
    # Below 160 columns the log goes under the motors, full width: log lines are long.
    HORIZONTAL_BREAKPOINTS = [(0, "-narrow"), (160, "-wide")]
    BINDINGS = [
        # Priority: ESTOP wins over whatever has focus, except that space types in a text field.
        Binding("space", "estop_key", "ESTOP", priority=True, group=_ESTOP),
        Binding(ESTOP_KEY_ALT, "estop", "ESTOP", priority=True, group=_ESTOP, key_display="^e"),
        Binding("a", "arm", "Arm"),
        Binding("z", "disarm", "Disarm"),
        Binding("r", "rearm", "Re-arm"),
        # Clear of the workshop's keys (s stops motion, m captures, 1-9 are poses) and of the
        # letters creature files give their controls (the demo's: h i j k l n o).
        Binding("v", "focus_motors", "Motors"),
        Binding("g", "graphs", "Graphs"),
        Binding("t", "stats", "STATS"),
        Binding("ctrl+o", "ports", "Ports", key_display="^o"),
        Binding("c", "connect", "Connect", show=False),
        Binding("x", "disconnect", "Disconnect", show=False),
        Binding("b", "flush", "Flush", show=False),
        Binding("p", "toggle_follow", "Follow"),
        *WORKSHOP_BINDINGS,  # poses 1-9, stop, capture, show mode (ui/workshop.py)
        *REPLAY_BINDINGS,  # active and shown only in a replay (check_action)
        Binding("slash", "focus_filter", "Filter", show=False),
        Binding("escape", "leave_field", "Leave the field", show=False),
        Binding("question_mark,f1", "help", "Help"),
        Binding("ctrl+r", "toggle_recording", "Record", show=False),
        Binding("ctrl+s", "screenshot", "Screenshot", show=False),
        Binding("ctrl+q", "quit", "Quit", priority=True),
    ]

    def __init__(
        self,
        session: SessionLike,
        *,
        creature: Creature | None = None,
        theme: str | None = None,
        recorder: Any = None,
        watchdog: Any = None,
        settings_dir: Path | None = None,
        clock: Callable[[], float] | None = None,
        live: bool = True,
        t0: float | None = None,
        bridge: Bridge | None = None,
        demo: bool | None = None,
        log_level: int | None = None,
    ) -> None:
        super().__init__()
        self.session = session
        self.creature = creature if creature is not None else session.creature
        self.recorder = recorder
        self.watchdog = watchdog  # a safety.handle.SafetyHandle: re-arm resets its latch
        recorded = session if isinstance(session, ReplayControls) else None
        self.replay = recorded is not None
        if clock is None:  # a replay's ages and log times are on the recorded clock
            clock = recorded.now if recorded is not None else time.monotonic
        if t0 is None:
            t0 = recorded.t0 if recorded is not None else clock()
        self.clock = clock
        self.live = live
        self._log_level = {} if log_level is None else {"min_level": log_level}
        if bridge is None:  # run_console passes one it subscribed before the start
            bridge = Bridge(t0=t0)  # log times count from here
            session.subscribe(bridge)
        self.bridge = bridge
        if demo is None:  # the simulated board: the console can power-cycle it
            demo = not self.replay and all(p.startswith("sim://") for p in self.ports().values())
        self.demo = demo
        self.view = ViewState(armed=session.armed, replay=self.replay)
        self.safety = self.creature.safety if self.creature is not None else Safety()
        self.settings = Settings(settings_dir)
        self._wanted_theme = theme or self.settings.theme or DEFAULT_THEME
        self._preselect_theme()
        self.screenshot_dir = Path.cwd()
        self._link_redraw_due = False  # one redraw queued for any number of link changes
        self._telemetry_due = True
        self._drawn_at = float("-inf")
        self._loop: asyncio.AbstractEventLoop | None = None

    def _preselect_theme(self) -> None:
        # Before anything mounts: set in on_mount, the theme restyled every widget again.
        for t in load_themes().values():
            self.register_theme(t)
        if resolve_theme_name(self._wanted_theme) in self.available_themes:
            self.theme = resolve_theme_name(self._wanted_theme)

    # ------------------------------------------------------------------ composition
    def compose(self) -> ComposeResult:
        yield StateLine(id="safety")
        yield HealthStrip(id="health")
        yield Banner(with_power_cycle=self.demo, id="estop-banner")
        yield Banner(id="alert-banner")
        yield ConnectionPanel(self.ports(), id="connection")
        with Horizontal(id="main"):
            # The left column: motors, then the board; a workshop panel may follow them.
            with Vertical(id="left"):
                yield SlidersPanel(motor_specs(self.creature), self.safety, id="sliders")
                yield BoardBlock(self.session.modules, self.safety, id="board")
                if (workshop := self.workshop_panel()) is not None:
                    yield workshop
                yield StatsTable(id="stats-inline")  # where there is room; else `t`
            yield LogPane(id="logpane", **self._log_level)
        if self.replay:
            yield ReplayBar(id="replay-bar")
        yield KeyFooter()

    def get_theme_variable_defaults(self) -> dict[str, str]:
        # Textual's built-in themes lack our variables; these keep the TCSS valid under them.
        return {"estop-background": "#C1121F", "estop-foreground": "#FFFFFF",
                "stale-foreground": "#808080"}  # fmt: skip

    def on_mount(self) -> None:
        self.use_theme(self._wanted_theme)  # a no-op unless the name was unknown
        self.settings.save_theme(self.theme)  # --theme is remembered (unchanged: no write)
        self.theme_changed_signal.subscribe(self, lambda t: self.settings.save_theme(t.name))
        self.sub_title = self.creature.name if self.creature else "no creature file"
        for button in self.query("StateLine Button, ConnectionPanel Button"):
            button.can_focus = False  # Tab goes to the motors; these have keys
        for module in self.session.modules:
            self.view.states[module] = self.session.telemetry.snapshot(module).state
        self.refresh_now()
        self.workshop_mount()  # the creature's control keys; --show opens show mode
        if self.live:
            self._loop = asyncio.get_running_loop()
            self.bridge.on_link = self._wake_on_link
            self.set_interval(1 / LOG_HZ, self.drain)
            self.set_timer(0.5 / LOG_HZ, self._start_telemetry_timer)

    def on_unmount(self) -> None:
        self.workshop_unmount()

    def use_theme(self, name: str) -> None:
        """Select a theme by name; an unknown name falls back to the default, with a notice."""
        name = resolve_theme_name(name)
        if name not in self.available_themes:
            self.notify(f"no theme {name!r}; using {DEFAULT_THEME}", severity="warning")
            name = DEFAULT_THEME
        self.theme = name

    def _ready_to_draw(self) -> bool:
        # A timer can fire while the app is closing and its widgets are going away.
        return self.is_running and bool(self.screen_stack) and self.main.is_mounted

    # ------------------------------------------------------------------ refreshing
    def refresh_now(self) -> None:
        """Drain the bridge and redraw everything once (tests and snapshots call this)."""
        self.drain()
        self.refresh_telemetry(force=True)

    def _wake_on_link(self) -> None:
        # On the dispatch thread: READY (or a lost link) shows now, not a table tick later.
        if self._link_redraw_due or self._loop is None:
            return
        self._link_redraw_due = True
        with contextlib.suppress(RuntimeError):  # the loop has closed: the app is gone
            self._loop.call_soon_threadsafe(self._redraw_links)

    def _redraw_links(self) -> None:
        self._link_redraw_due = False
        self.drain()
        self.refresh_telemetry(force=True)

    def _start_telemetry_timer(self) -> None:
        self.set_interval(1 / LOG_HZ, self.refresh_telemetry)

    def drain(self) -> None:
        if not self._ready_to_draw():
            return
        batch = self.bridge.drain()
        logs, events = batch.logs, batch.events
        self._telemetry_due |= batch.telemetry or bool(events)
        if self.replay:
            seeked, logs, events = split_at_seek(logs, events)
            if seeked:
                self._forget_before_seek()
            self.show_replay()
        if logs or batch.dropped:
            self.main.query_one(LogPane).add(logs, batch.dropped)
        for event in events:
            self.view.apply(event)
        if batch.events:
            self.show_safety()

    def _forget_before_seek(self) -> None:
        """A backward seek replays from the start: drop what the console kept from before it."""
        self.view = ViewState(replay=True, last_notice=self._replay_title())
        self.main.query_one(LogPane).clear()
        self.main.query_one(BoardBlock).forget()
        for screen in self.screen_stack:  # an open STATS screen: now, not at its next second
            if isinstance(screen, StatsScreen):
                screen.refresh_table()

    def refresh_telemetry(self, force: bool = False) -> None:
        """Redraw from telemetry snapshots when something new came (and ages once a second)."""
        if not self._ready_to_draw():
            return
        now = time.monotonic()
        since = now - self._drawn_at
        # A paused replay streams nothing: what a seek brings is drawn at once, not seconds on.
        brisk = self.view.armed or (self.replay and self.replay_session.paused)
        if not force and since < (ARMED_S if brisk else REST_S) * 0.9:
            return
        if not (force or self._telemetry_due or since >= REST_S * 0.9):
            return
        self._drawn_at, self._telemetry_due = now, False
        self._draw_telemetry(self.clock())

    def _draw_telemetry(self, now: float) -> None:
        snaps = self.snapshots()
        main = self.main
        lost = {s.module: s.lost for s in snaps}
        if lost != self.view.lost:
            self.view.lost = lost
            self.show_safety()
        words = {s.module: self.view.word(s.module, s.lost) for s in snaps}
        main.query_one(ConnectionPanel).show(snaps, self.ports(), words, self.connection_hint())
        main.query_one(HealthStrip).show(snaps, now, self._stale_words(snaps, now))
        board, sliders = main.query_one(BoardBlock), main.query_one(SlidersPanel)
        for snap in snaps:
            flagged = self.view.stale.get(snap.module, ())
            board.show(snap, now, flagged)
            sliders.show(snap, now, flagged)
        self._sync_sliders(sliders)
        self.workshop_refresh()
        inline = main.query_one("#stats-inline", StatsTable)
        if main.has_class("-wide"):  # shown beside the board only where there is room
            stale = sorted(m for m, kinds in self.view.stale.items() if "STATS" in kinds)
            inline.show_all(snaps, stale)

    def _stale_words(self, snaps: list[ModuleTelemetry], now: float) -> list[str]:
        wire = {"BoardSensors": "BSENSE", "MotorSensors": "MSENSE", "DynamixelSensors": "DSENSE"}
        out = set()
        for snap in snaps:
            kinds = stale_kinds(snap, now, self.view.stale.get(snap.module, ()))
            out |= {f"{snap.module}.{wire.get(k, k)}" for k in kinds}
        return sorted(out)

    def _sync_sliders(self, sliders: SlidersPanel) -> None:
        # The sliders show the session's targets: after an ESTOP or a board reset they are
        # back at the defaults (TargetsReset); in a replay, the recorded commanded positions
        # (a value outside the motor's range, none recorded yet, keeps the default).
        for s in sliders.sliders():
            value = self.session.target(*s.spec.key)
            if s.spec.min <= value <= s.spec.max and value != s.value:
                s.set_value(value)

    # ------------------------------------------------------------------ palette
    def get_system_commands(self, screen: Screen[Any]) -> Any:
        if self.show_mode:
            return  # show mode: nothing but ESTOP, poses and animations
        yield from super().get_system_commands(screen)
        yield from self.workshop_commands()
        for title, help_text, action in self.PALETTE:
            if self.check_action(action, ()) is not True:
                continue
            yield SystemCommand(title, help_text, getattr(self, f"action_{action}"))

    def check_action(self, action: str, parameters: tuple[object, ...]) -> bool | None:
        # False hides a binding from the footer and disables it: replay keys only in a replay.
        if action == "estop_key":  # space types in a text field; ctrl+e is ESTOP there
            return not self.typing
        if self.show_mode and action not in SHOW_ALLOWED:
            return False  # show mode: everything but poses, animations and ESTOP is inert
        if action.startswith(("replay_", "workshop_")):
            return self.replay == action.startswith("replay_")  # no motion in a replay
        if action == "power_cycle":
            return self.demo
        return not (self.replay and action in INERT_IN_REPLAY)

    def on_descendant_focus(self) -> None:
        self.show_safety()  # the state line names the ESTOP key that works now

    def on_descendant_blur(self) -> None:
        self.call_after_refresh(self.show_safety)

    def action_leave_field(self) -> None:
        if self.typing:  # out of the text field: space is ESTOP again, keys are keys
            self.screen.set_focus(None)

    def action_focus_filter(self) -> None:
        self.main.query_one("#log-filter", Input).focus()
