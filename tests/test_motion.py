"""Poses, animation files, curves, sampling and the engine-side player (pure, no ports)."""

from __future__ import annotations

import math
import pickle
from pathlib import Path

import pytest

from creature_tui.config import ConfigError, demo_creature_path, load_creature, parse_creature
from creature_tui.motion.animation import Animation, Track, curve, sample
from creature_tui.motion.files import animation_paths, load_animation, load_animations
from creature_tui.motion.playback import Playback, animation_playback, pose_playback
from creature_tui.puppet.capture import simplify
from creature_tui.session.events import MotionChanged
from creature_tui.session.player import Player

DEMO = load_creature(demo_creature_path())
MOTORS = [
    {"id": "jaw", "pin": 0, "min": 1000, "max": 2000, "default": "min"},
    {"id": "eye", "pin": 1, "min": 1000, "max": 2000, "inverted": True},
]


def creature(**extra: object) -> object:
    return parse_creature({"name": "T", "motors": MOTORS, **extra}, "t.yaml")


def problems(**extra: object) -> list[str]:
    with pytest.raises(ConfigError) as err:
        creature(**extra)
    return err.value.problems


# ---------------------------------------------------------------- poses
def test_pose_values_resolve_like_the_slider_shows_them() -> None:
    c = creature(poses={"open": {"jaw": "max", "eye": "25%"}, "mid": {"jaw": "center"},
                        "rest": "default", "raw": {"jaw": 1234}}, pose_time=0.2)  # fmt: skip
    ws = c.workshop
    assert ws.pose_time == 0.2 and ws.pose_names == ("open", "mid", "rest", "raw")
    # eye is inverted: its slider at 25 % is 75 % of the raw range, as from_fraction says
    assert ws.pose("open").values == (
        ("jaw", 2000),
        ("eye", c.motor_by_id("eye").from_fraction(0.25)),
    )
    assert dict(ws.pose("open").values)["eye"] == 1750
    assert ws.pose("mid").values == (("jaw", 1500),)
    assert ws.pose("rest").values == (("jaw", 1000), ("eye", 1500))
    assert ws.pose("raw").values == (("jaw", 1234),)


def test_no_poses_means_the_defaults() -> None:
    c = creature()
    assert c.workshop.poses == () and c.workshop.pose_time == 0.5


@pytest.mark.parametrize(
    ("poses", "words"),
    [
        ({"p": {"nose": 1}}, "t.yaml: poses.p: nose: no such motor"),
        ({"p": {"jaw": 3000}}, "t.yaml: poses.p: jaw: 3000 is outside jaw's range 1000-2000"),
        ({"p": {"jaw": "150%"}}, "t.yaml: poses.p: jaw: '150%' is outside 0%-100%"),
        ({"p": {"jaw": "wide"}}, "t.yaml: poses.p: jaw: 'wide' must be a number, min, max"),
        ({"p": {"jaw": 1500.5}}, "t.yaml: poses.p: jaw: 1500.5 must be a whole number of µs"),
        ({"p": {"jaw": True}}, "t.yaml: poses.p: jaw: true must be"),
        ({"p": {}}, "t.yaml: poses.p: a pose needs at least one motor"),
    ],
)
def test_bad_poses_name_the_file_pose_and_field(poses: object, words: str) -> None:
    found = problems(poses=poses)
    assert len(found) == 1 and found[0].startswith(words), found


def test_bad_pose_time_and_controls() -> None:
    found = problems(pose_time=-1, poses={"o": {"jaw": "max"}},
                     controls={"keys": {"space": "estop", "u": {"pose": "oops"},
                                        "w": {"motor": "nose"}, "e": {"motor": "jaw", "rate": 0}},
                               "gamepad": {"axes": {"X": "jaw"}}})  # fmt: skip
    assert found == [
        "t.yaml: pose_time -1 is outside 0-60",
        "t.yaml: controls.keys.space: is one of the console's own keys (space is ESTOP, 1-9 "
        "the first nine poses)",
        "t.yaml: controls.keys.u: pose 'oops': no such pose",
        "t.yaml: controls.keys.w: motor 'nose': no such motor",
        "t.yaml: controls.keys.e: rate must be a percentage of travel per second such as 50% or "
        "-50%, non-zero, at most 1000%, not 0",
        "t.yaml: controls.gamepad.axes.X: is not an evdev code name such as ABS_X",
    ]


def test_reference_json_files_load_unchanged() -> None:
    ref = load_creature(Path(__file__).parent / "creatures" / "reference-extras.json")
    assert ref.workshop.poses == () and load_animations(ref) == ()


# ---------------------------------------------------------------- animation files
def write(tmp: Path, name: str, text: str) -> Path:
    path = tmp / name
    path.write_text(text)
    return path


def test_demo_animations_are_found_beside_the_creature() -> None:
    anims = {a.name: a for a in load_animations(DEMO)}
    assert sorted(anims) == ["Look around", "Nod"]
    assert anims["Nod"].ease == "smooth" and anims["Nod"].duration == 2.4
    assert anims["Look around"].loop
    assert [p.name for p in animation_paths(DEMO)] == [
        "demo-creature.look-around.anim.yaml", "demo-creature.nod.anim.yaml"]  # fmt: skip


def test_animation_file_problems_name_file_keyframe_and_motor(tmp_path: Path) -> None:
    c = creature()
    path = write(tmp_path, "bad.anim.yaml", "keyframes:\n  - {t: 1, jaw: max}\n"
                 "  - {t: 0.5, nose: 1, eye: 200%}\n  - [1]\nease: bouncy\n")  # fmt: skip
    with pytest.raises(ConfigError) as err:
        load_animation(path, c)
    src = str(path)
    assert err.value.problems == [
        f"{src}: ease must be one of linear, smooth, not 'bouncy'",
        f"{src}: keyframes[1]: nose: no such motor",
        f"{src}: keyframes[1]: eye: '200%' is outside 0%-100%",
        f"{src}: keyframes[1]: t 0.5 is not after the keyframe before (1)",
        f"{src}: keyframes[2]: must be a mapping such as {{t: 0.5, jaw: max}}",
    ]


def test_listed_animations_and_play_controls_are_checked(tmp_path: Path) -> None:
    write(
        tmp_path,
        "wave.anim.yaml",
        "name: Wave\nkeyframes:\n  - {t: 0, jaw: min}\n  - {t: 1, jaw: max}\n",
    )
    text = ("name: T\nmotors:\n  - {id: jaw, pin: 0, min: 1000, max: 2000}\n"
            "animations: [wave.anim.yaml, missing.anim.yaml]\n"
            "controls: {keys: {w: {play: Wave}, u: {play: Nope}}}\n")  # fmt: skip
    c = load_creature(write(tmp_path, "t.yaml", text))
    with pytest.raises(ConfigError) as err:
        load_animations(c)
    assert err.value.problems == [  # the missing file stops neither Wave nor the next check
        f"{c.source}: animations: missing.anim.yaml: no such file",
        f"{c.source}: controls.keys.u: no animation 'Nope' (Wave)",
    ]
    c2 = load_creature(write(tmp_path, "t2.yaml", text.replace(", missing.anim.yaml", "")))
    with pytest.raises(ConfigError) as err:
        load_animations(c2)
    assert err.value.problems == [f"{c2.source}: controls.keys.u: no animation 'Nope' (Wave)"]


# ---------------------------------------------------------------- curves and sampling
def test_curve_linear_smooth_and_ends() -> None:
    keys = ((1.0, 100.0), (2.0, 200.0))
    assert curve(keys, 0.0) == 100.0 and curve(keys, 3.0) == 200.0
    assert curve(keys, 1.5) == 150.0 and curve(keys, 1.25) == 125.0
    assert curve(keys, 1.5, "smooth") == pytest.approx(150.0)
    assert curve(keys, 1.25, "smooth") == pytest.approx(100 + 100 * (1 - math.cos(math.pi / 4)) / 2)
    assert curve(keys, 1.0, "smooth") == 100.0 and curve(keys, 2.0, "smooth") == 200.0


def test_sample_onto_50_hz_frames_hits_every_key() -> None:
    anim = Animation("a", (Track("jaw", ((0.0, 0.0), (1.0, 100.0))), Track("eye", ((0.5, 7.0),))))
    frames = sample(anim)
    assert len(frames) == 51
    assert frames[0] == {"jaw": 0.0, "eye": 7.0} and frames[-1]["jaw"] == 100.0
    assert frames[25]["jaw"] == pytest.approx(50.0)


# ---------------------------------------------------------------- playback
def test_pose_playback_ramps_from_current_targets_and_is_picklable() -> None:
    pb = pose_playback(DEMO, "mouth_open")
    assert pickle.loads(pickle.dumps(pb)) == pb
    jaw = DEMO.motor_by_id("jaw").key
    started = pb.begin({jaw: 1100.0})
    assert started.targets_at(0.0) == {jaw: 1100.0}
    assert started.targets_at(0.25) == {jaw: pytest.approx(1500.0)}
    assert started.targets_at(0.5) == {jaw: 1900.0}
    assert started.targets_at(0.51) is None and started.end_targets() == {jaw: 1900.0}


def test_looping_playback_wraps_without_its_lead_in() -> None:
    pb = Playback("x", "animation", ((("A", "0"), ((1.0, 10.0), (2.0, 20.0))),), loop=True)
    started = pb.begin({("A", "0"): 0.0})
    assert started.targets_at(0.5) == {("A", "0"): 5.0}  # lead-in from the current target
    assert started.targets_at(2.5) == {("A", "0"): 10.0}  # the next cycle holds its first key
    assert started.targets_at(100.0) is not None


def long_animation(keys: int, even: bool) -> Animation:
    """`keys` keys a track on two tracks: evenly spaced (a creature server's frames) or not."""
    times = [i * 0.02 if even else i * 0.02 + (i % 3) * 0.005 for i in range(keys)]
    jaw = tuple((t, 1000.0 + i % 1000) for i, t in enumerate(times))
    eye = tuple((t, 2000.0 - i % 1000) for i, t in enumerate(times))
    return Animation("long", (Track("jaw", jaw), Track("eye", eye)), loop=True)


@pytest.mark.parametrize("even", [True, False])
def test_a_frame_of_a_long_animation_is_a_bisection_not_a_pass_over_its_keys(
    even: bool,
) -> None:
    # Memory is the measure that is not a clock: a pass over the keys builds their list of
    # times (1.6 MB here) on the engine's thread every frame, a bisection nothing.
    import tracemalloc

    pb = animation_playback(creature(), long_animation(200_000, even))
    tracemalloc.start()
    try:
        started = pb.begin({("A", "0"): 1500.0, ("A", "1"): 1500.0})
        targets = [started.targets_at(t) for t in (0.01, 1234.567, 3999.99, 5000.0)]
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 20_000, f"{peak:,} bytes allocated to sample a frame"
    assert targets[1] is not None and 1000.0 <= targets[1][("A", "0")] <= 2000.0


@pytest.mark.parametrize("even", [True, False])
def test_a_long_animation_crosses_to_the_engine_in_a_few_bytes_a_key(even: bool) -> None:
    # Sent on each play, and unpickled on the engine's thread: flat arrays, not a tuple a key.
    from creature_tui.session.commands import Play

    anim = long_animation(100_000, even)
    sent = pickle.dumps(Play(animation_playback(creature(), anim)))
    per_key = (4 if even else 12) + 0.1  # a float32 value, and a float64 time if uneven
    assert len(sent) <= 200_000 * per_key
    played = pickle.loads(sent).playback
    for t in (0.0, 0.013, 777.7, 1999.98):
        assert played.targets_at(t) == {
            ("A", "0"): pytest.approx(curve(anim.tracks[0].keys, t)),
            ("A", "1"): pytest.approx(curve(anim.tracks[1].keys, t)),
        }


def test_even_and_uneven_curves_agree_with_a_scan_of_the_keys() -> None:
    even = ((0.0, 1.0), (0.5, 3.0), (1.0, 2.0), (1.5, 2.0))
    uneven = ((0.1, 1.0), (0.2, 3.0), (1.0, 2.0), (1.5, 7.0))
    for keys in (even, uneven, ((0.4, 5.0),)):
        for i in range(-10, 200):
            t = i / 100
            before = [k for k in keys if k[0] <= t]
            after = [k for k in keys if k[0] > t]
            if not before or not after:
                expected = (before or after)[-1 if before else 0][1]
            else:
                (t0, v0), (t1, v1) = before[-1], after[0]
                expected = v0 + (v1 - v0) * (t - t0) / (t1 - t0)
            assert Track("m", keys).curve.at(t) == pytest.approx(expected), (keys, t)


def test_player_refuses_unarmed_stops_and_reports() -> None:
    player = Player()
    pb = animation_playback(DEMO, load_animations(DEMO)[1])  # Nod, 2.4 s
    events = player.start(pb, 10.0, {}, armed=False)
    assert [e.state for e in events] == ["refused"] and player.playback is None
    assert isinstance(events[0], MotionChanged) and "not armed" in events[0].text
    assert [e.state for e in player.start(pb, 10.0, {}, armed=True)] == ["playing"]
    targets, events = player.tick(11.2)
    assert targets and [e.state for e in events] == ["playing"]  # a second on: where it is
    assert events[0].at == pytest.approx(1.2) and events[0].duration == 2.4
    targets, events = player.tick(12.5)
    assert [e.state for e in events] == ["finished"] and player.playback is None
    assert events[0].targets and all(len(t) == 3 for t in events[0].targets)
    player.start(pb, 20.0, {}, armed=True)
    assert [e.state for e in player.stop(20.1, "ESTOP")] == ["stopped"]
    assert player.stop(20.2, "again") == [] and player.tick(20.3) == ({}, [])


# ---------------------------------------------------------------- capture and import
def test_simplify_keeps_only_what_the_tolerance_needs() -> None:
    line = [(i * 0.02, 100.0 + i) for i in range(50)]
    assert simplify(line, 0.5) == [line[0], line[-1]]
    bend = [*line, *[(0.98 + i * 0.02, 149.0 - i) for i in range(1, 50)]]
    kept = simplify(bend, 0.5)
    assert len(kept) == 3 and kept[1] == line[-1]
    wave = [(i * 0.02, 100 * math.sin(i / 25)) for i in range(200)]
    kept = simplify(wave, 1.0)
    assert len(kept) < 60
    assert max(abs(curve(tuple(kept), t) - v) for t, v in wave) <= 1.0


def test_creature_server_animation_imports_inputs_named_like_motors(tmp_path: Path) -> None:
    import base64
    import json

    ref = {"name": "Beaky", "id": "c1", "motors": [
        {"type": "servo", "id": "beak", "name": "Beak", "output_module": "A", "output_header": 0,
         "min_pulse_us": 1000, "max_pulse_us": 2000, "smoothing_value": 0.1, "inverted": False,
         "default_position": "min"}],
        "inputs": [{"name": "beak", "slot": 1, "width": 1},
                   {"name": "head_height", "slot": 2, "width": 1}]}  # fmt: skip
    creature_path = write(tmp_path, "beaky.json", json.dumps(ref))
    frames = [base64.b64encode(bytes([b, 9])).decode() for b in (0, 255, 51)]
    anim = {"id": "a1", "metadata": {"title": "Squawk", "milliseconds_per_frame": 20},
            "tracks": [{"creature_id": "c1", "frames": frames}]}  # fmt: skip
    c = load_creature(creature_path)
    loaded = load_animation(write(tmp_path, "squawk.json", json.dumps(anim)), c)
    assert loaded.name == "Squawk"
    assert loaded.tracks == (Track("beak", ((0.0, 1000.0), (0.02, 2000.0), (0.04, 1200.0))),)
    yaml_creature = creature()
    with pytest.raises(ConfigError, match="needs the reference creature's JSON"):
        load_animation(tmp_path / "squawk.json", yaml_creature)
    ref["inputs"] = [{"name": "head_height", "slot": 2, "width": 1}]
    c2 = load_creature(write(tmp_path, "beaky2.json", json.dumps(ref)))
    with pytest.raises(ConfigError, match=r"no input maps onto a motor by name \(head_height\)"):
        load_animation(tmp_path / "squawk.json", c2)


def test_a_yaml_file_can_name_a_reference_json_creatures_motors(tmp_path: Path) -> None:
    ref = Path(__file__).parent / "creatures" / "reference-extras.json"
    text = (f"name: Beaky on stage\nextends: {ref}\npose_time: 0.2\n"
            "poses: {open: {beak: max}, left: {neck_left: 25%}}\n")  # fmt: skip
    c = load_creature(write(tmp_path, "beaky.yaml", text))
    base = load_creature(ref)
    assert (c.name, c.motors, c.safety) == ("Beaky on stage", base.motors, base.safety)
    assert c.workshop.pose("open").values == (("beak", 2700),)
    assert c.workshop.extends == str(ref) and c.source.endswith("beaky.yaml")
    bad = write(tmp_path, "bad.yaml", f"extends: {ref}\nmotors: []\nposes: {{p: {{nose: 1}}}}\n")
    with pytest.raises(ConfigError) as err:
        load_creature(bad)
    assert err.value.problems == [
        f"{bad}: motors comes from the file `extends` names: leave it out"]  # fmt: skip
