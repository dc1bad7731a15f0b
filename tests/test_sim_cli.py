"""`creature-sim` as a subprocess: the path comes first, SIGTERM/SIGINT exit 0."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import serial
from simfixtures import CONFIG, PortReader

from creature_tui.protocol import frame
from creature_tui.protocol.messages import Init, Pong, Ready
from creature_tui.sim.cli import build_parser, main

pytestmark = pytest.mark.usefixtures("no_leaks")
SCRIPT = Path(sys.executable).parent / "creature-sim"


def run_sim(*args: str) -> subprocess.Popen[str]:
    command = [str(SCRIPT)] if SCRIPT.exists() else [sys.executable, "-m", "creature_tui.sim.cli"]
    return subprocess.Popen(
        [*command, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def reap(proc: subprocess.Popen[str]) -> None:
    """Kill the simulator if it still runs, and close its pipes."""
    if proc.poll() is None:
        proc.kill()
        proc.wait()
    for stream in (proc.stdout, proc.stderr):
        if stream is not None:
            stream.close()


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_prints_path_first_and_exits_0_on_signal(sig: signal.Signals) -> None:
    proc = run_sim("--board-version", "3", "--init-period", "0.2")
    try:
        assert proc.stdout is not None
        path = proc.stdout.readline().strip()
        assert path.startswith("/dev/")
        with serial.Serial(path, timeout=0.05) as port:
            PortReader(port).wait_for(lambda ms: ms.count(Init(3)) >= 2)
        proc.send_signal(sig)
        assert proc.wait(timeout=10) == 0
    finally:
        reap(proc)


def test_timing_log_is_flushed_on_exit(tmp_path: Path) -> None:
    log = tmp_path / "timing.tsv"
    proc = run_sim("--timing-log", str(log))
    try:
        assert proc.stdout is not None
        path = proc.stdout.readline().strip()
        with serial.Serial(path, timeout=0.05) as port:
            PortReader(port).wait_for(lambda ms: Init(4) in ms)
            port.write(b"\x07PING\t1\tCS 1\n")
            port.flush()
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=10) == 0
    finally:
        reap(proc)
    kinds = [line.split("\t")[1] for line in log.read_text().splitlines()]
    assert kinds == ["BELL", "PING"]


def test_every_option_is_a_flag() -> None:
    text = build_parser().format_help()
    flags = "board-version seed stats-period bsense-period msense-period dsense-period"
    flags += " init-period init-delay flood timing-log overheat-after garble-rate hangup-after"
    for flag in flags.split():
        assert f"--{flag}" in text


def test_bad_value_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--board-version", "5"]) == 2
    assert "board-version must be 3 or 4" in capsys.readouterr().err


@pytest.mark.parametrize("listen", [False, True], ids=["pty", "tcp"])
def test_sigusr1_power_cycles_the_board_and_the_port_stays_open(listen: bool) -> None:
    proc = run_sim("--init-delay", "0.05", *(["--listen", "0"] if listen else []))
    try:
        assert proc.stdout is not None
        where = proc.stdout.readline().strip()
        with serial.serial_for_url(where, timeout=0.05) as port:
            reader = PortReader(port)
            reader.wait_for(lambda ms: Init(4) in ms)
            port.write(b"\x07" + CONFIG + frame("ESTOP\t1"))
            reader.wait_log("emergency stop complete - system waiting for power cycle")
            proc.send_signal(signal.SIGUSR1)
            after = PortReader(port)
            after.wait_for(lambda ms: Init(4) in ms)  # the board is back, on the same port
            port.write(b"\x07" + CONFIG + frame("PING\t1"))
            after.wait_for(lambda ms: Ready() in ms and any(isinstance(m, Pong) for m in ms))
            assert (after.of(Pong)[-1].board_ms or 0) < 2000  # board time restarted near 0
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=10) == 0
    finally:
        reap(proc)


def test_an_address_that_cannot_be_written_is_one_line_and_status_1() -> None:
    # stdout a pipe whose reader is gone: no one could find the board, so it does not stay
    command = [str(SCRIPT)] if SCRIPT.exists() else [sys.executable, "-m", "creature_tui.sim.cli"]
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        proc = subprocess.run(
            command, stdout=write_end, stderr=subprocess.PIPE, text=True, timeout=30
        )
    finally:
        os.close(write_end)
    assert proc.returncode == 1  # it was a BrokenPipeError traceback
    assert proc.stderr == "creature-sim: cannot write the board's address: Broken pipe\n"
