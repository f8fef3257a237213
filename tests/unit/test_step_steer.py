"""Step-steer metrics (ISO 7401) on responses known in closed form.

First order r(t) = G d0 (1 - exp(-(t - t0) / tau)) after an ideal step at t0: the 90 % time is
tau ln 10 after t0, no overshoot, no peak above the steady value. Second order (natural frequency
wn, damping zeta < 1): r = G d0 (1 - exp(-zeta wn t') (cos wd t' + zeta / sqrt(1 - zeta^2) sin wd t')),
wd = wn sqrt(1 - zeta^2): the peak at pi / wd, overshoot exp(-pi zeta / sqrt(1 - zeta^2)), the 90 %
time the root of r = 0.9 G d0 (brentq on the closed form). A steering ramp moves t50 to its middle.
"""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from iesp_scenario.fmvss126 import ScoringError
from iesp_scenario.step_steer import step_response

DT = 0.001
T0, D0, G = 1.0, math.radians(2.0), 8.0     # s, rad (road wheel), 1/s


def signals(r_of, t_end=12.0, ramp=0.0):
    t = np.arange(0.0, t_end, DT)
    if ramp > 0.0:
        d = D0 * np.clip((t - T0) / ramp, 0.0, 1.0)
    else:
        d = np.where(t >= T0, D0, 0.0)
    tp = np.maximum(t - T0, 0.0)
    return t, d, np.where(t >= T0, r_of(tp), 0.0)


def test_first_order():
    tau = 0.15
    t, d, r = signals(lambda tp: G * D0 * (1.0 - np.exp(-tp / tau)))
    m = step_response(t, d, r)
    assert m.t50 == pytest.approx(T0, abs=DT)
    assert m.response_time == pytest.approx(tau * math.log(10.0), abs=2 * DT)
    assert m.overshoot == 0.0 and m.peak_response_time is None
    assert m.gain == pytest.approx(G, rel=1e-6)
    assert m.steady_yaw_rate == pytest.approx(G * D0, rel=1e-6)


@pytest.mark.parametrize("zeta,wn", [(0.4, 12.0), (0.5, 8.0), (0.7, 8.0)])
def test_second_order_and_its_mirror(zeta, wn):
    """The peak, its time and the 90 % time of an underdamped yaw rate; the same step to the right
    (steering and yaw rate negative) gives the same times and overshoot, the signed steady values."""
    wd = wn * math.sqrt(1.0 - zeta * zeta)
    k = zeta / math.sqrt(1.0 - zeta * zeta)

    def unit(tp):
        return 1.0 - np.exp(-zeta * wn * tp) * (np.cos(wd * tp) + k * np.sin(wd * tp))

    t, d, r = signals(lambda tp: G * D0 * unit(tp))
    m = step_response(t, d, r)
    t90 = brentq(lambda s: unit(s) - 0.9, 1e-6, math.pi / wd)
    assert m.response_time == pytest.approx(t90, abs=2 * DT)
    assert m.peak_response_time == pytest.approx(math.pi / wd, abs=2 * DT)
    assert m.overshoot == pytest.approx(math.exp(-math.pi * k), abs=1e-4)
    assert m.peak_yaw_rate == pytest.approx(G * D0 * (1.0 + math.exp(-math.pi * k)), rel=1e-4)
    assert m.gain == pytest.approx(G, rel=1e-6)
    right = step_response(t, -d, -r)
    assert (right.response_time, right.peak_response_time, right.overshoot) == pytest.approx(
        (m.response_time, m.peak_response_time, m.overshoot))
    assert right.steady_yaw_rate == pytest.approx(-m.steady_yaw_rate) and right.gain == pytest.approx(m.gain)


def test_ramp_and_sign():
    """A 0.2 s steering ramp to the right: t50 at the ramp's middle, the same metrics mirrored."""
    tau, ramp = 0.2, 0.2
    t, d, r = signals(lambda tp: G * D0 * (1.0 - np.exp(-tp / tau)), ramp=ramp)
    m = step_response(t, -d, -r)
    assert m.t50 == pytest.approx(T0 + 0.5 * ramp, abs=DT)
    assert m.response_time == pytest.approx(tau * math.log(10.0) - 0.5 * ramp, abs=2 * DT)
    assert m.gain == pytest.approx(G, rel=1e-6) and m.steady_yaw_rate < 0.0


def test_the_steady_window_and_what_comes_before_the_steer():
    """The steady value is the mean of the last ``steady_window`` s only (a yaw rate that settles to
    a new value 2 s before the end: its mean over the last 1.5 s), and a yaw-rate spike before the
    steer is neither the response nor the peak (both are taken after t50)."""
    tau = 0.15
    t, d, r = signals(lambda tp: G * D0 * (1.0 - np.exp(-tp / tau)))
    r = r.copy()
    r[t >= t[-1] - 2.0] *= 1.1
    m = step_response(t, d, r, steady_window=1.5)
    assert m.steady_yaw_rate == pytest.approx(1.1 * G * D0, rel=1e-6)
    r = np.where((t > 0.3) & (t < 0.4), 5.0 * G * D0, r)          # before the steer at T0
    m2 = step_response(t, d, r, steady_window=1.5)
    assert m2.response_time == pytest.approx(m.response_time) and m2.peak_yaw_rate == pytest.approx(m.peak_yaw_rate)


def test_no_steady_value_refused():
    t = np.arange(0.0, 3.0, 0.01)
    with pytest.raises(ScoringError, match="no steady"):
        step_response(t, np.zeros_like(t), np.zeros_like(t))


@pytest.mark.parametrize("t,d,r,words", [
    (np.arange(5.0), np.ones(4), np.ones(5), "same length"),
    (np.array([0.0, 2.0, 1.0, 3.0]), np.ones(4), np.ones(4), "increasing"),
    (np.arange(0.0, 0.5, 0.01), np.ones(50), np.ones(50), "steady window"),
])
def test_bad_records_refused(t, d, r, words):
    with pytest.raises(ScoringError, match=words):
        step_response(t, d, r)
