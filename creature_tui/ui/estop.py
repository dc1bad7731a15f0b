"""The safety strip: ARMED/DISARMED, the red ESTOP button, arm and re-arm, and the banners."""

from __future__ import annotations

from textual.app import ComposeResult
from textual.containers import Horizontal
from textual.reactive import reactive
from textual.widgets import Button, Static

ESTOP_TEXT = (
    "EMERGENCY STOP: motors halted, sliders locked. Press r (Re-arm) to reconnect, then a to arm."
)


class ArmedIndicator(Static):
    """A large, coloured word: ARMED or DISARMED."""

    DEFAULT_CSS = """
    ArmedIndicator { width: auto; min-width: 12; height: 3; content-align: center middle;
                     padding: 0 2; text-style: bold; border: tall $warning; color: $warning; }
    ArmedIndicator.-armed { border: tall $success; color: $background; background: $success; }
    """
    armed: reactive[bool] = reactive(False)

    def render(self) -> str:
        return "ARMED" if self.armed else "DISARMED"

    def watch_armed(self, armed: bool) -> None:
        self.set_class(armed, "-armed")


class SafetyBar(Horizontal):
    """Buttons post intents through the app's actions; nothing here talks to a session."""

    DEFAULT_CSS = """
    SafetyBar { height: 3; }
    SafetyBar Button { margin: 0 1 0 0; min-width: 10; }
    SafetyBar #estop { background: $estop-background; color: $estop-foreground;
                       text-style: bold; min-width: 18; }
    SafetyBar #safety-title { width: 1fr; height: auto; content-align: left middle;
                              padding: 0 1; text-style: bold; }
    """

    def compose(self) -> ComposeResult:
        yield Button("ESTOP (space)", id="estop", action="app.estop")
        yield ArmedIndicator(id="armed")
        yield Button("Arm (a)", id="arm", action="app.arm", variant="success")
        yield Button("Disarm (z)", id="disarm", action="app.disarm")
        yield Button("Re-arm (r)", id="rearm", action="app.rearm", variant="warning")
        yield Static("", id="safety-title")


class Banner(Static):
    """A full-width banner that cannot be missed; hidden while it has nothing to say."""

    DEFAULT_CSS = """
    Banner { display: none; height: auto; padding: 0 1; text-style: bold;
             content-align: center middle; }
    Banner.-shown { display: block; }
    Banner.-estop { background: $estop-background; color: $estop-foreground; height: 3; }
    Banner.-warning { background: $warning; color: $background; }
    Banner.-limit { background: $error; color: $background; }
    """

    def show(self, text: str, kind: str) -> None:
        self.update(text)
        for k in ("-estop", "-warning", "-limit"):
            self.set_class(k == f"-{kind}", k)
        self.add_class("-shown")

    def hide(self) -> None:
        self.remove_class("-shown")

    @property
    def shown(self) -> bool:
        return self.has_class("-shown")
