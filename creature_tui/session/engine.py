"""The link engine: owns the modules' ports, keeps the 50 Hz deadlines, sends ESTOP first.

It runs in a thread of its own (headless, tests) or in a child process (the console), so a
busy UI can never delay a frame. It hears the session on two connections, `commands` and
`estop` (ESTOP has its own, so it never waits behind a queue of commands), and reports on
`events`, a queue that never blocks it: batches of session events and engine reports.
"""

from __future__ import annotations

import pickle
import select
import selectors
import time
from multiprocessing.connection import Connection
from typing import Any, Protocol

from creature_tui.errors import LinkLostError
from creature_tui.protocol import BadLine, LinkState, decode_line, limits
from creature_tui.session.commands import (
    Arm,
    Command,
    Connect,
    Disconnect,
    Flush,
    OpenFailed,
    Play,
    PlayFile,
    PortOpened,
    PostNotice,
    PowerCycleSimulated,
    Received,
    Sent,
    SetPort,
    SetTarget,
    Stop,
    StopMotion,
    read_play_file,
)
from creature_tui.session.events import ArmedChanged, EstopSent, Level, Notice, SessionError
from creature_tui.session.link import ASKING_AGAIN, ModuleLink
from creature_tui.session.modport import ModulePort
from creature_tui.session.plan import EngineOptions, ModulePlan
from creature_tui.session.player import Player
from creature_tui.transport.opener import Opened, PortOpener

_READ, _WRITE = selectors.EVENT_READ, selectors.EVENT_WRITE
_HANDSHAKE = (b"INIT", b"READY", b"PONG")
_WITH_LOG = (*_HANDSHAKE, b"LOG")
# A halted module reads every LOG line (board times tell of a power cycle); a ready one only
# those that say the board asks for a CONFIG again, and only in a chunk that holds one: a
# search of the chunk costs far less than splitting out every LOG line of a flood.
_ASKING = tuple(text.encode() for text in ASKING_AGAIN)
WAKE_EARLY = 0.002  # a frame wait's last stretch, on a microsecond timer and ESTOP alone (_wait)
POLL_NO_FD = 0.002  # how often a port without a descriptor (loop://) is read
# Batches the session has not taken yet, at most (~20 s): past it the engine drops them
# rather than grow without bound; frames stay on time either way.
BACKLOG_MAX = 2000


class EventSink(Protocol):
    """Where the engine puts its batches: a queue that never blocks on `put`."""

    def put(self, item: Any) -> None: ...

    def qsize(self) -> int: ...


class Engine:
    """The single-threaded I/O loop for every module of a creature."""

    def __init__(
        self,
        plans: list[ModulePlan],
        options: EngineOptions,
        commands: Connection,
        estop: Connection,
        events: EventSink,
    ) -> None:
        self.options = options
        self.outbox: list[Any] = []
        self.modules = {p.module: ModulePort(ModuleLink(p, options)) for p in plans}
        for m in self.modules.values():
            m.link.events = self.outbox  # one ordered stream for every module
        self.commands, self.estop_conn, self.events = commands, estop, events
        self.armed = False
        self.estops = 0  # ESTOPs received on the priority channel
        self.running = True
        self.player = Player()  # a pose or an animation, played into the targets while armed
        self.dropped = 0
        self._last_flush = 0.0
        self.opener = PortOpener()
        self.selector = selectors.DefaultSelector()
        self.selector.register(commands, _READ, "commands")
        self.selector.register(estop, _READ, "estop")
        self.selector.register(self.opener.fileno(), _READ, "opener")

    # ------------------------------------------------------------------ events out
    def notice(self, level: Level, text: str, kind: str, module: str | None = None) -> None:
        self.outbox.append(Notice(module, time.monotonic(), level, text, kind))

    def _flush(self, now: float, force: bool = False) -> None:
        if not self.outbox or not (force or now - self._last_flush >= self.options.flush_every):
            return
        batch, self.outbox[:] = list(self.outbox), []
        self._last_flush = now
        if not force and _backlog(self.events) > BACKLOG_MAX:
            self.dropped += len(batch)  # the session stopped reading: keep the frames going
            return
        if self.dropped:
            text = f"the session fell behind: {self.dropped} events dropped (frames kept on time)"
            batch.append(Notice(None, now, Level.ERROR, text, "events-dropped"))
            self.dropped = 0
        self.events.put(batch)

    # ------------------------------------------------------------------ writing
    def _write(self, m: ModulePort, data: bytes, now: float) -> bool:
        if not data or m.port is None:
            return False
        try:
            m.port.write(data)
        except LinkLostError as err:
            self._lose(m, now, str(err))
            return False
        self.outbox.append(Sent(m.module, now, data))
        self._watch(m)
        return True

    def _watch(self, m: ModulePort) -> None:
        """Wait for the port to take what waits only while something does."""
        if m.port is not None and m.port.fd is not None:
            self.selector.modify(m.port.fd, _READ | (_WRITE if m.backed_up else 0), m)

    def _drained(self, m: ModulePort, now: float) -> None:
        assert m.port is not None
        try:
            m.port.flush()
        except LinkLostError as err:
            self._lose(m, now, str(err))
            return
        self._watch(m)
        if m.held and not m.backed_up:
            m.held = False
            text = f"module {m.module} is taking data again"
            self.notice(Level.INFO, text, "port-full", m.module)

    # ------------------------------------------------------------------ ports
    def _open_due(self, now: float) -> None:
        for key, m in self.modules.items():
            if m.port is None and m.wanted and now >= m.retry_at and not self.opener.busy(key):
                plan = m.link.plan
                self.opener.start(key, plan.port, m.serial or plan.prefer_serial)

    def _opened(self, result: Opened, now: float) -> None:
        m = self.modules[result.key]
        if result.url != m.link.plan.port:  # an open of a port the module has left (set_port)
            if result.port is not None:
                result.port.close()
        elif result.port is None:
            assert result.error is not None
            self.outbox.append(OpenFailed(result.key, now, result.error))
            self._retry(m, now)
        elif not m.wanted or m.port is not None:  # disconnected while it was opening
            result.port.close()
        else:
            m.attach(result.port)
            if result.port.fd is not None:
                self.selector.register(result.port.fd, _READ, m)
            self.outbox.append(PortOpened(result.key, now, result.port.url))
            self._write(m, m.link.opened(now), now)

    def _retry(self, m: ModulePort, now: float) -> None:
        m.schedule_retry(now, self.options.reconnect_backoff)

    def _close(self, m: ModulePort, now: float, detail: str) -> None:
        if m.port is not None and m.port.fd is not None:
            self.selector.unregister(m.port.fd)  # before the close: its number may be reused
        m.close()
        m.link.closed(now, detail)

    def _reopen(self, m: ModulePort, now: float) -> None:
        """Close the port and open it again after `reopen_gap`: long enough for the board to
        see it closed (the firmware looks at the USB connection every 100 ms)."""
        why = m.link.wants_reopen
        self.notice(Level.INFO, f"module {m.module}: {why}", "reopen", m.module)
        self._close(m, now, f"reopened: {why}")
        self._set_armed(False, now, f"module {m.module} reopened")
        m.retry_at, m.attempts = now + self.options.reopen_gap, 0

    def _lose(self, m: ModulePort, now: float, detail: str) -> None:
        self._close(m, now, f"link lost: {detail}")
        self._retry(m, now)
        self._set_armed(False, now, f"module {m.module} link lost")

    def _set_armed(self, armed: bool, now: float, reason: str) -> None:
        if not armed:
            self.outbox += self.player.stop(now, reason)  # ESTOP, disarm, loss, reset stop it
        if armed != self.armed:
            self.armed = armed
            self.outbox.append(ArmedChanged(now, armed, reason))

    # ------------------------------------------------------------------ commands
    def estop_all(self, now: float, reason: str) -> None:
        """ESTOP to every open module, ahead of anything waiting; disarms."""
        self._set_armed(False, now, "ESTOP")
        sent = []
        for m in self.modules.values():
            if m.port is None:
                continue
            try:
                written = m.port.write_first(m.link.estop(now, reason))
            except LinkLostError as err:
                self._lose(m, now, str(err))
                continue
            self.outbox.append(Sent(m.module, now, written))
            self._watch(m)
            sent.append(m.module)
        self.outbox.append(EstopSent(now, tuple(sent), reason))
        self._flush(now, force=True)

    def _command(self, cmd: Command, now: float) -> None:
        if isinstance(cmd, SetTarget):
            if cmd.module in self.modules:
                self.modules[cmd.module].link.set_target(cmd.wire_pin, cmd.value)
        elif isinstance(cmd, Arm):
            if cmd.armed and cmd.estops < self.estops:
                text = "cannot arm: an ESTOP came after the arm was asked"
                self.notice(Level.WARNING, text, "arm")
            else:
                self._arm(cmd.armed, now, cmd.reason)
        elif isinstance(cmd, Connect):
            for m in self._selected(cmd.module):
                m.wanted, m.retry_at, m.attempts = True, now, 0
        elif isinstance(cmd, Disconnect):
            for m in self._selected(cmd.module):
                m.wanted = False
                self._close(m, now, "disconnected by the operator")
            self._set_armed(False, now, "disconnected")
        elif isinstance(cmd, SetPort):
            self._set_port(cmd.module, cmd.url, now)
        elif isinstance(cmd, Flush):
            for m in self._selected(cmd.module):
                self._write(m, limits.BELL, now)
        elif isinstance(cmd, PowerCycleSimulated):
            self._power_cycle(cmd.module, now)
        elif isinstance(cmd, PostNotice):
            self.outbox.append(Notice(cmd.module, now, cmd.level, cmd.text, cmd.kind))
        elif isinstance(cmd, PlayFile):
            try:
                play = read_play_file(cmd.path)
            except (OSError, pickle.UnpicklingError, EOFError) as err:
                self.notice(Level.ERROR, f"cannot play: {err}", "motion")
                return
            self._command(play, now)
        elif isinstance(cmd, Play):
            current = {
                (k, p): v for k, m in self.modules.items() for p, v in m.link.targets.items()
            }
            self.outbox += self.player.start(cmd.playback, now, current, self.armed)
        elif isinstance(cmd, StopMotion):
            self.outbox += self.player.stop(now, "stopped by the operator")
        elif isinstance(cmd, Stop):
            self.running = False

    def _set_port(self, module: str, url: str, now: float) -> None:
        """Another port for `module`: disarm (frames stop), close the old port, forget the
        board seen there, and open the new one at once; the handshake starts again there."""
        m = self.modules.get(module)
        if m is None:
            return
        old = m.link.plan.port
        text = f"module {module}: now on {url} (was {old}); disarmed, connecting there"
        self.notice(Level.INFO, text, "port-changed", module)
        self._set_armed(False, now, f"module {module} moved to another port")
        self._close(m, now, f"moved to {url}")
        m.link.moved(url)
        m.serial = None  # the old board's USB serial number must not find it again
        m.wanted, m.retry_at, m.attempts = True, now, 0

    def _play(self, now: float) -> None:
        """The playing motion's targets for this frame, clamped by each link's set_target."""
        targets, events = self.player.tick(now)
        for (module, pin), value in targets.items():
            if module in self.modules:
                self.modules[module].link.set_target(pin, value)
        self.outbox += events

    def _arm(self, armed: bool, now: float, reason: str) -> None:
        if armed and not any(m.link.state is LinkState.READY for m in self.modules.values()):
            self.notice(Level.WARNING, "cannot arm: no module is READY", "arm")
            return
        self._set_armed(armed, now, reason)

    def _power_cycle(self, module: str | None, now: float) -> None:
        for m in self._selected(module):
            if m.port is not None and m.port.power_cycle_simulated():
                text = f"module {m.module}: the simulated board was power-cycled"
                self.notice(Level.INFO, text, "sim-power-cycle", m.module)
            else:
                text = f"module {m.module}: not a simulated board; power-cycle it by hand"
                self.notice(Level.WARNING, text, "sim-power-cycle", m.module)

    def _selected(self, module: str | None) -> list[ModulePort]:
        return [m for k, m in self.modules.items() if module in (None, k)]

    # ------------------------------------------------------------------ reading
    def _read(self, m: ModulePort, now: float) -> None:
        assert m.port is not None
        try:
            data = m.port.read()
        except LinkLostError as err:
            self._lose(m, now, str(err))
            return
        if not data:
            return
        self.outbox.append(Received(m.module, now, data))
        # Only the handshake concerns the engine; the session decodes everything.
        link = m.link
        halted = link.state is LinkState.ESTOPPED
        pending = m.partial + data if not halted else b""
        asking = not halted and any(text in pending for text in _ASKING)
        for line in m.lines(data, _WITH_LOG if halted or asking else _HANDSHAKE):
            if asking and line.startswith(b"LOG") and not any(t in line for t in _ASKING):
                continue
            msg = decode_line(line)
            if msg is None or isinstance(msg, BadLine):
                continue
            before = link.state
            self._write(m, link.on_message(msg, now), now)
            if before is LinkState.READY and link.state is not LinkState.READY:
                self._set_armed(False, now, f"module {m.module} reset")
            if link.wants_reopen:
                self._reopen(m, now)
                return

    # ------------------------------------------------------------------ the loop
    def run(self) -> None:
        """Serve until told to stop; every exception reaches the session as an event."""
        try:
            self._loop()
        except Exception as err:  # reported, never swallowed
            self.outbox.append(
                SessionError(None, time.monotonic(), f"engine failed: {err}", repr(err))
            )
        finally:
            now = time.monotonic()
            self._set_armed(False, now, "session stopped")  # a recording ends disarmed
            for m in self.modules.values():
                self._close(m, now, "session stopped")
            self.opener.close()  # an open under way is waited for and closed again
            self.selector.close()
            self._flush(now, force=True)
            self.events.put(None)  # end of stream

    def _loop(self) -> None:
        period = self.options.frame_period
        start = time.monotonic()
        tick = 1  # the frame whose deadline is next: start + tick * period
        while self.running:
            self._open_due(time.monotonic())
            deadline = start + tick * period
            ready = self._wait(deadline)
            now = time.monotonic()
            if "estop" in ready:
                self._estop_channel(now)
            if now >= deadline:  # the frame first: reading a chunk must not make it late
                self._tick(now)
                tick += 1 + int((now - deadline) / period)  # a late frame is not sent twice
            for source in ready:
                if source == "opener":
                    for result in self.opener.results():
                        self._opened(result, now)
                elif source == "commands":
                    self._drain_commands(now)
                elif isinstance(source, ModulePort) and source.port is not None:
                    if source.backed_up:
                        self._drained(source, now)
                    if source.port is not None:
                        self._read(source, now)
            for m in self.modules.values():
                if m.port is not None and m.port.fd is None:
                    self._read(m, now)  # no descriptor to wait on: polled
            self._flush(time.monotonic())

    def _wait(self, deadline: float) -> list[Any]:
        """Until the deadline or something to read: what woke us (the keys' data)."""
        # The selector rounds a timeout up to whole milliseconds, and float error can add one
        # more (9, 13, 18 ms...): select 2 ms short, then wait out the rest with select(),
        # whose timer counts microseconds, for the one channel that must not wait: ESTOP.
        timeout = deadline - time.monotonic() - WAKE_EARLY
        if any(m.port is not None and m.port.fd is None for m in self.modules.values()):
            timeout = min(timeout, POLL_NO_FD)
        ready = [key.data for key, _ in self.selector.select(max(0.0, timeout))]
        rest = deadline - time.monotonic()
        if (
            not ready
            and 0 < rest <= WAKE_EARLY
            and select.select([self.estop_conn], [], [], rest)[0]
        ):
            ready = ["estop"]
        ready.sort(key=lambda source: source != "estop")  # ESTOP first, whatever woke with it
        return ready

    def _drain_commands(self, now: float) -> None:
        try:
            while self.running and self.commands.poll():
                if self.estop_conn.poll():  # ESTOP never waits behind a long queue
                    self._estop_channel(time.monotonic())
                self._command(self.commands.recv(), now)
        except (EOFError, OSError):
            self.running = False  # the session is gone: stop frames, close ports

    def _estop_channel(self, now: float) -> None:
        try:
            reason = str(self.estop_conn.recv())
        except (EOFError, OSError):
            self.running = False
            reason = "session gone"
        self.estops += 1
        self.estop_all(now, reason)

    def _tick(self, now: float) -> None:
        if self.armed and self.player.playback is not None:
            self._play(now)  # before the frames are built: they carry this tick's targets
        epoch = time.time()
        for m in self.modules.values():
            if m.port is None:
                continue
            if self.armed and (m.backed_up or m.port.unsent() > 0):
                # The board has not taken the last frame: never queue frames behind frames
                # (an ESTOP would wait behind them), the next one will be fresh.
                if not m.held:
                    m.held = True
                    text = f"module {m.module} is not taking data: frames held back until it does"
                    self.notice(Level.WARNING, text, "port-full", m.module)
            elif self.armed:
                self._write(m, m.link.frame(), now)
            self._write(m, m.link.due(now, epoch), now)
            if m.link.wants_reopen:
                self._reopen(m, now)
                continue
            if self.armed and m.link.lost:
                # A board that answers no PING may not be moving what we send: stop, hold.
                lost_after = self.options.lost_after
                self._set_armed(False, now, f"module {m.module} lost: no PONG for {lost_after:g} s")


def _backlog(events: EventSink) -> int:
    try:
        return events.qsize()
    except NotImplementedError:  # macOS has no sem_getvalue: no bound there
        return 0
