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
"""
from dataclasses import dataclass
import math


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


class SlipAngleEstimator:
    def __init__(self, p):
        self.p = p
        self.beta = 0.0

    def reset(self):
        self.beta = 0.0

    def beta_linear(self, v, yaw_rate, ay, c_scale=1.0):
        p = self.p
        return p.lr * yaw_rate / v - p.mass * p.lf * ay / ((p.lf + p.lr) * p.c_r * c_scale)

    def update(self, v, yaw_rate, ax, ay, dt, flags, fault_axle=None, steer=0.0):
        p = self.p
        if p.roll_gain:
            ay = ay / (1.0 + p.roll_gain)   # body roll: the sensor sees g sin(phi) ~ roll_gain a_y on top
        if v < p.v_min:
            flags.append("low_speed")
            self.beta = 0.0 if v <= 0.1 else max(-p.beta_max, min(p.beta_max,
                                                                    self.beta_linear(v, yaw_rate, ay)))
            return self.beta
        b = self.beta
        # a rear tyre fault (burst / flat): the rear-axle observer with the damaged axle's
        # stiffness (fault_c_scale C_r); a front fault leaves the rear-axle observer valid
        scale = p.fault_c_scale if fault_axle == "rear" else 1.0
        lin = self.beta_linear(v, yaw_rate, ay, scale)
        tau = p.tau_linear if (abs(ay) < p.ay_linear and abs(lin - b) < p.disagreement) else p.tau_nonlinear
        rate = (ay * math.cos(b) - ax * math.sin(b)) / v - yaw_rate + (lin - b) / tau
        b += rate * dt
        if abs(b) > p.beta_max:
            flags.append("beta_saturated")
            b = math.copysign(p.beta_max, b)
        self.beta = b
        return b
