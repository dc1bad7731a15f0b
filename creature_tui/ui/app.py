"""The console app: theming, the wiring to one event source (the bridge and its timers) and
the ESTOP every screen shares. The screens own every other key (ui/console.py, ui/show.py,
ui/replay_screen.py)."""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

from textual.app import App, SystemCommand
from textual.binding import BindingType
from textual.screen import Screen

from creature_tui.config.model import Safety
from creature_tui.ui.bridge import Bridge
from creature_tui.ui.console import OPERATOR, ConsoleScreen
from creature_tui.ui.estop import ESTOP_BINDINGS
from creature_tui.ui.monitor import MonitorScreen
from creature_tui.ui.replay_screen import ReplayScreen
from creature_tui.ui.show import ShowScreen
from creature_tui.ui.themes import DEFAULT_THEME, Settings, load_themes, resolve_theme_name
from creature_tui.ui.view_state import ViewState
from creature_tui.ui.workshop import Workbench

if TYPE_CHECKING:
    from creature_tui.config.model import Creature
    from creature_tui.record.replay import ReplaySession
    from creature_tui.session.api import EventSource, SessionLike

# One timer drains the bridge (logs, control events), a second, half a period later,
# redraws telemetry when due: each is a callback and a frame of its own, so a key waits
# for one at most. At rest the console stays near idle (issue 17's figure 9: <= 2 %).
LOG_HZ = 5
ARMED_S = 0.2  # telemetry redraw period while armed (motion to follow)
REST_S = 3.0  # ...and while disarmed (BSENSE comes once a second)


class CreatureApp(App[int], inherit_bindings=False):
    """The console over a live `session` or a `replay` (one of them). It never starts either:
    `run_console` does (and stops it)."""

    TITLE = "creature-tui"
    # Below 160 columns the log goes under the motors, full width: log lines are long.
    HORIZONTAL_BREAKPOINTS = [(0, "-narrow"), (160, "-wide")]
    # Every other key is a screen's: a key that a screen lacks is simply not bound there.
    BINDINGS: ClassVar[list[BindingType]] = [*ESTOP_BINDINGS]

    def __init__(
        self,
        session: SessionLike | None = None,
        *,
        replay: ReplaySession | None = None,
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
        show: bool = False,
    ) -> None:
        super().__init__()
        # The palette's key is the screens' (show mode has none), not Textual's app-wide one.
        self._bindings.key_to_bindings.pop(self.COMMAND_PALETTE_BINDING, None)
        source: EventSource | None = session if session is not None else replay
        if source is None or (session is not None and replay is not None):
            raise TypeError("CreatureApp takes a live session or a replay")
        self.session, self.replay, self.source = session, replay, source
        self.creature = creature if creature is not None else source.creature
        self.recorder = recorder
        self.watchdog = watchdog  # a safety.handle.SafetyHandle: re-arm resets its latch
        if clock is None:  # a replay's ages and log times are on the recorded clock
            clock = replay.now if replay is not None else time.monotonic
        if t0 is None:
            t0 = replay.t0 if replay is not None else clock()
        self.clock = clock
        self.live = live
        self.log_level = {} if log_level is None else {"min_level": log_level}
        if bridge is None:  # run_console passes one it subscribed before the start
            bridge = Bridge(t0=t0)  # log times count from here
            source.subscribe(bridge)
        self.bridge = bridge
        if demo is None:  # the simulated board: the console can power-cycle it
            demo = session is not None and all(p.port.startswith("sim://") for p in session.plans)
        self.demo = demo
        self.view = ViewState(armed=source.armed, replay=replay is not None)
        self.safety = self.creature.safety if self.creature is not None else Safety()
        self.workbench = None  # the workshop: a live session's, with a creature, only
        if session is not None and self.creature is not None:
            self.workbench = Workbench(self, session, self.creature, self.action_estop)
        self.start_in_show = show
        self.settings = Settings(settings_dir)
        self._wanted_theme = theme or self.settings.theme or DEFAULT_THEME
        self._preselect_theme()
        self.screenshot_dir = Path.cwd()
        self._link_redraw_due = False  # one redraw queued for any number of link changes
        self._telemetry_due = True
        self._drawn_at = float("-inf")
        self._loop: asyncio.AbstractEventLoop | None = None

    def get_default_screen(self) -> Screen[Any]:
        if self.replay is not None:
            return ReplayScreen(self.replay)
        assert self.session is not None
        return ConsoleScreen(self.session, self.workbench)

    @property
    def main(self) -> MonitorScreen:
        """The console's screen, even while help, the palette or show mode is on top of it."""
        main = self.screen_stack[0]
        assert isinstance(main, MonitorScreen)
        return main

    # ------------------------------------------------------------------ theming
    def _preselect_theme(self) -> None:
        # Before anything mounts: set in on_mount, the theme restyled every widget again.
        for t in load_themes().values():
            self.register_theme(t)
        if resolve_theme_name(self._wanted_theme) in self.available_themes:
            self.theme = resolve_theme_name(self._wanted_theme)

    def get_theme_variable_defaults(self) -> dict[str, str]:
        # Textual's built-in themes lack our variables; these keep the TCSS valid under them.
        return {"estop-background": "#C1121F", "estop-foreground": "#FFFFFF",
                "stale-foreground": "#808080"}  # fmt: skip

    def use_theme(self, name: str) -> None:
        """Select a theme by name; an unknown name falls back to the default, with a notice."""
        name = resolve_theme_name(name)
        if name not in self.available_themes:
            self.notify(f"no theme {name!r}; using {DEFAULT_THEME}", severity="warning")
            name = DEFAULT_THEME
        self.theme = name

    # ------------------------------------------------------------------ the wiring
    def on_mount(self) -> None:
        self.use_theme(self._wanted_theme)  # a no-op unless the name was unknown
        self.settings.save_theme(self.theme)  # --theme is remembered (unchanged: no write)
        self.theme_changed_signal.subscribe(self, lambda t: self.settings.save_theme(t.name))
        self.sub_title = self.creature.name if self.creature else "no creature file"
        if self.workbench is not None:
            self.workbench.start()  # the hold timer, the gamepad
        if self.start_in_show:  # --show: the console opens in show mode
            self.call_next(self.main.run_action, "workshop_show")
        if self.live:
            self._loop = asyncio.get_running_loop()
            self.bridge.on_link = self._wake_on_link
            self.set_interval(1 / LOG_HZ, self.drain)
            self.set_timer(
                0.5 / LOG_HZ, lambda: self.set_interval(1 / LOG_HZ, self.refresh_telemetry)
            )

    def on_unmount(self) -> None:
        if self.workbench is not None:
            self.workbench.close()

    def _ready_to_draw(self) -> bool:
        # A timer can fire while the app is closing and its widgets are going away.
        return self.is_running and bool(self.screen_stack) and self.main.is_mounted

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
        self.refresh_now()

    def drain(self) -> None:
        if not self._ready_to_draw():
            return
        batch = self.bridge.drain()
        self._telemetry_due |= batch.telemetry or bool(batch.events)
        self.main.take(batch)

    def refresh_telemetry(self, force: bool = False) -> None:
        """Redraw from telemetry snapshots when something new came (and ages once a second)."""
        if not self._ready_to_draw():
            return
        main, now = self.main, time.monotonic()
        since = now - self._drawn_at
        if not force and since < (ARMED_S if main.brisk else REST_S) * 0.9:
            return
        if not (force or self._telemetry_due or since >= REST_S * 0.9):
            return
        self._drawn_at, self._telemetry_due = now, False
        main.draw_telemetry(self.clock())

    # ------------------------------------------------------------------ every screen
    def tripped(self) -> str | None:
        return self.watchdog.tripped if self.watchdog is not None else None

    def action_estop(self) -> None:
        # The session's estop() is a pipe write to the engine: it leaves before the redraw.
        if self.session is not None:  # a replay has no board: the banner is the console's
            self.session.estop(OPERATOR)
        main = self.main
        if main.typing and self.screen is main:
            main.set_focus(None)  # out of the text field: the next space is ESTOP too
        self.view.estopped, self.view.estop_reason = True, OPERATOR
        main.show_safety()

    def action_estop_key(self) -> None:
        self.action_estop()  # space: one key of the footer's ESTOP group, ctrl+e the other

    def get_system_commands(self, screen: Screen[Any]) -> Iterator[SystemCommand]:
        # The palette lists what the screen it was opened over offers: show mode, nothing.
        for below in reversed(self.screen_stack):
            if isinstance(below, ShowScreen):
                return
            if isinstance(below, MonitorScreen):
                yield from super().get_system_commands(screen)
                yield SystemCommand("ESTOP", "Emergency stop every module now (space, or "
                                    "ctrl+e in a text field)", self.action_estop)  # fmt: skip
                yield from below.palette()
                return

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
        self.source.stop()
        self.exit(0)
