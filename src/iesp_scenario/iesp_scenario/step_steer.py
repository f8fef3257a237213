"""Step-steer response metrics (ISO 7401 style): pure functions of sampled signals, ROS-free.

Given the time t [s], the steering angle delta(t) (road-wheel or steering-wheel angle, rad; any
unit, the gain is per that unit) and the yaw rate r(t) [rad/s] of a step-steer run:

* t50: the first instant the steering reaches 50 % of its steady value (ISO 7401's time origin);
* r_ss, delta_ss: the steady yaw rate and steering, the means over the steady window (the last
  ``steady_window`` s of the record by default);
* response time: from t50 to the first instant r reaches 90 % of r_ss;
* peak response time: from t50 to the instant of the yaw-rate peak (the largest |r| in the
  direction of r_ss; when r never exceeds r_ss by more than PEAK_TOLERANCE, no peak: None);
* overshoot: (r_peak - r_ss) / r_ss in %, 0 when there is no peak above the steady value;
* steady-state gain: r_ss / delta_ss [1/s per unit of steering].

Crossing instants are interpolated linearly between samples. Signals may go either way (a step to
the right: negative delta and r): the metrics work on the values divided by the sign of the steady
value. A record whose steering or yaw rate has no steady value (zero) is refused (ValueError).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

#: [s] default steady window: the last second of the record
STEADY_WINDOW = 1.0
#: a yaw-rate peak counts when it exceeds the steady value by more than this fraction (the mean of
#: the steady window differs from its samples by rounding and noise)
PEAK_TOLERANCE = 1e-3


@dataclass(frozen=True)
class StepResponse:
    t50: float                          # s, 50 % steering instant
    steady_yaw_rate: float              # rad/s
    steady_steering: float              # rad (the unit of delta)
    response_time: float                # s, t50 -> 90 % of the steady yaw rate
    peak_response_time: Optional[float] # s, t50 -> yaw-rate peak; None: no peak above the steady value
    overshoot: float                    # %, peak over the steady value
    gain: float                         # steady yaw rate per unit steering, 1/s


def first_crossing(t, v, level) -> float:
    """The first instant [s] the signal ``v`` reaches ``level`` from below (linear interpolation
    between samples); ValueError if it never does."""
    t, v = np.asarray(t, dtype=float), np.asarray(v, dtype=float)
    idx = np.flatnonzero(v >= level)
    if idx.size == 0:
        raise ValueError(f"the signal never reaches {level:g}")
    i = int(idx[0])
    if i == 0:
        return float(t[0])
    return float(t[i - 1] + (level - v[i - 1]) * (t[i] - t[i - 1]) / (v[i] - v[i - 1]))


def steady_value(t, v, window=STEADY_WINDOW) -> float:
    """Mean of ``v`` over the last ``window`` s of the record."""
    t, v = np.asarray(t, dtype=float), np.asarray(v, dtype=float)
    if not window > 0.0 or t[-1] - t[0] < window:
        raise ValueError(f"steady window {window!r} s must be > 0 and within the record ({t[-1] - t[0]:g} s)")
    return float(np.mean(v[t >= t[-1] - window]))


def step_response(t, steering, yaw_rate, steady_window=STEADY_WINDOW) -> StepResponse:
    """The step-steer metrics of one run (module docstring)."""
    t = np.asarray(t, dtype=float)
    d, r = np.asarray(steering, dtype=float), np.asarray(yaw_rate, dtype=float)
    if not (t.ndim == d.ndim == r.ndim == 1 and t.size == d.size == r.size >= 3):
        raise ValueError("t, steering and yaw_rate must be 1-D arrays of the same length (>= 3)")
    if np.any(np.diff(t) <= 0.0):
        raise ValueError("t must be increasing")
    d_ss, r_ss = steady_value(t, d, steady_window), steady_value(t, r, steady_window)
    if d_ss == 0.0 or r_ss == 0.0:
        raise ValueError(f"no steady steering or yaw rate (steering {d_ss:g}, yaw rate {r_ss:g})")
    sd, sr = np.sign(d_ss), np.sign(r_ss)
    t50 = first_crossing(t, sd * d, 0.5 * abs(d_ss))
    after = t >= t50
    t90 = first_crossing(t[after], sr * r[after], 0.9 * abs(r_ss))
    k = int(np.argmax(sr * r))
    peak = float(sr * r[k])
    has_peak = peak > abs(r_ss) * (1.0 + PEAK_TOLERANCE)
    return StepResponse(t50=t50, steady_yaw_rate=r_ss, steady_steering=d_ss, response_time=t90 - t50,
                        peak_response_time=float(t[k] - t50) if has_peak else None,
                        overshoot=100.0 * (peak - abs(r_ss)) / abs(r_ss) if has_peak else 0.0,
                        gain=r_ss / d_ss)
