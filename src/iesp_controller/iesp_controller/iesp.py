"""The paper's Improved ESP: fuzzy DeltaMyaw (BetaErr, PsidotErr) and Sugeno engine torque cut
on the shared pipeline (``pipeline.StabilityController``), behind production-ESC activation dead
bands. Registered as controller ``iesp`` (entry point group ``iesp.controllers``).

The law (:func:`iesp_law`) is compiled with numba and fused with the pipeline's stages into one
kernel per tick (:func:`iesp_tick`).
"""
from dataclasses import dataclass

from numba import njit
import numpy as np

from iesp_common import fuzzy
from iesp_common.speed import pymin

from .pipeline import (CONTROL, DEFAULT_CONFIG, F_CUT_FIS, F_DM_FIS, IESP_CALIBRATED, O_E_BETA, O_E_PSI, O_FAULT,
                       O_LIMIT, P_LAW, ZEROED, StabilityController, dead_band, post, pre, push_fis_flags)

# the law's parameters in P: the activation bands; its fuzzy systems: DeltaMyaw, torque cut
BETA_ERR, PSI_DOT_ERR, LIMIT, FAULT_SCALE = range(P_LAW, P_LAW + 4)
FIS_DM, FIS_CUT = 0, 1


@dataclass(frozen=True)
class ActivationParams:
    """Production-ESC activation thresholds (config ``activation``): the fuzzy inputs are the
    errors beyond a dead band that covers the reference's accuracy in normal, stable driving,
    so the IESP stays passive (exactly 0 N m, no torque cut) there. ``fault_scale`` multiplies
    the bands once a tyre fault is latched (0: the paper's band-less controller)."""
    beta_err: float = 0.0      # rad
    psi_dot_err: float = 0.0   # rad/s
    limit: float = 0.0         # rad/s (eq. 17)
    fault_scale: float = 0.0

    @classmethod
    def from_config(cls, cfg):
        a = cfg.get("activation") or {}
        return cls(beta_err=float(a.get("beta_err", 0.0)), psi_dot_err=float(a.get("psi_dot_err", 0.0)),
                   limit=float(a.get("limit", 0.0)), fault_scale=float(a.get("fault_scale", 0.0)))


@njit(cache=True)
def iesp_law(P, S, F, FF, FI, e_beta, e_psi_dot, limit, fault_latched):
    """Corrective yaw moment (N m) and torque cut (%) of the two fuzzy systems, fed with the
    errors beyond the activation bands; their flags into ``F``."""
    k = P[FAULT_SCALE] if fault_latched else 1.0
    eb = dead_band(e_beta, k * P[BETA_ERR])
    ep = dead_band(e_psi_dot, k * P[PSI_DOT_ERR])
    x = np.empty(2)
    if eb == 0.0 and ep == 0.0:
        dm, f1 = 0.0, 0                # inside both bands: passive (the FIS would give ~1e-15)
    else:
        x[0], x[1] = eb, ep
        fb, ib = fuzzy.system_tables(FF, FI, FIS_DM)
        dm, f1 = fuzzy.evaluate_tables(fb, ib, x)
    lim_db = k * P[LIMIT]
    x[0] = limit - lim_db if limit > lim_db else pymin(limit, 0.0)
    fb, ib = fuzzy.system_tables(FF, FI, FIS_CUT)
    cut, f2 = fuzzy.evaluate_tables(fb, ib, x[:1])
    push_fis_flags(F, F_DM_FIS, f1)
    push_fis_flags(F, F_CUT_FIS, f2)
    return dm, cut


@njit(cache=True)
def iesp_tick(P, S, IO, F, FF, FI):
    """One IESP period: the pipeline's stages around :func:`iesp_law`; returns the flag count."""
    status = pre(P, S, IO, F)
    if status == ZEROED:
        return F[0]
    dm, cut = 0.0, 0.0
    if status == CONTROL:
        dm, cut = iesp_law(P, S, F, FF, FI, IO[O_E_BETA], IO[O_E_PSI], IO[O_LIMIT], IO[O_FAULT] != 0.0)
    return post(P, S, IO, F, dm, cut)


class Iesp(StabilityController):
    """The paper's IESP: fuzzy DeltaMyaw (BetaErr, PsidotErr) and Sugeno engine torque cut,
    fed with the errors beyond the activation dead bands (``ActivationParams``)."""
    name = "iesp"
    #: the shipped calibration: the hand one (documented) with the calibration tool's output over it
    default_config_files = (DEFAULT_CONFIG, IESP_CALIBRATED)
    _tick = staticmethod(iesp_tick)

    def __init__(self, cfg=None):
        super().__init__(cfg)
        defs = self.cfg["fuzzy"]
        self.fis_dm = fuzzy.compile_fis(defs["delta_m_yaw"])
        self.fis_cut = fuzzy.compile_fis(defs["engine_torque_cut"])
        self.activation = a = ActivationParams.from_config(self.cfg)
        self._set_law([a.beta_err, a.psi_dot_err, a.limit, a.fault_scale], (self.fis_dm, self.fis_cut))

    def _control(self, e_beta, e_psi_dot, limit, dt, flags):
        return self._compiled_control(iesp_law, float(e_beta), float(e_psi_dot), float(limit),
                                      self.fault_latched, flags)
