"""One module's link, sans-IO: handshake, heartbeat, frames and ESTOP as bytes to write."""

from __future__ import annotations

import dataclasses
from collections import deque

from creature_tui.protocol import (
    TRANSITIONS,
    BoardMessage,
    Estop,
    Init,
    LinkEvent,
    LinkState,
    Log,
    Ping,
    Pong,
    Pos,
    Ready,
    encode,
    limits,
)
from creature_tui.protocol.positions import clamp, lround
from creature_tui.session.events import (
    Event,
    Level,
    LinkStateChanged,
    ModuleLost,
    Notice,
    PingMeasured,
    TargetsReset,
)
from creature_tui.session.plan import EngineOptions, ModulePlan

ESTOP_LINE = encode(Estop())
# A board clock that goes back to a time this soon after power-on started again: the board
# was power-cycled. Not near its 32-bit wrap (49.7 days), where it goes back to 0 by itself.
RESTARTED_BEFORE_MS = 60_000
WRAP_MS = 1 << 32
# Logs from the board's tasks can come a little out of time order: a clock that goes back by
# less than this is not read as a restart.
JITTER_MS = 100
# What the firmware logs the moment it stops taking frames and starts asking for a CONFIG
# again (controller_connected, and its reset-request path); its INIT comes a timer period
# (1 s) later, and every frame sent in between is dropped.
ASKING_AGAIN = (
    "started asking the computer for our configuration",
    "Controller reset request received",
)
# A halted board takes no CONFIG; one the host sent it was lost. After a power cycle it may say
# nothing with a time on it before its INIT (a board that logs at info or above), so a halted
# module asks again with its next INIT this long after the last ask.
PROBE_AGAIN_S = 5.0
HALTED = (
    "board halted by ESTOP — power-cycle it (unplug its power, or press the board's reset); "
    "it takes nothing until then"
)


class ModuleLink:
    """Drives one board through INIT -> CONFIG -> READY and builds its frames.

    Every method takes the time (`now`, monotonic seconds) and returns the bytes to write;
    what happened is appended to `events` for the engine to forward.
    """

    def __init__(self, plan: ModulePlan, options: EngineOptions) -> None:
        self.plan = plan
        self.options = options
        self.state = LinkState.DISCONNECTED
        self.version: int | None = None
        self.events: list[Event] = []
        self.targets: dict[str, int] = {m.wire_pin: m.default for m in plan.motors}
        self._current: dict[str, int] = {m.wire_pin: m.default for m in plan.motors}
        self._motors = {m.wire_pin: m for m in plan.motors}
        self._pings: deque[float] = deque()
        self._next_ping = 0.0
        self._config_sent_at = 0.0
        self._refused: int | None = None
        self._lost = False
        self._probe_sent = False  # a halted module's one CONFIG (per connection, per ESTOP)
        self._board_ms: int | None = None  # the last board time seen (LOG, PONG)
        # The board has had a frame on this connection (its has_first_frame_been_received):
        # a version-4 board then keeps its Dynamixels torque-off after any CONFIG until the
        # port closes, so a CONFIG it must get goes through a reopen (`wants_reopen`).
        self._board_framed = False
        self.wants_reopen = ""  # why the engine should close and reopen the port; "" if not

    # ------------------------------------------------------------------ state
    def _move(self, event: LinkEvent, now: float, detail: str = "") -> bool:
        new = TRANSITIONS.get((self.state, event))
        if new is None:
            return False
        if new is not self.state:
            self.state = new
            self.events.append(
                LinkStateChanged(self.plan.module, now, new, detail or event.value, self.version)
            )
        return True

    def _notice(self, now: float, level: Level, text: str, kind: str) -> None:
        self.events.append(Notice(self.plan.module, now, level, text, kind))

    # ------------------------------------------------------------------ port
    def opened(self, now: float) -> bytes:
        """The port is open: flush the board's parser with the bell and wait for INIT."""
        self.version = None
        self._refused = None
        self._pings.clear()
        self._lost = False
        self._probe_sent = False
        self._board_framed = False  # a closed port cleared the board's first frame
        self.wants_reopen = ""
        self._move(LinkEvent.OPENED, now, f"port {self.plan.port} open")
        if self.state is LinkState.ESTOPPED:
            self._notice(now, Level.ERROR, f"module {self.plan.module}: {HALTED}", "halted")
        return limits.BELL

    def closed(self, now: float, detail: str) -> None:
        """The port closed or vanished; the board forgets its configuration."""
        self._move(LinkEvent.CLOSED, now, detail)

    def moved(self, url: str) -> None:
        """The module's port is now `url` (the old one closed): nothing seen of the board
        there says anything of the next. A module halted by ESTOP stays halted until the
        board on the new port answers its CONFIG, as a power-cycled one does."""
        self.plan = dataclasses.replace(self.plan, port=url, prefer_serial=None)
        self._board_ms = None

    # ------------------------------------------------------------------ board -> host
    def on_message(self, msg: BoardMessage, now: float) -> bytes:
        """React to one board message; returns what to write (maybe nothing)."""
        if isinstance(msg, Init):
            return self._on_init(msg.version, now)
        if isinstance(msg, Ready):
            return self._on_ready(now)
        if (
            isinstance(msg, Log)
            and self.state is LinkState.READY
            and self.version is not None
            and any(text in msg.message for text in ASKING_AGAIN)  # as the engine keeps it
        ):
            return self._on_init(self.version, now, f"'{msg.message}'")  # its INIT is 1 s on
        if isinstance(msg, Log | Pong) and msg.board_ms is not None:
            self._on_board_time(msg.board_ms, now)
        if isinstance(msg, Pong) and self._pings:
            sent = self._pings.popleft()
            self._pings.clear()  # one answer shows the board is alive
            self.events.append(PingMeasured(self.plan.module, now, now - sent))
            if self._lost:
                self._lost = False
                self.events.append(ModuleLost(self.plan.module, now, False))
        return b""

    def _on_ready(self, now: float) -> bytes:
        if now <= self._config_sent_at:
            # Read with the INIT we answered (the engine gives one chunk's lines one time):
            # the board cannot have read our CONFIG yet, so this READY answers none of ours.
            return b""
        if self.state is LinkState.ESTOPPED and self._probe_sent:
            # a halted board answers nothing: this one has been power-cycled, and this READY
            # answers our CONFIG (it now waits for its READY, below)
            self._power_cycled(now, "it answered a CONFIG")
        if self.state is LinkState.CONFIGURING:
            self._move(LinkEvent.READY, now, "READY: the board loaded our CONFIG")
            self._next_ping = now
        return b""

    def _on_board_time(self, board_ms: int, now: float) -> None:
        last, self._board_ms = self._board_ms, board_ms
        if self.state is not LinkState.ESTOPPED or last is None or board_ms > last - JITTER_MS:
            return
        if board_ms < RESTARTED_BEFORE_MS and last < WRAP_MS - RESTARTED_BEFORE_MS:
            self._power_cycled(now, f"its clock restarted ({last} ms, then {board_ms} ms)")

    def _power_cycled(self, now: float, how: str) -> None:
        module = self.plan.module
        text = f"module {module}: the board is back from a power cycle ({how}); arm again to move"
        self._notice(now, Level.INFO, text, "power-cycled")
        self._move(LinkEvent.POWER_CYCLED, now, "the board was power-cycled")
        self._board_framed = False  # a board just powered on has had no frame
        if self._probe_sent:
            # Our CONFIG went out before we knew: a board that read it is configured and sends
            # no more INIT, so waiting for one would wait for ever. Wait for its READY instead
            # (CONFIGURING resends the CONFIG if none comes, and answers an INIT with one).
            self._move(LinkEvent.INIT, now, "the board may have our CONFIG: waiting for READY")

    def _send_config(self, now: float, detail: str) -> bytes:
        self._move(LinkEvent.INIT, now, detail)
        if self._reopen_first():
            return b""
        self._config_sent_at = now
        return self.plan.config_line

    def _reopen_first(self) -> bool:
        """Whether a CONFIG must wait for a reopen of the port (`wants_reopen` says why).

        A version-4 board releases every Dynamixel's torque on a CONFIG and gives it back only
        with a connection's first frame: once this connection has had frames, a resent CONFIG
        would leave them limp while the board says READY. Closing the port clears its first
        frame; the CONFIG goes after the reopen's INIT."""
        if not (self._board_framed and self.plan.needs_dynamixel):
            return False
        if (self.version or 0) < limits.DYNAMIXEL_MIN_BOARD_VERSION:
            return False
        self.wants_reopen = (
            "a CONFIG now would leave the Dynamixels torque-off: reopening the port first"
        )
        return True

    def _on_init(self, version: int, now: float, said: str = "INIT") -> bytes:
        if self.state is LinkState.ESTOPPED:
            asked = self._probe_sent and now - self._config_sent_at < PROBE_AGAIN_S
            if asked or not self.plan.config_line:
                return b""
            # One CONFIG per connection and per ESTOP (and one each PROBE_AGAIN_S after): a
            # halted board ignores it, a board that answers it was power-cycled.
            self._probe_sent = True
            self._config_sent_at = now
            return self.plan.config_line
        self.version = version
        refusal = self._refusal(version)
        if refusal:
            if self._refused != version:
                self._refused = version
                self._notice(now, Level.ERROR, refusal, "refused")
            self._move(LinkEvent.REFUSED, now, refusal)
            return b""
        if not self.plan.config_line:
            if self._refused != -1:
                self._refused = -1
                self._notice(
                    now,
                    Level.WARNING,
                    f"board version {version} is waiting for a CONFIG; the motors need a "
                    "creature file (--config FILE)",
                    "no-creature",
                )
            return b""
        if self.state is LinkState.READY:
            self._notice(now, Level.WARNING, f"{said} while READY: the board reset", "board-reset")
            self._reset_targets(now)
        elif self.state is LinkState.CONFIGURING:
            self._notice(now, Level.INFO, "INIT again: resending CONFIG", "config-resent")
        return self._send_config(now, f"INIT version {version}: sending CONFIG")

    def _refusal(self, version: int) -> str:
        """Why this board must get nothing, in words naming its version; "" if it is fine."""
        module, accepted = self.plan.module, self.plan.accepted_versions
        declared = self.plan.declared_version
        if version not in accepted:
            span = "-".join(str(v) for v in (min(accepted), max(accepted)))
            why = f"board version {version} is not supported (this host speaks versions {span})"
        elif self.plan.needs_dynamixel and version < limits.DYNAMIXEL_MIN_BOARD_VERSION:
            why = (
                "this creature needs version 4 hardware (Dynamixel motors), "
                f"the board reports version {version}"
            )
        elif declared is not None and version != declared:
            why = (
                f"the board reports version {version}, the creature file says version "
                f"{declared} (board_version)"
            )
        else:
            return ""
        return f"module {module}: {why}; nothing sent"

    # ------------------------------------------------------------------ timers
    def due(self, now: float, epoch: float) -> bytes:
        """Heartbeat, CONFIG resend and lost detection: what is due by `now`."""
        if self.state is LinkState.CONFIGURING:
            if now - self._config_sent_at >= self.options.ready_timeout:
                self._notice(
                    now, Level.WARNING, "no READY in time: resending CONFIG", "config-resent"
                )
                self._move(LinkEvent.CONFIG_TIMEOUT, now)
                if self._reopen_first():
                    return b""
                self._config_sent_at = now
                return self.plan.config_line
            return b""
        if self.state is not LinkState.READY:
            return b""
        if self._pings and not self._lost and now - self._pings[0] >= self.options.lost_after:
            self._lost = True
            silent = now - self._pings[0]
            self.events.append(ModuleLost(self.plan.module, now, True, silent))
        if now >= self._next_ping:
            self._next_ping = now + self.options.ping_period
            self._pings.append(now)
            return encode(Ping(int(epoch)))
        return b""

    @property
    def lost(self) -> bool:
        return self._lost

    # ------------------------------------------------------------------ motion
    def set_target(self, wire_pin: str, value: float) -> None:
        """The desired position in the motor's units. The one clamp of a target on its way to
        the wire, whoever set it (the operator, a pose, an animation): nan holds the default."""
        m = self._motors.get(wire_pin)
        if m is not None:
            self.targets[wire_pin] = clamp(value, m.min, m.max, m.default)

    def _reset_targets(self, now: float) -> None:
        """Every target and position back to its motor's default: after an ESTOP or a board
        reset nothing jumps back to where it was before."""
        for m in self.plan.motors:
            self.targets[m.wire_pin] = self._current[m.wire_pin] = m.default
        self.events.append(TargetsReset(self.plan.module, now, tuple(self.targets.items())))

    def frame(self) -> bytes:
        """One POS carrying every motor of this module, smoothed and clamped; b"" if none.

        Smoothing as the reference host does it, once per frame on whole units:
        `current = lround(target * (1 - s) + current * s)`; higher `s` is smoother. Both are
        in range already (set_target clamped the target), so the smoothed value is too.
        """
        if self.state is not LinkState.READY or not self.plan.motors:
            return b""
        positions = []
        current = self._current
        targets = self.targets
        for m in self.plan.motors:
            s = m.smoothing
            cur = lround(targets[m.wire_pin] * (1.0 - s) + current[m.wire_pin] * s)
            current[m.wire_pin] = cur
            positions.append((m.wire_pin, cur))
        self._board_framed = True
        return encode(Pos(tuple(positions)))

    def positions(self) -> dict[str, int]:
        """The last smoothed positions, clamped, as they went on the wire."""
        return dict(self._current)

    def estop(self, now: float, reason: str) -> bytes:
        """ESTOP: the board halts until it is power-cycled; no POS or PING after it, and one
        CONFIG only in answer to an INIT (to learn whether the board came back)."""
        was = self.state
        self._move(LinkEvent.ESTOP, now, f"ESTOP: {reason}")
        self._pings.clear()
        self._lost = False
        # Its next INIT gets one CONFIG, here too: a board halted while READY sends none, so
        # one means it restarted, and a board up for only a moment shows no clock going back.
        self._probe_sent = False
        self._reset_targets(now)
        if was is not LinkState.ESTOPPED:
            self._notice(now, Level.ERROR, f"module {self.plan.module}: {HALTED}", "halted")
        return ESTOP_LINE
