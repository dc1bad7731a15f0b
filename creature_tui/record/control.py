"""Starting and stopping a recording while a session runs (`--record` and the console's key)."""

from __future__ import annotations

import datetime as dt
import re
import threading
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from creature_tui.config.model import Creature
from creature_tui.protocol import LinkState
from creature_tui.record.format import RECORDED
from creature_tui.record.recorder import Recorder
from creature_tui.session.events import ArmedChanged, Event, LineIO, LinkStateChanged

_AT_START = "state when the recording started"
_IDLE: frozenset[type] = frozenset({LinkStateChanged, ArmedChanged})
_RECORDING: frozenset[type] = _IDLE | RECORDED


def file_stem(creature_name: str | None) -> str:
    """The creature's name as a file name: no spaces, nothing a shell would need quoted."""
    words = re.findall(r"[A-Za-z0-9_]+", creature_name or "")
    return "-".join(words)[:40].strip("-") or "session"


def default_path(directory: Path, creature_name: str | None) -> Path:
    """`<creature>-YYYYmmdd-HHMMSS.jsonl` in `directory`, never an existing file.

    `Demo creature` gives `Demo-creature-20261217-081500.jsonl`: a name to type or paste.
    """
    stamp = dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    base = f"{file_stem(creature_name)}-{stamp}"
    path = directory / f"{base}.jsonl"
    n = 1
    while path.exists():
        n += 1
        path = directory / f"{base}-{n}.jsonl"
    return path


class RecordingControl:
    """A listener subscribed once to a session; recordings start and stop under it at will.

    The session has no unsubscribe, so this stays subscribed and forwards events to the
    current Recorder, if any. With `path` it starts recording at once (`--record FILE`);
    `toggle()` without one records to a new `<creature>-<date>-<time>.jsonl` in `directory`.
    A recording started mid-session opens with the links' and the arming's current state,
    so its replay shows what the console showed at that point.
    Raises RecordingError when `path` cannot be created.
    """

    def __init__(
        self,
        session: Any,
        *,
        creature_name: str | None = None,
        ports: Mapping[str, str] | None = None,
        directory: Path | str = ".",
        path: Path | str | None = None,
    ) -> None:
        self.session = session
        creature = getattr(session, "creature", None)
        self.creature_name = creature_name or getattr(creature, "name", None)
        self.ports = dict(ports) if ports is not None else _session_ports(session)
        self.directory = Path(directory)
        self._lock = threading.Lock()
        self._lock_state = threading.Lock()
        self._links: dict[str, LinkStateChanged] = {}
        self._armed = False
        self._recorder: Recorder | None = None
        session.subscribe(self)
        if path is not None:
            self.start(path)

    @property
    def active(self) -> bool:
        """True while a recording is being written."""
        rec = self._recorder
        return rec is not None and rec.active

    @property
    def path(self) -> Path | None:
        """The file being written, or None."""
        rec = self._recorder
        return rec.path if rec is not None else None

    @property
    def recorder(self) -> Recorder | None:
        return self._recorder

    @property
    def accepts(self) -> frozenset[type]:
        """The events it takes: the link and arming state always, all a recording keeps
        (every line both ways) only while recording; `start`/`stop` reroute the session."""
        return _RECORDING if self._recorder is not None else _IDLE

    def _reroute(self) -> None:
        reroute = getattr(self.session, "reroute", None)
        if reroute is not None:
            reroute()

    def on_event(self, event: Event) -> None:
        rec = self._recorder
        if type(event) is LineIO:  # while recording, most events: straight to the recorder
            if rec is not None:
                rec.on_event(event)
            return
        # The state is kept from the events themselves: a recording started mid-run opens
        # with what the links and the arming are now.
        if isinstance(event, LinkStateChanged):
            with self._lock_state:
                self._links[event.module] = event
        elif isinstance(event, ArmedChanged):
            self._armed = event.armed
        if rec is not None:
            rec.on_event(event)

    def start(self, path: Path | str | None = None) -> Path:
        """Start recording (to `path`, or a new file in `directory`); returns the file.

        A recording already running is stopped first. Raises RecordingError when the
        file cannot be created.
        """
        with self._lock:
            self._stop_locked()
            target = (
                Path(path) if path is not None else default_path(self.directory, self.creature_name)
            )
            creature = getattr(self.session, "creature", None)
            creature = creature if isinstance(creature, Creature) else None
            # The ports of the moment: the operator may have put a module on another one.
            ports = _session_ports(self.session) or self.ports
            rec = Recorder(target, creature_name=self.creature_name, ports=ports, creature=creature)
            for event in self._current_state():
                rec.on_event(event)
            self._recorder = rec
            self._reroute()  # lines are built for it from the next chunk read on
            return target

    def stop(self) -> Path | None:
        """Stop recording; returns the file that was written, or None if none was."""
        with self._lock:
            return self._stop_locked()

    def toggle(self) -> Path | None:
        """Start if stopped (returns the new file), stop if recording (returns None)."""
        if self.active:
            self.stop()
            return None
        return self.start()

    def close(self) -> None:
        self.stop()

    def _stop_locked(self) -> Path | None:
        rec, self._recorder = self._recorder, None
        if rec is None:
            return None
        self._reroute()
        rec.close()
        return rec.path

    def _current_state(self) -> list[Event]:
        now = time.monotonic()
        with self._lock_state:
            links = list(self._links.values())
            armed = self._armed
        events: list[Event] = [
            LinkStateChanged(e.module, now, e.state, _AT_START, e.version)
            for e in links
            if e.state is not LinkState.DISCONNECTED
        ]
        if armed:
            events.append(ArmedChanged(now, True, _AT_START))
        return events


def _session_ports(session: Any) -> dict[str, str]:
    plans = getattr(session, "plans", None)
    if plans:
        return {p.module: p.port for p in plans}
    return dict(getattr(session, "ports", {}) or {})
