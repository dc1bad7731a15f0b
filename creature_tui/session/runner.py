"""Starting the link engine in a thread or a child process, behind one handle."""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import pickle
import queue
import signal
import sys
import tempfile
import threading
from multiprocessing.connection import Connection
from typing import TYPE_CHECKING, Any, Literal

from creature_tui.session.commands import Command, Play, PlayFile
from creature_tui.session.engine import Engine, EventSink
from creature_tui.session.events import Level
from creature_tui.session.plan import EngineOptions, ModulePlan
from creature_tui.session.realtime import REALTIME_KIND, raise_priority

if TYPE_CHECKING:  # Windows has no ForkServerContext to import
    from multiprocessing.context import ForkServerContext, SpawnContext

Mode = Literal["thread", "process"]
PIPE_BYTES = 32 * 1024  # a command pickled larger than this goes as a file (a pipe holds 64 kB)


def _serve(
    plans: list[ModulePlan],
    options: EngineOptions,
    commands: Connection,
    estop: Connection,
    events: EventSink,
    child: bool,
) -> None:
    if child:
        # The parent owns Ctrl+C and tells us to stop; a dying parent closes our pipes.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    got = raise_priority(options.realtime)  # here: on Linux the policy is per thread
    engine = Engine(plans, options, commands, estop, events)
    engine.notice(Level.INFO, got, REALTIME_KIND)  # once per engine, before any frame
    engine.run()


def _context() -> SpawnContext | ForkServerContext:
    """On Linux a fork server: started once, with the engine's modules imported, it forks
    each new engine, which then starts in ~0.2 s, not ~0.45. Elsewhere
    spawn: macOS's system libraries (pyserial loads IOKit there) are not safe to fork."""
    if not sys.platform.startswith("linux"):
        return multiprocessing.get_context("spawn")
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["creature_tui.session.runner", "creature_tui.sim"])
    return ctx


class EngineHandle:
    """The session's side of a running engine: commands in, ESTOP first, events out.

    In a child process (the console) the engine's frames never wait for the UI's pauses;
    in a thread (headless, tests) there is one process less. Either way the session reads
    `events.get(timeout)`: batches of events, then None when the engine has ended.
    """

    def __init__(self, plans: list[ModulePlan], options: EngineOptions, mode: Mode) -> None:
        self.mode = mode
        ctx = _context()
        commands, self._commands = ctx.Pipe(duplex=False)
        estop, self._estop = ctx.Pipe(duplex=False)
        self._lock = threading.Lock()
        self._files: list[str] = []
        self._estop_lock = threading.Lock()  # its own: ESTOP never waits for a command's send
        self.events: Any
        self._worker: Any
        if mode == "process":
            self.events = ctx.Queue()
            args = (plans, options, commands, estop, self.events, True)
            self._worker = ctx.Process(
                target=_serve, args=args, name="creature-engine", daemon=True
            )
            self._worker.start()
            commands.close()  # the child has its own copies: closing ours lets EOF reach it
            estop.close()
        else:
            self.events = queue.SimpleQueue()
            args = (plans, options, commands, estop, self.events, False)
            self._worker = threading.Thread(
                target=_serve, args=args, name="creature-engine", daemon=True
            )
            self._worker.start()
            self._engine_ends = (commands, estop)

    def send(self, cmd: Command) -> None:
        """A command to the engine; if the engine is gone, its end of stream tells the session.

        A Play larger than a pipe holds goes as a file (PlayFile): the engine's read of a
        message would otherwise wait, mid-frame, for this process to be given the CPU to
        write the rest (a 2 MB animation: frame gaps of 100 ms on a busy host).
        """
        if isinstance(cmd, Play):
            data = pickle.dumps(cmd, pickle.HIGHEST_PROTOCOL)
            if len(data) > PIPE_BYTES:
                cmd = self._by_file(data)
        with self._lock, contextlib.suppress(BrokenPipeError, OSError):
            self._commands.send(cmd)

    def _by_file(self, data: bytes) -> Command:
        fd, path = tempfile.mkstemp(prefix="creature-play-", suffix=".pickle")
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        self._files.append(path)  # the engine removes it; close() what it never read
        return PlayFile(path)

    def estop(self, reason: str) -> None:
        """ESTOP on the priority channel: the engine handles it before any queued command."""
        with self._estop_lock, contextlib.suppress(BrokenPipeError, OSError):
            self._estop.send(reason)

    def alive(self) -> bool:
        return bool(self._worker.is_alive())

    def join(self, timeout: float) -> bool:
        """Wait for the engine to end; True if it did."""
        self._worker.join(timeout)
        alive = self._worker.is_alive()
        if alive and self.mode == "process":
            self._worker.terminate()
            self._worker.join(1.0)
        return not alive

    def close(self) -> None:
        """Close our ends and, for a child that has ended, its queue and sentinel."""
        for path in self._files:
            with contextlib.suppress(OSError):
                os.unlink(path)
        self._commands.close()
        self._estop.close()
        if self.mode == "process":
            self.events.close()
            self.events.join_thread()
            if not self._worker.is_alive():
                self._worker.close()
        else:
            for end in self._engine_ends:
                end.close()
