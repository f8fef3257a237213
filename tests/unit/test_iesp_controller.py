"""Iesp / NoControl / LinearEsc pipeline: signs, swap-in contract, NaN safety, beta estimator."""
import math

import numpy as np
import pytest

from iesp_common.signals import DriverInput, EspCommand, EspDiagnostics, Sensors
from iesp_common.wheels import FL, FR, RL, RR
from iesp_common.controllers import make_controller
from iesp_controller.iesp import Iesp
from iesp_controller.pipeline import NoControl, load_config

CFG = load_config()
RW = CFG["vehicle"]["wheel_radius"]


def sensors(v=25.0, yaw=0.0, ax=0.0, ay=None, steer=0.0):
    ay = v * yaw if ay is None else ay
    t = CFG["vehicle"]["track_front"] / 2
    w = ((v - yaw * t) / RW, (v + yaw * t) / RW, (v - yaw * t) / RW, (v + yaw * t) / RW)
    return Sensors(yaw_rate=yaw, ax=ax, ay=ay, wheel_speeds=w, road_wheel_angle=steer)


@pytest.mark.parametrize("kind", ["iesp", "linear"])
def test_too_much_ccw_yaw_gives_clockwise_moment_on_right_wheels(kind):
    c = make_controller(kind, CFG)
    # driver straight ahead, car yawing CCW at 0.3 rad/s: e_psi_dot > 0 -> dM < 0 -> brake FR
    for _ in range(3):
        cmd, diag = c.step(sensors(yaw=0.3, ay=0.0), DriverInput(), 0.005)
    assert diag.e_psi_dot > 0
    assert cmd.delta_m_yaw < 0
    assert cmd.brake_delta[FR] > 0 and cmd.brake_delta[FL] == 0
    assert cmd.brake_delta[RR] > 0 > cmd.brake_delta[RL]


def test_iesp_mirror_symmetry():
    a, b = Iesp(CFG), Iesp(CFG)
    for _ in range(20):
        ca, da = a.step(sensors(yaw=0.2, ay=3.0), DriverInput(road_wheel_angle=0.02), 0.005)
        cb, db = b.step(sensors(yaw=-0.2, ay=-3.0), DriverInput(road_wheel_angle=-0.02), 0.005)
    assert ca.delta_m_yaw == pytest.approx(-cb.delta_m_yaw)
    assert da.beta_est == pytest.approx(-db.beta_est)


def test_torque_cut_beyond_adherence_limit():
    c = Iesp(CFG)
    # 30 m/s, 0.15 rad steer: |eq.10| = 0.87 rad/s >> limit 0.29: Limit large -> 95 %
    cmd, diag = c.step(sensors(v=30.0, yaw=0.25), DriverInput(road_wheel_angle=0.15, throttle=1), 0.005)
    assert diag.limit > 0.2
    assert cmd.engine_torque_cut == pytest.approx(95.0)
    cmd, diag = Iesp(CFG).step(sensors(v=20.0, yaw=0.05), DriverInput(road_wheel_angle=0.01), 0.005)
    assert cmd.engine_torque_cut == 0.0


def test_no_control_passes_nothing_but_fills_diagnostics():
    c = NoControl(CFG)
    cmd, diag = c.step(sensors(yaw=0.5, ay=0.0), DriverInput(), 0.005)
    assert cmd == EspCommand()
    assert diag.e_psi_dot == pytest.approx(0.5) and diag.v_est == pytest.approx(25.0)


@pytest.mark.parametrize("kind", ["iesp", "none", "linear"])
@pytest.mark.parametrize("field", ["yaw_rate", "ay"])
def test_nan_critical_sensor_gives_zero_command_and_flag(kind, field):
    c = make_controller(kind, CFG)
    c.step(sensors(yaw=0.3), DriverInput(), 0.005)
    s = sensors(yaw=0.3)
    setattr(s, field, math.nan)
    cmd, diag = c.step(s, DriverInput(), 0.005)
    assert cmd == EspCommand()
    assert f"{field}_nan" in diag.flags and "command_zeroed" in diag.flags


def test_other_bad_inputs_never_raise_and_are_flagged():
    c = Iesp(CFG)
    s = sensors(yaw=0.1)
    s.wheel_speeds = (math.nan, 80.0, math.inf, 80.0)
    s.ax = math.nan
    cmd, diag = c.step(s, DriverInput(road_wheel_angle=math.nan), math.nan)
    assert all(math.isfinite(t) for t in cmd.brake_delta) and math.isfinite(cmd.engine_torque_cut)
    for f in ("dt_nan", "ax_nan", "road_wheel_angle_cmd_nan", "wheel_speed_0_nan", "wheel_speed_2_nan"):
        assert f in diag.flags
    cmd, diag = c.step(Sensors(wheel_speeds=None), DriverInput(), -1.0)
    assert "wheel_speeds_invalid" in diag.flags and "dt_nonpositive" in diag.flags
    # huge errors saturate the fuzzy inputs: reported, moment bounded
    cmd, diag = Iesp(CFG).step(sensors(yaw=5.0, ay=0.0), DriverInput(), 0.005)
    assert "delta_m_yaw_fis_saturated" in diag.flags and abs(cmd.delta_m_yaw) <= 5000.0


def test_low_speed_is_off():
    cmd, diag = Iesp(CFG).step(sensors(v=1.0, yaw=0.5), DriverInput(), 0.005)
    assert cmd == EspCommand() and "low_speed" in diag.flags


def _bicycle_run(yaw_offset=0.0, t_end=8.0, dt=0.005):
    """Linear single-track truth (C_r as calibrated, C_f softer), sine steer at 25 m/s."""
    m, iz, lf, lr, v = 1500.0, 2500.0, 1.2, 1.5, 25.0
    cf, cr = 100000.0, CFG["vehicle"]["cornering_stiffness_rear"]
    vy = r = 0.0
    c = NoControl(CFG)
    errs = []
    for k in range(int(t_end / dt)):
        t = k * dt
        delta = 0.03 * math.sin(2 * math.pi * 0.5 * t)
        af = delta - (vy + lf * r) / v
        ar = -(vy - lr * r) / v
        fyf, fyr = cf * af, cr * ar
        vy_dot = (fyf + fyr) / m - v * r
        r_dot = (lf * fyf - lr * fyr) / iz
        ay = vy_dot + v * r
        _, diag = c.step(sensors(v=v, yaw=r + yaw_offset, ay=ay, steer=delta),
                         DriverInput(road_wheel_angle=delta), dt)
        vy += vy_dot * dt
        r += r_dot * dt
        if t > 1.0:
            errs.append(diag.beta_est - vy / v)
    return np.abs(errs).max()


def test_beta_estimator_against_ground_truth():
    assert _bicycle_run() < math.radians(0.3)
    # a 0.5 deg/s yaw-rate offset stays bounded (no integrator drift)
    assert _bicycle_run(yaw_offset=math.radians(0.5)) < math.radians(1.0)


def test_dataclass_contract():
    cmd, diag = Iesp(CFG).step(sensors(), DriverInput(), 0.005)
    assert isinstance(cmd, EspCommand) and isinstance(diag, EspDiagnostics)
    assert len(cmd.brake_delta) == 4 and diag.flags == ()


def test_iesp_passive_inside_activation_dead_band():
    """Errors inside the activation bands (normal cornering: |e_beta| < 0.01 rad, |e_psi_dot| <
    0.04 rad/s, Limit < 0.1 rad/s) give exactly no moment, no brake and no torque cut."""
    a = CFG["activation"]
    c = Iesp(CFG)
    v, steer = 25.0, 0.02
    for _ in range(5):
        cmd, diag = c.step(sensors(v=v, yaw=0.0), DriverInput(road_wheel_angle=steer), 0.005)
    tgt = diag.psi_dot_target
    c = Iesp(CFG)
    for _ in range(5):
        cmd, diag = c.step(sensors(v=v, yaw=tgt + 0.5 * a["psi_dot_err"]), DriverInput(road_wheel_angle=steer), 0.005)
    assert abs(diag.e_beta) < a["beta_err"] and abs(diag.e_psi_dot) < a["psi_dot_err"]
    assert cmd == EspCommand()


def test_the_shipped_calibration_is_the_calibration_tools_output_over_the_hand_one():
    """``Iesp()`` / ``LinearEsc()`` and the registry's default are the calibrated files (issue 17:
    the targets are measured on the shipped calibration), which differ from the hand ones; a
    calibration without a ``linear_esc`` block takes the shipped gains."""
    from iesp_common import controllers
    from iesp_common.config import read_yaml
    from iesp_controller.iesp import ActivationParams
    from iesp_controller.linear_esc import LINEAR_CALIBRATED, LinearEsc
    from iesp_controller.pipeline import IESP_CALIBRATED
    cal = read_yaml(IESP_CALIBRATED)
    assert Iesp().cfg == controllers.calibration("iesp") == {**CFG, **cal}
    assert Iesp().activation == ActivationParams.from_config(cal) != ActivationParams.from_config(CFG)
    assert Iesp().dm_max == cal["control"]["delta_m_yaw_max"] != CFG["control"]["delta_m_yaw_max"]
    gains = {k: float(v) for k, v in read_yaml(LINEAR_CALIBRATED)["linear_esc"].items()}
    hand = {k: float(v) for k, v in load_config(LINEAR_CALIBRATED.with_name("linear_esc.yaml"))["linear_esc"].items()}
    assert LinearEsc().g == gains != hand
    assert LinearEsc(CFG).g == gains
    assert LinearEsc().cfg == controllers.calibration("linear")
