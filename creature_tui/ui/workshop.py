"""The workshop on the live session: poses, animations, control keys, capture, the gamepad and
the poses panel; the console and show screens bind its keys and call it."""

from __future__ import annotations

import contextlib
import time
from typing import TYPE_CHECKING, Any

from textual.app import App, SystemCommand
from textual.binding import Binding
from textual.screen import Screen
from textual.widgets import Static

from creature_tui.errors import CreatureError
from creature_tui.ui.sliders import SlidersPanel

if TYPE_CHECKING:
    from collections.abc import Callable, Iterator

    from textual.timer import Timer

    from creature_tui.config.model import Creature
    from creature_tui.session.api import SessionLike

HOLD_S = 0.3  # a held key repeats faster than this in every terminal: it moves until released
STEP_HZ = 25  # how often held keys step their motors' targets
# The keys the console and the show screen share (each screen's actions call the Workbench).
POSE_BINDINGS = [
    *(Binding(str(i), f"workshop_pose({i - 1})", f"Pose {i}", show=False) for i in range(1, 10)),
    Binding("s", "workshop_stop", "Stop motion", show=False),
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


class Workbench:
    """The workshop's intents on the live session; none exists in a replay (no motor moves).

    Not a widget: the app makes one per run and the screens that have these keys call it.
    """

    def __init__(self, app: App[Any], session: SessionLike, creature: Creature,
                 estop: Callable[[], None]) -> None:  # fmt: skip
        self.app, self.session, self.creature, self.estop = app, session, creature, estop
        self.held: dict[str, float] = {}  # control key -> until when it counts as held
        self.hold_timer: Timer | None = None
        self.panel: WorkshopPanel | None = None  # kept: a query each redraw cost more
        self.capture: Any = None
        self.gamepad: Any = None
        self._synced: Any = None  # the motion event whose end the sliders show

    def names(self) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """(poses, animations): the animations that loaded (a bad file is left out)."""
        return self.creature.workshop.pose_names, tuple(self.session.animations)

    def make_panel(self) -> WorkshopPanel | None:
        """The panel to mount, or None for a creature without poses or animations."""
        poses, anims = self.names()
        self.panel = WorkshopPanel(poses, anims, id="workshop") if poses or anims else None
        return self.panel

    def bind_controls(self, screen: Screen[Any]) -> None:
        """The creature's control keys on `screen` (the config refuses the console's keys)."""
        for control in self.creature.workshop.keys:  # as App.bind does, for one screen
            screen._bindings.bind(control.key, f"workshop_key('{control.key}')", show=False)

    def start(self) -> None:
        """Say which animation files were left out, start the hold timer (paused), the gamepad."""
        problems = self.session.animation_problems
        if problems:  # said once, here; the animations that did load play
            self.app.notify("\n".join(["animations left out:", *problems]), severity="error",
                            timeout=15)  # fmt: skip
        # Paused until a control key is held: a 25 Hz timer at rest costs a loop wake-up each.
        self.hold_timer = self.app.set_interval(1 / STEP_HZ, self.step_held, pause=True)
        self._start_gamepad()

    def close(self) -> None:
        """Stop the gamepad's reader: no stick may reach a session the console has stopped."""
        if self.gamepad is not None:
            self.gamepad.close()
            self.gamepad = None

    def refresh(self) -> None:
        """The panel's "what plays" line (called with the other periodic redraws); once a
        playback ends, the sliders show where it left the motors."""
        motion = self.session.motion
        text = motion_line(motion, time.monotonic())
        if self.panel is not None and self.panel.is_mounted:
            self.panel.show_motion(text)
        if motion is not None and motion.targets and motion is not self._synced:
            self._synced = motion
            self._show_targets(tuple((m, p) for m, p, _ in motion.targets))

    def _show_targets(self, keys: tuple[tuple[str, str], ...]) -> None:
        for panel in self.app.screen_stack[0].query(SlidersPanel):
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
        app = self.app

        def failed(text: str) -> None:
            app.call_from_thread(app.notify, text, severity="error")

        self.gamepad = gamepad.GamepadReader(self.session, self.creature, device, failed)
        app.notify(f"gamepad: {device.name}")

    # ------------------------------------------------------------------ intents
    def _can_move(self) -> bool:
        if not self.session.armed:
            self.app.notify("not armed: arm (a) first", severity="warning")
            return False
        return True

    def pose(self, index: int) -> None:
        names = self.creature.workshop.pose_names
        if index < len(names) and self._can_move():
            self.session.go_pose(names[index])

    def play(self, name: str, loop: bool | None = None) -> None:
        if not self._can_move():
            return
        try:
            self.session.play(name, loop)
        except CreatureError as err:  # a bad animation file: said at start, and again here
            self.app.notify(f"cannot play {name}: {err}", severity="error")

    def stop(self) -> None:
        self.session.stop_motion()

    def key(self, key: str) -> None:
        control = next(c for c in self.creature.workshop.keys if c.key == key)
        if control.motor is not None:
            if self.session.armed:
                self.held[key] = time.monotonic() + HOLD_S
                if self.hold_timer is not None:
                    self.hold_timer.resume()
        elif control.action == "pose":
            self.pose(self.creature.workshop.pose_names.index(control.target))
        elif control.action == "play":
            self.play(str(control.target))
        elif control.action == "stop":
            self.stop()
        elif control.action == "estop":
            self.estop()

    def step_held(self) -> None:
        if not self.app.screen_stack:  # a tick while the app closes: a key held moves no more
            self.held.clear()
        now = time.monotonic()
        for key, until in list(self.held.items()):
            if now > until or not self.session.armed:
                del self.held[key]
                continue
            control = next(c for c in self.creature.workshop.keys if c.key == key)
            assert control.motor is not None  # held keys are the ones that move a motor
            motor = self.creature.motor_by_id(control.motor)
            module, pin = motor.key
            fraction = motor.to_fraction(self.session.target(module, pin))
            self.session.set_fraction(module, pin, fraction + control.rate / STEP_HZ)
            self._show_targets((motor.key,))
        if not self.held and self.hold_timer is not None:
            self.hold_timer.pause()

    def toggle_capture(self) -> None:
        from creature_tui.puppet.capture import Capture

        if self.capture is None:
            self.capture = Capture(self.session)
        if not self.capture.active:
            self.capture.start(time.monotonic())
            self.app.notify("capturing: move the sliders, m again to stop")
            return
        samples = self.capture.take(time.monotonic())
        name = f"Capture {time.strftime('%H:%M:%S')}"
        # An hour of samples is seconds of simplifying: off the loop, which takes space too.
        self.app.run_worker(lambda: self._save_capture(samples, name), name="capture",
                            group="capture", thread=True, exit_on_error=False)  # fmt: skip

    def _save_capture(self, samples: list[Any], name: str) -> None:
        """In a worker thread: simplify and write the take, then tell the loop."""
        from creature_tui.puppet.capture import save_take

        app = self.app
        try:
            saved = save_take(samples, self.creature, name)
        except OSError as err:
            text = f"capture not saved: {err.strerror or err}"
            with contextlib.suppress(RuntimeError):  # the console closed meanwhile
                app.call_from_thread(app.notify, text, severity="error")
            return
        with contextlib.suppress(RuntimeError):
            app.call_from_thread(self._capture_saved, name, saved)

    def _capture_saved(self, name: str, saved: Any) -> None:
        if saved is None:
            self.app.notify("capture stopped: nothing moved", severity="warning")
            return
        gave_up = saved.describe()
        self.app.notify(f"captured {name}: {saved.path}" + (f" ({gave_up})" if gave_up else ""))
        animations = self.session.animations
        animations[name] = saved.animation
        if self.panel is not None:
            self.panel.animations = tuple(animations)
            self.panel.refresh()

    def commands(self, show: Any) -> Iterator[SystemCommand]:
        """Palette entries: every pose, every animation (once and looping), stop, capture,
        and `show`, the action that opens the show screen."""
        poses, anims = self.names()
        for i, name in enumerate(poses):
            key = f" ({i + 1})" if i < 9 else ""
            yield SystemCommand(f"Pose: {name}", f"Ramp to the pose{key}",
                                lambda i=i: self.pose(i))  # fmt: skip
        for name in anims:
            yield SystemCommand(f"Play: {name}", "Play the animation once",
                                lambda n=name: self.play(n, False))  # fmt: skip
            yield SystemCommand(f"Loop: {name}", "Play the animation until stopped (s)",
                                lambda n=name: self.play(n, True))  # fmt: skip
        if poses or anims:
            yield SystemCommand("Stop motion", "Stop the pose or animation (s)", self.stop)
            yield SystemCommand("Capture", "Start or stop capturing slider moves (m)",
                                self.toggle_capture)  # fmt: skip
            yield SystemCommand("Show mode", "The projector layout (ctrl+g)", show)
