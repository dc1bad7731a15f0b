"""`--check` validates poses, animation files and controls, and lists them."""

from __future__ import annotations

import io
from pathlib import Path

from creature_tui.check import run_check
from creature_tui.config import demo_creature_path


def check(path: Path | str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = run_check(str(path), out, err)
    return code, out.getvalue(), err.getvalue()


def test_the_demo_lists_its_poses_animations_and_controls() -> None:
    code, out, err = check(demo_creature_path())
    assert (code, err) == (0, "")
    assert "poses (ramp 0.5 s): rest, mouth_open, look_left, look_right, wings_up, sleepy" in out
    assert "animation Nod: 2.4 s, smooth; jaw, neck_tilt" in out
    assert "animation Look around: 5 s, linear, loops" in out
    assert "keys: j, l, i, k, o, n, h, full_stop" in out and "gamepad: ABS_X" in out


def test_a_bad_animation_file_fails_the_check(tmp_path: Path) -> None:
    (tmp_path / "t.wave.anim.yaml").write_text("keyframes:\n  - {t: 0, jaw: 5000}\n")
    creature = tmp_path / "t.yaml"
    creature.write_text("name: T\nmotors:\n  - {id: jaw, pin: 0, min: 1000, max: 2000}\n"
                        "poses: {open: {jaw: max}}\n")  # fmt: skip
    (tmp_path / "t.nod.anim.yaml").write_text("keyframes:\n  - {t: 0, jaw: 1500}\n")
    code, out, err = check(creature)
    assert code == 1
    assert "poses (ramp 0.5 s): open" in out and "animation nod: 0 s" in out, "the rest load"
    assert "wave" not in out and "OK" not in out
    assert err.splitlines() == [
        f"{tmp_path}/t.wave.anim.yaml: keyframes[0]: jaw: 5000 is outside jaw's range 1000-2000",
        f"{creature}: 1 problem with its animations: the creature loads without those",
    ]
