"""Headless mode: the JSON shape (checked against docs/headless.md) and real runs."""

from __future__ import annotations

import io
import json
import os
import re
import select
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from conftest import wait_until

from creature_tui.config import demo_creature_path, load_creature
from creature_tui.headless import _NAMES, HeadlessPrinter, event_to_json, run_headless
from creature_tui.protocol import (
    BadLine,
    BadLineReason,
    BoardSensors,
    DynamixelReading,
    DynamixelSensors,
    Init,
    LinkState,
    Log,
    LogLevel,
    MotorSensors,
    Pong,
    Pos,
    Ready,
    Stats,
    Unknown,
    parse_host_line,
)
from creature_tui.session import (
    ArmedChanged,
    BadLineReceived,
    Direction,
    EstopSent,
    Level,
    LineIO,
    LinkStateChanged,
    MessageReceived,
    ModuleLost,
    Notice,
    PingMeasured,
    SafetyAlert,
    Session,
    SessionError,
    StaleChanged,
)
from creature_tui.sim import PtyBoardServer, SimOptions

DOC = Path(__file__).parent.parent / "docs" / "headless.md"
SAMPLES = [
    LinkStateChanged("A", 1.0, LinkState.READY, "READY: ok", 4),
    MessageReceived("A", 1.0, Init(4)),
    BadLineReceived("A", 1.0, BadLine(b"\xffjunk", BadLineReason.MALFORMED, "x")),
    PingMeasured("A", 1.0, 0.001),
    ModuleLost("A", 1.0, True, 3.0),
    ArmedChanged(1.0, True, "test"),
    EstopSent(1.0, ("A", "B"), "operator"),
    Notice(None, 1.0, Level.WARNING, "text", "arm"),
    SafetyAlert(1.0, "board_temp_f", 201.0, 200.0, "limit", "hot"),
    StaleChanged("A", 1.0, "BoardSensors", True, 2.5),
    SessionError(None, 1.0, "listener failed: x", "RuntimeError('x')"),
    LineIO("A", 1.0, Direction.OUT, b"\x07CONFIG\tSERVO 0 1000 2000\tCS 1"),
]
MESSAGES = [
    Init(3),
    Ready(),
    Pong(12),
    Log(5, LogLevel.WARNING, "careful"),
    BoardSensors(82.5, {"VBUS": (5.0, 0.1, 0.5)}),
    MotorSensors({"M0": (1500, 7.2, 0.3, 2.1)}),
    DynamixelSensors({"D1": DynamixelReading(86.0, -3, 7250, 2048, True)}),
    Stats({"HEAP_FREE": 1000, "TEMP": 81.5}),
    Unknown("WHAT", ("1", "2")),
]
ROOT = Path(__file__).parent.parent
BIN = Path(sys.executable).parent


def documented_events() -> dict[str, list[str]]:
    """event name -> its fields, from the Events table of docs/headless.md."""
    text = DOC.read_text().split("## Events", 1)[1].split("###", 1)[0]
    table = {}
    for row in re.findall(r"^\| `(\w+)` \| (.+?) \|", text, re.M):
        table[row[0]] = re.findall(r"`(\w+)`", row[1])
    return table


def documented_types() -> set[str]:
    text = DOC.read_text().split("### `message` types", 1)[1]
    return set(re.findall(r"^\| `(\w+)` \|", text, re.M))


# ---------------------------------------------------------------- the JSON shape
def test_every_event_is_documented_with_its_fields() -> None:
    docs = documented_events()
    assert sorted(docs) == sorted(_NAMES.values())
    for event in SAMPLES:
        obj = event_to_json(event)
        assert list(obj) == ["event", *docs[obj["event"]]], obj["event"]
        json.dumps(obj, allow_nan=False)  # plain JSON, nothing Python-only


def test_every_message_type_is_documented() -> None:
    assert documented_types() == {type(m).__name__ for m in MESSAGES}
    for msg in MESSAGES:
        obj = event_to_json(MessageReceived("A", 2.0, msg))
        assert obj["type"] == type(msg).__name__ and isinstance(obj["data"], dict)
        json.dumps(obj, allow_nan=False)


def test_json_conventions() -> None:
    link = event_to_json(SAMPLES[0])
    assert link == {
        "event": "link",
        "module": "A",
        "t": 1.0,
        "state": "READY",
        "detail": "READY: ok",
        "version": 4,
    }
    assert event_to_json(SAMPLES[7])["level"] == "WARNING"
    assert event_to_json(SAMPLES[2])["bad"] == {
        "raw": "\xffjunk",
        "reason": "malformed",
        "detail": "x",
    }
    assert event_to_json(PingMeasured("A", 1.0, float("inf")))["rtt"] is None
    log = event_to_json(MessageReceived("A", 1.0, Log(5, LogLevel.ERROR, "bad")))
    assert log["data"] == {"board_ms": 5, "level": "ERROR", "message": "bad"}


class _FakeSession:
    armed = False

    def __init__(self) -> None:
        self.arms: list[str] = []

    def arm(self, reason: str) -> None:
        self.arms.append(reason)


def test_printer_arms_on_ready_but_never_after_an_estop() -> None:
    session, out = _FakeSession(), io.StringIO()
    printer = HeadlessPrinter(session, out)
    printer.on_event(LinkStateChanged("A", 1.0, LinkState.READY))
    assert session.arms == ["headless: READY"]
    printer.on_event(EstopSent(2.0, ("A",), "watchdog"))
    printer.on_event(LinkStateChanged("A", 3.0, LinkState.READY))
    assert session.arms == ["headless: READY"]
    printer.on_event(LineIO("A", 1.0, Direction.IN, b"READY\t1"))  # not without --raw-lines
    assert [json.loads(line)["event"] for line in out.getvalue().splitlines()] == [
        "link",
        "estop",
        "link",
    ]


# ---------------------------------------------------------------- in process, on a pty
def test_run_headless_against_the_simulator() -> None:
    creature = load_creature(demo_creature_path())
    with PtyBoardServer(SimOptions(init_period=0.2)) as server:
        out = io.StringIO()
        session = Session(creature, {"A": server.path})
        assert run_headless(session, duration=1.0, out=out) == 0
        assert not server.client_connected or wait_until(lambda: not server.client_connected)
        board = server.board
    events = [json.loads(line) for line in out.getvalue().splitlines()]
    names = [e["event"] for e in events]
    assert "armed" in names and "ping" in names
    assert events[-1]["event"] == "link" and events[-1]["state"] == "disconnected"
    assert board.counters["POS_PROC"] > 10
    defaults = {m.wire_pin: m.default_value for m in creature.motors_for("A")}
    frames = [line for line in board.received_lines() if line.startswith(b"POS")]
    last = parse_host_line(frames[-1].rstrip(b"\r\n"))
    assert isinstance(last, Pos)
    assert dict(last.positions) == defaults, "each motor's default position, once READY"


# ---------------------------------------------------------------- as real programs
def _env() -> dict[str, str]:
    env = dict(os.environ)
    env.pop("COVERAGE_PROCESS_START", None)
    env["PYTHONUNBUFFERED"] = "1"
    return env


class Program:
    """A running console script whose stdout we read line by line without blocking."""

    def __init__(self, *args: str) -> None:
        self.proc = subprocess.Popen(
            [str(BIN / args[0]), *args[1:]],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            env=_env(),
            cwd=ROOT,
        )
        self.lines: list[str] = []
        self._buf = b""

    def read_until(self, pred: Any, timeout: float = 30.0) -> list[str]:
        assert self.proc.stdout is not None
        end = time.monotonic() + timeout
        while not any(pred(line) for line in self.lines):
            left = end - time.monotonic()
            if left <= 0:
                pytest.fail(f"no such line within {timeout} s; got {self.lines[-5:]}")
            ready, _, _ = select.select([self.proc.stdout], [], [], left)
            if ready:
                data = os.read(self.proc.stdout.fileno(), 65536)
                if not data:
                    pytest.fail(f"exited early; got {self.lines[-5:]}")
                self._buf += data
                *done, self._buf = self._buf.split(b"\n")
                self.lines += [d.decode() for d in done]
        return self.lines

    def finish(self, timeout: float = 10.0) -> tuple[int, str, str]:
        out, err = self.proc.communicate(timeout=timeout)
        rest = (self._buf + out).decode()
        return self.proc.returncode, rest, err.decode()


@pytest.fixture
def sim() -> Iterator[str]:
    """`creature-sim` as a real program; yields the pty path it prints first."""
    prog = Program("creature-sim", "--init-period", "0.2")
    try:
        path = prog.read_until(lambda line: line.startswith("/dev/"))[0]
        yield path
    finally:
        prog.proc.send_signal(signal.SIGTERM)
        code, _, err = prog.finish()
        assert code == 0, err


def _json_lines(text: str) -> list[dict[str, Any]]:
    return [json.loads(line) for line in text.splitlines() if line.strip()]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_headless_exits_0_on_a_signal_with_the_port_closed(sig: int, sim: str) -> None:
    prog = Program("creature-tui", "--headless", sim, "--config", str(demo_creature_path()))
    prog.read_until(lambda line: '"event":"armed"' in line)
    prog.proc.send_signal(sig)
    code, rest, err = prog.finish()
    assert (code, err) == (0, "")
    events = _json_lines("\n".join(prog.lines) + "\n" + rest)
    last = [e for e in events if e["event"] == "link"][-1]
    assert last["state"] == "disconnected" and "session stopped" in last["detail"]


def test_headless_demo_ends_after_its_duration() -> None:
    prog = Program("creature-tui", "--headless", "--demo", "--duration", "1.5")
    code, out, err = prog.finish(timeout=20)
    assert (code, err) == (0, "")
    events = _json_lines(out)
    assert {"link", "armed", "ping", "message"} <= {e["event"] for e in events}
    assert all(isinstance(e["t"], float) for e in events)


def test_headless_disarmed_sends_no_frames(sim: str) -> None:
    prog = Program("creature-tui", "--headless", sim, "-c", str(demo_creature_path()), "--disarmed")
    prog.read_until(lambda line: '"state":"READY"' in line)
    prog.read_until(lambda line: '"event":"ping"' in line)  # a while after READY
    prog.proc.send_signal(signal.SIGTERM)
    code, rest, err = prog.finish()
    assert (code, err) == (0, "")
    assert not [line for line in prog.lines + rest.splitlines() if '"event":"armed"' in line]


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["/dev/ttyNOPE9"], "no such port"),
        (["sim://?board-version=9"], "board-version must be 3 or 4"),
        (["--config", "tests/creatures/bad-ranges.yaml", "/dev/null"], "more problems"),
        (["--config", "tests/creatures/does-not-exist.yaml", "/dev/null"], "does-not-exist"),
        (["--port", "Z=/dev/x", "/dev/null"], "expected M=PATH"),
    ],
)
def test_headless_fails_with_one_line(args: list[str], words: str) -> None:
    prog = Program("creature-tui", "--headless", "--duration", "5", *args)
    code, out, err = prog.finish(timeout=20)
    assert code == 1
    assert all(e["event"] == "notice" for e in _json_lines(out)), "stdout stays JSON"
    assert err.count("\n") == 1 and err.startswith("creature-tui: "), err
    assert words in err and "Traceback" not in err


def test_every_board_refused_ends_the_run_non_zero(tmp_path: Path) -> None:
    # A version-3 board with a Dynamixel creature: it can never be driven, so the run ends
    # at once with an exit status a kiosk script can see, not 0 after its whole duration.
    proc = subprocess.run(
        [sys.executable, "-m", "creature_tui.cli", "--headless", "--demo",
         "sim://?board-version=3&init-period=0.1", "--duration", "20"],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert proc.returncode == 1, proc.stderr
    assert "every board was refused" in proc.stderr
    refused = [json.loads(line) for line in proc.stdout.splitlines() if '"refused"' in line]
    assert refused and "version 4 hardware" in refused[0]["text"]


def test_after_an_estop_it_says_power_cycle_and_does_not_arm_again() -> None:
    import threading

    from creature_tui.sim import BoardState

    server = PtyBoardServer(SimOptions(seed=1, init_delay=0.05)).start()
    session = Session(load_creature(demo_creature_path()), {"A": server.path})

    out = io.StringIO()
    stop = threading.Event()

    def operator() -> None:
        wait_until(lambda: session.armed)
        session.estop("operator")
        wait_until(lambda: server.board.state is BoardState.ESTOP)
        wait_until(lambda: '"kind":"halted"' in out.getvalue())  # the run says what to do
        server.board.power_cycle()  # the operator unplugs the board's power
        wait_until(lambda: session.telemetry.snapshot("A").state == "READY")
        time.sleep(0.3)  # long enough to see that nothing arms again
        stop.set()  # the operator ends the run, as Ctrl+C does

    thread = threading.Thread(target=operator)
    thread.start()
    try:
        assert run_headless(session, duration=20, out=out, stop=stop) == 0
    finally:
        thread.join()
        server.stop()
    rows = [json.loads(line) for line in out.getvalue().splitlines()]
    halted = [r for r in rows if r["event"] == "notice" and r["kind"] == "halted"]
    assert halted and "power-cycle" in halted[0]["text"]
    assert [r["kind"] for r in rows if r["event"] == "notice" and r["kind"] == "power-cycled"]
    states = [r["state"] for r in rows if r["event"] == "link"]
    assert states.count("READY") == 2, "it handshakes again after the power cycle"
    assert [r["armed"] for r in rows if r["event"] == "armed"] == [True, False], "not re-armed"


def _into_a_closed_pipe(args: list[str]) -> subprocess.CompletedProcess[str]:
    """Run the command line with stdout a pipe whose reader is gone (`| head` once it quit)."""
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        return subprocess.run(
            [sys.executable, "-m", "creature_tui.cli", *args], stdout=write_end,
            stderr=subprocess.PIPE, text=True, timeout=60,
        )  # fmt: skip
    finally:
        os.close(write_end)


def test_a_reader_that_goes_away_ends_the_run_quietly() -> None:
    started = time.monotonic()
    proc = _into_a_closed_pipe(["--headless", "--demo", "--duration", "20"])
    assert proc.returncode == 1 and proc.stderr == ""  # it was a BrokenPipeError traceback
    assert time.monotonic() - started < 15, "the run ends, not its whole duration"
    check = _into_a_closed_pipe(["--check", "--config", str(demo_creature_path())])
    assert check.returncode == 1 and check.stderr == ""


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_events_that_cannot_be_written_are_one_line_and_status_1() -> None:
    with open("/dev/full", "w") as full:
        proc = subprocess.run(
            [sys.executable, "-m", "creature_tui.cli", "--headless", "--demo", "--duration", "20"],
            stdout=full, stderr=subprocess.PIPE, text=True, timeout=60,
        )  # fmt: skip
    assert proc.returncode == 1
    assert proc.stderr == "creature-tui: cannot write the events: No space left on device\n"
