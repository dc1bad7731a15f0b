"""The STATS screen (`t`): every counter each board reports, its change, trouble marked."""

from __future__ import annotations

from collections.abc import Callable

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.screen import ModalScreen
from textual.widgets import DataTable

from creature_tui.session.telemetry import ModuleTelemetry
from creature_tui.ui.health import BOARD_COUNTERS

TROUBLE = frozenset(BOARD_COUNTERS)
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

    def __init__(self, title: str = "STATS", **kwargs: object) -> None:
        super().__init__(cursor_type="row", zebra_stripes=True, **kwargs)  # type: ignore[arg-type]
        self._shown: dict[str, tuple[str, str, str]] = {}
        self._title_base = self.border_title = title

    def on_mount(self) -> None:
        for name in COLUMNS:
            self.add_column(name, key=name or "mark")

    def show(self, snap: ModuleTelemetry) -> None:
        """Bring the table up to date with one module's counters (changed cells only)."""
        for name, value in snap.stats.items():
            delta = snap.stats_delta.get(name)
            moved = name in TROUBLE and bool(delta)
            # After a board reset the counters start again: no change is known, say so.
            change = "reset" if snap.stats_reset else _delta(delta)
            cells = (_number(value), change, "⚠ moved" if moved else "")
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

    def show_all(self, snaps: list[ModuleTelemetry], stale: list[str]) -> None:
        """Every module's counters; rows whose counter is gone (a replay's seek) go too."""
        keys = {f"{s.module}:{name}" for s in snaps for name in s.stats}
        if not set(self._shown) <= keys:
            self.clear()
            self._shown.clear()
        for snap in snaps:
            self.show(snap)
        self.mark_stale(stale)

    def mark_stale(self, modules: list[str]) -> None:
        """Say in the title which modules' STATS are overdue (the values are then old)."""
        title = self._title_base + (f"  (stale: {', '.join(modules)})" if modules else "")
        if title != self.border_title:
            self.border_title = title

    def trouble(self) -> list[str]:
        """Keys of the rows whose trouble counter moved in the last report."""
        return [k for k, cells in self._shown.items() if cells[2]]


class StatsScreen(ModalScreen[None]):
    """The full STATS table, one key away (`t`); refreshed once a second while it is open."""

    DEFAULT_CSS = """
    StatsScreen { align: center middle; }
    StatsScreen > StatsTable { width: 90%; max-width: 72; height: 90%; background: $surface; }
    """
    BINDINGS = [Binding("escape,t,q", "dismiss", "Close")]

    def __init__(self, snapshots: Callable[[], list[ModuleTelemetry]], stale: list[str]) -> None:
        super().__init__()
        self.snapshots = snapshots
        self.stale = stale

    def compose(self) -> ComposeResult:
        yield StatsTable("STATS  (t or escape closes)", id="stats")

    def on_mount(self) -> None:
        self.refresh_table()
        self.set_interval(1.0, self.refresh_table)

    def refresh_table(self) -> None:
        self.query_one(StatsTable).show_all(self.snapshots(), self.stale)
