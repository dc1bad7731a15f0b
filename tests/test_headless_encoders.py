"""The cached per-type encoders give exactly what the generic dataclass walk gave."""

from __future__ import annotations

import enum
import json
import math
from collections.abc import Mapping
from dataclasses import fields, is_dataclass
from pathlib import Path
from typing import Any

import pytest

from creature_tui.headless import _NAMES, event_to_json
from creature_tui.protocol import BadLine, LinkState, decode_line
from creature_tui.session import Event, LinkStateChanged, MessageReceived
from creature_tui.session.events import BadLineReceived

VECTORS = json.loads((Path(__file__).parent / "vectors.json").read_text())["decode"]


def _reference_plain(value: Any) -> Any:
    # The encoder as it was before the per-type cache: the shape docs/headless.md documents.
    if isinstance(value, enum.Enum):
        return value.name if isinstance(value, enum.IntEnum) else value.value
    if isinstance(value, bytes):
        return value.decode("latin-1")
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if is_dataclass(value) and not isinstance(value, type):
        return {f.name: _reference_plain(getattr(value, f.name)) for f in fields(value)}
    if isinstance(value, tuple) and hasattr(value, "_fields"):  # a DSENSE reading: by name
        return {n: _reference_plain(v) for n, v in zip(value._fields, value, strict=True)}
    if isinstance(value, Mapping):
        return {str(k): _reference_plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_reference_plain(v) for v in value]
    return value


def _reference(event: Any) -> str:
    out: dict[str, Any] = {"event": _NAMES.get(type(event).__name__, type(event).__name__)}
    for f in fields(event):
        value = getattr(event, f.name)
        if f.name == "message":
            out["type"] = type(value).__name__
            out["data"] = _reference_plain(value)
        else:
            out[f.name] = _reference_plain(value)
    return json.dumps(out, separators=(",", ":"))


def _events() -> list[Event]:
    found: list[Event] = []
    for vector in VECTORS:
        msg = decode_line(vector["line"].encode())
        if isinstance(msg, BadLine):
            found.append(BadLineReceived("A", 2.5, msg))
        else:
            found.append(MessageReceived("B", 1.25, msg))
    found.append(LinkStateChanged("A", float("nan"), LinkState.READY, "é"))
    return found


@pytest.mark.parametrize("event", _events(), ids=lambda e: type(e).__name__)
def test_each_event_encodes_byte_for_byte_as_before(event: Event) -> None:
    encoder = json.JSONEncoder(separators=(",", ":"))
    first = encoder.encode(event_to_json(event))
    assert first == _reference(event)
    assert encoder.encode(event_to_json(event)) == first  # and again, from the cached encoder
