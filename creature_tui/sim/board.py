"""SimBoard: the firmware as a sans-IO state machine with an injected clock."""

from __future__ import annotations

import random
import threading
from collections import deque
from collections.abc import Callable

from creature_tui.protocol.messages import Init, Stats
from creature_tui.sim import firmware_input as fi
from creature_tui.sim.options import SimOptions
from creature_tui.sim.outbox import Outbox, flood_message, overlong_line
from creature_tui.sim.physics import Body
from creature_tui.sim.receive import COUNTERS, BoardState, FirmwareReceiver

FAULTS = (
    "garble", "drop", "overlong", "reset", "silent", "hangup",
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
        self.body = Body(self.rng)
        self.out = Outbox(self.rng, self.options.garble_rate, self.options.drop_rate)
        self.state = BoardState.CLOSED
        self.hung_up = False  # the board side has hung up: the port must be torn down
        self.first_frame = False
        self.counters = dict.fromkeys(COUNTERS, 0)
        self.received: deque[bytes] = deque(maxlen=10_000)  # complete host lines, as received
        self.on_host_line: Callable[[str], None] | None = None  # (type) per complete host line
        self._reader = fi.LineReader()
        self._boot: float | None = None
        self._now = 0.0
        self._due: dict[str, float] = {}
        self._flood_start = 0.0
        self._flood_sent = 0
        self._timed: dict[str, float] = {}

    # ------------------------------------------------------------------ public API
    def open(self, now: float) -> None:
        """A controller opened the port: forget everything, send INIT now and every period."""
        with self.lock:
            if self._boot is None:
                self._boot = now
                self._arm_timed_faults()
            self._now = max(self._now, now)
            self.hung_up = False
            self.out.silent = False
            self._start(now)

    def close(self, now: float) -> None:
        """The controller closed the port: stop, forget the configuration, send nothing."""
        with self.lock:
            if self.state is BoardState.CLOSED:
                return
            self._advance(now)
            self._log(now, "I", "controller disconnected, stopping")  # goes nowhere: no host
            self.out.discard()
            self.state = BoardState.CLOSED
            self.body.clear()
            self._reader.reset()
            self._due.clear()

    def feed(self, data: bytes, now: float) -> None:
        """Bytes from the host arrived at `now`."""
        with self.lock:
            if self.state is BoardState.CLOSED:
                return
            self._advance(now)
            self.counters["USB_CRECV"] += len(data)
            for event in self._reader.feed(data):
                self._on_input(event, now)

    def poll(self, now: float) -> bytes:
        """Everything the board has sent by `now`."""
        with self.lock:
            if self.state is BoardState.CLOSED:
                return self.out.take()
            self._advance(now)
            return self.out.take()

    def next_due(self) -> float | None:
        """When the board next wants to send on its own (None: never, as things stand)."""
        with self.lock:
            if self.state is BoardState.CLOSED:
                return None
            if self.options.flood:
                return self._now + 1.0 / self.options.flood
            return min(self._due.values(), default=None)

    def inject(self, fault: str, now: float | None = None) -> None:
        """Trigger one fault of FAULTS now (or at the last time the board saw)."""
        with self.lock:
            if fault not in FAULTS:
                raise ValueError(f"unknown fault {fault!r}; known: {', '.join(FAULTS)}")
            if now is not None and self.state is not BoardState.CLOSED:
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
    def _start(self, now: float) -> None:
        self.state = BoardState.WAITING_CONFIG
        self.first_frame = False
        self.body.clear()
        self._reader.reset()
        o = self.options
        self._due = {
            "init": now,
            "bsense": now + o.bsense_period,
            "msense": now + o.msense_period,
            "dsense": now + o.dsense_period,
            "stats": now + o.stats_period,
        }
        self._due.update(self._timed)
        self._flood_start, self._flood_sent = now, 0
        self.body.time = self._uptime(now)

    def _arm_timed_faults(self) -> None:
        assert self._boot is not None
        for fault in FAULTS:
            after = getattr(self.options, f"{fault}_after", None)
            if after is not None:
                self._timed[f"fault:{fault}"] = self._boot + after

    def _advance(self, now: float) -> None:
        self._now = max(self._now, now)
        for _ in range(MAX_CATCH_UP * max(1, len(self._due))):
            if self.state is BoardState.CLOSED or not self._due:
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
        period = {
            "init": o.init_period,
            "bsense": o.bsense_period,
            "msense": o.msense_period,
            "dsense": o.dsense_period,
            "stats": o.stats_period,
            "estop_warn": o.estop_warn_period,
        }[name]
        self._due[name] = when + period
        if name == "init":
            self.out.send(Init(o.board_version))
        elif name == "bsense":
            self.out.send(self.body.bsense(with_5v=o.board_version == 3))
        elif name == "msense" and self.body.pwm:
            self.out.send(self.body.msense())
        elif name == "dsense" and self.body.dxl and o.board_version >= 4:
            self._send_dsense()
        elif name == "stats":
            self.out.send(self._stats_message())
        elif name == "estop_warn":
            self._log(when, "W", "system in emergency stop state - waiting for power cycle")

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
            self._boot = now  # a reboot: the clock and every counter start again
            self.counters = dict.fromkeys(COUNTERS, 0)
            self.out.sent_lines = 0
            self._start(now)
        elif fault == "silent":
            self.out.silent = True
        elif fault == "hangup":
            self.hung_up = True
            self.state = BoardState.CLOSED
            self._due.clear()
        elif fault == "dxl_offline":
            self.body.set_dxl_offline(True)
        else:
            setattr(self.body, fault, True)  # overpower, overheat

    def _stats_message(self) -> Stats:
        uptime = self._uptime(self._now)
        c = self.counters
        motors = len(self.body.pwm) + len(self.body.dxl)
        values: dict[str, int | float] = {"HEAP_FREE": 182_344 - 48 * motors}
        values |= {k: c[k] for k in ("USB_CRECV", "USB_MRECV")}
        values["USB_SENT"] = self.out.sent_lines
        values |= {k: c[k] for k in ("UART_CRECV", "UART_MRECV", "UART_SENT", "MP_RECV")}
        values["MP_SENT"] = self.out.sent_lines
        values |= {k: c[k] for k in ("S_PARSE", "F_PARSE", "CHKFAIL", "OUT_DROP", "IN_DROP")}
        values |= {"POS_PROC": c["POS_PROC"], "PWM_WRAPS": int(uptime * 50)}
        values["TEMP"] = round(self.body.board_temp, 2)
        values |= {k: c[k] for k in ("DXL_TX", "DXL_RX", "DXL_ERR", "DXL_CRC", "DXL_TO")}
        values |= {"UP_HRS": int(uptime // 3600), "MTR_HRS": 0}
        return Stats(values)
