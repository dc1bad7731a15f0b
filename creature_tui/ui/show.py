"""Show mode: the projector screen. It binds arm and disarm, the poses and the creature's
control keys, and leaving; ESTOP is the app's, as on every screen. Nothing else is bound."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any, ClassVar, Protocol

from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Grid, Horizontal, Vertical
from textual.screen import ModalScreen, Screen
from textual.widgets import Button, Static

from creature_tui.ui.workshop import POSE_BINDINGS, motion_line

if TYPE_CHECKING:
    from creature_tui.session.api import SessionLike
    from creature_tui.ui.view_state import Console
    from creature_tui.ui.workshop import Workbench

LEAVE_KEY = "ctrl+l"  # not ctrl+e: that is ESTOP, everywhere


class Stage(Protocol):
    """What the show screen drives: the console screen under it (its actions are the intents)."""

    session: SessionLike
    workbench: Workbench | None

    @property
    def console(self) -> Console: ...

    def action_arm(self) -> None: ...

    def action_disarm(self) -> None: ...

    def action_workshop_pose(self, index: int) -> None: ...

    def action_workshop_stop(self) -> None: ...

    def action_workshop_key(self, key: str) -> None: ...


def big(text: str) -> str:
    """Projector lettering: capitals spaced out."""
    return " ".join(text.upper())


def label(name: str) -> str:
    """A pose or animation name for a button: `mouth_open` reads "mouth open"."""
    return name.replace("_", " ")


class LeaveShow(ModalScreen[bool]):
    """The confirmation: `y` leaves show mode; any other key stays."""

    DEFAULT_CSS = """
    LeaveShow { align: center middle; }
    LeaveShow > Static { width: 50; height: 5; border: heavy $warning; background: $surface;
                         content-align: center middle; text-style: bold; }
    """
    BINDINGS = [Binding("y", "leave", "Leave")]

    def compose(self) -> ComposeResult:
        yield Static("Leave show mode?\n\n[b]y[/b] yes    any other key: stay")

    def action_leave(self) -> None:
        self.dismiss(True)

    def on_key(self, event: Any) -> None:
        if event.key not in ("y", "space"):  # space stays ESTOP (the app takes it first)
            event.stop()
            self.dismiss(False)


class ShowScreen(Screen[None]):
    """Big name, ARMED state, the ESTOP key, poses and animations as large buttons."""

    DEFAULT_CSS = """
    ShowScreen { background: $background; padding: 0 1; }
    ShowScreen #show-title { height: 3; content-align: center middle; text-style: bold;
                             color: $text; background: $primary-darken-2; }
    ShowScreen #show-state { height: 5; margin-top: 1; }
    ShowScreen #show-armed { width: 1fr; height: 5; content-align: center middle;
                             text-align: center; text-style: bold; border: heavy $warning;
                             color: $warning; }
    ShowScreen #show-armed.-armed { border: heavy $success; color: $background;
                                    background: $success; }
    ShowScreen #show-estop { width: 1fr; height: 5; margin-left: 2; content-align: center middle;
                             text-align: center;
                             text-style: bold; background: $estop-background;
                             color: $estop-foreground; }
    ShowScreen #show-playing { height: 3; content-align: center middle; text-style: bold; }
    ShowScreen Grid { grid-size: 3; grid-gutter: 1 2; height: 1fr; }
    ShowScreen Button { width: 100%; height: 100%; min-height: 3; text-style: bold; }
    ShowScreen #show-help { height: 1; color: $text-muted; content-align: center middle; }
    """
    BINDINGS: ClassVar[list[BindingType]] = [
        # A show may start disarmed: arm and disarm stay (arming still refuses after an ESTOP).
        Binding("a", "arm", "Arm"),
        Binding("z", "disarm", "Disarm"),
        *POSE_BINDINGS,  # poses 1-9 and stop (ui/workshop.py)
        Binding(LEAVE_KEY, "leave_show", "Leave show mode"),
    ]

    def __init__(self, below: Stage) -> None:
        super().__init__()
        self.below = below  # the console under it: its actions are the intents
        self.workbench = below.workbench
        if self.workbench is not None:
            self.workbench.bind_controls(self)  # the creature's keys work here too

    def compose(self) -> ComposeResult:
        creature = self.below.console.creature
        yield Static(big(creature.name if creature else "creature"), id="show-title")
        with Horizontal(id="show-state"):
            yield Static("DISARMED", id="show-armed")
            yield Static(f"{big('estop')}\n\nSPACE", id="show-estop")
        yield Static("", id="show-playing")
        with Vertical():
            yield Grid(*self._buttons(), id="show-buttons")
        yield Static(f"a arm   z disarm   {LEAVE_KEY}: leave show mode", id="show-help")

    def _names(self) -> tuple[tuple[str, ...], tuple[str, ...]]:
        return self.workbench.names() if self.workbench is not None else ((), ())

    def _buttons(self) -> list[Button]:
        poses, anims = self._names()
        creature = self.below.console.creature
        keys = {c.target: c.key for c in (creature.workshop.keys if creature else ())
                if c.action == "play"}  # fmt: skip
        buttons = [Button(f"{i + 1}  {label(name)}" if i < 9 else label(name), id=f"pose-{i}",
                          variant="primary") for i, name in enumerate(poses)]  # fmt: skip
        for i, name in enumerate(anims):
            key = f"{keys[name]}  " if name in keys else ""
            buttons.append(Button(f"{key}▶ {label(name)}", id=f"anim-{i}", variant="success"))
        buttons.append(Button("s  ■ STOP", id="stop", variant="warning"))
        return buttons

    def on_mount(self) -> None:
        self.refresh_state()
        self.set_interval(0.25, self.refresh_state)

    def refresh_state(self) -> None:
        view, session = self.below.console.view, self.below.session
        armed = bool(session.armed) and not view.estopped
        indicator = self.query_one("#show-armed", Static)
        word = "ESTOP" if view.estopped else ("ARMED" if armed else "DISARMED")
        indicator.update(big(word))
        indicator.set_class(armed, "-armed")
        playing = motion_line(session.motion, time.monotonic())
        self.query_one("#show-playing", Static).update(playing)

    def on_button_pressed(self, event: Button.Pressed) -> None:
        bid = event.button.id or ""
        if bid.startswith("pose-"):
            self.below.action_workshop_pose(int(bid[5:]))
        elif bid.startswith("anim-") and self.workbench is not None:
            self.workbench.play(self._names()[1][int(bid[5:])])
        elif bid == "stop":
            self.below.action_workshop_stop()

    # ------------------------------------------------------------------ its keys
    def action_arm(self) -> None:
        self.below.action_arm()

    def action_disarm(self) -> None:
        self.below.action_disarm()

    def action_workshop_pose(self, index: int) -> None:
        self.below.action_workshop_pose(index)

    def action_workshop_stop(self) -> None:
        self.below.action_workshop_stop()

    def action_workshop_key(self, key: str) -> None:
        self.below.action_workshop_key(key)

    def action_leave_show(self) -> None:
        def done(leave: bool | None) -> None:
            if leave:
                self.dismiss()
                self.app.refresh_bindings()  # the console, on top again: its footer asks anew

        self.app.push_screen(LeaveShow(), done)
