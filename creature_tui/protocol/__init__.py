"""The creature serial protocol, sans-IO: bytes in, messages out; messages in, bytes out."""

from creature_tui.protocol import limits
from creature_tui.protocol.decoder import Decoder, decode_line
from creature_tui.protocol.encoder import body_of, checksum, encode, encode_board, frame
from creature_tui.protocol.host_decoder import parse_host_line
from creature_tui.protocol.messages import (
    BadField,
    BadLine,
    BadLineReason,
    Bell,
    BoardMessage,
    BoardSensors,
    Config,
    Decoded,
    DynamixelConfig,
    DynamixelReading,
    DynamixelSensors,
    Estop,
    HostMessage,
    Init,
    Log,
    LogLevel,
    MotorConfig,
    MotorSensors,
    Ping,
    Pong,
    Pos,
    Ready,
    ServoConfig,
    Stats,
    Unknown,
)
from creature_tui.protocol.state import TRANSITIONS, LinkEvent, LinkState

__all__ = [
    "TRANSITIONS", "BadField", "BadLine", "BadLineReason", "Bell", "BoardMessage", "BoardSensors",
    "Config", "Decoded", "Decoder", "DynamixelConfig", "DynamixelReading", "DynamixelSensors",
    "Estop", "HostMessage", "Init", "LinkEvent", "LinkState", "Log", "LogLevel", "MotorConfig",
    "MotorSensors", "Ping", "Pong", "Pos", "Ready", "ServoConfig", "Stats", "Unknown", "body_of",
    "checksum", "decode_line", "encode", "encode_board", "frame", "limits",
    "parse_host_line",
]  # fmt: skip
