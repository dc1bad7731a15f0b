"""The firmware's receiving side: what it does with each bell, line and command."""

from __future__ import annotations

import enum
from collections import deque
from collections.abc import Callable

from creature_tui.protocol.messages import Log, LogLevel, Pong, Ready
from creature_tui.sim import firmware_input as fi
from creature_tui.sim.commands import CommandError, check_frame, parse_config
from creature_tui.sim.options import SimOptions
from creature_tui.sim.outbox import Outbox
from creature_tui.sim.physics import Body, DxlMotor

COUNTERS = (
    "USB_CRECV", "USB_MRECV", "UART_CRECV", "UART_MRECV", "UART_SENT", "MP_RECV", "S_PARSE",
    "F_PARSE", "CHKFAIL", "OUT_DROP", "IN_DROP", "POS_PROC", "DXL_TX", "DXL_RX", "DXL_ERR",
    "DXL_CRC", "DXL_TO",
)  # fmt: skip


class BoardState(enum.Enum):
    """Where the firmware is in its handshake."""

    CLOSED = "closed"  # no controller has the port open
    WAITING_CONFIG = "waiting_config"  # sending INIT every second
    READY = "ready"  # configured: POS frames are accepted
    ESTOP = "estop"  # latched until the port is closed and reopened


class FirmwareReceiver:
    """Base of SimBoard holding the command handlers; SimBoard owns the clock and the sending."""

    options: SimOptions
    state: BoardState
    body: Body
    out: Outbox
    counters: dict[str, int]
    first_frame: bool
    received: deque[bytes]
    on_host_line: Callable[[str], None] | None
    _due: dict[str, float]

    def board_ms(self, now: float) -> int:
        raise NotImplementedError

    def _on_input(self, event: fi.InputEvent, now: float) -> None:
        latched = self.state is BoardState.ESTOP  # nothing is processed after ESTOP
        if isinstance(event, fi.BellReceived):
            self._hook("BELL")
            if not latched:
                self._log(now, "I", "We heard the bell! The incoming buffer has been reset!")
            return
        self.counters["USB_MRECV"] += 1
        if isinstance(event, fi.OverlongLine):
            self.counters["IN_DROP"] += 1
            self._hook("OVERLONG")
            if not latched:
                self._log(now, "W", "discarding over-length input line from sender")
        elif isinstance(event, fi.BlankLine):
            self._hook("BLANK")
            if not latched:
                self._log(now, "W", "skipping blank input line from sender")
        else:
            self.received.append(event.raw)
            self._hook(event.raw.split(b"\t", 1)[0].decode("latin-1") or "?")
            if not latched:
                self.counters["MP_RECV"] += 1
                self._process(event.raw, now)

    def _hook(self, kind: str) -> None:
        if self.on_host_line is not None:
            self.on_host_line(kind)

    def _process(self, raw: bytes, now: float) -> None:
        parsed = fi.split_fields(raw)
        if isinstance(parsed, fi.ChecksumMismatch):
            self.counters["CHKFAIL"] += 1
            self._log(now, "W", f"checksum mismatch: {parsed.expected} != {parsed.calculated}")
            return
        handler = None
        if isinstance(parsed, fi.Fields):
            handler = {
                "CONFIG": self._config,
                "POS": self._pos,
                "PING": self._ping,
                "ESTOP": self._estop,
            }.get(parsed.kind)
        if handler is None or not isinstance(parsed, fi.Fields):
            self.counters["F_PARSE"] += 1
            self._log(now, "E", f"unable to parse incoming message: {fi.printable(raw)}")
            return
        self.counters["S_PARSE"] += 1
        handler(parsed.data, now)

    def _config(self, data: tuple[str, ...], now: float) -> None:
        # A CONFIG resets the motor map first, so a bad one leaves the board unconfigured.
        self.body.clear()
        self.first_frame = False
        self.state = BoardState.WAITING_CONFIG
        try:
            pwm, dxl = parse_config(data, self.options.board_version)
        except CommandError as err:
            self._log(now, err.level, str(err))
            self._due.setdefault("init", now + self.options.init_period)
            return
        self.body.configure(pwm, dxl)
        self.state = BoardState.READY
        self._due.pop("init", None)
        self._log(now, "I", "We've received a valid configuration from the controller!")
        self.out.send(Ready())

    def _pos(self, data: tuple[str, ...], now: float) -> None:
        if self.state is not BoardState.READY:
            self._log(now, "W", "dropping position message because we haven't been told it's safe")
            return
        try:
            moves = check_frame(data, self.body.pwm, self.body.dxl)
        except CommandError as err:
            self._log(now, err.level, str(err))
            return
        for move in moves:
            move.motor.target = move.value
        self.counters["POS_PROC"] += 1
        if any(isinstance(m.motor, DxlMotor) for m in moves):
            self.counters["DXL_TX"] += 1  # one sync-write packet per frame
        if not self.first_frame:
            self.first_frame = True
            self.body.powered = True  # the first frame powers up the motor rails
            self._log(now, "I", "We've received our first frame from the controller!")

    def _ping(self, data: tuple[str, ...], now: float) -> None:
        self.out.send(Pong(self.board_ms(now)))

    def _estop(self, data: tuple[str, ...], now: float) -> None:
        self._log(now, "F", "EMERGENCY STOP ACTIVATED - powering down all motors")
        self.body.powered = False
        self.body.rails_cut = True
        self.state = BoardState.ESTOP
        self._due.pop("init", None)
        self._log(now, "F", "emergency stop complete - system waiting for power cycle")
        self._due["estop_warn"] = now + self.options.estop_warn_period

    # ------------------------------------------------------------------ output
    def _log(self, now: float, level: str, message: str) -> None:
        self.out.send(Log(self.board_ms(now), LogLevel.from_letter(level), message))
