"""Opening ports: paths and URLs, finding the board by USB vendor id, one-line errors."""

from __future__ import annotations

import os
import stat
from collections.abc import Iterator
from typing import Any

import pytest
from serial.tools import list_ports, list_ports_common

from creature_tui.errors import (
    PortBusyError,
    PortNotFoundError,
    PortPermissionError,
    TransportError,
)
from creature_tui.transport import ports
from creature_tui.transport.ports import (
    device_with_serial,
    find_board,
    list_serial_ports,
    open_port,
    serial_number_of,
)


def port(device: str, vid: int | None = None, serial: str | None = None) -> Any:
    info = list_ports_common.ListPortInfo(device, skip_link_detection=True)
    info.vid, info.pid, info.serial_number = vid, 0x000A if vid else None, serial
    info.description = "Pico" if vid else "n/a"
    return info


@pytest.fixture
def listed(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    """The ports `list_ports.comports()` reports; tests fill it."""
    found: list[Any] = []
    monkeypatch.setattr(list_ports, "comports", lambda: list(found))
    return found


@pytest.fixture
def pty_path() -> Iterator[str]:
    """A real pty slave nobody has open (the master stays with the test)."""
    master, slave = os.openpty()
    path = os.ttyname(slave)
    os.close(slave)
    yield path
    os.close(master)


def one_line(err: BaseException) -> str:
    text = str(err)
    assert text and "\n" not in text and "Traceback" not in text
    return text


# ---------------------------------------------------------------- finding the board
def test_find_board_picks_the_only_raspberry_pi_port(listed: list[Any]) -> None:
    listed += [
        port("/dev/ttyS0"),
        port("/dev/ttyACM3", 0x2E8A, "E66"),
        port("/dev/ttyUSB0", 0x0403),
    ]
    assert find_board() == "/dev/ttyACM3"
    assert next(p.device for p in list_serial_ports()) == "/dev/ttyACM3", "boards first"


def test_find_board_with_none_lists_the_ports(listed: list[Any]) -> None:
    listed += [port("/dev/ttyS0"), port("/dev/ttyUSB0", 0x0403)]
    with pytest.raises(PortNotFoundError) as info:
        find_board()
    text = one_line(info.value)
    assert "2e8a" in text and "/dev/ttyS0" in text and "/dev/ttyUSB0" in text


def test_find_board_with_no_ports_at_all(listed: list[Any]) -> None:
    with pytest.raises(PortNotFoundError, match="ports: none"):
        find_board()


def test_find_board_with_several_names_them(listed: list[Any]) -> None:
    listed += [port("/dev/ttyACM0", 0x2E8A, "AAA"), port("/dev/ttyACM1", 0x2E8A, "BBB")]
    with pytest.raises(TransportError) as info:
        find_board()
    text = one_line(info.value)
    assert "several" in text and "AAA" in text and "BBB" in text


def test_serial_numbers_find_a_board_again(listed: list[Any], tmp_path: Any) -> None:
    listed += [port("/dev/ttyACM0", 0x2E8A, "AAA")]
    assert device_with_serial("AAA") == "/dev/ttyACM0" and device_with_serial("ZZZ") is None
    assert serial_number_of("/dev/ttyACM0") == "AAA"
    link = tmp_path / "by-id"
    link.symlink_to("/dev/ttyACM0")  # as udev's /dev/serial/by-id links are
    assert serial_number_of(str(link)) == "AAA"


# ---------------------------------------------------------------- opening
def test_opens_a_pty_and_a_url(pty_path: str) -> None:
    p = open_port(pty_path)
    try:
        assert p.is_open and p.timeout == 0
    finally:
        p.close()
    p = open_port("loop://")
    try:
        p.write(b"x\n")
        assert p.is_open
    finally:
        p.close()


def test_no_such_port_lists_the_ports(listed: list[Any], tmp_path: Any) -> None:
    listed += [port("/dev/ttyACM0", 0x2E8A, "AAA")]
    with pytest.raises(PortNotFoundError) as info:
        open_port(str(tmp_path / "ttyACM9"))
    text = one_line(info.value)
    assert "no such port" in text and "/dev/ttyACM0" in text


def test_a_port_open_elsewhere_is_busy(pty_path: str) -> None:
    first = open_port(pty_path)
    try:
        with pytest.raises(PortBusyError) as info:
            open_port(pty_path)
        assert "busy" in one_line(info.value)
    finally:
        first.close()


def test_a_bad_url_is_a_transport_error() -> None:
    with pytest.raises(TransportError) as info:
        open_port("nosuchscheme://x")
    one_line(info.value)


def _open_as_nobody(path: str) -> str:
    """Open `path` in a forked child that has dropped root; what it raised, as text."""
    if os.geteuid() != 0:  # already unprivileged: open it here
        try:
            open_port(path).close()
        except Exception as err:
            return f"{type(err).__name__}: {err}"
        return "OPENED"
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: never return into pytest
        code = 1
        try:
            os.setgroups([])
            os.setgid(65534)
            os.setuid(65534)
            try:
                open_port(path).close()
                os.write(write_end, b"OPENED")
            except Exception as err:
                os.write(write_end, f"{type(err).__name__}: {err}".encode())
            code = 0
        finally:
            os._exit(code)
    os.close(write_end)
    try:
        chunks = []
        while data := os.read(read_end, 4096):
            chunks.append(data)
    finally:
        os.close(read_end)
        os.waitpid(pid, 0)
    return b"".join(chunks).decode()


@pytest.mark.parametrize(
    ("mode", "words"),
    [(0o660, "join the 'dialout' group"), (0o000, "not group-readable")],
)
def test_permission_denied_names_the_group(pty_path: str, mode: int, words: str) -> None:
    # Root bypasses file permissions, so the open happens in a child that is `nobody`.
    os.chown(pty_path, 0, 20)  # root:dialout, as udev makes /dev/ttyACM*
    os.chmod(pty_path, mode)
    text = _open_as_nobody(pty_path)
    assert text.startswith("PortPermissionError: ") and "\n" not in text
    assert "permission denied" in text and words in text


def test_explain_turns_a_real_permission_error_into_one_line(tmp_path: Any) -> None:
    path = tmp_path / "ttyFAKE"
    path.write_text("")
    os.chmod(path, 0o640)
    err = PermissionError(13, "Permission denied", str(path))  # as open() raises it
    explained = ports._explain(str(path), err)
    assert isinstance(explained, PortPermissionError)
    assert "group" in one_line(explained)
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o640


def test_socket_urls_turn_nagle_off() -> None:
    import socket

    server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    server.bind(("127.0.0.1", 0))
    server.listen(1)
    try:
        p = open_port(f"socket://127.0.0.1:{server.getsockname()[1]}")
        conn, _ = server.accept()
        try:
            sock = p._socket  # type: ignore[attr-defined]
            assert sock.getsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY) == 1
        finally:
            p.close()
            conn.close()
    finally:
        server.close()


def test_refused_sockets_and_non_serial_files_are_one_line() -> None:
    import socket

    probe = socket.socket()
    probe.bind(("127.0.0.1", 0))
    free = probe.getsockname()[1]
    probe.close()  # nothing listens there now
    cases = [(f"socket://127.0.0.1:{free}", "connection refused"), ("/dev/null", "not a serial")]
    for url, words in cases:
        with pytest.raises(TransportError) as info:
            open_port(url)
        text = one_line(info.value)
        assert text.startswith(url + ": ") and words in text and text.count(url) == 1


@pytest.mark.parametrize(
    ("url", "words"),
    [
        ("socket://127.0.0.1:notaport", "TCP port 'notaport' is not a number 1-65535"),
        ("socket://127.0.0.1:99999", "TCP port '99999' is not a number 1-65535"),
        ("socket://127.0.0.1", "no TCP port given"),
        ("rfc2217://pi.local:x", "TCP port 'x' is not a number 1-65535"),
        ("socket://127.0.0.1:7000?logging=loud", "an option after '?' (or its value)"),
        ("loop://?bogus=1", "an option after '?' (or its value) is not one loop:// takes"),
    ],
)
def test_a_bad_network_url_says_what_is_wrong_with_which_port(url: str, words: str) -> None:
    # pyserial's own words for the first were "'debug|info|warning|error'"
    with pytest.raises(TransportError) as info:
        open_port(url)
    text = one_line(info.value)
    assert text.startswith(f"{url}: ") and words in text, text
    assert "debug|info" not in text


def test_the_cli_names_the_bad_tcp_port(capsys: pytest.CaptureFixture[str]) -> None:
    from creature_tui import cli

    url = "socket://127.0.0.1:notaport"
    assert cli.main(["--headless", "--duration", "5", "--no-realtime", url]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        f"creature-tui: {url}: TCP port 'notaport' is not a number 1-65535 "
        "(expected socket://HOST:PORT, PORT a TCP port 1-65535)"
    ]
