"""The STATS table: every counter each board reports, its change, and a mark on trouble."""

from __future__ import annotations

from rich.text import Text
from textual.widgets import DataTable

from creature_tui.session.telemetry import ModuleTelemetry

TROUBLE = frozenset({"CHKFAIL", "F_PARSE", "IN_DROP", "OUT_DROP", "DXL_ERR", "DXL_CRC", "DXL_TO"})
COLUMNS = ("mod", "counter", "value", "change", "")


def _number(value: float) -> str:
    return f"{value:.2f}" if isinstance(value, float) else str(value)


def _delta(value: float | None) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:+.2f}"
    return f"{value:+d}" if value else "0"


class StatsTable(DataTable[str | Text]):
    """Rows on fixed keys (module, counter), updated cell by cell, new counters appended."""

    DEFAULT_CSS = """
    StatsTable { border: round $primary; border-title-color: $primary; height: 1fr; }
    """

    def __init__(self, **kwargs: object) -> None:
        super().__init__(cursor_type="row", zebra_stripes=True, **kwargs)  # type: ignore[arg-type]
        self._shown: dict[str, tuple[str, str, str]] = {}
        self.border_title = "STATS"

    def on_mount(self) -> None:
        for name in COLUMNS:
            self.add_column(name, key=name or "mark")

    def show(self, snap: ModuleTelemetry) -> None:
        """Bring the table up to date with one module's counters (changed cells only)."""
        for name, value in snap.stats.items():
            delta = snap.stats_delta.get(name)
            moved = name in TROUBLE and bool(delta)
            cells = (_number(value), _delta(delta), "⚠ moved" if moved else "")
            key = f"{snap.module}:{name}"
            old = self._shown.get(key)
            if old == cells:
                continue
            self._shown[key] = cells
            styled = [Text(c, style="bold red") if moved else c for c in cells]
            if old is None:
                self.add_row(snap.module, name, *styled, key=key)
                continue
            for column, cell in zip(("value", "change", "mark"), styled, strict=True):
                self.update_cell(key, column, cell)

    def mark_stale(self, modules: list[str]) -> None:
        """Say in the title which modules' STATS are overdue (the values are then old)."""
        title = "STATS" + (f"  (stale: {', '.join(modules)})" if modules else "")
        if title != self.border_title:
            self.border_title = title

    def trouble(self) -> list[str]:
        """Keys of the rows whose trouble counter moved in the last report."""
        return [k for k, cells in self._shown.items() if cells[2]]
