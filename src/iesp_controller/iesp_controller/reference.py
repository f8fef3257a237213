"""Reference model ("monotrack steady state"), eq. 9-14, and the errors of eq. 15-17.

* eq. 9:  psi_dot_kin = tan(delta) / l * V
* eq. 10: psi_dot_ref = tan(delta) / (l (1 + k_us V^2)) * V
* eq. 14: psi_dot_limit = mu_y_max * g / V            (magnitude, V floored at v_min)
* the target is "the lowest value among eq. 9-14": the smallest magnitude of eq. 9, 10 and
  14, with the sign of the steering (eq. 16 writes min(psi_dot_ref; psi_dot_limit));
* eq. 11: beta_ref = curvature * (b - k_ps V^2) with the curvature of eq. 10,
  tan(delta) / (l (1 + k_us V^2)); applied to the *selected* curvature target / V, so that
  beta_ref and the yaw-rate target describe the same (friction-limited) circle;
* eq. 15: e_beta = beta - beta_ref; eq. 16: e_psi_dot = psi_dot - target;
* eq. 17: Limit = |psi_dot_ref| - psi_dot_limit (> 0: the driver asks beyond adherence).

Compiled with numba (:func:`reference_values`, called by the controller tick).
"""
from dataclasses import dataclass
import math

from numba import njit
import numpy as np

from iesp_common.constants import G
from iesp_common.speed import pymax, pymin

# ReferenceParams.array(): the parameter vector of reference_values (MU_FAULT NaN: none)
WHEELBASE, B, K_US, K_PS, MU_Y_MAX, V_MIN, MU_FAULT = range(7)
N_PARAMS = 7


@dataclass(frozen=True)
class ReferenceParams:
    wheelbase: float     # l, m
    b: float             # CG to rear axle, m
    k_us: float          # s^2/m^2
    k_ps: float          # s^2
    mu_y_max: float
    v_min: float = 3.0   # m/s
    mu_y_max_fault: float = None  # usable adherence with a burst / flat tyre (None: mu_y_max)

    @classmethod
    def from_config(cls, cfg):
        v, r = cfg["vehicle"], cfg["reference"]
        return cls(wheelbase=float(v["lf"]) + float(v["lr"]), b=float(v["lr"]),
                   k_us=float(r["k_us"]), k_ps=float(r["k_ps"]), mu_y_max=float(r["mu_y_max"]),
                   v_min=float(r.get("v_min", 3.0)),
                   mu_y_max_fault=None if r.get("mu_y_max_fault") is None else float(r["mu_y_max_fault"]))

    def array(self):
        """The parameter vector of :func:`reference_values` (indices WHEELBASE ... MU_FAULT)."""
        return np.array([self.wheelbase, self.b, self.k_us, self.k_ps, self.mu_y_max, self.v_min,
                         math.nan if self.mu_y_max_fault is None else self.mu_y_max_fault])


@dataclass(frozen=True)
class Reference:
    psi_dot_kin: float     # eq. 9
    psi_dot_ref: float     # eq. 10
    psi_dot_limit: float   # eq. 14 (>= 0)
    psi_dot_target: float  # lowest of eq. 9, 10, 14 in magnitude, sign of the steering
    beta_ref: float        # eq. 11 on the selected curvature
    limit: float           # eq. 17


@njit(cache=True)
def reference_values(delta, v, p, fault):
    """The fields of :class:`Reference` (in its order) for road-wheel angle ``delta`` (rad) at
    speed ``v``, ``p`` = ``ReferenceParams.array()``; see :func:`reference`."""
    mu = p[MU_Y_MAX] if not fault or math.isnan(p[MU_FAULT]) else p[MU_FAULT]
    v_eff = pymax(v, p[V_MIN])
    t = math.tan(delta)
    kin = t / p[WHEELBASE] * v                                  # eq. 9
    ref = t / (p[WHEELBASE] * (1.0 + p[K_US] * v * v)) * v      # eq. 10
    lim = mu * G / v_eff                          # eq. 14
    mag = pymin(pymin(abs(kin), abs(ref)), lim)
    target = math.copysign(mag, ref) if ref != 0.0 else 0.0
    beta_ref = target / v_eff * (p[B] - p[K_PS] * v * v)      # eq. 11, selected curvature
    return kin, ref, lim, target, beta_ref, abs(ref) - lim


def reference(delta, v, p, fault=False):
    """Reference yaw rate and slip angle for road-wheel angle ``delta`` (rad) at speed ``v``;
    ``fault``: a tyre fault is latched, eq. 13-14 use ``mu_y_max_fault`` (a car on three sound
    tyres and a flat one cannot reach the sound car's lateral limit)."""
    return Reference(*reference_values(float(delta), float(v), p.array(), bool(fault)))
