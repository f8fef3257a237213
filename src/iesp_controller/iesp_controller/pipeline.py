"""The shared pipeline of the shipped stability controllers (paper Figure 10).

input checks -> speed estimate -> reference (eq. 9-14) -> slip-angle estimate -> errors
(eq. 15-17) -> ``_control`` (the only part a controller changes) -> saturation -> dispenser
(eq. 18-22). ``iesp.Iesp`` (fuzzy, the paper's), ``NoControl`` (here) and ``linear_esc.LinearEsc``
differ only in ``_control``; a plug-in controller may subclass ``StabilityController`` the same
way, or implement ``iesp_common.controllers.Controller`` from scratch.

Never raises in ``step``: NaN/inf sensor values are replaced (yaw rate, a_y -> the command is
zeroed: no corrective brake and no torque cut from an invalid input), NaN steering falls back
to the measured road-wheel angle then 0, an invalid dt to the nominal period; every
substitution is named in ``diagnostics.flags``.
"""
import math

from iesp_common.config import config_file, read_yaml
from iesp_common.loads import LoadParams, wheel_loads
from iesp_common.signals import EspCommand, EspDiagnostics, ZERO4
from iesp_common.speed import SpeedEstimator
from iesp_common.validate import wheel_speeds_or_nan, finite_or

from .dispenser import dispense
from .estimator import EstimatorParams, SlipAngleEstimator
from .fault import FaultParams, TyreFaultDetector, driven_wheels
from .reference import ReferenceParams, reference

DEFAULT_CONFIG = config_file("iesp_controller", "iesp.yaml")


def load_config(path=DEFAULT_CONFIG):
    return read_yaml(path)


class StabilityController:
    """Shared pipeline; subclasses implement ``_control``. ``cfg``: the calibration (the blocks
    of ``config/iesp.yaml``); None reads that file."""
    name = "base"
    #: the calibration files of ``cfg=None`` (iesp_common.controllers.calibration merges a user's over them)
    default_config_files = (DEFAULT_CONFIG,)

    def __init__(self, cfg=None):
        cfg = load_config() if cfg is None else cfg
        self.cfg = cfg
        veh = cfg["vehicle"]
        self.track_front = float(veh["track_front"])
        self.track_rear = float(veh["track_rear"])
        self.wheel_radius = float(veh["wheel_radius"])
        self.dt_nominal = float(cfg.get("control", {}).get("dt_nominal", 0.005))
        self.dm_max = float(cfg.get("control", {}).get("delta_m_yaw_max", 5000.0))
        self.ref_params = ReferenceParams.from_config(cfg)
        self.load_params = LoadParams.from_vehicle(veh)
        e = cfg["estimator"]
        self.speed = SpeedEstimator(self.wheel_radius, self.track_front, self.track_rear,
                                    e["accel_tolerance"], e["accel_select"])
        self.beta_est = SlipAngleEstimator(EstimatorParams.from_config(cfg))
        wo = e.get("wheel_outlier")
        self.wheel_outlier = None if wo is None else float(wo)
        fd = cfg.get("fault_detector")
        self.fault = None if fd is None else TyreFaultDetector(
            FaultParams.from_config(cfg), self.wheel_radius, self.track_front, self.track_rear,
            driven_wheels(cfg))
        self.brake_gate = float((fd or {}).get("brake_gate", 20.0))
        self._last_brake = ZERO4
        self.fault_latched = False   # set by ``step`` before ``_control``: a tyre fault is latched

    def _reject_outliers(self, wheels, flags):
        """Leave out of the speed estimate (as NaN) a wheel whose spin rate is more than
        ``estimator.wheel_outlier`` (relative) below the median of the others: a locked or
        burst wheel must not drag the reference speed (and with it beta and the references)
        to zero. At most one wheel is left out; none below 1 rad/s median."""
        good = sorted(w for w in wheels if not math.isnan(w))
        if len(good) < 4:
            return wheels
        med = 0.5 * (good[1] + good[2])
        if med < 1.0:
            return wheels
        i = min(range(4), key=lambda j: wheels[j])
        if wheels[i] < (1.0 - self.wheel_outlier) * med:
            flags.append(f"wheel_{i}_rejected")
            wheels = list(wheels)
            wheels[i] = math.nan
        return wheels

    @classmethod
    def from_yaml(cls, path=DEFAULT_CONFIG, **kw):
        return cls(load_config(path), **kw)

    def reset(self):
        self.speed.reset()
        self.beta_est.reset()
        self._last_brake = ZERO4
        self.fault_latched = False
        if self.fault is not None:
            self.fault.reset()

    def _control(self, e_beta, e_psi_dot, limit, dt, flags):
        """Corrective yaw moment (N m, CCW +) and engine torque cut (%)."""
        raise NotImplementedError

    def step(self, sensors, driver, dt):
        """One control period: ``(EspCommand, EspDiagnostics)``; never raises."""
        flags = []
        dt = finite_or(dt, self.dt_nominal, "dt", flags)
        if dt <= 0.0:
            flags.append("dt_nonpositive")
            dt = self.dt_nominal
        yaw = finite_or(sensors.yaw_rate, math.nan, "yaw_rate", flags)
        ay = finite_or(sensors.ay, math.nan, "ay", flags)
        ax = finite_or(sensors.ax, 0.0, "ax", flags)
        steer_meas = finite_or(sensors.road_wheel_angle, 0.0, "road_wheel_angle_meas", flags)
        steer = finite_or(driver.road_wheel_angle, steer_meas, "road_wheel_angle_cmd", flags)
        wheels = wheel_speeds_or_nan(sensors.wheel_speeds, flags)
        faulty = None
        if self.fault is not None and math.isfinite(yaw):
            pedal = finite_or(driver.brake_pedal, 0.0, "brake_pedal", flags)
            braked = tuple(pedal > 0.0 or abs(b) > self.brake_gate for b in self._last_brake)
            faulty = self.fault.update(wheels, yaw, ax, steer_meas, self.speed.v, dt, flags, braked)
            if faulty is not None:   # a burst / flat tyre's wheel says nothing about the car's speed
                wheels = list(wheels)
                wheels[faulty] = math.nan
        if self.wheel_outlier is not None and faulty is None:
            wheels = self._reject_outliers(wheels, flags)
        if math.isnan(yaw) or math.isnan(ay):
            # no meaningful estimate or error: hold the estimators, command nothing
            return EspCommand(), EspDiagnostics(v_est=self.speed.v or 0.0,
                                                beta_est=self.beta_est.beta,
                                                flags=tuple(flags) + ("command_zeroed",))
        v = self.speed.update(wheels, yaw, ax, steer_meas, dt, flags)
        ref = reference(steer, v, self.ref_params, fault=faulty is not None)
        axle = None if faulty is None else ("rear" if self.fault.rear else "front")
        beta = self.beta_est.update(v, yaw, ax, ay, dt, flags, fault_axle=axle, steer=steer_meas)
        e_beta = beta - ref.beta_ref                    # eq. 15
        e_psi = yaw - ref.psi_dot_target                # eq. 16
        self.fault_latched = faulty is not None
        if v < self.ref_params.v_min:
            if "low_speed" not in flags:
                flags.append("low_speed")
            dm, cut = 0.0, 0.0
        else:
            dm, cut = self._control(e_beta, e_psi, ref.limit, dt, flags)
        if abs(dm) > self.dm_max:
            flags.append("delta_m_yaw_saturated")
            dm = math.copysign(self.dm_max, dm)
        cut = min(max(cut, 0.0), 100.0)
        if dm:
            brake = dispense(dm, wheel_loads(ax, ay, self.load_params),
                             self.track_front, self.track_rear, self.wheel_radius)
        else:
            brake = ZERO4
        self._last_brake = tuple(brake)
        cmd = EspCommand(brake_delta=tuple(brake), engine_torque_cut=cut, delta_m_yaw=dm)
        diag = EspDiagnostics(beta_est=beta, beta_ref=ref.beta_ref, psi_dot_ref=ref.psi_dot_ref,
                              psi_dot_limit=ref.psi_dot_limit, psi_dot_target=ref.psi_dot_target,
                              e_beta=e_beta, e_psi_dot=e_psi, limit=ref.limit, v_est=v,
                              delta_m_yaw=dm, engine_torque_cut=cut, flags=tuple(flags))
        return cmd, diag


def dead_band(e, db):
    """Soft threshold: 0 inside +-db, e shifted towards 0 by db outside (continuous, no step)."""
    return math.copysign(abs(e) - db, e) if abs(e) > db else 0.0


class NoControl(StabilityController):
    """No stability control: zero corrective brake, zero torque cut (diagnostics still filled)."""
    name = "none"

    def _control(self, e_beta, e_psi_dot, limit, dt, flags):
        return 0.0, 0.0
