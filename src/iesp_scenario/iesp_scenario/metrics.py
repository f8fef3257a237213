"""Run metrics: the paper's trajectory error (Figure 15) and the run summary.

Fed one sample at a time (:class:`RunMetrics.update`), so that a live node, a bag reader and
the in-process runner compute the same numbers from the same ground-truth samples;
:func:`metrics_from_arrays` does the same over arrays.

Definitions (ground truth, ISO 8855 axes):

* **instantaneous trajectory error** e(t): signed lateral distance of the GC from the required
  path (+ = left of it), i.e. ``Trajectory.project(x, y)[1]`` (the closest path point; beyond the
  path's ends its straight extensions);
* **medium trajectory error** (Figure 15, top): running mean of |e| over the run so far,
  (1/k) sum_{j<=k} |e_j| over the samples (uniform period);
* **beta**: slip angle of the GC, atan2(v_y, v_x), *unwrapped* from sample to sample so that two
  spins read about 720 deg as in the paper's Figure 13 (the plant's value is wrapped to +-180);
* **spin**: |beta| > 90 deg at any sample (the car moves sideways or backwards);
* **yaw-rate error**: psi_dot - V kappa(s), the measured yaw rate minus the yaw rate the required
  path asks for at the GC's projection (V = horizontal GC speed, kappa = path curvature at s).
  It is controller-independent (the IESP's own reference, eq. 10-14, is in its diagnostics);
* final speed: the last sample's horizontal GC speed.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import NamedTuple

SPIN_BETA = 0.5 * math.pi


class Sample(NamedTuple):
    s: float                  # m, arc length of the projection
    trajectory_error: float   # m, signed, + = left
    medium_error: float       # m, running mean of |e|
    yaw_rate_error: float     # rad/s
    beta: float               # rad, unwrapped


@dataclass
class Summary:
    duration: float                 # s, time of the last sample
    max_abs_beta_deg: float
    spin: bool
    spin_time: float                # s, first sample with |beta| > 90 deg (nan: none)
    max_trajectory_error: float     # m, max |e|
    mean_trajectory_error: float    # m, mean |e| over the run (= final medium error)
    max_yaw_rate_error_deg_s: float # deg/s, max |psi_dot - V kappa|
    final_speed: float              # m/s
    distance: float                 # m, arc length reached along the path

    def as_dict(self):
        return asdict(self)

    def format(self):
        return (f"max |beta| {self.max_abs_beta_deg:.2f} deg, spin {'YES at %.2f s' % self.spin_time if self.spin else 'no'}, "
                f"trajectory error max {self.max_trajectory_error:.3f} m / mean {self.mean_trajectory_error:.3f} m, "
                f"max yaw-rate error {self.max_yaw_rate_error_deg_s:.2f} deg/s, final speed {self.final_speed:.2f} m/s "
                f"({self.final_speed * 3.6:.1f} km/h), {self.distance:.1f} m in {self.duration:.2f} s")


class RunMetrics:
    """Accumulates the metrics of one run, one ground-truth sample at a time."""

    def __init__(self, trajectory):
        self.trajectory = trajectory
        trajectory.reset_projection()
        self.n = 0
        self._sum_abs = 0.0
        self._max_abs = 0.0
        self._max_beta = 0.0
        self._max_r = 0.0
        self._beta = None
        self.spin_time = math.nan
        self.t = 0.0
        self.speed = 0.0
        self.s = 0.0

    def update(self, t, x, y, yaw_rate, speed, beta) -> Sample:
        s, e, _, kappa = self.trajectory.project(x, y)
        self.n += 1
        a = abs(e)
        self._sum_abs += a
        if a > self._max_abs:
            self._max_abs = a
        er = yaw_rate - speed * kappa
        if abs(er) > self._max_r:
            self._max_r = abs(er)
        if self._beta is None:
            b = beta
        else:
            d = (beta - self._beta + math.pi) % (2.0 * math.pi) - math.pi
            b = self._beta + d
        self._beta = b
        if abs(b) > self._max_beta:
            self._max_beta = abs(b)
        if abs(b) > SPIN_BETA and math.isnan(self.spin_time):
            self.spin_time = t
        self.t, self.speed, self.s = t, speed, s
        return Sample(s, e, self._sum_abs / self.n, er, b)

    def summary(self) -> Summary:
        return Summary(duration=self.t, max_abs_beta_deg=math.degrees(self._max_beta),
                       spin=not math.isnan(self.spin_time), spin_time=self.spin_time,
                       max_trajectory_error=self._max_abs,
                       mean_trajectory_error=self._sum_abs / self.n if self.n else 0.0,
                       max_yaw_rate_error_deg_s=math.degrees(self._max_r), final_speed=self.speed,
                       distance=self.s)


def metrics_from_arrays(trajectory, t, x, y, yaw_rate, speed, beta):
    """(dict of numpy arrays per Sample field, Summary) for sample arrays (same as RunMetrics)."""
    import numpy as np
    m = RunMetrics(trajectory)
    rows = [m.update(*vals) for vals in zip(map(float, t), map(float, x), map(float, y),
                                            map(float, yaw_rate), map(float, speed), map(float, beta))]
    cols = {f: np.array([getattr(r, f) for r in rows]) for f in Sample._fields}
    return cols, m.summary()
