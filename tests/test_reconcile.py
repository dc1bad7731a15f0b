"""Link reconciliation with chosen times: host counts against the board's STATS, both directions."""

from __future__ import annotations

from creature_tui.protocol import BadLine, BadLineReason, LinkState, Stats, limits
from creature_tui.safety.reconcile import _TRIM_EVERY, Reconciler
from creature_tui.session import (
    BadLineReceived,
    Direction,
    Event,
    Level,
    LineIO,
    LinkStateChanged,
    MessageReceived,
    Notice,
    PingMeasured,
)
from creature_tui.session.telemetry import counter_changes

POS = b"POS\t0 1500\tCS 123"
PING = b"PING\t1700000000\tCS 456"


class Link:
    """The host's view fed to a Reconciler, and a board that counts what reaches it."""

    def __init__(self, latency: float = 0.01) -> None:
        self.events: list[Event] = []
        self.received = 0  # the lines the host read, as a session counts them
        self.rec = Reconciler(self.events.append, lambda module: self.received)
        self.latency = latency
        self.sent: list[tuple[float, bytes]] = []
        self.lost: set[int] = set()  # indexes of sent lines that never reach the board
        self.board_sent = 0
        self.extra: dict[str, int] = {}
        self.n = 0  # the next frame on the 20 ms grid

    def send(self, t: float, raw: bytes) -> None:
        self.sent.append((t, raw))
        self.rec.on_event(LineIO("A", t, Direction.OUT, raw))

    def receive(self, t: float, lines: int = 1, lost: int = 0) -> None:
        """The board sends `lines` lines; the last `lost` never arrive."""
        self.board_sent += lines
        self.received += lines - lost

    def run(self, end: float, start: float | None = None) -> None:
        """POS every 20 ms and a PING every second, on one grid, up to `end` included."""
        if start is not None:
            self.n = max(self.n, round(start / 0.02))
        while self.n * 0.02 <= end + 1e-9:
            t = self.n * 0.02
            self.send(t, POS)
            if self.n % 50 == 0:
                self.send(t, PING)
            self.n += 1

    def stats(self, t: float, **extra: int) -> None:
        """A STATS the board sampled one latency before `t`, counting what had reached it."""
        sampled = t - self.latency
        arrived = [
            raw for i, (ts, raw) in enumerate(self.sent)
            if ts + self.latency <= sampled and i not in self.lost and raw != limits.BELL
        ]  # fmt: skip
        for k, v in extra.items():
            self.extra[k] = self.extra.get(k, 0) + v
        values = {
            "USB_MRECV": len(arrived),
            "USB_SENT": self.board_sent,
            "S_PARSE": len(arrived),
            "F_PARSE": 0,
            "CHKFAIL": 0,
            "IN_DROP": 0,
            "OUT_DROP": 0,
            "POS_PROC": sum(raw.startswith(b"POS") for raw in arrived),
        }
        for k, v in self.extra.items():
            values[k] += v
        self.board_sent += 1  # the STATS line itself
        self.received += 1  # counted before its message is handled, as a session's count is
        self.rec.on_event(MessageReceived("A", t, Stats(values)))

    def notices(self) -> list[str]:
        return [e.text for e in self.events if isinstance(e, Notice)]


def test_a_clean_link_reconciles_with_lines_in_flight_at_both_ends() -> None:
    link = Link()
    link.run(10.0)
    link.stats(10.0)  # mid-stream: frames sent in the last latency are not yet counted
    link.run(15.0)
    link.receive(15.0, lines=30)
    link.run(20.0)
    link.stats(20.0)
    assert link.notices() == []
    r = link.rec.latest("A")
    assert r is not None
    assert (r.interval, r.sent, r.pos_sent, r.lost_to_board, r.pos_not_applied) == (
        10.0, 510, 500, 0, 0,
    )  # fmt: skip
    assert r.in_flight > 0  # the board's count differs from `sent` by those in flight
    assert r.board_received != r.sent
    assert (r.board_sent, r.received, r.missing, r.out_dropped, r.bad_lines) == (31, 31, 0, 0, 0)
    assert not r.host_to_board_loss
    assert not r.board_to_host_loss


def test_lines_lost_on_the_way_to_the_board_are_reported_with_numbers() -> None:
    link = Link()
    link.run(5.0)
    link.stats(5.0)
    link.lost = set(range(300, 320))  # a burst of 20 lines sent around t = 6 s never arrives
    link.run(15.0)
    link.stats(15.0, CHKFAIL=2, F_PARSE=1, IN_DROP=1)
    r = link.rec.latest("A")
    assert r is not None
    # The certain loss leaves out the 6 lines (5 POS, 1 PING) of the last 0.1 s window,
    # which may still have been on their way when the board sampled its counters.
    assert (r.lost_to_board, r.estimated_lost, r.in_flight) == (20 - 6, 20, 12)
    assert (r.checksum_failed, r.unparsed, r.overlong) == (2, 1, 1)
    assert r.pos_not_applied > 0
    [text] = link.notices()
    assert text.startswith(
        "module A host->board over 10 s: 14 of 510 lines never counted by the board (about 20;"
    )
    assert "2 failed the checksum (CHKFAIL), 1 unparsed (F_PARSE), 1 over-long (IN_DROP)" in text
    assert f"{r.pos_not_applied} of 500 POS frames not applied" in text
    notice = next(e for e in link.events if isinstance(e, Notice))
    assert (notice.module, notice.level, notice.kind) == ("A", Level.WARNING, "reconcile")


def test_board_to_host_loss_counts_missing_dropped_and_bad_lines() -> None:
    link = Link()
    link.stats(1.0)
    link.receive(2.0, lines=10, lost=2)
    link.rec.on_event(BadLineReceived("A", 2.5, BadLine(b"LO\x01G", BadLineReason.MALFORMED)))
    link.stats(21.0, OUT_DROP=4)
    r = link.rec.latest("A")
    assert r is not None
    assert (r.board_sent, r.received, r.missing, r.out_dropped, r.bad_lines) == (11, 9, 2, 4, 1)
    assert link.notices() == [
        "module A board->host over 20 s: 4 lines dropped by the board (OUT_DROP), "
        "2 of 11 sent lines missing (USB_SENT), 1 bad lines received"
    ]


def test_the_in_flight_window_follows_the_round_trip() -> None:
    link = Link(latency=0.2)  # a slow link: 0.4 s round trips
    link.rec.on_event(PingMeasured("A", 0.5, 0.4))
    link.run(5.0)
    link.stats(5.0)
    link.run(15.0)
    link.stats(15.0)
    r = link.rec.latest("A")
    assert r is not None
    assert r.window == 0.8
    assert link.notices() == []
    assert 82 <= r.in_flight <= 84  # 0.8 s of frames (40) and a PING at each end


def test_bells_are_not_lines_and_a_reset_or_reconnect_starts_a_new_baseline() -> None:
    link = Link()
    link.stats(0.0)
    link.send(0.5, limits.BELL)
    link.run(2.0, start=0.5)
    link.stats(2.0)
    r = link.rec.latest("A")
    assert r is not None
    assert (r.sent, r.lost_to_board) == (78, 0)  # 76 POS and 2 PING; the bell is no line
    link.rec.on_event(LinkStateChanged("A", 1.5, LinkState.DISCONNECTED, "closed"))
    link.stats(3.0)  # the first STATS of a new connection: a baseline only
    assert link.rec.latest("A") is r
    link.run(4.0, start=3.0)
    link.sent.clear()  # the board reset: its counters start again from zero
    link.stats(5.0)
    assert link.rec.latest("A") is r
    assert link.notices() == []


def test_the_log_of_sent_lines_stays_bounded_without_stats() -> None:
    link = Link()
    link.run(100.0)  # no STATS at all: nothing to keep beyond the last window
    assert len(link.rec._modules["A"].sent) <= _TRIM_EVERY + 60  # one trim period and one window
    link.stats(100.0)
    link.run(500.0)  # STATS stopped after one: the baseline is dropped at 400 s
    assert len(link.rec._modules["A"].sent) <= _TRIM_EVERY + 60  # one trim period and one window
    link.stats(500.0)
    assert link.rec.latest("A") is None  # a baseline again, not a 400 s interval
    link.run(510.0)
    link.stats(510.0)
    r = link.rec.latest("A")
    assert r is not None
    assert (r.interval, r.lost_to_board) == (10.0, 0)


def test_nan_and_inf_counters_raise_nothing_and_reconcile_nothing() -> None:
    # issue 16: `cannot convert float NaN to integer` on every STATS
    link = Link()
    link.run(5.0)
    link.stats(5.0)
    link.run(10.0)
    odd = {"USB_MRECV": float("nan"), "CHKFAIL": float("inf"), "S_PARSE": 3, "TEMP": 80.0}
    link.rec.on_event(MessageReceived("A", 10.0, Stats(odd)))
    assert link.rec.latest("A") is None and link.notices() == []
    link.run(20.0)
    link.stats(20.0)  # a clean STATS after it closes the interval since the last clean one
    r = link.rec.latest("A")
    assert r is not None and (r.interval, r.lost_to_board) == (15.0, 0)
    assert link.notices() == []


def test_a_counter_missing_for_its_bad_field_is_no_loss() -> None:
    link = Link()
    link.run(5.0)
    link.stats(5.0)
    link.run(15.0)
    # USB_MRECV's field was bad, so it is not in the message: not "nothing received"
    values = {"S_PARSE": 1, "F_PARSE": 0, "CHKFAIL": 0, "IN_DROP": 0, "OUT_DROP": 0,
              "POS_PROC": 1}  # fmt: skip
    link.rec.on_event(MessageReceived("A", 15.0, Stats(values)))
    assert link.rec.latest("A") is None and link.notices() == []


def test_counters_that_wrap_at_32_bits_still_reconcile() -> None:
    link = Link()
    link.run(5.0)
    near = 2**32 - 300  # the board's counters are this close to wrapping at t = 5 s
    link.stats(5.0, USB_MRECV=near, S_PARSE=near, POS_PROC=near)
    base = link.rec._modules["A"].base
    assert base is not None and 2**32 - 300 < base[1]["USB_MRECV"] < 2**32
    link.run(15.0)
    link.stats(15.0, USB_MRECV=-(2**32), S_PARSE=-(2**32), POS_PROC=-(2**32))  # wrapped since
    r = link.rec.latest("A")
    assert (
        r is not None and r.lost_to_board == 0 and (r.board_received, r.pos_applied) == (510, 500)
    )
    assert link.notices() == []


def test_counter_changes_tell_a_wrap_from_a_reset() -> None:
    assert counter_changes({"A": 2**32 - 10}, {"A": 5}) == ({"A": 15}, False)
    assert counter_changes({"A": 20125, "B": 7}, {"A": 100, "B": 9}) == ({}, True)
    assert counter_changes({"HEAP_FREE": 900}, {"HEAP_FREE": 800}) == ({"HEAP_FREE": -100}, False)
    changes, reset = counter_changes({"TEMP": 80.0, "X": 1}, {"TEMP": float("nan"), "X": 2})
    assert not reset and changes["X"] == 1
