"""The firmware's receiving side: what it does with each bell, line and command."""

from __future__ import annotations

import enum
from collections import deque
from collections.abc import Callable

from creature_tui.protocol.messages import Log, LogLevel, Pong, Ready
from creature_tui.sim import firmware_input as fi
from creature_tui.sim.commands import apply_frame, configure
from creature_tui.sim.options import SimOptions
from creature_tui.sim.outbox import Outbox
from creature_tui.sim.physics import Body

COUNTERS = (
    "USB_CRECV", "USB_MRECV", "UART_CRECV", "UART_MRECV", "UART_SENT", "MP_RECV", "S_PARSE",
    "F_PARSE", "CHKFAIL", "OUT_DROP", "IN_DROP", "POS_PROC", "DXL_TX", "DXL_RX", "DXL_ERR",
    "DXL_CRC", "DXL_TO",
)  # fmt: skip
ESTOP_WAITING = "system in emergency stop state - waiting for power cycle"


class BoardState(enum.Enum):
    """Where the firmware is, as a host on the port sees it."""

    CLOSED = "closed"  # no controller has the port open
    WAITING_CONFIG = "waiting_config"  # not safe to run: POS frames are dropped
    READY = "ready"  # configured: POS frames are accepted
    ESTOP = "estop"  # the message task has halted: only a power cycle brings it back


class FirmwareReceiver:
    """Base of SimBoard holding the command handlers; SimBoard owns the clock and the sending."""

    options: SimOptions
    body: Body
    out: Outbox
    counters: dict[str, int]
    received: deque[bytes]
    on_host_line: Callable[[str], None] | None
    _due: dict[str, float]
    connected: bool  # a controller has the port open (the USB CDC is connected)
    safe_to_run: bool  # controller_safe_to_run: set by a good CONFIG, cleared on open/close
    halted: bool  # ESTOP: the message task loops forever, until a power cycle
    first_frame: bool

    @property
    def state(self) -> BoardState:
        if not self.connected:
            return BoardState.CLOSED
        if self.halted:
            return BoardState.ESTOP
        return BoardState.READY if self.safe_to_run else BoardState.WAITING_CONFIG

    def board_ms(self, now: float) -> int:
        raise NotImplementedError

    def _on_input(self, event: fi.InputEvent, now: float) -> None:
        # Framing runs in the USB task, so its logs still come after an ESTOP.
        if isinstance(event, fi.BellReceived):
            self._hook("BELL")
            self._log(now, "I", "We heard the bell! The incoming buffer has been reset!")
            return
        self.counters["USB_MRECV"] += 1
        if isinstance(event, fi.OverlongLine):
            self.counters["IN_DROP"] += 1
            self._hook("OVERLONG")
            self._log(now, "W", "discarding over-length input line from sender")
        elif isinstance(event, fi.BlankLine):
            self._hook("BLANK")
            self._log(now, "W", "skipping blank input line from sender")
        else:
            self.received.append(event.raw)
            self._hook(event.raw.split(b"\t", 1)[0].rstrip(b"\r").decode("latin-1") or "?")
            if not self.halted:  # the halted message task never takes it off its queue
                self.counters["MP_RECV"] += 1
                self._process(event.raw, now)

    def _hook(self, kind: str) -> None:
        if self.on_host_line is not None:
            self.on_host_line(kind)

    def _process(self, raw: bytes, now: float) -> None:
        def say(level: str, message: str) -> None:
            self._log(now, level, message)

        parsed = fi.split_fields(raw, say)
        if isinstance(parsed, fi.Unparseable):
            self.counters["F_PARSE"] += 1
            say("E", f"unable to parse incoming message: {fi.text(fi.c_string(raw))}")
            return
        self.counters["S_PARSE"] += 1  # before the checksum is checked, as on the board
        if isinstance(parsed, fi.ChecksumMismatch):
            self.counters["CHKFAIL"] += 1
            say("W", f"checksum mismatch: {parsed.expected} != {parsed.calculated}")
            return
        handler = {
            "CONFIG": self._config,
            "POS": self._pos,
            "PING": self._ping,
            "ESTOP": self._estop,
        }.get(parsed.kind)
        if handler is not None and not handler(parsed, now, say):  # unknown: silently ignored
            say("W", f"message handler failed! type: {parsed.kind}")

    def _config(self, msg: fi.Fields, now: float, say: fi.Say) -> bool:
        self._due.pop("init", None)
        if self.body.dxl:  # resetDynamixelMotorMap lets go of the old map's servos first
            count = len(self.body.dxl)
            say("I", f"disabling torque on {count} Dynamixel servos")
            say("I", f"torque disabled on all {count} Dynamixel servos")
            # Torque comes back with a connection's first frame only: after frames on this
            # connection the servos stay limp, READY or not, until the port closes.
            self.body.torque = False
        self.body.reset_map()  # motors before a bad field stay configured, and movable
        if not configure(msg.data, self.options.board_version, self.body, say):
            self._due["init"] = now + self.options.init_period  # the INIT timer restarts
            return False  # and "safe to run" is left as it was
        say("I", "We've received a valid configuration from the controller!")
        self.safe_to_run = True
        self.out.send(Ready())
        return True

    def _pos(self, msg: fi.Fields, now: float, say: fi.Say) -> bool:
        if not self.safe_to_run:
            say("W", "dropping position message because we haven't been told it's safe")
            self.counters["POS_PROC"] += 1
            return True
        if not apply_frame(msg.data, self.options.board_version, self.body, say):
            return False
        if not self.first_frame:
            self.first_frame = True
            say("I", "We've received our first frame from the controller!")
            self.body.powered = True  # the motor power relay
            self.body.torque = self.options.board_version >= 4
        self.counters["POS_PROC"] += 1
        if self.body.dxl:
            self.counters["DXL_TX"] += 1  # one sync-write packet per frame
        return True

    def _ping(self, msg: fi.Fields, now: float, say: fi.Say) -> bool:
        self.out.send(Pong(self.board_ms(now)))
        say("D", f"received ping with time: {msg.tokens[0]}")  # no time: the checksum field
        return True

    def _estop(self, msg: fi.Fields, now: float, say: fi.Say) -> bool:
        say("F", "EMERGENCY STOP ACTIVATED - powering down all motors")
        version = self.options.board_version
        if version >= 4:
            self.body.torque = False
        if version >= 3:  # version 2 hardware cannot switch its motor power
            self.body.powered = False
            self.body.rails_cut = True
        else:
            say("F", "CC_VER2 hardware detected - cannot power off motors, manual power "
                     "disconnect required")  # fmt: skip
        say("F", "emergency stop complete - system waiting for power cycle")
        self.halted = True
        self._due["estop_warn"] = now + self.options.estop_warn_period
        return True

    # ------------------------------------------------------------------ output
    def _log(self, now: float, level: str, message: str) -> None:
        log_level = LogLevel.from_letter(level)
        if log_level >= self.options.lowest_log:  # the firmware's configured_logging_level
            self.out.send(Log(self.board_ms(now), log_level, message))
