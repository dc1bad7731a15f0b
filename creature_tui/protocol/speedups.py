"""Which decoder hot loop runs: the optional C one (`_speedups`) or the pure Python one.

The C extension is built at install time where a compiler is at hand. Both give the same
results (the tests run the decoder both ways); set CREATURE_TUI_PURE_PYTHON=1 to use the
Python one anyway, e.g. to compare. `IMPLEMENTATION` says which runs.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from types import ModuleType

from creature_tui.protocol.board_parsers import LEVELS
from creature_tui.protocol.messages import (
    BoardSensors,
    Decoded,
    DynamixelReading,
    DynamixelSensors,
    Log,
    MotorSensors,
    Pong,
    Stats,
)

BlockDecoder = Callable[[str, list[Decoded | None], Callable[[str], Decoded | None], int], bool]
"""decode_block(text, out, slow, limit): one result per line of `text` appended to `out`,
slow(line) for a line off the fast path (a `\r`, a `CS` field, over `limit` characters, or
not in the strict shape); True when a result was None (a blank line)."""


def _load() -> ModuleType | None:
    if os.environ.get("CREATURE_TUI_PURE_PYTHON", "") not in ("", "0"):
        return None
    try:
        from creature_tui.protocol import _speedups  # type: ignore[attr-defined]
    except ImportError:  # built without a compiler: the Python path does the same, slower
        return None
    module: ModuleType = _speedups
    letters = {key: level for key, level in LEVELS.items() if len(key) == 1}
    module.configure(
        Log, Pong, BoardSensors, MotorSensors, DynamixelSensors, DynamixelReading, Stats, letters
    )
    return module


_module = _load()
c_decode_block: BlockDecoder | None = None if _module is None else _module.decode_block
"""The C hot loop, or None where it is not built or not wanted."""

IMPLEMENTATION = "python" if c_decode_block is None else "c"
