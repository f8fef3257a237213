"""Loads eq. 4-8 (hand computation) and the brake distributor."""
import pytest

from iesp_common.constants import G
from iesp_common.loads import LoadParams, wheel_loads
from iesp_common.wheels import FL, FR, RL, RR
from iesp_abs.distributor import add_corrective, cap_torques, driver_torques

FS = 1500 * G * 1.5 / 2.7 / 2  # static front wheel load, N
RS = 1500 * G * 1.2 / 2.7 / 2  # static rear wheel load, N
LP = LoadParams(mass=1500, h_g=0.55, lf=1.2, lr=1.5, track=1.5, k_roll_ratio=1.5)


def test_static_loads():
    fz = wheel_loads(0.0, 0.0, LP)
    # front axle m g lr / l = 1500*9.80665*1.5/2.7 = 8172.2 N, rear 6537.8 N
    assert fz[FL] == pytest.approx(FS) and fz[FR] == pytest.approx(FS)
    assert fz[RL] == pytest.approx(RS) and fz[RR] == pytest.approx(RS)


def test_braking_in_left_bend_hand_computed():
    ax, ay = -5.0, 4.0
    # eq. 5: dFv = 1500*(-5)*0.55/2.7 = -1527.78 (axle) -> front +763.89 per wheel
    # eq. 6: dFroll = 1500/1.5*0.55*4 = 2200; eq. 7: rear = 2200/2.5 = 880; eq. 8: front = 1320
    fz = wheel_loads(ax, ay, LP)
    assert fz[FL] == pytest.approx(FS + 763.888889 - 1320.0)
    assert fz[FR] == pytest.approx(FS + 763.888889 + 1320.0)
    assert fz[RL] == pytest.approx(RS - 763.888889 - 880.0)
    assert fz[RR] == pytest.approx(RS - 763.888889 + 880.0)
    assert sum(fz) == pytest.approx(1500 * G)
    # moment balance: pitch m ax h = -(front - rear axle change) l, roll m ay h = sum dF * track
    assert (fz[FR] - fz[FL] + fz[RR] - fz[RL]) / 2 * 1.5 == pytest.approx(1500 * 4.0 * 0.55)


def test_wheel_lift_clipped():
    fz = wheel_loads(0.0, 30.0, LP)
    assert fz[FL] == 0.0 and fz[RL] == 0.0


def test_driver_torque_is_load_proportional():
    fz = wheel_loads(-6.0, 0.0, LP)
    t = driver_torques(0.5, fz, 6000.0)
    assert sum(t) == pytest.approx(3000.0)
    assert t[FL] / t[RL] == pytest.approx(fz[FL] / fz[RL])
    assert driver_torques(0.0, fz, 6000.0) == [0.0] * 4


def test_corrective_reduction_moved_to_other_wheel_of_axle():
    base = [100.0, 100.0, 50.0, 50.0]
    out = add_corrective(base, [0.0, 300.0, 120.0, -120.0])
    assert out[FR] == 400.0 and out[FL] == 100.0
    assert out[RR] == 0.0 and out[RL] == pytest.approx(50 + 120 + 70)   # 70 N m unrealisable on RR
    assert min(add_corrective([0.0] * 4, [0.0, 0.0, 80.0, -80.0])) == 0.0


def test_cap():
    flags = []
    fz = [4000.0] * 4
    out = cap_torques([5000.0, 100.0, 3000.0, 0.0], fz, 1.1, 0.31, [2500.0, 2500.0, 1500.0, 1500.0], flags)
    assert out == [pytest.approx(1364.0), 100.0, pytest.approx(1364.0), 0.0]
    assert flags == ["brake_0_capped", "brake_2_capped"]
