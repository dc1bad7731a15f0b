"""Exact open/close events on the pty slave through Linux inotify (None where unavailable)."""

from __future__ import annotations

import ctypes
import os
import struct

_IN_OPEN = 0x20
_IN_CLOSE = 0x08 | 0x10  # IN_CLOSE_WRITE | IN_CLOSE_NOWRITE
_EVENT = struct.Struct("iIII")  # wd, mask, cookie, len (a name follows; none for a file)


class OpenWatch:
    """Reports, in order, every open (True) and close (False) of one file by any process.

    POLLHUP on the master only shows whether someone has the slave open *now*: a client
    that closes and at once reopens (a reconnect) never shows it. inotify sees both.
    """

    def __init__(self, fd: int) -> None:
        self.fd = fd

    @classmethod
    def create(cls, path: str) -> OpenWatch | None:
        """A watch on `path`, or None if this system has no inotify."""
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            fd = libc.inotify_init1(os.O_NONBLOCK | os.O_CLOEXEC)
        except (OSError, AttributeError):
            return None
        if fd < 0:
            return None
        if libc.inotify_add_watch(fd, os.fsencode(path), _IN_OPEN | _IN_CLOSE) < 0:
            os.close(fd)
            return None
        return cls(fd)

    def read(self) -> list[bool]:
        """Events since the last read: True for an open, False for a close."""
        out: list[bool] = []
        while True:
            try:
                data = os.read(self.fd, 4096)
            except BlockingIOError:
                return out
            offset = 0
            while offset + _EVENT.size <= len(data):
                _, mask, _, name_len = _EVENT.unpack_from(data, offset)
                offset += _EVENT.size + name_len
                if mask & _IN_OPEN:
                    out.append(True)
                if mask & _IN_CLOSE:
                    out.append(False)

    def close(self) -> None:
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1
