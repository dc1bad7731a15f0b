"""The console harness in a real pty, seen from outside: start it, press keys, read its report."""

from __future__ import annotations

import fcntl
import json
import os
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
KEYS = {"probe": b"\x1b[24~", "estop": b" ", "rearm": b"r", "quit": b"\x11"}


class ConsoleRun:
    """bench/console_harness.py on a pty of COLS x ROWS; the output is read and discarded."""

    def __init__(self, port: str, duration: float, baseline_port: str | None = None) -> None:
        self._tmp = tempfile.TemporaryDirectory(prefix="creature-console-")
        self.out = Path(self._tmp.name) / "report.json"
        self.status = Path(self._tmp.name) / "status"
        self.status.touch()
        cmd = [sys.executable, str(BENCH / "console_harness.py"), "--port", port]
        cmd += ["--duration", str(duration), "--out", str(self.out), "--status", str(self.status)]
        cmd += ["--baseline-port", baseline_port] if baseline_port else []
        for name in os.environ.get("BENCH_CONSOLE_EXPERIMENTS", "").split(","):
            cmd += ["--experiment", name] if name else []
        master, slave = os.openpty()
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", ROWS, COLS, 0, 0))
        env = {k: v for k, v in os.environ.items() if k not in ("NO_COLOR", "TEXTUAL_THEME")}
        env |= {"TERM": "xterm-256color", "COLORTERM": "truecolor"}
        self.proc = subprocess.Popen(
            cmd, stdin=slave, stdout=slave, stderr=slave, cwd=ROOT, env=env, start_new_session=True
        )
        os.close(slave)
        self.master = master
        self.output_bytes = 0
        self.tail = b""  # the last bytes the console wrote (for error reports)
        self._reader = threading.Thread(target=self._drain, name="console-output", daemon=True)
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
            self.output_bytes += len(data)
            self.tail = (self.tail + data)[-4000:]

    def press(self, key: str) -> int:
        """Type a key into the console's terminal; returns the monotonic time of the write."""
        t = time.monotonic_ns()
        os.write(self.master, KEYS[key])
        return t

    def ready_times(self) -> list[int]:
        return [int(x.split()[1]) for x in self.status.read_text().splitlines() if x.strip()]

    def wait_ready(self, count: int = 1, timeout: float = 20.0) -> bool:
        """Wait until the session has been READY (and armed) `count` times in all."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if len(self.ready_times()) >= count:
                return True
            if self.proc.poll() is not None:
                return False
            time.sleep(0.02)
        return False

    def finish(self, timeout: float = 20.0) -> dict[str, Any]:
        """Quit the console (ctrl+q) and return its report; raises RuntimeError if it has none."""
        if self.proc.poll() is None:
            self.press("quit")
        try:
            self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self._reader.join(2.0)
        os.close(self.master)
        try:
            return dict(json.loads(self.out.read_text()))
        except (OSError, ValueError) as err:
            text = self.tail.decode(errors="replace")[-1500:]
            raise RuntimeError(
                f"console harness left no report ({err}); screen tail: {text}"
            ) from err
        finally:
            self._tmp.cleanup()
