"""Hostile files (issue 32): every file the program reads is one clear line, never a traceback."""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_ui_support import make_app, running, sim_session, until

from creature_tui import cli
from creature_tui.config import load_creature
from creature_tui.config._controls import KEY_ALIASES, RESERVED_KEYS, key_names
from creature_tui.config.workshop import KeyControl
from creature_tui.errors import ConfigError
from creature_tui.motion.files import load_animation
from creature_tui.ui.themes import Settings, load_theme_file

HERE = Path(__file__).parent / "creatures"
CREATURE = "name: x\nmotors:\n  - {id: jaw, pin: 0, min: 1100, max: 1900}\n"
TOO_DEEP = "nested more than 32 levels deep"


def nest(depth: int) -> str:
    return "[" * depth + "]" * depth


def one_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err and "RecursionError" not in err, err
    return err


# ----------------------------------------------------------------- item 1: deep nesting


@pytest.mark.parametrize("depth", [998, 1000, 5000, 100_000])
def test_a_deep_creature_file_is_one_line_at_any_depth(
    tmp_path: Path, depth: int, capsys: pytest.CaptureFixture[str]
) -> None:
    # libyaml stops near 1000 levels with a syntax error of its own; the pure-Python loader
    # that then gave the message recursed, so past it the check said nothing and the load died.
    path = tmp_path / "deep.yaml"
    path.write_text(f"name: x\nmotors: {nest(depth)}\n")
    assert cli.main(["--check", "--config", str(path)]) == 1
    assert one_line(capsys).splitlines() == [
        f"{path}: line 2: {TOO_DEEP} (a creature file needs a handful); not parsed",
        f"{path}: 1 problem, not loaded",
    ]
    assert cli.main(["--config", str(path), "--headless", "--duration", "0", "sim://"]) == 1
    [line] = one_line(capsys).splitlines()
    assert line.startswith(f"creature-tui: {path}: line 2: {TOO_DEEP}")


def test_a_deep_block_style_creature_file_is_one_line(tmp_path: Path) -> None:
    path = tmp_path / "deep.yaml"
    path.write_text("name: x\nmotors:\n  " + "- " * 3000 + "jaw\n")  # libyaml: "block level"
    with pytest.raises(ConfigError) as err:
        load_creature(path)
    [problem] = err.value.problems
    assert problem.startswith(f"{path}: line ") and TOO_DEEP in problem


def test_a_syntax_error_past_libyamls_depth_bound_still_says_where(tmp_path: Path) -> None:
    # Shallow enough for us, but libyaml fails first: the message is still the parser's own.
    path = tmp_path / "bad.yaml"
    path.write_text("name: x\nmotors: [\n  {id: jaw, pin: 0, min: 1100, max: 1900}\n")
    with pytest.raises(ConfigError) as err:
        load_creature(path)
    [problem] = err.value.problems
    assert problem.startswith(f"{path}: line 4, column 1: not valid YAML"), problem


@pytest.mark.parametrize(
    "keyframes",
    [nest(1000), nest(100_000), "\n  - {t: 0, jaw: " + nest(2000) + "}"],
    ids=["1000", "100000", "in-a-keyframe"],
)
def test_a_deep_animation_file_is_one_line_through_check_and_play(
    tmp_path: Path, keyframes: str, capsys: pytest.CaptureFixture[str]
) -> None:
    creature = tmp_path / "c.yaml"
    creature.write_text(CREATURE)
    anim = tmp_path / "c.deep.anim.yaml"  # found beside the creature, so --check reads it
    anim.write_text(f"keyframes: {keyframes}\n")
    assert cli.main(["--check", "--config", str(creature)]) == 1
    err = one_line(capsys).splitlines()
    assert len(err) == 2 and err[0].startswith(f"{anim}: line ") and TOO_DEEP in err[0], err
    elsewhere = tmp_path / "other"
    elsewhere.mkdir()
    played = shutil.move(anim, elsewhere / "deep.anim.yaml")
    args = ["--config", str(creature), "--headless", "--duration", "0", "--play", str(played)]
    assert cli.main([*args, "sim://"]) == 1
    [line] = one_line(capsys).splitlines()
    assert line.startswith(f"creature-tui: {played}: line ") and TOO_DEEP in line


def test_a_creature_server_animation_nested_deep_is_one_line(tmp_path: Path) -> None:
    creature = load_creature(HERE / "bench-board.json")
    path = tmp_path / "deep.json"
    path.write_text('{"metadata": ' + nest(100_000) + "}")
    with pytest.raises(ConfigError) as err:
        load_animation(path, creature)
    assert err.value.problems == [
        f"{path}: {TOO_DEEP} (a creature file needs a handful); not parsed"]  # fmt: skip


def test_the_reference_creature_read_again_for_its_inputs_keeps_the_bounds(tmp_path: Path) -> None:
    # The animation import reads the creature's JSON again for `inputs`: a file changed since
    # the creature loaded (here, nested past json's limit) is one line, not a RecursionError.
    ref = tmp_path / "beaky.json"
    shutil.copy(HERE / "bench-board.json", ref)
    creature = load_creature(ref)
    ref.write_text('{"inputs": ' + nest(100_000) + "}")
    anim = tmp_path / "squawk.json"
    anim.write_text(json.dumps({"metadata": {"milliseconds_per_frame": 20}, "tracks": []}))
    with pytest.raises(ConfigError) as err:
        load_animation(anim, creature)
    assert err.value.problems == [
        f"{anim}: cannot read the creature's inputs: {ref}: {TOO_DEEP} (a creature file needs "
        "a handful); not parsed"]  # fmt: skip


def test_a_deep_theme_file_names_itself(tmp_path: Path) -> None:
    path = tmp_path / "deep.yaml"
    path.write_text(f"name: deep\nvariables: {nest(100_000)}\n")
    with pytest.raises(ValueError, match=rf"^not a theme: {path}: line 2: {TOO_DEEP}"):
        load_theme_file(path)


def test_a_deep_settings_file_is_a_damaged_one(tmp_path: Path) -> None:
    (tmp_path / "settings.json").write_text('{"theme": ' + nest(100_000) + "}")
    settings = Settings(tmp_path)  # once RecursionError, before the console started
    assert settings.theme is None
    settings.save_theme("creature-light")
    assert json.loads((tmp_path / "settings.json").read_text()) == {"theme": "creature-light"}


# ----------------------------------------------------------------- item 2: creature server imports

BEAKY = {"name": "Beaky", "id": "c1", "motors": [
    {"type": "servo", "id": "beak", "name": "Beak", "output_module": "A", "output_header": 0,
     "min_pulse_us": 1000, "max_pulse_us": 2000, "smoothing_value": 0.1, "inverted": False,
     "default_position": "min"}],
    "inputs": [{"name": "beak", "slot": 1, "width": 1}]}  # fmt: skip
TRACK = {"creature_id": "c1", "frames": ["AAk=", "/wk="]}  # beak 0, then 255
META = {"milliseconds_per_frame": 20}


def import_problems(tmp_path: Path, animation: object, inputs: object = None) -> list[str]:
    ref = tmp_path / "beaky.json"
    ref.write_text(json.dumps({**BEAKY, "inputs": BEAKY["inputs"] if inputs is None else inputs}))
    path = tmp_path / "squawk.json"
    path.write_text(json.dumps(animation))
    with pytest.raises(ConfigError) as err:
        load_animation(path, load_creature(ref))
    return err.value.problems


@pytest.mark.parametrize(
    ("animation", "inputs", "problem"),
    [
        ({"metadata": META, "tracks": 5}, None, "tracks must be a list of {creature_id, frames}, "
         "not 5"),
        ({"metadata": META, "tracks": "abc"}, None, "tracks must be a list of {creature_id, "
         "frames}, not 'abc'"),
        ({"metadata": META, "tracks": {"frames": []}}, None, "tracks must be a list of "
         "{creature_id, frames}, not a mapping"),
        ({"metadata": META, "tracks": [TRACK]}, [1, 2, 3], "{ref}: inputs[0] must be a mapping "
         'such as {"name": "jaw", "slot": 1, "width": 1}, not 1'),
        ({"metadata": META, "tracks": [TRACK]}, [{"name": "beak", "slot": 1}, "x"], "{ref}: "
         'inputs[1] must be a mapping such as {"name": "jaw", "slot": 1, "width": 1}, not '
         "'x'"),
        ({"metadata": META, "tracks": [TRACK]}, [{"name": ["beak"], "slot": 1}], "no input maps "
         "onto a motor by name (['beak']): the creature type's own code mixes them into motors"),
        ({"metadata": META, "tracks": [TRACK]}, [{"name": "beak", "slot": True}], "no input maps "
         "onto a motor by name (beak): the creature type's own code mixes them into motors"),
        ({"metadata": META, "tracks": [TRACK]}, [{"name": "beak", "slot": 1}, {"name": "beak",
         "slot": 2}], "{ref}: inputs[1]: 'beak' is also inputs[0]"),
    ],
    ids=["tracks-int", "tracks-text", "tracks-mapping", "inputs-ints", "an-input-text",
         "input-name-list", "slot-true", "one-motor-twice"],
)  # fmt: skip
def test_a_malformed_creature_server_import_is_one_line_naming_the_file(
    tmp_path: Path, animation: object, inputs: object, problem: str
) -> None:
    # tracks 5 was TypeError: 'int' object is not iterable; inputs [1, 2, 3] AttributeError.
    found = import_problems(tmp_path, animation, inputs)
    ref = tmp_path / "beaky.json"
    assert found == [f"{tmp_path / 'squawk.json'}: " + problem.replace("{ref}", str(ref))]


JSON = st.recursive(
    st.none() | st.booleans() | st.integers(-300, 300) | st.floats(allow_nan=False)
    | st.text(max_size=6) | st.sampled_from(["AAk=", "/wk=", "beak", "c1", "!!"]),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(
        st.sampled_from(["name", "slot", "width", "creature_id", "frames", "title", "x"]),
        inner, max_size=4),
    max_leaves=12,
)  # fmt: skip
# Each part is the good one, any JSON, or a near miss: a fault anywhere with the rest good.
FRAMES = st.just(TRACK["frames"]) | JSON | st.lists(st.sampled_from(["AAk=", "", "!!"]) | JSON)
TRACKS = (
    st.just([TRACK])
    | JSON
    | st.lists(
        JSON | st.fixed_dictionaries({"creature_id": st.just("c1") | JSON, "frames": FRAMES}),
        max_size=3,
    )
)
ANIMATIONS = JSON | st.fixed_dictionaries(
    {
        "metadata": st.just(META)
        | JSON
        | st.fixed_dictionaries(
            {"milliseconds_per_frame": st.just(20) | JSON}, optional={"title": JSON}
        )
    },
    optional={"tracks": TRACKS},
)
INPUT = st.fixed_dictionaries(
    {"name": st.just("beak") | JSON, "slot": st.just(1) | JSON},
    optional={"width": st.just(1) | JSON},
)
INPUTS = st.just(BEAKY["inputs"]) | JSON | st.lists(st.just(BEAKY["inputs"][0]) | JSON | INPUT,
                                                    max_size=4)  # fmt: skip


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(animation=ANIMATIONS, inputs=INPUTS)
def test_no_creature_server_import_is_ever_a_traceback(animation: object, inputs: object) -> None:
    with tempfile.TemporaryDirectory() as folder:
        ref, path = Path(folder) / "beaky.json", Path(folder) / "squawk.json"
        ref.write_text(json.dumps({**BEAKY, "inputs": inputs}))
        path.write_text(json.dumps(animation))
        creature = load_creature(ref)
        try:
            anim = load_animation(path, creature)
        except ConfigError as err:
            assert len(err.problems) == 1 and err.problems[0].startswith(f"{path}: "), err
        else:
            assert [t.motor for t in anim.tracks] == ["beak"]
            assert all(1000 <= v <= 2000 for t in anim.tracks for _, v in t.keys)


# ----------------------------------------------------------------- item 3: keys bound twice


CONSOLE_OWN = "one of the console's own keys (space is ESTOP, 1-9 the first nine poses)"
NOT_A_KEY = (
    "is not a key: name keys as Textual does (j, full_stop, ctrl+x, f5), several split by commas"
)


@pytest.mark.parametrize(
    ("keys", "problem"),
    [
        ('"l,j": {motor: jaw, rate: 99%}\n    j: estop', "j: j is also bound by controls.keys.l,j"),
        ('j: estop\n    "l,j": {motor: jaw}', "l,j: j is also bound by controls.keys.j"),
        ('"l, j": stop\n    " j": estop', " j: j is also bound by controls.keys.l, j"),
        ('"full_stop,.": stop', "full_stop,.: full_stop is also bound by this binding"),
        ('"j,space": estop', f"j,space: space is {CONSOLE_OWN}"),
        ('" space": {motor: jaw}', f" space: space is {CONSOLE_OWN}"),
        ('"ctrl+e,j": stop', f"ctrl+e,j: ctrl+e is {CONSOLE_OWN}"),
        ('"ctrl+i": stop', f"ctrl+i: is tab to Textual, {CONSOLE_OWN}"),
        ('"?": stop', f"?: question_mark is {CONSOLE_OWN}"),
        ("up: {motor: jaw}", f"up: is {CONSOLE_OWN}"),
        ('"5,k": stop', f"5,k: 5 is {CONSOLE_OWN}"),
        ('"j,": stop', f"j,: an empty key name {NOT_A_KEY}"),
        ("\"ctrl+'\": stop", f"ctrl+': \"ctrl+'\" {NOT_A_KEY}"),
    ],
    ids=["motor-then-estop", "estop-then-motor", "spaced", "twice-in-one", "j-space",
         "leading-space", "ctrl-e", "alias-of-tab", "a-character", "a-slider-key", "a-pose-key",
         "empty", "not-a-key"],
)  # fmt: skip
def test_a_key_bound_twice_or_to_the_console_is_refused_by_check(
    tmp_path: Path, keys: str, problem: str, capsys: pytest.CaptureFixture[str]
) -> None:
    # `"l,j": motor` then `j: estop` passed --check, and j then moved the jaw, no ESTOP:
    # Textual splits a binding on commas and runs the first bound; the check read the name.
    path = tmp_path / "keys.yaml"
    path.write_text(CREATURE + f"controls:\n  keys:\n    {keys}\n")
    assert cli.main(["--check", "--config", str(path)]) == 1
    assert one_line(capsys).splitlines() == [
        f"{path}: controls.keys.{problem}", f"{path}: 1 problem, not loaded"]  # fmt: skip


def test_keys_split_and_spelled_as_textual_reads_them_are_bound_once(tmp_path: Path) -> None:
    path = tmp_path / "keys.yaml"
    path.write_text(CREATURE + 'controls:\n  keys:\n    "l, h": {motor: jaw}\n    ".": stop\n')
    keys = load_creature(path).workshop.keys
    assert [(k.key, k.motor, k.action) for k in keys] == [
        ("l,h", "jaw", None), ("full_stop", None, "stop")]  # fmt: skip


def test_key_names_read_a_binding_as_textual_does() -> None:
    import textual.keys
    from textual.binding import Binding

    names = [*map(chr, range(33, 127)), "l, j", " space", "ctrl+e,j", "é", "tab,ctrl+i"]
    for name in (n for n in names if n != ","):
        assert key_names(name) == [b.key for b in Binding.make_bindings([Binding(name, "x")])]
    aliases = {a: key for key, names in textual.keys.KEY_ALIASES.items() for a in names}
    assert aliases == KEY_ALIASES


def console_bindings() -> dict[str, set[str]]:
    """Every key a class of ui/ binds (the app, each screen and widget, with what they take
    from Textual), by the classes that bind it; but a replay's, which binds no control key."""
    import importlib
    import inspect
    import pkgutil

    from textual.dom import DOMNode

    import creature_tui.ui

    found: dict[str, set[str]] = {}
    for info in pkgutil.walk_packages(creature_tui.ui.__path__, "creature_tui.ui."):
        module = importlib.import_module(info.name)  # ui/ and any package in it (screens/)
        for cls in vars(module).values():
            if not (inspect.isclass(cls) and issubclass(cls, DOMNode)):
                continue
            if cls.__module__ != module.__name__ or "Replay" in cls.__name__:
                continue
            for key, bindings in cls._merge_bindings().key_to_bindings.items():
                if any(not b.action.startswith("replay") for b in bindings):
                    found.setdefault(key, set()).add(cls.__qualname__)
    return found


def test_every_key_the_console_binds_is_one_a_creature_cannot_take() -> None:
    found = console_bindings()
    assert {"space", "ctrl+e", "a", "1", "ctrl+l", "y", "left", "q", "tab"} <= set(found)
    assert "left_square_bracket" not in found, "a replay's keys are its own"
    loose = {key: sorted(classes) for key, classes in found.items() if key not in RESERVED_KEYS}
    assert loose == {}, "add these to config/_controls.py RESERVED_KEYS (and docs/workshop.md)"


@pytest.mark.parametrize("press", ["space", "ctrl+e", "j"])
async def test_estop_wins_over_any_control_binding_in_the_console(
    tmp_path: Path, press: str
) -> None:
    # A creature file's controls, plus motor keys on space and ctrl+e put past the check (as
    # a file of another program could): whatever is bound, ESTOP's keys send ESTOP.
    path = tmp_path / "keys.yaml"
    path.write_text(CREATURE + 'controls:\n  keys:\n    "l,h": {motor: jaw, rate: 100%}\n'
                    "    j: estop\n")  # fmt: skip
    creature = load_creature(path)
    hostile = tuple(KeyControl(k, motor="jaw", rate=1.0) for k in ("space", "ctrl+e"))
    workshop = dataclasses.replace(creature.workshop, keys=creature.workshop.keys + hostile)
    creature = dataclasses.replace(creature, workshop=workshop)
    session = sim_session(creature)
    app = make_app(session, tmp_path, clock=time.monotonic)
    async with running(session, app, (120, 40)) as pilot:
        await until(pilot, lambda: app.session.telemetry.snapshot("A").state == "READY")
        await pilot.press("a")
        await until(pilot, lambda: session.armed)
        await pilot.press("l")  # the control keys work: the jaw moves up from its centre
        await until(pilot, lambda: session.target("A", "0") > 1500)
        await pilot.press(press)
        await until(pilot, lambda: app.session.telemetry.snapshot("A").state == "ESTOP")
        assert not session.armed and app.view.estopped


# ----------------------------------------------------------------- the smaller ones


def play(tmp_path: Path, target: str, *more: str) -> tuple[int, str]:
    """`creature-tui --headless --play TARGET` as a program (a FIFO must not hang it)."""
    creature = tmp_path / "c.yaml"
    creature.write_text(CREATURE)
    cmd = [sys.executable, "-m", "creature_tui.cli", "--config", str(creature), "--headless",
           "--duration", "0", "--play", target, *more, "sim://"]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert "Traceback" not in done.stderr, done.stderr
    return done.returncode, done.stderr


def test_play_says_a_directory_is_one(tmp_path: Path) -> None:
    folder = tmp_path / "nod.anim.yaml"
    folder.mkdir()
    assert play(tmp_path, str(folder)) == (
        1,
        f"creature-tui: {folder}: is a directory, not an animation file; not read\n",
    )


def test_play_says_a_fifo_is_one_and_never_waits_for_a_writer(tmp_path: Path) -> None:
    fifo = tmp_path / "nod.anim.yaml"
    os.mkfifo(fifo)  # opened for reading, it would wait for a writer for ever
    assert play(tmp_path, str(fifo)) == (
        1,
        f"creature-tui: {fifo}: is a FIFO, not an animation file; not read\n",
    )


def test_a_fifo_beside_the_creature_is_said_by_check_not_waited_on(tmp_path: Path) -> None:
    creature = tmp_path / "c.yaml"
    creature.write_text(CREATURE)
    os.mkfifo(tmp_path / "c.nod.anim.yaml")
    cmd = [sys.executable, "-m", "creature_tui.cli", "--check", "--config", str(creature)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=60, cwd=tmp_path)
    anim = tmp_path / "c.nod.anim.yaml"
    assert done.returncode == 1
    assert done.stderr.splitlines() == [
        f"{anim}: is a FIFO, not an animation file; not read",
        f"{creature}: 1 problem with its animations: the creature loads without those",
    ]


@pytest.mark.parametrize("loop", [[], ["--loop"]], ids=["once", "looped"])
def test_an_animation_shorter_than_a_frame_is_refused(tmp_path: Path, loop: list[str]) -> None:
    # Looped, 1e-300 s ended every frame: about 50 'looped' events a second.
    path = tmp_path / "tiny.anim.yaml"
    path.write_text("loop: true\nkeyframes:\n  - {t: 0, jaw: min}\n  - {t: 1.0e-300, jaw: max}\n")
    assert play(tmp_path, str(path), *loop) == (
        1, f"creature-tui: {path}: lasts 1e-300 s, less than one frame (0.02 s): an animation "
        "is one keyframe, or lasts a frame or more\n")  # fmt: skip


def test_one_keyframe_and_one_frame_are_still_animations(tmp_path: Path) -> None:
    creature = load_creature(write_creature(tmp_path))
    for name, last in (("pose", ""), ("frame", "  - {t: 0.02, jaw: max}\n")):
        path = tmp_path / f"{name}.anim.yaml"
        path.write_text("keyframes:\n  - {t: 0, jaw: min}\n" + last)
        assert load_animation(path, creature).duration in (0.0, 0.02)


def write_creature(tmp_path: Path, extra: str = "") -> Path:
    path = tmp_path / "c.yaml"
    path.write_text(CREATURE + extra)
    return path


@pytest.mark.parametrize("value", ["1500.0", "1.5e+3", "1500.5"])
def test_a_pose_or_keyframe_value_is_a_whole_number_as_a_motors_fields_are(
    tmp_path: Path, value: str, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_creature(tmp_path, f"poses:\n  open: {{jaw: {value}}}\n")
    assert cli.main(["--check", "--config", str(path)]) == 1
    shown = str(float(value))
    assert one_line(capsys).splitlines() == [
        f"{path}: poses.open: jaw: {shown} must be a whole number of µs",
        f"{path}: 1 problem, not loaded"]  # fmt: skip
    anim = tmp_path / "c.nod.anim.yaml"
    anim.write_text(f"keyframes:\n  - {{t: 0, jaw: {value}}}\n")
    path.write_text(CREATURE)
    assert cli.main(["--check", "--config", str(path)]) == 1
    assert one_line(capsys).splitlines()[0] == (
        f"{anim}: keyframes[0]: jaw: {shown} must be a whole number of µs")  # fmt: skip
    path.write_text(CREATURE.replace("min: 1100", f"min: {value}"))
    anim.unlink()
    assert cli.main(["--check", "--config", str(path)]) == 1
    assert one_line(capsys).splitlines()[0] == (
        f"{path}: motor 'jaw': min must be a whole number, not {shown}")  # fmt: skip
