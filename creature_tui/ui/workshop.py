"""The workshop in the console: keys 1-9 to poses, key controls, capture, the poses panel."""

from __future__ import annotations

import contextlib
import time
from typing import TYPE_CHECKING, Any

from textual.app import SystemCommand
from textual.binding import Binding
from textual.widgets import Static

from creature_tui.errors import CreatureError
from creature_tui.ui.actions import ConsoleActions
from creature_tui.ui.sliders import SlidersPanel

if TYPE_CHECKING:
    from textual.timer import Timer

HOLD_S = 0.3  # a held key repeats faster than this in every terminal: it moves until released
STEP_HZ = 25  # how often held keys step their motors' targets
WORKSHOP_BINDINGS = [
    *(Binding(str(i), f"workshop_pose({i - 1})", f"Pose {i}", show=False) for i in range(1, 10)),
    Binding("s", "workshop_stop", "Stop motion", show=False),
    Binding("m", "workshop_capture", "Capture", show=False),
    Binding("ctrl+g", "workshop_show", "Show mode", show=False),
]


def motion_line(event: Any, now: float) -> str:
    """What plays and where: `▶ Nod 1.2 / 2.4 s`, or how the last one ended."""
    if event is None:
        return "nothing playing"
    if event.state in ("playing", "looped"):
        at = event.at + max(0.0, now - event.t)
        if event.what == "pose":
            return f"▶ pose {event.name}"
        at = at % event.duration if event.loop and event.duration else min(at, event.duration)
        loop = "  (loop)" if event.loop else ""
        return f"▶ {event.name}  {at:.1f} / {event.duration:.1f} s{loop}"
    return f"■ {event.what} {event.name}: {event.state}"


class WorkshopPanel(Static):
    """The creature's poses (with their keys), its animations and what is playing."""

    SCOPED_CSS = False  # the narrow layout (an app class) hides it
    DEFAULT_CSS = """
    WorkshopPanel { height: 5; border: round $primary-darken-1; border-title-color: $text;
                    padding: 0 1; text-wrap: nowrap; text-overflow: ellipsis; }
    .-narrow WorkshopPanel { display: none; }
    """

    def __init__(self, poses: tuple[str, ...], animations: tuple[str, ...], **kw: Any) -> None:
        super().__init__(**kw)
        self.poses, self.animations = poses, animations
        self.border_title = "Poses & animations"
        self.playing = "nothing playing"

    def render(self) -> str:
        keyed = [f"[b]{i + 1}[/b] {p}" if i < 9 else p for i, p in enumerate(self.poses)]
        anims = " · ".join(self.animations) or "none"
        return (f"Poses  {'  '.join(keyed)}\nAnimations  {anims}   [dim](ctrl+p: play or loop; "
                f"s stop; m capture)[/dim]\n{self.playing}")  # fmt: skip

    def show_motion(self, text: str) -> None:
        if text != self.playing:
            self.playing = text
            self.refresh()


class WorkshopActions(ConsoleActions):
    """Actions the workshop adds; all are inert in a replay (no motors move there)."""

    replay: bool
    creature: Any
    _held: dict[str, float]
    _hold_timer: Timer | None = None
    _workshop: WorkshopPanel | None = None  # kept: a DOM query each redraw cost more than the panel
    _capture: Any = None
    _gamepad: Any = None
    _synced: Any = None  # the motion event whose end the sliders show
    show_mode = False  # True while the show screen is up (ui/show.py)

    def workshop_panel(self) -> WorkshopPanel | None:
        """The panel to mount, or None for a creature without poses or animations."""
        poses, anims = self.workshop_names()
        self._workshop = WorkshopPanel(poses, anims, id="workshop") if poses or anims else None
        return self._workshop

    def workshop_names(self) -> tuple[tuple[str, ...], tuple[str, ...]]:
        if self.creature is None or self.replay:
            return (), ()
        return self.creature.workshop.pose_names, tuple(self.session.animations)

    def workshop_mount(self) -> None:
        """Bind the creature's control keys, start the hold timer and the panel's clock."""
        self._held = {}
        if self.creature is None or self.replay:
            return
        for control in self.creature.workshop.keys:
            self.bind(control.key, f"workshop_key('{control.key}')", show=False)
        problems = self.session.animation_problems
        if problems:  # said once, here; the animations that did load play
            self.notify("\n".join(["animations left out:", *problems]), severity="error",
                        timeout=15)  # fmt: skip
        # Paused until a control key is held: a 25 Hz timer at rest costs a loop wake-up each.
        self._hold_timer = self.set_interval(1 / STEP_HZ, self._step_held, pause=True)
        self._start_gamepad()
        from creature_tui.ui.show import wants_show

        if wants_show():
            self.action_workshop_show()

    def workshop_unmount(self) -> None:
        """Stop the gamepad's reader: no stick may reach a session the console has stopped."""
        if self._gamepad is not None:
            self._gamepad.close()
            self._gamepad = None

    def workshop_refresh(self) -> None:
        """The panel's "what plays" line (called with the other periodic redraws); once a
        playback ends, the sliders show where it left the motors."""
        motion = getattr(self.session, "motion", None)
        text = motion_line(motion, time.monotonic())
        if self._workshop is not None and self._workshop.is_mounted:
            self._workshop.show_motion(text)
        if motion is not None and motion.targets and motion is not self._synced:
            self._synced = motion
            self._show_targets(tuple((m, p) for m, p, _ in motion.targets))

    def _show_targets(self, keys: tuple[tuple[str, str], ...]) -> None:
        for panel in self.screen_stack[0].query(SlidersPanel):
            for slider in panel.sliders():
                if slider.spec.key in keys:
                    slider.set_value(self.session.target(*slider.spec.key))

    def _start_gamepad(self) -> None:
        """The creature's gamepad, when it maps one and the `gamepad` extra is installed."""
        from creature_tui.puppet import gamepad

        ws = self.creature.workshop
        if not (ws.axes or ws.buttons) or not gamepad.available():
            return
        device = gamepad.find_device(self.creature)
        if device is None:
            return

        def failed(text: str) -> None:
            self.call_from_thread(self.notify, text, severity="error")

        self._gamepad = gamepad.GamepadReader(self.session, self.creature, device, failed)
        self.notify(f"gamepad: {device.name}")

    # ------------------------------------------------------------------ intents
    def _can_move(self) -> bool:
        if self.replay or self.creature is None:
            return False
        if not self.session.armed:
            self.notify("not armed: arm (a) first", severity="warning")
            return False
        return True

    def action_workshop_pose(self, index: int) -> None:
        names = self.creature.workshop.pose_names if self.creature is not None else ()
        if index < len(names) and self._can_move():
            self.session.go_pose(names[index])

    def action_workshop_play(self, name: str, loop: bool | None = None) -> None:
        if not self._can_move():
            return
        try:
            self.session.play(name, loop)
        except CreatureError as err:  # a bad animation file: said at start, and again here
            self.notify(f"cannot play {name}: {err}", severity="error")

    def action_workshop_stop(self) -> None:
        if not self.replay:
            self.session.stop_motion()

    def action_workshop_key(self, key: str) -> None:
        control = next(c for c in self.creature.workshop.keys if c.key == key)
        if control.motor is not None:
            if self.session.armed and not self.replay:
                self._held[key] = time.monotonic() + HOLD_S
                if self._hold_timer is not None:
                    self._hold_timer.resume()
        elif control.action == "pose":
            self.action_workshop_pose(self.creature.workshop.pose_names.index(control.target))
        elif control.action == "play":
            self.action_workshop_play(str(control.target))
        elif control.action == "stop":
            self.action_workshop_stop()
        elif control.action == "estop":
            self.action_estop()

    def _step_held(self) -> None:
        if not self.screen_stack:  # a tick while the app closes: a key held at quit moves no more
            self._held.clear()
        now = time.monotonic()
        for key, until in list(self._held.items()):
            if now > until or not self.session.armed:
                del self._held[key]
                continue
            control = next(c for c in self.creature.workshop.keys if c.key == key)
            motor = self.creature.motor_by_id(control.motor)
            module, pin = motor.key
            fraction = motor.to_fraction(self.session.target(module, pin))
            self.session.set_fraction(module, pin, fraction + control.rate / STEP_HZ)
            self._show_targets((motor.key,))
        if not self._held and self._hold_timer is not None:
            self._hold_timer.pause()

    def action_workshop_capture(self) -> None:
        from creature_tui.puppet.capture import Capture

        if self.replay or self.creature is None:
            return
        if self._capture is None:
            self._capture = Capture(self.session)
        if not self._capture.active:
            self._capture.start(time.monotonic())
            self.notify("capturing: move the sliders, m again to stop")
            return
        samples = self._capture.take(time.monotonic())
        name = f"Capture {time.strftime('%H:%M:%S')}"
        # An hour of samples is seconds of simplifying: off the loop, which takes space too.
        self.run_worker(lambda: self._save_capture(samples, name), name="capture",
                        group="capture", thread=True, exit_on_error=False)  # fmt: skip

    def _save_capture(self, samples: list[Any], name: str) -> None:
        """In a worker thread: simplify and write the take, then tell the loop."""
        from creature_tui.puppet.capture import save_take

        try:
            saved = save_take(samples, self.creature, name)
        except OSError as err:
            text = f"capture not saved: {err.strerror or err}"
            with contextlib.suppress(RuntimeError):  # the console closed meanwhile
                self.call_from_thread(self.notify, text, severity="error")
            return
        with contextlib.suppress(RuntimeError):
            self.call_from_thread(self._capture_saved, name, saved)

    def _capture_saved(self, name: str, saved: Any) -> None:
        if saved is None:
            self.notify("capture stopped: nothing moved", severity="warning")
            return
        gave_up = saved.describe()
        self.notify(f"captured {name}: {saved.path}" + (f" ({gave_up})" if gave_up else ""))
        animations = self.session.animations
        animations[name] = saved.animation
        for panel in self.screen_stack[0].query(WorkshopPanel):
            panel.animations = tuple(animations)
            panel.refresh()

    def action_workshop_show(self) -> None:
        from creature_tui.ui.show import ShowScreen

        if not self.show_mode and not self.replay:
            self.push_screen(ShowScreen())

    def workshop_commands(self) -> Any:
        """Palette entries: every pose, every animation (once and looping), stop, capture."""
        poses, anims = self.workshop_names()
        for i, name in enumerate(poses):
            key = f" ({i + 1})" if i < 9 else ""
            yield SystemCommand(f"Pose: {name}", f"Ramp to the pose{key}",
                                lambda i=i: self.action_workshop_pose(i))  # fmt: skip
        for name in anims:
            yield SystemCommand(f"Play: {name}", "Play the animation once",
                                lambda n=name: self.action_workshop_play(n, False))  # fmt: skip
            yield SystemCommand(f"Loop: {name}", "Play the animation until stopped (s)",
                                lambda n=name: self.action_workshop_play(n, True))  # fmt: skip
        if poses or anims:
            yield SystemCommand("Stop motion", "Stop the pose or animation (s)",
                                self.action_workshop_stop)  # fmt: skip
            yield SystemCommand("Capture", "Start or stop capturing slider moves (m)",
                                self.action_workshop_capture)  # fmt: skip
            yield SystemCommand("Show mode", "The projector layout (ctrl+g)",
                                self.action_workshop_show)  # fmt: skip
