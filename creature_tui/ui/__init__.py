"""The Textual console (the only package that imports Textual): `run_console` starts it."""

from __future__ import annotations

import gc
import sys
import threading
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from creature_tui.errors import TransportError
from creature_tui.ui.bridge import Bridge

if TYPE_CHECKING:
    from creature_tui.config.model import Creature
    from creature_tui.record.replay import ReplaySession
    from creature_tui.session.api import EventSource, SessionLike
    from creature_tui.ui.app import CreatureApp
    from creature_tui.ui.view_state import Console

    def _is_console(app: CreatureApp) -> Console:
        return app  # mypy checks the app is what its screens read of it


class _Starter(threading.Thread):
    """`session.start()` on its own thread, so the engine spawns while Textual imports."""

    def __init__(self, session: EventSource) -> None:
        super().__init__(name="creature-start", daemon=True)
        self.session = session
        self.error: TransportError | None = None

    def run(self) -> None:
        try:
            self.session.start()
        except TransportError as err:  # start() has stopped the session again
            self.error = err


# Under a flood of board lines the console's rendered lines and events in flight live a
# second or two: with the default thresholds (700, 10, 10) they reach the oldest generation,
# and a full collection of everything Textual holds makes a key (ESTOP) wait. Collecting the
# middle generation ten times less often lets them die young (figure 4, BENCHMARKS.md).
GC_THRESHOLDS = (700, 100, 10)


def tune_collector() -> None:
    """The console process's garbage-collector thresholds (see GC_THRESHOLDS)."""
    gc.set_threshold(*GC_THRESHOLDS)


NO_TERMINAL = (
    "creature-tui: the console needs a terminal (stdin and stderr are not both one); "
    "use --headless to run without one"
)


def has_terminal() -> bool:
    """Textual reads keys from stdin and draws on stderr: without both it would spin a core."""
    return sys.stdin is not None and sys.stdin.isatty() and sys.stderr.isatty()


def _make_app(session: SessionLike | None, bridge: Bridge, **kwargs: Any) -> Any:
    from creature_tui.ui.app import CreatureApp  # Textual loads only when the console runs

    return CreatureApp(session, bridge=bridge, **kwargs)


def run_console(
    session: SessionLike | None = None,
    *,
    replay: ReplaySession | None = None,
    creature: Creature | None,
    theme: str | None,
    recorder: Any = None,
    safety: Any = None,
    settings_dir: Path | None = None,
    log_level: int | None = None,
    show: bool = False,
) -> int:
    """Run the console over a live `session` or a `replay` (one of them) until the operator
    quits; returns the exit status. `show` opens the show screen (`--show`).

    Starts the source unless it is already running (`running`), and always stops it on
    the way out, however the app ends. A port that cannot be opened at start is reported
    on stderr as one line and gives status 1. `settings_dir` holds the remembered theme (default
    `$XDG_CONFIG_HOME/creature-tui`); tests must pass one. A console with no terminal
    refuses at once (status 2, one line pointing to --headless).
    """
    source: EventSource | None = session if session is not None else replay
    if source is None:
        raise TypeError("run_console needs a session or a replay")
    if not has_terminal():
        print(NO_TERMINAL, file=sys.stderr)
        source.stop()
        return 2
    t0 = time.monotonic()  # log times count from here
    options: dict[str, Any] = {"show": show} if show else {}
    if replay is not None:  # ages, staleness and log times as recorded
        options, t0 = {"replay": replay, "clock": replay.now}, replay.t0
    # Subscribed before the start, so the log pane keeps what the handshake said.
    bridge = Bridge(t0=t0)
    source.subscribe(bridge)
    starter = None if source.running else _Starter(source)
    if starter is not None:
        starter.start()  # the engine child spawns and opens its ports meanwhile
    try:
        app = _make_app(session, bridge, creature=creature, theme=theme, recorder=recorder,
                        watchdog=safety, settings_dir=settings_dir, log_level=log_level,
                        **options)  # fmt: skip
    except BaseException:
        if starter is not None:
            starter.join()
        source.stop()
        raise
    if starter is not None:
        starter.join()
        if starter.error is not None:
            print(f"creature-tui: {starter.error}", file=sys.stderr)
            source.stop()
            return 1
    tune_collector()
    try:
        result = app.run()
    finally:
        source.stop()
    if isinstance(result, int):
        return result
    return app.return_code or 0  # 1 after an error Textual caught and showed


__all__ = ["run_console"]
