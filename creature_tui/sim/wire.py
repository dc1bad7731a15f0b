"""Board lines as the firmware's printf formats write them (%.2f, %.3f, %.1f, raw LOG bytes)."""

from __future__ import annotations

from creature_tui.protocol import encode_board
from creature_tui.protocol.messages import (
    BoardMessage,
    BoardSensors,
    DynamixelSensors,
    Log,
    MotorSensors,
    Stats,
)

LOG_MESSAGE_MAX_CHARS = 255  # the firmware's vsnprintf buffer, less its NUL


def encode(msg: BoardMessage) -> bytes:
    """Wire bytes for one board line, formatted as the firmware formats it.

    The protocol encoder prints floats in their shortest form and LOG text as ASCII; the
    firmware prints fixed decimals and echoes host bytes raw, so the simulator formats here.
    """
    if isinstance(msg, Log):
        # Messages hold host bytes decoded as latin-1: encoding back gives the raw bytes.
        text = msg.message[:LOG_MESSAGE_MAX_CHARS].encode("latin-1", errors="replace")
        return b"LOG\t%d\t[%s]\t%s\n" % (msg.board_ms, msg.level.letter.encode(), text)
    if isinstance(msg, BoardSensors):
        parts = [f"TEMP {msg.temperature:.2f}"]
        parts += [f"{name} {v:.3f} {a:.3f} {w:.3f}" for name, (v, a, w) in msg.rails.items()]
        return _line("BSENSE", parts)
    if isinstance(msg, MotorSensors):
        parts = [
            f"{name} {int(pos)} {v:.2f} {a:.2f} {w:.2f}"
            for name, (pos, v, a, w) in msg.motors.items()
        ]
        return _line("MSENSE", parts)
    if isinstance(msg, DynamixelSensors):
        parts = []
        for name, r in msg.servos.items():
            if r.online:
                parts.append(f"{name} {r.temperature_f:.1f} {r.load} {r.voltage_mv} {r.position} 1")
            else:
                parts.append(f"{name} 0.0 0 0 0 0")
        return _line("DSENSE", parts)
    if isinstance(msg, Stats):
        parts = [
            f"{name} {value:.2f}" if isinstance(value, float) else f"{name} {value}"
            for name, value in msg.values.items()
        ]
        return _line("STATS", parts)
    return encode_board(msg)


def _line(kind: str, parts: list[str]) -> bytes:
    return ("\t".join((kind, *parts)) + "\n").encode("ascii")
