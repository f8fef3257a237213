"""Tyre-fault (burst / deflation) detector from the four wheel speeds (indirect-TPMS principle).

Each wheel's spin rate is brought to the CG's longitudinal speed with the same kinematics as the
reference speed (``iesp_common.speed``: front wheels times cos(steer), the yaw-rate track term
removed) and compared with the other wheel of its axle. A deflating tyre's rolling radius drops
(about 0.05 m when flat on the saloon, 16 %), so its wheel spins *faster* than the others; a
flat tyre with its rolling resistance multiplied and little grip then slows down and stops
(the wheel reads *zero*). The relative deviation d_i = (v_i - v_partner) / median of the four is
low-pass filtered (time constant ``tau``) and a wheel is declared faulty when

* filtered d_i > ``over_read`` (rolling radius lost; ``over_read_driven`` on the driven axle,
  whose inner wheel over-reads by its traction slip: 5 % at 0.7 g and 1.3 m/s^2 on the FWD
  saloon), or
* filtered d_i < -``under_read`` (wheel slowing to a stop) while the car coasts or accelerates
  gently (|a_x| below ``ax_max``: a braked wheel in an ABS cycle under-reads too),

for at least ``confirm`` s; detection runs only above ``v_min`` and with |a_x| < ``ax_max``
(traction or brake slip of a sound wheel is not a radius change). A burst tyre does not heal:
the fault is latched until ``reset()`` or standstill (a stopped car may have had its wheel
changed). At most one wheel is declared faulty.

Compiled with numba (:func:`fault_update`, called by the controller tick, on the parameter
vector of :meth:`TyreFaultDetector.__init__` and a state vector of filtered deviations, timers
and the faulty wheel).
"""
from dataclasses import dataclass
import math

from numba import njit
import numpy as np

from iesp_common import speed
from iesp_common.speed import pymin
from iesp_common.wheels import FL, FR, RL, RR

PARTNER = (FR, FL, RR, RL)

# parameter vector (R_W and HALF_TRACK as speed's, for speed.rolling_speeds), then the thresholds
R_W, HALF_TRACK, OVER, OVER_READ_MAX, UNDER_READ, TAU, CONFIRM, AX_MAX, V_MIN, V_CLEAR = 0, 1, 5, 9, 10, 11, 12, 13, 14, 15
N_PARAMS = 16
# state vector: filtered deviation and timer per wheel, the faulty wheel (-1: none)
DEV, TIMER, FAULTY = 0, 4, 8
N_STATE = 9


@dataclass(frozen=True)
class FaultParams:
    over_read: float = 0.04
    over_read_driven: float = 0.12
    over_read_max: float = 0.25
    under_read: float = 0.3
    tau: float = 0.2
    confirm: float = 0.1
    ax_max: float = 2.5
    v_min: float = 5.0
    v_clear: float = 0.5

    @classmethod
    def from_config(cls, cfg):
        f = cfg.get("fault_detector") or {}
        return cls(**{k: float(v) for k, v in f.items() if k in cls.__dataclass_fields__})


def driven_wheels(cfg):
    axle = str(cfg.get("vehicle", {}).get("driven_axle", "front"))
    return {"front": (FL, FR), "rear": (RL, RR), "all": (FL, FR, RL, RR)}[axle]


@njit(cache=True)
def fault_reset(st):
    st[DEV:FAULTY] = 0.0
    st[FAULTY] = -1.0


@njit(cache=True)
def fault_update(p, st, wheels, yaw_rate, ax, steer, v_est, has_v, dt, braked):
    """Faulty wheel index or -1 (see :meth:`TyreFaultDetector.update`); ``braked``: bit i set
    while wheel i is braked; ``has_v``: ``v_est`` is an estimate (not the first period)."""
    if has_v and v_est < p[V_CLEAR]:
        fault_reset(st)
        return -1
    if st[FAULTY] < 0.0:
        vs = np.empty(4)
        speed.rolling_speeds(p, wheels, yaw_rate, steer, vs)
        good = np.empty(4)
        if speed.sort_non_nan(vs, good) == 4 and abs(ax) < p[AX_MAX]:
            med = 0.5 * (good[1] + good[2])
            if med > p[V_MIN]:
                a = pymin(1.0, dt / p[TAU]) if p[TAU] > 0.0 else 1.0
                for i in range(4):
                    j = PARTNER[i]
                    if braked & (1 << i) or braked & (1 << j):
                        continue
                    d = (vs[i] - vs[j]) / med     # against the other wheel of the same axle
                    st[DEV + i] += a * (d - st[DEV + i])
                    x = st[DEV + i]
                    bad = p[OVER + i] < x < p[OVER_READ_MAX] or x < -p[UNDER_READ]
                    st[TIMER + i] = st[TIMER + i] + dt if bad else 0.0
                i = 0
                for j in range(1, 4):
                    if st[TIMER + j] > st[TIMER + i]:
                        i = j
                if st[TIMER + i] >= p[CONFIRM]:
                    st[FAULTY] = i
    return int(st[FAULTY])


class TyreFaultDetector:
    """Parameters and state of :func:`fault_update`. ``state``: a view of an ECU's state vector
    to keep them in (default: its own)."""

    def __init__(self, p, wheel_radius, track_front, track_rear, driven=(FL, FR), state=None):
        self.p = p
        over = [p.over_read_driven if i in driven else p.over_read for i in (FL, FR, RL, RR)]
        self.params = np.array([wheel_radius, 0.5 * track_front, 0.5 * track_front, 0.5 * track_rear,
                                0.5 * track_rear, *over, p.over_read_max, p.under_read, p.tau, p.confirm,
                                p.ax_max, p.v_min, p.v_clear], dtype=np.float64)
        self.state = np.zeros(N_STATE) if state is None else state
        self.reset()

    def reset(self):
        fault_reset(self.state)

    @property
    def faulty(self):
        """Index of the faulty wheel (FL, FR, RL, RR) or None."""
        i = int(self.state[FAULTY])
        return None if i < 0 else i

    @property
    def rear(self):
        return self.faulty in (RL, RR)

    @property
    def front(self):
        return self.faulty in (FL, FR)

    def update(self, wheel_speeds, yaw_rate, ax, steer, v_est, dt, flags, braked=(False,) * 4):
        """Faulty wheel index or None; appends ``tyre_fault_<i>`` while a fault is latched.

        ``braked[i]``: wheel i is being braked (the driver's pedal or this ECU's corrective brake
        of the last period): its brake slip makes it read slow and its partner look fast, so the
        pair's test is held (filter and timer frozen) while either wheel of the axle is braked."""
        w = np.array([math.nan if x is None else x for x in wheel_speeds], dtype=np.float64)
        mask = sum(1 << i for i, b in enumerate(braked) if b)
        i = fault_update(self.params, self.state, w, float(yaw_rate), float(ax), float(steer),
                         0.0 if v_est is None else float(v_est), v_est is not None, float(dt), mask)
        if i < 0:
            return None
        flags.append(f"tyre_fault_{i}")
        return i
