"""The Textual console (the only package that imports Textual): `run_console` starts it."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from creature_tui.errors import TransportError

if TYPE_CHECKING:
    from creature_tui.config.model import Creature
    from creature_tui.session import Session


def run_console(
    session: Session,
    *,
    creature: Creature | None,
    theme: str | None,
    recorder: Any = None,
    safety: Any = None,
    settings_dir: Path | None = None,
) -> int:
    """Run the console over `session` until the operator quits; returns the exit status.

    Starts the session unless it is already running (`session.running`), and always
    stops it on the way out, however the app ends (and the session that replaced it,
    if the operator chose another port). A port that cannot be opened at start is
    reported on stderr as one line and gives status 1. `settings_dir` holds the
    remembered theme (default `$XDG_CONFIG_HOME/creature-tui`); tests must pass one.
    """
    from creature_tui.ui.app import CreatureApp  # Textual loads only when the console runs

    clocks: dict[str, Any] = {}
    if getattr(session, "replay", False):  # ages, staleness and log times as recorded
        replay: Any = session
        clocks = {"clock": replay.now, "t0": replay.t0}
    app = CreatureApp(
        session,
        creature=creature,
        theme=theme,
        recorder=recorder,
        watchdog=safety,
        settings_dir=settings_dir,
        **clocks,
    )
    try:
        if not session.running:
            session.start()
    except TransportError as err:
        print(f"creature-tui: {err}", file=sys.stderr)
        session.stop()
        return 1
    try:
        result = app.run()
    finally:
        app.session.stop()  # the one running now: choosing another port replaces it
        session.stop()
    return result if isinstance(result, int) else 0


__all__ = ["run_console"]
