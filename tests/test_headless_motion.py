"""Headless --pose and --play as real programs against the simulator."""

from __future__ import annotations

import json
import shutil
import signal
from pathlib import Path
from typing import Any

import pytest
from test_headless import Program, sim  # noqa: F401  (the `sim` fixture)

from creature_tui.config import demo_creature_path

QUICK_NOD = "tests/creatures/quick-nod.anim.yaml"  # 0.6 s
# The demo's board, without the firmware's 1 s before its first INIT (tests/test_sim_firmware.py
# holds that rule): these tests are about the motion.
FAST_DEMO = ("--demo", "sim://?board-version=4&seed=1&init-delay=0.05")


def events(text: str) -> list[dict[str, Any]]:
    return [json.loads(line) for line in text.splitlines() if line.strip()]


def test_play_once_ends_the_run_when_the_animation_ends() -> None:
    prog = Program("creature-tui", "--headless", *FAST_DEMO, "--play", QUICK_NOD)
    code, out, err = prog.finish(timeout=30)
    assert (code, err) == (0, "")
    motion = [e for e in events(out) if e["event"] == "motion"]
    assert next(e["state"] for e in motion) == "playing" and motion[-1]["state"] == "finished"
    assert motion[-1]["name"] == "Quick nod" and motion[-1]["duration"] == 0.6
    armed = next(e for e in events(out) if e["event"] == "armed")
    assert armed["t"] <= motion[0]["t"], "it plays once armed, not before"


def test_play_by_name_with_loop_runs_until_a_signal(sim: str, tmp_path: Path) -> None:  # noqa: F811
    # The demo creature with Quick nod beside it, named as its own: a loop in 0.6 s, not 2.4.
    for path in demo_creature_path().parent.glob("demo-creature.*"):
        shutil.copy(path, tmp_path)
    shutil.copy(QUICK_NOD, tmp_path / "demo-creature.quick.anim.yaml")
    creature = str(tmp_path / "demo-creature.yaml")
    prog = Program("creature-tui", "--headless", sim, "--config", creature, "--play", "Quick nod",
                   "--loop")  # fmt: skip
    prog.read_until(lambda line: '"state":"looped"' in line, timeout=20)
    prog.proc.send_signal(signal.SIGTERM)
    code, _, err = prog.finish()
    assert (code, err) == (0, "")


def test_an_empty_capture_beside_the_creature_stops_nothing_else(
    sim: str,  # noqa: F811
    tmp_path: Path,
) -> None:
    # What a full disk left before captures were written whole: an empty animation file.
    for path in demo_creature_path().parent.glob("demo-creature.*"):
        shutil.copy(path, tmp_path)
    shutil.copy(QUICK_NOD, tmp_path / "demo-creature.quick.anim.yaml")
    empty = tmp_path / "demo-creature.capture-20261224-235959.anim.yaml"
    empty.write_text("")
    creature = str(tmp_path / "demo-creature.yaml")
    code, out, err = Program("creature-tui", "--check", "--config", creature).finish(timeout=20)
    assert code == 1 and "animation Quick nod: 0.6 s" in out and "animation Nod" in out
    assert err.splitlines() == [
        f"{empty}: an animation file is a mapping with keyframes",
        f"{creature}: 1 problem with its animations: the creature loads without those",
    ]
    prog = Program("creature-tui", "--headless", sim, "--config", creature, "--play", "Quick nod")
    code, out, err = prog.finish(timeout=30)
    assert (
        code == 0
        and err
        == f"creature-tui: animation left out: {empty}: an animation "
        "file is a mapping with keyframes\n"
    )
    assert [e["state"] for e in events(out) if e["event"] == "motion"][-1] == "finished"


def test_pose_goes_there_and_holds() -> None:
    prog = Program("creature-tui", "--headless", *FAST_DEMO, "--pose", "mouth_open",
                   "--raw-lines")  # fmt: skip
    # Until the pose has finished and the frames have smoothed their way to it, however
    # long a busy host takes to get there (a --duration of 1.5 s ended some runs too soon).
    prog.read_until(lambda line: '"event":"motion"' in line and '"state":"finished"' in line,
                    timeout=30)  # fmt: skip
    prog.read_until(lambda line: "POS" in line and r"\t0 1900\t" in line, timeout=30)
    prog.proc.send_signal(signal.SIGTERM)
    code, rest, err = prog.finish(timeout=30)
    assert (code, err) == (0, "")
    found = events("\n".join([*prog.lines, rest]))
    finished = [e for e in found if e["event"] == "motion" and e["state"] == "finished"]
    assert finished and finished[0]["targets"] == [["A", "0", 1900]]
    last_pos = [e["raw"] for e in found if e["event"] == "line" and "POS" in e["raw"]][-1]
    assert "\t0 1900" in last_pos or " 0 1900" in last_pos.replace("\t", " "), last_pos


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--pose", "nope"], "--pose 'nope': no such pose (poses: rest, mouth_open"),
        (["--play", "nope"], "--play 'nope': no such file or animation (animations:"),
        (["--play", "tests/creatures/bad-syntax.yaml"], "bad-syntax.yaml"),
        (["--pose", "rest", "--disarmed"], "not with --disarmed"),
        (["--loop"], "--loop needs --play FILE"),
    ],
)
def test_bad_motion_flags_are_one_line(args: list[str], words: str) -> None:
    prog = Program("creature-tui", "--headless", "--demo", "--duration", "5", *args)
    code, _, err = prog.finish(timeout=20)
    assert code == 1 and err.count("\n") == 1 and words in err and "Traceback" not in err, err


def test_a_looped_animation_says_where_it_is_within_the_animation() -> None:
    # Nod is 2.4 s: stopped past its end, it said "stopped at 2.6 of 2.4 s", the time since
    # its start ("stopped at 9.0 of 2.4 s" after a few loops).
    prog = Program("creature-tui", "--headless", *FAST_DEMO, "--play", "Nod", "--loop")
    prog.read_until(lambda line: '"state":"looped"' in line, timeout=30)
    prog.proc.send_signal(signal.SIGTERM)
    code, rest, err = prog.finish()
    assert (code, err) == (0, "")
    out = "\n".join([*prog.lines, rest])
    motion = [e for e in events(out) if e["event"] == "motion" and e["name"] == "Nod"]
    for e in motion:
        assert 0.0 <= e["at"] <= e["duration"] == 2.4, e
        assert f"at {e['at']:.1f} of 2.4 s" in e["text"], e
    looped, stopped = motion[-2:]
    assert (looped["state"], looped["loops"], stopped["state"]) == ("looped", 1, "stopped")
    assert stopped["loops"] == 1 and "after 1 loop (" in stopped["text"], stopped
