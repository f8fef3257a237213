"""Brake distributor (paper Figure 9): loads by eq. 4-8, driver brake by load, IESP added, lock cap.

* the driver's total brake torque ``pedal * pedal_torque`` is shared in proportion to the
  vertical loads (``iesp_common.loads.wheel_loads``): brake force proportional to load uses
  every tyre at the same friction, the ideal distribution;
* the IESP's signed corrective torques are added (:func:`add_corrective`);
* each wheel is capped at ``mu_lock * Fz * r_w`` (no surface gives more: more only locks the
  wheel) and at the actuator's ``max_torque``.

Compiled with numba (the ``*_into`` kernels, called by the ABS tick); the functions without the
suffix are their Python entries (lists in, lists out).
"""
from numba import njit
import numpy as np

from iesp_common.speed import pymin
from iesp_common.wheels import FL, FR, RL, RR


@njit(cache=True)
def driver_torques_into(pedal, loads, pedal_torque, out):
    """Driver brake torque per wheel (N m), load-proportional, into ``out``."""
    total = loads[0] + loads[1] + loads[2] + loads[3]
    if pedal <= 0.0 or total <= 0.0:
        out[:] = 0.0
        return
    t = pedal * pedal_torque / total
    for i in range(4):
        out[i] = t * loads[i]


@njit(cache=True)
def add_corrective_into(out, delta):
    """``out += delta`` per wheel, never negative, yaw moment kept.

    A reduction larger than the brake on that wheel cannot be realised; the unrealised part
    is added as extra brake on the other wheel of the same axle, which gives the same sign of
    yaw moment (less brake on the left = more brake on the right, in moment terms).
    """
    for i in range(4):
        out[i] = out[i] + delta[i]
    for a, b in ((FL, FR), (RL, RR)):
        for i, j in ((a, b), (b, a)):
            if out[i] < 0.0:
                out[j] -= out[i]
                out[i] = 0.0


@njit(cache=True)
def cap_torques_into(torques, loads, mu_lock, wheel_radius, max_torque):
    """Torques capped in place at the lock limit and the actuator limit; returns the capped
    wheels as bits (bit i: wheel i)."""
    capped = 0
    for i in range(4):
        cap = pymin(mu_lock * loads[i] * wheel_radius, max_torque[i])
        if torques[i] > cap:
            capped |= 1 << i
            torques[i] = cap
    return capped


def _vec(x):
    return np.array(x, dtype=np.float64)


def driver_torques(pedal, loads, pedal_torque):
    """Driver brake torque per wheel (N m), load-proportional."""
    out = np.empty(4)
    driver_torques_into(float(pedal), _vec(loads), float(pedal_torque), out)
    return out.tolist()


def add_corrective(base, delta):
    """``base + delta`` per wheel, never negative, yaw moment kept (see :func:`add_corrective_into`)."""
    out = _vec(base)
    add_corrective_into(out, _vec(delta))
    return out.tolist()


def cap_torques(torques, loads, mu_lock, wheel_radius, max_torque, flags):
    """Torques capped at the lock limit and the actuator limit (flags name capped wheels)."""
    out = _vec(torques)
    capped = cap_torques_into(out, _vec(loads), float(mu_lock), float(wheel_radius), _vec(max_torque))
    flags.extend(f"brake_{i}_capped" for i in range(4) if capped & (1 << i))
    return out.tolist()
