"""Poses and animations end to end: the session over a simulated board on a real pty."""

from __future__ import annotations

import itertools
import math
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from conftest import BoardPeer, wait_until
from test_session_live import Events as LiveEvents

from creature_tui.config import demo_creature_path, load_creature
from creature_tui.motion.animation import curve
from creature_tui.motion.files import load_animation
from creature_tui.motion.playback import Playback
from creature_tui.protocol import LinkState, Pos, parse_host_line
from creature_tui.puppet.capture import DEFAULT_TOLERANCE, Capture, save_animation
from creature_tui.session import (
    Direction,
    EngineOptions,
    LineIO,
    LinkStateChanged,
    Session,
    SessionOptions,
)
from creature_tui.session.commands import Play
from creature_tui.session.events import MotionChanged, SessionError
from creature_tui.sim import SimOptions

DEMO = load_creature(demo_creature_path())
FAST = SimOptions(init_period=0.2)
FRAME = 0.02
TAKE, SWEEP_HZ = 0.8, 1.5  # a capture's length (s), and the sweep in it: one swing and more
CREATURE = """name: Bench
motors:
  - {id: jaw, pin: 0, min: 1000, max: 2000, default: min}
  - {id: tail, pin: 1, min: 1200, max: 1800, inverted: true}
pose_time: 0.4
poses:
  open: {jaw: max}
"""
WAVE = """name: Wave
keyframes:
  - {t: 0.0, jaw: min, tail: 0%}
  - {t: 0.6, jaw: max, tail: 100%}
  - {t: 1.0, jaw: 1200}
"""


class Events(LiveEvents):
    """test_session_live's listener, with the motion events and the POS frames sent."""

    def motion(self, state: str) -> list[MotionChanged]:
        return [e for e in self.of(MotionChanged) if e.state == state]

    def sent_pos(self) -> list[tuple[float, dict[str, int]]]:
        out = []
        for e in self.of(LineIO):
            if e.direction is Direction.OUT and e.raw.lstrip(b"\x07").startswith(b"POS"):
                msg = parse_host_line(e.raw.lstrip(b"\x07"))
                assert isinstance(msg, Pos)
                out.append((e.t, dict(msg.positions)))
        return out


@pytest.fixture
def start(board_factory: Callable[..., BoardPeer]) -> Iterator[Callable[..., Any]]:
    sessions: list[Session] = []

    def make(creature: Any, mode: str = "thread") -> tuple[Session, Events, BoardPeer]:
        peer = board_factory("pty", FAST)
        options = SessionOptions(engine=EngineOptions(), mode=mode)  # type: ignore[arg-type]
        session = Session(creature, {"A": peer.url}, options)
        events = Events()
        session.subscribe(events)
        sessions.append(session)
        session.start()
        wait_until(lambda: any(e.state is LinkState.READY for e in events.of(LinkStateChanged)))
        session.arm("test")
        wait_until(lambda: session.armed)
        return session, events, peer

    yield make
    for session in sessions:
        session.stop()


def bench(tmp_path: Path) -> Any:
    (tmp_path / "bench.wave.anim.yaml").write_text(WAVE)
    path = tmp_path / "bench.yaml"
    path.write_text(CREATURE.replace("default: min}", "default: min, smoothing: 0.5}"))
    return load_creature(path)


def board_jaw(peer: BoardPeer) -> list[int]:
    return [dict(parse_host_line(x.lstrip(b"\x07")).positions)["0"] for x in peer.lines(b"POS")]  # type: ignore[union-attr]


@pytest.mark.parametrize("mode", ["thread", "process"])
def test_a_pose_is_reached_within_pose_time_plus_smoothing(
    mode: str, tmp_path: Path, start: Callable[..., Any]
) -> None:
    creature = bench(tmp_path)
    session, events, peer = start(creature, mode)
    wait_until(lambda: len(peer.lines(b"POS")) >= 3)
    session.go_pose("open")
    wait_until(lambda: events.motion("finished"), timeout=5)
    playing, finished = events.motion("playing")[0], events.motion("finished")[0]
    assert (playing.name, playing.what, finished.targets) == ("open", "pose", (("A", "0", 2000),))
    # Smoothing 0.5 on whole units: within half a unit of the target after log2(2000) frames.
    settle = 11 * FRAME
    wait_until(lambda: board_jaw(peer)[-1] == 2000, timeout=5)
    # What the host wrote reaches its listeners in the engine's next batch: wait for it.
    wait_until(lambda: any(p["0"] == 2000 for _, p in events.sent_pos()), timeout=5)
    sent = events.sent_pos()
    reached = next(t for t, p in sent if p["0"] == 2000)
    assert reached - playing.t <= 0.4 + settle + 0.3  # 0.3: frame jitter on a shared machine
    ramp = [p["0"] for t, p in sent if playing.t <= t <= reached]
    steps = [b - a for a, b in itertools.pairwise(ramp)]
    # A ramp, no snap: 50 µs a frame, up to twice that where the machine made a tick late
    # (the ramp follows the engine's clock); a snap would be the whole 1000 at once.
    assert all(0 <= s <= 2 * 1000 * FRAME / 0.4 + 1 for s in steps), steps
    assert session.target("A", "0") == 2000  # the session's copy follows the pose
    assert peer.board.targets()["0"] == 2000


def test_animation_frames_follow_the_keyframes_in_range(
    tmp_path: Path, start: Callable[..., Any]
) -> None:
    creature = bench(tmp_path)  # jaw smoothing 0.5 is set by bench(); the tail has none
    session, events, _peer = start(creature)
    session.play("Wave")
    wait_until(lambda: events.motion("finished"), timeout=5)
    t0 = events.motion("playing")[0].t
    keys = ((0.0, 1800.0), (0.6, 1200.0))  # tail inverted: 0 % is its max end
    checked = 0
    for t, pos in events.sent_pos():
        assert 1000 <= pos["0"] <= 2000 and 1200 <= pos["1"] <= 1800
        at = t - t0
        if 0.0 <= at <= 1.0:
            expected = curve(keys, at)
            slack = max(abs(curve(keys, at + d) - expected) for d in (-FRAME, FRAME)) + 1
            assert abs(pos["1"] - expected) <= slack, (at, pos["1"], expected)
            checked += 1
    assert checked >= 30, "most of a second of frames was compared"
    assert events.motion("finished")[0].duration == 1.0


def test_frames_are_clamped_and_nothing_moves_unarmed_or_after_estop(
    tmp_path: Path, start: Callable[..., Any]
) -> None:
    creature = bench(tmp_path)
    session, events, peer = start(creature)
    wild = Playback("wild", "animation", ((("A", "0"), ((0.0, -5e6), (0.3, 9e9))),), loop=True)
    session._send(Play(wild))  # past any file check: the link's set_target still clamps
    wait_until(lambda: len(events.motion("looped")) >= 1, timeout=5)
    assert {p["0"] for _, p in events.sent_pos()} <= set(range(1000, 2001))
    session.disarm("test")
    wait_until(lambda: events.motion("stopped"))
    assert events.motion("stopped")[0].text.endswith("(test)")
    wait_until(lambda: not session.armed)
    count = len(peer.lines(b"POS"))
    session.go_pose("open")
    wait_until(lambda: events.motion("refused"))
    peer_lines = len(peer.lines(b"POS"))
    assert peer_lines == count, "nothing is sent while disarmed"
    session.arm("again")
    wait_until(lambda: session.armed)
    session.play("Wave", loop=True)
    wait_until(lambda: len(events.motion("looped")) >= 2, timeout=5)
    session.estop("test")
    wait_until(lambda: peer.lines(b"ESTOP"))
    wait_until(lambda: len(events.motion("stopped")) >= 2)
    assert events.motion("stopped")[-1].text.endswith("(ESTOP)")
    stopped_at = peer.timed(b"ESTOP")[0]
    peer_idle = threading.Event()
    peer_idle.wait(0.3)  # proving absence needs a window
    assert not [t for t in peer.timed(b"POS") if t > stopped_at], "nothing after ESTOP"


@pytest.mark.parametrize("mode", ["thread", "process"])
def test_a_long_animation_reaches_the_engine_as_a_file_never_through_its_pipe(
    tmp_path: Path, start: Callable[..., Any], mode: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The engine reads a pipe message whole before its next frame: one larger than the pipe
    # waits on the sender's process for every 64 kB. 100,000 keys are 1.2 MB of arrays.
    import pickle
    import tempfile

    from creature_tui.motion.animation import Animation, Track

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # where our play files go
    session, events, peer = start(bench(tmp_path), mode)
    handle = session._handle
    assert handle is not None
    pipe, sizes = handle._commands, []

    class Measured:  # the command pipe, measured: what crosses it, pickled
        def send(self, obj: object) -> None:
            sizes.append(len(pickle.dumps(obj)))
            pipe.send(obj)

        def close(self) -> None:
            pipe.close()

    handle._commands = Measured()  # type: ignore[assignment]
    keys = tuple((i * 0.013 + (i % 2) * 0.004, 1000.0 + i % 900) for i in range(100_000))
    session.play(Animation("Long", (Track("jaw", keys),)))
    wait_until(lambda: events.motion("playing"), timeout=5)
    assert sizes and max(sizes) < 4096, sizes
    wait_until(lambda: not list(tmp_path.glob("creature-play-*")), timeout=5)  # read, removed
    assert len(peer.lines(b"POS")) > 0 and not events.of(SessionError)


def test_capture_then_play_reproduces_the_motion_within_the_tolerance(
    tmp_path: Path, start: Callable[..., Any]
) -> None:
    creature = bench(tmp_path)
    session, events, _peer = start(creature)
    capture = Capture(session)
    begun = time.monotonic()
    capture.start(begun)
    deadline = begun
    while deadline - begun < TAKE:  # the operator sweeps the tail, as a slider would
        deadline += FRAME
        swing = math.sin(2 * math.pi * SWEEP_HZ * (deadline - begun))
        session.set_fraction("A", "1", 0.5 + 0.5 * swing)
        time.sleep(max(0.0, deadline - time.monotonic()))
    animation = capture.stop(time.monotonic(), "Take")
    assert animation is not None and [tr.motor for tr in animation.tracks] == ["tail"]
    path = save_animation(animation, creature, tmp_path)
    loaded = load_animation(path, creature)  # the file is a valid animation file
    keys = loaded.tracks[0].keys
    assert 3 < len(keys) < 60, "simplified to keyframes, not every sample"
    live = [(t - begun, p["1"]) for t, p in events.sent_pos() if begun <= t <= begun + TAKE]
    session.play(loaded)
    wait_until(lambda: events.motion("finished"), timeout=5)
    t0 = events.motion("playing")[0].t
    played = [(t - t0, p["1"]) for t, p in events.sent_pos() if t0 <= t <= t0 + TAKE]
    tolerance = DEFAULT_TOLERANCE * 600  # the tail's travel
    live_keys = tuple((t, float(v)) for t, v in live)
    compared = 0
    for at, value in played:
        if 0.1 <= at <= TAKE - 0.1:
            expected = curve(live_keys, at)
            jitter = max(abs(curve(live_keys, at + d) - expected) for d in (-2 * FRAME, 2 * FRAME))
            assert abs(value - expected) <= tolerance + jitter + 1, (at, value, expected)
            compared += 1
    assert compared >= 25  # of the 30 frames in that window
