"""What a creature file says for a workshop: poses, its animation files, key controls (no I/O)."""

from __future__ import annotations

from dataclasses import dataclass

DEFAULT_POSE_TIME = 0.5  # seconds: long enough that nothing snaps, short enough to feel direct


@dataclass(frozen=True, slots=True)
class Pose:
    """A named set of motor values (raw units); motors it leaves out hold where they are."""

    name: str
    values: tuple[tuple[str, int], ...]  # (motor id, raw value) in file order


@dataclass(frozen=True, slots=True)
class KeyControl:
    """One key of `controls: keys:`: hold it to move a motor at a rate, or press it for an action.

    `rate` is a signed fraction of the motor's travel per second, as its slider runs (so a
    positive rate moves the slider right, inverted or not). `action` is "pose", "play",
    "stop" or "estop"; `target` names the pose or animation.
    """

    key: str
    motor: str | None = None
    rate: float = 0.0
    action: str | None = None
    target: str | None = None


@dataclass(frozen=True, slots=True)
class AxisControl:
    """A gamepad axis (an evdev ABS_* code name) driving a motor across its travel."""

    axis: str
    motor: str
    invert: bool = False


@dataclass(frozen=True, slots=True)
class ButtonControl:
    """A gamepad button (an evdev BTN_* code name) doing an action: pose, play, stop, estop."""

    button: str
    action: str
    target: str | None = None


@dataclass(frozen=True, slots=True)
class Workshop:
    """Poses, the animation files a creature file lists, and its controls.

    `animations` are the paths (or glob patterns) as written, relative to the creature
    file; `animations_listed` is False when the file has no `animations:` (the files
    beside it are then looked for: motion.files.animation_paths).
    """

    poses: tuple[Pose, ...] = ()
    pose_time: float = DEFAULT_POSE_TIME
    animations: tuple[str, ...] = ()
    animations_listed: bool = False
    keys: tuple[KeyControl, ...] = ()
    axes: tuple[AxisControl, ...] = ()
    buttons: tuple[ButtonControl, ...] = ()
    extends: str = ""  # the reference JSON file whose motors a YAML file names (`extends:`)

    def pose(self, name: str) -> Pose:
        """The pose called `name`. Raises KeyError when there is none."""
        for pose in self.poses:
            if pose.name == name:
                return pose
        raise KeyError(name)

    @property
    def pose_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.poses)
