"""Issue 8, figures 4 and 5 (context): the console process's CPU per board line, decode and after.

The console's process turns the engine's raw chunks into events and hands them to the
listeners it installs (the telemetry store, the safety handle, the recording control, the
UI bridge), on the session thread that shares the GIL with Textual. This measures that
work per line of the simulator's 20k flood mix, by CPU time, decode and dispatch apart:

- decode: `Decoder.feed_lines` over the chunks, nothing else;
- after decoding: `Session._handle_batch` with each Ingest's decoder handing back lines
  decoded before the clock started, so only building and dispatching events is timed;
- baseline: the old session's way, kept here: a LineIO and a message event per line, each
  to every listener's `on_event` in a plain loop, the listeners counting lines from LineIO.

The listeners are built as cli.py and run_console build them, without starting Textual.
"""

from __future__ import annotations

import random
import statistics
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from common import row

from creature_tui.config import demo_creature_path, load_creature
from creature_tui.protocol import (
    BadLine,
    Decoded,
    Decoder,
    LinkState,
    Pos,
    Stats,
    encode,
    encode_board,
)
from creature_tui.record import RecordingControl
from creature_tui.session import (
    BadLineReceived,
    Direction,
    Event,
    LineIO,
    LinkStateChanged,
    MessageReceived,
    Session,
    SessionError,
    TelemetryStore,
)
from creature_tui.session.safety import install_safety
from creature_tui.sim.outbox import flood_message
from creature_tui.ui.bridge import Bridge

FLOOD = 20_000  # lines a second: the flood of figures 4 and 5
CHUNK = 2048  # bytes per read: about what the engine reads per wake-up under the flood
FRAME_EVERY = FLOOD // 50  # the 50 Hz POS frames among the board's lines
Pairs = list[tuple[bytes, Decoded | None]]
Item = tuple[Any, ...]


# ---------------------------------------------------------------------- the traffic
def flood(lines: int, seed: int = 8) -> tuple[list[Item], int]:
    """Engine batch items of `lines` flood lines (rx chunks) and the POS frames (tx) sent
    among them, with STATS counters that agree with both; and the number of tx lines."""
    rnd = random.Random(seed)
    pos = encode(Pos((("0", 1500), ("1", 1500))))
    sent = 0

    def stats() -> Stats:  # the board counted everything: the reconciler finds no loss
        counted = {"USB_MRECV": sent, "S_PARSE": sent, "POS_PROC": sent, "USB_SENT": n}
        return Stats({"HEAP_FREE": 100_000, **counted, "CHKFAIL": 0, "OUT_DROP": 0})

    items: list[Item] = []
    chunk = bytearray()
    for n in range(1, lines + 1):
        chunk += encode_board(flood_message(rnd, n, 1000 + n // 20, stats))
        t = 100.0 + n / FLOOD
        if n % FRAME_EVERY == 0:
            items.append(("tx", "A", t, pos))
            sent += 1
        if len(chunk) >= CHUNK or n == lines:
            items.append(("rx", "A", t, bytes(chunk)))
            chunk.clear()
    return items, sent


class _Predecoded:
    """Stands in for an Ingest's Decoder: hands back each chunk's lines, decoded already."""

    def __init__(self, decoded: list[Pairs]) -> None:
        self.decoded = decoded
        self._next: Iterator[Pairs] = iter(())

    def rewind(self) -> None:
        self._next = iter(self.decoded)

    def feed_lines(self, data: bytes) -> Pairs:
        return next(self._next)


def predecode(items: list[Item]) -> list[Pairs]:
    decoder = Decoder()
    return [decoder.feed_lines(item[3]) for item in items if item[0] == "rx"]


# ---------------------------------------------------------------------- the listeners
def console(directory: Path) -> tuple[Session, RecordingControl, Bridge]:
    """A session with what the console hangs on it (cli.py, then run_console), not started."""
    creature = load_creature(demo_creature_path())
    session = Session(creature, {"A": "sim://"})
    install_safety(session)
    control = RecordingControl(
        session, creature_name=creature.name, ports={"A": "sim://"}, directory=directory
    )
    bridge = Bridge(t0=100.0)
    session.subscribe(bridge)
    session.emit(LinkStateChanged("A", 100.0, LinkState.READY, "bench", 4))
    return session, control, bridge


class OldSession:
    """The old dispatch, kept for the baseline: every event to every listener, in order.

    What install_safety and RecordingControl need of a session; it has no `line_counts`,
    so the safety handle counts received lines from LineIO as it did before.
    """

    def __init__(self, session: Session) -> None:
        self.plans, self.creature, self.armed = session.plans, session.creature, False
        self.telemetry = TelemetryStore()  # counting LineIO, as the old store did
        self.listeners: list[Any] = [self.telemetry]

    def subscribe(self, listener: Any) -> None:
        self.listeners.append(listener)

    def emit(self, event: Event) -> None:
        for listener in self.listeners:
            try:
                listener.on_event(event)
            except Exception as err:
                if isinstance(event, SessionError):
                    continue
                self.emit(SessionError(None, time.monotonic(), f"listener failed: {err}"))

    def every(self, period: float, callback: Callable[[float], None]) -> None:
        pass  # the timer's judging is not per line

    def estop(self, reason: str = "operator") -> None:
        pass

    def disarm(self, reason: str = "operator") -> None:
        pass

    def handle_batch(self, items: list[Item], feed_lines: Callable[[bytes], Pairs]) -> None:
        """The old Session._handle_batch and Ingest: LineIO, then the message, per line."""
        emit = self.emit
        for kind, module, t, data in items:
            if kind == "rx":
                for raw, msg in feed_lines(data):
                    emit(LineIO(module, t, Direction.IN, raw))
                    if msg is None:
                        continue
                    if isinstance(msg, BadLine):
                        emit(BadLineReceived(module, t, msg))
                    else:
                        emit(MessageReceived(module, t, msg))
            else:
                for line in data.split(b"\n"):
                    if line:
                        emit(LineIO(module, t, Direction.OUT, line))


def old_console(session: Session, directory: Path) -> tuple[OldSession, Bridge]:
    old = OldSession(session)
    install_safety(old)
    RecordingControl(old, creature_name="bench", ports={"A": "sim://"}, directory=directory)
    bridge = Bridge(t0=100.0)
    old.subscribe(bridge)
    old.emit(LinkStateChanged("A", 100.0, LinkState.READY, "bench", 4))
    return old, bridge


# ---------------------------------------------------------------------- measuring
def _cpu(job: Callable[[], object]) -> float:
    start = time.process_time()
    job()
    return time.process_time() - start


def measure(lines: int, rounds: int, directory: Path) -> dict[str, list[float]]:
    """µs of CPU per line of each job, one value per round; the jobs take turns."""
    items, sent = flood(lines)
    decoded = predecode(items)
    session, control, bridge = console(directory)
    fake = _Predecoded(decoded)
    session._ingest["A"]._decoder = fake  # type: ignore[assignment]
    old, old_bridge = old_console(session, directory)
    real, _, real_bridge = console(directory)
    rx = [item[3] for item in items if item[0] == "rx"]
    old_fake, old_decoder = _Predecoded(decoded), Decoder()

    def baseline() -> None:
        old_fake.rewind()
        old.handle_batch(items, old_fake.feed_lines)

    def decode() -> None:
        feed = Decoder().feed_lines
        for data in rx:
            feed(data)

    def after() -> None:
        fake.rewind()
        session._handle_batch(items)

    def recording() -> None:
        control.start(directory / "bench.jsonl")
        try:
            after()
        finally:
            control.stop()  # the writer thread's CPU, in the process's, is counted too

    jobs: dict[str, Callable[[], object]] = {
        "decode": decode,
        "after": after,
        "baseline": baseline,
        "total": lambda: real._handle_batch(items),
        "baseline_total": lambda: old.handle_batch(items, old_decoder.feed_lines),
        "recording": recording,
    }
    after()  # once before the clock: both ways count every line, and the caches fill
    baseline()
    counted = (session.telemetry.snapshot("A"), old.telemetry.snapshot("A"))
    assert [(s.lines_in, s.lines_out) for s in counted] == [(lines, sent)] * 2, counted
    out: dict[str, list[float]] = {name: [] for name in jobs}
    for _ in range(rounds):
        for name, job in jobs.items():
            out[name].append(_cpu(job) / lines * 1e6)
            for b in (bridge, old_bridge, real_bridge):
                b.drain()  # the console drains on a timer: not the dispatch thread's work
    return out


def _rows(us: dict[str, float], note: str) -> list[dict[str, object]]:
    figure = "4/5 (context) console dispatch CPU per line at the 20k flood mix"
    base = "old dispatch: LineIO + message per line, every event to every listener"
    context = "context for figures 4 and 5: at 20k lines/s all of one core is 50 µs a line"
    rows = [
        row(f"{figure}: after decoding", us["after"], "µs/line", context, True, base,
            us["baseline"], note),
        row(f"{figure}: decoding (Decoder.feed_lines)", us["decode"], "µs/line", context, True,
            "", None, "measured apart; the C hot loop where it is built"),
        row(f"{figure}: decode and dispatch, the session's whole path", us["total"], "µs/line",
            context, True, f"{base}, same decoder", us["baseline_total"],
            f"decoding and after-decoding measured apart add up to "
            f"{us['decode'] + us['after']:.2f} µs"),
        row(f"{figure}: after decoding, while recording", us["recording"], "µs/line", context,
            True, "not recording", us["after"],
            "RecordingControl on: a LineIO per line; the writer thread's CPU counted too"),
    ]  # fmt: skip
    for r in rows:
        r["met"] = None  # no target of its own: run.py shows "context"
    return rows


def run(quick: bool = False) -> list[dict[str, object]]:
    """Measure the dispatch figures; `quick` is a smaller, shorter run."""
    lines, rounds = (20_000, 3) if quick else (100_000, 9)
    with tempfile.TemporaryDirectory(prefix="creature-bench-") as tmp:
        per_round = measure(lines, rounds, Path(tmp))
    us = {name: statistics.median(v) for name, v in per_round.items()}
    spread = ", ".join(
        f"{n} {min(v):.2f}-{max(v):.2f}"
        for n, v in per_round.items()
        if n in ("after", "baseline", "total", "baseline_total")
    )
    note = (
        f"{lines:,} flood lines in {CHUNK} B chunks, median of {rounds} interleaved rounds, "
        f"CPU time (process_time); per-round range µs/line: {spread}"
    )
    return _rows(us, note)


if __name__ == "__main__":
    for result in run(quick="--quick" in sys.argv):
        for key, value in result.items():
            shown = f"{value:,.2f}" if isinstance(value, float) else value
            print(f"{key:>15}: {shown}")
        print()
