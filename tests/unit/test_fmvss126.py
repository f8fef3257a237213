"""The FMVSS 126 scoring against synthetic signals with known answers (the step-steer metrics:
test_step_steer.py), and the phaseless filter against scipy's filtfilt of the same design."""
import math

import numpy as np
import pytest
from scipy import signal

from iesp_scenario import fmvss126 as reg

FS = 200.0          # Hz, the control rate of the scenarios (T = 5 ms)
T = np.arange(0.0, 8.0 + 1e-9, 1.0 / FS)


def sine_with_dwell(t, t0, a, f=0.7, dwell=0.5):
    from iesp_autopilot.steering_robot import sine_with_dwell as swd
    return np.array([swd(x, t0, a, f, dwell) for x in t])


@pytest.mark.parametrize("cutoff", [reg.STEERING_FILTER_HZ, reg.MOTION_FILTER_HZ])
def test_the_phaseless_filter_is_scipys_filtfilt_of_the_same_butterworth(cutoff):
    rng = np.random.default_rng(7)
    x = 0.4 + np.sin(2 * np.pi * 0.7 * T) + 0.2 * rng.standard_normal(T.size)
    b, a = signal.butter(reg.FILTER_ORDER, cutoff / (FS / 2))
    want = signal.filtfilt(b, a, x)
    got = reg.phaseless_lowpass(x, FS, cutoff)
    assert np.max(np.abs(got - want)) < 1e-8
    # and it filters: white noise keeps about sqrt(cutoff / (FS / 2)) of its deviation (0.32 at 10 Hz),
    # the 0.7 Hz sine is kept without phase lag
    assert np.std(got - (0.4 + np.sin(2 * np.pi * 0.7 * T))) < 0.4 * np.std(x - (0.4 + np.sin(2 * np.pi * 0.7 * T)))


def test_beginning_of_steer_is_the_5_degree_instant_in_the_steer_direction():
    rate = math.radians(50.0)                      # 50 deg/s from t = 1 s: 5 deg at 1.1 s
    swa = np.where(T > 1.0, rate * (T - 1.0), 0.0)
    assert reg.beginning_of_steer(T, swa, 1.0) == pytest.approx(1.1, abs=1e-9)
    assert reg.beginning_of_steer(T, -swa, -1.0) == pytest.approx(1.1, abs=1e-9)
    with pytest.raises(reg.ScoringError):
        reg.beginning_of_steer(T, -swa, 1.0)       # a steer to the right never reaches +5 deg


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_completion_of_steer_of_the_sine_with_dwell_is_its_return_to_zero(direction):
    swa = direction * sine_with_dwell(T, 1.0, math.radians(100.0))
    bos = reg.beginning_of_steer(T, swa, direction)
    assert bos == pytest.approx(1.0 + math.asin(5.0 / 100.0) / (2 * math.pi * 0.7), abs=1e-4)
    # the samples' linear interpolant returns to zero at the first sample past the end (within one)
    assert reg.completion_of_steer(T, swa, direction, bos) == pytest.approx(1.0 + 1 / 0.7 + 0.5, abs=1.0 / FS)


def test_yaw_rate_ratios_of_a_trace_whose_ratios_are_known():
    """A yaw-rate trace: a first lobe with the steer, then a reversed peak of 30 deg/s at 2.2 s,
    then a decay through known values: at COS + 1.000 s exactly 0.3 of the peak, at COS + 1.750 s 0.1."""
    swa = sine_with_dwell(T, 1.0, math.radians(100.0))
    cos = reg.completion_of_steer(T, swa, 1.0)
    peak = math.radians(30.0)
    knots_t = [0.0, 1.0, 1.6, 2.2, cos + 1.0, cos + 1.75, 8.0]
    knots_r = [0.0, 0.0, 0.5 * peak, -peak, -0.3 * peak, -0.1 * peak, 0.0]
    r = np.interp(T, knots_t, knots_r)
    bos = reg.beginning_of_steer(T, swa, 1.0)
    t_pk, pk = reg.yaw_rate_peak(T, r, swa, 1.0, bos)
    assert (t_pk, pk) == (pytest.approx(2.2, abs=1e-9), pytest.approx(peak))
    r1, r2 = reg.yaw_rate_ratios(T, r, 1.0, reg.completion_of_steer(T, swa, 1.0, bos), pk)
    assert (r1, r2) == (pytest.approx(0.3, abs=1e-9), pytest.approx(0.1, abs=1e-9))
    # mirrored (first steer to the right): the same ratios
    t_pk, pk = reg.yaw_rate_peak(T, -r, -swa, -1.0)
    assert reg.yaw_rate_ratios(T, -r, -1.0, reg.completion_of_steer(T, -swa, -1.0), pk) == \
        (pytest.approx(0.3, abs=1e-9), pytest.approx(0.1, abs=1e-9))


def test_a_spinning_car_has_no_local_peak_and_its_ratio_is_near_one():
    swa = sine_with_dwell(T, 1.0, math.radians(200.0))
    r = np.where(T > 1.9, -np.minimum(3.0 * (T - 1.9), 3.0), 0.0)   # turns away ever faster, then holds
    t_pk, pk = reg.yaw_rate_peak(T, r, swa, 1.0)
    r1, r2 = reg.yaw_rate_ratios(T, r, 1.0, reg.completion_of_steer(T, swa, 1.0), pk)
    assert pk == pytest.approx(3.0) and r1 == pytest.approx(1.0) and r2 == pytest.approx(1.0)


def test_lateral_displacement_of_a_known_acceleration_in_closed_form():
    """a_y = a0 + a1 (t - BOS): y = a0 tau^2 / 2 + a1 tau^3 / 6 exactly (the integration is exact
    for an acceleration linear between samples, the ends interpolated); a sine to 1e-4 of itself."""
    bos = 1.2345
    a0, a1 = 2.0, 3.0
    ay = a0 + a1 * (T - bos)
    tau = reg.DISPLACEMENT_TIME
    assert reg.lateral_displacement(T, ay, bos) == pytest.approx(a0 * tau ** 2 / 2 + a1 * tau ** 3 / 6, rel=1e-12)
    w = 2 * math.pi * 0.7
    ay = 5.0 * np.sin(w * (T - bos))
    want = 5.0 * (tau / w - math.sin(w * tau) / w ** 2)
    assert reg.lateral_displacement(T, ay, bos) == pytest.approx(want, rel=1e-4)   # sampling at 5 ms


def test_A_is_the_angle_at_0p3_g_of_a_linear_response_within_the_regression_window():
    """swa = 20 deg + 9 deg per m/s^2 of a_y within 0.1-0.375 g: A = 20 + 9 * 0.3 g deg; samples
    outside the window (a curving response past it) do not count."""
    ay = np.linspace(0.0, 0.6 * reg.G, 2000)
    swa = np.radians(20.0 + 9.0 * ay)
    swa = np.where(ay > 0.375 * reg.G, swa + np.radians(40.0) * (ay - 0.375 * reg.G) ** 2, swa)
    assert math.degrees(reg.steering_at(swa, ay)) == pytest.approx(20.0 + 9.0 * 0.3 * reg.G, rel=1e-9)
    assert math.degrees(reg.steering_at(-swa, -ay)) == pytest.approx(20.0 + 9.0 * 0.3 * reg.G, rel=1e-9)
    with pytest.raises(reg.ScoringError, match="regression window"):
        reg.steering_at(swa[ay < 0.05 * reg.G], ay[ay < 0.05 * reg.G])


@pytest.mark.parametrize("a_deg, first, last, n", [(20.0, 30.0, 270.0, 25), (45.0, 67.5, 292.5, 11),
                                                   (50.0, 75.0, 300.0, 10)])
def test_the_series_runs_from_1p5A_in_0p5A_steps_to_the_greater_of_6p5A_and_270_deg_at_most_300(a_deg, first,
                                                                                             last, n):
    amps = [math.degrees(x) for x in reg.series_amplitudes(math.radians(a_deg))]
    assert amps[0] == pytest.approx(first) and amps[-1] == pytest.approx(last) and len(amps) == n
    assert all(b - a <= 0.5 * a_deg + 1e-9 for a, b in zip(amps, amps[1:]))


def test_score_of_a_stable_and_of_an_unstable_synthetic_run():
    """The whole scoring on raw channels: a car whose yaw rate follows the steer with a lag
    settles (PASS), one that keeps yawing fails both ratios; a displacement from a constant
    2.5 m/s^2 lateral acceleration over the 1.07 s is 1.43 m, below 1.83 m (FAIL at 5A)."""
    a = math.radians(20.0)
    amp = 5.0 * a
    swa = sine_with_dwell(T, 1.0, amp)
    lag = 0.15
    r_ok = 0.25 * np.interp(T - lag, T, swa)             # yaw rate follows the steer, rad/s
    ay = np.where(T > 1.0, 2.5, 0.0)
    s = reg.score_sine_with_dwell(T, swa, r_ok, ay, 1.0, amp, a, 1.0)
    assert s.pass_1000 and s.pass_1750 and s.judged_displacement
    assert s.displacement == pytest.approx(2.5 * 1.07 ** 2 / 2, abs=0.05) and s.pass_displacement is False
    assert not s.passed
    r_bad = np.where(T > 2.0, -0.5, r_ok)                # keeps turning after the reversal
    s = reg.score_sine_with_dwell(T, swa, r_bad, ay, 1.0, 4.0 * a, a, 1.0)
    assert not s.pass_1000 and not s.pass_1750 and s.pass_displacement is None


def test_the_roll_correction_removes_the_gravity_a_rolled_accelerometer_reads():
    """A body rolled by phi at rest reads ay = g sin(phi), az = g cos(phi): corrected, 0; turning
    at a = 5 m/s^2 rolled by phi: ay = a cos + g sin, az = -a sin + g cos -> a again."""
    phi, a = math.radians(4.0), 5.0
    assert reg.roll_corrected(reg.G * math.sin(phi), reg.G * math.cos(phi), phi) == pytest.approx(0.0, abs=1e-12)
    ay, az = a * math.cos(phi) + reg.G * math.sin(phi), -a * math.sin(phi) + reg.G * math.cos(phi)
    assert reg.roll_corrected(ay, az, phi) == pytest.approx(a, rel=1e-12)
    assert reg.roll_corrected(ay, az, 0.0) != pytest.approx(a, rel=1e-3)     # uncorrected, 14 % off here


def test_crossing_interpolates_and_starts_at_after():
    """The first reaching of a level, linear between samples; ``after`` starts the search there (and
    a signal already at the level at ``after`` crosses at that sample); never reached: refused."""
    t, x = [0.0, 1.0, 2.0, 3.0, 4.0], [0.0, 1.0, 3.0, 0.0, 4.0]
    assert reg.crossing(t, x, 2.0) == pytest.approx(1.5)
    assert reg.crossing(t, x, 2.0, after=2.5) == pytest.approx(3.5)
    assert reg.crossing(t, x, 2.0, after=2.0) == 2.0
    with pytest.raises(reg.ScoringError, match="never reaches 5"):
        reg.crossing(t, x, 5.0)
