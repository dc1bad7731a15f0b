"""The one exception tree of creature-tui: every error we raise descends from CreatureError."""

from __future__ import annotations


class CreatureError(Exception):
    """Base of every error creature-tui raises on purpose."""


class ProtocolError(CreatureError):
    """Something about the wire protocol went wrong."""


class LocalProtocolError(ProtocolError):
    """We were about to send something the board would mangle or refuse (a bug or bad config)."""


class RemoteProtocolError(ProtocolError):
    """The board sent something we cannot use."""


class ConfigError(CreatureError):
    """A creature file is unreadable or invalid; the message names file, motor and field."""

    def __init__(self, problems: list[str]) -> None:
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


class TransportError(CreatureError):
    """A port could not be opened, or the link to it was lost."""


class PortNotFoundError(TransportError):
    """No such port."""


class PortPermissionError(TransportError):
    """The user may not open the port."""


class PortBusyError(TransportError):
    """Another program has the port open."""


class LinkLostError(TransportError):
    """An open port went away (unplugged, board reset, peer closed)."""


class RecordingError(CreatureError):
    """A recording could not be written or read."""
