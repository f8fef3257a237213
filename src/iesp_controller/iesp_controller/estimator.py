"""Slip-angle (beta) estimator from ESP sensors only: a complementary filter.

Two estimates of beta, both from yaw rate, accelerations and the speed estimate:

* kinematic (exact, drifts): beta_dot = (a_y cos(beta) - a_x sin(beta)) / V - psi_dot,
  integrated; valid whatever the tyres do (burst included), but sensor offsets and road bank
  make the integral drift;
* linear single-track, rear axle (no drift, valid in the linear tyre range only): the rear
  axle force from the steady-state moment balance F_yr = m a_y lf / l and the rear slip angle
  alpha_r = beta - lr psi_dot / V = -F_yr / C_r give
  beta_lin = lr psi_dot / V - m lf a_y / (l C_r)  (the same relation as eq. 11's k_ps).

The filter integrates the kinematic rate and pulls towards beta_lin with time constant
tau: beta_dot_est = kinematic + (beta_lin - beta_est) / tau. tau = tau_linear while
|a_y| < ay_linear and the two agree within ``disagreement``; tau_nonlinear otherwise (near
the adherence limit, or a burst tyre whose stiffness collapsed: trust the kinematics).
Roll compensation: on a rolling body the lateral accelerometer also measures g sin(phi), and
phi is proportional to a_y (roll gradient): a_y,meas = (1 + roll_gain) a_y; the estimator divides
by (1 + roll_gain) first (estimator.roll_gain, 0 = off; on the saloon 0.095, identified in
steady cornering: 4.9 deg/g roll gradient). Without it the kinematic integral drifts by
roll_gain a_y / V (about 1.5 deg/s at 0.7 g) and the estimate sits about 1.4 deg low.
Below v_min beta is undefined: the estimate is set to beta_lin clamped (0 at standstill) and
flagged.

Compiled with numba (:func:`beta_update`, called by the controller tick, on the parameter vector
``EstimatorParams.array()`` and a one-element state vector).
"""
from dataclasses import dataclass, fields
import math

from numba import njit
import numpy as np

from iesp_common.speed import pymax, pymin

# EstimatorParams.array(): the fields in order
MASS, LF, LR, C_R, TAU_LINEAR, TAU_NONLINEAR, AY_LINEAR, DISAGREEMENT, BETA_MAX, V_MIN, ROLL_GAIN, \
    FAULT_C_SCALE = range(12)
N_PARAMS = 12
N_STATE = 1          # beta
#: beta_update's flags
LOW_SPEED, BETA_SATURATED = 1, 2


@dataclass(frozen=True)
class EstimatorParams:
    mass: float
    lf: float
    lr: float
    c_r: float               # rear axle cornering stiffness, N/rad
    tau_linear: float = 0.7
    tau_nonlinear: float = 3.0
    ay_linear: float = 7.5
    disagreement: float = 0.05
    beta_max: float = 1.0
    v_min: float = 3.0
    roll_gain: float = 0.0   # lateral accelerometer roll sensitivity: a_y,meas = (1 + roll_gain) a_y
    fault_c_scale: float = 0.6    # damaged rear axle's cornering stiffness / sound one

    @classmethod
    def from_config(cls, cfg):
        v, e = cfg["vehicle"], cfg["estimator"]
        return cls(mass=float(v["mass"]), lf=float(v["lf"]), lr=float(v["lr"]),
                   c_r=float(v["cornering_stiffness_rear"]), tau_linear=float(e["tau_linear"]),
                   tau_nonlinear=float(e["tau_nonlinear"]), ay_linear=float(e["ay_linear"]),
                   disagreement=float(e["disagreement"]), beta_max=float(e["beta_max"]),
                   v_min=float(cfg["reference"].get("v_min", 3.0)),
                   roll_gain=float(e.get("roll_gain", 0.0)),
                   fault_c_scale=float(e.get("fault_c_scale", 0.6)))

    def array(self):
        """The parameter vector of :func:`beta_update` (the fields in order)."""
        return np.array([float(getattr(self, f.name)) for f in fields(self)])


@njit(cache=True)
def beta_linear(p, v, yaw_rate, ay, c_scale):
    """The linear single-track (rear axle) slip angle."""
    return p[LR] * yaw_rate / v - p[MASS] * p[LF] * ay / ((p[LF] + p[LR]) * p[C_R] * c_scale)


@njit(cache=True)
def beta_update(p, st, v, yaw_rate, ax, ay, dt, rear_fault):
    """One filter step: ``(beta, flags)`` (LOW_SPEED, BETA_SATURATED); ``st[0]`` is beta.
    ``rear_fault``: a rear tyre fault is latched."""
    if p[ROLL_GAIN] != 0.0:
        ay = ay / (1.0 + p[ROLL_GAIN])   # body roll: the sensor sees g sin(phi) ~ roll_gain a_y on top
    if v < p[V_MIN]:
        st[0] = 0.0 if v <= 0.1 else pymax(-p[BETA_MAX], pymin(p[BETA_MAX], beta_linear(p, v, yaw_rate, ay, 1.0)))
        return st[0], LOW_SPEED
    b = st[0]
    # a rear tyre fault (burst / flat): the rear-axle observer with the damaged axle's
    # stiffness (fault_c_scale C_r); a front fault leaves the rear-axle observer valid
    scale = p[FAULT_C_SCALE] if rear_fault else 1.0
    lin = beta_linear(p, v, yaw_rate, ay, scale)
    tau = p[TAU_LINEAR] if (abs(ay) < p[AY_LINEAR] and abs(lin - b) < p[DISAGREEMENT]) else p[TAU_NONLINEAR]
    rate = (ay * math.cos(b) - ax * math.sin(b)) / v - yaw_rate + (lin - b) / tau
    b += rate * dt
    flags = 0
    if abs(b) > p[BETA_MAX]:
        flags = BETA_SATURATED
        b = math.copysign(p[BETA_MAX], b)
    st[0] = b
    return b, flags


class SlipAngleEstimator:
    """Parameters and state of :func:`beta_update`. ``state``: a view of an ECU's state vector to
    keep beta in (default: its own)."""

    def __init__(self, p, state=None):
        self.p = p
        self.params = p.array()
        self.state = np.zeros(N_STATE) if state is None else state

    @property
    def beta(self):
        return float(self.state[0])

    def reset(self):
        self.state[0] = 0.0

    def update(self, v, yaw_rate, ax, ay, dt, flags, fault_axle=None, steer=0.0):
        b, f = beta_update(self.params, self.state, float(v), float(yaw_rate), float(ax), float(ay), float(dt),
                           fault_axle == "rear")
        flags.extend(beta_flag_names(f))
        return b


def beta_flag_names(f):
    """The flag strings of :func:`beta_update`'s flags ``f``."""
    return (["low_speed"] if f & LOW_SPEED else []) + (["beta_saturated"] if f & BETA_SATURATED else [])
