"""The console's replay keys: pause, seek and speed, on a ReplaySession (only in a replay)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from textual.app import App

from creature_tui.session.api import ReplayControls
from creature_tui.ui.replaybar import SEEK_SHORT, ReplayBar, faster, slower

if TYPE_CHECKING:
    from creature_tui.session.api import SessionLike


class ReplayActions(App[int]):
    """Reachable only in a replay (CreatureApp.check_action): `session` is a ReplaySession."""

    session: SessionLike
    view: Any

    @property
    def replay_session(self) -> ReplayControls:
        """The session as a replay; the replay keys exist only then (check_action)."""
        assert isinstance(self.session, ReplayControls)
        return self.session

    @property
    def main(self) -> Any:
        """The console's screen, even while help or the palette is on top of it."""
        return self.screen_stack[0]

    def action_replay_toggle(self) -> None:
        self.replay_session.toggle_pause()
        self.show_replay()

    def action_replay_seek(self, seconds: float) -> None:
        self.replay_session.seek(self.replay_session.position + seconds)
        self.show_replay()

    def action_replay_back(self) -> None:
        self.action_replay_seek(-SEEK_SHORT)

    def action_replay_forward(self) -> None:
        self.action_replay_seek(SEEK_SHORT)

    def action_replay_start(self) -> None:
        self.replay_session.seek(0.0)
        self.show_replay()

    def _replay_speed(self, speed: float) -> None:
        self.replay_session.set_speed(speed)
        self.show_replay()

    def action_replay_slower(self) -> None:
        self._replay_speed(slower(self.replay_session.speed))

    def action_replay_faster(self) -> None:
        self._replay_speed(faster(self.replay_session.speed))

    def action_replay_realtime(self) -> None:
        self._replay_speed(1.0)

    def action_replay_fastest(self) -> None:
        self._replay_speed(0.0)

    def show_replay(self) -> None:
        """Redraw the replay bar from the replay (a live session has none: nothing to do)."""
        if self.view.replay:
            self.main.query_one(ReplayBar).show(self.replay_session)
