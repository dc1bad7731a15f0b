"""Export: a recording's telemetry and commanded positions, one CSV row per timestamp."""

from __future__ import annotations

import csv
import datetime as dt
import re
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, Literal

from creature_tui.config.model import Creature, Motor, MotorKind
from creature_tui.errors import RecordingError
from creature_tui.protocol import BoardSensors, DynamixelSensors, MotorSensors
from creature_tui.record.commanded import Commanded
from creature_tui.record.replay import ReplaySession
from creature_tui.session.events import Direction, Event, LineIO, MessageReceived, Notice
from creature_tui.session.telemetry import ModuleTelemetry, TelemetryStore

Fill = Literal["forward", "blank"]
_TELEMETRY = (BoardSensors, MotorSensors, DynamixelSensors)
_PIN_SERIES = re.compile(r"(?:M|D)\d+")  # the store's names for a motor's series: M0, D1
_BAD_ROWS = ("replay-bad-row", "replay-truncated")


class _SinkModule(ModuleTelemetry):
    """Hands every point to the collector instead of keeping a bounded history."""

    sink: dict[str, float]

    def add_point(self, name: str, t: float, value: float) -> None:
        self.sink[f"{self.module}.{name}"] = value


def series_pin(wire_pin: str) -> str:
    """The telemetry store's name for a pin: `M0` for PWM pin 0 (MSENSE), `D1` as it is."""
    return wire_pin if wire_pin.startswith("D") else f"M{wire_pin}"


class SeriesCollector(TelemetryStore):
    """A TelemetryStore whose points become table rows: the series names are the store's own.

    One row per timestamp, (t, {column: value}): messages read at the same moment (MSENSE
    and DSENSE from one read) share it. Each row also carries the position last commanded
    to every pin (`A.M0.target`, `A.D1.target`), from the host's POS lines.
    """

    def __init__(self) -> None:
        super().__init__()
        self.accepts = frozenset({MessageReceived, LineIO})
        self.rows: dict[float, dict[str, float]] = {}  # by time, in first-seen order
        self.columns: dict[str, None] = {}  # first-seen order
        self.commanded = Commanded()
        self._targets: dict[str, float] = {}
        self._current: dict[str, float] = {}

    def _mod(self, module: str) -> ModuleTelemetry:
        # The store's naming of series is reused exactly by giving it modules that sink.
        m = self._modules.get(module)
        if m is None:
            sink = _SinkModule(module)
            sink.sink = self._current
            m = self._modules[module] = sink
        return m

    def on_event(self, event: Event) -> None:
        if isinstance(event, LineIO):
            if event.direction is Direction.OUT:
                for pin, value in self.commanded.sent(event.module, event.raw).items():
                    self._targets[f"{event.module}.{series_pin(pin)}.target"] = value
            return
        if not (isinstance(event, MessageReceived) and isinstance(event.message, _TELEMETRY)):
            return
        self._current.clear()
        super().on_event(event)
        if self._current:
            point = self.rows.setdefault(event.t, {})
            point.update(self._targets)
            point.update(self._current)
            self.columns.update(dict.fromkeys(self._targets))
            self.columns.update(dict.fromkeys(self._current))


class _BadRows:
    """Hears the replay's notices about skipped rows."""

    accepts = frozenset({Notice})

    def __init__(self, warn: Callable[[str], None]) -> None:
        self.warn = warn

    def on_event(self, event: Event) -> None:
        if isinstance(event, Notice) and event.kind in _BAD_ROWS:
            self.warn(event.text)


def column_names(columns: Iterable[str], creature: Creature | None) -> dict[str, str]:
    """Each series' CSV name, in column order: board series by module first, then each
    motor of the creature (file order) by its id (`jaw.target`, `jaw.pos`), then pins the
    creature does not name, by pin (`A.M4.pos`)."""
    by_pin: dict[tuple[str, str], Motor] = {}
    for m in creature.motors if creature is not None else ():
        by_pin[(m.module, series_pin(m.wire_pin))] = m
    order = {m.id: i for i, m in enumerate(by_pin.values())}
    board, motors, pins = [], [], []
    for column in columns:
        module, pin, rest = [*column.split(".", 2), "", ""][:3]
        motor = by_pin.get((module, pin)) if rest and _PIN_SERIES.fullmatch(pin) else None
        if motor is not None:
            motors.append((order[motor.id], rest != "target", column, f"{motor.id}.{rest}"))
        elif rest and _PIN_SERIES.fullmatch(pin):
            pins.append((module, pin, column))
        else:
            board.append((module, column))
    names = {c: c for _, c in sorted(board, key=lambda b: b[0])}
    for *_, column, name in sorted(motors, key=lambda x: (x[0], x[1])):
        names[column] = name if name not in names.values() else column
    names.update({c: c for _m, _p, c in sorted(pins, key=lambda p: p[0])})
    return names


def export_csv(
    recording: Path | str,
    out: Path | str,
    *,
    fill: Fill = "forward",
    creature: Creature | None = None,
    warn: Callable[[str], None] | None = None,
) -> int:
    """Write the recording's telemetry as CSV; returns the number of data rows written.

    Columns: `t` (seconds since the recording started), `utc` (wall-clock time, ISO 8601),
    then one per series (see `column_names`). Cells a row did not carry hold the latest
    earlier value (`fill="forward"`) or stay empty (`fill="blank"`); targets always hold
    the latest commanded value. With a creature (`creature`, else the one the recording's
    header describes) the motors' module and pin go to `<out stem>.motors.csv`.
    Rows the recording could not give are skipped, each told to `warn`.
    Raises RecordingError when the recording cannot be read or the CSV cannot be written.
    """
    replay = ReplaySession(recording, speed=0, creature=creature)
    collector = SeriesCollector()
    replay.subscribe(collector)
    if warn is not None:
        replay.subscribe(_BadRows(lambda text: warn(f"{recording}: {text}")))
    replay.play_all()
    names = column_names(collector.columns, replay.creature)
    try:
        with Path(out).open("w", newline="", encoding="utf-8") as f:
            _write_rows(csv.writer(f), collector, names, replay, fill)
        if replay.creature is not None:
            write_motors(motors_path(out), replay.creature)
    except OSError as err:
        raise RecordingError(f"cannot write {out}: {err.strerror or err}") from err
    return len(collector.rows)


def _write_rows(writer: Any, collector: SeriesCollector, names: dict[str, str],
                replay: ReplaySession, fill: Fill) -> None:  # fmt: skip
    writer.writerow(["t", "utc", *names.values()])
    t0, started = replay.header.t0, _started(replay.header.started)
    latest: dict[str, float] = {}
    for t, point in collector.rows.items():
        rel = t - t0
        if fill == "forward":
            latest.update(point)
            values = latest
        else:
            values = point
        cells = ["" if (v := values.get(c)) is None else v for c in names]
        writer.writerow([f"{rel:.6f}", _utc(started, rel), *cells])


def motors_path(out: Path | str) -> Path:
    """Where the motor table goes: `bench.csv` -> `bench.motors.csv`."""
    return Path(out).with_suffix(".motors.csv")


def write_motors(path: Path, creature: Creature) -> None:
    """One row per motor: the id its columns carry, and where it is wired."""
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(["id", "name", "module", "pin", "type", "min", "max", "unit"])
        for m in creature.motors:
            pin = m.pin if m.kind is MotorKind.SERVO else m.wire_pin
            writer.writerow([m.id, m.name, m.module, pin, m.kind.value, m.min, m.max, m.unit])


def _utc(started: dt.datetime, rel: float) -> str:
    try:
        return (started + dt.timedelta(seconds=rel)).isoformat(timespec="milliseconds")
    except OverflowError:  # a header `started` near the end of the calendar
        return ""


def _started(text: str) -> dt.datetime:
    try:
        return dt.datetime.fromisoformat(text)
    except ValueError:
        return dt.datetime.fromtimestamp(0, dt.UTC)
