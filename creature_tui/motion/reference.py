"""Importing a creature server animation (JSON): frames of input bytes at a fixed period.

The server stores an animation as `metadata` (`title`, `milliseconds_per_frame`) and
`tracks`, one per creature, each a list of base64 frames: one byte per input slot. The
reference controller maps an input byte b onto a motor as b / 255 of its travel, but
*which* motor is the creature type's own code (a parrot's differential head mixes two
inputs into two servos). So an input maps cleanly only where its name is a motor id and
it is one byte wide; the rest is reported, never guessed.
"""

from __future__ import annotations

import base64
import binascii
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from creature_tui.config._fields import show
from creature_tui.config.load import _parse_json, _read_text
from creature_tui.config.model import Creature
from creature_tui.errors import ConfigError
from creature_tui.motion.animation import Animation, Track


def _inputs(creature: Creature, source: str) -> tuple[Mapping[str, Any], list[Mapping[str, Any]]]:
    """The reference creature file's own data and its `inputs` table (slot -> input name).

    Raises ConfigError naming the animation and the creature file for an entry that is not
    a mapping: the loader reads motors from that file, never its inputs.
    """
    ref = creature.workshop.extends or creature.source  # a YAML file may extend the JSON one
    if not ref.lower().endswith(".json"):
        why = "needs the reference creature's JSON file (its `inputs` map bytes to motors)"
        raise ConfigError([f"{source}: a creature server animation {why} as --config"])
    try:
        data: Any = _parse_json(_read_text(Path(ref), ref), ref)  # its bounds: size, depth
    except ConfigError as err:
        raise ConfigError([f"{source}: cannot read the creature's inputs: {err}"]) from None
    inputs = data.get("inputs") if isinstance(data, dict) else None
    if not isinstance(inputs, list) or not inputs:
        raise ConfigError([f"{source}: {ref} has no `inputs` to map bytes to motors"])
    for index, entry in enumerate(inputs):
        if not isinstance(entry, Mapping):
            example = '{"name": "jaw", "slot": 1, "width": 1}'
            raise ConfigError([f"{source}: {ref}: inputs[{index}] must be a mapping such as "
                               f"{example}, not {show(entry)}"])  # fmt: skip
    return data, inputs


def _frames(data: Mapping[str, Any], creature_id: object, source: str) -> list[bytes]:
    tracks = data.get("tracks")
    if not isinstance(tracks, list):
        raise ConfigError([f"{source}: tracks must be a list of {{creature_id, frames}}, "
                           f"not {show(tracks)}"])  # fmt: skip
    tracks = [t for t in tracks if isinstance(t, Mapping)]
    mine = [t for t in tracks if t.get("creature_id") == creature_id] or tracks[:1]
    if not mine or not isinstance(mine[0].get("frames"), list):
        raise ConfigError([f"{source}: no track of frames for this creature"])
    try:
        return [base64.b64decode(f, validate=True) for f in mine[0]["frames"]]
    except (binascii.Error, TypeError, ValueError):
        raise ConfigError([f"{source}: a frame is not base64"]) from None


def _slot(entry: Mapping[str, Any], ids: set[str]) -> int | None:
    """The input's one-byte slot (1-based) where its name is a motor id, else None."""
    name, slot, width = entry.get("name"), entry.get("slot"), entry.get("width", 1)
    if not isinstance(name, str) or name not in ids:
        return None
    if isinstance(width, bool) or width != 1:
        return None
    if isinstance(slot, bool) or not isinstance(slot, int) or slot < 1:
        return None
    return slot


def _tracks(
    inputs: list[Mapping[str, Any]],
    frames: list[bytes],
    period: int,
    creature: Creature,
    source: str,
) -> list[Track]:
    """A track per input that maps onto a motor. Raises ConfigError when none does, or two
    inputs name one motor (which would it follow?)."""
    ids = {m.id for m in creature.motors}
    tracks: list[Track] = []
    unmapped: list[str] = []
    mapped: dict[str, int] = {}
    for index, entry in enumerate(inputs):
        slot = _slot(entry, ids)
        if slot is None:
            unmapped.append(str(entry.get("name")))
            continue
        motor = creature.motor_by_id(entry["name"])
        if motor.id in mapped:
            ref = creature.workshop.extends or creature.source
            raise ConfigError([f"{source}: {ref}: inputs[{index}]: {motor.id!r} is also "
                               f"inputs[{mapped[motor.id]}]"])  # fmt: skip
        mapped[motor.id] = index
        keys = tuple((i * period / 1000.0, float(motor.from_fraction(f[slot - 1] / 255.0)))
                     for i, f in enumerate(frames) if len(f) >= slot)  # fmt: skip
        if keys:
            tracks.append(Track(motor.id, keys))
    if not tracks:
        names = ", ".join(unmapped)
        why = "the creature type's own code mixes them into motors"
        raise ConfigError([f"{source}: no input maps onto a motor by name ({names}): {why}"])
    return tracks


def parse_reference_animation(data: object, source: str, creature: Creature) -> Animation:
    """A creature server animation as ours. Raises ConfigError saying what did not map."""
    meta = data.get("metadata") if isinstance(data, Mapping) else None
    if not isinstance(data, Mapping) or not isinstance(meta, Mapping):
        raise ConfigError([f"{source}: not a creature server animation (no metadata)"])
    period = meta.get("milliseconds_per_frame")
    if isinstance(period, bool) or not isinstance(period, int) or not 1 <= period <= 10_000:
        raise ConfigError([f"{source}: metadata.milliseconds_per_frame must be 1-10000"])
    own, inputs = _inputs(creature, source)
    frames = _frames(data, own.get("id"), source)
    tracks = _tracks(inputs, frames, period, creature, source)
    title = meta.get("title") if isinstance(meta.get("title"), str) else Path(source).stem
    return Animation(str(title), tuple(tracks), "linear", False, source)
