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
"""
from dataclasses import dataclass
import math

from iesp_common.constants import G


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


@dataclass(frozen=True)
class Reference:
    psi_dot_kin: float     # eq. 9
    psi_dot_ref: float     # eq. 10
    psi_dot_limit: float   # eq. 14 (>= 0)
    psi_dot_target: float  # lowest of eq. 9, 10, 14 in magnitude, sign of the steering
    beta_ref: float        # eq. 11 on the selected curvature
    limit: float           # eq. 17


def reference(delta, v, p, fault=False):
    """Reference yaw rate and slip angle for road-wheel angle ``delta`` (rad) at speed ``v``;
    ``fault``: a tyre fault is latched, eq. 13-14 use ``mu_y_max_fault`` (a car on three sound
    tyres and a flat one cannot reach the sound car's lateral limit)."""
    mu = p.mu_y_max if not fault or p.mu_y_max_fault is None else p.mu_y_max_fault
    v_eff = max(v, p.v_min)
    t = math.tan(delta)
    kin = t / p.wheelbase * v                               # eq. 9
    ref = t / (p.wheelbase * (1.0 + p.k_us * v * v)) * v    # eq. 10
    lim = mu * G / v_eff                          # eq. 14
    mag = min(abs(kin), abs(ref), lim)
    target = math.copysign(mag, ref) if ref != 0.0 else 0.0
    beta_ref = target / v_eff * (p.b - p.k_ps * v * v)      # eq. 11, selected curvature
    return Reference(kin, ref, lim, target, beta_ref, abs(ref) - lim)
