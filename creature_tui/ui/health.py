"""The health strip: the trouble counters a bench needs, always on screen, marked when they move."""

from __future__ import annotations

from rich.text import Text
from textual.widget import Widget

from creature_tui.session.telemetry import ModuleTelemetry

# The board's trouble counters, in STATS order: the strip shows them, the STATS screen marks
# them when they move (one list, so the two never disagree).
BOARD_COUNTERS = ("CHKFAIL", "F_PARSE", "IN_DROP", "OUT_DROP", "DXL_ERR", "DXL_CRC", "DXL_TO")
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
        # Three sections (board | host | stale); a section that does not fit starts a line.
        items = list(self.values.items())
        sections = [items[: len(BOARD_COUNTERS)], items[len(BOARD_COUNTERS) : -1], items[-1:]]
        out, used = Text(no_wrap=True, overflow="crop"), 0
        for n, section in enumerate(sections):
            cells = [self._cell(name, value, marked, short) for name, (value, marked) in section]
            head = ("host " if n == 1 else "", "dim")
            size = len(head[0]) + sum(len(c) + 1 for c in cells) - 1
            if n and used + 3 + size > width:
                out.append("\n")
                used = 0
            elif n:
                out.append(" │ ", "dim")
                used += 3
            out.append(*head)
            used += len(head[0])
            for i, cell in enumerate(cells):
                if used + (1 if i else 0) + len(cell) > width:
                    out.append("\n")
                    used = 0
                elif i:
                    out.append(" ")
                    used += 1
                out.append_text(cell)
                used += len(cell)
        return out

    @staticmethod
    def _cell(name: str, value: str, marked: bool, short: dict[str, str]) -> Text:
        label = short.get(name, name)
        text = f"{label} {value}{'▲' if marked and name != 'stale' else ''}"
        quiet = value in ("0", "-", "none")
        return Text(text, "bold red" if marked else ("dim" if quiet else ""))

    def get_content_height(self, container: object, viewport: object, width: int) -> int:
        return self.text(width).plain.count("\n") + 1
