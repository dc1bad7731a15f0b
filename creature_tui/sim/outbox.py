"""The board's sending side: counts what it sends and mangles it when a link fault is on."""

from __future__ import annotations

import random
from collections.abc import Callable

from creature_tui.protocol.messages import (
    BoardMessage,
    BoardSensors,
    DynamixelReading,
    DynamixelSensors,
    Log,
    LogLevel,
    Stats,
)
from creature_tui.sim.wire import encode

OVERLONG_CHARS = 5000  # longer than any host's line buffer (the decoder's is 4096)


class Outbox:
    """Queued bytes for the host, with the garble, drop and silence faults applied."""

    def __init__(self, rng: random.Random, garble_rate: float, drop_rate: float) -> None:
        self.rng = rng
        self.garble_rate = garble_rate
        self.drop_rate = drop_rate
        self.garble_next = 0  # lines to garble whatever the rate (inject("garble"))
        self.drop_next = 0  # lines to lose one character from (inject("drop"))
        self.silent = False
        self.sent_lines = 0
        self._chunks: list[bytes] = []

    def send(self, msg: BoardMessage) -> None:
        self.send_raw(encode(msg))

    def send_raw(self, line: bytes) -> None:
        if self.silent:
            return
        if self.garble_next or (self.garble_rate and self.rng.random() < self.garble_rate):
            self.garble_next = max(0, self.garble_next - 1)
            line = self._garble(line)
        if self.drop_next:
            self.drop_next -= 1
            i = self.rng.randrange(len(line))
            line = line[:i] + line[i + 1 :]
        if self.drop_rate:
            line = bytes(b for b in line if self.rng.random() >= self.drop_rate)
        self._chunks.append(line)
        self.sent_lines += 1

    def _garble(self, line: bytes) -> bytes:
        # Junk above 0x7F: the host sees a line it cannot use, never a plausible wrong value.
        data = bytearray(line)
        for _ in range(self.rng.randint(1, 3)):
            i = self.rng.randrange(max(1, len(data) - 1))
            data[i] = self.rng.randint(0x80, 0xFF)
        return bytes(data)

    def take(self) -> bytes:
        out = b"".join(self._chunks)
        self._chunks.clear()
        return out

    def discard(self) -> None:
        self._chunks.clear()


def overlong_line(board_ms: int) -> bytes:
    """One LOG line far longer than a host should buffer."""
    filler = ("overlong " * (OVERLONG_CHARS // 9 + 1))[:OVERLONG_CHARS]
    return b"LOG\t%d\t[D]\t%s\n" % (board_ms, filler.encode())  # past the LOG length cap


def flood_message(
    rng: random.Random, n: int, board_ms: int, stats: Callable[[], BoardMessage]
) -> BoardMessage:
    """One of the flood's mixed lines: mostly LOG, some BSENSE/DSENSE/STATS."""
    pick = rng.random()
    if pick < 0.80:
        return Log(board_ms, LogLevel.DEBUG, f"flood line {n}: servo loop tick {board_ms}")
    if pick < 0.88:
        temp = round(84 + rng.uniform(-1, 1), 2)
        return BoardSensors(temp, {"VBUS": (5.02, 0.18, 0.904), "MP_IN": (7.38, 0.25, 1.845)})
    if pick < 0.96:
        temp, load = round(95 + rng.uniform(-1, 1), 1), rng.randint(-50, 50)
        reading = DynamixelReading(temp, load, 7390, 2048, True)
        return DynamixelSensors({"D1": reading})
    return stats()


def stats_message(
    counters: dict[str, int], sent_lines: int, motors: int, uptime: float, temp: float,
    board_version: int,
) -> Stats:  # fmt: skip
    """STATS in the firmware's order; DXL_* only on version 4 (no power-hour counters)."""
    c = counters
    values: dict[str, int | float] = {"HEAP_FREE": 182_344 - 48 * motors}
    values |= {k: c[k] for k in ("USB_CRECV", "USB_MRECV")}
    values["USB_SENT"] = sent_lines
    values |= {k: c[k] for k in ("UART_CRECV", "UART_MRECV", "UART_SENT", "MP_RECV")}
    values["MP_SENT"] = sent_lines
    values |= {k: c[k] for k in ("S_PARSE", "F_PARSE", "CHKFAIL", "OUT_DROP", "IN_DROP")}
    values |= {"POS_PROC": c["POS_PROC"], "PWM_WRAPS": int(uptime * 50)}
    values["TEMP"] = round(temp, 2)
    if board_version >= 4:
        values |= {k: c[k] for k in ("DXL_TX", "DXL_RX", "DXL_ERR", "DXL_CRC", "DXL_TO")}
    return Stats(values)
