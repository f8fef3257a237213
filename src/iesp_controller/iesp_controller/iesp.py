"""The paper's Improved ESP: fuzzy DeltaMyaw (BetaErr, PsidotErr) and Sugeno engine torque cut
on the shared pipeline (``pipeline.StabilityController``), behind production-ESC activation dead
bands. Registered as controller ``iesp`` (entry point group ``iesp.controllers``).
"""
from dataclasses import dataclass

from iesp_common import fuzzy

from .pipeline import StabilityController, dead_band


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


class Iesp(StabilityController):
    """The paper's IESP: fuzzy DeltaMyaw (BetaErr, PsidotErr) and Sugeno engine torque cut,
    fed with the errors beyond the activation dead bands (``ActivationParams``)."""
    name = "iesp"

    def __init__(self, cfg=None):
        super().__init__(cfg)
        defs = self.cfg["fuzzy"]
        self.fis_dm = fuzzy.compile_fis(defs["delta_m_yaw"])
        self.fis_cut = fuzzy.compile_fis(defs["engine_torque_cut"])
        self.activation = ActivationParams.from_config(self.cfg)

    def _control(self, e_beta, e_psi_dot, limit, dt, flags):
        a = self.activation
        k = a.fault_scale if self.fault_latched else 1.0
        eb = dead_band(e_beta, k * a.beta_err)
        ep = dead_band(e_psi_dot, k * a.psi_dot_err)
        if eb == 0.0 and ep == 0.0:
            dm, f1 = 0.0, None             # inside both bands: passive (the FIS would give ~1e-15)
        else:
            dm, f1 = self.fis_dm.evaluate(eb, ep)
        lim_db = k * a.limit
        cut, f2 = self.fis_cut.evaluate(limit - lim_db if limit > lim_db else min(limit, 0.0))
        if f1:
            flags.extend("delta_m_yaw_fis_" + n for n in fuzzy.flag_names(f1))
        if f2:
            flags.extend("torque_cut_fis_" + n for n in fuzzy.flag_names(f2))
        return dm, cut
