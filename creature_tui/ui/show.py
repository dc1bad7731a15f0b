"""Show mode: the projector layout, where only poses, animations and ESTOP answer keys."""

from __future__ import annotations

import time
from typing import Any

from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Grid, Horizontal, Vertical
from textual.screen import ModalScreen, Screen
from textual.widgets import Button, Static

from creature_tui.ui.workshop import motion_line

# The app's actions that still work in show mode (CreatureApp.check_action refuses the rest:
# no disconnect, connect, flush, port picker, palette, re-arm or quit). Arm and disarm stay,
# so a show can start disarmed (arming still refuses after an ESTOP). ESTOP is the space
# bar, taken before any binding (CreatureApp.on_event), so it never depends on this list.
SHOW_ALLOWED = frozenset(
    {"estop", "arm", "disarm", "workshop_pose", "workshop_play", "workshop_stop", "workshop_key"}
)
LEAVE_KEY = "ctrl+l"  # not ctrl+e: that is ESTOP, everywhere
_start_in_show = [False]


def request_show() -> None:
    """`creature-tui --show`: the console opens in show mode."""
    _start_in_show[0] = True


def wants_show() -> bool:
    return _start_in_show[0]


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
    BINDINGS = [Binding(LEAVE_KEY, "leave_show", "Leave show mode")]

    def compose(self) -> ComposeResult:
        app: Any = self.app
        creature = app.creature
        yield Static(big(creature.name if creature else "creature"), id="show-title")
        with Horizontal(id="show-state"):
            yield Static("DISARMED", id="show-armed")
            yield Static(f"{big('estop')}\n\nSPACE", id="show-estop")
        yield Static("", id="show-playing")
        with Vertical():
            yield Grid(*self._buttons(app), id="show-buttons")
        yield Static(f"a arm   z disarm   {LEAVE_KEY}: leave show mode", id="show-help")

    def _buttons(self, app: Any) -> list[Button]:
        poses, anims = app.workshop_names()
        keys = {c.target: c.key for c in (app.creature.workshop.keys if app.creature else ())
                if c.action == "play"}  # fmt: skip
        buttons = [Button(f"{i + 1}  {label(name)}" if i < 9 else label(name), id=f"pose-{i}",
                          variant="primary") for i, name in enumerate(poses)]  # fmt: skip
        for i, name in enumerate(anims):
            key = f"{keys[name]}  " if name in keys else ""
            buttons.append(Button(f"{key}▶ {label(name)}", id=f"anim-{i}", variant="success"))
        buttons.append(Button("s  ■ STOP", id="stop", variant="warning"))
        return buttons

    def on_mount(self) -> None:
        app: Any = self.app
        app.show_mode = True
        self.refresh_state()
        self.set_interval(0.25, self.refresh_state)

    def on_unmount(self) -> None:
        app: Any = self.app
        app.show_mode = False

    def refresh_state(self) -> None:
        app: Any = self.app
        armed = bool(app.session.armed) and not app.view.estopped
        indicator = self.query_one("#show-armed", Static)
        word = "ESTOP" if app.view.estopped else ("ARMED" if armed else "DISARMED")
        indicator.update(big(word))
        indicator.set_class(armed, "-armed")
        playing = motion_line(getattr(app.session, "motion", None), time.monotonic())
        self.query_one("#show-playing", Static).update(playing)

    def on_button_pressed(self, event: Button.Pressed) -> None:
        app: Any = self.app
        bid = event.button.id or ""
        if bid.startswith("pose-"):
            app.action_workshop_pose(int(bid[5:]))
        elif bid.startswith("anim-"):
            app.action_workshop_play(app.workshop_names()[1][int(bid[5:])])
        elif bid == "stop":
            app.action_workshop_stop()

    def action_leave_show(self) -> None:
        def done(leave: bool | None) -> None:
            if leave:
                app: Any = self.app
                app.show_mode = False
                self.dismiss()
                app.refresh_bindings()  # the console, on top again: its footer asks anew

        self.app.push_screen(LeaveShow(), done)
