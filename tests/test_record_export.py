"""CSV export: one column per series, the store's own names, values carried forward or blank."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from creature_tui.errors import RecordingError
from creature_tui.record import Recorder, export_csv
from creature_tui.session import Direction, LineIO

pytestmark = pytest.mark.usefixtures("no_leaks")  # threads, files, ports
T0 = 50.0
BSENSE = b"BSENSE\tTEMP 85.25\tVBUS 5.01 0.125 0.627\tMP_IN 12.0 1.5 18.0"
MSENSE = b"MSENSE\tM0 512 5.0 0.10 0.50\tM3 700 5.0 0.20 1.00"
DSENSE = b"DSENSE\tD1 98.6 -120 7400 2048 1\tD2 99.1 40 7380 1900 0"


def recording(path: Path, lines: list[tuple[float, bytes]]) -> Path:
    with Recorder(path, creature_name="Heron", ports={"A": "x"}, clock=lambda: T0) as rec:
        for t, raw in lines:
            rec.on_event(LineIO("A", T0 + t, Direction.IN, raw))
    return path


def read(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def test_columns_and_values(tmp_path: Path) -> None:
    rec = recording(
        tmp_path / "r.jsonl",
        [(0.5, BSENSE), (0.75, b"LOG\t1\t[I]\thello"), (1.0, MSENSE), (1.25, DSENSE)],
    )
    out = tmp_path / "r.csv"
    assert export_csv(rec, out) == 3  # LOG is not telemetry
    with out.open(newline="") as f:
        header = next(csv.reader(f))
    assert header[:2] == ["t", "utc"]
    assert header[2:] == [
        "A.temp", "A.VBUS.V", "A.VBUS.A", "A.VBUS.W", "A.MP_IN.V", "A.MP_IN.A", "A.MP_IN.W",
        "A.M0.pos", "A.M0.W", "A.M3.pos", "A.M3.W",
        "A.D1.online", "A.D1.temp", "A.D1.load", "A.D1.mV", "A.D1.pos", "A.D2.online",
    ]  # fmt: skip
    first, second, third = read(out)
    assert first["t"] == "0.500000" and first["A.temp"] == "85.25"
    assert first["A.MP_IN.W"] == "18.0" and first["A.M0.pos"] == ""
    assert second["t"] == "1.000000" and second["A.M3.pos"] == "700"
    assert second["A.temp"] == "85.25"  # carried forward
    assert third["A.D1.load"] == "-120" and third["A.D2.online"] == "0.0"
    assert third["A.M0.pos"] == "512"
    assert first["utc"].endswith("+00:00")


def test_blank_fill_leaves_cells_a_message_did_not_carry(tmp_path: Path) -> None:
    rec = recording(tmp_path / "r.jsonl", [(0.5, BSENSE), (1.0, MSENSE)])
    out = tmp_path / "r.csv"
    assert export_csv(rec, out, fill="blank") == 2
    _, second = read(out)
    assert second["A.temp"] == "" and second["A.M0.pos"] == "512"


def test_modules_are_grouped(tmp_path: Path) -> None:
    path = tmp_path / "r.jsonl"
    with Recorder(path, clock=lambda: T0) as rec:
        rec.on_event(LineIO("B", T0 + 0.1, Direction.IN, BSENSE))
        rec.on_event(LineIO("A", T0 + 0.2, Direction.IN, MSENSE))
        rec.on_event(LineIO("B", T0 + 0.3, Direction.IN, MSENSE))
    out = tmp_path / "r.csv"
    export_csv(path, out)
    names = out.read_text().splitlines()[0].split(",")[2:]
    board = [n for n in names if n.split(".")[1] in ("temp", "VBUS", "MP_IN")]
    pins = names[len(board) :]  # the board's series first, then pins no creature names
    assert board and all(n.split(".")[1][0] == "M" for n in pins)
    for group in (board, pins):
        assert [n.split(".")[0] for n in group] == sorted(n.split(".")[0] for n in group)
    assert "B.temp" in names and "A.M0.pos" in names and "B.M3.W" in names


def test_no_telemetry_writes_only_a_header(tmp_path: Path) -> None:
    rec = recording(tmp_path / "r.jsonl", [(0.1, b"READY\t1"), (0.2, b"junk")])
    out = tmp_path / "r.csv"
    assert export_csv(rec, out) == 0
    assert out.read_text().splitlines() == ["t,utc"]


def test_pandas_style_read(tmp_path: Path) -> None:
    """Numbers parse as numbers; every row has every column (what read_csv expects)."""
    rec = recording(tmp_path / "r.jsonl", [(0.5, BSENSE), (1.0, DSENSE), (1.5, BSENSE)])
    out = tmp_path / "r.csv"
    export_csv(rec, out)
    rows = list(csv.reader(out.read_text().splitlines()))
    assert len({len(r) for r in rows}) == 1
    for row in rows[1:]:
        float(row[0])
        for cell in row[2:]:
            if cell:
                float(cell)


def test_unwritable_output_raises(tmp_path: Path) -> None:
    rec = recording(tmp_path / "r.jsonl", [(0.5, BSENSE)])
    with pytest.raises(RecordingError, match="cannot write"):
        export_csv(rec, tmp_path / "missing" / "r.csv")
