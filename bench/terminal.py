"""A program in a real terminal, seen from outside: start it, press keys, watch for words."""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import re
import signal
import struct
import subprocess
import sys
import tempfile
import termios
import threading
import time
from pathlib import Path
from typing import Any

from common import BENCH, ROOT

COLS, ROWS = 140, 45
KEYS = {"probe": b"\x1b[24~", "estop": b" ", "rearm": b"r", "connect": b"c",
        "disconnect": b"x", "quit": b"\x11"}  # fmt: skip
_ESCAPES = re.compile(
    rb"\x1b\[[0-9;?<>=]*[ -/]*[@-~]|\x1b\][^\x07\x1b]*(\x07|\x1b\\)|\x1b[()=>][0-9A-Za-z]?"
)
# The link state READY as the console draws it; not the sliders' "until a module is READY."
READY_ON_SCREEN = re.compile(rb"(?<!is )(?<!no )READY(?![.\w])")


class Terminal:
    """`cmd` on a pty of COLS x ROWS, in its own session; a thread reads what it draws."""

    def __init__(
        self, cmd: list[str], cwd: Path | str = ROOT, watch: re.Pattern[bytes] | None = None
    ) -> None:
        """With `watch`, the time `watch` is first drawn is kept for `wait_for()`."""
        self._tmp = tempfile.TemporaryDirectory(prefix="creature-term-")
        master, slave = os.openpty()
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", ROWS, COLS, 0, 0))
        env = {k: v for k, v in os.environ.items() if k not in ("NO_COLOR", "TEXTUAL_THEME")}
        # A settings folder of its own: the bench never changes the user's remembered theme.
        env |= {"TERM": "xterm-256color", "COLORTERM": "truecolor",
                "XDG_CONFIG_HOME": self._tmp.name}  # fmt: skip
        self.started = time.monotonic()
        self.proc = subprocess.Popen(
            cmd, stdin=slave, stdout=slave, stderr=slave, cwd=cwd, env=env, start_new_session=True
        )
        os.close(slave)
        self.master = master
        self.output_bytes = 0
        self.tail = b""  # the last bytes it drew, for error reports and word searches
        self._pattern = watch
        self._watched = watch.pattern if watch else None
        self._found: float | None = None
        self._seen = threading.Event()
        self._reader = threading.Thread(target=self._drain, name="terminal-output", daemon=True)
        self._reader.start()

    @property
    def pid(self) -> int:
        return self.proc.pid

    def _drain(self) -> None:
        while True:
            try:
                data = os.read(self.master, 1 << 16)
            except OSError:
                return
            if not data:
                return
            now = time.monotonic()
            self.output_bytes += len(data)
            self.tail = (self.tail + data)[-65536:]
            pattern = self._pattern
            if pattern is not None and pattern.search(_ESCAPES.sub(b"", self.tail)):
                self._pattern, self._found = None, now
                self._seen.set()

    def wait_for(self, timeout: float = 30.0) -> float:
        """When (monotonic seconds) the `watch` pattern was first drawn.

        Raises RuntimeError, with what the screen showed, if it is not within `timeout`.
        """
        if not self._seen.wait(timeout) or self._found is None:
            raise RuntimeError(f"{self._watched!r} not on screen; it showed: {self.screen()}")
        return self._found

    def screen(self) -> str:
        words = _ESCAPES.sub(b" ", self.tail).decode(errors="replace").split()
        return " ".join(words[-60:])

    def press(self, key: str) -> int:
        """Type a key; returns the monotonic time (ns) of the write."""
        t = time.monotonic_ns()
        os.write(self.master, KEYS[key])
        return t

    def close(self, timeout: float = 15.0) -> None:
        """Quit it with ctrl+q; end its process group if it does not go in `timeout`."""
        if self.proc.poll() is None:
            with contextlib.suppress(OSError):
                self.press("quit")
        try:
            self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            for sig in (signal.SIGTERM, signal.SIGKILL):
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(self.proc.pid, sig)
                try:
                    self.proc.wait(3.0)
                    break
                except subprocess.TimeoutExpired:
                    continue
        self._reader.join(2.0)
        with contextlib.suppress(OSError):
            os.close(self.master)
        self._tmp.cleanup()


class ConsoleRun(Terminal):
    """bench/console_harness.py (the real console, instrumented) on a pty."""

    def __init__(self, port: str, duration: float, baseline_port: str | None = None) -> None:
        self._files = tempfile.TemporaryDirectory(prefix="creature-console-")
        self.out = Path(self._files.name) / "report.json"
        self.status = Path(self._files.name) / "status"
        self.status.touch()
        cmd = [sys.executable, str(BENCH / "console_harness.py"), "--port", port]
        cmd += ["--duration", str(duration), "--out", str(self.out), "--status", str(self.status)]
        cmd += ["--baseline-port", baseline_port] if baseline_port else []
        super().__init__(cmd, watch=READY_ON_SCREEN)

    def readies(self) -> int:
        return sum(1 for x in self.status.read_text().splitlines() if x.startswith("ready"))

    def wait_ready(self, count: int = 1, timeout: float = 20.0) -> bool:
        """Wait until the session has been READY (and armed) `count` times in all, and the
        console has drawn READY once: keys typed before it runs would wait for its start."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.readies() >= count and self._found is not None:
                return True
            if self.proc.poll() is not None:
                return False
            time.sleep(0.02)
        return False

    def finish(self) -> dict[str, Any]:
        """Quit the console and return its report; RuntimeError if it left none."""
        self.close()
        try:
            return dict(json.loads(self.out.read_text()))
        except (OSError, ValueError) as err:
            raise RuntimeError(
                f"the console left no report ({err}); screen: {self.screen()}"
            ) from err
        finally:
            self._files.cleanup()
