"""The state line (ESTOP button, creature, modules, ARMED, ESTOP key, recording) and banners."""

from __future__ import annotations

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal
from textual.widgets import Button, Static

ESTOP_KEY = "space"
ESTOP_KEY_ALT = "ctrl+e"  # never types: ESTOP while a text field has focus
ESTOP_GROUP = Binding.Group("ESTOP")
# The app's, on every screen and over every dialog: priority bindings win over whatever has
# the focus and over any key a creature file binds. A text field takes space (it types there).
ESTOP_BINDINGS = [
    Binding(ESTOP_KEY, "estop_key", "ESTOP", priority=True, group=ESTOP_GROUP),
    Binding(ESTOP_KEY_ALT, "estop", "ESTOP", priority=True, group=ESTOP_GROUP, key_display="^e"),
]
HALTED_TEXT = (
    "board halted by ESTOP — power-cycle it (unplug its power, or press the board's reset)"
)
BACK_TEXT = "the board is back and READY: press r to re-arm, then a to arm"
COMING_BACK_TEXT = "the board is coming back: waiting for READY"
POWER_CYCLE = "Power-cycle the simulated board"
_STATE_STYLE = {"READY": "bold green", "ESTOP": "bold white on red", "lost": "bold red",
                "refused": "bold red", "disconnected": "dim"}  # fmt: skip


class KeyButton(Button, can_focus=False):
    """A button that has a key: Tab passes it by, on to the motors."""


def state_style(word: str) -> str:
    return _STATE_STYLE.get(word, "bold yellow")


def state_text(name: str, modules: list[tuple[str, str]], armed: bool, estop_key: str,
               recording: str | None, width: int = 200) -> Text:  # fmt: skip
    """The state line: each part one span, so no colour ever splits a word."""
    sep = (" │ ", "dim")
    parts: list[tuple[str, str] | Text] = [(name, "bold")]
    for module, word in modules:
        parts += [sep, (f"{module} ", "bold"), (word, state_style(word))]
    parts += [sep, ("ARMED", "bold black on green") if armed else ("DISARMED", "bold yellow")]
    if recording is not None:
        parts += [sep, ("● REC", "bold red")]
    parts += [sep, ("ESTOP ", "bold"), (estop_key, "bold red")]
    out = Text.assemble(*parts, no_wrap=True, overflow="ellipsis")
    if len(out) > width and estop_key.endswith("ctrl+e"):  # shorter, never cut
        return state_text(name, modules, armed, estop_key.replace("ctrl+e", "^e"), recording,
                          width)  # fmt: skip
    if recording and len(out) + 3 + len(recording) <= width:  # the file's name where it fits
        out.append_text(Text.assemble(sep, (recording, "")))
    out.truncate(max(10, width), overflow="ellipsis")
    return out


class StateLine(Horizontal):
    """One line at every size; its buttons run the screen's actions (no session in here).

    A replay's (not `live`) has no Arm or Disarm: nothing there reaches a board.
    """

    DEFAULT_CSS = """
    StateLine { height: 1; background: $panel; }
    StateLine Button { margin: 0 0 0 1; min-width: 5; }
    StateLine #estop { background: $estop-background; color: $estop-foreground;
                       text-style: bold; margin: 0; }
    StateLine #state-text { width: 1fr; height: 1; padding: 0 1; text-wrap: nowrap;
                            text-overflow: ellipsis; }
    StateLine #rearm { display: none; }
    StateLine.-rearm #rearm { display: block; }
    """

    def __init__(self, live: bool = True, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.live = live

    def compose(self) -> ComposeResult:
        yield KeyButton("ESTOP", id="estop", action="app.estop", compact=True)
        yield Static("", id="state-text")
        yield KeyButton("Re-arm r", id="rearm", action="screen.rearm", variant="warning",
                     compact=True)  # fmt: skip
        if self.live:
            yield KeyButton("Arm a", id="arm", action="screen.arm", variant="success", compact=True)
            yield KeyButton("Disarm z", id="disarm", action="screen.disarm", compact=True)

    def show(self, text: Text, rearm: bool) -> None:
        label = self.query_one("#state-text", Static)
        if label.content != text:
            label.update(text, layout=False)
        self.set_class(rearm, "-rearm")


class Banner(Horizontal):
    """A full-width banner that cannot be missed; hidden while it has nothing to say.

    The ESTOP banner carries a power-cycle button in the demo (`with_power_cycle`).
    """

    DEFAULT_CSS = """
    Banner { display: none; height: auto; padding: 0 1; }
    Banner.-shown { display: block; }
    Banner > Static { width: 1fr; height: auto; text-style: bold; }
    Banner > Button { display: none; margin: 0 0 0 1; }
    Banner.-cycle > Button { display: block; }
    Banner.-estop { background: $estop-background; color: $estop-foreground; }
    Banner.-estop > Static { color: $estop-foreground; }
    Banner.-warning, Banner.-warning > Static { background: $warning; color: $background; }
    Banner.-limit, Banner.-limit > Static { background: $error; color: $background; }
    """

    def __init__(self, with_power_cycle: bool = False, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.with_power_cycle = with_power_cycle
        self.text = ""

    def compose(self) -> ComposeResult:
        yield Static("", classes="banner-text")
        if self.with_power_cycle:
            yield Button(POWER_CYCLE, id="power-cycle", action="screen.power_cycle", compact=True)

    def show(self, text: str, kind: str, power_cycle: bool = False) -> None:
        if text != self.text:
            self.text = text
            self.query_one(".banner-text", Static).update(text)
        for k in ("-estop", "-warning", "-limit"):
            self.set_class(k == f"-{kind}", k)
        self.set_class(power_cycle and self.with_power_cycle, "-cycle")
        self.add_class("-shown")

    def hide(self) -> None:
        self.remove_class("-shown")

    @property
    def shown(self) -> bool:
        return self.has_class("-shown")
