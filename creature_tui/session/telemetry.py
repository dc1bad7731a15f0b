"""The telemetry store: latest values, bounded history of every series, counters, staleness."""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any, TypeVar

from creature_tui.errors import RemoteProtocolError
from creature_tui.protocol import (
    BadField,
    BadLineReason,
    BoardSensors,
    DynamixelSensors,
    Init,
    Log,
    MotorSensors,
    Pos,
    Stats,
    Unknown,
    parse_host_line,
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
from creature_tui.session.ingest import LineCounts

HISTORY = 600  # points per series: ten minutes of BSENSE, two of DSENSE
# Commanded targets, from the POS lines the host sent (50 a second while armed): a point when
# a target changes, at most one per TARGET_EVERY_S (the latest value always kept), so five
# minutes of constant motion fit and a motor at rest costs nothing.
TARGET_HISTORY = 3000
TARGET_EVERY_S = 0.1
Point = tuple[float, float]


COUNTER_WRAP = 1 << 32  # the board's counters are 32-bit (PROTOCOL.md): they wrap to 0
# A counter that went backwards wrapped when what it gained across the wrap is at most this,
# far more than any counter gains between two STATS (20 s); else the board restarted them.
MAX_GAIN = 1 << 30
GAUGES = frozenset({"HEAP_FREE", "TEMP"})  # they go up and down: no sign of a reset


def counter_changes(
    old: Mapping[str, int | float], new: Mapping[str, int | float]
) -> tuple[dict[str, int | float], bool]:
    """Each value's change from one STATS to the next (names in both), and whether the board
    reset in between: a counter that went backwards further than a wrap explains. After a
    reset no change is known, so the changes are then empty. Never raises (nan, inf)."""
    changes: dict[str, int | float] = {}
    for name, value in new.items():
        before = old.get(name)
        if before is None:
            continue
        change = value - before
        if change < 0 and name not in GAUGES and type(value) is int and type(before) is int:
            change += COUNTER_WRAP
            if change > MAX_GAIN:
                return {}, True
        changes[name] = change
    return changes, False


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
    stats_reset: bool = False  # the latest STATS went backwards: the board reset, no change known
    series: dict[str, deque[Point]] = field(default_factory=dict)
    bad_fields: int = 0  # fields of sensor and STATS lines that did not parse
    last_bad_field: str | None = None  # the latest of them and why ("DSENSE D1: load ...")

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

    def add_target(self, name: str, t: float, value: float) -> None:
        """A commanded target: held until its next point, so an unchanged one adds none."""
        s = self.series.get(name)
        if s is None:
            s = self.series[name] = deque(maxlen=TARGET_HISTORY)
        elif s[-1][1] == value:
            return
        elif len(s) > 1 and s[-1][0] - s[-2][0] < TARGET_EVERY_S:
            # The newest point moves on with the target until it is a tenth past the one
            # before it; then it stays, and the next change starts a new one.
            s[-1] = (t, value)
            return
        s.append((t, value))

    def copy(self) -> ModuleTelemetry:
        return ModuleTelemetry(
            self.module, self.state, self.version, self.lost,
            Rtt(self.rtt.last, self.rtt.worst, self.rtt.total, self.rtt.count),
            self.lines_in, self.lines_out, self.bytes_in, self.bytes_out,
            dict(self.bad_lines), dict(self.unknown_types), dict(self.last_seen),
            self.board, self.motors, self.dynamixels, dict(self.stats), dict(self.stats_delta),
            self.stats_reset, {k: deque(v, maxlen=v.maxlen) for k, v in self.series.items()},
            self.bad_fields, self.last_bad_field,
        )  # fmt: skip


_COUNTED: frozenset[type] = frozenset(
    {MessageReceived, BadLineReceived, LinkStateChanged, PingMeasured, ModuleLost}
)


class TelemetryStore:
    """A listener that keeps per-module telemetry; snapshots are safe to read from any thread.

    Lines and bytes come from `counts` (module -> its Ingest's LineCounts, as a Session
    passes them), so the store takes only the lines the host sent; without `counts` it
    counts LineIO. The POS lines the host sent become each pin's `<pin>.target` series
    (`M0.target`, `D1.target`): what the board was told, against what it reports.
    """

    def __init__(self, counts: Mapping[str, LineCounts] | None = None) -> None:
        self._lock = threading.Lock()
        self._modules: dict[str, ModuleTelemetry] = {}
        self._counts = counts
        self.accepts: frozenset[type] = _COUNTED | {LineIO}
        self.received_lines = counts is None  # with counts: only the lines sent (POS)
        self._handlers: dict[type, Callable[[Any], None] | None] = {
            MessageReceived: self._on_received,
            LineIO: self._on_line if counts is None else None,
            BadLineReceived: self._on_bad,
            LinkStateChanged: self._on_link,
            PingMeasured: self._on_ping,
            ModuleLost: self._on_lost,
        }

    def _mod(self, module: str) -> ModuleTelemetry:
        m = self._modules.get(module)
        if m is None:
            m = self._modules[module] = ModuleTelemetry(module)
        return m

    def snapshot(self, module: str) -> ModuleTelemetry:
        """A private copy of one module's telemetry."""
        with self._lock:
            snap = self._mod(module).copy()
        c = self._counts.get(module) if self._counts is not None else None
        if c is not None:
            snap.lines_in, snap.bytes_in = c.lines_in, c.bytes_in
            snap.lines_out, snap.bytes_out = c.lines_out, c.bytes_out
        return snap

    def modules(self) -> list[str]:
        with self._lock:
            names = set(self._modules)
        if self._counts is not None:  # a module is known once a line went either way
            names.update(m for m, c in self._counts.items() if c.lines_in or c.lines_out)
        return sorted(names)

    def on_event(self, event: Event) -> None:
        if (
            isinstance(event, MessageReceived)
            and type(event.message) is Log
            and self._on_log(event)
        ):
            return  # most of a flood
        if type(event) is LineIO:
            pos = _pos(event.raw) if event.direction is Direction.OUT else None
            if pos is not None:  # parsed outside the lock
                with self._lock:
                    self._on_pos(event, pos)
            if self._counts is not None:
                return  # the Ingests count lines
        kind = type(event)
        handler = self._handlers.get(kind, _UNSEEN)
        if handler is _UNSEEN:  # a subclass of an event type: handled as its base
            handler = self._handlers[kind] = next(
                (self._handlers[b] for b in kind.__mro__ if self._handlers.get(b)), None
            )
        if handler is not None:
            with self._lock:
                handler(event)

    def _on_received(self, event: MessageReceived) -> None:
        self._on_message(self._mod(event.module), event)

    def _on_log(self, event: MessageReceived) -> bool:
        """A LOG message's whole effect, its arrival time, without the lock when it can be:
        setting an existing key is one step a snapshot's copy never sees half done."""
        m = self._modules.get(event.module)
        if m is None or _LOG not in m.last_seen:
            return False
        m.last_seen[_LOG] = event.t
        return True

    def _on_line(self, event: LineIO) -> None:
        m = self._mod(event.module)
        if event.direction is Direction.IN:
            m.lines_in += 1
            m.bytes_in += len(event.raw) + 1
        else:
            m.lines_out += 1
            m.bytes_out += len(event.raw) + 1

    def _on_pos(self, event: LineIO, pos: Pos) -> None:
        add = self._mod(event.module).add_target
        for pin, value in pos.positions:
            add(_target_name(pin), event.t, value)

    def _on_bad(self, event: BadLineReceived) -> None:
        m = self._mod(event.module)
        key = event.bad.reason.value
        m.bad_lines[key] = m.bad_lines.get(key, 0) + 1

    def _on_link(self, event: LinkStateChanged) -> None:
        m = self._mod(event.module)
        m.state = event.state.value
        m.version = event.version if event.version is not None else m.version
        m.lost = False

    def _on_ping(self, event: PingMeasured) -> None:
        self._mod(event.module).rtt.add(event.rtt)

    def _on_lost(self, event: ModuleLost) -> None:
        self._mod(event.module).lost = event.lost

    def _on_message(self, m: ModuleTelemetry, event: MessageReceived) -> None:
        msg, t = event.message, event.t
        m.last_seen[type(msg).__name__] = t
        if isinstance(msg, Log):
            return
        add = m.add_point
        bad: tuple[BadField, ...] = getattr(msg, "bad_fields", ())
        if bad:
            m.bad_fields += len(bad)
            m.last_bad_field = f"{_WIRE[type(msg)]} {bad[-1].reason}"
        if isinstance(msg, Init):
            m.version = msg.version  # known even while no creature file lets the handshake go on
        elif isinstance(msg, BoardSensors):
            m.board = _keep_good(m.board, msg)  # points: only what came this time
            if msg.temperature is not None:
                add("temp", t, msg.temperature)
            for rail, (v, a, w) in msg.rails.items():
                nv, na, nw = _names(rail, _RAIL)
                add(nv, t, v)
                add(na, t, a)
                add(nw, t, w)
        elif isinstance(msg, MotorSensors):
            m.motors = _keep_good(m.motors, msg)
            for name, (pos, _v, _a, w) in msg.motors.items():
                npos, nw = _names(name, _MOTOR)
                add(npos, t, pos)
                add(nw, t, w)
        elif isinstance(msg, DynamixelSensors):
            m.dynamixels = _keep_good(m.dynamixels, msg)
            for name, r in msg.servos.items():
                n_online, n_temp, n_load, n_mv, n_pos = _names(name, _SERVO)
                add(n_online, t, 0.0 if r.online is False else 1.0)
                if not r.is_online:
                    continue  # an offline servo's zeros are not readings
                add(n_temp, t, r.temperature_f)
                add(n_load, t, r.load)
                add(n_mv, t, r.voltage_mv)
                if r.position is not None:
                    add(n_pos, t, r.position)
        elif isinstance(msg, Stats):
            m.stats_delta, m.stats_reset = counter_changes(m.stats, msg.values)
            kept = {b.name: m.stats[b.name] for b in bad if b.name in m.stats}
            m.stats = kept | dict(msg.values)  # a bad counter shows its last good value
        elif isinstance(msg, Unknown):
            m.unknown_types[msg.name] = m.unknown_types.get(msg.name, 0) + 1


_WIRE: dict[type, str] = {
    BoardSensors: "BSENSE", MotorSensors: "MSENSE", DynamixelSensors: "DSENSE", Stats: "STATS"
}  # fmt: skip
_READINGS = {BoardSensors: "rails", MotorSensors: "motors", DynamixelSensors: "servos"}
_Sensors = TypeVar("_Sensors", BoardSensors, MotorSensors, DynamixelSensors)


def _keep_good(old: _Sensors | None, new: _Sensors) -> _Sensors:
    """`new`, where a field was bad, with that reading's last good value (its series keeps no
    point for it); `bad_fields` still says which readings did not come this time."""
    if old is None or not new.bad_fields:
        return new
    kind = _READINGS[type(new)]
    before: Mapping[str, Any] = getattr(old, kind)
    kept = {b.name: before[b.name] for b in new.bad_fields if b.name in before}
    changes: dict[str, Any] = {kind: kept | dict(getattr(new, kind))}
    if isinstance(new, BoardSensors) and new.temperature is None:
        changes["temperature"] = getattr(old, "temperature", None)
    return replace(new, **changes)


def _pos(raw: bytes) -> Pos | None:
    """A POS line the host sent, checked as the board checks it; None for any other line."""
    if not raw.startswith(b"POS\t"):  # PING, CONFIG or a bell: cheap to tell apart
        return None
    try:
        message = parse_host_line(raw)
    except RemoteProtocolError:
        return None
    return message if isinstance(message, Pos) else None


_TARGET_NAMES: dict[str, str] = {}


def _target_name(pin: str) -> str:
    """`M0.target` for PWM pin "0", `D1.target` for a Dynamixel (the series' own pin names)."""
    name = _TARGET_NAMES.get(pin)
    if name is None:
        name = _TARGET_NAMES[pin] = f"{pin if pin.startswith('D') else 'M' + pin}.target"
    return name


_LOG = Log.__name__
_RAIL = (".V", ".A", ".W")
_MOTOR = (".pos", ".W")
_SERVO = (".online", ".temp", ".load", ".mV", ".pos")
_NAMES: dict[tuple[str, tuple[str, ...]], tuple[str, ...]] = {}
_UNSEEN: Any = object()


def _names(name: str, suffixes: tuple[str, ...]) -> tuple[str, ...]:
    """The series names of one rail, motor or servo, built once (a sensor flood repeats them)."""
    key = (name, suffixes)
    names = _NAMES.get(key)
    if names is None:
        names = _NAMES[key] = tuple(name + s for s in suffixes)
    return names
