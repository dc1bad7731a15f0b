"""One-line graphs on a stated scale: block characters, bucketed by time, cheap at a few Hz."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

BLOCKS = "▁▂▃▄▅▆▇█"
DASH = "\u2013"
SPAN_S = 60.0  # the time a row graph covers


@dataclass(frozen=True, slots=True)
class Scale:
    """A graph's fixed value range, its unit, and the creature's warning and limit if any."""

    low: float
    high: float
    unit: str
    warning: float | None = None
    limit: float | None = None

    def label(self) -> str:
        """e.g. `0-30 W` (an en dash): what the bottom and the top of a graph mean."""
        return f"{_num(self.low)}{DASH}{_num(self.high)} {self.unit}".rstrip()

    def level(self, value: float) -> str:
        """ "ok", "warning" or "limit" for one value against this scale's thresholds."""
        if self.limit is not None and value >= self.limit:
            return "limit"
        return "warning" if self.warning is not None and value >= self.warning else "ok"


def _num(v: float) -> str:
    return f"{v:g}" if abs(v) >= 10 or v == int(v) else f"{v:.2g}"


def bars(values: Sequence[float], width: int, low: float | None = None,
         high: float | None = None) -> str:  # fmt: skip
    """The newest values, one bucket per cell (its largest value), on low..high.

    Without a scale it is the values' own min..max (a flat series sits on the floor).
    Values outside the scale are drawn at its edge.
    """
    if width <= 0 or not values:
        return ""
    values = list(values)
    if len(values) > width:
        # Buckets of equal size ending at the newest point; max keeps short spikes visible.
        size = len(values) / width
        values = [max(values[int(i * size) : max(int((i + 1) * size), int(i * size) + 1)])
                  for i in range(width)]  # fmt: skip
    lo = min(values) if low is None else low
    hi = max(values) if high is None else high
    span = hi - lo
    if span <= 0:
        return BLOCKS[0] * len(values)
    top = len(BLOCKS) - 1
    return "".join(BLOCKS[round(min(max((v - lo) / span, 0.0), 1.0) * top)] for v in values)


def by_time(points: Sequence[tuple[float, float]], now: float, width: int,
            span: float = SPAN_S) -> list[float | None]:  # fmt: skip
    """The last `span` seconds as `width` cells: each cell's largest value, None where empty.

    `points` are in time order; only the newest are read (a series holds ten minutes).
    Cells sit on fixed boundaries (multiples of span / width), so a graph only changes
    when a cell starts or its largest value grows: steady readings cost no repaint.
    """
    cells: list[float | None] = [None] * max(width, 0)
    if width <= 0:
        return cells
    cell = span / width
    end = (math.floor(now / cell) + 1) * cell
    start, now = end - span, end
    for t, v in reversed(points):
        if t < start:
            break
        if t > now:
            continue
        i = min(width - 1, int((t - start) / span * width))
        old = cells[i]
        cells[i] = v if old is None or v > old else old
    return cells


def cells_text(cells: Sequence[float | None], scale: Scale) -> str:
    """Cells from `by_time` on a fixed scale; an empty cell is a blank."""
    span = scale.high - scale.low
    top = len(BLOCKS) - 1
    out = []
    for v in cells:
        if v is None:
            out.append(" ")
        elif span <= 0:
            out.append(BLOCKS[0])
        else:
            out.append(BLOCKS[round(min(max((v - scale.low) / span, 0.0), 1.0) * top)])
    return "".join(out)
