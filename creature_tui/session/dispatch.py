"""Handing events to listeners: the one mechanism the live session and a replay share."""

from __future__ import annotations

import time

from creature_tui.session.events import Event, Listener, SessionError


class Dispatcher:
    """Listeners, in subscription order, and `emit` to reach them all.

    A listener's exception becomes a SessionError for the others; none is swallowed.
    """

    def __init__(self, first: Listener) -> None:
        self._listeners: list[Listener] = [first]

    def subscribe(self, listener: Listener) -> None:
        """Add a listener; every event from now on reaches it."""
        self._listeners.append(listener)

    def emit(self, event: Event) -> None:
        """Hand an event to every listener; a listener's exception becomes a SessionError."""
        for listener in self._listeners:
            try:
                listener.on_event(event)
            except Exception as err:
                if isinstance(event, SessionError):
                    continue
                self.emit(
                    SessionError(None, time.monotonic(), f"listener failed: {err}", repr(err))
                )
