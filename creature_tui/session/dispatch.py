"""Handing events to listeners: the one mechanism the live session and a replay share."""

from __future__ import annotations

import time

from creature_tui.errors import CreatureError
from creature_tui.session.events import Event, LineIO, Listener, SessionError


def takes(listener: object, kind: type) -> bool:
    """Whether `listener` takes events of type `kind`: its `accepts` (None or absent: all)
    holds it. Read at every event, so a listener may change what it takes at any time."""
    accepts = getattr(listener, "accepts", None)
    return accepts is None or kind in accepts


class Dispatcher:
    """Listeners, in subscription order, and `emit` to reach those that take an event.

    A listener may say which event types it takes in an `accepts` attribute (a frozenset
    of types, None for all). A listener whose `accepts` holds LineIO but only wants the
    lines the host *sent* sets `received_lines = False`, so a session builds no LineIO per
    received line unless someone needs it (a recording). A listener's exception becomes a
    SessionError for the others; none is swallowed.
    """

    def __init__(self, first: Listener) -> None:
        self._listeners: list[Listener] = [first]

    def subscribe(self, listener: Listener) -> None:
        """Add a listener; every event it takes from now on reaches it."""
        self._listeners.append(listener)

    def wants_received_lines(self) -> bool:
        """Whether any listener needs a LineIO event for each line the host received."""
        return any(takes(x, LineIO) and getattr(x, "received_lines", True) for x in self._listeners)

    def emit(self, event: Event) -> None:
        """Hand an event to the listeners that take it; an exception becomes a SessionError."""
        kind = type(event)
        for listener in list(self._listeners):
            if not takes(listener, kind):
                continue
            try:
                listener.on_event(event)
            except Exception as err:
                if isinstance(event, SessionError):
                    continue
                # An error of ours already says what went wrong in a user's words.
                text = str(err) if isinstance(err, CreatureError) else f"listener failed: {err}"
                self.emit(SessionError(None, time.monotonic(), text, repr(err)))
