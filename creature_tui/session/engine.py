"""The link engine: owns the ports, reads in chunks, keeps the 50 Hz deadlines, sends ESTOP first.

It runs in one thread of its own (headless, tests) or in a child process (the console), so
a busy UI can never delay a frame. It talks to the session only through connections:
`ctrl` (commands in), `estop` (a priority channel in) and `out` (batches of events out).
"""

from __future__ import annotations

import os
import struct
import time
from multiprocessing.connection import Connection
from multiprocessing.reduction import ForkingPickler
from typing import Any

from creature_tui.errors import LinkLostError
from creature_tui.protocol import BadLine, LinkState, decode_line, limits
from creature_tui.session.events import EstopSent, Level, Notice, SessionError
from creature_tui.session.link import ModuleLink
from creature_tui.session.modport import ModulePort
from creature_tui.session.opener import Opened, PortOpener, close_quietly
from creature_tui.session.plan import EngineOptions, ModulePlan
from creature_tui.session.waiter import EDGE, HUP, READ, WRITE, make_waiter

_HANDSHAKE = (b"INIT", b"READY", b"PONG")
# Event batches the session has not read yet, at most: past it the engine drops batches
# rather than stop its frames (the session counts on it staying on time, not on being read).
EVENTS_MAX = 64 * 1024 * 1024


class Engine:
    """The single-threaded I/O loop for every module of a creature."""

    def __init__(
        self,
        plans: list[ModulePlan],
        options: EngineOptions,
        ctrl: Connection,
        estop: Connection,
        out: Connection,
        own_process: bool = False,
    ) -> None:
        """`own_process`: the engine runs in the main thread of a process of its own, so it
        may take SIGIO (session/waiter.py: a wait that never polls a tty)."""
        self.options = options
        self.outbox: list[Any] = []
        self.modules = {p.module: ModulePort(ModuleLink(p, options)) for p in plans}
        for m in self.modules.values():
            m.link.events = self.outbox  # one ordered stream for every module
        self.ctrl, self.estop_conn, self.out = ctrl, estop, out
        self._ctrl_fd, self._estop_fd = ctrl.fileno(), estop.fileno()
        self.armed = False
        self.running = True
        self._last_flush = 0.0
        self.overruns = 0
        self.frames_skipped = 0  # frames not sent because the port had not taken the last
        self._tick_no = 1  # the frame whose deadline is next: start + _tick_no * period
        # Event batches wait here until the pipe takes them: a slow session never holds a frame.
        self._events = bytearray()
        self.events_dropped = 0
        self._dropped_told = 0
        self._out_fd = out.fileno()
        os.set_blocking(self._out_fd, False)
        self.opener = PortOpener()
        self.waiter = make_waiter(signals=own_process)
        from creature_tui.motion.playback import Player  # here: motion imports session events

        self.player = Player()  # workshop: one pose or animation played into the targets
        self._control = {self._ctrl_fd: READ, self._estop_fd: READ, self.opener.fileno(): READ}

    # ------------------------------------------------------------------ plumbing
    def notice(self, level: Level, text: str, kind: str) -> None:
        """A notice about the engine from whoever runs it (the scheduling it got)."""
        self._emit(Notice(None, time.monotonic(), level, text, kind))

    def _emit(self, item: Any) -> None:
        self.outbox.append(item)

    def _flush(self, now: float, force: bool = False) -> None:
        if self.outbox and (force or now - self._last_flush >= self.options.flush_every):
            batch = list(self.outbox)
            self.outbox.clear()
            self._last_flush = now
            payload = ForkingPickler.dumps(batch)
            if len(self._events) > EVENTS_MAX:
                self.events_dropped += len(batch)  # the session stopped reading: keep running
            else:
                # The framing Connection.recv() reads: a 4-byte big-endian length, the pickle.
                self._events += struct.pack("!i", len(payload)) + payload
        self._send_events()

    def _send_events(self) -> None:
        while self._events:
            try:
                n = os.write(self._out_fd, self._events)
            except BlockingIOError:
                return
            del self._events[:n]
        if self.events_dropped > self._dropped_told:
            lost, self._dropped_told = self.events_dropped - self._dropped_told, self.events_dropped
            text = f"the session fell behind: {lost} events dropped (frames kept on time)"
            self._emit(Notice(None, time.monotonic(), Level.ERROR, text, "events-dropped"))

    def _write(self, m: ModulePort, data: bytes, now: float, first: bool = False) -> bool:
        """Queue `data` for the port without blocking (`first`: ahead of what waits)."""
        if not data or m.port is None:
            return False
        try:
            m.write(data, first)
        except LinkLostError as err:
            self._lose(m, now, str(err))
            return False
        self._emit(("tx", m.module, now, data))
        return True

    def _flush_writes(self, writable: set[int], now: float) -> None:
        for m in self.modules.values():
            if m.fd is not None and m.fd in writable:
                try:
                    m.flush()
                except LinkLostError as err:
                    self._lose(m, now, str(err))
                    continue
                if m.held and not m.backed_up:
                    m.held = False
                    self._port_full(m, now, False)

    def _port_full(self, m: ModulePort, now: float, full: bool) -> None:
        module = m.module
        if full:
            text = f"module {module} is not taking data: frames held back until it does"
        else:
            text = f"module {module} is taking data again"
        level = Level.WARNING if full else Level.INFO
        self._emit(Notice(module, now, level, text, "port-full"))

    # ------------------------------------------------------------------ ports
    def _open_due(self, now: float) -> None:
        """Start opening every wanted port whose retry time has come."""
        for key, m in self.modules.items():
            if m.port is None and m.wanted and now >= m.retry_at and not self.opener.busy(key):
                plan = m.link.plan
                serial_number = m.serial or plan.prefer_serial
                self.opener.start(key, plan.port, serial_number, not m.ever_opened)

    def _opened(self, result: Opened, now: float) -> None:
        m = self.modules[result.key]
        if result.port is None:
            self._emit(("open-failed", result.key, now, result.error, result.kind))
            self._retry(m, now)
        elif not m.wanted or m.port is not None:  # disconnected while it was opening
            close_quietly(result.port)
        else:
            m.attach(result)
            if m.fd is not None:
                self.waiter.forget(m.fd)  # a number reused since: watch it afresh
            self._emit(("opened", result.key, now, result.url))
            self._write(m, m.link.opened(now), now)

    def _retry(self, m: ModulePort, now: float) -> None:
        m.schedule_retry(now, self.options.reconnect_backoff, self.options.reconnect)

    def _close(self, m: ModulePort, now: float, detail: str) -> None:
        if m.fd is not None:
            self.waiter.forget(m.fd)  # before the close: its number may be reused at once
        with self.waiter.quiet():  # no signal cuts short a serial port's drain on close
            m.close()
        m.link.closed(now, detail)

    def _lose(self, m: ModulePort, now: float, detail: str) -> None:
        self._close(m, now, f"link lost: {detail}")
        self._retry(m, now)
        self._set_armed(False, now, f"module {m.module} link lost")

    def _set_armed(self, armed: bool, now: float, reason: str) -> None:
        if not armed:
            self.outbox += self.player.stop(now, reason)  # motion never outlives arming
        if armed != self.armed:
            self.armed = armed
            self._emit(("armed", now, armed, reason))

    # ------------------------------------------------------------------ commands
    def estop_all(self, now: float, reason: str) -> None:
        """ESTOP to every open module, before anything else; disarms."""
        sent = []
        for m in self.modules.values():
            if m.port is None:
                continue
            if self._write(m, m.link.estop(now, reason), now, first=True):
                sent.append(m.module)
        self._set_armed(False, now, "ESTOP")
        self._emit(EstopSent(now, tuple(sent), reason))
        self._flush(now, force=True)

    def _command(self, cmd: tuple[Any, ...], now: float) -> None:
        op = cmd[0]
        if op == "target":
            _, module, pin, value = cmd
            if module in self.modules:
                self.modules[module].link.set_target(pin, value)
        elif op == "arm":
            self._arm(bool(cmd[1]), now, str(cmd[2]))
        elif op == "rearm":
            for m in self._selected(cmd[1]):
                self._close(m, now, "re-arm: reconnecting for a fresh handshake")
                m.wanted, m.retry_at, m.attempts = True, now + self.options.reopen_gap, 0
        elif op == "connect":
            for m in self._selected(cmd[1]):
                m.wanted, m.retry_at, m.attempts = True, now, 0
        elif op == "disconnect":
            for m in self._selected(cmd[1]):
                m.wanted = False
                self._close(m, now, "disconnected by the operator")
            self._set_armed(False, now, "disconnected")
        elif op == "notice":
            self._emit(Notice(cmd[1], now, Level(cmd[2]), str(cmd[3]), str(cmd[4])))
        elif op == "flush":
            for m in self._selected(cmd[1]):
                self._write(m, limits.BELL, now)
        elif op == "motion":  # workshop: start a Playback, or stop the one playing (None)
            self._motion(cmd[1], now)
        elif op == "stop":
            self.running = False

    def _motion(self, playback: Any, now: float) -> None:
        if playback is None:
            self.outbox += self.player.stop(now, "stopped by the operator")
            return
        current = {(k, p): v for k, m in self.modules.items() for p, v in m.link.targets.items()}
        self.outbox += self.player.start(playback, now, current, self.armed)

    def _play(self, now: float) -> None:
        """The playing motion's targets for this frame, clamped by each link's set_target."""
        targets, events = self.player.tick(now)
        for (module, pin), value in targets.items():
            if module in self.modules:
                self.modules[module].link.set_target(pin, value)
        self.outbox += events

    def _arm(self, armed: bool, now: float, reason: str) -> None:
        if armed and not any(m.link.state is LinkState.READY for m in self.modules.values()):
            self._emit(Notice(None, now, Level.WARNING, "cannot arm: no module is READY", "arm"))
            return
        self._set_armed(armed, now, reason)

    def _selected(self, module: str | None) -> list[ModulePort]:
        return [m for k, m in self.modules.items() if module in (None, k)]

    # ------------------------------------------------------------------ reading
    def _read(self, m: ModulePort, now: float) -> None:
        try:
            edge = m.tty and self.waiter.edge_triggered
            data = m.read_buffered() if edge else m.read()
        except LinkLostError as err:
            self._lose(m, now, str(err))
            return
        if not data:
            return
        self._emit(("rx", m.module, now, data))
        # Only the handshake concerns the engine; the session decodes everything else.
        for line in m.handshake_lines(data, _HANDSHAKE):
            msg = decode_line(line)
            if msg is None or isinstance(msg, BadLine):
                continue
            before = m.link.state
            self._write(m, m.link.on_message(msg, now), now)
            if before is LinkState.READY and m.link.state is not LinkState.READY:
                self._set_armed(False, now, f"module {m.module} reset")

    # ------------------------------------------------------------------ the loop
    def run(self) -> None:
        """Serve until told to stop; every exception reaches the session as an event."""
        try:
            self._loop()
        except Exception as err:  # reported, never swallowed
            self._emit(SessionError(None, time.monotonic(), f"engine failed: {err}", repr(err)))
        finally:
            now = time.monotonic()
            try:
                self.waiter.close()  # first: no port signals the engine while the ports close
            finally:
                for m in self.modules.values():
                    self._close(m, now, "session stopped")
                self.opener.close()  # an open under way is waited for and closed again
            self._flush(now, force=True)
            os.set_blocking(self._out_fd, True)
            self._send_events()
            self.out.send(None)  # end of stream

    def _loop(self) -> None:
        period = self.options.frame_period
        start = time.monotonic()
        self._tick_no = 1
        while self.running:
            self._open_due(time.monotonic())
            ready, writable = self._wait(start + self._tick_no * period)
            now = time.monotonic()
            if self._estop_fd in ready:
                self._estop_channel(now)
            # A frame that is due goes out before the input that woke us with it: reading a
            # flood's chunk and its handshake lines would otherwise make it late.
            self._tick_if_due(start, period)
            if self.opener.fileno() in ready:
                for result in self.opener.results():
                    self._opened(result, now)
            if writable:
                self._flush_writes(writable, now)
            if self._ctrl_fd in ready:
                self._drain_commands(now)
            for m in self.modules.values():
                if m.port is not None and (m.fd is None or m.fd in ready or m.pending):
                    self._read(m, now)
            self._tick_if_due(start, period)
            self._flush(time.monotonic())

    def _tick_if_due(self, start: float, period: float) -> None:
        """The frame of the current deadline, if it has come; a late one counts its misses."""
        deadline = start + self._tick_no * period
        now = time.monotonic()
        if now >= deadline:
            self._tick(now)
            missed = int((now - deadline) / period)
            self.overruns += missed
            self._tick_no += 1 + missed

    def _wait(self, deadline: float) -> tuple[set[int], set[int]]:
        """Until the deadline or something to read (or a port that can take what waits):
        the descriptors ready to read (or hung up), and those ready to write."""
        wanted = dict(self._control)
        if self._events:
            wanted[self._out_fd] = WRITE
        polled = pending = False
        for m in self.modules.values():
            if m.fd is not None:
                edge = EDGE if m.tty else 0  # a socket's end of file needs a plain read
                wanted[m.fd] = READ | edge | (WRITE if m.backed_up else 0)
                pending = pending or m.pending
            elif m.port is not None:
                polled = True
        timeout = max(0.0, deadline - time.monotonic())
        if polled:
            timeout = min(timeout, 0.002)
        if pending:
            timeout = 0.0  # bytes are left in a port: read them, do not wait for an edge
        got = self.waiter.wait(wanted, timeout)
        hung = {fd for fd, mask in got.items() if mask & HUP}
        for m in self.modules.values():
            if m.fd in hung:
                m.hung_up = True
        ready = {fd for fd, mask in got.items() if mask & (READ | HUP)}
        return ready, {fd for fd, mask in got.items() if mask & WRITE}

    def _drain_commands(self, now: float) -> None:
        try:
            while self.running and self.ctrl.poll():
                if self.estop_conn.poll():  # ESTOP never waits behind a long queue
                    self._estop_channel(time.monotonic())
                self._command(self.ctrl.recv(), now)
        except (EOFError, OSError):
            self.running = False  # the session is gone: stop frames, close ports

    def _estop_channel(self, now: float) -> None:
        try:
            reason = self.estop_conn.recv()
        except (EOFError, OSError):
            self.running = False
            reason = "session gone"
        self.estop_all(now, str(reason))

    def _tick(self, now: float) -> None:
        epoch = time.time()
        if self.player.playback is not None and self.armed:
            self._play(now)  # before the frames are built: they carry this tick's targets
        for m in self.modules.values():
            if m.port is None:
                continue
            if self.armed and m.backed_up:
                self.frames_skipped += 1  # a stale frame helps no one: the next one is fresh
                if not m.held:
                    m.held = True
                    self._port_full(m, now, True)
            elif self.armed:
                self._write(m, m.link.frame(), now)
            self._write(m, m.link.due(now, epoch), now)
            if self.armed and m.link.lost:
                # A board that answers no PING may not be moving what we send: stop, hold.
                lost_after = self.options.lost_after
                self._set_armed(False, now, f"module {m.module} lost: no PONG for {lost_after:g} s")
