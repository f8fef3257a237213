"""Abs.step: safe outputs for bad inputs, torque cut, corrective brake, slip option."""
import math

import pytest

from iesp_common.constants import G
from iesp_common.signals import DriverInput, EspCommand, Sensors
from iesp_common.wheels import FL, FR, RL, RR
from iesp_abs.abs import Abs, load_config
from iesp_abs.modulator import wheel_slip

CFG = load_config()
RW = CFG["vehicle"]["wheel_radius"]


def rolling(v=20.0):
    return Sensors(wheel_speeds=(v / RW,) * 4)


def test_pedal_brakes_and_throttle_cut():
    a = Abs(CFG)
    act = a.step(rolling(), DriverInput(brake_pedal=0.3, throttle=0.8), EspCommand(engine_torque_cut=30.0), 0.005)
    assert sum(act.brake_torque) == pytest.approx(0.3 * CFG["brakes"]["pedal_torque"])
    assert act.throttle == pytest.approx(0.8 * 0.7)
    assert act.flags == ()


def test_corrective_brake_added_without_pedal():
    a = Abs(CFG)
    act = a.step(rolling(), DriverInput(), EspCommand(brake_delta=(300.0, 0.0, 100.0, -100.0)), 0.005)
    assert act.brake_torque[FL] == pytest.approx(300.0)
    assert act.brake_torque[RL] == pytest.approx(200.0) and act.brake_torque[RR] == 0.0


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_nan_pedal_or_command_gives_no_brake(bad):
    a = Abs(CFG)
    act = a.step(rolling(), DriverInput(brake_pedal=bad, throttle=bad),
                 EspCommand(brake_delta=(bad, bad, 0.0, 0.0), engine_torque_cut=bad), 0.005)
    assert act.brake_torque == (0.0, 0.0, 0.0, 0.0) and act.throttle == 0.0
    for f in ("brake_pedal_nan", "brake_delta_0_nan", "engine_torque_cut_nan"):
        assert f in act.flags


def test_nan_sensors_never_raise():
    a = Abs(CFG)
    a.step(rolling(), DriverInput(brake_pedal=0.5), EspCommand(), 0.005)
    s = Sensors(ax=math.nan, ay=math.nan, yaw_rate=math.nan, wheel_speeds=(math.nan, 60.0, 60.0, 60.0))
    act = a.step(s, DriverInput(brake_pedal=0.5), EspCommand(brake_delta=None), math.nan)
    assert all(math.isfinite(t) and t >= 0 for t in act.brake_torque)
    assert {"ax_nan", "ay_nan", "wheel_speed_0_nan", "brake_delta_invalid", "dt_nan"} <= set(act.flags)
    act = a.step(Sensors(wheel_speeds="x"), DriverInput(), EspCommand(), 0.005)
    assert "wheel_speeds_invalid" in act.flags


def test_a_huge_finite_lateral_acceleration_gives_finite_torques():
    """Found by fuzzing (tests/unit/test_fuzz_abs.py): a_y = 3.4e305 m/s^2 made one wheel's load inf
    (iesp_common.loads), the driver's share of it 0 * inf = NaN and that wheel's torque NaN."""
    a = Abs(CFG)
    for ay in (3.38e305, -1e308):
        act = a.step(Sensors(ay=ay, wheel_speeds=(20.0 / RW,) * 4), DriverInput(brake_pedal=0.5), EspCommand(), 0.005)
        assert all(math.isfinite(t) and 0.0 <= t <= m for t, m in zip(act.brake_torque, CFG["brakes"]["max_torque"]))
        assert all(0.0 <= f <= CFG["vehicle"]["mass"] * G for f in a.diagnostics.loads)


def test_locked_wheel_is_released():
    a = Abs(CFG)
    v = 20.0
    for _ in range(40):   # braking hard, front-left wheel stopped: its factor must drop
        s = Sensors(ax=-7.0, wheel_speeds=(0.0, v / RW, v / RW, v / RW))
        a.step(s, DriverInput(brake_pedal=1.0), EspCommand(), 0.005)
        v -= 7.0 * 0.005
    d = a.diagnostics
    assert d.slip[FL] > 0.9 and d.factor[FL] < 0.2 and d.factor[FR] == 1.0


def test_true_slip_only_behind_option():
    a = Abs(CFG)
    assert not a.use_true_slip
    a.step(rolling(), DriverInput(brake_pedal=0.2), EspCommand(), 0.005, true_slip=[0.5] * 4)
    assert a.diagnostics.slip == pytest.approx((0.0,) * 4, abs=1e-9)
    cfg = load_config()
    cfg["modulator"]["use_true_slip"] = True
    b = Abs(cfg)
    b.step(rolling(), DriverInput(brake_pedal=0.2), EspCommand(), 0.005, true_slip=[0.5] * 4)
    assert b.diagnostics.slip == (0.5,) * 4


def test_slip_estimate_corrects_for_yaw_rate():
    v, yaw, ht = 20.0, 0.4, (0.75, 0.75, 0.75, 0.75)
    w = [(v - yaw * 0.75) / RW, (v + yaw * 0.75) / RW] * 2
    assert wheel_slip(w, v, yaw, 0.0, RW, ht) == pytest.approx([0.0] * 4, abs=1e-12)
