"""The telemetry dashboard: rails, board temperature, PWM motors and Dynamixels, with graphs."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from textual.app import ComposeResult
from textual.containers import Horizontal, Vertical, VerticalScroll
from textual.widgets import Static

from creature_tui.config.model import Safety, Threshold
from creature_tui.session.telemetry import ModuleTelemetry
from creature_tui.ui.graph import Graph

_MISSING = " (not in the last report)"
GRAPH_POINTS = 120  # the newest points a graph shows (a graph is ~20-40 cells wide)
# A periodic reading counts as stale after missing about three of its periods.
STALE_AFTER = {"BoardSensors": 3.5, "MotorSensors": 3.5, "DynamixelSensors": 1.5}
# The session's StaleChanged speaks wire names; last_seen uses message class names.
_BY_WIRE_NAME = {"BSENSE": "BoardSensors", "MSENSE": "MotorSensors", "DSENSE": "DynamixelSensors"}
_KIND_OF = {"temp": "BoardSensors", "rail": "BoardSensors", "motor": "MotorSensors",
            "dxl": "DynamixelSensors"}  # fmt: skip


def level_of(value: float, threshold: Threshold | None) -> str:
    """ "ok", "warning" or "limit" against one of the creature's thresholds."""
    if threshold is None:
        return "ok"
    if value >= threshold.limit:
        return "limit"
    return "warning" if value >= threshold.warning else "ok"


@dataclass(frozen=True, slots=True)
class RowView:
    """What one dashboard row shows: its text, its colour class, the series it graphs."""

    key: str
    text: str
    level: str  # ok | warning | limit | stale | offline
    graphs: tuple[str, ...]


def _worst(*levels: str) -> str:
    order = ("ok", "warning", "limit")
    return max(levels, key=order.index)


def module_rows(snap: ModuleTelemetry, safety: Safety) -> list[RowView]:
    """The rows of one module, in a fixed order: temperature, rails, motors, Dynamixels."""
    rows: list[RowView] = []
    if snap.board is not None:
        t = snap.board.temperature
        level = level_of(t, safety.board_temp_f)
        rows.append(RowView("temp", f"board temp {t:6.1f} °F", level, ("temp",)))
        for rail, (v, a, w) in snap.board.rails.items():
            lvl = level_of(w, safety.motor_power_w) if rail == "MP_IN" else "ok"
            text = f"{rail:<6}{v:6.2f} V {a:6.2f} A {w:6.2f} W"
            rows.append(RowView(f"rail-{rail}", text, lvl, (f"{rail}.W",)))
    if snap.motors is not None:
        for name, (pos, _v, _a, w) in snap.motors.motors.items():
            text = f"{name:<6}pos {pos:6.0f}   {w:6.2f} W"
            rows.append(RowView(f"motor-{name}", text, "ok", (f"{name}.W",)))
    if snap.dynamixels is not None:
        for name, r in snap.dynamixels.servos.items():
            key, graphs = f"dxl-{name}", (f"{name}.temp", f"{name}.load")
            if not r.is_online:
                rows.append(RowView(key, f"{name:<4}OFFLINE", "offline", graphs))
                continue
            pct = safety.load_pct(r.load)
            level = _worst(level_of(r.temperature_f, safety.dynamixel_temp_f),
                           level_of(pct, safety.dynamixel_load_pct))  # fmt: skip
            at = "-" if r.position is None else str(r.position)
            text = (f"{name:<4}{r.temperature_f:5.1f} °F load {pct:5.1f} % "
                    f"{r.voltage_mv / 1000:5.2f} V pos {at:>4}")  # fmt: skip
            rows.append(RowView(key, text, level, graphs))
    return rows


def stale_kinds(snap: ModuleTelemetry, now: float, flagged: Iterable[str] = ()) -> dict[str, float]:
    """Message types overdue at `now` (by age), plus any the session flagged as stale."""
    out = {_BY_WIRE_NAME.get(kind, kind): 0.0 for kind in flagged}
    for kind, limit in STALE_AFTER.items():
        seen = snap.last_seen.get(kind)
        if seen is not None and now - seen > limit:
            out[kind] = now - seen
    return out


class Row(Horizontal):
    """A line of text and its graphs."""

    DEFAULT_CSS = """
    Row { height: 1; }
    Row > .row-text { width: 44; }
    Row > Graph { width: 1fr; margin: 0 1 0 0; }
    Row.-warning > .row-text { color: $warning; text-style: bold; }
    Row.-limit > .row-text { color: $error; text-style: bold reverse; }
    Row.-stale > .row-text { color: $stale-foreground; text-style: italic; }
    Row.-offline > .row-text { color: $error; }
    Row.-warning > Graph { color: $warning; }
    Row.-limit > Graph { color: $error; }
    Row.-offline > Graph, Row.-stale > Graph { color: $stale-foreground; }
    """

    def __init__(self, view: RowView, snap: ModuleTelemetry, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.view = view
        self._first = {name: _points(snap, name) for name in view.graphs}
        for level in ("warning", "limit", "stale", "offline"):
            self.set_class(view.level == level, f"-{level}")

    def compose(self) -> ComposeResult:
        self._composed = True
        yield Static(self.view.text, classes="row-text")
        for name in self.view.graphs:
            yield Graph(self._first[name], id=f"g-{_css_id(name)}")

    _composed = False

    def show(self, view: RowView, snap: ModuleTelemetry) -> None:
        for level in ("warning", "limit", "stale", "offline"):
            self.set_class(view.level == level, f"-{level}")
        if not self._composed:  # mounted this very refresh: compose will use these
            self.view = view
            self._first = {name: _points(snap, name) for name in view.graphs}
            return
        if view != self.view:
            # Fixed size: repaint only. A layout per update costs a whole-screen reflow.
            self.query_one(".row-text", Static).update(view.text, layout=False)
            self.view = view
        for name in view.graphs:
            data = _points(snap, name)
            graph = self.query_one(f"#g-{_css_id(name)}", Graph)
            if graph.data != data:
                graph.data = data


def _points(snap: ModuleTelemetry, name: str) -> tuple[float, ...]:
    series = snap.series.get(name)
    return tuple(v for _t, v in list(series)[-GRAPH_POINTS:]) if series else ()


def _css_id(name: str) -> str:
    return "".join(c if c.isalnum() or c == "-" else "_" for c in name)


class ModuleDashboard(Vertical):
    """One module's readings; rows appear as the board reports them."""

    DEFAULT_CSS = """
    ModuleDashboard { height: auto; }
    ModuleDashboard > .module-title { text-style: bold; color: $accent; height: 1; }
    """

    def __init__(self, module: str, safety: Safety, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.module = module
        self.safety = safety
        self._rows: dict[str, Row] = {}
        self._title = ""

    def compose(self) -> ComposeResult:
        yield Static(f"module {self.module}: no telemetry yet", classes="module-title")

    def show(self, snap: ModuleTelemetry, now: float, flagged: Iterable[str] = ()) -> None:
        stale = stale_kinds(snap, now, flagged)
        title = f"module {self.module}  board v{snap.version or '?'}  {snap.state}"
        if stale:
            title += "  STALE: " + ", ".join(sorted(stale))
        title_widget = self.query_one(".module-title", Static)
        if title != self._title:
            self._title = title
            title_widget.update(title, layout=False)
        previous: Row | None = None
        seen: set[str] = set()
        for view in module_rows(snap, self.safety):
            kind = _KIND_OF[view.key.split("-")[0]]
            if kind in stale and view.level != "offline":
                age = stale[kind]
                view = RowView(view.key, f"{view.text} (stale {age:.0f} s)" if age else
                               f"{view.text} (stale)", "stale", view.graphs)  # fmt: skip
            row = self._rows.get(view.key)
            if row is None:
                row_id = f"row-{self.module}-{_css_id(view.key)}"
                row = self._rows[view.key] = Row(view, snap, id=row_id)
                # Keep the fixed order (temperature, rails, motors, Dynamixels) whatever
                # message arrived first: mount after the last row already shown.
                self.mount(row, after=previous or title_widget)
            else:
                row.show(view, snap)
            previous = row
            seen.add(view.key)
        for key, row in self._rows.items():
            if key not in seen and not row.view.text.endswith(_MISSING):
                # e.g. a servo the last DSENSE left out: say so rather than freeze its values
                old = row.view
                row.show(RowView(key, old.text + _MISSING, "stale", old.graphs), snap)


class Dashboard(VerticalScroll):
    """Every module's telemetry."""

    DEFAULT_CSS = """
    Dashboard { border: round $primary; border-title-color: $primary; }
    """

    def __init__(self, modules: list[str], safety: Safety, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.modules = modules
        self.safety = safety
        self.border_title = "Telemetry"

    def compose(self) -> ComposeResult:
        for m in self.modules:
            yield ModuleDashboard(m, self.safety, id=f"dash-{m}")

    def show(self, snap: ModuleTelemetry, now: float, flagged: Iterable[str] = ()) -> None:
        self.query_one(f"#dash-{snap.module}", ModuleDashboard).show(snap, now, flagged)
