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
"""
from dataclasses import dataclass
import math

from iesp_common.wheels import FL, FR, RL, RR

PARTNER = (FR, FL, RR, RL)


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


class TyreFaultDetector:
    def __init__(self, p, wheel_radius, track_front, track_rear, driven=(FL, FR)):
        self.p = p
        self.over = tuple(p.over_read_driven if i in driven else p.over_read for i in (FL, FR, RL, RR))
        self.r = float(wheel_radius)
        self.half_track = (0.5 * track_front, 0.5 * track_front, 0.5 * track_rear, 0.5 * track_rear)
        self.reset()

    def reset(self):
        self.dev = [0.0, 0.0, 0.0, 0.0]
        self.timer = [0.0, 0.0, 0.0, 0.0]
        self.faulty = None          # index of the faulty wheel (FL, FR, RL, RR) or None

    @property
    def rear(self):
        return self.faulty in (RL, RR)

    @property
    def front(self):
        return self.faulty in (FL, FR)

    def corrected(self, wheel_speeds, yaw_rate, steer):
        c = math.cos(steer)
        side = (1.0, -1.0, 1.0, -1.0)
        out = []
        for i in (FL, FR, RL, RR):
            w = wheel_speeds[i]
            if w is None or not math.isfinite(w):
                out.append(math.nan)
            else:
                out.append(w * self.r * (c if i in (FL, FR) else 1.0) + side[i] * yaw_rate * self.half_track[i])
        return out

    def update(self, wheel_speeds, yaw_rate, ax, steer, v_est, dt, flags, braked=(False,) * 4):
        """Faulty wheel index or None; appends ``tyre_fault_<i>`` while a fault is latched.

        ``braked[i]``: wheel i is being braked (the driver's pedal or this ECU's corrective brake
        of the last period): its brake slip makes it read slow and its partner look fast, so the
        pair's test is held (filter and timer frozen) while either wheel of the axle is braked."""
        p = self.p
        if v_est is not None and v_est < p.v_clear:
            self.reset()
            return None
        if self.faulty is None:
            vs = self.corrected(wheel_speeds, yaw_rate, steer)
            good = sorted(v for v in vs if not math.isnan(v))
            if len(good) == 4 and abs(ax) < p.ax_max:
                med = 0.5 * (good[1] + good[2])
                if med > p.v_min:
                    a = min(1.0, dt / p.tau) if p.tau > 0.0 else 1.0
                    for i in range(4):
                        if braked[i] or braked[PARTNER[i]]:
                            continue
                        d = (vs[i] - vs[PARTNER[i]]) / med     # against the other wheel of the same axle
                        self.dev[i] += a * (d - self.dev[i])
                        x = self.dev[i]
                        bad = self.over[i] < x < p.over_read_max or x < -p.under_read
                        self.timer[i] = self.timer[i] + dt if bad else 0.0
                    i = max(range(4), key=lambda j: self.timer[j])
                    if self.timer[i] >= p.confirm:
                        self.faulty = i
        if self.faulty is not None:
            flags.append(f"tyre_fault_{self.faulty}")
        return self.faulty
