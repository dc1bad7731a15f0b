"""Hostile recordings: rows of the wrong shape or time are reported by number and skipped."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from creature_tui import cli
from creature_tui.headless import event_to_json
from creature_tui.record import ReplaySession, codec
from creature_tui.record import format as fmt
from creature_tui.session import Event, Level, Notice, SafetyAlert, SessionError

pytestmark = pytest.mark.usefixtures("no_leaks")
HEADER = {"format": "creature-tui-recording", "version": 1, "creature": "Bench", "ports": {},
          "started": "2026-12-14T20:52:45.535536+00:00", "t0": 100.0, "host": "test"}  # fmt: skip
BSENSE = "BSENSE\tTEMP 82.5\tVBUS 5.0 0.1 0.5\tMP_IN 7.0 0.3 2.1"


def line(t: object, text: str = BSENSE) -> str:
    return json.dumps({"t": t, "m": "A", "d": "in", "line": text})


def write(path: Path, rows: list[str], header: dict[str, object] = HEADER) -> Path:
    path.write_text("\n".join([json.dumps(header), *rows]) + "\n")
    return path


class Heard:
    def __init__(self) -> None:
        self.events: list[Event] = []

    def on_event(self, event: Event) -> None:
        self.events.append(event)

    def bad(self) -> list[str]:
        return [e.text for e in self.events if isinstance(e, Notice) and e.kind == "replay-bad-row"]


def play(path: Path) -> Heard:
    replay = ReplaySession(path, speed=0)
    heard = Heard()
    replay.subscribe(heard)
    replay.play_all()
    return heard


# ----------------------------------------------------------------- item 9: row shapes

BAD_EVENT_ROWS = [
    ({"e": "ping", "module": "A", "rtt": "fast"}, "ping: rtt 'fast' is not a number of seconds"),
    ({"e": "ping", "module": "A", "rtt": -1}, "ping: rtt -1 is not a number of seconds"),
    ({"e": "ping", "module": "A"}, "ping: field 'rtt' is missing"),
    ({"e": "ping", "module": 5, "rtt": 0.1}, "ping: module 5 is not a module (A, B, C, D)"),
    ({"e": "ping", "module": "Z", "rtt": 0.01}, "ping: module 'Z' is not a module (A, B, C, D)"),
    ({"e": "link", "module": "a", "state": "READY"}, "link: module 'a' is not a module"),
    ({"e": "notice", "module": "Z", "level": "INFO", "text": "x"},
     "notice: module 'Z' is not a module (A, B, C, D) or null"),
    ({"e": "estop", "modules": ["A", "Z"], "reason": "x"},
     'estop: modules ["A", "Z"] is not a list of modules (A, B, C, D)'),
    ({"e": "link", "module": "A", "state": "NOWHERE"}, "link: state 'NOWHERE' is not one of"),
    ({"e": "link", "module": "A", "state": "READY", "version": "4"},
     "link: version '4' is not a whole number or null"),
    ({"e": "armed", "armed": "yes"}, "armed: armed 'yes' is not true or false"),
    ({"e": "estop", "modules": "A", "reason": "x"}, "estop: modules 'A' is not a list of modules"),
    ({"e": "estop", "modules": [1], "reason": "x"}, "estop: modules [1] is not a list of modules"),
    ({"e": "notice", "module": None, "level": "LOUD", "text": "x"}, "notice: level 'LOUD'"),
    ({"e": "notice", "module": None, "level": "INFO", "text": ["x"]}, 'notice: text ["x"]'),
    ({"e": "safety", "reading": "t", "value": "hot", "threshold": 1, "severity": "limit",
      "text": "x"}, "safety: value 'hot' is not a number"),
    ({"e": "stale", "module": "A", "kind": "BSENSE", "stale": 1}, "stale: stale 1 is not true"),
    ({"e": "lost", "module": "A", "lost": True, "silent_for": "long"}, "lost: silent_for"),
    ({"e": "error", "module": None, "text": None}, "error: text null is not text"),
    ({"e": "end", "rows": "many"}, "end: rows 'many' is not a whole number"),
]  # fmt: skip


@pytest.mark.parametrize(("row", "reason"), BAD_EVENT_ROWS, ids=lambda r: str(r)[:30])
def test_an_event_row_of_the_wrong_shape_is_reported_and_skipped(
    tmp_path: Path, row: dict[str, object], reason: str
) -> None:
    path = write(tmp_path / "r.jsonl", [line(0.1), json.dumps({"t": 0.2, **row}), line(0.3)])
    heard = play(path)
    [bad] = heard.bad()
    assert bad.startswith("recording row 3 is corrupted (") and reason in bad, bad
    kinds = {type(e) for e in heard.events if not getattr(e, "kind", "").startswith("replay-")}
    assert codec.TYPES.get(str(row["e"])) not in kinds  # the bad row reached nobody
    assert SessionError not in kinds
    assert sum(1 for e in heard.events if type(e).__name__ == "MessageReceived") == 2


@pytest.mark.parametrize("module", ["Z", "", "AB", "a"])
def test_a_line_row_for_a_module_that_is_not_a_to_d_is_reported_and_skipped(
    tmp_path: Path, module: str
) -> None:
    bad = json.dumps({"t": 0.2, "m": module, "d": "in", "line": "LOG\t20\t[I]\thello"})
    heard = play(write(tmp_path / "r.jsonl", [line(0.1), bad, line(0.3)]))
    assert heard.bad() == [f"recording row 3 is corrupted (module {module!r} is not a module "
                           "(A, B, C, D)); skipped"]  # fmt: skip
    assert {getattr(e, "module", None) for e in heard.events} <= {"A", None}


def test_a_header_naming_a_port_for_a_module_that_is_not_a_to_d_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write(tmp_path / "r.jsonl", [line(0.1)], {**HEADER, "ports": {"A": "x", "Z": "y"}})
    assert cli.main(["--replay", str(path), "--headless"]) == 1
    assert capsys.readouterr().err.splitlines() == [
        f"creature-tui: {path}: bad recording header (row 1): ports: 'Z' is not a module "
        "(A, B, C, D)"]  # fmt: skip


def test_good_event_rows_still_replay(tmp_path: Path) -> None:
    rows = [
        json.dumps({"t": 0.2, "e": "ping", "module": "A", "rtt": 0.0125}),
        json.dumps({"t": 0.3, "e": "ping", "module": "A", "rtt": 1, "extra": "ignored"}),
    ]
    heard = play(write(tmp_path / "r.jsonl", rows))
    assert [getattr(e, "rtt", None) for e in heard.events][:2] == [0.0125, 1.0]
    assert heard.bad() == []


# ----------------------------------------------------------------- items 7 and 8: times

BAD_TIMES = ["NaN", "Infinity", "-Infinity", "1e300", "-1e12", '"5"', "true"]


@pytest.mark.parametrize("t", BAD_TIMES)
def test_export_of_a_row_with_a_bad_time_is_one_line_naming_the_row(
    tmp_path: Path, t: str, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = '{"t":%s,"m":"A","d":"in","line":"%s"}' % (t, BSENSE.replace("\t", "\\t"))  # noqa: UP031
    path = write(tmp_path / "r.jsonl", [line(0.1), bad, line(0.3)])
    out = tmp_path / "r.csv"
    assert cli.main(["--export", str(path), "--csv", str(out)]) == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2, err
    assert err[0].startswith(f"creature-tui: {path}: recording row 3 is corrupted (t ")
    assert err[1] == f"{out}: 2 rows"
    assert [r.split(",")[0] for r in out.read_text().splitlines()[1:]] == ["0.100000", "0.300000"]


@pytest.mark.parametrize("t0", ["NaN", "Infinity", '"soon"'])
def test_a_header_with_a_bad_t0_is_one_line(
    tmp_path: Path, t0: str, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "r.jsonl"
    head = json.dumps(HEADER).replace('"t0": 100.0', f'"t0": {t0}')
    path.write_text(head + "\n" + line(0.1) + "\n")
    assert cli.main(["--export", str(path), "--csv", str(tmp_path / "r.csv")]) == 1
    [err] = capsys.readouterr().err.splitlines()
    assert err.startswith(f"creature-tui: {path}: bad recording header (row 1): t0 ")


@pytest.mark.parametrize("t", ["1e300", "Infinity"])
def test_replay_in_real_time_skips_a_row_far_in_the_future(tmp_path: Path, t: str) -> None:
    bad = '{"t":%s,"e":"ping","module":"A","rtt":0.001}' % t  # noqa: UP031
    path = write(tmp_path / "r.jsonl", [line(0.1), bad, line(0.3)])
    cmd = [sys.executable, "-m", "creature_tui.cli", "--replay", str(path), "--headless",
           "--speed", "1"]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=30)  # stalled for ever
    assert done.returncode == 0, done.stderr
    notices = [json.loads(x) for x in done.stdout.splitlines() if '"replay-bad-row"' in x]
    assert len(notices) == 1 and "recording row 3" in notices[0]["text"]
    assert '"replay-finished"' in done.stdout


# ----------------------------------------------------------------- nesting (issue 32 item 1)

DEEP = "[" * 100_000 + "]" * 100_000  # past json's recursion limit: RecursionError once


def test_a_row_nested_past_the_decoders_limit_is_one_bad_row(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write(tmp_path / "r.jsonl", [line(0.1), '{"t": 0.2, "x": ' + DEEP + "}", line(0.3)])
    out = tmp_path / "r.csv"
    assert cli.main(["--export", str(path), "--csv", str(out)]) == 0
    assert capsys.readouterr().err.splitlines() == [
        f"creature-tui: {path}: recording row 3 is corrupted (not JSON (nested too deep)); "
        "skipped", f"{out}: 2 rows"]  # fmt: skip
    assert play(path).bad() == [
        "recording row 3 is corrupted (not JSON (nested too deep)); skipped"]  # fmt: skip


@pytest.mark.parametrize("flag", ["--export", "--replay"])
def test_a_header_nested_past_the_decoders_limit_is_one_line(
    tmp_path: Path, flag: str, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "r.jsonl"
    path.write_text('{"format": "creature-tui-recording", "x": ' + DEEP + "}\n" + line(0.1) + "\n")
    rest = ["--csv", str(tmp_path / "r.csv")] if flag == "--export" else ["--headless"]
    assert cli.main([flag, str(path), *rest]) == 1
    assert capsys.readouterr().err.splitlines() == [
        f"creature-tui: {path}: bad recording header (row 1): nested too deep"]  # fmt: skip


def test_a_value_nested_to_the_decoders_limit_never_raises_while_it_is_described() -> None:
    # Rows that json.loads just manages, nested at every depth up to its limit: describing the
    # bad value (json.dumps) recurses a little deeper than decoding it did.
    for depth in range(900, 1010):
        nested = "[" * depth + "]" * depth
        for head in (
            '{"t": 1, "e": "ping", "module": "A", "rtt": ',
            '{"t": 1, "m": "A", "d": "in", "line": ',
            '{"t": ',
        ):
            with pytest.raises(ValueError):
                fmt.parse_row((head + nested + "}").encode(), 0.0)


# ----------------------------------------------------------------- one codec


def test_headless_and_recordings_name_events_alike() -> None:
    for cls, name in fmt.EVENT_NAMES.items():
        assert codec.NAMES[cls] == name
    alert = SafetyAlert(101.0, "board_temp_f", 201.0, 200.0, "limit", "hot")
    row = json.loads(fmt.event_row(alert, 100.0))
    printed = event_to_json(alert)
    assert row["e"] == printed["event"] == "safety"
    assert {k: v for k, v in row.items() if k not in ("t", "e")} == {
        k: v for k, v in printed.items() if k not in ("t", "event")
    }


def test_a_non_finite_value_is_recorded_as_strict_json_and_replays() -> None:
    alert = SafetyAlert(101.0, "board_temp_f", math.inf, 200.0, "limit", "sensor says inf")

    def refuse(name: str) -> object:
        raise AssertionError(f"{name} is not JSON")

    text = fmt.event_row(alert, 100.0)
    assert json.loads(text, parse_constant=refuse)["value"] is None  # jq reads it too
    back = fmt.parse_row(text.encode(), 100.0)
    assert isinstance(back, fmt.EventRow) and isinstance(back.event, SafetyAlert)
    assert math.isnan(back.event.value) and back.event.threshold == 200.0


def test_notice_levels_are_names_in_both() -> None:
    notice = Notice("A", 101.0, Level.WARNING, "x", "k")
    assert json.loads(fmt.event_row(notice, 100.0))["level"] == "WARNING"
    assert event_to_json(notice)["level"] == "WARNING"
