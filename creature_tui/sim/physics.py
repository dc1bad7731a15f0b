"""The simulated creature's body: motors that lag their targets, loads, heat and power draw."""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

from creature_tui.protocol.messages import (
    BoardSensors,
    DynamixelReading,
    DynamixelSensors,
    MotorSensors,
)

STEP_S = 0.01  # fixed integration step: telemetry does not depend on how often we are polled
PWM_TAU_S = 0.08  # a hobby servo closes most of a step in well under a quarter second
PWM_SLEW_US_S = 2500.0  # ~full range in 0.4 s
DXL_TAU_S = 0.05
DXL_TICKS_PER_VEL_UNIT = 0.229 * 4096 / 60  # profile velocity unit is 0.229 rpm
AMBIENT_F = 86.0
MP_IN_V = 7.4
OVERPOWER_A = 4.6  # 4.6 A at ~7.0 V is ~32 W, over the host's 30 W limit
OVERHEAT_F = 212.0


@dataclass(slots=True)
class PwmMotor:
    """One configured PWM servo: commanded and sensed position in µs."""

    pin: int
    min_us: int
    max_us: int
    position: float
    target: float
    speed: float = 0.0


@dataclass(slots=True)
class DxlMotor:
    """One configured Dynamixel: position in ticks, load in 0.1 % of full scale, heat."""

    id: int
    min_pos: int
    max_pos: int
    velocity: int
    position: float
    target: float
    speed: float = 0.0
    load: float = 0.0
    temp_f: float = AMBIENT_F
    hold: float = 20.0
    online: bool = True


class Body:
    """Integrates motion and heat in fixed steps and renders sensor messages with noise."""

    def __init__(self, rng: random.Random) -> None:
        self.rng = rng
        self.pwm: dict[int, PwmMotor] = {}
        self.dxl: dict[int, DxlMotor] = {}
        self.time = 0.0  # seconds since boot, advanced in STEP_S steps
        self.powered = False  # PWM motor power relay on: after the first accepted frame
        self.torque = False  # Dynamixel torque on: after the first frame, off on close
        self.rails_cut = False  # ESTOP cut motor power: nothing draws, even a stalled motor
        self.overpower = False
        self.overheat = False
        self.dxl_offline = False  # the first configured Dynamixel stops answering
        self.board_temp = 84.0 + rng.uniform(-2, 2)
        self._drift = rng.uniform(0, 2 * math.pi)
        self.current = 0.0  # smoothed motor-rail current, amps

    def add_dxl(self, motor: DxlMotor) -> None:
        motor.hold = self.rng.uniform(-40, 40)  # gravity on this joint, signed
        self.dxl[motor.id] = motor
        self.set_dxl_offline(self.dxl_offline)

    def set_dxl_offline(self, offline: bool) -> None:
        self.dxl_offline = offline
        for i, m in enumerate(self.dxl.values()):
            m.online = not (offline and i == 0)

    def reset_map(self) -> None:
        """A CONFIG starts from an empty motor map (power and torque are left as they are)."""
        self.pwm, self.dxl = {}, {}

    def clear(self) -> None:
        """Power-on state: no motors, relay off, torque off."""
        self.reset_map()
        self.powered = self.torque = self.rails_cut = False

    def advance(self, t: float) -> None:
        """Run the body forward to `t` seconds since boot."""
        while self.time + STEP_S <= t:
            self.time += STEP_S
            self._step(STEP_S)

    def _step(self, dt: float) -> None:
        for p in self.pwm.values():
            v = 0.0
            if self.powered:
                v = max(-PWM_SLEW_US_S, min(PWM_SLEW_US_S, (p.target - p.position) / PWM_TAU_S))
            p.position += v * dt
            p.speed = v
        for d in self.dxl.values():
            self._step_dxl(d, dt)
        amps = self.rail_current_target()
        self.current += (amps - self.current) * min(1.0, dt / 0.1)
        heat = 84.0 + 5.0 * math.sin(self.time / 300.0 + self._drift) + 0.4 * self.rail_watts()
        goal, tau = (OVERHEAT_F, 0.5) if self.overheat else (heat, 30.0)
        self.board_temp += (goal - self.board_temp) * min(1.0, dt / tau)

    def _step_dxl(self, d: DxlMotor, dt: float) -> None:
        vmax = (d.velocity or 400) * DXL_TICKS_PER_VEL_UNIT
        v = 0.0
        if self.torque:
            v = max(-vmax, min(vmax, (d.target - d.position) / DXL_TAU_S))
        d.position += v * dt
        d.speed = v
        moving = abs(v) > 1.0
        goal = math.copysign(80 + 600 * abs(v) / vmax, v) if moving else d.hold
        if not self.torque:
            goal = 0.0
        d.load += (goal - d.load) * min(1.0, dt / 0.05)
        heat_goal = AMBIENT_F + 0.08 * abs(d.load)
        d.temp_f += (heat_goal - d.temp_f) * dt / 60.0

    def rail_current_target(self) -> float:
        if self.rails_cut:
            return 0.0
        if self.overpower:  # a stalled or shorted motor: the rail is over its limit
            return OVERPOWER_A
        amps = 0.0
        if self.powered:
            amps = 0.05 + sum(0.02 + 0.9 * abs(p.speed) / PWM_SLEW_US_S for p in self.pwm.values())
        if self.torque:
            amps += sum(0.05 + 1.2 * abs(d.load) / 1000 for d in self.dxl.values() if d.online)
        return amps

    def rail_volts(self) -> float:
        return MP_IN_V - 0.08 * self.current

    def rail_watts(self) -> float:
        return self.rail_volts() * self.current

    def _noise(self, scale: float) -> float:
        return self.rng.gauss(0.0, scale)

    def bsense(self, with_5v: bool = False) -> BoardSensors:
        """Board temperature and rails; version 2 boards also report their 5V regulator."""
        vbus, ibus = 5.02 + self._noise(0.005), 0.18 + abs(self._noise(0.01))
        volts = self.rail_volts() + self._noise(0.005)
        amps = max(0.0, self.current + self._noise(0.005))
        v33, i33 = 3.30 + self._noise(0.003), 0.05 + abs(self._noise(0.002))
        rails = {"VBUS": _rail(vbus, ibus), "MP_IN": _rail(volts, amps), "3V3": _rail(v33, i33)}
        if with_5v:
            rails["5V"] = _rail(5.01 + self._noise(0.004), 0.12 + abs(self._noise(0.005)))
        return BoardSensors(round(self.board_temp + self._noise(0.05), 2), rails)

    def msense(self) -> MotorSensors:
        """Sensed position and power of all eight PWM outputs (version 2 boards only)."""
        motors = {}
        for pin in range(8):
            p = self.pwm.get(pin)
            if p is None:
                motors[f"M{pin}"] = (0, 0.0, 0.0, 0.0)
                continue
            amps = 0.02 + 0.9 * abs(p.speed) / PWM_SLEW_US_S if self.powered else 0.0
            volts = self.rail_volts() + self._noise(0.005)
            motors[f"M{pin}"] = (round(p.position), *_rail(volts, amps + abs(self._noise(0.002))))
        return MotorSensors(motors)

    def dsense(self) -> DynamixelSensors:
        servos = {}
        for ident in sorted(self.dxl):
            d = self.dxl[ident]
            if not d.online:
                servos[f"D{ident}"] = DynamixelReading(0.0, 0, 0, 0, False)
                continue
            servos[f"D{ident}"] = DynamixelReading(
                temperature_f=round(d.temp_f + self._noise(0.1), 1),
                load=round(d.load + self._noise(3)),
                voltage_mv=round(self.rail_volts() * 10 + self._noise(0.1)) * 100,  # 0.1 V units
                position=round(d.position),
                online=True,
            )
        return DynamixelSensors(servos)


def _rail(volts: float, amps: float) -> tuple[float, float, float]:
    return (round(volts, 3), round(amps, 3), round(volts * amps, 3))
