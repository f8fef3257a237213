"""Vehicle speed from wheel speeds and the longitudinal accelerometer (ESP/ABS reference speed).

Method: each wheel's rolling speed ``omega * r_w`` is brought to the CG's longitudinal speed
(front wheels times cos(steer); the yaw-rate track term ``+- yaw_rate * track / 2`` removed);
then, with ax the measured longitudinal acceleration:

* braking (ax < -accel_select): braked wheels under-read, so the fastest wheel is a lower
  bound: v = max(fastest wheel, v_prev + (ax - accel_tolerance) dt) - while every wheel slips
  the estimate is the integral of the measured deceleration, and it snaps back up to a wheel
  that spins up in an ABS release;
* traction (ax > accel_select): driven wheels over-read, the slowest wheel is an upper bound:
  v = min(slowest wheel, v_prev + (ax + accel_tolerance) dt);
* otherwise the mean of the two middle wheels;

each step limited to +-accel_max * dt (sensor spikes). NaN wheel speeds are left out;
with none valid the estimate integrates ax alone (flagged).

Compiled with numba: :func:`speed_update` is the per-tick kernel (the ECU ticks call it from
their own compiled code, on their parameter and state vectors); :class:`SpeedEstimator` holds
those vectors and is its Python entry. :func:`pymax` / :func:`pymin` are Python's ``max`` /
``min`` of two floats for compiled code (the first argument on ties and NaN, so signed zeros
come out as the pure-Python cores gave them).
"""
import math

from numba import njit
import numpy as np

from .wheels import FL, FR, RL, RR

# parameter vector: wheel radius, half tracks [FL, FR, RL, RR], accel tolerance, select, max
R_W, HALF_TRACK, TOL, SELECT, JUMP = 0, 1, 5, 6, 7
N_PARAMS = 8
# state vector: the last estimate and whether there is one
V, HAS_V = 0, 1
N_STATE = 2
#: speed_update's flags: bit i = wheel i NaN (left out), AX_ONLY = no valid wheel
AX_ONLY = 16


@njit(cache=True)
def pymax(a, b):
    """Python's ``max(a, b)``: ``a`` unless ``b > a``."""
    return b if b > a else a


@njit(cache=True)
def pymin(a, b):
    """Python's ``min(a, b)``: ``a`` unless ``b < a``."""
    return b if b < a else a


@njit(cache=True)
def rolling_speeds(p, wheels, yaw_rate, steer, out):
    """Each wheel's rolling speed brought to the CG's longitudinal speed, into ``out`` (NaN
    for a non-finite wheel speed); ``p`` a vector with R_W and HALF_TRACK as here."""
    c = math.cos(steer)
    for i in (FL, FR, RL, RR):
        w = wheels[i]
        side = 1.0 if i == FL or i == RL else -1.0   # left wheels run slower in a CCW (left) turn
        if not math.isfinite(w):
            out[i] = math.nan
        else:
            out[i] = w * p[R_W] * (c if i == FL or i == FR else 1.0) + side * yaw_rate * p[HALF_TRACK + i]


@njit(cache=True)
def sort_non_nan(a, out):
    """The non-NaN values of ``a`` sorted into ``out`` (stable insertion sort); returns how many."""
    n = 0
    for x in a:
        if math.isnan(x):
            continue
        j = n
        while j > 0 and out[j - 1] > x:
            out[j] = out[j - 1]
            j -= 1
        out[j] = x
        n += 1
    return n


@njit(cache=True)
def speed_update(p, st, wheels, yaw_rate, ax, steer, dt):
    """Speed estimate (m/s, >= 0) and flags (bit i: wheel i NaN, AX_ONLY); updates ``st``."""
    vw = np.empty(4)
    rolling_speeds(p, wheels, yaw_rate, steer, vw)
    flags = 0
    for i in range(4):
        if math.isnan(vw[i]):
            flags |= 1 << i
    vs = np.empty(4)
    n = sort_non_nan(vw, vs)
    if n == 0:
        flags |= AX_ONLY
        if st[HAS_V] == 0.0:
            return 0.0, flags
        st[V] = pymax(0.0, st[V] + ax * dt)
        return st[V], flags
    if st[HAS_V] == 0.0:
        st[V] = pymax(0.0, 0.5 * (vs[(n - 1) // 2] + vs[n // 2]))
        st[HAS_V] = 1.0
        return st[V], flags
    prev = st[V]
    jump = p[JUMP] * dt
    if ax < -p[SELECT]:      # braking: the fastest wheel is a lower bound of the speed
        v = pymax(vs[n - 1], prev + (ax - p[TOL]) * dt)
        v = pymin(v, prev + jump)
    elif ax > p[SELECT]:     # traction: the slowest wheel is an upper bound
        v = pymin(vs[0], prev + (ax + p[TOL]) * dt)
        v = pymax(v, prev - jump)
    else:                    # coasting: wheels are honest, median with a rate limit
        v = pymin(pymax(0.5 * (vs[(n - 1) // 2] + vs[n // 2]), prev - jump), prev + jump)
    st[V] = pymax(0.0, v)
    return st[V], flags


class SpeedEstimator:
    """Parameters and state of :func:`speed_update`. ``state``: a view of an ECU's state vector
    to keep the estimate in (default: its own)."""

    def __init__(self, wheel_radius, track_front, track_rear, accel_tolerance=0.5, accel_select=0.5,
                 accel_max=15.0, state=None):
        self.params = np.array([wheel_radius, 0.5 * track_front, 0.5 * track_front, 0.5 * track_rear,
                                0.5 * track_rear, accel_tolerance, accel_select, accel_max], dtype=np.float64)
        self.state = np.zeros(N_STATE) if state is None else state
        self.reset()

    @property
    def v(self):
        """The last estimate (m/s), None before the first."""
        return float(self.state[V]) if self.state[HAS_V] else None

    def reset(self, v=None):
        self.state[V] = 0.0 if v is None else v
        self.state[HAS_V] = 0.0 if v is None else 1.0

    def update(self, wheel_speeds, yaw_rate, ax, steer, dt, flags):
        """Speed estimate (m/s, >= 0); appends flag strings to ``flags``."""
        w = np.array([math.nan if x is None else x for x in wheel_speeds], dtype=np.float64)
        v, f = speed_update(self.params, self.state, w, float(yaw_rate), float(ax), float(steer), float(dt))
        flags.extend(speed_flag_names(f))
        return v


def speed_flag_names(f):
    """The flag strings of :func:`speed_update`'s flags ``f``."""
    out = [f"wheel_speed_{i}_nan" for i in range(4) if f & (1 << i)]
    return out + ["speed_from_ax_only"] if f & AX_ONLY else out
