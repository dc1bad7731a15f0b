"""`sim://` through serial.serial_for_url: a port the session cannot tell from a device."""

from __future__ import annotations

import select
import threading
import time

import pytest
import serial
from simfixtures import CONFIG, PortReader, handshake, wait_until

import creature_tui.transport  # noqa: F401  (registers the sim:// scheme)
from creature_tui.protocol import frame
from creature_tui.protocol.messages import Init, Pong, Ready
from creature_tui.sim import BoardState
from creature_tui.transport.protocol_sim import Serial as SimSerial

pytestmark = pytest.mark.usefixtures("no_leaks")


def test_sim_url_is_a_real_posix_port() -> None:
    port = serial.serial_for_url("sim://?seed=1&init-period=0.2", timeout=0.05)
    try:
        assert isinstance(port, SimSerial) and port.is_open
        assert port.port == "sim://?seed=1&init-period=0.2"
        readable, _, _ = select.select([port.fileno()], [], [], 5.0)
        assert readable
        wait_until(lambda: port.in_waiting > 0)
        reader = PortReader(port)
        handshake(reader)
        port.write(frame("PING\t1"))
        reader.wait_for(lambda ms: any(isinstance(m, Pong) for m in ms))
        assert port.sim_board.state is BoardState.READY
        assert port.sim_board.stats()["S_PARSE"] == 2
    finally:
        port.close()
    assert port._sim_server is None


def test_options_reach_the_board() -> None:
    with serial.serial_for_url("sim://?board-version=3&seed=9", timeout=0.05) as port:
        reader = PortReader(port)
        reader.wait_for(lambda ms: Init(3) in ms)
        assert port.sim_board.options.seed == 9


def test_close_stops_the_server_and_frees_the_pty() -> None:
    port = serial.serial_for_url("sim://", timeout=0.05)
    server = port.sim_server
    port.close()
    assert not server.running
    port.close()  # twice is harmless, as for any port
    with pytest.raises(serial.SerialException):
        port.sim_board  # noqa: B018


def test_unknown_option_is_a_clear_value_error() -> None:
    with pytest.raises(ValueError, match="unknown sim:// option 'colour'"):
        serial.serial_for_url("sim://?colour=red")
    with pytest.raises(ValueError, match="stats-period"):
        serial.serial_for_url("sim://?stats-period=soon")


def test_do_not_open_then_open() -> None:
    port = serial.serial_for_url("sim://?seed=2", timeout=0.05, do_not_open=True)
    assert not port.is_open
    port.open()
    try:
        PortReader(port).wait_for(lambda ms: Init(4) in ms)
    finally:
        port.close()


def test_cancel_read_unblocks_a_reader() -> None:
    port = serial.serial_for_url("sim://?init-period=100&init-delay=0&bsense-period=100",
                                 timeout=None)  # fmt: skip
    try:
        PortReader(port).wait_log("sent init request")  # the last line for 100 s
        done = threading.Event()

        def read_forever() -> None:
            port.read(1)  # nothing more arrives for 100 s
            done.set()

        thread = threading.Thread(target=read_forever)
        thread.start()
        time.sleep(0.05)
        port.cancel_read()
        thread.join(5.0)
        assert done.is_set()
    finally:
        port.close()


def test_session_style_reconnect_gets_a_fresh_handshake() -> None:
    with serial.serial_for_url("sim://?init-period=0.2", timeout=0.05) as port:
        handshake(PortReader(port), CONFIG)
        server = port.sim_server
        port.close()
        assert not server.running  # closing a sim:// port ends that board
    with serial.serial_for_url("sim://?init-period=0.2", timeout=0.05) as port:
        PortReader(port).wait_for(lambda ms: Init(4) in ms)


def test_power_cycle_through_the_sim_port() -> None:
    with serial.serial_for_url("sim://?init-delay=0.05", timeout=0.05) as port:
        reader = PortReader(port)
        handshake(reader)
        port.write(frame("ESTOP\t1"))
        reader.wait_log("emergency stop complete")
        assert port.sim_board.state is BoardState.ESTOP
        port.sim_board.power_cycle()  # as the console's "Power-cycle the simulated board"
        after = PortReader(port)
        after.wait_for(lambda ms: Init(4) in ms)
        port.write(b"\x07" + CONFIG)
        after.wait_for(lambda ms: Ready() in ms)
        assert port.sim_board.state is BoardState.READY
