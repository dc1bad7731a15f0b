"""The help screen: every key and what each panel shows."""

from __future__ import annotations

from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import VerticalScroll
from textual.screen import ModalScreen
from textual.widgets import Markdown

HELP = """\
# creature-tui console

| key | action |
|---|---|
| **space** | **ESTOP**: works whatever has focus, even in a text field |
| a / z | arm / disarm motion (frames flow only while armed and READY) |
| r | re-arm after ESTOP: reconnect and run the handshake again |
| c / x | connect / disconnect every module |
| b | flush: send the bell, the board drops its partial input line |
| p | follow or pause the log |
| / | jump to the log filter (a regex; type `\\s` for a space: space is ESTOP) |
| tab / shift+tab | move between panels and sliders |
| ← → ↑ ↓ | slider: 1 % steps |
| page up / page down | slider: 10 % steps |
| home / end | slider: 0 % / 100 % (the min / max end; swapped for an inverted motor) |
| d | slider: its default position |
| ctrl+p | command palette: every action, the theme, a screenshot |
| ctrl+r | start or stop recording (when available) |
| ? or f1 | this help; escape closes it |
| ctrl+q | quit: stop frames, close the ports |

Mouse: click or drag a slider to set it, the wheel steps it by 1 %.

**Connection**: pick a port found on this machine or type a URL, then *Use port*.
Per module: link state (waiting for INIT, configuring, READY, ESTOP, lost), board
version, PING round trip (last, mean/worst), lines in and out, bad lines.

**Telemetry**: board temperature and power rails with graphs, PWM motors' sensed
position and power, Dynamixels' temperature, load, voltage and position. Yellow is over
the creature's warning threshold, red over its limit; grey italics is a stale reading;
an offline servo says OFFLINE.

**STATS**: every counter the board reports, its change since the last report; a red
mark when a trouble counter (CHKFAIL, F_PARSE, IN_DROP, OUT_DROP, DXL_*) moves.

**Log**: the board's logs and the console's own events, filtered by level and text.
"""


class HelpScreen(ModalScreen[None]):
    """Keys and panels; any of escape, q, ? or f1 closes it."""

    DEFAULT_CSS = """
    HelpScreen { align: center middle; }
    HelpScreen > VerticalScroll { width: 90%; max-width: 100; height: 90%;
                                  border: thick $primary; background: $surface; }
    """
    BINDINGS = [Binding("escape,q,question_mark,f1", "dismiss", "Close")]

    def compose(self) -> ComposeResult:
        with VerticalScroll():
            yield Markdown(HELP)
