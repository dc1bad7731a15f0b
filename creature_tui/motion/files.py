"""Animation files: finding a creature's, reading and validating one (YAML keyframes)."""

from __future__ import annotations

import glob
import stat
from collections.abc import Mapping
from pathlib import Path
from typing import NamedTuple

from creature_tui.config._fields import Reader, show
from creature_tui.config._workshop import motor_value
from creature_tui.config.load import _parse_json, _parse_yaml, _read_text
from creature_tui.config.model import Creature
from creature_tui.errors import ConfigError
from creature_tui.motion.animation import EASES, FRAME_PERIOD, Animation, Track

ANIMATION_SUFFIX = ".anim.yaml"  # what is looked for beside a creature file that lists none
MAX_SECONDS = 3600.0


def animation_paths(creature: Creature) -> list[Path]:
    """The creature's animation files: those it lists (globs allowed, relative to the file),
    else those beside it named after it (`heron.yaml`: `heron.*.anim.yaml`), so that two
    creatures can share a folder. Raises ConfigError for a listed file that is missing."""
    paths, problems = _paths(creature)
    if problems:
        raise ConfigError(problems)
    return paths


def _paths(creature: Creature) -> tuple[list[Path], list[str]]:
    base = Path(creature.source).parent if creature.source else Path()
    ws = creature.workshop
    if not ws.animations_listed:
        stem = glob.escape(Path(creature.source).name.rsplit(".", 1)[0])
        found = sorted(base.glob(f"{stem}.*{ANIMATION_SUFFIX}")) if creature.source else []
        return found, []
    paths: list[Path] = []
    problems = []
    for entry in ws.animations:
        pattern = str(base / entry)
        if glob.has_magic(entry):
            paths += sorted(Path(p) for p in glob.glob(pattern))
        elif Path(pattern).is_file():
            paths.append(Path(pattern))
        else:
            problems.append(f"{creature.source}: animations: {entry}: no such file")
    return paths, problems


Tracks = dict[str, list[tuple[float, float]]]


def _keyframe(r: Reader, creature: Creature, tracks: Tracks) -> float | None:
    t = r.number("t", 0.0, MAX_SECONDS, required=True)
    ids = {m.id for m in creature.motors}
    for key, value in r.data.items():
        name = str(key)
        if name == "t":
            continue
        if name not in ids:
            r.problem(f"{name}: no such motor")
            continue
        raw = motor_value(creature.motor_by_id(name), value)
        if isinstance(raw, str):
            r.problem(f"{name}: {raw}")
        elif t is not None:
            tracks.setdefault(name, []).append((t, float(raw)))
    return t


def _keyframes(top: Reader, creature: Creature) -> Tracks:
    frames = top.data.get("keyframes")
    tracks: Tracks = {}
    if not isinstance(frames, list) or not frames:
        top.problem(f"keyframes must be a non-empty list of {{t: SECONDS, MOTOR: VALUE}}, "
                    f"not {show(frames)}")  # fmt: skip
        return tracks
    last = -1.0
    for index, entry in enumerate(frames):
        where = f"{top.where}: keyframes[{index}]"
        if not isinstance(entry, Mapping):
            top.problems.append(f"{where}: must be a mapping such as {{t: 0.5, jaw: max}}")
            continue
        t = _keyframe(Reader(entry, where, top.problems), creature, tracks)
        if t is not None and t <= last:
            top.problems.append(f"{where}: t {t:g} is not after the keyframe before ({last:g})")
        last = t if t is not None else last
    return tracks


def parse_animation(data: object, source: str, creature: Creature) -> Animation:
    """One animation from parsed YAML. Raises ConfigError naming the file, keyframe and motor."""
    if not isinstance(data, Mapping):
        raise ConfigError([f"{source}: an animation file is a mapping with keyframes"])
    top = Reader(data, source, [])
    top.reject_unknown(("name", "loop", "ease", "keyframes"))
    name = top.text("name") or Path(source).name.removesuffix(ANIMATION_SUFFIX).split(".")[-1]
    loop = top.flag("loop")
    ease = top.choice("ease", EASES)
    tracks = _keyframes(top, creature)
    if top.problems:
        raise ConfigError(top.problems)
    ordered = [m.id for m in creature.motors if m.id in tracks]  # file order of the creature
    return Animation(
        name, tuple(Track(m, tuple(tracks[m])) for m in ordered), ease or "linear", bool(loop),
        source,
    )  # fmt: skip


def load_animation(path: str | Path, creature: Creature) -> Animation:
    """Read one animation file: our YAML keyframes, or a creature server's JSON export.

    Raises ConfigError with every problem, each naming the file.
    """
    source = str(path)
    _refuse_other_kinds(Path(path), source)
    text = _read_text(Path(path), source)
    if source.lower().endswith(".json"):
        from creature_tui.motion.reference import parse_reference_animation

        anim = parse_reference_animation(_parse_json(text, source), source, creature)
    else:
        anim = parse_animation(_parse_yaml(text, source), source, creature)
    if 0 < anim.duration < FRAME_PERIOD:  # looped, it would end (and say so) every frame
        raise ConfigError([f"{source}: lasts {anim.duration:g} s, less than one frame "
                           f"({FRAME_PERIOD:g} s): an animation is one keyframe, or lasts a "
                           "frame or more"])  # fmt: skip
    return anim


def _refuse_other_kinds(path: Path, source: str) -> None:
    """A directory, a FIFO, a device or a socket is said, never opened: opening a FIFO
    waits for a writer that may never come."""
    try:
        mode = path.stat().st_mode
    except OSError:
        return  # reading it says what is wrong
    kinds = {stat.S_ISDIR: "a directory", stat.S_ISFIFO: "a FIFO", stat.S_ISSOCK: "a socket",
             stat.S_ISCHR: "a device", stat.S_ISBLK: "a device"}  # fmt: skip
    kind = next((what for test, what in kinds.items() if test(mode)), None)
    if kind is not None:
        raise ConfigError([f"{source}: is {kind}, not an animation file; not read"])


class Animations(NamedTuple):
    """A creature's animations as read: those that loaded, and why the others did not."""

    found: tuple[Animation, ...]
    file_problems: tuple[str, ...]  # each names its animation file (or the listing's)
    control_problems: tuple[str, ...]  # a control that names an animation not found

    @property
    def problems(self) -> list[str]:
        return [*self.file_problems, *self.control_problems]


def read_animations(creature: Creature) -> Animations:
    """Every animation of the creature that reads, names unique, and the problems of the
    rest: one bad file never stops the others (nor the creature) from loading."""
    paths, problems = _paths(creature)
    found: dict[str, Animation] = {}
    for path in paths:
        try:
            anim = load_animation(path, creature)
        except ConfigError as err:
            problems += err.problems
            continue
        if anim.name in found:
            problems.append(f"{path}: animation {anim.name!r} is also {found[anim.name].source}")
            continue
        found[anim.name] = anim
    ws = creature.workshop
    wanted = [(f"controls.keys.{k.key}", k.target) for k in ws.keys if k.action == "play"]
    wanted += [(f"controls.gamepad.buttons.{b.button}", b.target) for b in ws.buttons
               if b.action == "play"]  # fmt: skip
    unplayable = []
    for where, target in wanted:
        if target not in found:
            names = ", ".join(found) or "none"
            unplayable.append(f"{creature.source}: {where}: no animation {target!r} ({names})")
    return Animations(tuple(found.values()), tuple(problems), tuple(unplayable))


def no_animation(name: str, file_problems: tuple[str, ...]) -> str:
    """`no animation 'Nod'`, and what did not load, when something did not."""
    if not file_problems:
        return f"no animation {name!r}"
    return f"no animation {name!r} (not loaded: {'; '.join(file_problems)})"


def load_animations(creature: Creature) -> tuple[Animation, ...]:
    """Every animation of the creature, names unique, every `play:` control resolved.

    Raises ConfigError listing the problems of every file.
    """
    animations = read_animations(creature)
    if animations.problems:
        raise ConfigError(animations.problems)
    return animations.found
