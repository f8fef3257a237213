"""Yaw-moment dispenser, eq. 18-22: corrective yaw moment -> signed brake torque per wheel.

* eq. 18-20: M_F = (Fz_FL + Fz_FR) / Fz_tot * dM, M_R = (Fz_RL + Fz_RR) / Fz_tot * dM, loads
  from eq. 4-8 (``iesp_common.loads``);
* eq. 21: front, one wheel only: |dT_F| = 2 r_w |M_F| / c_F on the wheel whose braking gives
  the requested sign. In ISO 8855 axes (y left, z up) a brake force on a *left* wheel gives a
  *counter-clockwise* (positive) moment: positive dM brakes FL, negative dM brakes FR (the
  paper's "right for positive" holds in its z-down axes, where positive yaw is clockwise);
* eq. 22: rear, both wheels with opposite sign: dT_R = 2 r_w M_R / c_R shared as +dT_R/2 on
  RL and -dT_R/2 on RR (positive dM: more brake left, less brake right);
* c_F, c_R are taken as the full track widths: with them a single-wheel force 2 M_F / c_F at
  c_F/2 from the centre line gives exactly M_F (and the rear pair exactly M_R); the paper's
  text calls them "half the width", which would double the moment.

Output torques are *signed deltas* added to the driver's brake by the ABS; a brake torque
cannot be negative, so the ABS moves any reduction that the driver's brake on that wheel
cannot absorb to the other wheel of the same axle as extra brake (same yaw-moment sign):
``iesp_abs.distributor.add_corrective``.

Compiled with numba (:func:`dispense_into`, called by the controller tick).
"""
from numba import njit
import numpy as np

from iesp_common.wheels import FL, FR, RL, RR


@njit(cache=True)
def dispense_into(delta_m_yaw, loads, track_front, track_rear, wheel_radius, out):
    """Signed corrective brake torques [FL, FR, RL, RR] (N m) for ``delta_m_yaw`` (N m) into ``out``."""
    out[:] = 0.0
    total = loads[FL] + loads[FR] + loads[RL] + loads[RR]          # eq. 20
    if delta_m_yaw == 0.0 or total <= 0.0:
        return
    m_f = (loads[FL] + loads[FR]) / total * delta_m_yaw            # eq. 18
    m_r = (loads[RL] + loads[RR]) / total * delta_m_yaw            # eq. 19
    t_f = 2.0 * wheel_radius / track_front * m_f                   # eq. 21
    t_r = 2.0 * wheel_radius / track_rear * m_r                    # eq. 22
    out[FL if t_f > 0.0 else FR] = abs(t_f)
    out[RL] = 0.5 * t_r
    out[RR] = -0.5 * t_r


def dispense(delta_m_yaw, loads, track_front, track_rear, wheel_radius):
    """Signed corrective brake torques [FL, FR, RL, RR] (N m) for ``delta_m_yaw`` (N m), a list."""
    out = np.empty(4)
    dispense_into(float(delta_m_yaw), np.asarray(loads, dtype=np.float64), float(track_front),
                  float(track_rear), float(wheel_radius), out)
    return out.tolist()


def yaw_moment(brake_torques, track_front, track_rear, wheel_radius):
    """Yaw moment (N m, CCW positive) of brake torques [FL, FR, RL, RR] (longitudinal forces only)."""
    half = (0.5 * track_front, -0.5 * track_front, 0.5 * track_rear, -0.5 * track_rear)  # y of each wheel
    # force on wheel i: F_x = -T_i / r_w at lateral position y_i: M_z = -y_i * F_x
    return sum(y * t / wheel_radius for y, t in zip(half, brake_torques))
