"""Step-steer response metrics (ISO 7401, step input): pure functions of sampled signals, ROS-free.

The one implementation of the step-steer scoring (``iesp-maneuver step-steer`` uses it). Given the
time t [s], the steering angle delta(t) (the steering-wheel angle delta_H for ISO 7401's figures, rad;
any angle works, the gain is per that angle) and the yaw rate r(t) [rad/s] of a step-steer run:

* t50: the first instant the steering reaches 50 % of its steady value (ISO 7401's time origin
  for the step input);
* r_ss, delta_ss: the steady yaw rate and steering, the means over the steady window (the last
  ``steady_window`` s of the record);
* response time: from t50 to the first instant after it that r reaches 90 % of r_ss;
* peak response time: from t50 to the instant of the yaw-rate peak (the largest r after t50 in the
  direction of r_ss; when r never exceeds r_ss by more than PEAK_TOLERANCE, no peak: None);
* overshoot: (r_peak - r_ss) / r_ss (dimensionless, a fraction like the FMVSS 126 ratios), 0 when
  there is no peak above the steady value;
* steady-state yaw-rate gain: r_ss / delta_ss [1/s per rad of steering].

Crossing instants are interpolated linearly between samples (``fmvss126.crossing``, the one
crossing helper of the scoring). Signals may go either way (a step to the right: negative delta and
r): the metrics work on the values times the sign of the steady value. A record whose steering or
yaw rate has no steady value (zero) is refused (``fmvss126.ScoringError``, a ValueError). The
measured channels' filtering (the 6 Hz phaseless low-pass of the yaw rate) is the caller's.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Optional

import numpy as np

from .fmvss126 import ScoringError, crossing

#: [s] default steady window: the last second of the record
STEADY_WINDOW = 1.0
#: the steering's share of its steady value that is the time origin (ISO 7401: 50 %)
STEER_LEVEL = 0.5
#: the yaw rate's share of its steady value that ends the response time (ISO 7401: 90 %)
RESPONSE_LEVEL = 0.9
#: a yaw-rate peak counts when it exceeds the steady value by more than this fraction (the mean of
#: the steady window differs from its samples by rounding and noise)
PEAK_TOLERANCE = 1e-3


@dataclass(frozen=True)
class StepResponse:
    """The yaw-rate response to a step steer (ISO 7401), SI."""
    t50: float                          # s, 50 % steering instant
    steady_yaw_rate: float              # rad/s, signed
    steady_steering: float              # rad (the unit of delta), signed
    response_time: float                # s, t50 -> 90 % of the steady yaw rate
    peak_response_time: Optional[float]  # s, t50 -> yaw-rate peak; None: no peak above the steady value
    peak_yaw_rate: float                # rad/s, the largest |r| after t50 in the steady value's direction
    overshoot: float                    # (peak - steady) / steady, 0 without a peak
    gain: float                         # steady yaw rate per unit steering, 1/s

    def as_dict(self) -> dict:
        return asdict(self)


def steady_value(t, v, window=STEADY_WINDOW) -> float:
    """Mean of ``v`` over the last ``window`` s of the record."""
    t, v = np.asarray(t, dtype=float), np.asarray(v, dtype=float)
    if not window > 0.0 or t[-1] - t[0] < window:
        raise ScoringError(f"steady window {window!r} s must be > 0 and within the record ({t[-1] - t[0]:g} s)")
    return float(np.mean(v[t >= t[-1] - window]))


def step_response(t, steering, yaw_rate, steady_window=STEADY_WINDOW) -> StepResponse:
    """The step-steer metrics of one run (module docstring)."""
    t = np.asarray(t, dtype=float)
    d, r = np.asarray(steering, dtype=float), np.asarray(yaw_rate, dtype=float)
    if not (t.ndim == d.ndim == r.ndim == 1 and t.size == d.size == r.size >= 3):
        raise ScoringError("t, steering and yaw_rate must be 1-D arrays of the same length (>= 3)")
    if np.any(np.diff(t) <= 0.0):
        raise ScoringError("t must be increasing")
    d_ss, r_ss = steady_value(t, d, steady_window), steady_value(t, r, steady_window)
    if d_ss == 0.0 or r_ss == 0.0:
        raise ScoringError(f"no steady steering or yaw rate (steering {d_ss:g}, yaw rate {r_ss:g})")
    sd, sr = np.sign(d_ss), np.sign(r_ss)
    t50 = crossing(t, sd * d, STEER_LEVEL * abs(d_ss))
    t90 = crossing(t, sr * r, RESPONSE_LEVEL * abs(r_ss), after=t50)
    after = np.flatnonzero(t >= t50)
    k = after[int(np.argmax(sr * r[after]))]
    peak = float(sr * r[k])
    has_peak = peak > abs(r_ss) * (1.0 + PEAK_TOLERANCE)
    return StepResponse(t50=t50, steady_yaw_rate=r_ss, steady_steering=d_ss, response_time=t90 - t50,
                        peak_response_time=float(t[k] - t50) if has_peak else None, peak_yaw_rate=peak,
                        overshoot=(peak - abs(r_ss)) / abs(r_ss) if has_peak else 0.0, gain=r_ss / d_ss)
