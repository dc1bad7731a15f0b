"""The motors panel: one row per motor of the creature, named as the creature names it."""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING

from rich.text import Text
from textual.app import ComposeResult
from textual.containers import VerticalScroll
from textual.widgets import Static

from creature_tui.config.model import Safety
from creature_tui.session.telemetry import ModuleTelemetry
from creature_tui.ui.board import level_of, stale_kinds
from creature_tui.ui.graph import Scale, by_time, cells_text
from creature_tui.ui.slider import Columns, MotorSlider, MotorSpec

if TYPE_CHECKING:
    from creature_tui.config.model import Creature

NO_CREATURE = (
    "No creature file: telemetry and logs work, but the motors need one.\n"
    "Start with --config CREATURE.yaml (see --demo for a worked example)."
)
# A row's sensed value, the series its graph draws (None: the commanded values), its health.
Health = tuple[float | None, "Sequence[tuple[float, float]] | None", tuple[str, str]]
COMMANDED_POINTS = 240  # a minute of commanded values at the console's 4 Hz
_EXTRA_STYLE = {"warning": "bold yellow", "limit": "bold red reverse", "stale": "dim italic",
                "offline": "red"}  # fmt: skip


def motor_specs(creature: Creature | None) -> list[MotorSpec]:
    """A row spec per motor, in file order."""
    if creature is None:
        return []
    return [MotorSpec(m.module, m.wire_pin, m.name, f"{m.module}/{m.wire_pin}", m.unit,
                      m.min, m.max, m.default_value, m.inverted)
            for m in creature.motors]  # fmt: skip


class MotorsHeader(Static):
    """The column names, aligned with the rows; it says what `┼` and the graph mean."""

    DEFAULT_CSS = "MotorsHeader { height: 1; color: $text-muted; text-style: bold; }"

    def __init__(self, name_width: int, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.name_width = name_width

    def render(self) -> Text:
        c = Columns.fit(self.content_size.width, self.name_width)
        target = ("target (┼ default)" if c.bar >= 18 else
                  "target ┼=default" if c.bar >= 16 else "┼=default")  # fmt: skip
        graph = "position, 60 s" if c.graph >= 14 else "60 s"
        parts = [("motor", c.name), ("pin", c.where), ("cmd".rjust(c.cmd), c.cmd),
                 ("sensed".rjust(c.sensed), c.sensed), (target, c.bar),
                 (graph, c.graph), ("temp load".rjust(c.extra), c.extra)]  # fmt: skip
        text = " ".join(p.ljust(w)[:w] for p, w in parts if w)
        return Text(text, no_wrap=True, overflow="crop")


class SlidersPanel(VerticalScroll, can_focus=False):
    """Rows for every motor; `update_locks` enables them per module state."""

    DEFAULT_CSS = """
    SlidersPanel { border: round $primary; border-title-color: $primary; height: auto;
                   max-height: 100%; padding: 0 1; }
    SlidersPanel > .motors-note { color: $text-muted; }
    """

    def __init__(self, specs: Iterable[MotorSpec], safety: Safety | None = None,
                 **kwargs: object) -> None:  # fmt: skip
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.specs = list(specs)
        self.safety = safety or Safety()
        self.border_title = "Motors  (v)"
        self.name_width = min(14, max([len(s.name) for s in self.specs] + [5]))
        self._commanded: dict[tuple[str, str], deque[tuple[float, float]]] = {
            s.key: deque(maxlen=COMMANDED_POINTS) for s in self.specs
        }
        self._rows: list[MotorSlider] = []

    def compose(self) -> ComposeResult:
        if not self.specs:
            yield Static(NO_CREATURE, classes="motors-note", id="no-creature")
            return
        lock = Static("", classes="motors-note", id="motors-lock")
        lock.display = False
        yield lock
        yield MotorsHeader(self.name_width, id="motors-header")
        self._rows = [MotorSlider(spec, disabled=True, id=_slider_id(spec),
                                  name_width=self.name_width) for spec in self.specs]  # fmt: skip
        yield from self._rows

    def slider(self, module: str, wire_pin: str) -> MotorSlider:
        return self.query_one(f"#{_slider_id_for(module, wire_pin)}", MotorSlider)

    def sliders(self) -> list[MotorSlider]:
        return list(self._rows)  # kept from compose: a DOM query each redraw cost more

    def show(self, snap: ModuleTelemetry, now: float, flagged: Iterable[str] = ()) -> None:
        """Sensed values, graphs and Dynamixel health for one module's rows."""
        stale = stale_kinds(snap, now, flagged)
        for s in self.sliders():
            if s.spec.module != snap.module:
                continue
            self._commanded[s.spec.key].append((now, float(s.value)))
            if s.spec.dynamixel:
                s.sensed, series, extra = self._dynamixel(snap, s.spec, stale)
            else:
                s.sensed, series, extra = self._servo(snap, s.spec, stale)
            if series is None:  # no sensed position: graph what was commanded
                series = self._commanded[s.spec.key]
            scale = Scale(s.spec.min, s.spec.max, s.spec.unit)
            cols = s.columns
            s.show_health(cells_text(_held(by_time(series, now, cols.graph)), scale), extra)

    def _servo(self, snap: ModuleTelemetry, spec: MotorSpec, stale: dict[str, float]) -> Health:
        # MSENSE comes from version 2 boards only: elsewhere a servo has no sensed position.
        name = f"M{spec.wire_pin}"
        reading = snap.motors.motors.get(name) if snap.motors is not None else None
        if reading is None:
            return None, None, ("", "")
        if "MotorSensors" in stale:
            return reading[0], snap.series.get(f"{name}.pos"), ("stale", _EXTRA_STYLE["stale"])
        return reading[0], snap.series.get(f"{name}.pos"), (f"{reading[3]:.2f} W", "")

    def _dynamixel(self, snap: ModuleTelemetry, spec: MotorSpec, stale: dict[str, float]) -> Health:
        if snap.dynamixels is None:
            return None, None, ("", "")
        r = snap.dynamixels.servos.get(spec.wire_pin)
        if r is None:  # the last DSENSE left it out: say so, rather than freeze old values
            return None, None, ("no report", _EXTRA_STYLE["stale"])
        if not r.is_online:
            return None, None, ("OFFLINE", _EXTRA_STYLE["offline"])
        sensed = None if r.position is None else float(r.position)
        series = snap.series.get(f"{spec.wire_pin}.pos")
        if "DynamixelSensors" in stale:
            return sensed, series, ("stale", _EXTRA_STYLE["stale"])
        pct = self.safety.load_pct(r.load)
        level = max(level_of(r.temperature_f, self.safety.dynamixel_temp_f),
                    level_of(pct, self.safety.dynamixel_load_pct),
                    key=("ok", "warning", "limit").index)  # fmt: skip
        return (
            sensed,
            series,
            (f"{r.temperature_f:3.0f}°F {pct:3.0f}%", _EXTRA_STYLE.get(level, "")),
        )

    def update_locks(self, ready: dict[str, bool], estopped: bool, replay: bool = False) -> None:
        """Enable the rows of READY modules; lock them all after ESTOP and in a replay."""
        if not self.specs:
            return
        for s in self.sliders():
            s.disabled = replay or estopped or not ready.get(s.spec.module, False)
        if replay:
            note = "Replay: the sliders show the recorded targets."
        elif estopped:
            note = "Locked: ESTOP."
        elif not any(ready.values()):
            note = "Locked until a module is READY."
        else:
            note = ""
        lock = self.query_one("#motors-lock", Static)
        if str(lock.content) != note:  # only on a change: each update reflows the panel
            lock.update(note)
            lock.display = bool(note)


def _held(cells: list[float | None]) -> list[float | None]:
    """Empty cells after a value keep it: a target holds until the next one."""
    last: float | None = None
    out = []
    for v in cells:
        last = v if v is not None else last
        out.append(last)
    return out


def _slider_id(spec: MotorSpec) -> str:
    return _slider_id_for(spec.module, spec.wire_pin)


def _slider_id_for(module: str, wire_pin: str) -> str:
    return f"slider-{module}-{wire_pin}"
