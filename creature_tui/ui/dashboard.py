"""The telemetry dashboard: rails, board temperature, PWM motors and Dynamixels, with graphs."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from rich.text import Text
from textual.app import ComposeResult
from textual.containers import VerticalScroll
from textual.widget import Widget

from creature_tui.config.model import Safety, Threshold
from creature_tui.session.telemetry import ModuleTelemetry
from creature_tui.ui.graph import bars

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
        if t is not None:  # None: no TEMP field has parsed yet
            level = level_of(t, safety.board_temp_f)
            rows.append(RowView("temp", f"board temp {t:6.1f} °F", level, ("temp",)))
        for rail, (v, a, w) in snap.board.rails.items():
            lvl = level_of(w, safety.motor_power_w) if rail == "MP_IN" else "ok"
            text = f"{rail:<6}{v:5.2f} V {a:5.2f} A {w:5.2f} W"
            rows.append(RowView(f"rail-{rail}", text, lvl, (f"{rail}.W",)))
    if snap.motors is not None:
        for name, (pos, _v, _a, w) in snap.motors.motors.items():
            text = f"{name:<6}pos {pos:5.0f}  {w:5.2f} W"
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
            # 31 cells, so that the text fits beside its graphs on an 80-column terminal
            text = (f"{name:<4}{r.temperature_f:5.1f}°F {pct:3.0f}% "
                    f"{r.voltage_mv / 1000:4.1f}V pos {at:>4}")  # fmt: skip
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


def _points(snap: ModuleTelemetry, name: str) -> tuple[float, ...]:
    series = snap.series.get(name)
    return tuple(v for _t, v in list(series)[-GRAPH_POINTS:]) if series else ()


_ORDER = {"temp": 0, "rail": 1, "motor": 2, "dxl": 3}
_LEVELS = ("warning", "limit", "stale", "offline")


class ModuleDashboard(Widget):
    """One module's readings as a single rendered block: a title, then a line per reading.

    One widget, not a widget per row and graph: under a flood every value changes at
    each refresh, and forty small widgets repainting at once held the UI for tens of ms.
    Rows appear as the board reports them and stay, in a fixed order.
    """

    COMPONENT_CLASSES = {
        "dash--title", "dash--graph", *(f"dash--{level}" for level in _LEVELS),
    }  # fmt: skip
    DEFAULT_CSS = """
    ModuleDashboard { height: auto; }
    ModuleDashboard > .dash--title { text-style: bold; color: $accent; }
    ModuleDashboard > .dash--graph { color: $primary; }
    ModuleDashboard > .dash--warning { color: $warning; text-style: bold; }
    ModuleDashboard > .dash--limit { color: $error; text-style: bold reverse; }
    ModuleDashboard > .dash--stale { color: $stale-foreground; text-style: italic; }
    ModuleDashboard > .dash--offline { color: $error; }
    """

    def __init__(self, module: str, safety: Safety, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.module = module
        self.safety = safety
        self.rows: dict[str, RowView] = {}
        self.graphs: dict[str, tuple[tuple[float, ...], ...]] = {}
        self.title = f"module {module}: no telemetry yet"
        self._seen: list[str] = []  # keys in the order they first appeared

    def show(self, snap: ModuleTelemetry, now: float, flagged: Iterable[str] = ()) -> None:
        """Take one snapshot; repaint only if something shown changed."""
        stale = stale_kinds(snap, now, flagged)
        title = f"module {self.module}  board v{snap.version or '?'}  {snap.state}"
        if stale:
            title += "  STALE: " + ", ".join(sorted(stale))
        rows: dict[str, RowView] = {}
        for view in module_rows(snap, self.safety):
            kind = _KIND_OF[view.key.split("-")[0]]
            if kind in stale and view.level != "offline":
                age = stale[kind]
                text = f"{view.text} (stale {age:.0f} s)" if age else f"{view.text} (stale)"
                view = RowView(view.key, text, "stale", view.graphs)
            rows[view.key] = view
        for key, old in self.rows.items():
            if key not in rows:  # e.g. a servo the last DSENSE left out: not frozen, stale
                text = old.text if old.text.endswith(_MISSING) else old.text + _MISSING
                rows[key] = RowView(key, text, "stale", old.graphs)
        self._seen += [k for k in rows if k not in self._seen]
        order = sorted(rows, key=lambda k: (_ORDER[k.split("-")[0]], self._seen.index(k)))
        rows = {k: rows[k] for k in order}
        graphs = {k: tuple(_points(snap, g) for g in v.graphs) for k, v in rows.items()}
        if (title, rows, graphs) == (self.title, self.rows, self.graphs):
            return
        layout = len(rows) != len(self.rows)
        self.title, self.rows, self.graphs = title, rows, graphs
        self.refresh(layout=layout)

    def level(self, key: str) -> str:
        return self.rows[key].level

    def render(self) -> Text:
        width = max(20, self.content_size.width)
        text_width = 40 if width >= 60 else 31
        out = Text(no_wrap=True, overflow="crop")
        out.append(self.title, self.get_component_rich_style("dash--title"))
        graph_style = self.get_component_rich_style("dash--graph")
        for key, view in self.rows.items():
            out.append("\n")
            style = (self.get_component_rich_style(f"dash--{view.level}")
                     if view.level in _LEVELS else "")  # fmt: skip
            out.append(view.text.ljust(text_width)[:text_width], style)
            series = self.graphs.get(key, ())
            if not series:
                continue
            each = max(0, (width - text_width) // len(series) - 1)
            for data in series:
                out.append(" ")
                out.append(bars(data, each).ljust(each), style or graph_style)
        return out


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
