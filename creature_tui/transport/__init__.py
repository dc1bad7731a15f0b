"""Moving bytes to and from a board through pyserial URLs; registers the `sim://` scheme."""

from __future__ import annotations

import serial

# pyserial imports `<package>.protocol_<scheme>` for `<scheme>://` URLs: this makes
# `sim://…` (creature_tui/transport/protocol_sim.py) a port like any other.
if "creature_tui.transport" not in serial.protocol_handler_packages:
    serial.protocol_handler_packages.append("creature_tui.transport")
