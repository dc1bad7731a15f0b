"""Starting the link engine in a thread or a child process, behind one handle."""

from __future__ import annotations

import contextlib
import multiprocessing
import signal
import threading
from multiprocessing.connection import Connection
from typing import Any, Literal

from creature_tui.session.engine import Engine
from creature_tui.session.events import Level
from creature_tui.session.plan import EngineOptions, ModulePlan
from creature_tui.session.realtime import REALTIME_KIND, raise_priority, set_slice

Mode = Literal["thread", "process"]


def _serve(
    plans: list[ModulePlan],
    options: EngineOptions,
    ctrl: Connection,
    estop: Connection,
    out: Connection,
    child: bool,
) -> None:
    if child:
        # The parent owns Ctrl+C and tells us to stop; a dying parent closes our pipes.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    # Here, on the engine's own thread: the policy applies to the calling thread only. The
    # default slice first, whatever its parent asked for: the engine is latency work, and
    # it keeps that slice where real-time scheduling is refused.
    set_slice(0)
    got = raise_priority(options.realtime, thread_only=not child)
    engine = Engine(plans, options, ctrl, estop, out, own_process=child)
    engine.notice(Level.INFO, got.text, REALTIME_KIND)  # once per engine, before any frame
    engine.run()


class EngineHandle:
    """The session's side of a running engine: commands in, ESTOP first, events out."""

    def __init__(self, plans: list[ModulePlan], options: EngineOptions, mode: Mode) -> None:
        ctrl_r, self._ctrl = multiprocessing.Pipe(duplex=False)
        estop_r, self._estop = multiprocessing.Pipe(duplex=False)
        self.events, out_w = multiprocessing.Pipe(duplex=False)
        self._ctrl_lock = threading.Lock()
        self._estop_lock = threading.Lock()
        self.mode = mode
        args = (plans, options, ctrl_r, estop_r, out_w, mode == "process")
        self._worker: Any
        if mode == "process":
            ctx = multiprocessing.get_context("spawn")
            self._worker = ctx.Process(
                target=_serve, args=args, name="creature-engine", daemon=True
            )
            self._worker.start()
            for end in (ctrl_r, estop_r, out_w):
                end.close()  # the child has its own copies; closing ours lets EOF propagate
        else:
            self._worker = threading.Thread(
                target=_serve, args=args, name="creature-engine", daemon=True
            )
            self._worker.start()

    def send(self, *cmd: Any) -> None:
        """A command to the engine (target, arm, rearm, connect, disconnect, flush, stop)."""
        # If the engine is gone, its end-of-stream tells the session.
        with self._ctrl_lock, contextlib.suppress(BrokenPipeError, OSError):
            self._ctrl.send(cmd)

    def estop(self, reason: str) -> None:
        """ESTOP on the priority channel: the engine handles it before any queued command."""
        with self._estop_lock, contextlib.suppress(BrokenPipeError, OSError):
            self._estop.send(reason)

    def join(self, timeout: float) -> bool:
        """Wait for the engine to end; True if it did."""
        self._worker.join(timeout)
        alive = self._worker.is_alive()
        if alive and self.mode == "process":
            self._worker.terminate()
            self._worker.join(1.0)
        return not alive

    def close(self) -> None:
        """Close our pipe ends and, for a child that has ended, its sentinel descriptor."""
        for conn in (self._ctrl, self._estop, self.events):
            conn.close()
        if self.mode == "process" and not self._worker.is_alive():
            self._worker.close()
