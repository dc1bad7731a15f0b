"""The session against a simulated board over a real pty and over socket://: the issue's rules."""

from __future__ import annotations

import dataclasses
import itertools
import threading
import time
from collections.abc import Callable, Iterator
from types import MappingProxyType
from typing import Any

import pytest
from conftest import BoardPeer, wait_until

from creature_tui.config import demo_creature_path, example_path, load_creature
from creature_tui.errors import PortBusyError, PortNotFoundError
from creature_tui.protocol import Estop, LinkState, Log, Pos, encode, parse_host_line
from creature_tui.session import (
    ArmedChanged,
    Direction,
    EngineOptions,
    EstopSent,
    Event,
    LineIO,
    LinkStateChanged,
    MessageReceived,
    ModuleLost,
    Notice,
    PingMeasured,
    Session,
    SessionError,
    SessionOptions,
)
from creature_tui.session.commands import SetTarget
from creature_tui.sim import SimOptions

DEMO = load_creature(demo_creature_path())  # one version-4 board: servos and Dynamixels
HERON = load_creature(example_path("heron.yaml"))  # two version-3 boards
HERON_ANY = dataclasses.replace(HERON, board_versions=MappingProxyType({}))  # none declared
FAST = SimOptions(init_period=0.2)
EARLY_POS = "dropping position message"  # the board's warning for a POS before READY


class Events:
    """A listener that keeps every event, for the test thread to look at."""

    def __init__(self) -> None:
        self.items: list[Event] = []
        self._lock = threading.Lock()

    def on_event(self, event: Event) -> None:
        with self._lock:
            self.items.append(event)

    def of(self, kind: type) -> list[Any]:
        with self._lock:
            return [e for e in self.items if isinstance(e, kind)]

    def states(self, module: str = "A") -> list[LinkState]:
        return [e.state for e in self.of(LinkStateChanged) if e.module == module]

    def board_logs(self) -> list[str]:
        return [e.message.message for e in self.of(MessageReceived) if isinstance(e.message, Log)]


@pytest.fixture
def start() -> Iterator[Callable[..., tuple[Session, Events]]]:
    """Start sessions (stopped after the test); each comes with an Events listener."""
    sessions: list[Session] = []

    def make(
        creature: Any, ports: dict[str, str], arm: bool = True, **options: Any
    ) -> tuple[Session, Events]:
        engine = options.pop("engine", EngineOptions())
        session = Session(creature, ports, SessionOptions(engine=engine, **options))
        events = Events()
        session.subscribe(events)
        sessions.append(session)
        session.start()
        if arm:
            wait_ready(session, events)
            session.arm("test")
            wait_until(lambda: session.armed)
        return session, events

    yield make
    for session in sessions:
        session.stop()


def wait_ready(session: Session, events: Events, module: str = "A", count: int = 1) -> None:
    wait_until(lambda: events.states(module).count(LinkState.READY) >= count)


def pos_of(line: bytes) -> dict[str, int]:
    msg = parse_host_line(line.lstrip(b"\x07"))
    assert isinstance(msg, Pos)
    return dict(msg.positions)


def last_pos(peer: BoardPeer) -> dict[str, int]:
    lines = peer.lines(b"POS")
    return pos_of(lines[-1]) if lines else {}


def assert_pos_only_when_ready(events: Events) -> None:
    """The host wrote POS only on links it knew to be READY, judged in event order."""
    state: dict[str, LinkState] = {}
    with events._lock:
        items = list(events.items)
    for e in items:
        if isinstance(e, LinkStateChanged):
            state[e.module] = e.state
        elif isinstance(e, LineIO) and e.direction is Direction.OUT and e.raw.startswith(b"POS"):
            assert state.get(e.module) is LinkState.READY, f"POS while {state.get(e.module)}"


def assert_never_early(peer: BoardPeer, events: Events) -> None:
    """The board never saw a POS it had to drop (one sent before READY), nor a bad line."""
    assert_pos_only_when_ready(events)
    assert not [log for log in events.board_logs() if EARLY_POS in log]
    assert peer.board.counters["F_PARSE"] == 0 and peer.board.counters["CHKFAIL"] == 0


@pytest.mark.parametrize("kind", ["pty", "tcp"])
def test_handshake_frames_ping(
    kind: str, board_factory: Callable[..., BoardPeer], start: Callable[..., Any]
) -> None:
    peer = board_factory(kind, FAST)
    session, events = start(DEMO, {"A": peer.url})
    assert peer.raw.startswith(b"\x07"), "the bell goes first on open"
    wait_until(lambda: len(peer.lines(b"POS")) >= 30)
    wait_until(lambda: session.telemetry.snapshot("A").rtt.count >= 1, timeout=5)
    config = peer.lines(b"CONFIG")
    assert config == [b"\x07" + encode(DEMO.config_for("A")).rstrip(b"\n")]
    pins = [m.wire_pin for m in DEMO.motors_for("A")]
    defaults = {m.wire_pin: m.default_value for m in DEMO.motors_for("A")}
    for line in peer.lines(b"POS"):
        assert list(pos_of(line)) == pins  # every motor of the module, every frame
    assert pos_of(peer.lines(b"POS")[0]) == defaults  # default_position applies
    times = peer.timed(b"POS")
    rate = (len(times) - 1) / (times[-1] - times[0])
    assert 20 < rate < 60, f"{rate:.1f} frames/s"  # 50 Hz; loose bounds on a shared machine
    rtt = session.telemetry.snapshot("A").rtt
    assert rtt.last is not None and rtt.mean is not None and 0 < rtt.mean <= rtt.worst < 1.0
    assert events.states() == [LinkState.WAITING_INIT, LinkState.CONFIGURING, LinkState.READY]
    assert peer.board.state.value == "ready" and peer.board.counters["POS_PROC"] >= 30
    assert_never_early(peer, events)


def test_set_target_and_fraction_reach_the_board(
    board_factory: Callable[..., BoardPeer], start: Callable[..., Any]
) -> None:
    peer = board_factory("pty", FAST)
    session, _ = start(DEMO, {"A": peer.url})
    session.set_target("A", "0", 10**400)  # clamped to the jaw's max, by the engine
    session.set_fraction("A", "2", 0.0)  # eye_right is inverted: 0 % is its max, 1700
    session.set_target("A", "D1", float("nan"))  # nan holds the default
    session.set_target("A", "D2", 1600.5)  # halves away from zero, as the frames round
    # smoothing 0.8 on whole units settles within 0.5 / (1 - 0.8) of its target, as the
    # reference host's does
    wait_until(lambda: (p := last_pos(peer)) and p["0"] == 1900 and p["2"] >= 1698)
    assert peer.board.targets()["0"] == 1900
    wait_until(lambda: last_pos(peer)["D2"] == 1601)
    assert last_pos(peer)["D1"] == 2048


@pytest.mark.parametrize("mode", ["thread", "process"])
def test_estop_halts_until_the_board_is_power_cycled(
    mode: str, board_factory: Callable[..., BoardPeer], start: Callable[..., Any]
) -> None:
    peer = board_factory("pty", FAST)
    session, events = start(DEMO, {"A": peer.url}, mode=mode)
    session.set_target("A", "0", 1900)
    wait_until(lambda: len(peer.lines(b"POS")) >= 5)
    pressed = time.monotonic()
    session.estop("test")
    wait_until(lambda: peer.lines(b"ESTOP"), timeout=2.0)
    latency = peer.timed(b"ESTOP")[0] - pressed
    assert latency < 0.2, f"ESTOP took {latency * 1000:.0f} ms"  # generous: figures in bench/
    assert parse_host_line(peer.lines(b"ESTOP")[0].lstrip(b"\x07")) == Estop()
    wait_until(lambda: events.of(EstopSent) and not session.armed)
    assert events.of(EstopSent)[0].modules == ("A",)
    halted = [n for n in events.of(Notice) if n.kind == "halted"]
    assert halted and "power-cycle" in halted[0].text
    assert session.halted() == ["A"] and session.target("A", "0") == 1100, "back to default"
    pos_before = len(peer.lines(b"POS"))
    session.arm("try")  # refused: the board is halted, no module is READY
    assert session.rearm() is not None, "re-arm says why not: the board needs a power cycle"
    session.disconnect()
    wait_until(lambda: not peer.board.connected)  # the board sees the port close
    session.connect()  # a reopen does not clear a halted board: one CONFIG asks, no more
    wait_until(lambda: len(peer.lines(b"CONFIG")) == 2)
    time.sleep(0.6)  # proving absence needs a window: no POS, no PING, no CONFIG loop
    stopped_at = peer.timed(b"ESTOP")[0]
    assert not [t for t in peer.timed(b"POS") + peer.timed(b"PING") if t > stopped_at]
    assert len(peer.lines(b"POS")) == pos_before and len(peer.lines(b"CONFIG")) == 2
    assert events.states()[-1] is LinkState.ESTOPPED
    peer.board.power_cycle()  # the operator unplugs the board's power
    wait_ready(session, events, count=2)
    assert session.halted() == [] and not session.armed, "back, and not armed by itself"
    assert [n for n in events.of(Notice) if n.kind == "power-cycled"]
    session.arm("again")
    wait_until(lambda: len(peer.lines(b"POS")) > pos_before + 5)
    assert pos_of(peer.lines(b"POS")[-1])["0"] == 1100, "arming again starts from the defaults"


@pytest.mark.parametrize("mode", ["thread", "process"])
def test_estop_goes_ahead_of_a_queue_of_commands(
    mode: str, board_factory: Callable[..., BoardPeer], start: Callable[..., Any]
) -> None:
    peer = board_factory("pty", FAST)
    session, _events = start(DEMO, {"A": peer.url}, mode=mode)
    flood = threading.Thread(
        target=lambda: [session.set_target("A", "0", 1100 + i % 800) for i in range(5000)]
    )
    flood.start()
    try:
        time.sleep(0.05)  # let the queue build up
        pressed = time.monotonic()
        session.estop("flood")
        wait_until(lambda: peer.lines(b"ESTOP"), timeout=3.0)
        latency = peer.timed(b"ESTOP")[0] - pressed
    finally:
        flood.join()
    assert latency < 0.2, f"ESTOP took {latency * 1000:.0f} ms behind the queue"
    wait_until(lambda: not session.armed)


@pytest.mark.parametrize("kind", ["pty", "tcp"])
def test_reconnects_after_the_board_hangs_up(
    kind: str, board_factory: Callable[..., BoardPeer], start: Callable[..., Any]
) -> None:
    peer = board_factory(kind, FAST)
    engine = EngineOptions(reconnect_backoff=(0.05, 0.1, 0.2))
    session, events = start(DEMO, {"A": peer.url}, engine=engine)
    wait_until(lambda: len(peer.lines(b"POS")) >= 3)
    peer.board.inject("hangup")  # the simulator's port-closing fault
    wait_until(lambda: events.states()[-1] is LinkState.DISCONNECTED)
    assert not session.armed, "a lost link disarms"
    sent_while_gone = len(peer.raw)
    time.sleep(0.6)  # it keeps trying with a backoff while the port is gone
    assert len(peer.raw) == sent_while_gone
    tries = [n.t for n in events.of(Notice) if n.kind == "open-failed"]
    assert len(tries) >= 3, "retries are reported"
    gaps = [b - a for a, b in itertools.pairwise(tries)]
    # lower bounds only (a loaded machine makes gaps longer, never shorter)
    assert min(gaps) >= 0.09 and gaps[-1] >= 0.19, f"backoff 0.05, 0.1, 0.2 s: {gaps}"
    peer.replug()
    wait_ready(session, events, count=2)
    assert len(peer.lines(b"CONFIG")) == 2, "the handshake runs again"
    session.arm("again")
    n = len(peer.lines(b"POS"))
    wait_until(lambda: len(peer.lines(b"POS")) > n + 3)
    assert_never_early(peer, events)


def test_reconnect_prefers_the_same_usb_serial_number(
    board_factory: Callable[..., BoardPeer],
    start: Callable[..., Any],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import fcntl
    import os

    from serial.tools import list_ports, list_ports_common

    peer = board_factory("pty", FAST)
    listed: list[str] = [os.readlink(peer.link)]

    def comports() -> list[Any]:
        if not listed:
            return []  # unplugged: the system lists no such board
        info = list_ports_common.ListPortInfo(listed[0], skip_link_detection=True)
        info.vid, info.pid, info.serial_number = 0x2E8A, 0x000A, "E6614103E7"
        return [info]

    monkeypatch.setattr(list_ports, "comports", comports)
    engine = EngineOptions(reconnect_backoff=(0.05,))
    first = listed[0]
    session, events = start(DEMO, {"A": first}, engine=engine)  # the /dev/pts path itself
    peer.unplug()
    listed.clear()
    wait_until(lambda: events.states()[-1] is LinkState.DISCONNECTED)
    # Other ptys take the free names, the old one among them (locked, so the host cannot
    # open it by mistake); the board comes back under a new name with the same serial.
    blockers: list[int] = []
    try:
        while not os.path.exists(first) and len(blockers) < 64:
            blocker, blocker_slave = os.openpty()
            fcntl.flock(blocker_slave, fcntl.LOCK_EX | fcntl.LOCK_NB)
            blockers += [blocker, blocker_slave]
        peer.replug()
        listed.append(os.readlink(peer.link))
        assert listed[0] != first
        wait_ready(session, events, count=2)
    finally:
        for fd in blockers:
            os.close(fd)
    opened = [n.text for n in events.of(Notice) if n.kind == "opened"]
    assert listed[0] in opened[-1]


def _keep_full(path: str, stop: threading.Event) -> None:
    """Keep a pty's buffer to the board full, as a board that stopped reading leaves it."""
    import os

    fd = os.open(path, os.O_WRONLY | os.O_NONBLOCK | os.O_NOCTTY)
    try:
        while not stop.is_set():
            try:
                os.write(fd, b"\x07" * 512)
            except BlockingIOError:
                stop.wait(0.001)  # full; the tty frees room in steps, take it again
    finally:
        os.close(fd)


def test_a_board_that_stops_reading_holds_up_no_other(
    board_factory: Callable[..., BoardPeer], start: Callable[..., Any]
) -> None:
    import os

    peers = {m: board_factory("pty", SimOptions(board_version=3, init_period=0.2)) for m in "AB"}
    engine = EngineOptions(ping_period=0.1, lost_after=0.5)
    session, events = start(HERON, {m: p.url for m, p in peers.items()}, arm=False, engine=engine)
    wait_ready(session, events, "B")
    session.arm("test")
    wait_until(lambda: len(peers["B"].lines(b"POS")) >= 3)
    peers["A"].stalled = True  # board A stops reading: its port's buffer fills up
    stop = threading.Event()
    filler = threading.Thread(target=_keep_full, args=(os.readlink(peers["A"].link), stop))
    filler.start()
    try:
        wait_until(lambda: [n for n in events.of(Notice) if n.kind == "port-full"])
        # A lost module disarms the creature (safety first), so B's frames stop then; what
        # must go on is the engine itself: B's heartbeat every 0.1 s, and ESTOP below.
        wait_until(lambda: [e for e in events.of(ModuleLost) if e.module == "A" and e.lost])
        assert not session.armed
        n = len(peers["B"].lines(b"PING"))
        wait_until(lambda: len(peers["B"].lines(b"PING")) >= n + 10, timeout=10)
    finally:
        stop.set()
        filler.join()
    # A blocking write would hold the engine for its 0.5 s write timeout, then drop A's
    # link ("write failed: Write timeout") and do it again on every reconnect
    times = peers["B"].timed(b"PING")[n - 1 :]
    worst = max(b - a for a, b in itertools.pairwise(times))
    assert worst < 1.0, f"B waited {worst:.2f} s behind A"  # loose: a loaded machine
    assert not [e for e in events.of(LinkStateChanged) if "write failed" in e.detail]
    held = [n for n in events.of(Notice) if n.kind == "port-full"]
    assert held[0].module == "A" and "not taking data" in held[0].text
    pressed = time.monotonic()
    session.estop("stuck A")
    wait_until(lambda: peers["B"].lines(b"ESTOP"), timeout=2)
    assert peers["B"].timed(b"ESTOP")[0] - pressed < 0.2


def test_a_slow_open_holds_up_no_other_module(board_factory: Callable[..., BoardPeer]) -> None:
    import socket

    # A listener whose accept queue is full: a connect to it hangs (pyserial waits 5 s).
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(0)
    host, port = listener.getsockname()
    fillers = [socket.socket() for _ in range(3)]
    for f in fillers:
        f.setblocking(False)
        f.connect_ex((host, port))
    peer = board_factory("pty", SimOptions(board_version=3, init_period=0.2))
    session = Session(HERON, {"A": peer.url, "B": f"socket://{host}:{port}"})
    events = Events()
    session.subscribe(events)
    session.start(wait_open=False)
    try:
        wait_ready(session, events, "A")
        session.arm("test")
        wait_until(lambda: len(peer.lines(b"POS")) >= 50)
        times = peer.timed(b"POS")
        worst = max(b - a for a, b in itertools.pairwise(times))
        assert worst < 1.0, f"A waited {worst:.2f} s behind B's open"  # 5 s if it blocked
        assert not [n for n in events.of(Notice) if n.module == "B"], "B is still opening"
        pressed = time.monotonic()
        session.estop("test")
        wait_until(lambda: peer.lines(b"ESTOP"), timeout=2)
        assert peer.timed(b"ESTOP")[0] - pressed < 0.2
    finally:
        for sock in [*fillers, listener]:
            sock.close()  # B's connect now fails at its next SYN
        wait_until(lambda: [n for n in events.of(Notice) if n.module == "B"], timeout=8)
        session.stop()


def test_silent_board_is_reported_lost_and_found(
    board_factory: Callable[..., BoardPeer], start: Callable[..., Any]
) -> None:
    peer = board_factory("pty", FAST)
    engine = EngineOptions(ping_period=0.1, lost_after=0.5)  # 1 s and 3 s by default
    session, events = start(DEMO, {"A": peer.url}, engine=engine)
    wait_until(lambda: events.of(PingMeasured))
    peer.board.inject("silent")  # the simulator's silent-link fault
    wait_until(lambda: [e for e in events.of(ModuleLost) if e.lost])
    lost = next(e for e in events.of(ModuleLost) if e.lost)
    assert lost.silent_for >= 0.5 and session.telemetry.snapshot("A").lost
    peer.board.clear_fault("silent")
    wait_until(lambda: [e for e in events.of(ModuleLost) if not e.lost])
    wait_until(lambda: not session.telemetry.snapshot("A").lost)


@pytest.mark.parametrize(
    ("creature", "board_version", "accepted", "words"),
    [
        (DEMO, 3, (3, 4), "needs version 4 hardware"),  # Dynamixels on a version-3 board
        (HERON_ANY, 3, (4,), "board version 3 is not supported"),
        (HERON, 4, (3, 4), "creature file says version 3"),  # board_version: {A: 3, ...}
    ],
)
def test_refused_board_gets_nothing_but_the_bell(
    creature: Any,
    board_version: int,
    accepted: tuple[int, ...],
    words: str,
    board_factory: Callable[..., BoardPeer],
    start: Callable[..., Any],
) -> None:
    peer = board_factory("pty", SimOptions(board_version=board_version, init_period=0.1))
    two = creature is not DEMO
    ports = {"A": peer.url, "B": board_factory("pty").url} if two else {"A": peer.url}
    _session, events = start(creature, ports, arm=False, accepted_versions=accepted)
    wait_until(lambda: [n for n in events.of(Notice) if n.kind == "refused" and n.module == "A"])
    refusal = next(n for n in events.of(Notice) if n.kind == "refused" and n.module == "A")
    assert words in refusal.text and f"version {board_version}" in refusal.text
    time.sleep(0.35)  # several more INITs arrive and are refused
    assert bytes(peer.raw) == b"\x07", "nothing but the bell on open"
    assert peer.board.state.value == "waiting_config"


def test_board_reset_while_ready_restarts_the_handshake(
    board_factory: Callable[..., BoardPeer], start: Callable[..., Any]
) -> None:
    peer = board_factory("pty", FAST)
    session, events = start(DEMO, {"A": peer.url})
    wait_until(lambda: len(peer.lines(b"POS")) >= 3)
    peer.board.inject("reset")  # INIT again, configuration lost
    wait_ready(session, events, count=2)
    assert [n for n in events.of(Notice) if n.kind == "board-reset"]
    assert len(peer.lines(b"CONFIG")) == 2
    # Frames already on their way when the board reset are dropped by it (it logs so);
    # what the host must never do is write one after it has seen the new INIT.
    assert_pos_only_when_ready(events)


def test_config_resent_when_no_ready_follows(
    board_factory: Callable[..., BoardPeer], start: Callable[..., Any]
) -> None:
    # a board that hears CONFIG but whose READY never arrives (silent; its INIT sent by hand)
    peer = board_factory("pty", SimOptions(init_period=0.1, silent_after=0.0))
    engine = EngineOptions(ready_timeout=0.2)
    _session, events = start(DEMO, {"A": peer.url}, arm=False, engine=engine)
    peer.send_raw(b"INIT\t4\n")
    wait_until(lambda: len(peer.lines(b"CONFIG")) >= 3)
    assert [n for n in events.of(Notice) if n.kind == "config-resent"]
    assert events.states()[-1] is LinkState.CONFIGURING
    peer.board.clear_fault("silent")
    wait_until(lambda: events.states()[-1] is LinkState.READY)


def test_heron_modules_get_only_their_own_motors(
    board_factory: Callable[..., BoardPeer], start: Callable[..., Any]
) -> None:
    peers = {m: board_factory("pty", SimOptions(board_version=3, init_period=0.2)) for m in "AB"}
    session, events = start(HERON, {m: p.url for m, p in peers.items()}, arm=False)
    for m in "AB":
        wait_ready(session, events, m)
    session.arm("test")
    for m, peer in peers.items():
        config = peer.lines(b"CONFIG")
        assert config == [b"\x07" + encode(HERON.config_for(m)).rstrip(b"\n")]
        wait_until(lambda p=peer: len(p.lines(b"POS")) >= 3)
        pins = [mo.wire_pin for mo in HERON.motors_for(m)]
        assert all(list(pos_of(line)) == pins for line in peer.lines(b"POS"))
    session.set_fraction("B", "1", 1.0)  # wing_right is inverted: 100 % is its min
    wait_until(lambda: last_pos(peers["B"]).get("1") == 1000)
    session.estop("both")
    for peer in peers.values():
        wait_until(lambda p=peer: p.lines(b"ESTOP"))
    # the bytes can reach both boards before the engine's EstopSent reaches the session
    wait_until(lambda: events.of(EstopSent))
    assert sorted(events.of(EstopSent)[0].modules) == ["A", "B"]


def test_port_errors_at_start(board_factory: Callable[..., BoardPeer], tmp_path: Any) -> None:
    with pytest.raises(PortNotFoundError, match="no such port"):
        Session(DEMO, {"A": str(tmp_path / "nothing")}).start()
    peer = board_factory("pty", FAST)
    first = Session(DEMO, {"A": peer.url})
    first.start()
    try:
        with pytest.raises(PortBusyError, match="busy"):
            Session(DEMO, {"A": peer.url}).start()
    finally:
        first.stop()


def test_a_listener_that_raises_reaches_the_others_as_session_error(
    board_factory: Callable[..., BoardPeer], start: Callable[..., Any]
) -> None:
    class Broken:
        def on_event(self, event: Event) -> None:
            if isinstance(event, LinkStateChanged):
                raise RuntimeError("listener bug")

    peer = board_factory("pty", FAST)
    session = Session(DEMO, {"A": peer.url})
    session.subscribe(Broken())
    events = Events()
    session.subscribe(events)
    session.start()
    try:
        wait_until(lambda: events.of(SessionError))
        error = events.of(SessionError)[0]
        assert "listener failed" in error.text and "listener bug" in error.exception
        wait_until(lambda: events.states()[-1:] == [LinkState.READY])  # the session goes on
    finally:
        session.stop()


def test_an_engine_failure_reaches_subscribers(
    board_factory: Callable[..., BoardPeer], start: Callable[..., Any]
) -> None:
    peer = board_factory("pty", FAST)
    session, events = start(DEMO, {"A": peer.url}, arm=False)
    session._send(SetTarget("A", "0", "x"))  # type: ignore[arg-type]  # the engine fails on it
    wait_until(lambda: events.of(SessionError))
    assert "engine failed" in events.of(SessionError)[0].text
    wait_until(lambda: not session.running)
    assert events.states()[-1] is LinkState.DISCONNECTED, "the port was closed on the way out"


def test_a_lost_board_disarms_in_the_engine_and_frames_stop(
    board_factory: Callable[..., BoardPeer], start: Callable[..., Any]
) -> None:
    peer = board_factory("pty", FAST)
    engine = EngineOptions(ping_period=0.1, lost_after=0.5)
    session, events = start(DEMO, {"A": peer.url}, engine=engine)
    wait_until(lambda: peer.lines(b"POS"))
    peer.board.inject("silent")  # the board hears us but says nothing: no PONG
    wait_until(lambda: not session.armed)
    disarm = [e for e in events.of(ArmedChanged) if not e.armed][-1]
    assert "lost: no PONG" in disarm.reason
    sent = len(peer.lines(b"POS"))
    time.sleep(0.3)  # fifteen frame periods
    assert len(peer.lines(b"POS")) <= sent + 1  # at most one already in flight


def test_an_arm_guard_refuses_arming_and_says_why(
    board_factory: Callable[..., BoardPeer], start: Callable[..., Any]
) -> None:
    peer = board_factory("pty", FAST)
    session, events = start(DEMO, {"A": peer.url}, arm=False)
    wait_ready(session, events)
    session.add_arm_guard(lambda: "watchdog tripped (test)")
    assert session.arm("test") == "watchdog tripped (test)"
    wait_until(lambda: [n for n in events.of(Notice) if n.kind == "arm"])
    notice = [n for n in events.of(Notice) if n.kind == "arm"][-1]
    assert notice.text == "cannot arm: watchdog tripped (test)"
    time.sleep(0.2)
    assert not session.armed and not peer.lines(b"POS")


@pytest.mark.parametrize("mode", ["thread", "process"])
def test_a_stopped_session_ends_disarmed(
    mode: str, board_factory: Callable[..., BoardPeer], start: Callable[..., Any]
) -> None:
    # Found replaying a recording: it ended "disconnected" but still ARMED, because the
    # engine closed its ports on stop without saying the frames had stopped.
    peer = board_factory("pty", FAST)
    session, events = start(DEMO, {"A": peer.url}, mode=mode)
    session.stop()
    last = events.of(ArmedChanged)[-1]
    assert (last.armed, last.reason) == (False, "session stopped")
    assert not session.armed
