"""Classic linear ESC baseline: yaw-rate PID plus slip-angle PI, same pipeline and dispenser.

dM = -(kp_psi e + ki_psi int(e) + kd_psi de/dt)(e = deadband(e_psi_dot))
     + kp_beta eb + ki_beta int(eb)              (eb = deadband(e_beta))
with the integrators clamped to +-integrator_limit (N m) and frozen while dM saturates
(anti-windup); torque cut = clip(cut_gain * Limit, 0, cut_max). Signs as the fuzzy IESP:
the moment opposes e_psi_dot and follows e_beta. Gains: the calibration's ``linear_esc`` block;
the shipped calibration is ``config/iesp.yaml`` and ``config/linear_esc.yaml`` (the hand gains)
with ``config/linear_calibrated.yaml`` (the calibration tool's output, every block) over them.
Registered as controller ``linear``.

The law (:func:`linear_law`) is compiled with numba and fused with the pipeline's stages into one
kernel per tick (:func:`linear_tick`).
"""
from numba import njit

from iesp_common.config import config_file, merge_yaml
from iesp_common.speed import pymax, pymin

from .pipeline import (CONTROL, DEFAULT_CONFIG, DM_MAX, O_DT, O_E_BETA, O_E_PSI, O_LIMIT, P_LAW, S_LAW, ZEROED,
                       StabilityController, dead_band, post, pre)

DEFAULT_LINEAR_CONFIG = config_file("iesp_controller", "linear_esc.yaml")
LINEAR_CALIBRATED = config_file("iesp_controller", "linear_calibrated.yaml")
#: the gains, in their order in P
GAINS = ("kp_psi_dot", "ki_psi_dot", "kd_psi_dot", "kp_beta", "ki_beta", "integrator_limit",
         "deadband_psi_dot", "deadband_beta", "cut_gain", "cut_max")
KP_PSI, KI_PSI, KD_PSI, KP_BETA, KI_BETA, I_LIMIT, DB_PSI, DB_BETA, CUT_GAIN, CUT_MAX = range(P_LAW, P_LAW + 10)
# the law's state in S: the integrators, the last error (and whether there is one)
I_PSI, I_BETA, E_PREV, HAS_E_PREV = range(S_LAW, S_LAW + 4)


@njit(cache=True)
def linear_law(P, S, F, FF, FI, e_beta, e_psi_dot, limit, dt):
    """Corrective yaw moment (N m) and torque cut (%); updates the integrators."""
    e = dead_band(e_psi_dot, P[DB_PSI])
    eb = dead_band(e_beta, P[DB_BETA])
    de = 0.0 if S[HAS_E_PREV] == 0.0 else (e - S[E_PREV]) / dt
    S[E_PREV], S[HAS_E_PREV] = e, 1.0
    p = -(P[KP_PSI] * e + P[KD_PSI] * de) + P[KP_BETA] * eb
    dm = p - S[I_PSI] + S[I_BETA]
    if abs(dm) < P[DM_MAX]:     # anti-windup: integrate only while not saturated
        lim = P[I_LIMIT]
        S[I_PSI] = pymin(pymax(S[I_PSI] + P[KI_PSI] * e * dt, -lim), lim)
        S[I_BETA] = pymin(pymax(S[I_BETA] + P[KI_BETA] * eb * dt, -lim), lim)
    cut = pymin(pymax(P[CUT_GAIN] * limit, 0.0), P[CUT_MAX])
    return dm, cut


@njit(cache=True)
def linear_tick(P, S, IO, F, FF, FI):
    """One linear-ESC period: the pipeline's stages around :func:`linear_law`; returns the flag count."""
    status = pre(P, S, IO, F)
    if status == ZEROED:
        return F[0]
    dm, cut = 0.0, 0.0
    if status == CONTROL:
        dm, cut = linear_law(P, S, F, FF, FI, IO[O_E_BETA], IO[O_E_PSI], IO[O_LIMIT], IO[O_DT])
    return post(P, S, IO, F, dm, cut)


class LinearEsc(StabilityController):
    """``cfg``: the pipeline's calibration (``config/iesp.yaml``'s blocks) plus a ``linear_esc``
    block of gains; a ``cfg`` without that block takes the shipped gains (``default_config_files``)."""
    name = "linear"
    default_config_files = (DEFAULT_CONFIG, DEFAULT_LINEAR_CONFIG, LINEAR_CALIBRATED)
    _tick = staticmethod(linear_tick)

    def __init__(self, cfg=None):
        super().__init__(cfg)
        g = self.cfg["linear_esc"] if "linear_esc" in self.cfg else merge_yaml(self.default_config_files)["linear_esc"]
        self.g = {k: float(v) for k, v in g.items()}
        self._set_law([self.g[k] for k in GAINS])
        self.reset()

    @property
    def i_psi(self):
        return float(self._S[I_PSI])

    @property
    def i_beta(self):
        return float(self._S[I_BETA])

    @property
    def e_prev(self):
        return float(self._S[E_PREV]) if self._S[HAS_E_PREV] else None

    def _control(self, e_beta, e_psi_dot, limit, dt, flags):
        return self._compiled_control(linear_law, float(e_beta), float(e_psi_dot), float(limit), float(dt), flags)
