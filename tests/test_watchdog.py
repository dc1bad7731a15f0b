"""The watchdog with chosen times: warnings once per crossing, ESTOP exactly at hold time, latch."""

from __future__ import annotations

from collections.abc import Mapping

import pytest

from creature_tui.config import Safety, Threshold, parse_creature
from creature_tui.protocol import (
    BadField,
    BoardSensors,
    DynamixelReading,
    DynamixelSensors,
    LinkState,
)
from creature_tui.safety.watchdog import Watchdog, dynamixel_readings
from creature_tui.session import Event, LinkStateChanged, MessageReceived, SafetyAlert


class Rig:
    """A watchdog whose alerts and ESTOPs land in lists."""

    def __init__(self, safety: Safety | None = None) -> None:
        self.events: list[Event] = []
        self.estops: list[str] = []
        self.dog = Watchdog(safety or Safety(), self.events.append, self.estops.append)

    def board(self, t: float, temp: float = 90.0, watts: float = 5.0, module: str = "A") -> None:
        rails = {"VBUS": (5.0, 0.2, 1.0), "MP_IN": (7.0, watts / 7.0, watts)}
        self.dog.on_event(MessageReceived(module, t, BoardSensors(temp, rails)))

    def dxl(self, t: float, servos: Mapping[str, DynamixelReading], module: str = "A") -> None:
        self.dog.on_event(MessageReceived(module, t, DynamixelSensors(servos)))

    def alerts(self, severity: str | None = None) -> list[SafetyAlert]:
        return [
            e for e in self.events if isinstance(e, SafetyAlert) and severity in (None, e.severity)
        ]


def online(temp: float, load: int = 0) -> DynamixelReading:
    return DynamixelReading(temp, load, 7400, 2048, True)


OFFLINE = DynamixelReading(0.0, 0, 0, 0, False)


def test_board_temperature_trips_exactly_at_its_hold_time() -> None:
    rig = Rig()
    for t in range(10):  # BSENSE every second, over 200 °F from t=0
        rig.board(float(t), temp=205.0)
    rig.dog.check(9.99)
    assert rig.estops == []
    rig.dog.check(10.0)
    assert rig.estops == [
        "watchdog: module A board temperature 205.0 °F over its 200 °F limit for 10 s"
    ]
    limit = rig.alerts("limit")
    assert [(a.reading, a.value, a.threshold, a.t) for a in limit] == [
        ("board_temp_f", 205.0, 200.0, 10.0)
    ]
    assert limit[0].text == rig.estops[0]
    assert rig.dog.tripped == rig.estops[0]


def test_the_hold_is_judged_when_a_reading_arrives() -> None:
    rig = Rig()
    rig.board(0.0, watts=31.0)
    rig.board(4.9, watts=31.5)
    assert rig.estops == []
    rig.board(5.0, watts=32.25)
    assert rig.estops == [
        "watchdog: module A motor power in (MP_IN) 32.2 W over its 30 W limit for 5 s"
    ]


def test_a_reading_at_or_under_the_limit_restarts_the_hold() -> None:
    rig = Rig()
    rig.board(0.0, temp=201.0)
    rig.board(5.0, temp=200.0)  # not over: the run is broken
    rig.board(6.0, temp=201.0)
    rig.dog.check(15.9)
    assert rig.estops == []
    rig.dog.check(16.0)
    assert len(rig.estops) == 1


def test_a_reading_that_stops_arriving_is_judged_on_its_last_value() -> None:
    rig = Rig()
    rig.board(0.0, temp=210.0)  # then the board goes silent, hot
    rig.dog.check(9.9)
    assert rig.estops == []
    rig.dog.check(10.05)
    assert len(rig.estops) == 1


def test_a_closed_port_forgets_its_readings() -> None:
    rig = Rig()
    rig.board(0.0, temp=210.0)
    rig.dog.on_event(LinkStateChanged("A", 3.0, LinkState.DISCONNECTED, "port closed"))
    rig.dog.check(30.0)
    assert rig.estops == []
    rig.board(31.0, temp=210.0)  # reconnected, still hot: the hold starts again
    rig.dog.check(40.9)
    assert rig.estops == []
    rig.dog.check(41.0)
    assert len(rig.estops) == 1


def test_a_warning_once_per_crossing_and_a_clear_with_hysteresis() -> None:
    rig = Rig()
    for t, temp in enumerate([170, 181, 185, 190, 179.5, 185, 178.9, 177, 182]):
        rig.board(float(t), temp=float(temp))
    got = [(a.severity, a.t, a.value) for a in rig.alerts()]
    # 179.5 is within the 1 °F hysteresis (5 % of 200 - 180): still warned, no new alert
    assert got == [
        ("warning", 1.0, 181.0),
        ("clear", 6.0, 178.9),
        ("warning", 8.0, 182.0),
    ]
    first = rig.alerts("warning")[0]
    assert first.reading == "board_temp_f"
    assert first.threshold == 180.0
    assert first.text == (
        "module A board temperature 181.0 °F is over its 180 °F warning level "
        "(limit 200 °F for 10 s)"
    )
    assert rig.alerts("clear")[0].text == "module A board temperature 178.9 °F is back under 180 °F"
    assert rig.estops == []


def test_an_offline_dynamixel_reporting_zeros_does_not_hide_a_hot_one() -> None:
    rig = Rig()
    for i in range(11):
        rig.dxl(i * 1.0, {"D1": OFFLINE, "D2": online(155.0), "D3": online(120.0)})
    assert rig.estops == [
        "watchdog: module A Dynamixel D2 temperature 155.0 °F over its 150 °F limit for 10 s"
    ]
    assert [a.reading for a in rig.alerts("warning")] == ["dynamixel_temp_f"]


def test_an_offline_servo_never_counts_even_with_values() -> None:
    stale_hot = DynamixelReading(190.0, 990, 7400, 2048, False)
    values, _ = dynamixel_readings(
        DynamixelSensors({"D1": stale_hot, "D2": online(90.0, 100)}), 1000
    )
    assert values == {"dynamixel_temp_f": (90.0, "D2"), "dynamixel_load_pct": (10.0, "D2")}
    none = dynamixel_readings(DynamixelSensors({"D1": OFFLINE}), 1000)
    assert none == ({"dynamixel_temp_f": (None, ""), "dynamixel_load_pct": (None, "")}, set())


def test_old_firmware_without_an_online_flag_counts_every_servo() -> None:
    old = DynamixelReading(151.0, -10, 7400)  # four values: no position, no online flag
    values, _ = dynamixel_readings(DynamixelSensors({"D4": old}), 1000)
    assert values["dynamixel_temp_f"] == (151.0, "D4")


def test_load_is_the_largest_absolute_load_as_a_percentage_of_full_scale() -> None:
    safety = Safety(dynamixel_full_scale_load=500)
    rig = Rig(safety)
    servos = {"D1": online(90.0, 300), "D2": online(90.0, -480)}  # -480 of 500: 96 %
    for t in (0.0, 2.5, 5.0):
        rig.dxl(t, servos)
    assert rig.estops == ["watchdog: module A Dynamixel D2 load 96.0 % over its 95 % limit for 5 s"]


def test_all_servos_going_offline_ends_the_hold() -> None:
    rig = Rig()
    rig.dxl(0.0, {"D1": online(151.0)})
    rig.dxl(1.0, {"D1": OFFLINE})
    rig.dog.check(20.0)
    assert rig.estops == []


def test_the_latch_holds_until_reset_then_the_hold_starts_again() -> None:
    rig = Rig(Safety(board_temp_f=Threshold(180.0, 200.0, 2.0)))
    rig.board(0.0, temp=205.0)
    rig.dog.check(2.0)
    for t in (3.0, 4.0, 5.0):
        rig.board(t, temp=206.0)
        rig.dog.check(t)
    assert len(rig.estops) == 1  # latched: one ESTOP, not one per reading
    rig.dog.reset(6.0)
    assert rig.dog.tripped is None
    rig.dog.check(7.9)
    assert len(rig.estops) == 1
    rig.dog.check(8.0)
    assert len(rig.estops) == 2


def test_a_limit_on_any_module_trips_and_names_it() -> None:
    rig = Rig()
    rig.board(0.0, temp=100.0, module="A")
    rig.board(0.0, temp=201.0, module="B")
    rig.dog.check(10.0)
    assert rig.estops == [
        "watchdog: module B board temperature 201.0 °F over its 200 °F limit for 10 s"
    ]


def test_a_board_without_mp_in_has_no_power_reading() -> None:
    rig = Rig()
    rig.dog.on_event(MessageReceived("A", 0.0, BoardSensors(90.0, {"VBUS": (5.0, 9.0, 45.0)})))
    rig.dog.check(100.0)
    names = {(r.name, r.value) for r in rig.dog.readings()}
    assert names == {("board_temp_f", 90.0), ("motor_power_w", None)}
    assert rig.estops == []


@pytest.mark.parametrize(
    ("reading", "value", "event"),
    [
        ("motor_power_w", 12.0, "board"),
        ("board_temp_f", 101.0, "board"),
        ("dynamixel_temp_f", 101.0, "dxl"),
        ("dynamixel_load_pct", 51.0, "dxl"),
    ],
)
def test_creature_file_overrides_every_threshold(reading: str, value: float, event: str) -> None:
    creature = parse_creature(
        {
            "name": "t",
            "motors": [{"id": "j", "pin": 0, "min": 1000, "max": 2000}],
            "safety": {
                "motor_power_w": {"warning": 5, "limit": 10, "hold_s": 0.5},
                "board_temp_f": {"warning": 95, "limit": 100, "hold_s": 0.5},
                "dynamixel_temp_f": {"warning": 95, "limit": 100, "hold_s": 0.5},
                "dynamixel_load_pct": {"warning": 40, "limit": 50, "hold_s": 0.5},
            },
        },
        "t.yaml",
    )
    rig = Rig(creature.safety)
    for t in (0.0, 0.25):
        if event == "board":
            temp, watts = (value, 1.0) if reading == "board_temp_f" else (80.0, value)
            rig.board(t, temp=temp, watts=watts)
        else:
            temp, load = (value, 0) if reading == "dynamixel_temp_f" else (80.0, int(value * 10))
            rig.dxl(t, {"D7": online(temp, load)})
    rig.dog.check(0.49)
    assert rig.estops == []
    rig.dog.check(0.5)
    assert len(rig.estops) == 1
    assert [a.reading for a in rig.alerts("limit")] == [reading]


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), float("-inf")])
def test_a_board_temperature_that_is_not_a_number_counts_as_over(bad: float) -> None:
    rig = Rig()
    for t in range(11):
        rig.board(float(t), temp=bad)
    assert rig.estops == [
        f"watchdog: module A board temperature reads {bad}, not a number, "
        "over its 200 °F limit for 10 s"
    ]
    assert [a.severity for a in rig.alerts()] == ["warning", "limit"]


def test_one_nan_among_good_readings_only_breaks_the_hold() -> None:
    rig = Rig()
    for t in range(30):
        rig.board(float(t), temp=float("nan") if t % 5 == 0 else 90.0)
    rig.dog.check(30.0)
    assert rig.estops == []


def test_a_nan_servo_does_not_hide_a_hot_one() -> None:
    # max() over readings with a nan in front would keep the nan and never see D2's 160 °F
    rig = Rig()
    servos = {"D1": online(float("nan")), "D2": online(160.0)}
    assert dynamixel_readings(DynamixelSensors(servos), 1023.0)[0]["dynamixel_temp_f"][1] == "D1"
    for t in range(11):
        rig.dxl(float(t), servos)
    assert len(rig.estops) == 1 and "Dynamixel D1 temperature reads nan" in rig.estops[0]


def test_a_nan_mp_in_rail_counts_as_over() -> None:
    rig = Rig()
    for t in range(6):
        rig.board(float(t), watts=float("nan"))
    assert len(rig.estops) == 1 and "motor power in (MP_IN) reads nan" in rig.estops[0]


NAN_LOAD = BadField("D1 86.0 nan 7400 2048 1", "D1: load 'nan' is not a whole number")
BAD_TEMP = BadField("TEMP x", "TEMP: temperature 'x' is not a number")


def test_a_bad_servo_field_never_breaks_a_hold_in_progress() -> None:
    rig = Rig()
    for t in range(5):  # D1 over its 150 °F limit from t=0
        rig.dxl(float(t), {"D1": online(160.0), "D2": online(90.0)})
    for t in range(5, 11):  # then D1's field is bad: D2's 90 °F must not read as cooled down
        rig.dog.on_event(
            MessageReceived("A", float(t), DynamixelSensors({"D2": online(90.0)}, (NAN_LOAD,)))
        )
    assert rig.estops == [
        "watchdog: module A Dynamixel D1 temperature 160.0 °F over its 150 °F limit for 10 s"
    ]
    assert rig.alerts("clear") == []


def test_the_good_servos_of_a_line_with_a_bad_field_still_count() -> None:
    rig = Rig()
    for t in range(11):  # issue 16: D1's bad load hid D2's 160 °F
        msg = DynamixelSensors({"D2": online(160.0)}, (NAN_LOAD,))
        rig.dog.on_event(MessageReceived("A", float(t), msg))
    assert [a.reading for a in rig.alerts("warning")] == ["dynamixel_temp_f"]
    assert rig.estops == [
        "watchdog: module A Dynamixel D2 temperature 160.0 °F over its 150 °F limit for 10 s"
    ]


def test_a_bad_field_alone_counts_toward_nothing() -> None:
    rig = Rig()
    for t in range(30):
        rig.dog.on_event(
            MessageReceived("A", float(t), DynamixelSensors({"D2": online(90.0)}, (NAN_LOAD,)))
        )
        rig.dog.on_event(MessageReceived("A", float(t), BoardSensors(None, {}, (BAD_TEMP,))))
    assert rig.events == [] and rig.estops == []


def test_a_bad_temp_or_a_mangled_rail_never_breaks_a_board_hold() -> None:
    rig = Rig()
    rig.board(0.0, temp=205.0, watts=31.0)
    mangled = BadField("MP_IN7.0 4.4 31.0", "'MP_IN7.0' ...")  # its name is lost with it
    for t in range(1, 10):
        rails = {"VBUS": (5.0, 0.2, 1.0)}
        msg = BoardSensors(None, rails, (BAD_TEMP, mangled))
        rig.dog.on_event(MessageReceived("A", float(t), msg))
    rig.dog.check(5.0)
    assert rig.estops == [
        "watchdog: module A motor power in (MP_IN) 31.0 W over its 30 W limit for 5 s"
    ]
    assert [r.value for r in rig.dog.readings()] == [205.0, 31.0]


def test_a_nan_reading_held_at_a_reset_holds_from_then() -> None:
    rig = Rig()
    for t in range(11):
        rig.board(float(t), temp=float("nan"))
    assert len(rig.estops) == 1
    rig.dog.reset(20.0)  # the sensor still reads nan: that is not safe either
    rig.dog.check(29.9)
    assert len(rig.estops) == 1
    rig.dog.check(30.0)
    assert len(rig.estops) == 2
