"""The replay's screen: the monitor's panels over a recording, the replay bar and its keys
(pause, seek, speed); nothing that would drive a board is bound here."""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING, ClassVar

from textual.binding import Binding, BindingType
from textual.widget import Widget

from creature_tui.ui.board import BoardBlock
from creature_tui.ui.logpane import LogPane
from creature_tui.ui.monitor import (
    FOLLOW_BINDING,
    LOOK_BINDINGS,
    LOOKING,
    TAIL_BINDINGS,
    MonitorScreen,
)
from creature_tui.ui.replaybar import (
    REPLAY_PALETTE,
    SEEK_LONG,
    SEEK_SHORT,
    ReplayBar,
    faster,
    slower,
    split_at_seek,
)
from creature_tui.ui.stats import StatsScreen
from creature_tui.ui.view_state import ViewState

if TYPE_CHECKING:
    from creature_tui.record.replay import ReplaySession
    from creature_tui.ui.bridge import Drained

# The console's ESTOP (the app's, on every screen) and re-arm stay: the banner is the
# console's own, and nothing reaches a board.
REARM = ("Re-arm after ESTOP", "Clear the console's ESTOP banner (r)", "rearm")


class ReplayScreen(MonitorScreen):
    """A recording played into the same panels; the sliders show what it commanded."""

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("r", "rearm", "Re-arm"),
        *LOOK_BINDINGS,
        FOLLOW_BINDING,
        Binding("k", "replay_toggle", "Pause/play"),
        Binding("left_square_bracket", f"replay_seek({-SEEK_SHORT:g})", "-5 s", key_display="["),
        Binding("right_square_bracket", f"replay_seek({SEEK_SHORT:g})", "+5 s", key_display="]"),
        Binding("left_curly_bracket", f"replay_seek({-SEEK_LONG:g})", "-30 s", show=False),
        Binding("right_curly_bracket", f"replay_seek({SEEK_LONG:g})", "+30 s", show=False),
        Binding("0", "replay_start", "To start", show=False),
        Binding("minus", "replay_slower", "Slower", key_display="-"),
        Binding("plus,equals_sign", "replay_faster", "Faster", key_display="+"),
        Binding("1", "replay_realtime", "Real time", show=False),
        Binding("f", "replay_fastest", "Fastest", show=False),
        *TAIL_BINDINGS,
    ]
    LIVE = False
    HELP_REPLAY = True

    def __init__(self, replay: ReplaySession) -> None:
        super().__init__(replay)
        self.replay = replay

    def bars(self) -> Iterator[Widget]:
        yield ReplayBar(id="replay-bar")

    def name_line(self) -> str:
        return f"{super().name_line()} │ {self.replay_title()}"

    def replay_title(self) -> str:
        return f"REPLAY {self.replay.path}"

    @property
    def brisk(self) -> bool:
        # A paused replay streams nothing: what a seek brings is drawn at once, not seconds on.
        return super().brisk or self.replay.paused

    def take(self, batch: Drained) -> None:
        seeked, logs, events = split_at_seek(batch.logs, batch.events)
        if seeked:
            self._forget_before_seek()
        self.show_replay()
        self.show_batch(logs, events, batch.dropped)

    def _forget_before_seek(self) -> None:
        """A backward seek replays from the start: drop what the console kept from before it."""
        self.console.view = ViewState(replay=True, last_notice=self.replay_title())
        self.query_one(LogPane).clear()
        self.query_one(BoardBlock).forget()
        for screen in self.app.screen_stack:  # an open STATS screen: now, not at its next second
            if isinstance(screen, StatsScreen):
                screen.refresh_table()

    def commands(self) -> Iterator[tuple[str, str, str]]:
        yield REARM
        yield from LOOKING
        yield from REPLAY_PALETTE

    def action_rearm(self) -> None:
        self.console.view.rearmed()
        self.show_safety()

    # ------------------------------------------------------------------ the replay's keys
    def show_replay(self) -> None:
        """Redraw the replay bar from the replay."""
        self.query_one(ReplayBar).show(self.replay)

    def action_replay_toggle(self) -> None:
        self.replay.toggle_pause()
        self.show_replay()

    def action_replay_seek(self, seconds: float) -> None:
        self.replay.seek(self.replay.position + seconds)
        self.show_replay()

    def action_replay_back(self) -> None:
        self.action_replay_seek(-SEEK_SHORT)

    def action_replay_forward(self) -> None:
        self.action_replay_seek(SEEK_SHORT)

    def action_replay_start(self) -> None:
        self.replay.seek(0.0)
        self.show_replay()

    def _speed(self, speed: float) -> None:
        self.replay.set_speed(speed)
        self.show_replay()

    def action_replay_slower(self) -> None:
        self._speed(slower(self.replay.speed))

    def action_replay_faster(self) -> None:
        self._speed(faster(self.replay.speed))

    def action_replay_realtime(self) -> None:
        self._speed(1.0)

    def action_replay_fastest(self) -> None:
        self._speed(0.0)
