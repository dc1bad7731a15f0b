"""SimBoard: the firmware as a sans-IO state machine with an injected clock."""

from __future__ import annotations

import math
import random
import threading
import time
from collections import deque
from collections.abc import Callable

from creature_tui.protocol.messages import Init, Stats
from creature_tui.sim import firmware_input as fi
from creature_tui.sim.options import SimOptions
from creature_tui.sim.outbox import Outbox, flood_message, overlong_line, stats_message
from creature_tui.sim.physics import Body
from creature_tui.sim.receive import COUNTERS, ESTOP_WAITING, FirmwareReceiver

FAULTS = (
    "garble", "drop", "overlong", "reset", "reset_request", "silent", "hangup",
    "dxl_offline", "overpower", "overheat",
)  # fmt: skip
MAX_CATCH_UP = 1000  # events of one kind per poll, so a long stall cannot hang the thread


class SimBoard(FirmwareReceiver):
    """The firmware model: feed it host bytes, poll it for what it sends, both at `now` seconds.

    Thread-safe: every public method takes the board's lock, so a test thread may read
    counters or inject faults while a server thread drives the board.
    """

    def __init__(self, options: SimOptions | None = None) -> None:
        self.options = options or SimOptions()
        self.rng = random.Random(self.options.seed)
        self.lock = threading.RLock()
        self.clock: Callable[[], float] = time.monotonic  # `now` for calls that give none
        self.body = Body(self.rng)
        self.out = Outbox(self.rng, self.options.garble_rate, self.options.drop_rate)
        self.connected = False
        self.safe_to_run = False
        self.halted = False
        self.hung_up = False  # the board side has hung up: the port must be torn down
        self.first_frame = False
        self.power_cycles = 0
        self.counters = dict.fromkeys(COUNTERS, 0)
        self.received: deque[bytes] = deque(maxlen=10_000)  # complete host lines, as received
        self.on_host_line: Callable[[str], None] | None = None  # (type) per complete host line
        self._reader = fi.LineReader()
        self._boot: float | None = None  # power-on: board time counts from here
        self._first_open: float | None = None  # the *-after faults count from here
        self._now = 0.0
        self._due: dict[str, float] = {}
        self._flood_start = 0.0
        self._flood_sent = 0
        self._timed: dict[str, float] = {}

    # ------------------------------------------------------------------ public API
    def power_on(self, now: float) -> None:
        """The board gets power at `now` (else at the first open): its clock starts here."""
        with self.lock:
            if self._boot is None:
                self._boot = now

    def power_cycle(self, now: float | None = None) -> None:
        """Cut and restore the board's power: board time restarts at 0, the configuration and
        the ESTOP latch are gone. A host that keeps the port open gets INIT again.

        Safe from any thread: it takes the board's lock.
        """
        with self.lock:
            now = self.clock() if now is None else now
            self._now = max(self._now, now)
            self.power_cycles += 1
            self._boot = now
            self.counters = dict.fromkeys(COUNTERS, 0)
            self.out.discard()
            self.out.sent_lines = 0
            self.safe_to_run = self.halted = self.first_frame = False
            self.body.clear()
            self._reader.reset()
            self._due = {k: v for k, v in self._due.items() if k.startswith("fault:")}
            if self.connected:
                self._connect(now)

    def open(self, now: float) -> None:
        """A controller opened the port: not safe to run; INIT after one timer period."""
        with self.lock:
            self.power_on(now)
            if self._first_open is None:
                self._first_open = now
                self._arm_timed_faults()
            self._now = max(self._now, now)
            self.hung_up = False
            self.out.silent = False
            self._connect(now)

    def close(self, now: float) -> None:
        """The controller closed the port: not safe to run, torque off; the map is kept."""
        with self.lock:
            if not self.connected:
                return
            self._advance(now)
            self._disconnect(now)

    def feed(self, data: bytes, now: float) -> None:
        """Bytes from the host arrived at `now`."""
        with self.lock:
            if not self.connected:
                return
            self._advance(now)
            self.counters["USB_CRECV"] += len(data)
            for event in self._reader.feed(data):
                self._on_input(event, now)

    def poll(self, now: float) -> bytes:
        """Everything the board has sent by `now`."""
        with self.lock:
            if self.connected:
                self._advance(now)
            return self.out.take()

    def next_due(self) -> float | None:
        """When the board next wants to send on its own (None: never, as things stand)."""
        with self.lock:
            if not self.connected:
                return None
            if self.options.flood:
                return self._now + 1.0 / self.options.flood
            return min(self._due.values(), default=None)

    def inject(self, fault: str, now: float | None = None) -> None:
        """Trigger one fault of FAULTS now (or at the last time the board saw)."""
        with self.lock:
            if fault not in FAULTS:
                raise ValueError(f"unknown fault {fault!r}; known: {', '.join(FAULTS)}")
            if now is not None and self.connected:
                self._advance(now)  # what was due before `now` happens before the fault
            self._fault(fault, self._now if now is None else now)

    def clear_fault(self, fault: str) -> None:
        """End a lasting fault (silent, dxl_offline, overpower, overheat)."""
        with self.lock:
            if fault == "silent":
                self.out.silent = False
            elif fault == "dxl_offline":
                self.body.set_dxl_offline(False)
            elif fault in ("overpower", "overheat"):
                setattr(self.body, fault, False)
            else:
                raise ValueError(f"fault {fault!r} does not last, there is nothing to clear")

    def note_out_drop(self, lines: int) -> None:
        """The transport could not deliver `lines` lines (the host is not draining)."""
        with self.lock:
            self.counters["OUT_DROP"] += lines

    def stats(self) -> dict[str, int | float]:
        """The STATS counters as the board would report them now."""
        with self.lock:
            return dict(self._stats_message().values)

    def received_lines(self) -> list[bytes]:
        with self.lock:
            return list(self.received)

    def targets(self) -> dict[str, int]:
        """Commanded positions by wire pin (`"0"`, `"D5"`)."""
        with self.lock:
            pwm = {str(p): round(m.target) for p, m in self.body.pwm.items()}
            return pwm | {f"D{i}": round(m.target) for i, m in self.body.dxl.items()}

    def board_ms(self, now: float) -> int:
        """Milliseconds since the board booted, as its LOG and PONG lines carry them."""
        return int(self._uptime(now) * 1000 + 1e-6)  # 1.234 s is 1234 ms, not 1233

    def _uptime(self, now: float) -> float:
        return 0.0 if self._boot is None else max(0.0, now - self._boot)

    # ------------------------------------------------------------------ time
    def _connect(self, now: float) -> None:
        self.connected = True
        self.safe_to_run = False
        self._reader.reset()
        o = self.options
        warn = self._due.get("estop_warn")  # the halted task's reminders keep their beat
        faults = {k: v for k, v in self._due.items() if k.startswith("fault:")} | self._timed
        # The board's own timers first: at equal times they run before a fault.
        self._due = {"init": now + o.first_init_delay, "bsense": now + o.bsense_period,
                     "stats": now + o.stats_period}  # fmt: skip
        if o.board_version == 2:
            self._due["msense"] = now + o.msense_period
        if o.board_version >= 4:
            self._due["dsense"] = now + o.dsense_period
        if warn is not None:
            skipped = max(0, math.ceil((now - warn) / o.estop_warn_period))
            self._due["estop_warn"] = warn + skipped * o.estop_warn_period
        self._due |= faults
        self._flood_start, self._flood_sent = now, 0
        self.body.time = self._uptime(now)
        self._log(now, "D", "started asking the computer for our configuration")

    def _disconnect(self, now: float) -> None:
        self._log(now, "I", "controller disconnected, stopping")  # goes nowhere: no host
        self.out.discard()
        self.connected = self.safe_to_run = self.first_frame = False
        self.body.torque = False  # the PWM relay stays on and the motor map is kept
        self._reader.reset()
        self._due = {k: v for k, v in self._due.items() if k == "estop_warn"}

    def _arm_timed_faults(self) -> None:
        assert self._first_open is not None
        for fault in FAULTS:
            after = getattr(self.options, f"{fault}_after", None)
            if after is not None:
                self._timed[f"fault:{fault}"] = self._first_open + after

    def _advance(self, now: float) -> None:
        self._now = max(self._now, now)
        for _ in range(MAX_CATCH_UP * max(1, len(self._due))):
            if not self.connected or not self._due:
                break
            name, when = min(self._due.items(), key=lambda kv: kv[1])
            if when > now:
                break
            self.body.advance(self._uptime(when))
            self._run(name, when)
        self.body.advance(self._uptime(now))
        self._flood(now)

    def _run(self, name: str, when: float) -> None:
        o = self.options
        if name.startswith("fault:"):
            del self._due[name]
            self._timed.pop(name, None)
            self._fault(name[6:], when)
            return
        self._due[name] = when + getattr(o, f"{name}_period")  # init_period, stats_period…
        if name == "init":
            self.out.send(Init(o.board_version))
            self._log(when, "D", "sent init request")
        elif name == "bsense":
            self.out.send(self.body.bsense(with_5v=o.board_version == 2))
        elif name == "msense":
            self.out.send(self.body.msense())
        elif name == "dsense" and self.body.dxl and self.safe_to_run:
            self._send_dsense()
        elif name == "stats":
            self.out.send(self._stats_message())
        elif name == "estop_warn":
            self._log(when, "W", ESTOP_WAITING)

    def _send_dsense(self) -> None:
        online = sum(m.online for m in self.body.dxl.values())
        self.counters["DXL_TX"] += len(self.body.dxl)
        self.counters["DXL_RX"] += online
        self.counters["DXL_TO"] += len(self.body.dxl) - online
        self.out.send(self.body.dsense())

    def _flood(self, now: float) -> None:
        if not self.options.flood:
            return
        due = int((now - self._flood_start) * self.options.flood)
        ms = self.board_ms(now)
        for _ in range(min(due - self._flood_sent, 100_000)):
            self._flood_sent += 1
            self.out.send(flood_message(self.rng, self._flood_sent, ms, self._stats_message))
        self._flood_sent = due

    def _fault(self, fault: str, now: float) -> None:
        if fault == "garble":
            self.out.garble_next += 1
        elif fault == "drop":
            self.out.drop_next += 1
        elif fault == "overlong":
            self.out.send_raw(overlong_line(self.board_ms(now)))
        elif fault == "reset":
            self.power_cycle(now)  # a reboot: the clock and every counter start again
        elif fault == "reset_request":
            self._reset_requested(now)
        elif fault == "silent":
            self.out.silent = True
        elif fault == "hangup":
            if self.connected:
                self._disconnect(now)
            self.hung_up = True
        elif fault == "dxl_offline":
            self.body.set_dxl_offline(True)
        else:
            setattr(self.body, fault, True)  # overpower, overheat

    def _reset_requested(self, now: float) -> None:
        """The firmware's reset-request path (CONTROLLER_RESET_PIN): not safe to run, INIT
        again; the port, the clock, the motor map, the first frame and torque are kept."""
        self._log(now, "I", "Controller reset request received")
        if not self.connected or not self.safe_to_run:  # the firmware is still configuring
            self._log(now, "D", "doing nothing since we're in the configuring state")
            return
        self.safe_to_run = False
        self._due["init"] = now + self.options.init_period  # xTimerStart: one period on
        self._log(now, "D", "started asking the computer for our configuration")

    def _stats_message(self) -> Stats:
        return stats_message(
            self.counters, self.out.sent_lines, len(self.body.pwm) + len(self.body.dxl),
            self._uptime(self._now), self.body.board_temp, self.options.board_version,
        )  # fmt: skip
