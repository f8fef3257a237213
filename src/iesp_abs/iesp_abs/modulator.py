"""Fuzzy brake modulator (paper Figure 9), one per wheel.

Inputs per wheel: ``Demand`` (the wheel's request - driver pedal share plus the IESP's
corrective brake - over its actuator limit), ``Slip`` sigma and ``SlipRate`` sigma_dot; output
``ApplyRate`` in [-1, 1]. The modulator integrates it into an apply factor k in [factor_min, 1]:
dk/dt = rate_gain * ApplyRate, and the wheel gets k * request. Releasing when the slip is high
or rising fast and re-applying when it recovers gives the ABS pressure cycle.

Slip is estimated from the wheel speeds and the reference speed (``iesp_common.speed``):
sigma = (V - v_wheel) / V with v_wheel the wheel's rolling speed brought to the CG (same
correction as the speed estimator); the paper's "real slip" is used only with
``use_true_slip: true``. Below ``v_min`` slip is undefined: k is set to 1 (request through).
A NaN slip gives the fuzzy safe output (hold k) and a flag.
"""
import math

from iesp_common import fuzzy


def wheel_slip(wheel_speeds, v_ref, yaw_rate, steer, wheel_radius, half_tracks):
    """Longitudinal slip per wheel (> 0 braking) from wheel spin rates and the reference speed."""
    c = math.cos(steer)
    side = (1.0, -1.0, 1.0, -1.0)
    out = []
    for i, w in enumerate(wheel_speeds):
        v_i = v_ref - side[i] * yaw_rate * half_tracks[i]      # wheel-centre longitudinal speed
        if i < 2:
            v_i = v_i / c if c > 0.1 else v_i
        out.append((v_i - w * wheel_radius) / v_i if v_i > 0.1 else math.nan)
    return out


class BrakeModulator:
    def __init__(self, definition, rate_gain, factor_min=0.0, slip_rate_tau=0.01, v_min=2.0):
        self.fis = fuzzy.compile_fis(definition)
        self.rate_gain = float(rate_gain)
        self.factor_min = float(factor_min)
        self.tau = float(slip_rate_tau)
        self.v_min = float(v_min)
        self.reset()

    def reset(self):
        self.k = [1.0] * 4
        self.slip_prev = [None] * 4
        self.slip_rate = [0.0] * 4

    def step(self, demand, slip, v_ref, dt, flags):
        """Apply factors [4] for demands [4] (0..1) and slips [4]; updates the state."""
        if v_ref < self.v_min:
            self.reset()
            return list(self.k)
        a = dt / (self.tau + dt)
        for i in range(4):
            s = slip[i]
            if math.isfinite(s):
                if self.slip_prev[i] is not None:
                    raw = (s - self.slip_prev[i]) / dt
                    self.slip_rate[i] += a * (raw - self.slip_rate[i])
                self.slip_prev[i] = s
            u, f = self.fis.evaluate(demand[i], s, self.slip_rate[i])
            if f & (fuzzy.FLAG_NAN | fuzzy.FLAG_NO_RULE):
                flags.extend(f"modulator_{i}_{n}" for n in fuzzy.flag_names(f))
            k = self.k[i] + self.rate_gain * u * dt
            self.k[i] = self.factor_min if k < self.factor_min else (1.0 if k > 1.0 else k)
        return list(self.k)
