"""Vertical wheel loads from the measured accelerations: the paper's eq. 4-8.

Axes ISO 8855 (x forward, y left): ``ax`` > 0 accelerating, ``ay`` > 0 in a left bend.
Read physically (the paper's eq. 4-5 leave the sign convention of a_long/a_trasv and the
per-axle/per-wheel split implicit):

* eq. 5, longitudinal transfer of the *axle*: dFv = m * ax * h_G / l, taken off the front
  axle and put on the rear (braking, ax < 0, loads the front); each wheel takes dFv / 2, so
  that the axle loads change by m*ax*h_G/l and the total stays m*g;
* eq. 6, total lateral transfer: dFroll = m * h_G * ay / c (c = track), split between the
  axles by the roll stiffness ratio (eq. 7-8): dFroll_R = dFroll / (1 + K_rollF/K_rollR),
  dFroll_F = dFroll - dFroll_R; in a left bend (ay > 0) the right wheels gain dFroll_axle
  and the left wheels lose it (eq. 4);
* a negative load (wheel lift) is clipped to 0 (then the sum is no longer m*g), and so is a load
  that is not a number; a load above the car's weight m*g is clipped to m*g (no wheel carries
  more than the whole car; only a physically impossible finite a_x or a_y, say 1e300 m/s^2, gets
  there, whose transfer overflows to inf, and the dispenser and the ABS then made NaN torques of it).

Compiled with numba (:func:`loads_into`, called by the ECU ticks); :func:`wheel_loads` is its
Python entry.
"""
from dataclasses import dataclass

from numba import njit
import numpy as np

from .constants import G
from .wheels import FL, FR, RL, RR, N_WHEELS

# LoadParams.array(): the parameter vector of loads_into
MASS, H_G, LF, LR, TRACK, K_ROLL_RATIO = range(6)
N_PARAMS = 6


@dataclass(frozen=True)
class LoadParams:
    mass: float            # kg
    h_g: float             # m, CG height
    lf: float              # m, CG to front axle
    lr: float              # m, CG to rear axle
    track: float           # m, c of eq. 6
    k_roll_ratio: float    # K_rollF / K_rollR (eq. 7)

    @classmethod
    def from_vehicle(cls, v):
        """From a ``vehicle:`` YAML block (track = mean of front and rear)."""
        return cls(mass=float(v["mass"]), h_g=float(v["h_g"]), lf=float(v["lf"]),
                   lr=float(v["lr"]), track=0.5 * (float(v["track_front"]) + float(v["track_rear"])),
                   k_roll_ratio=float(v["k_roll_ratio"]))

    def array(self):
        """The parameter vector of :func:`loads_into` (indices MASS ... K_ROLL_RATIO)."""
        return np.array([self.mass, self.h_g, self.lf, self.lr, self.track, self.k_roll_ratio])


@njit(cache=True)
def loads_into(ax, ay, p, fz):
    """Vertical loads [FL, FR, RL, RR] in N (eq. 4-8) into ``fz`` for accelerations ax, ay in
    m/s^2; ``p`` = ``LoadParams.array()``."""
    mass, h_g, lf, lr = p[MASS], p[H_G], p[LF], p[LR]
    l = lf + lr
    fz_f = mass * G * lr / l          # static axle loads F_vF(s), F_vR(s)
    fz_r = mass * G * lf / l
    d_long = mass * ax * h_g / l        # eq. 5 (axle)
    d_roll = mass / p[TRACK] * h_g * ay  # eq. 6
    d_roll_r = d_roll / (1.0 + p[K_ROLL_RATIO])   # eq. 7
    d_roll_f = d_roll - d_roll_r                 # eq. 8
    fz[FL] = 0.5 * (fz_f - d_long) - d_roll_f
    fz[FR] = 0.5 * (fz_f - d_long) + d_roll_f
    fz[RL] = 0.5 * (fz_r + d_long) - d_roll_r
    fz[RR] = 0.5 * (fz_r + d_long) + d_roll_r
    weight = mass * G
    for i in range(N_WHEELS):
        if not fz[i] > 0.0:
            fz[i] = 0.0
        elif fz[i] > weight:       # no tyre carries more than the car: a huge finite ax or ay
            fz[i] = weight         # (whose transfer overflows to inf, or inf - inf = NaN: 0 above)


def wheel_loads(ax, ay, p):
    """Vertical loads [FL, FR, RL, RR] in N (eq. 4-8) for accelerations ax, ay in m/s^2 (a list)."""
    fz = np.empty(N_WHEELS)
    loads_into(float(ax), float(ay), p.array(), fz)
    return fz.tolist()
