"""The positions the host commanded, read back from the POS lines a recording kept."""

from __future__ import annotations

import threading

from creature_tui.errors import RemoteProtocolError
from creature_tui.protocol import Pos, parse_host_line


class Commanded:
    """The latest value sent to each (module, wire pin), from the host's own lines.

    The lines go through the protocol's host decoder, the same check the board makes, so
    a line the board would have refused commands nothing here either. Thread-safe: the
    replay thread feeds it while the console reads it.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._latest: dict[tuple[str, str], int] = {}

    def sent(self, module: str, raw: bytes) -> dict[str, int]:
        """Take one host -> board line; returns the positions it commanded ({} if none)."""
        if not raw.startswith(b"POS\t"):  # a bell, CONFIG or PING: cheap to tell apart
            return {}
        try:
            message = parse_host_line(raw)
        except RemoteProtocolError:
            return {}
        if not isinstance(message, Pos):
            return {}
        positions = dict(message.positions)
        with self._lock:
            for pin, value in positions.items():
                self._latest[(module, pin)] = value
        return positions

    def get(self, module: str, wire_pin: str) -> int | None:
        """The latest value sent to this pin, or None when none was (yet)."""
        with self._lock:
            return self._latest.get((module, wire_pin))

    def snapshot(self) -> dict[tuple[str, str], int]:
        """Every pin's latest commanded value, keyed (module, wire pin)."""
        with self._lock:
            return dict(self._latest)

    def clear(self) -> None:
        with self._lock:
            self._latest.clear()
