"""Export: the telemetry series of a recording as one CSV table, one column per series."""

from __future__ import annotations

import csv
import datetime as dt
from pathlib import Path
from typing import Literal

from creature_tui.errors import RecordingError
from creature_tui.protocol import BoardSensors, DynamixelSensors, MotorSensors
from creature_tui.record.replay import ReplaySession
from creature_tui.session.events import Event, MessageReceived
from creature_tui.session.telemetry import ModuleTelemetry, TelemetryStore

Fill = Literal["forward", "blank"]
_TELEMETRY = (BoardSensors, MotorSensors, DynamixelSensors)


class _SinkModule(ModuleTelemetry):
    """Hands every point to the collector instead of keeping a bounded history."""

    sink: dict[str, float]

    def add_point(self, name: str, t: float, value: float) -> None:
        self.sink[f"{self.module}.{name}"] = value


class SeriesCollector(TelemetryStore):
    """A TelemetryStore whose points become table rows: the series names are the store's own.

    One row per telemetry message (BSENSE, MSENSE, DSENSE): (t, {column: value}).
    """

    def __init__(self) -> None:
        super().__init__()
        self.accepts = frozenset({MessageReceived})  # only telemetry messages make rows
        self.rows: list[tuple[float, dict[str, float]]] = []
        self.columns: dict[str, None] = {}  # first-seen order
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
        if not (isinstance(event, MessageReceived) and isinstance(event.message, _TELEMETRY)):
            return
        self._current.clear()
        super().on_event(event)
        if self._current:
            point = dict(self._current)
            self.columns.update(dict.fromkeys(point))
            self.rows.append((event.t, point))


def _columns(names: dict[str, None]) -> list[str]:
    """Series grouped by module, in the order they first appeared within it."""
    return sorted(names, key=lambda n: n.split(".", 1)[0])


def export_csv(recording: Path | str, out: Path | str, *, fill: Fill = "forward") -> int:
    """Write the recording's telemetry as CSV; returns the number of data rows written.

    Columns: `t` (seconds since the recording started), `utc` (wall-clock time, ISO 8601),
    then one per series (`A.temp`, `A.VBUS.V`, `A.M0.pos`, `A.D1.load`, …). One row per
    telemetry message; cells the message did not carry hold the latest earlier value
    (`fill="forward"`) or stay empty (`fill="blank"`, for pandas' own ffill/interpolate).
    Raises RecordingError when the recording cannot be read or the CSV cannot be written.
    """
    replay = ReplaySession(recording, speed=0)
    collector = SeriesCollector()
    replay.subscribe(collector)
    replay.play_all()
    columns = _columns(collector.columns)
    t0 = replay.header.t0
    started = _started(replay.header.started)
    try:
        with Path(out).open("w", newline="", encoding="utf-8") as f:
            writer = csv.writer(f)
            writer.writerow(["t", "utc", *columns])
            latest: dict[str, float] = {}
            for t, point in collector.rows:
                rel = t - t0
                if fill == "forward":
                    latest.update(point)
                    values = latest
                else:
                    values = point
                utc = (started + dt.timedelta(seconds=rel)).isoformat(timespec="milliseconds")
                cells = ["" if (v := values.get(c)) is None else v for c in columns]
                writer.writerow([f"{rel:.6f}", utc, *cells])
    except OSError as err:
        raise RecordingError(f"cannot write {out}: {err.strerror or err}") from err
    return len(collector.rows)


def _started(text: str) -> dt.datetime:
    try:
        return dt.datetime.fromisoformat(text)
    except ValueError:
        return dt.datetime.fromtimestamp(0, dt.UTC)
