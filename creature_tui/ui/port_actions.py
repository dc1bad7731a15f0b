"""Putting a module on another port: a new session on the new port map, listeners carried over."""

from __future__ import annotations

from typing import Any

from textual import work
from textual.app import App

from creature_tui.errors import CreatureError
from creature_tui.session.api import ReplayControls
from creature_tui.ui.sliders import SlidersPanel


class PortActions(App[int]):
    """CreatureApp's port switch (the port dialog's answer), kept apart from the other actions."""

    session: Any
    view: Any
    watchdog: Any
    recorder: Any
    bridge: Any

    def show_safety(self) -> None:
        raise NotImplementedError  # ConsoleActions draws the state line and banners

    @property
    def main(self) -> Any:
        """The console's screen, even while help or the palette is on top of it."""
        return self.screen_stack[0]

    @work(thread=True, exclusive=True, group="port")
    def switch_port(self, module: str, url: str) -> None:
        """Put `module` on another port: a new session with the new port map.

        A session's ports are fixed when it is built, so the old one is stopped (frames
        stop, ports close) and a new one started on the same creature and options.
        """
        old = self.session
        if isinstance(old, ReplayControls):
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
