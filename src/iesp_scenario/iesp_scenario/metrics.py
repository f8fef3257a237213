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
* **spin**: |beta| > 90 deg (the car moves sideways or backwards) at a sample where the horizontal
  speed V exceeds :data:`SPIN_MIN_SPEED` (5 m/s); ``spin_time`` is the first such sample,
  ``spin_speed`` V there. The speed gate keeps a car turning in place or rolling back at the end
  of a stop (beta of a near-zero velocity is the direction of a creep, not a loss of control) out
  of the verdict; the paper gives no number (its rear-burst conclusion only says that "at low
  speed" a burst is controllable by an average driver);
* **heading spin**: beside beta, the body's heading against the path: |psi - psi_path(s)| > 90 deg
  (psi the yaw, psi_path the path tangent at the GC's projection; the difference wrapped to
  +-180 deg, which passes 90 deg at the same sample as its unwrapped value, since it starts near 0)
  at a sample above the same :data:`SPIN_MIN_SPEED`: ``heading_spin``, ``heading_spin_time``. It
  counts a car that turns round on the road even where beta stays small (it slid, then drove off
  backwards along the path, or turned round while gripping);
* **road departure**: the GC's |e| beyond the lane's half width minus the car's half width,
  excess = |e| - (lane_width / 2 - half_width) > 0 (the outer tyre edge past the lane edge, the
  car kept parallel to the path; the yawed body's corners are not counted): ``road_departure``,
  ``departure_time`` (first sample), ``max_departure`` (max excess, m, 0 when none). The lane width
  is the scenario's ``road.lane_width``, the half width ``VehicleParams.half_width``;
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

#: [rad] |beta| (and |heading - path heading|) beyond which the car spins: sideways or backwards
SPIN_BETA = 0.5 * math.pi
#: [m/s] a spin (of beta or heading) counts only above this horizontal speed: 5 m/s = 18 km/h, above
#: walking (1.4 m/s) and jogging (about 3 m/s) pace, where a car turning in place or rolling back at
#: the end of a stop (beta = 180 deg at creep speed) is not a loss of control; below the onsets
#: of the real spins in the paper campaign (6.5 to 50 m/s, issue 17)
SPIN_MIN_SPEED = 5.0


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
    spin: bool                      # |beta| > 90 deg above SPIN_MIN_SPEED
    spin_time: float                # s, first such sample (nan: none)
    max_trajectory_error: float     # m, max |e|
    mean_trajectory_error: float    # m, mean |e| over the run (= final medium error)
    max_yaw_rate_error_deg_s: float # deg/s, max |psi_dot - V kappa|
    final_speed: float              # m/s
    distance: float                 # m, arc length reached along the path
    spin_speed: float = math.nan    # m/s, V at spin_time (nan: no spin)
    heading_spin: bool = False      # |psi - psi_path| > 90 deg above SPIN_MIN_SPEED
    heading_spin_time: float = math.nan   # s, first such sample (nan: none)
    road_departure: bool = False    # |e| > lane_width / 2 - half_width at some sample
    departure_time: float = math.nan      # s, first such sample (nan: none)
    max_departure: float = 0.0      # m, max of |e| - (lane_width / 2 - half_width), 0 when none

    def as_dict(self):
        return asdict(self)

    @classmethod
    def from_record(cls, d: dict) -> "Summary":
        """The Summary of a summary.json record's ``summary`` (null -> nan; fields missing in an
        older record take their defaults)."""
        return cls(**{k: math.nan if v is None else v for k, v in d.items()})

    def format(self):
        when = lambda flag, t, extra="": f"YES at {t:.2f} s{extra}" if flag else "no"
        return (f"max |beta| {self.max_abs_beta_deg:.2f} deg, spin "
                f"{when(self.spin, self.spin_time, f' ({self.spin_speed * 3.6:.1f} km/h)')}, heading spin "
                f"{when(self.heading_spin, self.heading_spin_time)}, road departure "
                f"{when(self.road_departure, self.departure_time, f' (max {self.max_departure:.2f} m beyond)')}, "
                f"trajectory error max {self.max_trajectory_error:.3f} m / mean {self.mean_trajectory_error:.3f} m, "
                f"max yaw-rate error {self.max_yaw_rate_error_deg_s:.2f} deg/s, final speed {self.final_speed:.2f} m/s "
                f"({self.final_speed * 3.6:.1f} km/h), {self.distance:.1f} m in {self.duration:.2f} s")


# RunMetrics' accumulators: one float64 array (one cheap argument for the compiled update);
# _EDGE (lane_width / 2 - half_width, m) is set once, the others accumulate
(_N, _SUM_ABS, _MAX_ABS, _MAX_BETA, _MAX_R, _HAS_BETA, _BETA, _SPIN_TIME, _T, _SPEED, _S, _SPIN_SPEED,
 _HSPIN_TIME, _DEP_TIME, _MAX_DEP, _EDGE) = range(16)
_NACC = 16


@njit(cache=True)
def _sample(g, slot, M, t, x, y, yaw, yaw_rate, speed, beta):
    """One ground-truth sample into the accumulators M (path g, twin ``slot``): the Sample's fields."""
    s, e, psi_path, kappa = project_point(g, slot, x, y, False, 0.0)
    M[_N] += 1.0
    a = abs(e)
    M[_SUM_ABS] += a
    if a > M[_MAX_ABS]:
        M[_MAX_ABS] = a
    excess = a - M[_EDGE]
    if excess > 0.0:
        if math.isnan(M[_DEP_TIME]):
            M[_DEP_TIME] = t
        if excess > M[_MAX_DEP]:
            M[_MAX_DEP] = excess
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
    moving = speed > SPIN_MIN_SPEED
    if moving and abs(b) > SPIN_BETA and math.isnan(M[_SPIN_TIME]):
        M[_SPIN_TIME], M[_SPIN_SPEED] = t, speed
    heading_error = (yaw - psi_path + math.pi) % (2.0 * math.pi) - math.pi
    if moving and abs(heading_error) > SPIN_BETA and math.isnan(M[_HSPIN_TIME]):
        M[_HSPIN_TIME] = t
    M[_T], M[_SPEED], M[_S] = t, speed, s
    return s, e, M[_SUM_ABS] / M[_N], er, b


@njit(cache=True)
def _samples(g, slot, M, t, x, y, yaw, yaw_rate, speed, beta):
    """_sample over arrays: one row of Sample fields per sample."""
    out = np.empty((len(t), 5))
    for i in range(len(t)):
        out[i, 0], out[i, 1], out[i, 2], out[i, 3], out[i, 4] = _sample(
            g, slot, M, t[i], x[i], y[i], yaw[i], yaw_rate[i], speed[i], beta[i])
    return out


def lane_edge(lane_width, half_width):
    """[m] the largest |e| with the car inside its lane: lane_width / 2 - half_width (> 0, or ValueError)."""
    edge = 0.5 * float(lane_width) - float(half_width)
    if not edge > 0.0:
        raise ValueError(f"lane width {lane_width!r} m must exceed the car's width 2 x {half_width!r} m")
    return edge


class RunMetrics:
    """Accumulates the metrics of one run, one ground-truth sample at a time (compiled per sample).

    ``lane_width`` (m, the scenario's ``road.lane_width``) and ``half_width`` (m, the car's
    ``VehicleParams.half_width``) place the lane edges of the road-departure metric."""

    def __init__(self, trajectory, *, lane_width, half_width):
        self.trajectory = trajectory
        trajectory.reset_projection()
        self._acc = np.zeros(_NACC)
        M = self._acc
        M[_SPIN_TIME] = M[_SPIN_SPEED] = M[_HSPIN_TIME] = M[_DEP_TIME] = math.nan
        M[_EDGE] = lane_edge(lane_width, half_width)

    n = property(lambda self: int(self._acc[_N]), doc="samples so far")
    spin_time = property(lambda self: float(self._acc[_SPIN_TIME]),
                         doc="s, first sample with |beta| > 90 deg above SPIN_MIN_SPEED (nan: none)")
    t = property(lambda self: float(self._acc[_T]), doc="s, the last sample's time")
    speed = property(lambda self: float(self._acc[_SPEED]), doc="m/s, the last sample's speed")
    s = property(lambda self: float(self._acc[_S]), doc="m, the last sample's arc length")

    def update(self, t, x, y, yaw, yaw_rate, speed, beta) -> Sample:
        tr = self.trajectory
        return tuple.__new__(Sample, _sample(tr._geo, tr._slot, self._acc, t, x, y, yaw, yaw_rate, speed, beta))

    def summary(self) -> Summary:
        M = self._acc
        n = self.n
        return Summary(duration=self.t, max_abs_beta_deg=math.degrees(M[_MAX_BETA]),
                       spin=not math.isnan(self.spin_time), spin_time=self.spin_time,
                       max_trajectory_error=float(M[_MAX_ABS]),
                       mean_trajectory_error=float(M[_SUM_ABS]) / n if n else 0.0,
                       max_yaw_rate_error_deg_s=math.degrees(M[_MAX_R]), final_speed=self.speed,
                       distance=self.s, spin_speed=float(M[_SPIN_SPEED]),
                       heading_spin=not math.isnan(M[_HSPIN_TIME]), heading_spin_time=float(M[_HSPIN_TIME]),
                       road_departure=not math.isnan(M[_DEP_TIME]), departure_time=float(M[_DEP_TIME]),
                       max_departure=float(M[_MAX_DEP]))


def metrics_from_arrays(trajectory, t, x, y, yaw, yaw_rate, speed, beta, *, lane_width, half_width):
    """(dict of numpy arrays per Sample field, Summary) for sample arrays (same as RunMetrics)."""
    m = RunMetrics(trajectory, lane_width=lane_width, half_width=half_width)
    cols = [np.asarray(c, dtype=float) for c in (t, x, y, yaw, yaw_rate, speed, beta)]
    out = _samples(trajectory._geo, trajectory._slot, m._acc, *cols)
    return {f: out[:, i].copy() for i, f in enumerate(Sample._fields)}, m.summary()
