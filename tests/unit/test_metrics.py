"""RunMetrics against hand-computed values: every paper-claim test is scored by it.

Each case is a trace whose metrics are known in closed form, so a wrong sign of the trajectory
error, a missing or wrong beta unwrapping, or a wrong spin threshold or time fails here.
"""
import math

import numpy as np
import pytest

from iesp_autopilot.trajectory import Segment, Trajectory, bend
from iesp_scenario.metrics import RunMetrics, metrics_from_arrays

DT = 0.01


def straight(length=500.0):
    return Trajectory(0.0, 0.0, 0.0, [Segment.straight(length)])


def wrap(a):
    """The plant's beta: atan2 of the velocity, i.e. wrapped to (-pi, pi]."""
    return math.atan2(math.sin(a), math.cos(a))


def test_straight_drive_at_a_known_lateral_offset():
    """Path along +x; the car drives parallel to it at y = +0.5 m (LEFT of the path: e > 0)."""
    m = RunMetrics(straight())
    v = 20.0
    samples = [m.update(k * DT, v * k * DT, 0.5, 0.0, v, 0.0) for k in range(301)]
    assert all(s.trajectory_error == pytest.approx(0.5, abs=1e-12) for s in samples)
    assert samples[-1].s == pytest.approx(v * 3.0, abs=1e-9)
    s = m.summary()
    assert s.max_trajectory_error == pytest.approx(0.5, abs=1e-12)
    assert s.mean_trajectory_error == pytest.approx(0.5, abs=1e-12)
    assert s.max_yaw_rate_error_deg_s == 0.0 and s.max_abs_beta_deg == 0.0 and not s.spin
    assert math.isnan(s.spin_time)
    assert s.final_speed == v and s.duration == pytest.approx(3.0) and s.distance == pytest.approx(60.0)


def test_right_of_the_path_is_negative_and_the_medium_error_is_the_running_mean_of_abs():
    """Offsets +0.2, -0.4, +0.6, -0.8 m: e keeps its sign, the medium error is (1/k) sum |e_j|."""
    m = RunMetrics(straight())
    offsets = (0.2, -0.4, 0.6, -0.8)
    out = [m.update(k * DT, 1.0 + k, y, 0.0, 10.0, 0.0) for k, y in enumerate(offsets)]
    assert [o.trajectory_error for o in out] == pytest.approx(list(offsets), abs=1e-12)
    assert [o.medium_error for o in out] == pytest.approx([0.2, 0.3, 0.4, 0.5], abs=1e-12)
    s = m.summary()
    assert s.max_trajectory_error == pytest.approx(0.8) and s.mean_trajectory_error == pytest.approx(0.5)


def test_a_left_and_a_right_bend_sign_the_error_by_the_side_not_by_the_bend():
    """On an arc of radius R, a point at radius R + d from the centre is OUTSIDE the bend: right of
    a left bend (e = -d), left of a right bend (e = +d)."""
    r, d = 100.0, 0.7
    for curvature, outside_sign in ((1.0 / r, -1.0), (-1.0 / r, +1.0)):
        m = RunMetrics(Trajectory(0.0, 0.0, 0.0, bend(1.0 / curvature, 150.0)))
        cy = 1.0 / curvature  # the arc starts at (0, 0) heading +x: centre at (0, 1/kappa)
        phi = 0.6  # rad along the arc
        rr = r + d
        x, y = rr * math.sin(phi), cy - math.copysign(rr, cy) * math.cos(phi)
        sample = m.update(0.0, x, y, 0.0, 10.0, 0.0)
        assert sample.trajectory_error == pytest.approx(outside_sign * d, abs=1e-9)
        assert sample.s == pytest.approx(r * phi, abs=1e-6)


def test_yaw_rate_error_is_measured_minus_what_the_path_asks():
    """On a 100 m left arc at 20 m/s the path asks 0.2 rad/s: following it exactly is error 0;
    driving it with no yaw rate is error -0.2 rad/s, max |error| 0.2 rad/s = 11.459 deg/s."""
    r, v = 100.0, 20.0
    for yaw_rate, expected in ((v / r, 0.0), (0.0, math.degrees(v / r))):
        m = RunMetrics(Trajectory(0.0, 0.0, 0.0, bend(r, 200.0)))
        for k in range(200):
            phi = v * k * DT / r
            sample = m.update(k * DT, r * math.sin(phi), r - r * math.cos(phi), yaw_rate, v, 0.0)
            assert sample.yaw_rate_error == pytest.approx(yaw_rate - v / r, abs=1e-9)
            assert abs(sample.trajectory_error) < 1e-9
        assert m.summary().max_yaw_rate_error_deg_s == pytest.approx(expected, abs=1e-7)


@pytest.mark.parametrize("yaw_rate", [1.0, -1.3])
def test_a_car_rotating_while_moving_straight_has_beta_unwrapped_in_closed_form(yaw_rate):
    """The body turns at a constant yaw rate r while the GC keeps moving along +x: beta = -r t
    exactly (course 0 minus yaw r t). The plant reports it wrapped to +-180 deg; two full turns
    must read 720 deg, and the spin starts at the first sample with r t > 90 deg."""
    m = RunMetrics(straight())
    n = int(round(4.0 * math.pi / abs(yaw_rate) / DT))   # two full turns
    unwrapped = []
    for k in range(n + 1):
        t = k * DT
        unwrapped.append(m.update(t, 10.0 * t, 0.0, yaw_rate, 10.0, wrap(-yaw_rate * t)).beta)
    ts = np.arange(n + 1) * DT
    assert np.allclose(unwrapped, -yaw_rate * ts, atol=1e-9, rtol=0.0)
    s = m.summary()
    assert s.max_abs_beta_deg == pytest.approx(math.degrees(abs(yaw_rate) * n * DT), abs=1e-6)
    assert s.max_abs_beta_deg > 715.0
    k_spin = next(k for k in range(n + 1) if abs(yaw_rate) * k * DT > 0.5 * math.pi)
    assert s.spin and s.spin_time == pytest.approx(k_spin * DT, abs=1e-12)
    assert s.max_yaw_rate_error_deg_s == pytest.approx(math.degrees(abs(yaw_rate)))  # straight: kappa 0


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_spin_is_the_first_sample_past_90_deg(sign):
    """beta ramps at 10 deg/s, sampled at t = 0.05 + 0.1 k: |beta| passes 90 deg at 9 s, so the
    first sample past it is t = 9.05 s; a trace that reaches 89.5 deg and comes back is no spin."""
    m = RunMetrics(straight())
    for k in range(120):
        t = 0.05 + 0.1 * k
        m.update(t, t, 0.0, 0.0, 1.0, sign * math.radians(10.0 * t))
    s = m.summary()
    assert s.spin and s.spin_time == pytest.approx(9.05, abs=1e-9)
    m = RunMetrics(straight())
    for k in range(180):
        t = 0.1 * k
        m.update(t, t, 0.0, 0.0, 1.0, sign * math.radians(89.5 * math.sin(math.pi * t / 18.0)))
    s = m.summary()
    assert not s.spin and math.isnan(s.spin_time)
    assert s.max_abs_beta_deg == pytest.approx(89.5, abs=1e-9)


def test_metrics_from_arrays_is_the_same_as_feeding_samples():
    traj = Trajectory(0.0, 0.0, 0.0, bend(-100.0, 120.0, entry_length=20.0))
    t = np.arange(400) * DT
    x = 25.0 * t
    y = -0.3 * np.sin(t)
    beta = wrap_arr(3.0 * t)
    cols, summary = metrics_from_arrays(traj, t, x, y, -0.25 + 0 * t, 25.0 + 0 * t, beta)
    m = RunMetrics(traj)
    rows = [m.update(*map(float, v)) for v in zip(t, x, y, -0.25 + 0 * t, 25.0 + 0 * t, beta)]
    assert m.summary() == summary
    assert np.array_equal(cols["beta"], [r.beta for r in rows])
    assert np.allclose(cols["beta"], 3.0 * t, atol=1e-9)   # unwrapped past +-180 deg


def wrap_arr(a):
    return np.arctan2(np.sin(a), np.cos(a))
