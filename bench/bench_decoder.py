"""Figure 1: the decoder (pure Python) on mixed board traffic, against a naive str.split one.

Both decode the same bytes, in 4 KiB chunks as a port delivers them, timed by this
process's CPU time (a busy neighbour on a shared machine is not our time).
"""

from __future__ import annotations

import random
import statistics
import time
from collections.abc import Callable

from common import row, standalone

from creature_tui.protocol import Decoder

CHUNK = 4096
TARGET = 150_000.0  # lines/s
TARGET_RATIO = 1.3  # times the naive decoder

_LOGS = [
    "We've received our first frame from the controller!",
    "dropping position message because we haven't been told it's safe",
    "Invalid position requested for 3: 2600 (valid is: 1000 - 2000)",
    "checksum mismatch: 1186 != 1185",
]


_STATS = (  # noqa: SIM905 - one line of names reads better than thirteen
    "HEAP_FREE USB_CRECV USB_MRECV USB_SENT MP_RECV MP_SENT S_PARSE F_PARSE "
    "CHKFAIL OUT_DROP IN_DROP POS_PROC PWM_WRAPS"
).split()


def _dsense(rnd: random.Random) -> str:
    return "DSENSE\t" + "\t".join(
        f"D{i} {rnd.uniform(80, 120):.1f} {rnd.randint(-300, 300)} "
        f"{rnd.randint(7200, 7500)} {rnd.randint(0, 4095)} 1"
        for i in range(1, 7)
    )


def _bsense(rnd: random.Random) -> str:
    rails = "\t".join(
        f"{n} {rnd.uniform(3, 8):.3f} {rnd.random():.3f} {rnd.uniform(0, 9):.3f}"
        for n in ("VBUS", "MP_IN", "3V3")
    )
    return f"BSENSE\tTEMP {rnd.uniform(80, 100):.2f}\t{rails}"


def _msense(rnd: random.Random) -> str:
    return "MSENSE\t" + "\t".join(
        f"M{i} {rnd.randint(0, 1023)} {rnd.uniform(4.9, 5.1):.2f} "
        f"{rnd.random():.2f} {rnd.random():.2f}"
        for i in range(8)
    )


def _stats(rnd: random.Random) -> str:
    vals = "\t".join(f"{n} {rnd.randint(0, 10**6)}" for n in _STATS)
    return f"STATS\t{vals}\tTEMP {rnd.uniform(80, 100):.2f}"


def _line(kind: str, rnd: random.Random, ms: int) -> str:
    if kind == "LOG":
        return f"LOG\t{ms}\t[{rnd.choice('DIWE')}]\t{rnd.choice(_LOGS)}"
    if kind == "PONG":
        return f"PONG\t{ms}"
    return {"DSENSE": _dsense, "BSENSE": _bsense, "MSENSE": _msense, "STATS": _stats}[kind](rnd)


MIX = {"LOG": 40, "DSENSE": 20, "BSENSE": 15, "MSENSE": 15, "STATS": 5, "PONG": 5}


def traffic(lines: int, seed: int = 8) -> bytes:
    """`lines` board lines in the MIX proportions, shuffled, as the wire carries them."""
    rnd = random.Random(seed)
    kinds = [k for k, share in MIX.items() for _ in range(share)]
    return "".join(_line(rnd.choice(kinds), rnd, 1000 + i * 7) + "\n" for i in range(lines)).encode(
        "ascii"
    )


def naive_decode(data: bytes) -> list[dict[str, object]]:
    """The baseline: split, split, float() every value into dicts, no validation."""
    out: list[dict[str, object]] = []
    for line in data.decode().split("\n"):
        if not line:
            continue
        fields = line.split("\t")
        kind = fields[0]
        if kind == "LOG":
            out.append(
                {
                    "type": kind,
                    "ms": float(fields[1]),
                    "level": fields[2],
                    "message": "\t".join(fields[3:]),
                }
            )
            continue
        values: dict[str, object] = {"type": kind}
        for f in fields[1:]:
            parts = f.split(" ")
            if len(parts) == 1:
                values["value"] = float(parts[0])
            else:
                values[parts[0]] = [float(p) for p in parts[1:]]
        out.append(values)
    return out


def _ours(chunks: list[bytes]) -> int:
    dec = Decoder()
    return sum(len(dec.feed(chunk)) for chunk in chunks)


def _naive(chunks: list[bytes]) -> int:
    # a reader would have to rejoin lines split across chunks: the baseline gets that free
    return len(naive_decode(b"".join(chunks)))


def _rates(n: int, runs: int, jobs: dict[str, Callable[[], int]]) -> dict[str, float]:
    """Median lines/s of each job, by this process's CPU time: on a shared machine a busy
    neighbour then does not count as our time. The jobs take turns in every round, so that
    what noise is left (caches, a shared core) falls on all of them alike."""
    rates: dict[str, list[float]] = {name: [] for name in jobs}
    for _ in range(runs):
        for name, job in jobs.items():
            start = time.process_time()
            job()
            rates[name].append(n / (time.process_time() - start))
    return {name: statistics.median(r) for name, r in rates.items()}


def run(quick: bool = False) -> list[dict[str, object]]:
    n, runs = (20_000, 3) if quick else (100_000, 9)
    data = traffic(n)
    chunks = [data[i : i + CHUNK] for i in range(0, len(data), CHUNK)]
    assert _ours(chunks) == _naive(chunks) == n
    rates = _rates(n, runs, {"ours": lambda: _ours(chunks), "naive": lambda: _naive(chunks)})
    ours, naive = rates["ours"], rates["naive"]
    note = (
        f"{n:,} lines of {len(data) / n:.0f} bytes on average ({', '.join(MIX)}), median of "
        f"{runs} interleaved runs" + ("; QUICK run" if quick else "")
    )
    return [
        row(
            "1 decoder, pure Python, mixed board traffic, one core",
            ours,
            "lines/s",
            f">= {TARGET:,.0f} lines/s and >= {TARGET_RATIO}x the naive decoder",
            ours >= TARGET and ours >= TARGET_RATIO * naive,
            "a naive str.split decoder (float() of every value into dicts, no checks)",
            naive,
            note,
        )
    ]


if __name__ == "__main__":
    standalone(run)
