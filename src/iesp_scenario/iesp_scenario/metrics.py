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

import numpy as np
from numba import njit

from iesp_autopilot.trajectory import project_point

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


# RunMetrics' accumulators: one float64 array (one cheap argument for the compiled update)
_N, _SUM_ABS, _MAX_ABS, _MAX_BETA, _MAX_R, _HAS_BETA, _BETA, _SPIN_TIME, _T, _SPEED, _S = range(11)


@njit(cache=True)
def _sample(g, slot, M, t, x, y, yaw_rate, speed, beta):
    """One ground-truth sample into the accumulators M (path g, twin ``slot``): the Sample's fields."""
    s, e, _, kappa = project_point(g, slot, x, y, False, 0.0)
    M[_N] += 1.0
    a = abs(e)
    M[_SUM_ABS] += a
    if a > M[_MAX_ABS]:
        M[_MAX_ABS] = a
    er = yaw_rate - speed * kappa
    if abs(er) > M[_MAX_R]:
        M[_MAX_R] = abs(er)
    if M[_HAS_BETA] == 0.0:
        b = beta
    else:
        d = (beta - M[_BETA] + math.pi) % (2.0 * math.pi) - math.pi
        b = M[_BETA] + d
    M[_BETA], M[_HAS_BETA] = b, 1.0
    if abs(b) > M[_MAX_BETA]:
        M[_MAX_BETA] = abs(b)
    if abs(b) > SPIN_BETA and math.isnan(M[_SPIN_TIME]):
        M[_SPIN_TIME] = t
    M[_T], M[_SPEED], M[_S] = t, speed, s
    return s, e, M[_SUM_ABS] / M[_N], er, b


@njit(cache=True)
def _samples(g, slot, M, t, x, y, yaw_rate, speed, beta):
    """_sample over arrays: one row of Sample fields per sample."""
    out = np.empty((len(t), 5))
    for i in range(len(t)):
        out[i, 0], out[i, 1], out[i, 2], out[i, 3], out[i, 4] = _sample(
            g, slot, M, t[i], x[i], y[i], yaw_rate[i], speed[i], beta[i])
    return out


class RunMetrics:
    """Accumulates the metrics of one run, one ground-truth sample at a time (compiled per sample)."""

    def __init__(self, trajectory):
        self.trajectory = trajectory
        trajectory.reset_projection()
        self._acc = np.zeros(11)
        self._acc[_SPIN_TIME] = math.nan

    n = property(lambda self: int(self._acc[_N]), doc="samples so far")
    spin_time = property(lambda self: float(self._acc[_SPIN_TIME]), doc="s, first sample with |beta| > 90 deg (nan: none)")
    t = property(lambda self: float(self._acc[_T]), doc="s, the last sample's time")
    speed = property(lambda self: float(self._acc[_SPEED]), doc="m/s, the last sample's speed")
    s = property(lambda self: float(self._acc[_S]), doc="m, the last sample's arc length")

    def update(self, t, x, y, yaw_rate, speed, beta) -> Sample:
        tr = self.trajectory
        return tuple.__new__(Sample, _sample(tr._geo, tr._slot, self._acc, t, x, y, yaw_rate, speed, beta))

    def summary(self) -> Summary:
        M = self._acc
        n = self.n
        return Summary(duration=self.t, max_abs_beta_deg=math.degrees(M[_MAX_BETA]),
                       spin=not math.isnan(self.spin_time), spin_time=self.spin_time,
                       max_trajectory_error=float(M[_MAX_ABS]),
                       mean_trajectory_error=float(M[_SUM_ABS]) / n if n else 0.0,
                       max_yaw_rate_error_deg_s=math.degrees(M[_MAX_R]), final_speed=self.speed,
                       distance=self.s)


def metrics_from_arrays(trajectory, t, x, y, yaw_rate, speed, beta):
    """(dict of numpy arrays per Sample field, Summary) for sample arrays (same as RunMetrics)."""
    m = RunMetrics(trajectory)
    cols = [np.asarray(c, dtype=float) for c in (t, x, y, yaw_rate, speed, beta)]
    out = _samples(trajectory._geo, trajectory._slot, m._acc, *cols)
    return {f: out[:, i].copy() for i, f in enumerate(Sample._fields)}, m.summary()
