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

Compiled with numba (:func:`wheel_slip_into`, :func:`modulator_step`, called by the ABS tick on
the modulator's parameter and state vectors); :func:`wheel_slip` and :class:`BrakeModulator`
are their Python entries.
"""
import math

from numba import njit
import numpy as np

from iesp_common import fuzzy

# parameter vector: rate gain, factor_min, slip-rate filter tau, v_min
RATE_GAIN, FACTOR_MIN, TAU, V_MIN = range(4)
N_PARAMS = 4
# state vector: apply factor, last finite slip, whether there is one, filtered slip rate (x 4)
K, SLIP_PREV, HAS_PREV, SLIP_RATE = 0, 4, 8, 12
N_STATE = 16


@njit(cache=True)
def wheel_slip_into(wheel_speeds, v_ref, yaw_rate, steer, wheel_radius, half_tracks, out):
    """Longitudinal slip per wheel (> 0 braking) from wheel spin rates and the reference speed."""
    c = math.cos(steer)
    for i in range(4):
        side = 1.0 if i % 2 == 0 else -1.0
        v_i = v_ref - side * yaw_rate * half_tracks[i]      # wheel-centre longitudinal speed
        if i < 2:
            v_i = v_i / c if c > 0.1 else v_i
        out[i] = (v_i - wheel_speeds[i] * wheel_radius) / v_i if v_i > 0.1 else math.nan


def wheel_slip(wheel_speeds, v_ref, yaw_rate, steer, wheel_radius, half_tracks):
    """Longitudinal slip per wheel (> 0 braking) from wheel spin rates and the reference speed (a list)."""
    out = np.empty(4)
    wheel_slip_into(np.array(wheel_speeds, dtype=np.float64), float(v_ref), float(yaw_rate), float(steer),
                    float(wheel_radius), np.array(half_tracks, dtype=np.float64), out)
    return out.tolist()


@njit(cache=True)
def modulator_reset(st):
    st[K:K + 4] = 1.0
    st[SLIP_PREV:] = 0.0


@njit(cache=True)
def modulator_step(p, st, fb, ib, demand, slip, v_ref, dt, flags):
    """Apply factors (``st[K:K + 4]``) for demands [4] (0..1) and slips [4]; updates the state.
    ``flags[i]``: wheel i's fuzzy flags where the evaluation fell back to its safe value (0 else)."""
    flags[:] = 0
    if v_ref < p[V_MIN]:
        modulator_reset(st)
        return
    a = dt / (p[TAU] + dt)
    x = np.empty(3)
    for i in range(4):
        s = slip[i]
        if math.isfinite(s):
            if st[HAS_PREV + i] != 0.0:
                raw = (s - st[SLIP_PREV + i]) / dt
                st[SLIP_RATE + i] += a * (raw - st[SLIP_RATE + i])
            st[SLIP_PREV + i] = s
            st[HAS_PREV + i] = 1.0
        x[0], x[1], x[2] = demand[i], s, st[SLIP_RATE + i]
        u, f = fuzzy.evaluate_tables(fb, ib, x)
        if f & (fuzzy.FLAG_NAN | fuzzy.FLAG_NO_RULE):
            flags[i] = f
        k = st[K + i] + p[RATE_GAIN] * u * dt
        st[K + i] = p[FACTOR_MIN] if k < p[FACTOR_MIN] else (1.0 if k > 1.0 else k)


class BrakeModulator:
    """Parameters, fuzzy tables and state of :func:`modulator_step`. ``state``: a view of an ECU's
    state vector to keep them in (default: its own)."""

    def __init__(self, definition, rate_gain, factor_min=0.0, slip_rate_tau=0.01, v_min=2.0, state=None):
        self.fis = fuzzy.compile_fis(definition)
        self.params = np.array([rate_gain, factor_min, slip_rate_tau, v_min], dtype=np.float64)
        self.state = np.zeros(N_STATE) if state is None else state
        self.reset()

    @property
    def k(self):
        return self.state[K:K + 4].tolist()

    @property
    def slip_rate(self):
        return self.state[SLIP_RATE:SLIP_RATE + 4].tolist()

    def reset(self):
        modulator_reset(self.state)

    def step(self, demand, slip, v_ref, dt, flags):
        """Apply factors [4] for demands [4] (0..1) and slips [4]; updates the state."""
        f = np.zeros(4, dtype=np.int64)
        modulator_step(self.params, self.state, self.fis.fb, self.fis.ib, np.array(demand, dtype=np.float64),
                       np.array(slip, dtype=np.float64), float(v_ref), float(dt), f)
        for i in range(4):
            flags.extend(f"modulator_{i}_{n}" for n in fuzzy.flag_names(int(f[i])))
        return self.k
