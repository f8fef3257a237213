"""Yaw-moment dispenser eq. 18-22: signs, wheel choice, realised moment."""
import math
import pytest

from iesp_common.constants import G
from iesp_common.loads import LoadParams, wheel_loads
from iesp_common.wheels import FL, FR, RL, RR
from iesp_controller.dispenser import dispense, yaw_moment

LP = LoadParams(mass=1500, h_g=0.55, lf=1.2, lr=1.5, track=1.5, k_roll_ratio=1.5)
TF, TR, RW = 1.5, 1.5, 0.31


@pytest.mark.parametrize("ax,ay", [(0.0, 0.0), (-3.0, 4.0), (1.0, -6.0)])
def test_positive_moment_brakes_front_left_and_splits_rear(ax, ay):
    loads = wheel_loads(ax, ay, LP)
    t = dispense(1000.0, loads, TF, TR, RW)
    assert t[FL] > 0 and t[FR] == 0.0
    assert t[RL] > 0 and t[RR] == pytest.approx(-t[RL])
    tot = sum(loads)
    assert t[FL] == pytest.approx(2 * RW / TF * (loads[FL] + loads[FR]) / tot * 1000.0)   # eq. 18, 21
    assert t[RL] - t[RR] == pytest.approx(2 * RW / TR * (loads[RL] + loads[RR]) / tot * 1000.0)  # eq. 19, 22
    assert yaw_moment(t, TF, TR, RW) == pytest.approx(1000.0)   # CCW, as requested


def test_negative_moment_brakes_front_right_and_mirrors_rear():
    loads = wheel_loads(-2.0, 3.0, LP)
    t = dispense(-1500.0, loads, TF, TR, RW)
    assert t[FR] > 0 and t[FL] == 0.0
    assert t[RR] > 0 and t[RL] == pytest.approx(-t[RR])
    assert yaw_moment(t, TF, TR, RW) == pytest.approx(-1500.0)


def test_zero_moment_no_brake():
    assert dispense(0.0, wheel_loads(0, 0, LP), TF, TR, RW) == [0.0] * 4


def test_braking_left_wheel_is_counter_clockwise():
    # ISO 8855: a brake force on a left wheel (y > 0) points to -x: M_z = -y F_x > 0
    assert yaw_moment([100.0, 0, 0, 0], TF, TR, RW) > 0
    assert yaw_moment([0, 100.0, 0, 0], TF, TR, RW) < 0


@pytest.mark.parametrize("ax, ay", [(0.0, 3.38e305), (0.0, -1e308), (1e308, 0.0), (-1e308, 1e308)])
def test_a_huge_finite_acceleration_gives_loads_within_the_weight_and_a_finite_command(ax, ay):
    """Found by fuzzing (tests/unit/test_fuzz_controller.py): an a_y of 3.4e305 m/s^2 made the roll
    transfer inf and the front split inf - inf = NaN; the rear brake deltas of any yaw moment were
    NaN. Now a load is clipped to [0, m g] (a NaN one to 0)."""
    loads = wheel_loads(ax, ay, LP)
    assert all(0.0 <= f <= LP.mass * G for f in loads), loads
    torques = dispense(-7443.7, loads, TF, TR, RW)
    assert all(math.isfinite(t) for t in torques), torques
    if sum(loads) > 0.0:     # (every load can be 0 here: then no command)
        assert yaw_moment(torques, TF, TR, RW) == pytest.approx(-7443.7)
