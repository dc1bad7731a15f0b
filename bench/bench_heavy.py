"""Figure 11: ESTOP and frames while the largest animation the loader accepts loops.

A creature of eight servos (every PWM pin of module A) and a creature server animation
(JSON) of one byte per servo per frame, as near the loader's 1 MiB as it goes: the most
keys a file can hold (~560,000). The session runs in this process with its engine in a
thread, as headless runs it, on a simulator that floods 2,000 lines/s and stamps what it
receives; then again with the engine in a child process, as the console runs it (the
animation pickled across). Each round: READY and armed, play the animation looping, a
random pause, then `Session.estop()`, a power cycle for the next round. Frame gaps are the
intervals between POS lines at the board from the play to the ESTOP, the play's own send
included. Baseline, in the same run: the same rounds with a one-second animation on the
same creature.
"""

from __future__ import annotations

import base64
import contextlib
import itertools
import json
import math
import random
import tempfile
import time
from pathlib import Path
from typing import Any

from bench_console import LOAD
from common import arrival_ms, percentile, row, spawn_sim, spread, standalone
from peers import Watcher, estop_round

FULL_ROUNDS, QUICK_ROUNDS = 20, 3
ESTOP_MS, GAP_MS = 5.0, 40.0  # issue 32's ceilings
SERVOS = 8
SMALL_FRAMES = 50  # the baseline: one second at 20 ms a frame


def write_creature(folder: Path) -> Path:
    """A reference (JSON) creature: eight servos, each an input slot named after it."""
    motors = [{"type": "servo", "id": f"s{i}", "name": f"Servo {i}", "output_module": "A",
               "output_header": i, "min_pulse_us": 1000, "max_pulse_us": 2000,
               "smoothing_value": 0.2, "inverted": False, "default_position": "center"}
              for i in range(SERVOS)]  # fmt: skip
    inputs = [{"name": f"s{i}", "slot": i + 1, "width": 1} for i in range(SERVOS)]
    path = folder / "heavy.json"
    path.write_text(json.dumps({"name": "Heavy", "id": "h1", "motors": motors, "inputs": inputs}))
    return path


def write_animation(folder: Path, name: str, frames: int | None) -> Path:
    """A creature server animation of `frames` frames (None: as many as 1 MiB holds)."""
    from creature_tui.config.load import MAX_FILE_BYTES

    def body(count: int) -> str:
        wave = (bytes(128 + int(100 * math.sin(i / 25 + s)) for s in range(SERVOS))
                for i in range(count))  # fmt: skip
        track = {"creature_id": "h1", "frames": [base64.b64encode(f).decode() for f in wave]}
        anim = {"metadata": {"title": name, "milliseconds_per_frame": 20}, "tracks": [track]}
        return json.dumps(anim, separators=(",", ":"))

    if frames is None:  # each frame is the same length: fill to the limit in one step
        one, two = len(body(1)), len(body(2))
        frames = (MAX_FILE_BYTES - one) // (two - one) + 1
    path = folder / f"{name}.json"
    path.write_text(body(frames))
    return path


def rounds(creature_path: Path, anim_path: Path, count: int, mode: str) -> dict[str, Any]:
    """ESTOP latencies (ms) and the POS gaps (ms) at the board over `count` rounds."""
    from creature_tui.config import load_creature
    from creature_tui.motion.files import load_animation
    from creature_tui.session import Session, SessionOptions

    creature = load_creature(str(creature_path))
    t0 = time.monotonic()
    animation = load_animation(anim_path, creature)
    load_s = time.monotonic() - t0
    keys = sum(len(tr.keys) for tr in animation.tracks)
    calls, windows, stuck = [], [], 0
    with spawn_sim("--flood", str(LOAD), probe=True) as sim:
        session = Session(creature, {"A": sim.pty}, SessionOptions(mode=mode))  # type: ignore[arg-type]
        watcher = Watcher(session)
        session.subscribe(watcher)
        session.start()
        try:
            for _ in range(count):
                # Armed by the watcher on READY: the animation starts, loops, then ESTOP.
                if not watcher.ready.wait(10.0):
                    stuck += 1  # never READY: no round to time
                    continue
                played = time.monotonic_ns()
                session.play(animation, loop=True)
                called = estop_round(session, watcher, sim, random.uniform(1.0, 1.5))
                if called is None:
                    stuck += 1
                else:
                    calls.append(called)
                    windows.append((played, called))
        finally:
            with contextlib.suppress(Exception):
                session.stop()
    gaps = []
    for since, until in windows:
        pos = [ns for ns, kind in sim.timing if kind == "POS" and since <= ns <= until]
        gaps += [(b - a) / 1e6 for a, b in itertools.pairwise(pos)]
    estops = arrival_ms(calls, sim.timing, "ESTOP")
    return {"estop": estops, "gaps": gaps, "keys": keys, "load_s": load_s, "stuck": stuck,
            "bytes": anim_path.stat().st_size}  # fmt: skip


def run(quick: bool = False) -> list[dict[str, Any]]:
    count = QUICK_ROUNDS if quick else FULL_ROUNDS
    rows = []
    with tempfile.TemporaryDirectory(prefix="creature-bench-heavy-") as tmp:
        folder = Path(tmp)
        creature = write_creature(folder)
        small_file = write_animation(folder, "small", SMALL_FRAMES)
        largest_file = write_animation(folder, "largest", None)
        for mode, where in (("thread", "engine thread"), ("process", "engine process")):
            small = rounds(creature, small_file, count, mode)
            big = rounds(creature, largest_file, count, mode)
            rows += _rows(small, big, count, where, quick)
    return rows


def _rows(small: dict[str, Any], big: dict[str, Any], count: int, where: str,
          quick: bool) -> list[dict[str, Any]]:  # fmt: skip
    p99, base_p99 = percentile(big["estop"], 99), percentile(small["estop"], 99)
    gap, base_gap = max(big["gaps"], default=math.nan), max(small["gaps"], default=math.nan)
    what = (f"the largest: {big['bytes']:,} bytes, {big['keys']:,} keys, loaded in "
            f"{big['load_s']:.1f} s; baseline {small['keys']:,} keys")  # fmt: skip
    q = "; QUICK run" if quick else ""
    stuck = big["stuck"] + small["stuck"]
    q += f"; {stuck} rounds never came back READY" if stuck else ""
    label = f"while the largest accepted animation loops, {where}, board at {LOAD:,} lines/s"
    return [
        row(f"11 ESTOP API {label}", p99, "ms p99", f"p99 <= {ESTOP_MS:g} ms",
            p99 <= ESTOP_MS and len(big["estop"]) == count and math.isfinite(p99),
            "the same with a 1 s animation", base_p99,
            f"{what}; ours {spread(big['estop'])}; baseline {spread(small['estop'])}{q}"),
        row(f"11 longest frame gap at the board {label}", gap, "ms", f"<= {GAP_MS:g} ms",
            gap <= GAP_MS and len(big["gaps"]) > 0, "the same with a 1 s animation", base_gap,
            f"{what}; gaps {spread(big['gaps'])}; baseline {spread(small['gaps'])}{q}"),
    ]  # fmt: skip


if __name__ == "__main__":
    standalone(run)
