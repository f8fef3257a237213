"""The paper's automatic pilot (section 3, Figure 7): a kinematic and a fuzzy pilot in parallel.

One call per control period, ``Autopilot.step(view, dt) -> DriverInput``, where ``view`` is what
a driver sees (ground-truth pose and motion: t, x, y, yaw, yaw_rate, speed; the fields of
``iesp_msgs/VehicleState`` pose.position.x/y, yaw, yaw_rate, speed). Never the ECUs' internals.

Steering (road-wheel angle, rad, + = left):

* kinematic pilot, eq. 3: ``delta_k = atan(l / rho) = atan(l * kappa_p)``, with kappa_p the
  path curvature at the preview point s + V * kinematic.preview_time;
  plus, optionally, the understeer the driver has learnt of his car at the lateral acceleration
  a = V^2 kappa_p: K a / (1 - (a / a_lim)^2) (kinematic.understeer_gradient K, rad per m/s^2;
  kinematic.understeer_limit_acceleration a_lim, m/s^2, 0 = linear; K = 0: eq. 3 alone): the
  handling curve of a car whose understeer grows towards its grip limit;
* fuzzy pilot (``fuzzy.steering`` in the YAML, evaluated by ``iesp_common.fuzzy.compile_fis``):
  inputs PreviewErr = e_y + V t_f sin(e_psi) (GC lateral error e_y, heading error
  e_psi = car direction - path heading, speed V) and YawRateErr = psi_dot - V kappa(s) (yaw rate, speed);
  the car direction is its yaw (the paper; ``fuzzy_pilot.heading: yaw``) or the course of its
  motion (``course``, beyond the paper: the direction of the GC's ground-truth motion between two
  views, which a driver sees as the road streaming by). With the yaw, the sideslip beta biases
  PreviewErr by -V t_f beta: in the 0.71 g bend (beta about 2 deg) the pilot holds the car about
  0.4 m outside the path with the preview time that damps it at 250 km/h, and only a strong
  integral trim (which overshoots any step) removes it;
  output a correction added to delta_k;
* lateral trim (the driver's adaptation to his car's understeer, which eq. 3 ignores): an
  integral of the GC lateral error, delta_i = -ki int e_y dt (fuzzy_pilot.integral_gain),
  clamped to +-fuzzy_pilot.integral_limit; without it the steady cornering error is the
  understeer angle over the fuzzy gain (about 1 m at 0.71 g on the saloon);
* yaw observer (``yaw_observer``, beyond the paper): the estimate d_hat of a steady yaw
  disturbance in road-wheel angle (the seen yaw rate's steering on the learnt handling curve minus
  the lagged command, low-passed), steered against, faded out on fast bends (see :func:`_observe`):
  the sustained counter-steer of a mu-split braking without an integrator on the lateral error;
* the sum is rate limited (steering.max_rate) and angle limited (steering.max_angle);
* reaction delay: the pilot works on the view of ``reaction_delay`` seconds ago (whole periods);
* speed schedule (``speed_schedule``, beyond the paper): the kinematic and fuzzy preview times,
  gains on the fuzzy pilot's two inputs and its output, and the trim's integral gain are piecewise
  linear in the perceived speed V (held beyond the first and last knots). The fuzzy pilot sees
  ``g_p PreviewErr`` and ``g_r YawRateErr`` and its output is multiplied by ``g_o``: the paper's rule
  base and membership functions stay, their scale follows the speed. Why: with fixed gains the
  path loop's natural frequency grows with V (a lateral error turns into a heading error V times
  faster) while the reaction delay's phase lag stays, so a driver tuned at 95 km/h is lightly damped
  at 30 km/h and falls into a limit cycle above about 160 km/h; the schedule keeps the damping of
  the lateral error about constant (see config/autopilot.yaml).

Clutch: pressed (1) below ``clutch.press_below_speed`` (no stall), else released (0).
Throttle and brake pedal: from a :class:`PedalPlan` (the scenario's schedule, and optionally a
PI speed holder over a time window); the paper's driver does not control them.

Everything is a plain function of the previous calls' values (no clocks, no randomness): the
ROS node and the in-process runner give bit-identical commands. The per-period work is compiled
(numba ``njit``, ``cache=True``; IEEE arithmetic, no fastmath): ``step`` is one compiled call, ``_perceive``,
the fuzzy pilot's evaluation and ``_act``, the pilot's state and settings one float64 array.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Optional, Sequence, Tuple

import numpy as np
from numba import njit

from iesp_common import fuzzy
from iesp_common.config import config_file, read_yaml
from iesp_common.signals import DriverInput

from .trajectory import _curvature, project_point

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


@njit(cache=True)
def wrap(a):
    """Angle wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def _scheduled(sch, t):
    """(throttle, brake) of a piecewise-linear schedule (rows t, throttle, brake; times sorted) at t."""
    n = sch.shape[0]
    if n == 0:
        return 0.0, 0.0
    if t <= sch[0, 0]:
        return sch[0, 1], sch[0, 2]
    if t >= sch[n - 1, 0]:
        return sch[n - 1, 1], sch[n - 1, 2]
    lo, hi = 0, n                  # bisect_right over the times
    while lo < hi:
        mid = (lo + hi) // 2
        if t < sch[mid, 0]:
            hi = mid
        else:
            lo = mid + 1
    i = lo - 1
    if i + 1 >= n:
        raise IndexError("pedal schedule: t is NaN")
    t0, a0, b0 = sch[i, 0], sch[i, 1], sch[i, 2]
    t1, a1, b1 = sch[i + 1, 0], sch[i + 1, 1], sch[i + 1, 2]
    if t1 <= t0:
        return a1, b1
    w = (t - t0) / (t1 - t0)
    return a0 + w * (a1 - a0), b0 + w * (b1 - b0)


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
        self._table = np.array(self.schedule, dtype=float).reshape(-1, 3)

    def scheduled(self, t):
        return _scheduled(self._table, float(t))


# The pilot's state and settings: one float64 array (one cheap argument for the compiled calls;
# a float argument costs about as much as an array, so the period's t, speed and dt are kept too).
(_DELTA, _TRIM, _INTEGRAL, _LAST_THR,                                      # state
 _S, _EY, _EPSI, _EP, _ER, _DKIN,                                          # last diagnostics
 _WHEELBASE, _T_KIN, _K_US, _T_FUZZY, _MAX_ANGLE, _MAX_RATE, _CLUTCH_SPEED, _KI_LAT, _I_LIM,
 _HOLDER, _SH_SPEED, _SH_KP, _SH_KI, _SH_FROM, _SH_HAS_UNTIL, _SH_UNTIL, _SH_HOLD,  # speed holder
 _N_DELAY, _VIEWS, _HEAD, _T_NOW, _SPEED_NOW, _DT, _N_SCHED,
 _N_KNOTS, _G_OUT, _A_US, _COURSE,                                # speed schedule, understeer, heading
 _OB_GAIN, _OB_TAU, _OB_LAG, _OB_LIM, _OB_VMIN, _OB_AFADE, _OB_DLAG, _OB_DHAT, _OB_W) = range(47)  # yaw observer
_STATE = 47                    # then the pedal schedule (n_sched rows t, throttle, brake), the speed
_KNOT = 7                      # schedule (n_knots rows: SCHEDULE_FIELDS), then the views of the reaction
_VIEW = 6                      # delay: a ring of n_delay + 1 rows t, x, y, yaw, yaw_rate, speed

#: the learnt understeer's growth stops at this fraction of kinematic.understeer_limit_acceleration
#: (a factor 1 / (1 - 0.9^2) = 5.3 on the linear gradient): beyond, the path asks more than the car has
UNDERSTEER_RATIO_MAX = 0.9

#: the columns of ``speed_schedule`` in config/autopilot.yaml (the first is the knots' speeds, m/s)
SCHEDULE_FIELDS = ("speed", "kinematic_preview_time", "fuzzy_preview_time", "preview_error_gain",
                   "yaw_rate_error_gain", "output_gain", "integral_gain")


@njit(cache=True)
def _schedule(P):
    """The pedal schedule kept in P (a view)."""
    n = int(P[_N_SCHED])
    return P[_STATE:_STATE + 3 * n].reshape((n, 3))


@njit(cache=True)
def _ring(P):
    """Index in P of the reaction delay's ring of views."""
    return _STATE + 3 * int(P[_N_SCHED]) + _KNOT * int(P[_N_KNOTS])


@njit(cache=True)
def _schedule_at(P, v, out):
    """The speed schedule at speed v into ``out`` (the _KNOT - 1 values after the speed column):
    piecewise linear between knots, held beyond the first and the last."""
    k0 = _STATE + 3 * int(P[_N_SCHED])
    n = int(P[_N_KNOTS])
    last = k0 + _KNOT * (n - 1)
    if n == 1 or not v > P[k0]:                # v <= first knot (or NaN): the first row
        for j in range(_KNOT - 1):
            out[j] = P[k0 + 1 + j]
        return
    if v >= P[last]:
        for j in range(_KNOT - 1):
            out[j] = P[last + 1 + j]
        return
    i = 0
    while P[k0 + _KNOT * (i + 1)] <= v:
        i += 1
    a = k0 + _KNOT * i
    b = a + _KNOT
    w = (v - P[a]) / (P[b] - P[a])
    for j in range(_KNOT - 1):
        out[j] = P[a + 1 + j] + w * (P[b + 1 + j] - P[a + 1 + j])


@njit(cache=True)
def _heading_seen(P, ring, i, head, count, cap):
    """rad, the direction the driver sees the car go at the delayed view (ring row i): its yaw
    plus fuzzy_pilot.course_weight w times (course - yaw), the course being the direction of the
    ground-truth motion from view i to the next one kept (w = 0: the yaw, the paper's; the yaw too
    while there is no next view or the car moves less than 1 mm between them)."""
    r = ring + _VIEW * i
    w = P[_COURSE]
    if w == 0.0 or count < 2:
        return P[r + 3]
    j = i + 1
    if j == cap:
        j = 0
    q = ring + _VIEW * j
    dx, dy = P[q + 1] - P[r + 1], P[q + 2] - P[r + 2]
    if dx * dx + dy * dy < 1e-6:
        return P[r + 3]
    return P[r + 3] + w * wrap(math.atan2(dy, dx) - P[r + 3])


@njit(cache=True)
def _understeer(P, a):
    """rad, the understeer angle the driver has learnt for the lateral acceleration a (m/s^2, signed):
    K a / (1 - (a / a_lim)^2), |a| / a_lim clamped at UNDERSTEER_RATIO_MAX (a_lim = 0: K a, linear)."""
    a_lim = P[_A_US]
    if a_lim <= 0.0:
        return P[_K_US] * a
    x = min(abs(a) / a_lim, UNDERSTEER_RATIO_MAX)
    return P[_K_US] * a / (1.0 - x * x)


@njit(cache=True)
def _observe(P, yaw_rate, v, a_path, dt):
    """The yaw observer (beyond the paper): the driver's estimate of a steady yaw disturbance (a
    mu-split's braking yaw moment, a side wind), in road-wheel angle. The steering the seen yaw rate
    r would need on the learnt handling curve, atan(l r / V) + U(V r), minus the commanded steering
    lagged by yaw_observer.model_lag (the reaction delay plus the car's yaw response, first order)
    is what the car does beyond what it is steered to do; low-passed with yaw_observer.time_constant
    and clamped to +-yaw_observer.limit, it is d_hat, and the pilot steers -gain d_hat against it
    (in _act). With a perfect model the loop d_hat -> steering -> d_hat cancels: d_hat converges
    to the disturbance with time_constant, whatever the path loop does. Held below
    yaw_observer.min_speed (atan(l r / V) is ill-conditioned when V -> 0). The counter-steer is
    weighted by w = 1 - |a_path| / yaw_observer.fade_acceleration (>= 0), a_path = V^2 kappa the
    path's lateral acceleration at the car: the learnt handling curve is steep near the grip limit
    (dU/da is 22 K at 0.71 g), so there the inverse model turns yaw-rate noise into steering and the
    driver cannot tell a disturbance from his car's limit; on a straight w = 1. gain 0: off."""
    if P[_OB_GAIN] == 0.0 or dt <= 0.0:
        return
    P[_OB_W] = P[_OB_GAIN] * max(0.0, 1.0 - abs(a_path) / P[_OB_AFADE])
    P[_OB_DLAG] += min(1.0, dt / P[_OB_LAG]) * (P[_DELTA] - P[_OB_DLAG])
    if v < P[_OB_VMIN]:
        return
    need = math.atan(P[_WHEELBASE] * yaw_rate / v) + _understeer(P, v * yaw_rate)
    d = P[_OB_DHAT] + min(1.0, dt / P[_OB_TAU]) * (need - P[_OB_DLAG] - P[_OB_DHAT])
    P[_OB_DHAT] = min(P[_OB_LIM], max(-P[_OB_LIM], d))


@njit(cache=True)
def _perceive(g, slot, P, t, x, y, yaw, yaw_rate, speed, dt):
    """Period part 1: remember the view, take the one of reaction_delay ago (the first at start),
    project it on the path (twin ``slot`` of g) and return the fuzzy pilot's inputs (PreviewErr,
    YawRateErr); the kinematic pilot's angle (eq. 3 + learnt understeer) is kept in P."""
    P[_T_NOW], P[_SPEED_NOW], P[_DT] = t, speed, dt
    cap = int(P[_N_DELAY]) + 1
    ring = _ring(P)
    head, count = int(P[_HEAD]), int(P[_VIEWS])
    r = ring + _VIEW * head
    P[r], P[r + 1], P[r + 2], P[r + 3], P[r + 4], P[r + 5] = t, x, y, yaw, yaw_rate, speed
    head = (head + 1) % cap
    if count < cap:
        count += 1
    P[_HEAD], P[_VIEWS] = head, count
    i = head - count
    if i < 0:
        i += cap
    r = ring + _VIEW * i                            # the oldest view kept
    v = max(P[r + 5], 0.0)
    sch = np.empty(_KNOT - 1)      # t_kin, t_fuzzy, g_p, g_r, g_o, ki at the perceived speed
    _schedule_at(P, v, sch)
    P[_T_KIN], P[_T_FUZZY], P[_G_OUT], P[_KI_LAT] = sch[0], sch[1], sch[4], sch[5]
    s, e_y, heading, kappa = project_point(g, slot, P[r + 1], P[r + 2], False, 0.0)
    e_psi = wrap(_heading_seen(P, ring, i, head, count, cap) - heading)
    kappa_p = _curvature(g, s + v * P[_T_KIN])
    P[_DKIN] = math.atan(P[_WHEELBASE] * kappa_p) + _understeer(P, v * v * kappa_p)  # eq. 3 + learnt understeer
    e_p = e_y + v * P[_T_FUZZY] * math.sin(e_psi)
    e_r = P[r + 4] - v * kappa
    P[_S], P[_EY], P[_EPSI], P[_EP], P[_ER] = s, e_y, e_psi, e_p, e_r
    _observe(P, P[r + 4], v, v * v * kappa, dt)
    return sch[2] * e_p, sch[3] * e_r


@njit(cache=True)
def _pedal_positions(P, t, speed, dt):
    """(throttle, brake_pedal) at time t: the pedal schedule, the speed holder's PI if active."""
    thr, brk = _scheduled(_schedule(P), t)
    if P[_HOLDER] == 0.0 or t < P[_SH_FROM]:
        return thr, brk
    if P[_SH_HAS_UNTIL] != 0.0 and t >= P[_SH_UNTIL]:
        return (P[_LAST_THR] if P[_SH_HOLD] != 0.0 else thr), brk
    err = P[_SH_SPEED] - speed
    kp = P[_SH_KP]
    u = P[_INTEGRAL] + kp * err
    if 0.0 < u < 1.0 or (u >= 1.0 and err < 0.0) or (u <= 0.0 and err > 0.0):
        P[_INTEGRAL] += P[_SH_KI] * err * dt       # anti-windup: integrate only when not pushing a limit
    u = min(1.0, max(0.0, P[_INTEGRAL] + kp * err))
    P[_LAST_THR] = u
    return u, brk


@njit(cache=True)
def pedals_and_clutch(P, t, speed, dt, clutch_speed):
    """(throttle, brake_pedal, clutch) of a pedal state (:func:`pedal_state`) at time t and speed
    (m/s): :func:`_pedal_positions`, the clutch pressed below ``clutch_speed``. The steering
    robot's pedals, the same code as the autopilot's."""
    thr, brk = _pedal_positions(P, t, speed, dt)
    return thr, brk, 1.0 if speed < clutch_speed else 0.0


@njit(cache=True)
def _act(P, d_fz):
    """Period part 2, after the fuzzy pilot's d_fz (times the scheduled output gain): lateral trim,
    steering rate and angle limits, pedals, clutch. Returns (road_wheel_angle, throttle, brake_pedal, clutch)."""
    t, speed, dt = P[_T_NOW], P[_SPEED_NOW], P[_DT]
    ki = P[_KI_LAT]
    if dt > 0.0 and ki != 0.0:
        tr = P[_TRIM] - ki * P[_EY] * dt
        P[_TRIM] = min(P[_I_LIM], max(-P[_I_LIM], tr))
    target = P[_DKIN] + P[_G_OUT] * d_fz + P[_TRIM] - P[_OB_W] * P[_OB_DHAT]
    delta = P[_DELTA]
    step_max = P[_MAX_RATE] * dt
    d = delta + min(step_max, max(-step_max, target - delta))
    d = min(P[_MAX_ANGLE], max(-P[_MAX_ANGLE], d))
    P[_DELTA] = d
    thr, brk, clutch = pedals_and_clutch(P, t, speed, dt, P[_CLUTCH_SPEED])
    return d, thr, brk, clutch


@njit(cache=True)
def _period(g, slot, P, fb, ib, t, x, y, yaw, yaw_rate, speed, dt):
    """One period in one compiled call: :func:`_perceive`, the fuzzy pilot (tables ``fb, ib``),
    :func:`_act`. Returns (road_wheel_angle, throttle, brake_pedal, clutch, delta_fuzzy, fis flags),
    delta_fuzzy the correction added (the fuzzy system's output times the scheduled output gain)."""
    e = np.empty(2)
    e[0], e[1] = _perceive(g, slot, P, t, x, y, yaw, yaw_rate, speed, dt)
    d_fz, f = fuzzy.evaluate_tables(fb, ib, e)
    d, thr, brk, clutch = _act(P, d_fz)
    return d, thr, brk, clutch, P[_G_OUT] * d_fz, f


def speed_schedule(cfg) -> np.ndarray:
    """The pilot's speed schedule, rows (V, t_kin, t_fuzzy, g_p, g_r, g_o, ki) (SCHEDULE_FIELDS), from
    ``cfg["speed_schedule"]`` (columns of equal length, speeds strictly increasing, every value
    finite and within SCHEDULE_BOUNDS); without it, one row of the scalar settings
    (kinematic.preview_time, fuzzy_pilot.preview_time, gains 1, fuzzy_pilot.integral_gain): the
    paper's fixed-gain pilot; those scalars beside the schedule are refused (one definition each).
    ValueError naming the field and the value otherwise."""
    table = cfg.get("speed_schedule")
    if table is None:
        return np.array([[0.0, float(cfg["kinematic"]["preview_time"]), float(cfg["fuzzy_pilot"]["preview_time"]),
                          1.0, 1.0, 1.0, float(cfg["fuzzy_pilot"].get("integral_gain", 0.0))]])
    for sec, key in (("kinematic", "preview_time"), ("fuzzy_pilot", "preview_time"), ("fuzzy_pilot", "integral_gain")):
        if key in cfg.get(sec, {}):
            raise ValueError(f"{sec}.{key} = {cfg[sec][key]!r}: not allowed beside speed_schedule, which sets it "
                             f"per speed")
    if not isinstance(table, dict) or set(table) != set(SCHEDULE_FIELDS):
        raise ValueError(f"speed_schedule = {table!r}: needs exactly the columns {', '.join(SCHEDULE_FIELDS)}")
    cols = []
    for name in SCHEDULE_FIELDS:
        col = table[name]
        lo, hi = SCHEDULE_BOUNDS[name]
        if (not isinstance(col, list) or not col or len(col) != len(table["speed"])
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and lo <= v <= hi for v in col)):
            raise ValueError(f"speed_schedule.{name} = {col!r}: needs {len(table['speed'])} numbers in [{lo}, {hi}] "
                             f"(one per speed knot)")
        cols.append([float(v) for v in col])
    if any(b <= a for a, b in zip(cols[0], cols[0][1:])):
        raise ValueError(f"speed_schedule.speed = {table['speed']!r}: must be strictly increasing")
    return np.array(cols).T.copy()


#: the yaw observer's settings (``yaw_observer`` in config/autopilot.yaml): name -> (bounds, unit)
OBSERVER_FIELDS = {"gain": ((0.0, 2.0), "1"), "time_constant": ((0.005, 10.0), "s"), "model_lag": ((0.005, 2.0), "s"),
                   "limit": ((0.0, 0.6), "rad"), "min_speed": ((0.5, 50.0), "m/s"),
                   "fade_acceleration": ((0.1, 50.0), "m/s^2")}


def yaw_observer(cfg):
    """(gain, time_constant, model_lag, limit, min_speed, fade_acceleration) of ``cfg["yaw_observer"]`` (every field
    required, finite, within OBSERVER_FIELDS' bounds); without the section, gain 0 (the paper's
    pilot, no observer). ValueError naming the field and the value otherwise."""
    sec = cfg.get("yaw_observer")
    if sec is None:
        return (0.0, 1.0, 1.0, 0.0, 1.0, 1.0)
    if not isinstance(sec, dict) or set(sec) != set(OBSERVER_FIELDS):
        raise ValueError(f"yaw_observer = {sec!r}: needs exactly the fields {', '.join(OBSERVER_FIELDS)}")
    out = []
    for name, ((lo, hi), unit) in OBSERVER_FIELDS.items():
        v = sec[name]
        if not (isinstance(v, (int, float)) and not isinstance(v, bool) and lo <= v <= hi):
            raise ValueError(f"yaw_observer.{name} = {v!r}: needs a number in [{lo}, {hi}] {unit}")
        out.append(float(v))
    return tuple(out)


#: bounds of the speed schedule's columns (units: m/s, s, s, 1, 1, 1, rad/(m s))
SCHEDULE_BOUNDS = {"speed": (0.0, 120.0), "kinematic_preview_time": (0.0, 3.0), "fuzzy_preview_time": (0.0, 5.0),
                   "preview_error_gain": (0.0, 20.0), "yaw_rate_error_gain": (0.0, 20.0), "output_gain": (0.0, 20.0),
                   "integral_gain": (0.0, 5.0)}


def pedal_state(pedals: PedalPlan, tail=None) -> np.ndarray:
    """A fresh state array holding ``pedals`` (its schedule and speed holder, as
    :func:`_pedal_positions` reads them) and then ``tail`` (more float64 values, e.g. the pilot's
    speed schedule): the one layout of a driver's pedal state, used by the autopilot and by the
    steering robot (``steering_robot.SteeringRobot``)."""
    sh, sch = pedals.speed_holder, pedals._table
    tail = np.zeros(0) if tail is None else np.asarray(tail, dtype=float)
    P = np.zeros(_STATE + sch.size + tail.size)
    P[_N_SCHED] = len(sch)
    P[_STATE:_STATE + sch.size] = sch.ravel()
    P[_STATE + sch.size:] = tail
    if sh is not None:
        P[_HOLDER], P[_SH_SPEED], P[_SH_KP], P[_SH_KI], P[_SH_FROM] = 1.0, sh.speed, sh.kp, sh.ki, sh.from_time
        P[_SH_HAS_UNTIL] = sh.until is not None
        P[_SH_UNTIL] = sh.until if sh.until is not None else 0.0
        P[_SH_HOLD] = sh.after == "hold"
        P[_INTEGRAL] = P[_LAST_THR] = sh.throttle_initial
    return P


class Autopilot:
    """Kinematic + fuzzy pilot following ``trajectory`` (an ``iesp_autopilot.trajectory.Trajectory``).

    The per-period work is compiled (numba): ``step`` is one compiled call (:func:`_period`:
    perception, the steering fuzzy system, action); the state lives in one float64 array."""

    def __init__(self, trajectory, cfg=None, pedals: Optional[PedalPlan] = None, wheelbase=None):
        cfg = load_config() if cfg is None else cfg
        self.cfg = cfg
        self.trajectory = trajectory
        self.pedals = pedals if pedals is not None else PedalPlan()
        self.wheelbase = float(wheelbase if wheelbase is not None else cfg["vehicle"]["wheelbase"])
        self.k_us = float(cfg["kinematic"].get("understeer_gradient", 0.0))
        self.a_us = float(cfg["kinematic"].get("understeer_limit_acceleration", 0.0))
        self.course_weight = cfg["fuzzy_pilot"].get("course_weight", 0.0)
        if not (isinstance(self.course_weight, (int, float)) and 0.0 <= self.course_weight <= 1.0):
            raise ValueError(f"fuzzy_pilot.course_weight = {self.course_weight!r}: needs a number in [0, 1]")
        if not (math.isfinite(self.a_us) and 0.0 <= self.a_us <= 50.0):
            raise ValueError(f"kinematic.understeer_limit_acceleration = {self.a_us!r}: needs a number in [0, 50] m/s^2")
        self.speed_schedule = speed_schedule(cfg)
        self.delay = float(cfg["reaction_delay"])
        self.max_angle = float(cfg["steering"]["max_angle"])
        self.max_rate = float(cfg["steering"]["max_rate"])
        self.clutch_speed = float(cfg["clutch"]["press_below_speed"])
        self.i_lim = float(cfg["fuzzy_pilot"].get("integral_limit", 0.0))
        self.observer = yaw_observer(cfg)
        self.fis = fuzzy.compile_fis(cfg["fuzzy"]["steering"])
        self.reset()

    def reset(self):
        self.trajectory.reset_projection()
        self._n_delay = None           # set by the first step's dt
        self._fz = (0.0, 0)             # the fuzzy pilot's last (output, flags)
        knots = self.speed_schedule
        P = pedal_state(self.pedals, knots.ravel())
        P[_N_KNOTS] = len(knots)
        P[_WHEELBASE], P[_K_US], P[_A_US] = self.wheelbase, self.k_us, self.a_us
        P[_COURSE] = self.course_weight
        P[_MAX_ANGLE], P[_MAX_RATE], P[_CLUTCH_SPEED] = self.max_angle, self.max_rate, self.clutch_speed
        P[_I_LIM] = self.i_lim
        P[_OB_GAIN], P[_OB_TAU], P[_OB_LAG], P[_OB_LIM], P[_OB_VMIN], P[_OB_AFADE] = self.observer
        self._state = P

    @property
    def delta(self):
        """rad, the last commanded road-wheel angle."""
        return float(self._state[_DELTA])

    @property
    def trim(self):
        """rad, the lateral trim (integral of the lateral error)."""
        return float(self._state[_TRIM])

    @property
    def diagnostics(self) -> PilotDiagnostics:
        """The last period's :class:`PilotDiagnostics` (of the delayed view)."""
        P, (d_fz, f) = self._state, self._fz
        return PilotDiagnostics(s=float(P[_S]), lateral_error=float(P[_EY]), heading_error=float(P[_EPSI]),
                                preview_error=float(P[_EP]), yaw_rate_error=float(P[_ER]),
                                delta_kinematic=float(P[_DKIN]), delta_fuzzy=float(d_fz),
                                delta_trim=float(P[_TRIM]), delta=float(P[_DELTA]),
                                flags=tuple("steering_fis_" + n for n in fuzzy.flag_names(f)) if f else ())

    def _start(self, dt):
        """First period: the reaction delay in whole periods of dt, and room for its views."""
        self._n_delay = max(0, int(round(self.delay / dt)))
        P = np.zeros(len(self._state) + _VIEW * (self._n_delay + 1))
        P[:len(self._state)] = self._state
        P[_N_DELAY] = self._n_delay
        self._state = P

    # ------------------------------------------------------------------ one period
    def step(self, view, dt):
        """DriverInput for the sample ``view`` (a :class:`View` or any object with its fields)."""
        if self._n_delay is None:
            self._start(dt)
        traj, fis = self.trajectory, self.fis
        d, thr, brk, clutch, d_fz, f = _period(traj._geo, traj._slot, self._state, fis.fb, fis.ib, view.t, view.x,
                                               view.y, view.yaw, view.yaw_rate, view.speed, dt)
        self._fz = (d_fz, f)
        return DriverInput(d, thr, brk, clutch)
