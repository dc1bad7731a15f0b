"""The telemetry store: latest values, bounded history of every series, counters, staleness."""

from __future__ import annotations

import threading
from collections import deque
from dataclasses import dataclass, field

from creature_tui.protocol import (
    BadLineReason,
    BoardSensors,
    DynamixelSensors,
    Init,
    Log,
    MotorSensors,
    Stats,
    Unknown,
)
from creature_tui.session.events import (
    BadLineReceived,
    Direction,
    Event,
    LineIO,
    LinkStateChanged,
    MessageReceived,
    ModuleLost,
    PingMeasured,
)

HISTORY = 600  # points per series: ten minutes of BSENSE, two of DSENSE
Point = tuple[float, float]


@dataclass(slots=True)
class Rtt:
    """PING round trips in seconds."""

    last: float | None = None
    worst: float = 0.0
    total: float = 0.0
    count: int = 0

    @property
    def mean(self) -> float | None:
        return self.total / self.count if self.count else None

    def add(self, rtt: float) -> None:
        self.last = rtt
        self.worst = max(self.worst, rtt)
        self.total += rtt
        self.count += 1


@dataclass(slots=True)
class ModuleTelemetry:
    """Everything known about one module. Read it through TelemetryStore.snapshot()."""

    module: str
    state: str = "disconnected"
    version: int | None = None
    lost: bool = False
    rtt: Rtt = field(default_factory=Rtt)
    lines_in: int = 0
    lines_out: int = 0
    bytes_in: int = 0
    bytes_out: int = 0
    bad_lines: dict[str, int] = field(default_factory=dict)
    unknown_types: dict[str, int] = field(default_factory=dict)
    last_seen: dict[str, float] = field(default_factory=dict)  # message type -> time
    board: BoardSensors | None = None
    motors: MotorSensors | None = None
    dynamixels: DynamixelSensors | None = None
    stats: dict[str, int | float] = field(default_factory=dict)
    stats_delta: dict[str, int | float] = field(default_factory=dict)
    series: dict[str, deque[Point]] = field(default_factory=dict)

    @property
    def bad_total(self) -> int:
        return sum(self.bad_lines.values())

    @property
    def checksum_failures(self) -> int:
        return self.bad_lines.get(BadLineReason.CHECKSUM.value, 0)

    def add_point(self, name: str, t: float, value: float) -> None:
        s = self.series.get(name)
        if s is None:
            s = self.series[name] = deque(maxlen=HISTORY)
        s.append((t, value))

    def copy(self) -> ModuleTelemetry:
        return ModuleTelemetry(
            self.module, self.state, self.version, self.lost,
            Rtt(self.rtt.last, self.rtt.worst, self.rtt.total, self.rtt.count),
            self.lines_in, self.lines_out, self.bytes_in, self.bytes_out,
            dict(self.bad_lines), dict(self.unknown_types), dict(self.last_seen),
            self.board, self.motors, self.dynamixels, dict(self.stats), dict(self.stats_delta),
            {k: deque(v, maxlen=HISTORY) for k, v in self.series.items()},
        )  # fmt: skip


class TelemetryStore:
    """A listener that keeps per-module telemetry; snapshots are safe to read from any thread."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._modules: dict[str, ModuleTelemetry] = {}

    def _mod(self, module: str) -> ModuleTelemetry:
        m = self._modules.get(module)
        if m is None:
            m = self._modules[module] = ModuleTelemetry(module)
        return m

    def snapshot(self, module: str) -> ModuleTelemetry:
        """A private copy of one module's telemetry."""
        with self._lock:
            return self._mod(module).copy()

    def modules(self) -> list[str]:
        with self._lock:
            return sorted(self._modules)

    def on_event(self, event: Event) -> None:
        with self._lock:
            if isinstance(event, MessageReceived):
                self._on_message(self._mod(event.module), event)
            elif isinstance(event, LineIO):
                m = self._mod(event.module)
                if event.direction is Direction.IN:
                    m.lines_in += 1
                    m.bytes_in += len(event.raw) + 1
                else:
                    m.lines_out += 1
                    m.bytes_out += len(event.raw) + 1
            elif isinstance(event, BadLineReceived):
                m = self._mod(event.module)
                key = event.bad.reason.value
                m.bad_lines[key] = m.bad_lines.get(key, 0) + 1
            elif isinstance(event, LinkStateChanged):
                m = self._mod(event.module)
                m.state = event.state.value
                m.version = event.version if event.version is not None else m.version
                m.lost = False
            elif isinstance(event, PingMeasured):
                self._mod(event.module).rtt.add(event.rtt)
            elif isinstance(event, ModuleLost):
                self._mod(event.module).lost = event.lost

    def _on_message(self, m: ModuleTelemetry, event: MessageReceived) -> None:
        msg, t = event.message, event.t
        m.last_seen[type(msg).__name__] = t
        if isinstance(msg, Log):
            return
        if isinstance(msg, Init):
            m.version = msg.version  # known even while no creature file lets the handshake go on
        elif isinstance(msg, BoardSensors):
            m.board = msg
            m.add_point("temp", t, msg.temperature)
            for rail, (v, a, w) in msg.rails.items():
                m.add_point(f"{rail}.V", t, v)
                m.add_point(f"{rail}.A", t, a)
                m.add_point(f"{rail}.W", t, w)
        elif isinstance(msg, MotorSensors):
            m.motors = msg
            for name, (pos, _v, _a, w) in msg.motors.items():
                m.add_point(f"{name}.pos", t, pos)
                m.add_point(f"{name}.W", t, w)
        elif isinstance(msg, DynamixelSensors):
            m.dynamixels = msg
            for name, r in msg.servos.items():
                m.add_point(f"{name}.online", t, 0.0 if r.online is False else 1.0)
                if not r.is_online:
                    continue  # an offline servo's zeros are not readings
                m.add_point(f"{name}.temp", t, r.temperature_f)
                m.add_point(f"{name}.load", t, r.load)
                m.add_point(f"{name}.mV", t, r.voltage_mv)
                if r.position is not None:
                    m.add_point(f"{name}.pos", t, r.position)
        elif isinstance(msg, Stats):
            old = m.stats
            m.stats_delta = {k: v - old[k] for k, v in msg.values.items() if k in old}
            m.stats = dict(msg.values)
        elif isinstance(msg, Unknown):
            m.unknown_types[msg.name] = m.unknown_types.get(msg.name, 0) + 1
