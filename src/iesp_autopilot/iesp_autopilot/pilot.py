"""The paper's automatic pilot (section 3, Figure 7): a kinematic and a fuzzy pilot in parallel.

One call per control period, ``Autopilot.step(view, dt) -> DriverInput``, where ``view`` is what
a driver sees (ground-truth pose and motion: t, x, y, yaw, yaw_rate, speed; the fields of
``iesp_msgs/VehicleState`` pose.position.x/y, yaw, yaw_rate, speed). Never the ECUs' internals.

Steering (road-wheel angle, rad, + = left):

* kinematic pilot, eq. 3: ``delta_k = atan(l / rho) = atan(l * kappa_p)``, with kappa_p the
  path curvature at the preview point s + V * kinematic.preview_time;
  plus, optionally, the understeer the driver has learnt of his car, K * V^2 kappa_p
  (kinematic.understeer_gradient K, rad per m/s^2 of lateral acceleration; 0 = eq. 3 alone);
* fuzzy pilot (``fuzzy.steering`` in the YAML, evaluated by ``iesp_common.fuzzy.compile_fis``):
  inputs PreviewErr = e_y + V t_f sin(e_psi) (GC lateral error e_y, yaw-angle error
  e_psi = yaw - path heading, speed V) and YawRateErr = psi_dot - V kappa(s) (yaw rate, speed);
  output a correction added to delta_k;
* lateral trim (the driver's adaptation to his car's understeer, which eq. 3 ignores): an
  integral of the GC lateral error, delta_i = -ki int e_y dt (fuzzy_pilot.integral_gain),
  clamped to +-fuzzy_pilot.integral_limit; without it the steady cornering error is the
  understeer angle over the fuzzy gain (about 1 m at 0.71 g on the saloon);
* the sum is rate limited (steering.max_rate) and angle limited (steering.max_angle);
* reaction delay: the pilot works on the view of ``reaction_delay`` seconds ago (whole periods).

Clutch: pressed (1) below ``clutch.press_below_speed`` (no stall), else released (0).
Throttle and brake pedal: from a :class:`PedalPlan` (the scenario's schedule, and optionally a
PI speed holder over a time window); the paper's driver does not control them.

Everything is a plain function of the previous calls' values (no clocks, no randomness): the
ROS node and the in-process runner give bit-identical commands.
"""
from __future__ import annotations

import math
from bisect import bisect_right
from collections import deque
from dataclasses import dataclass
from typing import NamedTuple, Optional, Sequence, Tuple


from iesp_common import fuzzy
from iesp_common.config import config_file, read_yaml
from iesp_common.signals import DriverInput

DEFAULT_CONFIG = config_file("iesp_autopilot", "autopilot.yaml")


def load_config(path=DEFAULT_CONFIG):
    return read_yaml(path)


class View(NamedTuple):
    """What the driver sees at sample t (ground truth: a human sees the road)."""
    t: float
    x: float
    y: float
    yaw: float
    yaw_rate: float
    speed: float


@dataclass
class PilotDiagnostics:
    s: float = 0.0                 # m, arc length of the GC's projection (delayed view)
    lateral_error: float = 0.0     # m, + = left of the path (delayed view)
    heading_error: float = 0.0     # rad, yaw - path heading, wrapped
    preview_error: float = 0.0     # m, fuzzy input
    yaw_rate_error: float = 0.0    # rad/s, fuzzy input
    delta_kinematic: float = 0.0   # rad
    delta_fuzzy: float = 0.0       # rad
    delta_trim: float = 0.0        # rad, integral of the lateral error
    delta: float = 0.0             # rad, commanded (after limits)
    flags: Tuple[str, ...] = ()


def wrap(a):
    """Angle wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass
class SpeedHolder:
    """PI speed holder on the throttle, active for from_time <= t < until (until None: forever).

    after: what the throttle does once the window is over: 'schedule' (the pedal schedule
    takes over) or 'hold' (the last throttle of the holder is kept)."""
    speed: float                   # m/s target
    kp: float
    ki: float
    throttle_initial: float = 0.0
    from_time: float = 0.0
    until: Optional[float] = None
    after: str = "schedule"


@dataclass
class PedalPlan:
    """Throttle and brake pedal versus time: piecewise-linear schedule ``[(t, throttle, brake)]``
    (held constant before the first and after the last point; empty = pedals released), with an
    optional :class:`SpeedHolder` owning the throttle in its window (the brake stays scheduled)."""
    schedule: Sequence[Tuple[float, float, float]] = ()
    speed_holder: Optional[SpeedHolder] = None

    def __post_init__(self):
        self.schedule = [tuple(float(v) for v in p) for p in self.schedule]
        ts = [p[0] for p in self.schedule]
        if any(b < a for a, b in zip(ts, ts[1:])):
            raise ValueError("pedal schedule times must be non-decreasing")
        self._ts = ts

    def scheduled(self, t):
        sch = self.schedule
        if not sch:
            return 0.0, 0.0
        if t <= sch[0][0]:
            return sch[0][1], sch[0][2]
        if t >= sch[-1][0]:
            return sch[-1][1], sch[-1][2]
        i = bisect_right(self._ts, t) - 1
        (t0, a0, b0), (t1, a1, b1) = sch[i], sch[i + 1]
        if t1 <= t0:
            return a1, b1
        w = (t - t0) / (t1 - t0)
        return a0 + w * (a1 - a0), b0 + w * (b1 - b0)


class Autopilot:
    """Kinematic + fuzzy pilot following ``trajectory`` (an ``iesp_autopilot.trajectory.Trajectory``)."""

    def __init__(self, trajectory, cfg=None, pedals: Optional[PedalPlan] = None, wheelbase=None):
        cfg = load_config() if cfg is None else cfg
        self.cfg = cfg
        self.trajectory = trajectory
        self.pedals = pedals if pedals is not None else PedalPlan()
        self.wheelbase = float(wheelbase if wheelbase is not None else cfg["vehicle"]["wheelbase"])
        self.t_kin = float(cfg["kinematic"]["preview_time"])
        self.k_us = float(cfg["kinematic"].get("understeer_gradient", 0.0))
        self.t_fuzzy = float(cfg["fuzzy_pilot"]["preview_time"])
        self.delay = float(cfg["reaction_delay"])
        self.max_angle = float(cfg["steering"]["max_angle"])
        self.max_rate = float(cfg["steering"]["max_rate"])
        self.clutch_speed = float(cfg["clutch"]["press_below_speed"])
        self.ki_lat = float(cfg["fuzzy_pilot"].get("integral_gain", 0.0))
        self.i_lim = float(cfg["fuzzy_pilot"].get("integral_limit", 0.0))
        self.fis = fuzzy.compile_fis(cfg["fuzzy"]["steering"])
        self.reset()

    def reset(self):
        self.trajectory.reset_projection()
        self._buffer = deque()
        self._n_delay = None
        self.delta = 0.0
        self.trim = 0.0
        sh = self.pedals.speed_holder
        self._integral = sh.throttle_initial if sh is not None else 0.0
        self._last_throttle = self._integral
        self.diagnostics = PilotDiagnostics()

    # ------------------------------------------------------------------ pieces
    def steering_target(self, view, dt=0.0):
        """Unlimited steering request (rad) for a view, and the diagnostics of it (dt > 0 also
        advances the lateral trim)."""
        traj = self.trajectory
        v = max(view.speed, 0.0)
        s, e_y, heading, kappa = traj.project(view.x, view.y)
        e_psi = wrap(view.yaw - heading)
        kappa_p = traj.curvature(s + v * self.t_kin)
        d_kin = math.atan(self.wheelbase * kappa_p) + self.k_us * v * v * kappa_p  # eq. 3 (+ learnt understeer)
        e_p = e_y + v * self.t_fuzzy * math.sin(e_psi)
        e_r = view.yaw_rate - v * kappa
        d_fz, f = self.fis.evaluate(e_p, e_r)
        flags = tuple("steering_fis_" + n for n in fuzzy.flag_names(f)) if f else ()
        if dt > 0.0 and self.ki_lat:
            tr = self.trim - self.ki_lat * e_y * dt
            self.trim = min(self.i_lim, max(-self.i_lim, tr))
        diag = PilotDiagnostics(s=s, lateral_error=e_y, heading_error=e_psi, preview_error=e_p,
                                yaw_rate_error=e_r, delta_kinematic=d_kin, delta_fuzzy=d_fz,
                                delta_trim=self.trim, flags=flags)
        return d_kin + d_fz + self.trim, diag

    def pedal_positions(self, t, speed, dt):
        """(throttle, brake_pedal) at time t (the pedal plan; the speed holder if active)."""
        thr, brk = self.pedals.scheduled(t)
        sh = self.pedals.speed_holder
        if sh is None or t < sh.from_time:
            return thr, brk
        if sh.until is not None and t >= sh.until:
            return (self._last_throttle if sh.after == "hold" else thr), brk
        err = sh.speed - speed
        u = self._integral + sh.kp * err
        if 0.0 < u < 1.0 or (u >= 1.0 and err < 0.0) or (u <= 0.0 and err > 0.0):
            self._integral += sh.ki * err * dt       # anti-windup: integrate only when not pushing a limit
        u = min(1.0, max(0.0, self._integral + sh.kp * err))
        self._last_throttle = u
        return u, brk

    # ------------------------------------------------------------------ one period
    def step(self, view, dt):
        """DriverInput for the sample ``view`` (a :class:`View` or any object with its fields)."""
        view = View(float(view.t), float(view.x), float(view.y), float(view.yaw),
                    float(view.yaw_rate), float(view.speed))
        if self._n_delay is None:
            self._n_delay = max(0, int(round(self.delay / dt)))
        self._buffer.append(view)
        while len(self._buffer) > self._n_delay + 1:
            self._buffer.popleft()
        seen = self._buffer[0]                       # the view of reaction_delay ago (first view at start)
        target, diag = self.steering_target(seen, dt)
        step_max = self.max_rate * dt
        d = self.delta + min(step_max, max(-step_max, target - self.delta))
        d = min(self.max_angle, max(-self.max_angle, d))
        self.delta = d
        diag.delta = d
        self.diagnostics = diag
        thr, brk = self.pedal_positions(view.t, view.speed, dt)
        clutch = 1.0 if view.speed < self.clutch_speed else 0.0
        return DriverInput(road_wheel_angle=d, throttle=thr, brake_pedal=brk, clutch=clutch)
