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
    ("space", "ESTOP: works whatever has focus, even in a text field"),
    ("a / z", "arm / disarm motion (frames flow only while armed and READY)"),
    ("r", "re-arm after ESTOP: reconnect, handshake again, reset the watchdog"),
    ("c / x", "connect / disconnect the module chosen in the panel (or all)"),
    ("b", "flush: send the bell, the board drops its partial input line"),
    ("p", "follow or pause the log"),
    ("/", "jump to the log filter (a regex; type \\s for a space: space is ESTOP)"),
    ("tab / shift+tab", "move between panels and sliders"),
    ("← → ↑ ↓", "slider: 1 % steps"),
    ("page up / down", "slider: 10 % steps"),
    ("home / end", "slider: 0 % / 100 % (min / max end; swapped for an inverted motor)"),
    ("d", "slider: its default position"),
    ("ctrl+p", "command palette: every action, the theme, a screenshot"),
    ("ctrl+r", "start or stop recording (when available)"),
    ("? or f1", "this help; escape closes it"),
    ("ctrl+q", "quit: stop frames, close the ports"),
]

PANELS = """\
Mouse: click or drag a slider to set it, the wheel steps it by 1 %.

[b]Connection[/b]: pick a port found on this machine or type a URL, then Use port.
Per module: link state (waiting for INIT, configuring, READY, ESTOP, lost), board
version, PING round trip (last, mean/worst), lines in and out, bad lines.

[b]Telemetry[/b]: board temperature and power rails with graphs, PWM motors' sensed
position and power, Dynamixels' temperature, load, voltage and position. Yellow is over
the creature's warning threshold, red over its limit; grey italics is a stale reading;
an offline servo says OFFLINE.

[b]STATS[/b]: every counter the board reports, its change since the last report; a red
mark when a trouble counter (CHKFAIL, F_PARSE, IN_DROP, OUT_DROP, DXL_*) moves.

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
