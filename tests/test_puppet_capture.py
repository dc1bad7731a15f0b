"""Capture saved safely: a full disk leaves nothing, a long take fits what the loader reads,
and ESTOP by key goes out while a big take is being saved."""

from __future__ import annotations

import io
import json
import math
import random
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from takes import take
from test_ui_support import make_app, running, said, sim_session, until
from textual import events

from creature_tui.check import run_check
from creature_tui.config import demo_creature_path, load_creature
from creature_tui.config.load import MAX_FILE_BYTES
from creature_tui.motion.files import MAX_SECONDS, read_animations
from creature_tui.puppet.capture import DEFAULT_TOLERANCE, save_take, simplify

SIZE = (120, 40)


def demo_copy(folder: Path) -> Any:
    """The demo creature and its two animation files, copied into `folder`."""
    demo = demo_creature_path()
    for path in demo.parent.glob(f"{demo.stem}*"):
        shutil.copy(path, folder)
    return load_creature(folder / demo.name)


# A take written where the write fails for real, then what the folder holds and --check.
SAVE_ON_A_FULL_DISK = """
import json, resource, signal, sys
from pathlib import Path
sys.path.insert(0, sys.argv[3])
from takes import take
from creature_tui.config import load_creature
from creature_tui.check import run_check
from creature_tui.puppet.capture import save_take
import io

folder, how = Path(sys.argv[1]), sys.argv[2]
creature = load_creature(folder / "demo-creature.yaml")
samples = take(creature, 30.0, noise=0.05)  # ~180 kB as keyframes
if how == "fsize":  # no file may grow past 8 kB: writes past it fail with EFBIG
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (8192, 8192))
try:
    save_take(samples, creature, "Big")
    error = None
except OSError as err:
    error = err.strerror
out, err = io.StringIO(), io.StringIO()
code = run_check(str(folder / "demo-creature.yaml"), out, err)
print(json.dumps({"error": error, "files": sorted(p.name for p in folder.iterdir()),
                  "check": code, "check_err": err.getvalue()}))
"""


def _full_disk_run(folder: Path, how: str) -> dict[str, Any]:
    script = [sys.executable, "-c", SAVE_ON_A_FULL_DISK, str(folder), how,
              str(Path(__file__).parent)]  # fmt: skip
    if how == "tmpfs":  # a private mount namespace: a 48 kB tmpfs over the folder
        mount = f"mount -t tmpfs -o size=48k tmpfs {folder} && cp {folder}.src/* {folder}/ && "
        script = ["unshare", "-m", "sh", "-c", mount + " ".join(f"'{a}'" for a in script)]
    done = subprocess.run(script, capture_output=True, text=True, timeout=60)
    if how == "tmpfs" and done.returncode != 0 and "mount" in done.stderr:
        pytest.skip(f"cannot mount a tmpfs here ({done.stderr.strip()}); RLIMIT_FSIZE covers it")
    assert done.returncode == 0, done.stderr
    result: dict[str, Any] = json.loads(done.stdout.splitlines()[-1])
    return result


@pytest.mark.parametrize("how", ["fsize", "tmpfs"])
def test_a_capture_on_a_full_disk_leaves_no_file_and_the_creature_still_loads(
    tmp_path: Path, how: str
) -> None:
    folder = tmp_path / "creature"
    source = tmp_path / "creature.src"
    source.mkdir()
    demo_copy(source)
    if how == "fsize":
        shutil.copytree(source, folder)
    else:
        folder.mkdir()
    result = _full_disk_run(folder, how)
    assert result["error"] in ("File too large", "No space left on device")
    before = sorted(p.name for p in source.iterdir())
    assert result["files"] == before, "no partial capture, no temporary file left"
    assert (result["check"], result["check_err"]) == (0, "")


def test_a_40_minute_take_is_simplified_until_it_fits_and_every_file_loads(
    tmp_path: Path,
) -> None:
    creature = demo_copy(tmp_path)
    # Every motor moving, with noise past the tolerance: at 1 % of travel it is ~1.4 MB.
    saved = save_take(take(creature, 40 * 60, every=0.2, noise=0.03), creature, "Long take")
    assert saved is not None and saved.path.stat().st_size <= MAX_FILE_BYTES
    assert saved.tolerance > DEFAULT_TOLERANCE and "simplified to" in saved.describe()
    read = read_animations(creature)
    assert read.problems == []
    assert sorted(a.name for a in read.found) == ["Long take", "Look around", "Nod"]
    loaded = next(a for a in read.found if a.name == "Long take")
    assert loaded.duration == pytest.approx(40 * 60, abs=0.1)


def test_a_take_longer_than_an_hour_keeps_the_first_hour(tmp_path: Path) -> None:
    creature = demo_copy(tmp_path)
    saved = save_take(take(creature, MAX_SECONDS + 120, every=2.0), creature, "Marathon")
    assert saved is not None and saved.cut == pytest.approx(120)
    assert "the first 60 min kept" in saved.describe()
    assert saved.animation.duration <= MAX_SECONDS
    out, err = io.StringIO(), io.StringIO()
    assert run_check(str(creature.source), out, err) == 0, err.getvalue()


def test_simplify_stays_within_the_tolerance_of_every_key() -> None:
    rnd = random.Random(3)
    keys = [(i * 0.02, 1500 + 300 * math.sin(i / 40) + rnd.uniform(-5, 5)) for i in range(5000)]
    kept = simplify(keys, 8.0)
    assert kept[0] == keys[0] and kept[-1] == keys[-1] and len(kept) < len(keys) / 5
    j = 0
    for t, v in keys:  # each key against the kept line around it
        while kept[j + 1][0] < t:
            j += 1
        (t0, v0), (t1, v1) = kept[j], kept[j + 1]
        assert abs(v0 + (v1 - v0) * (t - t0) / (t1 - t0) - v) <= 8.0 + 1e-9


async def test_estop_by_key_goes_out_while_a_big_capture_is_being_saved(
    tmp_path: Path,
) -> None:
    creature = demo_copy(tmp_path)
    session = sim_session(creature)
    app = make_app(session, tmp_path, clock=time.monotonic)
    async with running(session, app, SIZE) as pilot:
        await until(pilot, lambda: session.telemetry.snapshot("A").state == "READY", timeout=10)
        await pilot.press("a")
        await until(pilot, lambda: session.armed)
        await pilot.press("m")  # capturing
        await until(pilot, lambda: any(m.startswith("capturing") for m in said(app)))
        bench = app.workbench
        assert bench is not None
        for t, targets in take(creature, 5 * 60, noise=0.01):  # five busy minutes
            bench.capture.record(t, targets)
        send_key(app, "m", "m")  # stop: the save starts
        await until(pilot, lambda: not bench.capture.active)
        send_key(app, "space", " ")  # ESTOP at once
        await until(pilot, lambda: peer_estopped(app), timeout=5)
        saving = [w for w in app.workers if w.group == "capture" and not w.is_finished]
        assert saving, "the ESTOP went out after the save, not while it ran"
        assert not list(tmp_path.glob("demo-creature.capture-*.anim.yaml"))
        await until(pilot, lambda: any(m.startswith("captured Capture ") for m in said(app)),
                    timeout=60)  # fmt: skip
        assert list(tmp_path.glob("demo-creature.capture-*.anim.yaml"))


def send_key(app: Any, key: str, char: str) -> None:
    """A key as the terminal sends it, without pilot.press's wait for the app to go idle
    (a busy worker thread keeps it from idling for a second)."""
    event = events.Key(key, char)
    event.set_sender(app)
    app.post_message(event)


def peer_estopped(app: Any) -> bool:
    """Whether module A is halted by an ESTOP (the engine sent it)."""
    return bool(app.session.telemetry.snapshot("A").state == "ESTOP")
