"""RunMetrics against hand-computed values: every paper-claim test is scored by it.

Each case is a trace whose metrics are known in closed form, so a wrong sign of the trajectory
error, a missing or wrong beta unwrapping, a wrong spin threshold, speed gate or time, a wrong
heading criterion or a mistimed road departure fails here.
"""
import math

import numpy as np
import pytest

from iesp_autopilot.trajectory import Segment, Trajectory, bend
from iesp_scenario.metrics import SPIN_MIN_SPEED, RunMetrics, Summary, metrics_from_arrays

DT = 0.01
LANE, HALF = 3.5, 0.9   # m: lane edge at |e| = 1.75 - 0.9 = 0.85 m


def run_metrics(traj=None, lane_width=LANE, half_width=HALF):
    return RunMetrics(traj if traj is not None else straight(), lane_width=lane_width, half_width=half_width)


def straight(length=500.0):
    return Trajectory(0.0, 0.0, 0.0, [Segment.straight(length)])


def wrap(a):
    """The plant's beta: atan2 of the velocity, i.e. wrapped to (-pi, pi]."""
    return math.atan2(math.sin(a), math.cos(a))


def test_straight_drive_at_a_known_lateral_offset():
    """Path along +x; the car drives parallel to it at y = +0.5 m (LEFT of the path: e > 0)."""
    m = run_metrics()
    v = 20.0
    samples = [m.update(k * DT, v * k * DT, 0.5, 0.0, 0.0, v, 0.0) for k in range(301)]
    assert all(s.trajectory_error == pytest.approx(0.5, abs=1e-12) for s in samples)
    assert samples[-1].s == pytest.approx(v * 3.0, abs=1e-9)
    s = m.summary()
    assert s.max_trajectory_error == pytest.approx(0.5, abs=1e-12)
    assert s.mean_trajectory_error == pytest.approx(0.5, abs=1e-12)
    assert s.max_yaw_rate_error_deg_s == 0.0 and s.max_abs_beta_deg == 0.0 and not s.spin
    assert math.isnan(s.spin_time) and not s.heading_spin and math.isnan(s.heading_spin_time)
    # 0.5 m off the path, inside the lane edge at 0.85 m: no departure, and its excess stays 0
    assert not s.road_departure and math.isnan(s.departure_time) and s.max_departure == 0.0
    assert s.final_speed == v and s.duration == pytest.approx(3.0) and s.distance == pytest.approx(60.0)


def test_right_of_the_path_is_negative_and_the_medium_error_is_the_running_mean_of_abs():
    """Offsets +0.2, -0.4, +0.6, -0.8 m: e keeps its sign, the medium error is (1/k) sum |e_j|."""
    m = run_metrics()
    offsets = (0.2, -0.4, 0.6, -0.8)
    out = [m.update(k * DT, 1.0 + k, y, 0.0, 0.0, 10.0, 0.0) for k, y in enumerate(offsets)]
    assert [o.trajectory_error for o in out] == pytest.approx(list(offsets), abs=1e-12)
    assert [o.medium_error for o in out] == pytest.approx([0.2, 0.3, 0.4, 0.5], abs=1e-12)
    s = m.summary()
    assert s.max_trajectory_error == pytest.approx(0.8) and s.mean_trajectory_error == pytest.approx(0.5)


def test_a_left_and_a_right_bend_sign_the_error_by_the_side_not_by_the_bend():
    """On an arc of radius R, a point at radius R + d from the centre is OUTSIDE the bend: right of
    a left bend (e = -d), left of a right bend (e = +d)."""
    r, d = 100.0, 0.7
    for curvature, outside_sign in ((1.0 / r, -1.0), (-1.0 / r, +1.0)):
        m = run_metrics(Trajectory(0.0, 0.0, 0.0, bend(1.0 / curvature, 150.0)))
        cy = 1.0 / curvature  # the arc starts at (0, 0) heading +x: centre at (0, 1/kappa)
        phi = 0.6  # rad along the arc
        rr = r + d
        x, y = rr * math.sin(phi), cy - math.copysign(rr, cy) * math.cos(phi)
        sample = m.update(0.0, x, y, math.copysign(phi, curvature), 0.0, 10.0, 0.0)
        assert sample.trajectory_error == pytest.approx(outside_sign * d, abs=1e-9)
        assert sample.s == pytest.approx(r * phi, abs=1e-6)


def test_yaw_rate_error_is_measured_minus_what_the_path_asks():
    """On a 100 m left arc at 20 m/s the path asks 0.2 rad/s: following it exactly is error 0;
    driving it with no yaw rate is error -0.2 rad/s, max |error| 0.2 rad/s = 11.459 deg/s."""
    r, v = 100.0, 20.0
    for yaw_rate, expected in ((v / r, 0.0), (0.0, math.degrees(v / r))):
        m = run_metrics(Trajectory(0.0, 0.0, 0.0, bend(r, 200.0)))
        for k in range(200):
            phi = v * k * DT / r
            sample = m.update(k * DT, r * math.sin(phi), r - r * math.cos(phi), phi, yaw_rate, v, 0.0)
            assert sample.yaw_rate_error == pytest.approx(yaw_rate - v / r, abs=1e-9)
            assert abs(sample.trajectory_error) < 1e-9
        assert m.summary().max_yaw_rate_error_deg_s == pytest.approx(expected, abs=1e-7)


@pytest.mark.parametrize("yaw_rate", [1.0, -1.3])
def test_a_car_rotating_while_moving_straight_has_beta_unwrapped_in_closed_form(yaw_rate):
    """The body turns at a constant yaw rate r while the GC keeps moving along +x: beta = -r t
    exactly (course 0 minus yaw r t). The plant reports it wrapped to +-180 deg; two full turns
    must read 720 deg, and the spin starts at the first sample with r t > 90 deg."""
    m = run_metrics()
    n = int(round(4.0 * math.pi / abs(yaw_rate) / DT))   # two full turns
    unwrapped = []
    for k in range(n + 1):
        t = k * DT
        unwrapped.append(m.update(t, 10.0 * t, 0.0, wrap(yaw_rate * t), yaw_rate, 10.0, wrap(-yaw_rate * t)).beta)
    ts = np.arange(n + 1) * DT
    assert np.allclose(unwrapped, -yaw_rate * ts, atol=1e-9, rtol=0.0)
    s = m.summary()
    assert s.max_abs_beta_deg == pytest.approx(math.degrees(abs(yaw_rate) * n * DT), abs=1e-6)
    assert s.max_abs_beta_deg > 715.0
    k_spin = next(k for k in range(n + 1) if abs(yaw_rate) * k * DT > 0.5 * math.pi)
    assert s.spin and s.spin_time == pytest.approx(k_spin * DT, abs=1e-12) and s.spin_speed == 10.0
    # the body turns against the path as well: the heading criterion starts at the same sample
    assert s.heading_spin and s.heading_spin_time == s.spin_time
    assert s.max_yaw_rate_error_deg_s == pytest.approx(math.degrees(abs(yaw_rate)))  # straight: kappa 0


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_spin_is_the_first_sample_past_90_deg(sign):
    """beta ramps at 10 deg/s, sampled at t = 0.05 + 0.1 k: |beta| passes 90 deg at 9 s, so the
    first sample past it is t = 9.05 s (at 10 m/s, above the speed gate); a trace that reaches
    89.5 deg and comes back is no spin."""
    m = run_metrics()
    for k in range(120):
        t = 0.05 + 0.1 * k
        m.update(t, 10.0 * t, 0.0, 0.0, 0.0, 10.0, sign * math.radians(10.0 * t))
    s = m.summary()
    assert s.spin and s.spin_time == pytest.approx(9.05, abs=1e-9) and s.spin_speed == 10.0
    m = run_metrics()
    for k in range(180):
        t = 0.1 * k
        m.update(t, 10.0 * t, 0.0, 0.0, 0.0, 10.0, sign * math.radians(89.5 * math.sin(math.pi * t / 18.0)))
    s = m.summary()
    assert not s.spin and math.isnan(s.spin_time) and math.isnan(s.spin_speed)
    assert s.max_abs_beta_deg == pytest.approx(89.5, abs=1e-9)


def test_metrics_from_arrays_is_the_same_as_feeding_samples():
    traj = Trajectory(0.0, 0.0, 0.0, bend(-100.0, 120.0, entry_length=20.0))
    t = np.arange(400) * DT
    x = 25.0 * t
    y = -0.3 * np.sin(t)
    beta = wrap_arr(3.0 * t)
    yaw = wrap_arr(-2.0 * t)
    cols, summary = metrics_from_arrays(traj, t, x, y, yaw, -0.25 + 0 * t, 25.0 + 0 * t, beta,
                                        lane_width=LANE, half_width=HALF)
    m = run_metrics(traj)
    rows = [m.update(*map(float, v)) for v in zip(t, x, y, yaw, -0.25 + 0 * t, 25.0 + 0 * t, beta)]
    assert m.summary() == summary and summary.spin and summary.heading_spin
    assert np.array_equal(cols["beta"], [r.beta for r in rows])
    assert np.allclose(cols["beta"], 3.0 * t, atol=1e-9)   # unwrapped past +-180 deg


def beta_ramp(speed, rate_deg_s=10.0, n=200):
    """A car along +x at ``speed(t)`` whose beta ramps at ``rate_deg_s`` (samples t = 0.05 + 0.1 k):
    |beta| passes 90 deg at 9 s (first sample 9.05 s)."""
    m = run_metrics()
    x = 0.0
    for k in range(n):
        t = 0.05 + 0.1 * k
        x += 0.1 * speed(t)
        m.update(t, x, 0.0, 0.0, 0.0, speed(t), wrap(math.radians(rate_deg_s * t)))
    return m.summary()


def test_a_spin_at_walking_pace_is_no_spin_and_the_same_trace_at_speed_is():
    """The same beta ramp through 90 deg: at 1.4 m/s (walking) it is no spin (but max |beta| still
    reads it); at 20 m/s it spins at the first sample past 90 deg, 9.05 s, recorded at 20 m/s."""
    slow = beta_ramp(lambda t: 1.4)
    assert not slow.spin and math.isnan(slow.spin_time) and math.isnan(slow.spin_speed)
    assert slow.max_abs_beta_deg == pytest.approx(10.0 * 19.95, abs=1e-9)   # the ramp's end, unwrapped
    fast = beta_ramp(lambda t: 20.0)
    assert fast.spin and fast.spin_time == pytest.approx(9.05, abs=1e-9) and fast.spin_speed == 20.0
    assert fast.max_abs_beta_deg == slow.max_abs_beta_deg
    # just above and just below the gate
    assert beta_ramp(lambda t: SPIN_MIN_SPEED * 1.001).spin and not beta_ramp(lambda t: SPIN_MIN_SPEED).spin


def test_the_spin_onset_is_where_both_beta_and_the_speed_pass_their_thresholds():
    """Braking at 2 m/s^2 from 28 m/s: beta passes 90 deg at 9 s, at 28 - 2 x 9.05 = 9.9 m/s: the
    spin speed is the speed of that sample. Braking from 22 m/s the car is at 3.9 m/s then: no spin,
    though |beta| > 90 deg for the rest of the run. A car rolling backwards (beta 180 deg) that
    speeds up at 1 m/s^2 spins at the first sample above 5 m/s, t = 5.05 s."""
    s = beta_ramp(lambda t: 28.0 - 2.0 * t, n=120)
    assert s.spin and s.spin_time == pytest.approx(9.05, abs=1e-9)
    assert s.spin_speed == pytest.approx(28.0 - 2.0 * 9.05, abs=1e-12)
    s = beta_ramp(lambda t: max(22.0 - 2.0 * t, 0.0), n=150)
    assert not s.spin and s.max_abs_beta_deg > 90.0
    m = run_metrics()
    for k in range(100):
        t = 0.05 + 0.1 * k
        m.update(t, -0.5 * t * t, 0.0, 0.0, 0.0, t, math.pi)
    s = m.summary()
    assert s.spin and s.spin_time == pytest.approx(5.05, abs=1e-9) and s.spin_speed == pytest.approx(5.05)
    # heading 0 along the path while it rolls back: no heading spin
    assert not s.heading_spin


def test_the_heading_criterion_is_the_heading_against_the_path_tangent():
    """A gripping U-turn on a straight path (beta 0, the yaw turning at 20 deg/s, 10 m/s) is a
    heading spin at the first sample past 90 deg, 4.55 s, and no beta spin. Following a 100 m bend
    for 400 m (the path turns 229 deg) with the yaw on the path tangent is no heading spin; the same
    with the yaw 100 deg off the tangent is one from the first sample, but not at walking pace."""
    m = run_metrics()
    x = y = 0.0
    for k in range(80):
        t = 0.05 + 0.1 * k
        psi = math.radians(20.0 * t)
        x, y = x + 1.0 * math.cos(psi), y + 1.0 * math.sin(psi)
        m.update(t, x, y, wrap(psi), math.radians(20.0), 10.0, 0.0)
    s = m.summary()
    assert s.heading_spin and s.heading_spin_time == pytest.approx(4.55, abs=1e-9) and not s.spin
    r = 100.0
    for offset_deg, v, expected in ((0.0, 10.0, False), (100.0, 10.0, True), (100.0, 1.4, False)):
        m = run_metrics(Trajectory(0.0, 0.0, 0.0, bend(r, 400.0)))
        for k in range(400):
            phi = k / r   # one sample per metre
            m.update(0.1 * k, r * math.sin(phi), r - r * math.cos(phi), wrap(phi + math.radians(offset_deg)),
                     v / r, v, 0.0)
        s = m.summary()
        assert s.heading_spin is expected and (s.heading_spin_time == 0.0 if expected else
                                               math.isnan(s.heading_spin_time)), (offset_deg, v)
        assert not s.spin


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_a_road_departure_is_timed_where_the_lateral_ramp_crosses_the_lane_edge(side):
    """The car drifts sideways at 0.1 m/s (samples t = 0.005 + 0.01 k): its tyres' outer edge
    (half width 0.9 m) passes the edge of a 3.5 m lane when |e| = 1.75 - 0.9 = 0.85 m, at 8.5 s:
    the first sample beyond is 8.505 s; at 10 s, e = 1.0005 m, the excess is 0.1505 m. The same
    drift in a 4.5 m lane (edge 1.35 m) never departs."""
    for lane, t_dep, excess in ((LANE, 8.505, 0.1 * 10.005 - 0.85), (4.5, math.nan, 0.0)):
        m = run_metrics(lane_width=lane)
        for k in range(1001):
            t = 0.005 + 0.01 * k
            m.update(t, 20.0 * t, side * 0.1 * t, 0.0, 0.0, 20.0, 0.0)
        s = m.summary()
        assert s.road_departure is (not math.isnan(t_dep))
        assert (math.isnan(s.departure_time) if math.isnan(t_dep) else s.departure_time == pytest.approx(t_dep, abs=1e-9))
        assert s.max_departure == pytest.approx(excess, abs=1e-9)
        assert s.max_trajectory_error == pytest.approx(0.1 * 10.005, abs=1e-9)


def test_the_saloon_departs_at_its_own_width():
    """With the shipped car's half width (max track 1.552 m + tyre 0.205 m, halved: 0.8785 m), a
    3.5 m lane's edge is at |e| = 0.8715 m: 0.87 m is inside, 0.873 m out by 1.5 mm; a lane narrower
    than the car is refused."""
    from iesp_common.config import config_file
    from iesp_vehicle_sim.params import load_vehicle_params
    half = load_vehicle_params(config_file("iesp_vehicle_sim", "saloon.yaml")).half_width
    assert half == pytest.approx(0.5 * (1.552 + 0.205), abs=1e-12)
    for e, expected in ((0.87, 0.0), (0.873, 0.873 - 0.8715)):
        m = run_metrics(half_width=half)
        m.update(0.0, 5.0, -e, 0.0, 0.0, 20.0, 0.0)
        assert m.summary().max_departure == pytest.approx(expected, abs=1e-12)
        assert m.summary().road_departure is (expected > 0.0)
    with pytest.raises(ValueError, match="must exceed the car's width"):
        run_metrics(lane_width=1.7, half_width=half)


def test_a_summary_record_round_trips_through_json_nulls():
    """summary.json holds null for nan: Summary.from_record reads it back to the same Summary."""
    s = beta_ramp(lambda t: 1.4)
    rec = {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in s.as_dict().items()}
    back = Summary.from_record(rec)
    assert all((a == b) or (math.isnan(a) and math.isnan(b)) for a, b in zip(back.as_dict().values(), s.as_dict().values()))
    assert "no" in back.format() and "spin no" in back.format()


def wrap_arr(a):
    return np.arctan2(np.sin(a), np.cos(a))
