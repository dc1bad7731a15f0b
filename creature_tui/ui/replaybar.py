"""The replay bar: where a recording's playback is, how fast, paused or not (the replay's
keys are the replay screen's, ui/replay_screen.py)."""

from __future__ import annotations

from textual.widgets import Static

from creature_tui.session.api import ReplayControls
from creature_tui.session.events import Event, Notice
from creature_tui.ui.bridge import LogLine

SEEK_SHORT = 5.0  # seconds per [ or ]
SEEK_LONG = 30.0  # seconds per { or }
SPEED_MIN = 1 / 16
SPEED_MAX = 64.0  # halving "as fast as possible" lands here
PROGRESS_WIDTH = 30
SEEK_KIND = "replay-seek"  # the Notice a backward seek emits: the store was emptied

# (title, help, action): the replay screen's palette lists these.
REPLAY_PALETTE = [
    ("Replay: pause or play", "Pause or resume the replay (k)", "replay_toggle"),
    ("Replay: back 5 s", "Seek 5 seconds back ([)", "replay_back"),
    ("Replay: forward 5 s", "Seek 5 seconds on (])", "replay_forward"),
    ("Replay: back to the start", "Seek to the start of the recording (0)", "replay_start"),
    ("Replay: slower", "Halve the replay speed (-)", "replay_slower"),
    ("Replay: faster", "Double the replay speed (+ or =)", "replay_faster"),
    ("Replay: real time", "Play at the recorded pace (1)", "replay_realtime"),
    ("Replay: as fast as possible", "No waiting between rows (f)", "replay_fastest"),
]

REPLAY_KEYS = [
    ("k", "replay: pause / resume"),
    ("[ / ]", "replay: seek 5 s back / on"),
    ("{ / }", "replay: seek 30 s back / on"),
    ("0", "replay: back to the start"),
    ("- / + (=)", "replay: halve / double the speed"),
    ("1 / f", "replay: real time / as fast as possible"),
]


def clock_text(seconds: float) -> str:
    """`mm:ss.s`; minutes grow past 99 rather than wrap."""
    tenths = int(max(seconds, 0.0) * 10 + 1e-6)  # floor: never show a moment not reached
    minutes, rest = divmod(tenths, 600)
    return f"{minutes:02d}:{rest // 10:02d}.{rest % 10}"


def speed_text(speed: float) -> str:
    if speed == 0:
        return "max"
    if speed >= 1:
        return f"{speed:g}x"
    return f"1/{1 / speed:g}x"


def progress(fraction: float, width: int = PROGRESS_WIDTH) -> str:
    filled = round(min(max(fraction, 0.0), 1.0) * width)
    return "█" * filled + "░" * (width - filled)


def state_word(replay: ReplayControls) -> str:
    if replay.finished:
        return "FINISHED"
    return "PAUSED" if replay.paused else "PLAYING"


def bar_text(replay: ReplayControls) -> str:
    """The bar's one line, e.g. `PLAYING  00:12.3 / 01:00.0  ███░░…  speed 1x`."""
    position, duration = replay.position, replay.duration
    fraction = position / duration if duration > 0 else 1.0
    return (
        f"{state_word(replay):<8}  {clock_text(position)} / {clock_text(duration)}  "
        f"{progress(fraction)}  speed {speed_text(replay.speed)}"
    )


def slower(speed: float) -> float:
    return SPEED_MAX if speed == 0 else max(speed / 2, SPEED_MIN)


def faster(speed: float) -> float:
    return 0.0 if speed == 0 else min(speed * 2, SPEED_MAX)


class ReplayBar(Static):
    """One line above the log, only in a replay; the app calls `show` at its log rate."""

    DEFAULT_CSS = """
    ReplayBar { height: 1; padding: 0 1; background: $boost; color: $accent; }
    ReplayBar.-paused { color: $warning; text-style: bold; }
    ReplayBar.-finished { color: $text-muted; }
    """

    def show(self, replay: ReplayControls) -> None:
        text = bar_text(replay)
        if str(self.content) != text:  # 10 times a second: repaint only on a change
            self.update(text, layout=False)
        self.set_class(replay.paused and not replay.finished, "-paused")
        self.set_class(replay.finished, "-finished")


def split_at_seek(
    logs: list[LogLine], events: list[Event]
) -> tuple[bool, list[LogLine], list[Event]]:
    """A drained batch cut at its last backward seek: (seeked, logs after it, events after it).

    The bridge queues logs and control events apart, so the seek notice's own log line
    marks the cut in the logs; it is kept, to say why the log starts over. When a flood
    dropped that line, every log line left is kept (the oldest, dropped ones, came first).
    """
    at = [i for i, e in enumerate(events) if isinstance(e, Notice) and e.kind == SEEK_KIND]
    if not at:
        return False, logs, events
    notice = events[at[-1]]
    assert isinstance(notice, Notice)
    cut = [i for i, line in enumerate(logs) if line.source == "host" and line.text == notice.text]
    return True, logs[cut[-1] :] if cut else logs, events[at[-1] + 1 :]
