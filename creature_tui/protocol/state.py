"""The per-module handshake: its states, the events that move it, and its one transition table."""

from __future__ import annotations

import enum


class LinkState(enum.Enum):
    """Where one module's link stands."""

    DISCONNECTED = "disconnected"
    WAITING_INIT = "waiting for INIT"
    CONFIGURING = "configuring"
    READY = "READY"
    ESTOPPED = "ESTOP"  # halted until the board is power-cycled, whatever the port does


class LinkEvent(enum.Enum):
    """What can happen to a link."""

    OPENED = "port opened"
    INIT = "INIT received"  # a supported version; we send CONFIG
    REFUSED = "board refused"  # unknown version, or motors this board cannot drive
    CONFIG_TIMEOUT = "no READY in time"  # CONFIG is resent
    READY = "READY received"
    ESTOP = "ESTOP sent"
    POWER_CYCLED = "board power-cycled"  # it answers again after an ESTOP
    CLOSED = "port closed"


S, E = LinkState, LinkEvent

# (state, event) -> next state. Anything absent is illegal; a few events are ignored in place.
TRANSITIONS: dict[tuple[LinkState, LinkEvent], LinkState] = {
    (S.DISCONNECTED, E.OPENED): S.WAITING_INIT,
    (S.WAITING_INIT, E.INIT): S.CONFIGURING,
    (S.WAITING_INIT, E.REFUSED): S.WAITING_INIT,  # nothing is sent; we keep listening
    # a READY before any CONFIG is stale (left in the port from the last session): ignore it
    (S.WAITING_INIT, E.READY): S.WAITING_INIT,
    (S.CONFIGURING, E.INIT): S.CONFIGURING,  # INIT again: the CONFIG was refused, resend
    (S.CONFIGURING, E.CONFIG_TIMEOUT): S.CONFIGURING,
    (S.CONFIGURING, E.REFUSED): S.WAITING_INIT,
    (S.CONFIGURING, E.READY): S.READY,
    (S.READY, E.INIT): S.CONFIGURING,  # the board reset: handshake again
    (S.READY, E.REFUSED): S.WAITING_INIT,
    (S.READY, E.READY): S.READY,
    (S.WAITING_INIT, E.ESTOP): S.ESTOPPED,
    (S.CONFIGURING, E.ESTOP): S.ESTOPPED,
    (S.READY, E.ESTOP): S.ESTOPPED,
    (S.ESTOPPED, E.ESTOP): S.ESTOPPED,
    # a halted board processes nothing until it is power-cycled; reopening does not clear it
    (S.ESTOPPED, E.INIT): S.ESTOPPED,
    (S.ESTOPPED, E.READY): S.ESTOPPED,
    (S.ESTOPPED, E.OPENED): S.ESTOPPED,
    (S.ESTOPPED, E.CLOSED): S.ESTOPPED,
    (S.ESTOPPED, E.POWER_CYCLED): S.WAITING_INIT,
    (S.WAITING_INIT, E.CLOSED): S.DISCONNECTED,
    (S.CONFIGURING, E.CLOSED): S.DISCONNECTED,
    (S.READY, E.CLOSED): S.DISCONNECTED,
    (S.DISCONNECTED, E.CLOSED): S.DISCONNECTED,
}
