"""What the engine needs to drive one module: plain, picklable data derived from the creature."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from creature_tui.protocol import limits
from creature_tui.protocol.positions import lround


@dataclass(frozen=True, slots=True)
class MotorPlan:
    """One motor as the frame sender sees it: wire pin, range, smoothing and default.

    `smoothing` is in [0, 1] (the loader's check): a smoothed position then stays between
    its clamped target and the last position, so the link's one clamp covers frames too.
    """

    wire_pin: str
    min: int
    max: int
    smoothing: float
    default: int
    inverted: bool = False

    def from_fraction(self, fraction: float) -> int:
        """0..1 of the range (held to it), `inverted` applied, rounded as frames round; nan
        gives the default."""
        if isinstance(fraction, float) and math.isnan(fraction):  # isnan overflows on a huge int
            return self.default
        f = min(1.0, max(0.0, fraction))
        if self.inverted:
            f = 1.0 - f
        return lround(self.min + f * (self.max - self.min))


@dataclass(frozen=True, slots=True)
class ModulePlan:
    """One module: its motors (in CONFIG order), its CONFIG line, what it needs of the board."""

    module: str
    port: str
    motors: tuple[MotorPlan, ...] = ()
    config_line: bytes = b""  # the encoded CONFIG, b"" when the creature has no motors here
    needs_dynamixel: bool = False
    accepted_versions: tuple[int, ...] = (3, 4)
    prefer_serial: str | None = field(default=None)  # USB serial number to prefer on reconnect
    declared_version: int | None = None  # the creature file's board_version for this module


@dataclass(frozen=True, slots=True)
class EngineOptions:
    """Timings of the handshake, heartbeat and frames (seconds), and the engine's priority."""

    frame_period: float = 1.0 / limits.FRAME_HZ
    ping_period: float = 1.0
    lost_after: float = 3.0
    ready_timeout: float = 2.0  # resend CONFIG if READY does not follow
    reconnect_backoff: tuple[float, ...] = (0.1, 0.25, 0.5, 1.0, 2.0)
    # A reopen (ModuleLink.wants_reopen) keeps the port closed this long: the board must see
    # it closed, and the firmware looks at its USB connection every 100 ms.
    reopen_gap: float = 0.25
    flush_every: float = 0.01  # batch events to the session this often
    # Ask for SCHED_FIFO for the engine's thread where the OS lets this user have it; where
    # it does not, the engine runs as it is, never an error (see session/realtime.py).
    realtime: bool = True
