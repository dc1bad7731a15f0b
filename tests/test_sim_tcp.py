"""The simulator behind a TCP port (`creature-sim --listen`), reached with pyserial's socket://."""

from __future__ import annotations

import signal
import socket
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import serial
from simfixtures import PortReader, handshake, wait_until
from test_sim_cli import reap, run_sim

from creature_tui.config import demo_creature_path, load_creature
from creature_tui.protocol import LinkState, frame
from creature_tui.protocol.messages import Init, Pong, Ready
from creature_tui.session import Event, LinkStateChanged, Session, SessionOptions
from creature_tui.sim import BoardState, SimOptions, TcpBoardServer
from creature_tui.sim.cli import main
from creature_tui.sim.tcp_server import BUSY_MESSAGE, parse_listen

pytestmark = pytest.mark.usefixtures("no_leaks")

Serve = Callable[..., TcpBoardServer]


@pytest.fixture
def serve() -> Iterator[Serve]:
    servers: list[TcpBoardServer] = []

    def make(**options: object) -> TcpBoardServer:
        server = TcpBoardServer(SimOptions(**options)).start()  # type: ignore[arg-type]
        servers.append(server)
        return server

    yield make
    for server in servers:
        server.stop()
        assert not server.running


def open_url(url: str) -> serial.Serial:
    return serial.serial_for_url(url, timeout=0.05)


def test_a_client_gets_init_and_the_handshake_reaches_ready(serve: Serve) -> None:
    server = serve(init_period=0.1)
    assert server.url == f"socket://127.0.0.1:{server.port}" and server.port > 0
    with open_url(server.url) as port:
        reader = PortReader(port)
        reader.wait_for(lambda ms: ms.count(Init(4)) >= 2)  # INIT repeats until CONFIG
        handshake(reader)
        port.write(b"\x07" + frame("PING\t42"))
        reader.wait_for(lambda ms: any(isinstance(m, Pong) for m in ms))
        assert server.board.state is BoardState.READY
        assert server.board.received_lines()[0].startswith(b"CONFIG")


def test_closing_the_connection_closes_the_board_and_a_new_one_boots_it_again(
    serve: Serve,
) -> None:
    server = serve(init_delay=0.05)  # the first INIT's second is tested in test_sim_firmware
    with open_url(server.url) as port:
        handshake(PortReader(port))
    wait_until(lambda: not server.client_connected)
    assert server.board.state is BoardState.CLOSED
    with open_url(server.url) as port:
        reader = PortReader(port)
        reader.wait_for(lambda ms: Init(4) in ms)  # a fresh boot: INIT, not READY
        assert not any(isinstance(m, Ready) for m in reader.messages)
    assert server.connections == 2


def test_a_second_client_is_told_the_board_is_taken(serve: Serve) -> None:
    server = serve()
    with open_url(server.url) as first:
        PortReader(first).wait_for(lambda ms: ms)
        with socket.create_connection(("127.0.0.1", server.port), timeout=5) as second:
            got = b""
            while chunk := second.recv(4096):
                got += chunk
        assert got == BUSY_MESSAGE
        assert server.refused == 1
        # the first client is untouched
        handshake(PortReader(first))


def test_the_board_hanging_up_closes_the_connection(serve: Serve) -> None:
    server = serve()
    with socket.create_connection(("127.0.0.1", server.port), timeout=5) as conn:
        conn.recv(4096)  # INIT
        server.board.inject("hangup")
        end = time.monotonic() + 5
        while conn.recv(4096):  # whatever was on its way, then the close
            assert time.monotonic() < end
    wait_until(lambda: not server.client_connected)


def test_timing_log_stamps_host_lines(serve: Serve, tmp_path: Path) -> None:
    log = tmp_path / "timing.tsv"
    server = serve(timing_log=str(log))
    with open_url(server.url) as port:
        handshake(PortReader(port))
    server.stop()
    kinds = [line.split("\t")[1] for line in log.read_text().splitlines()]
    assert kinds == ["BELL", "CONFIG"]


@pytest.mark.parametrize("mode", ["thread", "process"])
def test_a_session_reaches_ready_and_moves_a_motor_over_the_url(serve: Serve, mode: str) -> None:
    server = serve(init_period=0.2)
    states: list[LinkState] = []
    session = Session(load_creature(demo_creature_path()), {"A": server.url},
                      SessionOptions(mode=mode))  # fmt: skip
    session.subscribe(Listener(states))
    session.start()
    try:
        wait_until(lambda: LinkState.READY in states, timeout=10)
        session.arm("test")
        wait_until(lambda: any(line.startswith(b"POS") for line in server.board.received_lines()))
    finally:
        session.stop()


@pytest.mark.parametrize(
    ("text", "address"),
    [("0", ("127.0.0.1", 0)), ("7000", ("127.0.0.1", 7000)),
     ("0.0.0.0:7000", ("0.0.0.0", 7000)), ("[::1]:7000", ("::1", 7000))],
)  # fmt: skip
def test_listen_addresses(text: str, address: tuple[str, int]) -> None:
    assert parse_listen(text) == address


@pytest.mark.parametrize("text", ["", "abc", "host:", "99999"])
def test_a_bad_listen_address_exits_2(text: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--listen", text]) == 2
    assert "--listen" in capsys.readouterr().err


def test_an_address_in_use_is_one_line_and_exit_1(
    serve: Serve, capsys: pytest.CaptureFixture[str]
) -> None:
    server = serve()
    assert main(["--listen", str(server.port)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"127.0.0.1:{server.port}" in err and "in use" in err


def test_cli_prints_the_url_first_and_exits_0_on_sigterm() -> None:
    proc = run_sim("--listen", "0", "--init-period", "0.2")
    try:
        assert proc.stdout is not None
        url = proc.stdout.readline().strip()
        assert url.startswith("socket://127.0.0.1:")
        with open_url(url) as port:
            PortReader(port).wait_for(lambda ms: ms.count(Init(4)) >= 2)
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=10) == 0
    finally:
        reap(proc)


class Listener:
    def __init__(self, states: list[LinkState]) -> None:
        self.states = states

    def on_event(self, event: Event) -> None:
        if isinstance(event, LinkStateChanged):
            self.states.append(event.state)
