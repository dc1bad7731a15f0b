"""The plot view in the real console (`creature-tui --demo`) in tmux, read off the pane: each
motor offered, Neck Pan's lag after a step, and every label whole at the four sizes."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(shutil.which("tmux") is None, reason="tmux is not installed")

MOTORS = ["Jaw", "Eye Left", "Eye Right", "Eyelids", "Tail", "Wings", "Neck Pan", "Neck Tilt",
          "Body Twist"]  # fmt: skip
BOARD = ["A board temp", "A 3V3 voltage", "A MP_IN voltage", "A MP_IN power", "A VBUS voltage"]
TARGET, POSITION = "38;2;0;175;255", "38;2;255;95;215"  # the first two line colours, as escapes
CONSOLE = Path(sys.executable).with_name("creature-tui")


class Pane:
    """One console in a tmux server of its own (its own socket: nothing else is touched)."""

    def __init__(self, tmp: Path, width: int, height: int) -> None:
        self.socket = f"creature-plot-{os.getpid()}-{width}x{height}"
        env = f"XDG_CONFIG_HOME={tmp / 'config'} TEXTUAL_ANIMATIONS=none COLORTERM=truecolor"
        # COLUMNS and LINES (pytest sets them) would override the size of the pane.
        command = f"cd {tmp} && env -u COLUMNS -u LINES {env} {CONSOLE} --demo --no-realtime"
        self.tmux("new-session", "-d", "-s", "c", "-x", str(width), "-y", str(height), command)
        self.tmux("set-option", "-t", "c", "remain-on-exit", "on")  # a crash stays readable

    def tmux(self, *args: str) -> str:
        out = subprocess.run(["tmux", "-L", self.socket, "-f", "/dev/null", *args],
                             capture_output=True, text=True, timeout=10, check=True)  # fmt: skip
        return out.stdout

    def text(self, colours: bool = False) -> str:
        return self.tmux("capture-pane", "-p", *(["-e"] if colours else []), "-t", "c")

    def keys(self, *keys: str, literal: bool = False) -> None:
        self.tmux("send-keys", "-t", "c", *(["-l"] if literal else []), *keys)

    def wait(self, condition: Callable[[str], object], timeout: float = 30.0) -> str:
        end = time.monotonic() + timeout
        while True:
            text = self.text()
            if condition(text):
                return text
            if time.monotonic() > end:
                raise AssertionError(f"timed out; the pane:\n{text}")
            time.sleep(0.1)

    def palette(self, command: str) -> None:
        """Run a palette command by its title, once the palette lists it first."""
        self.keys("C-p")
        self.wait(lambda t: "Search for commands" in t)
        self.keys(command.lower(), literal=True)
        self.wait(lambda t: command in t)
        self.keys("Down", "Enter")  # the best hit highlighted, then chosen
        self.wait(lambda t: "Search for commands" not in t)

    def close(self) -> None:
        subprocess.run(["tmux", "-L", self.socket, "kill-server"], capture_output=True, timeout=10)


@pytest.fixture
def pane(tmp_path: Path, request: pytest.FixtureRequest) -> Iterator[Pane]:
    width, height = request.param
    p = Pane(tmp_path, width, height)
    try:
        p.wait(lambda t: "A READY" in t)
        yield p
    finally:
        p.close()


def _list_rows(text: str) -> list[str]:
    """The rows of the series list: what stands between its borders, without its marks."""
    rows = [m.group(1) for m in re.finditer(r"^▊(.*?)▎", text, re.M)]
    return [r.replace("●", "").strip(" ▔▁") for r in rows]


def _max_error(text: str) -> int:
    found = re.search(r"max error (\d+) ticks", text)
    return int(found.group(1)) if found else -1


@pytest.mark.parametrize("pane", [(100, 30), (120, 40)], indirect=True)
def test_each_motor_is_offered_and_neck_pan_lags_its_step(pane: Pane) -> None:
    pane.keys("a")
    pane.wait(lambda t: "ARMED" in t and "DISARMED" not in t)
    for _ in range(5):  # keys that come as the sliders are enabled can be lost: try again
        pane.keys("v")  # to the motors (the focus moves after this key is handled)
        time.sleep(0.5)  # a person's pace: Tab must come once the first slider has the focus
        pane.keys(*["Tab"] * 6)  # the seventh slider is Neck Pan's
        pane.keys("End")  # a step to its max, 3072
        try:
            pane.wait(lambda t: re.search(r"Neck Pan +A/D1 +3072", t), timeout=3)
            break
        except AssertionError:
            continue
    pane.keys("g")
    text = pane.wait(lambda t: "seconds ago" in t and "target 3072" in t)
    assert [r for r in _list_rows(text) if r][: len(MOTORS)] == MOTORS
    assert "Neck Pan A/D1 1024" in text  # shown at the start: the first that reports a position
    # The servo is slower than the step: the distance between the two lines is large.
    text = pane.wait(lambda t: _max_error(t) >= 300)
    pane.wait(lambda t: re.search(r"position 30[4-9]\d|position 307\d", t))  # and it got there
    coloured = pane.text(colours=True)
    assert TARGET in coloured and POSITION in coloured  # both lines are drawn
    assert "no position reported" not in text  # a version-4 board reports Dynamixels only


@pytest.mark.parametrize("pane", [(80, 24), (100, 30), (120, 40), (200, 55)], indirect=True)
def test_no_label_is_clipped(pane: Pane) -> None:
    pane.keys("g")
    pane.wait(lambda t: "seconds ago" in t and "A MP_IN power" in t)
    pane.palette("Plot: show A MP_IN power")
    pane.wait(lambda t: "A MP_IN power 0\u201330 W" in t)
    pane.palette("Plot: hide Neck Pan")
    labels = ("limit 30", "warning 25", "seconds ago", "A MP_IN power 0\u201330 W")

    def plot_of(text: str) -> str:
        return "\n".join(line.split("▎", 1)[-1] for line in text.splitlines())

    # Once Neck Pan is off and the plot has been drawn at its new height (the legend shrank).
    text = pane.wait(lambda t: "Neck Pan A/D1" not in t and all(x in plot_of(t) for x in labels))
    plot = plot_of(text)
    assert not re.search(r"(?<!l)imit|├imit|arning(?! )", plot.replace("warning", "")), plot
    assert re.search(r"^ *30 .* 0 *$", plot, re.M), "the time ticks, 30 s ago to now"
    assert re.search(r"^W +seconds ago", plot, re.M), "the unit, under the value axis"
    rows = [r for r in _list_rows(text) if r]
    assert rows and all(r in MOTORS + BOARD or r.endswith((" temp", " load")) for r in rows), rows
    assert rows[: len(MOTORS)] == MOTORS
