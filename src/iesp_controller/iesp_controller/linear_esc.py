"""Classic linear ESC baseline: yaw-rate PID plus slip-angle PI, same pipeline and dispenser.

dM = -(kp_psi e + ki_psi int(e) + kd_psi de/dt)(e = deadband(e_psi_dot))
     + kp_beta eb + ki_beta int(eb)              (eb = deadband(e_beta))
with the integrators clamped to +-integrator_limit (N m) and frozen while dM saturates
(anti-windup); torque cut = clip(cut_gain * Limit, 0, cut_max). Signs as the fuzzy IESP:
the moment opposes e_psi_dot and follows e_beta. Gains: the calibration's ``linear_esc`` block,
by default ``config/linear_esc.yaml``. Registered as controller ``linear``.
"""
from iesp_common.config import config_file, read_yaml

from .pipeline import DEFAULT_CONFIG, StabilityController, dead_band

DEFAULT_LINEAR_CONFIG = config_file("iesp_controller", "linear_esc.yaml")


class LinearEsc(StabilityController):
    """``cfg``: the pipeline's calibration (``config/iesp.yaml``'s blocks) plus a ``linear_esc``
    block of gains; a ``cfg`` without that block takes the gains of ``config/linear_esc.yaml``."""
    name = "linear"
    default_config_files = (DEFAULT_CONFIG, DEFAULT_LINEAR_CONFIG)

    def __init__(self, cfg=None):
        super().__init__(cfg)
        g = self.cfg["linear_esc"] if "linear_esc" in self.cfg else read_yaml(DEFAULT_LINEAR_CONFIG)["linear_esc"]
        self.g = {k: float(v) for k, v in g.items()}
        self.reset()

    def reset(self):
        super().reset()
        self.i_psi = 0.0
        self.i_beta = 0.0
        self.e_prev = None

    def _control(self, e_beta, e_psi_dot, limit, dt, flags):
        g = self.g
        e = dead_band(e_psi_dot, g["deadband_psi_dot"])
        eb = dead_band(e_beta, g["deadband_beta"])
        de = 0.0 if self.e_prev is None else (e - self.e_prev) / dt
        self.e_prev = e
        p = -(g["kp_psi_dot"] * e + g["kd_psi_dot"] * de) + g["kp_beta"] * eb
        dm = p - self.i_psi + self.i_beta
        if abs(dm) < self.dm_max:     # anti-windup: integrate only while not saturated
            lim = g["integrator_limit"]
            self.i_psi = min(max(self.i_psi + g["ki_psi_dot"] * e * dt, -lim), lim)
            self.i_beta = min(max(self.i_beta + g["ki_beta"] * eb * dt, -lim), lim)
        cut = min(max(g["cut_gain"] * limit, 0.0), g["cut_max"])
        return dm, cut
