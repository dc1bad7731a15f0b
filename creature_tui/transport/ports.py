"""Opening ports by path or pyserial URL, finding boards, and turning failures into one-liners."""

from __future__ import annotations

import contextlib
import errno
import grp
import os
import socket
import stat
import urllib.parse
from dataclasses import dataclass

import serial
from serial.tools import list_ports

import creature_tui.transport  # noqa: F401  (registers sim://)
from creature_tui.errors import (
    PortBusyError,
    PortNotFoundError,
    PortPermissionError,
    TransportError,
)

RASPBERRY_PI_VID = 0x2E8A


@dataclass(frozen=True, slots=True)
class PortInfo:
    """A serial port the system lists."""

    device: str
    description: str
    vid: int | None
    pid: int | None
    serial_number: str | None

    @property
    def is_board(self) -> bool:
        return self.vid == RASPBERRY_PI_VID


def list_serial_ports() -> list[PortInfo]:
    """Every serial port the system lists, boards first."""
    found = [
        PortInfo(p.device, p.description or "", p.vid, p.pid, p.serial_number)
        for p in list_ports.comports()
    ]
    return sorted(found, key=lambda p: (not p.is_board, p.device))


def find_board() -> str:
    """The only port with the Raspberry Pi USB vendor id.

    Raises PortNotFoundError when there is none, TransportError listing them when several.
    """
    ports = list_serial_ports()
    boards = [p for p in ports if p.is_board]
    if len(boards) == 1:
        return boards[0].device
    if not boards:
        listed = ", ".join(p.device for p in ports) or "none"
        raise PortNotFoundError(
            f"no creature board found (no port with USB vendor id 2e8a); ports: {listed}"
        )
    listed = ", ".join(f"{p.device} ({p.serial_number or p.description})" for p in boards)
    raise TransportError(f"several boards found, name one: {listed}")


def serial_number_of(device: str) -> str | None:
    """The USB serial number of a listed device, to prefer the same board on reconnect."""
    real = os.path.realpath(device)
    for p in list_serial_ports():
        if os.path.realpath(p.device) == real:
            return p.serial_number
    return None


def device_with_serial(serial_number: str) -> str | None:
    """The device path that now carries this USB serial number, if it is plugged in."""
    for p in list_serial_ports():
        if p.serial_number == serial_number:
            return p.device
    return None


def _group_hint(path: str) -> str:
    try:
        gid = os.stat(path).st_gid
        mode = os.stat(path).st_mode
        name = grp.getgrgid(gid).gr_name
    except (OSError, KeyError):
        return "join the group that owns it (usually dialout)"
    if mode & stat.S_IRGRP:
        return f"join the '{name}' group (sudo usermod -aG {name} $USER, then log in again)"
    return f"it is owned by group '{name}' but not group-readable; ask an administrator"


def open_port(url: str, *, exclusive: bool = True) -> serial.SerialBase:
    """Open a device path or pyserial URL for chunked, non-blocking reads.

    Raises PortNotFoundError (listing the ports that exist), PortPermissionError (naming
    the group to join), PortBusyError, or TransportError for anything else.
    """
    is_url = "://" in url
    if is_url:
        _check_network_url(url)
    try:
        if is_url:
            port = serial.serial_for_url(url, timeout=0, write_timeout=0.5, do_not_open=True)
        else:
            port = serial.Serial(timeout=0, write_timeout=0.5, exclusive=exclusive)
            port.port = url
        port.open()
    except (serial.SerialException, OSError, ValueError, KeyError) as err:
        raise _explain(url, err) from err
    _no_delay(port)
    return port


def _check_network_url(url: str) -> None:
    """Host and TCP port of a socket:// or rfc2217:// URL, checked in our words.

    pyserial's own message for a bad port is a format-string accident
    (`'debug|info|warning|error'`), so the URL is checked before it is handed over.
    Raises TransportError naming the URL and what is wrong with it.
    """
    scheme = url.partition("://")[0]
    if scheme.lower() not in ("socket", "rfc2217"):
        return
    form = f"{scheme}://HOST:PORT, PORT a TCP port 1-65535"
    netloc = urllib.parse.urlsplit(url).netloc
    _host, sep, port = netloc.rpartition(":")
    if not sep or "]" in port:  # no colon, or only an IPv6 address's own colons
        raise TransportError(f"{url}: no TCP port given (expected {form})")
    if not port.isdigit() or not 1 <= int(port) <= 65535:
        raise TransportError(f"{url}: TCP port {port!r} is not a number 1-65535 (expected {form})")


def _no_delay(port: serial.SerialBase) -> None:
    # pyserial's socket:// leaves Nagle on (rfc2217:// turns it off): a 50 Hz POS line
    # would wait for the previous segment's ACK. Best effort; the attribute is private.
    sock = getattr(port, "_socket", None)
    if isinstance(sock, socket.socket) and sock.family in (socket.AF_INET, socket.AF_INET6):
        with contextlib.suppress(OSError):
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)


def _explain(url: str, err: Exception) -> TransportError:
    code = getattr(err, "errno", None)
    text = str(err)
    if isinstance(err, KeyError) or isinstance(err.__context__, KeyError):
        # pyserial looks options up in a table and lets the KeyError out as it is
        scheme = url.partition("://")[0]
        return TransportError(f"{url}: an option after '?' (or its value) is not one "
                              f"{scheme}:// takes (pyserial's URL handlers list them)")  # fmt: skip
    if code in (errno.ENOENT, errno.ENODEV, errno.ENXIO) or "No such file" in text:
        listed = ", ".join(p.device for p in list_serial_ports()) or "none"
        return PortNotFoundError(f"{url}: no such port (ports here: {listed})")
    if code in (errno.EACCES, errno.EPERM) or "Permission denied" in text:
        return PortPermissionError(f"{url}: permission denied: {_group_hint(url)}")
    if code in (errno.EBUSY, errno.EAGAIN) or "exclusively" in text or "busy" in text.lower():
        return PortBusyError(f"{url}: port busy: another program has it open")
    if code == errno.ENOTTY or "Inappropriate ioctl" in text:
        return TransportError(f"{url}: not a serial port")
    if "Connection refused" in text:
        return TransportError(f"{url}: connection refused: nothing is listening there")
    # pyserial repeats the port in its own words; keep only what went wrong
    for prefix in (f"Could not open port {url}: ", f"could not open port {url}: "):
        text = text.replace(prefix, "")
    return TransportError(f"{url}: {' '.join(text.split())}")
