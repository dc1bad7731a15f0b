"""Reading a recording row by row, reporting (never raising on) truncated and corrupted rows."""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from creature_tui.config import Creature, parse_creature
from creature_tui.errors import ConfigError, RecordingError
from creature_tui.record.format import Header, Row, parse_header, parse_row

_TAIL = 1 << 16  # bytes read from the end to find the duration


@dataclass(frozen=True, slots=True)
class RowError:
    """Row `number` (1-based line number in the file; the header is row 1) was skipped."""

    number: int
    reason: str
    truncated: bool  # the file ends inside this row (recording cut off mid-line)

    @property
    def text(self) -> str:
        if self.truncated:
            return f"recording row {self.number} is cut off (the file ends mid-line); skipped"
        return f"recording row {self.number} is corrupted ({self.reason}); skipped"


def read_header(path: Path) -> Header:
    """The checked header. Raises RecordingError for a missing, empty or foreign file."""
    try:
        with path.open("rb") as f:
            first = f.readline()
    except OSError as err:
        raise RecordingError(f"cannot read {path}: {err.strerror or err}") from err
    if not first.strip():
        raise RecordingError(f"{path} is empty, not a recording")
    try:
        return parse_header(first)
    except RecordingError as err:
        raise RecordingError(f"{path}: {err}") from err


def iter_rows(path: Path, t0: float) -> Iterator[tuple[int, Row | RowError]]:
    """(row number, row or error) for every row after the header, in file order.

    Raises RecordingError only if the file cannot be opened.
    """
    try:
        f = path.open("rb")
    except OSError as err:
        raise RecordingError(f"cannot read {path}: {err.strerror or err}") from err
    with f:
        f.readline()
        for number, data in enumerate(f, start=2):
            if not data.strip():
                continue
            try:
                yield number, parse_row(data, t0)
            except ValueError as err:
                yield number, RowError(number, str(err), truncated=not data.endswith(b"\n"))


def duration(path: Path, t0: float) -> float:
    """Seconds from the recording's start to its last readable row (0.0 when it has none)."""
    try:
        with path.open("rb") as f:
            size = f.seek(0, os.SEEK_END)
            f.seek(max(0, size - _TAIL))
            tail = f.read()
    except OSError:
        return 0.0
    lines = tail.split(b"\n")
    if size > _TAIL:
        lines = lines[1:]  # the first piece is probably a partial row
    for data in reversed(lines):
        try:
            row = parse_row(data, t0)
        except ValueError:
            continue
        return row.t
    return 0.0


def creature_of(header: Header, path: Path) -> Creature | None:
    """The creature a recording's header describes (its motors), or None when it has none.

    Raises RecordingError when the header's motor table is not a valid creature.
    """
    if header.motors is None:
        return None
    data = {"name": header.creature or path.stem, "motors": header.motors}
    try:
        return parse_creature(data, f"{path} (its header)", "yaml")
    except ConfigError as err:
        first = str(err).splitlines()[0]
        raise RecordingError(f"{first} (--config FILE replays with a creature file)") from err
