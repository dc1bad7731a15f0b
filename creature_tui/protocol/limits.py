"""The numbers the firmware enforces (PROTOCOL.md), in one place."""

from __future__ import annotations

LINE_MAX_CHARS = 255  # a host line longer than this (before its newline) is discarded whole
MAX_FIELDS = 29  # message type + data fields + checksum field
MAX_DATA_FIELDS = MAX_FIELDS - 2  # 27: so a POS frame carries at most 27 motors
FIELD_MAX_CHARS = 39  # the board cuts a longer field short
TYPE_MAX_CHARS = 7
CHECKSUM_MODULUS = 65536

PWM_PINS = range(0, 8)
PWM_US_RANGE = (1, 20000)  # µs; non-zero, and a pulse cannot outlast a 50 Hz period
DYNAMIXEL_IDS = range(1, 254)
DYNAMIXEL_POSITIONS = range(0, 4096)
DYNAMIXEL_MAX_PROFILE_VELOCITY = 267

SUPPORTED_BOARD_VERSIONS = (3, 4)
DYNAMIXEL_MIN_BOARD_VERSION = 4

INIT_RESEND_S = 1.0
FRAME_HZ = 50
BSENSE_PERIOD_S = 1.0
DSENSE_PERIOD_S = 0.2
STATS_PERIOD_S = 20.0

BELL = b"\x07"
FLUSH_BYTE = 7

# Lines from the board may be longer than the board accepts (STATS is ~300 characters);
# past this the decoder reports the line as too long and drops the rest of it.
BOARD_LINE_MAX_BYTES = 4096
