"""A recording knows its creature: motor-named CSV columns with targets, replay without --config."""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path
from typing import Any

import pytest

from creature_tui import cli
from creature_tui.config import demo_creature_path, load_creature
from creature_tui.protocol import Pos, encode
from creature_tui.record import Recorder, RecordingControl, ReplaySession, export_csv
from creature_tui.record.control import default_path
from creature_tui.session import Direction, LineIO

pytestmark = pytest.mark.usefixtures("no_leaks")
T0 = 50.0
DEMO = load_creature(demo_creature_path())  # jaw on A/0 ... neck_pan on A/D1
MSENSE = b"MSENSE\tM0 1150 5.0 0.10 0.50\tM4 700 5.0 0.20 1.00"
DSENSE = b"DSENSE\tD1 98.6 -120 7400 2048 1"
BSENSE = b"BSENSE\tTEMP 85.25\tVBUS 5.01 0.125 0.627\tMP_IN 12.0 1.5 18.0"


def pos(*positions: tuple[str, int]) -> bytes:
    return encode(Pos(positions)).rstrip(b"\n")


def recording(path: Path, lines: list[tuple[float, Direction, bytes]]) -> Path:
    with Recorder(path, creature_name=DEMO.name, ports={"A": "x"}, clock=lambda: T0,
                  creature=DEMO) as rec:  # fmt: skip
        for t, d, raw in lines:
            rec.on_event(LineIO("A", T0 + t, d, raw))
    return path


IN, OUT = Direction.IN, Direction.OUT
LINES = [
    (0.10, OUT, pos(("0", 1100), ("D1", 2048))),
    (0.20, IN, MSENSE),  # one read: MSENSE and DSENSE share a timestamp
    (0.20, IN, DSENSE),
    (0.30, OUT, pos(("0", 1300), ("D1", 2100))),
    (0.40, IN, BSENSE),
]


def test_csv_is_one_row_per_timestamp_named_by_motor_with_targets(tmp_path: Path) -> None:
    out = tmp_path / "r.csv"
    assert export_csv(recording(tmp_path / "r.jsonl", LINES), out) == 2  # was 3 rows
    with out.open(newline="") as f:
        rows = list(csv.DictReader(f))
    header = list(rows[0])
    assert header[:2] == ["t", "utc"]
    assert header[2:9] == ["A.temp", "A.VBUS.V", "A.VBUS.A", "A.VBUS.W", "A.MP_IN.V",
                           "A.MP_IN.A", "A.MP_IN.W"]  # fmt: skip
    assert header[9:] == ["jaw.target", "jaw.pos", "jaw.W", "neck_pan.target",
                          "neck_pan.online", "neck_pan.temp", "neck_pan.load", "neck_pan.mV",
                          "neck_pan.pos", "A.M4.pos", "A.M4.W"]  # fmt: skip
    first, second = rows
    assert (first["t"], first["jaw.target"], first["jaw.pos"]) == ("0.200000", "1100", "1150")
    assert (first["neck_pan.target"], first["neck_pan.load"]) == ("2048", "-120")
    assert first["A.temp"] == ""
    assert (second["t"], second["A.temp"]) == ("0.400000", "85.25")
    assert (second["jaw.target"], second["neck_pan.target"]) == ("1300", "2100")
    assert second["jaw.pos"] == "1150"  # carried forward
    motors = list(csv.DictReader((tmp_path / "r.motors.csv").open(newline="")))
    assert motors[0] == {"id": "jaw", "name": "Jaw", "module": "A", "pin": "0", "type": "servo",
                         "min": "1100", "max": "1900", "unit": "µs"}  # fmt: skip
    assert [m["pin"] for m in motors if m["id"] == "neck_pan"] == ["D1"]


def test_the_cli_export_says_where_the_motor_table_went(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "r.csv"
    assert (
        cli.main(["--export", str(recording(tmp_path / "r.jsonl", LINES)), "--csv", str(out)]) == 0
    )
    assert capsys.readouterr().err == f"{out}: 2 rows; motors in {tmp_path / 'r.motors.csv'}\n"


def test_replay_without_config_takes_the_creature_from_the_header(tmp_path: Path) -> None:
    path = recording(tmp_path / "r.jsonl", LINES)
    replay = ReplaySession(path, speed=0)
    assert replay.creature is not None and replay.creature.name == DEMO.name
    assert [m.id for m in replay.creature.motors] == [m.id for m in DEMO.motors]
    assert replay.creature.motors == DEMO.motors


def test_replay_exposes_the_commanded_positions_as_they_play(tmp_path: Path) -> None:
    replay = ReplaySession(recording(tmp_path / "r.jsonl", LINES), speed=0)
    jaw = DEMO.motor_by_id("jaw")
    assert replay.target("A", "0") == jaw.default_value  # before any POS
    replay.pause()  # paused, each seek plays up to its position and holds there
    replay.seek(0.15)
    replay.start()
    try:
        _wait(lambda: replay.commanded.snapshot() == {("A", "0"): 1100, ("A", "D1"): 2048})
        assert replay.target("A", "0") == 1100
        replay.seek(0.35)
        _wait(lambda: replay.target("A", "D1") == 2100)
        replay.seek(0.0)  # back: nothing commanded yet at the start
        _wait(lambda: replay.commanded.snapshot() == {})
    finally:
        replay.stop()


def _wait(ok: Any) -> None:
    import time

    end = time.monotonic() + 5
    while not ok():
        assert time.monotonic() < end, "timed out"
        time.sleep(0.01)


def test_config_demo_names_the_bundled_creature() -> None:
    args = cli._parser().parse_args(["--replay", "x.jsonl", "--config", "demo"])
    assert cli._load_creature(args) == DEMO


def test_an_old_header_without_motors_replays_without_a_creature(tmp_path: Path) -> None:
    path = recording(tmp_path / "r.jsonl", LINES)
    rows = path.read_text().splitlines()
    head = json.loads(rows[0])
    del head["motors"]
    path.write_text("\n".join([json.dumps(head), *rows[1:]]) + "\n")
    assert ReplaySession(path, speed=0).creature is None


# ----------------------------------------------------------------- the recording's file name


def test_the_default_file_name_has_no_space(tmp_path: Path) -> None:
    path = default_path(tmp_path, "Demo Dragon")  # was "Demo Dragon-20261217-081500.jsonl"
    assert re.fullmatch(r"Demo-Dragon-\d{8}-\d{6}\.jsonl", path.name), path.name
    assert re.fullmatch(r"session-\d{8}-\d{6}\.jsonl", default_path(tmp_path, " /?* ").name)


class _Session:
    creature = DEMO
    plans: list[Any] = []

    def subscribe(self, listener: Any) -> None:
        pass


def test_the_control_tells_what_it_records_and_what_it_wrote(tmp_path: Path) -> None:
    control = RecordingControl(_Session(), directory=tmp_path)
    assert (control.active, control.path) == (False, None)
    started = control.toggle()
    assert started is not None and " " not in started.name
    assert control.active and control.path == started
    assert control.toggle() is None  # stopped
    assert (control.active, control.path) == (False, None)
    assert json.loads(started.read_text().splitlines()[0])["motors"][0]["id"] == "jaw"


def test_a_damaged_motor_table_is_one_line_and_config_overrides_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = recording(tmp_path / "r.jsonl", LINES)
    rows = path.read_text().splitlines()
    head = json.loads(rows[0])
    head["motors"][0]["min"] = 5000  # above its max
    path.write_text("\n".join([json.dumps(head), *rows[1:]]) + "\n")
    out = str(tmp_path / "r.csv")
    assert cli.main(["--export", str(path), "--csv", out]) == 1
    [err] = capsys.readouterr().err.splitlines()
    assert err.startswith(f"creature-tui: {path} (its header): motor 'jaw': ")
    assert err.endswith("(--config FILE replays with a creature file)")
    assert cli.main(["--export", str(path), "--csv", out, "--config", "demo"]) == 0
