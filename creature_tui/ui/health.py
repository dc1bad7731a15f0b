"""The health strip: the trouble counters a bench needs, always on screen, marked when they move."""

from __future__ import annotations

from rich.text import Text
from textual.widget import Widget

from creature_tui.session.telemetry import ModuleTelemetry

BOARD_COUNTERS = ("CHKFAIL", "F_PARSE", "IN_DROP", "OUT_DROP", "DXL_ERR", "DXL_TO")
SHORT = {"bad lines": "bad", "checksum": "cksum"}  # where the full words would need two lines
SHORT_NONE: dict[str, str] = {}
HOLD_S = 10.0  # a host counter that moved stays marked this long


class HealthStrip(Widget):
    """Board counters from STATS (summed over modules), the host's bad lines, stale readings.

    A board counter is marked when its last report moved it; a host counter when it grew
    in the last HOLD_S seconds. A counter no board reported shows "-".
    """

    DEFAULT_CSS = """
    HealthStrip { height: auto; padding: 0 1; background: $boost; }
    """

    def __init__(self, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self._host: dict[str, int] = {}
        self._moved_at: dict[str, float] = {}
        self._shown: tuple[object, ...] = ()
        self.values: dict[str, tuple[str, bool]] = {}  # name -> (value shown, marked)

    def show(self, snaps: list[ModuleTelemetry], now: float, stale: list[str]) -> None:
        values: dict[str, tuple[str, bool]] = {}
        for name in BOARD_COUNTERS:
            reported = [s for s in snaps if name in s.stats]
            total = sum(int(s.stats[name]) for s in reported)
            moved = any((s.stats_delta.get(name) or 0) > 0 for s in reported)
            values[name] = (str(total) if reported else "-", moved)
        host = {"bad lines": sum(s.bad_total for s in snaps),
                "checksum": sum(s.checksum_failures for s in snaps)}  # fmt: skip
        for name, n in host.items():
            if n > self._host.get(name, 0):
                self._moved_at[name] = now
            self._host[name] = n
            values[name] = (str(n), now - self._moved_at.get(name, -HOLD_S * 2) < HOLD_S)
        values["stale"] = (", ".join(stale) if stale else "none", bool(stale))
        if (values,) == self._shown:
            return
        width = self.content_size.width
        lines = self.text(width).plain.count("\n")
        self._shown, self.values = (values,), values
        self.refresh(layout=self.text(width).plain.count("\n") != lines)

    def render(self) -> Text:
        return self.text(self.content_size.width)

    def text(self, width: int) -> Text:
        """The strip packed by hand, so that a line never breaks inside "CHKFAIL 0"."""
        width = max(20, width)
        full = self._text(width, SHORT_NONE)
        return full if "\n" not in full.plain else self._text(width, SHORT)

    def _text(self, width: int, short: dict[str, str]) -> Text:
        out, used = Text(no_wrap=True, overflow="crop"), 0
        for i, (name, (value, marked)) in enumerate(self.values.items()):
            sep = " │ host " if i == len(BOARD_COUNTERS) else (" │ " if name == "stale" else " ")
            label = short.get(name, name)
            cell = f"{label} {value}{'▲' if marked and name != 'stale' else ''}"
            if i and used + len(sep) + len(cell) > width:
                out.append("\n")
                sep, used = sep.lstrip(" │"), 0
            if i:
                out.append(sep, "dim")
                used += len(sep)
            out.append(cell, "bold red" if marked else ("dim" if value in ("0", "-") else ""))
            used += len(cell)
        return out

    def get_content_height(self, container: object, viewport: object, width: int) -> int:
        return self.text(width).plain.count("\n") + 1
