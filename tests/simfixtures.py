"""Shared helpers for the simulator's tests: a chunked port reader and wait-until loops."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator

import pytest
import serial

from creature_tui.protocol import Decoder, frame
from creature_tui.protocol.messages import Decoded, Log, Ready
from creature_tui.sim import PtyBoardServer, SimOptions

TIMEOUT_S = 15.0  # a deadline: loops end as soon as they can (the machine is shared, noisy)
FAST_INIT_S = 0.05  # first INIT this soon after an open, unless a test asks for the firmware's 1 s
CONFIG = frame("CONFIG\tSERVO 0 1000 2000\tSERVO 1 800 1800\tDYNAMIXEL 5 1000 3000 100")


def wait_until(condition: Callable[[], object], timeout: float = TIMEOUT_S) -> None:
    """Poll `condition` until it is true; fail the test after `timeout` seconds."""
    end = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > end:
            raise AssertionError(f"timed out after {timeout} s waiting for {condition}")
        time.sleep(0.005)


class PortReader:
    """Reads a port in chunks (never readline) and decodes what the board sent."""

    def __init__(self, port: serial.Serial, server: PtyBoardServer | None = None) -> None:
        self.port = port
        self.server = server
        self.raw = bytearray()
        self.messages: list[Decoded] = []
        self._decoder = Decoder(max_line_bytes=1 << 20)

    def pump(self) -> None:
        data = self.port.read(self.port.in_waiting or 1)
        self.raw += data
        self.messages += self._decoder.feed(data)

    def wait_for(
        self, condition: Callable[[list[Decoded]], object], timeout: float = TIMEOUT_S
    ) -> list[Decoded]:
        end = time.monotonic() + timeout
        while not condition(self.messages):
            if time.monotonic() > end:
                raise AssertionError(f"timed out; got {self.messages[-8:]!r}")
            self.pump()
        return self.messages

    def wait_log(self, text: str, timeout: float = TIMEOUT_S) -> Log:
        self.wait_for(lambda ms: any(isinstance(m, Log) and text in m.message for m in ms), timeout)
        return next(m for m in self.messages if isinstance(m, Log) and text in m.message)

    def of(self, kind: type) -> list:
        return [m for m in self.messages if isinstance(m, kind)]

    def count(self, kind: type) -> int:
        return len(self.of(kind))

    def drain(self, seconds: float) -> None:
        """Read for a fixed time (only to show that something does NOT arrive)."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.pump()


def open_port(path: str) -> serial.Serial:
    return serial.Serial(path, timeout=0.05)


def handshake(reader: PortReader, config: bytes = CONFIG) -> None:
    reader.wait_for(lambda ms: ms)
    reader.port.write(b"\x07" + config)
    reader.wait_for(lambda ms: any(isinstance(m, Ready) for m in ms))


@pytest.fixture
def make_server() -> Iterator[Callable[..., PtyBoardServer]]:
    servers: list[PtyBoardServer] = []

    def make(use_inotify: bool = True, **options: object) -> PtyBoardServer:
        options.setdefault("init_delay", FAST_INIT_S)  # init_delay=None: the firmware's delay
        opts = SimOptions(**options)  # type: ignore[arg-type]
        server = PtyBoardServer(opts, use_inotify=use_inotify).start()
        servers.append(server)
        return server

    yield make
    for server in servers:
        server.stop()
        assert not server.running


@pytest.fixture
def connect(make_server: Callable[..., PtyBoardServer]) -> Iterator[Callable[..., PortReader]]:
    ports: list[serial.Serial] = []

    def make(**options: object) -> PortReader:
        server = make_server(**options)
        port = open_port(server.path)
        ports.append(port)
        return PortReader(port, server)

    yield make
    for port in ports:
        port.close()
