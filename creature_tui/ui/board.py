"""The board block: each module's temperature and power rails, compact, on stated scales."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from rich.text import Text
from textual.widget import Widget

from creature_tui.config.model import Safety, Threshold
from creature_tui.session.telemetry import ModuleTelemetry
from creature_tui.ui.graph import Scale, by_time, cells_text

# A periodic reading counts as stale after missing about three of its periods.
STALE_AFTER = {"BoardSensors": 3.5, "MotorSensors": 3.5, "DynamixelSensors": 1.5}
# The session's StaleChanged speaks wire names; last_seen uses message class names.
_BY_WIRE_NAME = {"BSENSE": "BoardSensors", "MSENSE": "MotorSensors", "DSENSE": "DynamixelSensors"}
WIRE_NAME = {name: wire for wire, name in _BY_WIRE_NAME.items()}  # and back
NOMINAL_V = {"VBUS": 5.0, "5V": 5.0, "3V3": 3.3}  # a rail's graph is its nominal ± 10 %
TEMP_FLOOR_F = 40.0  # temperature graphs run from here to the creature's limit
TEXT_W = 18  # a cell's reading; then its graph, then its scale
MIN_CELL = 38
SCALE_W = 11


def level_of(value: float, threshold: Threshold | None) -> str:
    """ "ok", "warning" or "limit" against one of the creature's thresholds."""
    if threshold is None:
        return "ok"
    if value >= threshold.limit:
        return "limit"
    return "warning" if value >= threshold.warning else "ok"


def threshold_scale(low: float, t: Threshold | None, unit: str, top: float) -> Scale:
    """low..the limit (or `top` without a threshold), the warning and limit marked."""
    if t is None:
        return Scale(low, top, unit)
    return Scale(low, t.limit, unit, t.warning, t.limit)


def rail_scale(rail: str, volts: float) -> Scale:
    nominal = NOMINAL_V.get(rail, round(volts, 1) or 1.0)
    return Scale(round(nominal * 0.9, 2), round(nominal * 1.1, 2), "V")


def stale_kinds(snap: ModuleTelemetry, now: float, flagged: Iterable[str] = ()) -> dict[str, float]:
    """Message types overdue at `now` (by age), plus any the session flagged as stale."""
    out = {_BY_WIRE_NAME.get(kind, kind): 0.0 for kind in flagged}
    for kind, limit in STALE_AFTER.items():
        seen = snap.last_seen.get(kind)
        if seen is not None and now - seen > limit:
            out[kind] = now - seen
    return out


@dataclass(frozen=True, slots=True)
class RowView:
    """One reading the block shows: its text, its colour class, its series and scale."""

    key: str
    text: str
    level: str  # ok | warning | limit | stale | offline
    series: str
    scale: Scale


def board_rows(snap: ModuleTelemetry, safety: Safety) -> list[RowView]:
    """Temperature, then each rail (MP_IN by its watts, the others by their volts)."""
    if snap.board is None:
        return []
    t: float | None = snap.board.temperature
    scale = threshold_scale(TEMP_FLOOR_F, safety.board_temp_f, "°F", 212)
    rows = []
    if t is not None:  # newer decoders say None when the TEMP field was bad
        rows.append(RowView("temp", f"temp {t:6.1f} °F", scale.level(t), "temp", scale))
    for rail, (v, _a, w) in snap.board.rails.items():
        if rail == "MP_IN":
            scale = threshold_scale(0, safety.motor_power_w, "W", 30)
            text = f"{rail:<5}{v:5.2f}V{w:5.1f}W"
            rows.append(RowView(f"rail-{rail}", text, scale.level(w), f"{rail}.W", scale))
        else:
            scale = rail_scale(rail, v)
            text = f"{rail:<5}{v:5.2f} V"
            rows.append(RowView(f"rail-{rail}", text, "ok", f"{rail}.V", scale))
    return rows


_LEVELS = ("warning", "limit", "stale", "offline")


class BoardBlock(Widget):
    """Every module's board readings as one rendered block of cells, packed by width."""

    COMPONENT_CLASSES = {"board--module", "board--graph", "board--scale",
                         *(f"board--{level}" for level in _LEVELS)}  # fmt: skip
    DEFAULT_CSS = """
    BoardBlock { height: auto; border: round $primary; border-title-color: $primary;
                 padding: 0 1; }
    BoardBlock > .board--module { text-style: bold; color: $accent; }
    BoardBlock > .board--graph { color: $primary; }
    BoardBlock > .board--scale { color: $text-muted; }
    BoardBlock > .board--warning { color: $warning; text-style: bold; }
    BoardBlock > .board--limit { color: $error; text-style: bold reverse; }
    BoardBlock > .board--stale { color: $stale-foreground; text-style: italic; }
    BoardBlock > .board--offline { color: $error; }
    """

    def __init__(self, modules: list[str], safety: Safety, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.modules = list(modules)
        self.safety = safety
        self.border_title = "Board  (graphs: last 60 s)"
        self.rows: dict[str, dict[str, RowView]] = {m: {} for m in modules}
        self.cells: dict[str, dict[str, tuple[float | None, ...]]] = {m: {} for m in modules}
        self._lines = 0

    def show(self, snap: ModuleTelemetry, now: float, flagged: Iterable[str] = ()) -> None:
        """Take one snapshot; repaint only if something shown changed."""
        stale = "BoardSensors" in stale_kinds(snap, now, flagged)
        rows = {}
        for view in board_rows(snap, self.safety):
            if stale:
                view = RowView(view.key, view.text + " stale", "stale", view.series, view.scale)
            rows[view.key] = view
        for key, old in self.rows.get(snap.module, {}).items():
            rows.setdefault(key, RowView(key, old.text, "stale", old.series, old.scale))
        width = self._graph_width()
        cells = {k: tuple(by_time(snap.series.get(v.series, ()), now, width))
                 for k, v in rows.items()}  # fmt: skip
        if rows == self.rows.get(snap.module) and cells == self.cells.get(snap.module):
            return
        self.rows[snap.module], self.cells[snap.module] = rows, cells
        self.refresh(layout=self._count_lines() != self._lines)

    def level(self, module: str, key: str) -> str:
        return self.rows[module][key].level

    def forget(self) -> None:
        """Drop every reading (a replay's backward seek)."""
        self.rows = {m: {} for m in self.modules}
        self.cells = {m: {} for m in self.modules}
        self.refresh(layout=True)

    def _per_line(self) -> int:
        return max(1, (self.content_size.width + 1) // (MIN_CELL + 1))

    def _graph_width(self) -> int:
        cell = (self.content_size.width + 1) // self._per_line() - 1
        return max(0, cell - TEXT_W - SCALE_W - 2)

    def _count_lines(self) -> int:
        per = self._per_line()
        return sum(max(1, -(-len(rows) // per)) for rows in self.rows.values())

    def get_content_height(self, container: object, viewport: object, width: int) -> int:
        self._lines = self._count_lines()
        return self._lines

    def render(self) -> Text:
        out = Text(no_wrap=True, overflow="crop")
        per, gw = self._per_line(), self._graph_width()
        style = self.get_component_rich_style
        lines: list[Text] = []
        for module in self.modules:
            rows = list(self.rows.get(module, {}).values())
            if not rows:
                lines.append(Text(f"{module}: no board readings yet", style("board--scale")))
                continue
            for i in range(0, len(rows), per):
                line = Text()
                for j, view in enumerate(rows[i : i + per]):
                    if j:
                        line.append(" ")
                    lvl = style(f"board--{view.level}") if view.level in _LEVELS else ""
                    prefix = f"{module} " if len(self.modules) > 1 else ""
                    line.append((prefix + view.text).ljust(TEXT_W)[:TEXT_W], lvl)
                    graph = cells_text(self.cells[module].get(view.key, ()), view.scale)
                    line.append(" " + graph.ljust(gw)[:gw] + " ", lvl or style("board--graph"))
                    line.append(view.scale.label().ljust(SCALE_W)[:SCALE_W], style("board--scale"))
                lines.append(line)
        return Text("\n", no_wrap=True).join(lines) if lines else out
