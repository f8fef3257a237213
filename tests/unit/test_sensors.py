"""Sensor imperfections: seeded (repeatable) white noise with the asked deviation, constant bias."""
import math
import statistics

import pytest

from iesp_vehicle_sim.model import Sensors
from iesp_vehicle_sim.sensors import SensorModel, SensorNoise

IDEAL = Sensors(t=0.0, yaw_rate=0.1, roll_rate=0.0, pitch_rate=0.0, ax=-1.0, ay=5.0, az=9.8,
                wheel_speeds=(80.0, 80.0, 80.0, 80.0), road_wheel_angle=0.02)


def test_ideal_by_default():
    assert SensorModel(SensorNoise()).measure(IDEAL) is IDEAL


def test_seeded_noise_is_repeatable_and_has_the_asked_statistics():
    noise = SensorNoise(yaw_rate_std=0.01, yaw_rate_bias=0.02, accel_std=0.2, ay_bias=-0.3, wheel_speed_std=0.5)
    first = SensorModel(noise, seed=7).measure(IDEAL)
    m1, m2 = SensorModel(noise, seed=7), SensorModel(noise, seed=7)
    s1 = [m1.measure(IDEAL) for _ in range(4000)]
    s2 = [m2.measure(IDEAL) for _ in range(4000)]
    assert s1 == s2 and s1[0] == first
    assert s1 != [SensorModel(noise, seed=8).measure(IDEAL) for _ in range(4000)]
    yaw = [s.yaw_rate - IDEAL.yaw_rate for s in s1]
    ay = [s.ay - IDEAL.ay for s in s1]
    assert statistics.mean(yaw) == pytest.approx(0.02, abs=4 * 0.01 / math.sqrt(4000))
    assert statistics.stdev(yaw) == pytest.approx(0.01, rel=0.05)
    assert statistics.mean(ay) == pytest.approx(-0.3, abs=4 * 0.2 / math.sqrt(4000))
    assert statistics.stdev([s.wheel_speeds[3] for s in s1]) == pytest.approx(0.5, rel=0.05)
    assert all(s.road_wheel_angle == IDEAL.road_wheel_angle for s in s1)  # steering_std = 0


def test_bad_noise_is_refused():
    with pytest.raises(ValueError, match="'accel_std' = -0.1"):
        SensorNoise(accel_std=-0.1)
    with pytest.raises(ValueError, match="'ax_bias' = nan"):
        SensorNoise(ax_bias=float("nan"))
