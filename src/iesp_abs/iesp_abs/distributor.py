"""Brake distributor (paper Figure 9): loads by eq. 4-8, driver brake by load, IESP added, lock cap.

* the driver's total brake torque ``pedal * pedal_torque`` is shared in proportion to the
  vertical loads (``iesp_common.loads.wheel_loads``): brake force proportional to load uses
  every tyre at the same friction, the ideal distribution;
* the IESP's signed corrective torques are added (:func:`add_corrective`);
* each wheel is capped at ``mu_lock * Fz * r_w`` (no surface gives more: more only locks the
  wheel) and at the actuator's ``max_torque``.
"""
from iesp_common.wheels import FL, FR, RL, RR


def driver_torques(pedal, loads, pedal_torque):
    """Driver brake torque per wheel (N m), load-proportional."""
    total = sum(loads)
    if pedal <= 0.0 or total <= 0.0:
        return [0.0, 0.0, 0.0, 0.0]
    t = pedal * pedal_torque / total
    return [t * fz for fz in loads]


def add_corrective(base, delta):
    """``base + delta`` per wheel, never negative, yaw moment kept.

    A reduction larger than the brake on that wheel cannot be realised; the unrealised part
    is added as extra brake on the other wheel of the same axle, which gives the same sign of
    yaw moment (less brake on the left = more brake on the right, in moment terms).
    """
    out = [b + d for b, d in zip(base, delta)]
    for a, b in ((FL, FR), (RL, RR)):
        for i, j in ((a, b), (b, a)):
            if out[i] < 0.0:
                out[j] -= out[i]
                out[i] = 0.0
    return out


def cap_torques(torques, loads, mu_lock, wheel_radius, max_torque, flags):
    """Torques capped at the lock limit and the actuator limit (flags name capped wheels)."""
    out = []
    for i, (t, fz, tmax) in enumerate(zip(torques, loads, max_torque)):
        cap = min(mu_lock * fz * wheel_radius, tmax)
        if t > cap:
            flags.append(f"brake_{i}_capped")
            t = cap
        out.append(t)
    return out
