"""One module as the engine drives it: its link, its port (when open), its retries."""

from __future__ import annotations

from dataclasses import dataclass

from creature_tui.protocol import limits
from creature_tui.session.link import ModuleLink
from creature_tui.transport.port import Port


@dataclass(slots=True)
class ModulePort:
    """The engine's state for one module."""

    link: ModuleLink
    port: Port | None = None
    partial: bytes = b""  # the start of a line the last chunk did not finish
    retry_at: float = 0.0
    attempts: int = 0
    wanted: bool = True  # the operator wants it connected
    serial: str | None = None  # USB serial number seen at the first open, to find it again
    held: bool = False  # frames are held back: the port has not taken the last ones

    @property
    def module(self) -> str:
        return self.link.plan.module

    @property
    def backed_up(self) -> bool:
        return self.port is not None and self.port.backed_up

    def attach(self, port: Port) -> None:
        self.port = port
        self.partial = b""
        self.attempts = 0
        self.held = False
        self.serial = self.serial or port.serial_number

    def close(self) -> None:
        if self.port is not None:
            self.port.close()
        self.port, self.held = None, False

    def lines(self, data: bytes, kinds: tuple[bytes, ...]) -> list[bytes]:
        """The complete lines `data` finishes that start with one of `kinds`; an over-long
        partial line is dropped (the session reports it, the engine only needs a few kinds)."""
        buf = self.partial + data
        head, sep, self.partial = buf.rpartition(b"\n")
        if not sep:
            head, self.partial = b"", buf
        if len(self.partial) > limits.BOARD_LINE_MAX_BYTES:
            self.partial = b""
        return [line for line in head.split(b"\n") if line.startswith(kinds)]

    def schedule_retry(self, now: float, backoff: tuple[float, ...]) -> None:
        self.retry_at = now + backoff[min(self.attempts, len(backoff) - 1)]
        self.attempts += 1
