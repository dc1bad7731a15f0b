"""Figure 8: recording at 20,000 lines/s: lines lost, cost on the dispatch thread, bytes/s."""

from __future__ import annotations

import json
import statistics
import tempfile
import threading
import time
from pathlib import Path
from typing import IO, Any

from bench_decoder import traffic
from common import demo_config, row, spawn_sim

from creature_tui.config.load import load_creature
from creature_tui.record import Recorder, RecordingControl, ReplaySession
from creature_tui.record.format import LineRow
from creature_tui.record.reader import iter_rows
from creature_tui.session import Direction, Event, LineIO, Session, TelemetryStore
from creature_tui.session.ingest import Ingest

RATE = 20_000  # lines/s, the figure
TICK = 0.001  # the feeder hands over a batch every millisecond, as the engine's batches do
FULL_S, QUICK_S = 10.0, 2.0
FLUSH_LIMIT = 0.100
FLOOD = 20_200  # as figure 2: 1 % over the target


class NaiveRecorder:
    """The baseline: json.dumps + write + flush for every line, on the caller's thread."""

    def __init__(self, path: Path) -> None:
        self._file: IO[str] = path.open("w", encoding="utf-8")

    def on_event(self, event: Event) -> None:
        if isinstance(event, LineIO):
            row = {"t": event.t, "m": event.module, "d": event.direction.value}
            row["line"] = event.raw.decode("latin-1")
            self._file.write(json.dumps(row) + "\n")
            self._file.flush()

    def close(self) -> None:
        self._file.close()


def _lines(n: int) -> list[bytes]:
    return traffic(n).split(b"\n")[:n]


def feed(listener: Any, lines: list[bytes], seconds: float) -> dict[str, float]:
    """Hand LineIO events to `listener` at RATE from a thread, on absolute 1 ms deadlines.

    Returns what was fed, how long it took and the time spent inside on_event.
    """
    per_tick = int(RATE * TICK)
    total = int(RATE * seconds)
    result: dict[str, float] = {}

    def run() -> None:
        inside = 0.0
        start = time.perf_counter()
        fed = 0
        tick = 0
        while fed < total:
            due = start + tick * TICK
            delay = due - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            t = time.monotonic()
            batch = [
                LineIO("A", t, Direction.IN, lines[i % len(lines)])
                for i in range(fed, min(fed + per_tick, total))
            ]  # made outside the timing: the session's Ingest makes them, not the recorder
            begin = time.perf_counter()
            for event in batch:
                listener.on_event(event)
            inside += time.perf_counter() - begin
            fed = min(fed + per_tick, total)
            tick += 1
        result.update(fed=fed, elapsed=time.perf_counter() - start, inside=inside)

    thread = threading.Thread(target=run, name="bench-feeder")
    thread.start()
    thread.join()
    return result


def _count(path: Path) -> int:
    with path.open("rb") as f:
        return sum(1 for line in f if b'"d":' in line)


def _replay_once(path: Path) -> float:
    replay = ReplaySession(path, speed=0)
    start = time.perf_counter()
    replay.play_all()
    return replay.telemetry.snapshot("A").lines_in / (time.perf_counter() - start)


def _bare_once(path: Path) -> float:
    store, ingest, n = TelemetryStore(), Ingest("A"), 0
    start = time.perf_counter()
    for _number, r in iter_rows(path, 0.0):
        if isinstance(r, LineRow):
            n += 1
            for event in ingest.received(r.t, r.raw + b"\n"):
                store.on_event(event)
    return n / (time.perf_counter() - start)


def replay_rates(path: Path, runs: int = 3) -> tuple[float, float]:
    """Median rows/s of a whole ReplaySession (speed 0) and of the bare work it wraps.

    Runs alternate, so that a burst of load on the shared machine hits both alike.
    """
    ours, bare = [], []
    for _ in range(runs):
        ours.append(_replay_once(path))
        bare.append(_bare_once(path))
    return statistics.median(ours), statistics.median(bare)


class LineCounter:
    """Counts the LineIO events a session emits, both ways."""

    def __init__(self) -> None:
        self.lines = 0

    def on_event(self, event: Event) -> None:
        if isinstance(event, LineIO):
            self.lines += 1


def live(seconds: float, path: Path | None) -> tuple[int, int]:
    """A real Session on a flooding `creature-sim` pty, recording to `path` if given.

    Returns (lines the session emitted, line rows in the file or 0).
    """
    creature = load_creature(Path(demo_config()))
    with spawn_sim("--flood", str(FLOOD), timing=False) as sim:
        session = Session(creature, {"A": sim.pty})
        counter = LineCounter()
        session.subscribe(counter)
        control = RecordingControl(session, path=path) if path is not None else None
        try:
            session.start()
            time.sleep(seconds)
        finally:
            session.stop()
            if control is not None:
                control.close()
    return counter.lines, _count(path) if path is not None else 0


def measure(seconds: float, workdir: Path) -> dict[str, float]:
    lines = _lines(5_000)
    ours_path, naive_path = workdir / "ours.jsonl", workdir / "naive.jsonl"
    rec = Recorder(ours_path)
    ours = feed(rec, lines, seconds)
    rec.close()
    replay, bare = replay_rates(ours_path)
    naive = NaiveRecorder(naive_path)
    base = feed(naive, lines, seconds)
    naive.close()
    return {
        "fed": ours["fed"],
        "lost": ours["fed"] - _count(ours_path),
        "rate": ours["fed"] / ours["elapsed"],
        "cost_us": ours["inside"] / ours["fed"] * 1e6,
        "bytes_s": ours_path.stat().st_size / ours["elapsed"],
        "flush_gap": rec.max_flush_gap,
        "base_lost": base["fed"] - _count(naive_path),
        "base_rate": base["fed"] / base["elapsed"],
        "base_cost_us": base["inside"] / base["fed"] * 1e6,
        "base_bytes_s": naive_path.stat().st_size / base["elapsed"],
        "replay": replay,
        "replay_bare": bare,
    }


def measure_live(seconds: float, workdir: Path) -> dict[str, float]:
    plain, _ = live(seconds, None)
    emitted, recorded = live(seconds, workdir / "live.jsonl")
    return {"emitted": emitted, "recorded": recorded, "plain": plain}


def run(quick: bool = False) -> list[dict[str, Any]]:
    """Measure figure 8; `quick` records 2 s instead of 10 s."""
    seconds = QUICK_S if quick else FULL_S
    with tempfile.TemporaryDirectory() as tmp:
        m = measure(seconds, Path(tmp))
        lv = measure_live(seconds, Path(tmp))
    naive = "naive recorder: json.dumps + write + flush per line on the dispatch thread"
    fed = f"{m['fed']:,.0f} lines fed at {m['rate']:,.0f} lines/s for {seconds:g} s"
    return [
        row(f"recording at {RATE:,} lines/s: lines lost", m["lost"], "lines", "0 lines lost",
            m["lost"] == 0 and m["rate"] >= RATE * 0.99, naive, m["base_lost"], note=fed),
        row("recording: time on the dispatch thread per line", m["cost_us"], "µs/line",
            "<= 5 µs/line (the 50 µs a line gets at 20k/s, with room for decode and UI)",
            m["cost_us"] <= 5.0, naive, m["base_cost_us"],
            note=f"naive fed at {m['base_rate']:,.0f} lines/s"),
        row("recording: longest gap between flushes", m["flush_gap"] * 1000, "ms",
            "<= 100 ms (a crash loses at most that)", m["flush_gap"] <= FLUSH_LIMIT),
        row("recording: bytes written per second at 20k lines/s", m["bytes_s"], "B/s",
            "reported (disk budget: 1 MB/s is 3.6 GB an hour)", True, naive,
            m["base_bytes_s"]),
        row("replay as fast as possible (ReplaySession, speed 0, telemetry store)", m["replay"],
            "rows/s", f">= {RATE:,} rows/s (a 20k lines/s recording replays at real speed)",
            m["replay"] >= RATE, "the bare work it wraps: json rows -> Ingest -> TelemetryStore",
            m["replay_bare"]),
        row(f"recording a live Session on a {FLOOD:,} lines/s simulator flood: lines missing "
            "from the file", lv["emitted"] - lv["recorded"], "lines",
            "0 (every line the session emitted is in the file)",
            lv["emitted"] == lv["recorded"],
            note=f"{lv['emitted']:,.0f} lines emitted in {seconds:g} s = "
            f"{lv['emitted'] / seconds:,.0f} lines/s while recording, "
            f"{lv['plain'] / seconds:,.0f} lines/s by the same session not recording (the "
            "session's own rate on this machine, figure 2; what it cannot take the board drops)"),
    ]  # fmt: skip


if __name__ == "__main__":
    for r in run():
        for key, value in r.items():
            shown = f"{value:,.2f}" if isinstance(value, float) else value
            print(f"{key:>15}: {shown}")
        print()
