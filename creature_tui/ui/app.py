"""The console app: composes the panels and wires them to one session through the bridge."""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from textual import events
from textual.app import ComposeResult, SystemCommand
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.driver import Driver
from textual.screen import Screen
from textual.widgets import Footer, Input

from creature_tui.config.model import Safety
from creature_tui.ui.bridge import Bridge
from creature_tui.ui.connection import ConnectionPanel
from creature_tui.ui.dashboard import Dashboard, ModuleDashboard
from creature_tui.ui.estop import Banner, SafetyBar
from creature_tui.ui.estop_driver import EstopSender, estop_first
from creature_tui.ui.logpane import LogPane
from creature_tui.ui.replaybar import INERT_IN_REPLAY, REPLAY_BINDINGS, ReplayBar, split_at_seek
from creature_tui.ui.show import SHOW_ALLOWED
from creature_tui.ui.sliders import SlidersPanel, motor_specs
from creature_tui.ui.stats import StatsTable
from creature_tui.ui.themes import DEFAULT_THEME, Settings, load_themes, resolve_theme_name
from creature_tui.ui.view_state import ViewState
from creature_tui.ui.workshop import WORKSHOP_BINDINGS, WorkshopActions

if TYPE_CHECKING:
    from creature_tui.config.model import Creature
    from creature_tui.session import Session

LOG_HZ = 10  # log pane and control events
TABLE_HZ = 4  # telemetry and graphs
STATS_EVERY = 4  # telemetry refreshes per STATS table refresh (boards report every 20 s)

CSS = """
#main { height: 1fr; }
#left { width: 1fr; }
#left > Dashboard { height: 1fr; }
SlidersPanel { width: 50; }
#bottom { height: 12; }
#bottom > LogPane { width: 1fr; }
#bottom > StatsTable { width: 46; }
.-narrow SlidersPanel { width: 38; }
.-narrow #bottom { height: 8; }
.-narrow SafetyBar { height: 1; }
.-narrow SafetyBar Button { height: 1; border: none; min-width: 8; }
.-narrow ArmedIndicator { height: 1; border: none; }
.-narrow ConnectionPanel ModuleTable { max-height: 3; }
.-narrow #bottom > StatsTable { width: 30; }
"""


@contextlib.contextmanager
def console_process(app: CreatureApp) -> Iterator[None]:
    """What the console's own process sets up while `app` runs (nothing, today)."""
    yield


class CreatureApp(WorkshopActions):
    """The console. It never starts the session; `run_console` does (and stops it)."""

    TITLE = "creature-tui"
    CSS = CSS
    HORIZONTAL_BREAKPOINTS = [(0, "-narrow"), (110, "-wide")]
    BINDINGS = [
        Binding("space", "estop", "ESTOP", priority=True),
        Binding("a", "arm", "Arm"),
        Binding("z", "disarm", "Disarm"),
        Binding("r", "rearm", "Re-arm"),
        Binding("c", "connect", "Connect"),
        Binding("x", "disconnect", "Disconnect"),
        Binding("b", "flush", "Flush"),
        Binding("p", "toggle_follow", "Follow"),
        *WORKSHOP_BINDINGS,  # poses 1-9, stop, capture, show mode (ui/workshop.py)
        *REPLAY_BINDINGS,  # active and shown only in a replay (check_action)
        Binding("slash", "focus_filter", "Filter", show=False),
        Binding("question_mark,f1", "help", "Help"),
        Binding("ctrl+r", "toggle_recording", "Record", show=False),
        Binding("ctrl+s", "screenshot", "Screenshot", show=False),
        Binding("ctrl+q", "quit", "Quit", priority=True),
    ]

    def __init__(
        self,
        session: Session,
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
    ) -> None:
        # Before App.__init__, which asks get_driver_class() for the ESTOP-first driver.
        self.estop_sender = EstopSender(lambda: self.session)
        super().__init__()
        self.session = session
        self.creature = creature if creature is not None else session.creature
        self.recorder = recorder
        self.watchdog = watchdog  # a safety.handle.SafetyHandle: re-arm resets its latch
        self.replay = bool(getattr(session, "replay", False))
        recorded: Any = session  # a ReplaySession, when self.replay
        if clock is None:  # a replay's ages and log times are on the recorded clock
            clock = recorded.now if self.replay else time.monotonic
        if t0 is None:
            t0 = recorded.t0 if self.replay else clock()
        self.clock = clock
        self.live = live
        if bridge is None:  # run_console passes one it subscribed before the start
            bridge = Bridge(t0=t0)  # log times count from here
            session.subscribe(bridge)
        self.bridge = bridge
        self.view = ViewState(armed=session.armed, replay=self.replay)
        self.safety = self.creature.safety if self.creature is not None else Safety()
        self.settings = Settings(settings_dir)
        self._wanted_theme = theme or self.settings.theme or DEFAULT_THEME
        self._preselect_theme()
        self.screenshot_dir = Path.cwd()
        self._refreshes = 0
        self._link_redraw_due = False  # one redraw queued for any number of link changes
        self._loop: asyncio.AbstractEventLoop | None = None

    def _preselect_theme(self) -> None:
        # Before anything mounts: set in on_mount, the theme restyled every widget again.
        for t in load_themes().values():
            self.register_theme(t)
        if resolve_theme_name(self._wanted_theme) in self.available_themes:
            self.theme = resolve_theme_name(self._wanted_theme)

    # ------------------------------------------------------------------ composition
    def compose(self) -> ComposeResult:
        yield SafetyBar(id="safety")
        yield Banner(id="estop-banner")
        yield Banner(id="alert-banner")
        with Horizontal(id="main"):
            with Vertical(id="left"):
                yield ConnectionPanel(self.ports(), id="connection")
                yield Dashboard(self.session.modules, self.safety, id="dashboard")
                if (workshop := self.workshop_panel()) is not None:
                    yield workshop
            yield SlidersPanel(motor_specs(self.creature), id="sliders")
        if self.replay:
            yield ReplayBar(id="replay-bar")
        with Horizontal(id="bottom"):
            yield LogPane(id="logpane")
            yield StatsTable(id="stats")
        yield Footer()

    def get_theme_variable_defaults(self) -> dict[str, str]:
        # Textual's built-in themes lack our variables; these keep the TCSS valid under them.
        return {"estop-background": "#C1121F", "estop-foreground": "#FFFFFF",
                "stale-foreground": "#808080"}  # fmt: skip

    def on_mount(self) -> None:
        self.use_theme(self._wanted_theme)  # a no-op unless the name was unknown
        self.settings.save_theme(self.theme)  # --theme is remembered (unchanged: no write)
        self.theme_changed_signal.subscribe(self, lambda t: self.settings.save_theme(t.name))
        self.sub_title = self.creature.name if self.creature else "no creature file"
        self.view.last_notice = self.sub_title
        if self.replay:
            self.view.last_notice = self._replay_title()
        for module in self.session.modules:
            self.view.states[module] = self.session.telemetry.snapshot(module).state
        self.refresh_now()
        self.show_safety()
        self.workshop_mount()  # the creature's control keys; --show opens show mode
        if self.live:
            self._loop = asyncio.get_running_loop()
            self.bridge.on_link = self._wake_on_link
            self.set_interval(1 / LOG_HZ, self.drain)
            self.set_interval(1 / TABLE_HZ, self.refresh_telemetry)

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

    def ports(self) -> dict[str, str]:
        return {p.module: p.port for p in self.session.plans}

    # ------------------------------------------------------------------ refreshing
    def refresh_now(self) -> None:
        """Drain the bridge and redraw everything once (tests and snapshots call this)."""
        self.drain()
        self.refresh_telemetry(with_stats=True)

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
        self.refresh_telemetry()

    def drain(self) -> None:
        if not self._ready_to_draw():
            return
        batch = self.bridge.drain()
        logs, events = batch.logs, batch.events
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

    def _replay_title(self) -> str:
        return f"REPLAY  {getattr(self.session, 'path', '')}"

    def _forget_before_seek(self) -> None:
        """A backward seek replays from the start: drop what the console kept from before it."""
        self.view = ViewState(replay=True, last_notice=self._replay_title())
        self.main.query_one(LogPane).clear()
        for dash in self.main.query(ModuleDashboard):
            # Rows stay once seen (a missing one turns stale); these are pre-seek readings.
            dash.rows, dash.graphs = {}, {}
            dash.refresh(layout=True)
        stats = self.main.query_one(StatsTable)
        stats.clear()
        stats._shown.clear()  # its cell cache: without this it would update the removed rows

    def refresh_telemetry(self, with_stats: bool = False) -> None:
        """Redraw from telemetry snapshots; the STATS table only every STATS_EVERY calls."""
        if not self._ready_to_draw():
            return
        now = self.clock()
        dashboard, stats = self.main.query_one(Dashboard), self.main.query_one(StatsTable)
        snaps = [self.session.telemetry.snapshot(m) for m in self.session.modules]
        self.main.query_one(ConnectionPanel).show(snaps, self.ports())
        sliders = self.main.query_one(SlidersPanel)
        self._refreshes += 1
        for snap in snaps:
            dashboard.show(snap, now, self.view.stale.get(snap.module, ()))
            if with_stats or self._refreshes % STATS_EVERY == 1:
                stats.show(snap)
            if snap.motors or snap.dynamixels:
                sliders.show_sensed(snap)
        stale = sorted(m for m, kinds in self.view.stale.items() if "STATS" in kinds)
        stats.mark_stale(stale)
        self.workshop_refresh()

    def get_driver_class(self) -> type[Driver]:
        return estop_first(super().get_driver_class(), self.estop_sender)

    async def on_event(self, event: events.Event) -> None:
        # ESTOP must win over whatever has focus. A priority binding is not enough:
        # Textual drops even those for keys a focused Input consumes (it types spaces),
        # so the space bar is taken here, before any screen or widget sees it.
        if isinstance(event, events.Key) and event.key == "space" and not event.is_forwarded:
            event.stop()
            event.prevent_default()
            self.action_estop()
            return
        await super().on_event(event)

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
        if self.show_mode and action not in SHOW_ALLOWED:
            return False  # show mode: everything but poses, animations and ESTOP is inert
        if action.startswith(("replay_", "workshop_")):
            return self.replay == action.startswith("replay_")  # no motion in a replay
        return not (self.replay and action in INERT_IN_REPLAY)

    def action_focus_filter(self) -> None:
        self.main.query_one("#log-filter", Input).focus()

    def on_connection_panel_port_chosen(self, event: ConnectionPanel.PortChosen) -> None:
        self.switch_port(event.module, event.url)
