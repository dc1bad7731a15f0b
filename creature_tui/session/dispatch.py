"""Handing events to listeners: the one mechanism the live session and a replay share."""

from __future__ import annotations

import time

from creature_tui.session.events import Event, LineIO, Listener, SessionError

Route = tuple[Listener, ...]


class _ReceivedLines:
    """The routes key of the listeners that need LineIO events of received lines built."""


def takes(listener: object, kind: type) -> bool:
    """Whether `listener` takes events of type `kind`: its `accepts` (None or absent: all)
    holds `kind` or one of its base classes."""
    accepts = getattr(listener, "accepts", None)
    return accepts is None or any(base in accepts for base in kind.__mro__)


class Dispatcher:
    """Listeners, in subscription order, and `emit` to reach those that take an event.

    A listener may say which event types it takes in an `accepts` attribute (a frozenset
    of types, None for all; a listener without one takes all). At 20,000 lines a second
    most events are lines and LOG messages that most listeners ignore: asking each of them
    cost more than the work of the few that keep something. The listeners for each event
    type are found once and kept; `subscribe` and `reroute` forget them.

    A listener whose `accepts` holds LineIO but only wants the lines the host *sent* sets
    `received_lines = False`; `wants_received_lines()` tells a session whether any listener
    needs received lines as events (the session counts them in any case).

    A listener's exception becomes a SessionError for the others; none is swallowed.
    """

    def __init__(self, first: Listener) -> None:
        self._listeners: list[Listener] = [first]
        self._routes: dict[type, Route] = {}

    def subscribe(self, listener: Listener) -> None:
        """Add a listener; every event it takes from now on reaches it."""
        self._listeners.append(listener)
        self.reroute()

    def reroute(self) -> None:
        """Find each event type's listeners afresh: call it after a listener's `accepts`
        changed (safe from any thread: an event being routed meanwhile uses the old routes)."""
        self._routes = {}

    def listeners_for(self, kind: type) -> Route:
        """The listeners an event of type `kind` reaches, in subscription order."""
        routes = self._routes  # first: what a reroute meanwhile makes stale is built for the old
        route = routes.get(kind)
        if route is None:
            route = routes[kind] = tuple(x for x in list(self._listeners) if takes(x, kind))
        return route

    def wants(self, kind: type) -> bool:
        """Whether any listener takes events of type `kind` (a session skips building them)."""
        return bool(self.listeners_for(kind))

    def wants_received_lines(self) -> bool:
        """Whether any listener needs a LineIO event for each line the host received."""
        routes = self._routes
        route = routes.get(_ReceivedLines)
        if route is None:
            route = routes[_ReceivedLines] = tuple(
                x for x in self.listeners_for(LineIO) if getattr(x, "received_lines", True)
            )
        return bool(route)

    def emit(self, event: Event) -> None:
        """Hand an event to the listeners that take it; an exception becomes a SessionError."""
        route = self._routes.get(type(event))
        if route is None:
            route = self.listeners_for(type(event))
        for listener in route:
            try:
                listener.on_event(event)
            except Exception as err:
                if isinstance(event, SessionError):
                    continue
                self.emit(
                    SessionError(None, time.monotonic(), f"listener failed: {err}", repr(err))
                )
