"""The help screen: every key and what each panel shows."""

from __future__ import annotations

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import VerticalScroll
from textual.screen import ModalScreen
from textual.widgets import Static

from creature_tui.ui.replaybar import REPLAY_KEYS

KEYS = [
    ("space", "ESTOP, whatever has focus, except while a text field has it (space types there)"),
    ("ctrl+e", "ESTOP everywhere, text fields too (it never types); the red ESTOP button too"),
    ("a / z", "arm / disarm motion (frames flow only while armed and READY)"),
    ("r", "re-arm after ESTOP, once the board is back from its power cycle and READY"),
    ("v", "to the motors: the first slider (tab goes there first too)"),
    ("g", "plot: motors' target against position, any series; p pauses, ← → read, ^s saves"),
    ("t", "the full STATS table"),
    ("ctrl+o", "ports: put a module on another port or URL"),
    ("c / x", "connect / disconnect the chosen module (or all)"),
    ("b", "flush: send the bell, the board drops its partial input line"),
    ("p", "follow or pause the log"),
    ("/", "jump to the log filter (a regex; a bad one turns red and the log stays)"),
    ("← → ↑ ↓", "slider: 1 % steps"),
    ("page up / down", "slider: 10 % steps"),
    ("home / end", "slider: 0 % / 100 % (min / max end; swapped for an inverted motor)"),
    ("d", "slider: its default position (the ┼ mark on its track)"),
    ("ctrl+p", "command palette: every action, the theme, a screenshot"),
    ("ctrl+r", "start or stop recording (the state line shows ● REC and the file)"),
    ("? or f1", "this help; escape closes it"),
    ("ctrl+q", "quit: stop frames, close the ports"),
]

PANELS = """\
Mouse: click or drag a slider to set it, the wheel steps it by 1 %.

[b]State line[/b] (top): the ESTOP button, the creature, each module's state, ARMED or
DISARMED, the ESTOP key that works right now, ● REC while recording; Arm / Disarm.

[b]Health strip[/b]: the board's trouble counters (CHKFAIL, F_PARSE, IN_DROP, OUT_DROP,
DXL_ERR, DXL_TO, summed over modules; "-" where no board reports one), the host's bad
lines and checksum failures, and stale readings. Red with ▲: it moved in the last report
(a host counter: in the last 10 s).

[b]Connection[/b]: per module, the link state, board version, PING round trip (last,
mean/worst), lines in and out, bad lines and port. Its buttons show until every module
is READY; a line under it says what to do (a halted board, a refused board).

[b]Motors[/b]: one row per motor, named as the creature file names it: module/pin, the
commanded value, the sensed one (≈; "—" where the board reports none: PWM servos on
version 3 and 4 boards), the slider (┼ marks the default), the position over the last
60 s on the motor's own range (sensed where reported, else commanded), and a
Dynamixel's temperature and load (yellow over the warning, red over the limit).

[b]Board[/b]: temperature and each power rail. Each graph covers 60 s on the scale
written after it: temperature up to its limit, MP_IN in watts up to the limit, a rail
at its nominal ± 10 %. Grey italics is a stale reading.

[b]Log[/b]: the board's logs and the console's own events, filtered by level and text."""


def help_text(replay: bool = False) -> Text:
    """Keys and panels as one text (a Markdown widget took over a second to open)."""
    out = Text.from_markup("[b]creature-tui console[/b]\n\n")
    for key, what in KEYS + (REPLAY_KEYS if replay else []):
        out.append(f"{key:>16}  ", "bold")
        out.append(what + "\n")
    out.append("\n")
    out.append(Text.from_markup(PANELS))
    return out


class HelpScreen(ModalScreen[None]):
    """Keys and panels; any of escape, q, ? or f1 closes it."""

    DEFAULT_CSS = """
    HelpScreen { align: center middle; }
    HelpScreen > VerticalScroll { width: 90%; max-width: 100; height: 90%;
                                  border: thick $primary; background: $surface;
                                  padding: 1 2; }
    """
    BINDINGS = [Binding("escape,q,question_mark,f1", "dismiss", "Close")]

    def __init__(self, replay: bool = False) -> None:
        super().__init__()
        self.replay = replay  # a replay's help lists its keys too

    def compose(self) -> ComposeResult:
        with VerticalScroll():
            yield Static(help_text(self.replay), id="help-text")
