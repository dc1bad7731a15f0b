"""Property: whatever bytes the board sends, in whatever chunks, replay gives the live events."""

from __future__ import annotations

import itertools
import tempfile
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st

from creature_tui.protocol import limits
from creature_tui.record import Recorder, ReplaySession
from creature_tui.session import Event, Notice
from creature_tui.session.ingest import Ingest

GOOD = [
    b"INIT\t4",
    b"READY\t1",
    b"PONG\t1234",
    b"LOG\t5\t[W]\tcaf\xc3\xa9 \x07 tab\there",
    b"BSENSE\tTEMP 85.2\tVBUS 5.0 0.1 0.5",
    b"DSENSE\tD1 98.6 -120 7400 2048 1",
    b"MSENSE\tM0 512 5.0 0.10 0.50",
    b"STATS\tCHKFAIL 3\tTEMP 80.5",
]
pieces = st.one_of(
    st.sampled_from(GOOD),
    st.binary(max_size=40),  # garbage, invalid UTF-8, stray newlines
    st.just(b"X" * (limits.BOARD_LINE_MAX_BYTES + 50)),  # over-long: the discard path
)


class Keep:
    def __init__(self) -> None:
        self.events: list[Event] = []

    def on_event(self, event: Event) -> None:
        self.events.append(event)


def _chunks(data: bytes, cuts: list[int]) -> list[bytes]:
    points = sorted({c % (len(data) + 1) for c in cuts} | {0, len(data)})
    return [data[a:b] for a, b in itertools.pairwise(points)]


def _fields(event: Event) -> tuple[object, ...]:
    return (type(event), *(getattr(event, n) for n in event.__slots__ if n != "t"))  # type: ignore[union-attr]


@settings(max_examples=60, deadline=None)
@given(
    st.lists(pieces, max_size=25),
    st.lists(st.integers(min_value=0), max_size=12),
    st.lists(st.sampled_from([b"PING\t1\tCS 5", b"\x07", b"POS\t0 1500"]), max_size=4),
)
def test_replay_reproduces_live_ingest(
    board: list[bytes], cuts: list[int], host: list[bytes]
) -> None:
    data = b"\n".join(board) + b"\n"
    live_ingest, live = Ingest("A"), []
    for i, chunk in enumerate(_chunks(data, cuts)):
        live.extend(live_ingest.received(100.0 + i * 0.001, chunk))
        if i < len(host):
            live.extend(Ingest("A").sent(100.0 + i * 0.001, host[i]))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "r.jsonl"
        with Recorder(path, clock=lambda: 100.0) as rec:
            for event in live:
                rec.on_event(event)
        replay = ReplaySession(path, speed=0)
        keep = Keep()
        replay.subscribe(keep)
        replay.play_all()
    got = [e for e in keep.events if not isinstance(e, Notice)]
    assert [_fields(e) for e in got] == [_fields(e) for e in live]
    assert [round(e.t, 6) for e in got] == [round(e.t, 6) for e in live]
