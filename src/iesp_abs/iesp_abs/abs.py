"""ABS ECU core: ``Abs.step(sensors, driver, esp_command, dt) -> Actuators``.

Per period: validate inputs -> reference speed -> loads (eq. 4-8) -> distributor (driver
brake by load + IESP corrective, lock/actuator cap) -> per-wheel fuzzy modulator (slip,
slip rate) -> brake torque = apply factor * request; throttle = driver throttle *
(1 - engine_torque_cut / 100). Never raises: a NaN pedal or corrective torque counts as 0
(no brake command from a NaN), NaN accelerations as 0 (static loads), a NaN wheel speed
gives a NaN slip (modulator holds that wheel); all named in ``flags``.
"""


from iesp_common.config import config_file, read_yaml
from iesp_common.loads import LoadParams, wheel_loads
from iesp_common.signals import AbsDiagnostics, Actuators
from iesp_common.speed import SpeedEstimator
from iesp_common.validate import wheel_speeds_or_nan, clamp, finite_or

from .distributor import add_corrective, cap_torques, driver_torques
from .modulator import BrakeModulator, wheel_slip

DEFAULT_CONFIG = config_file("iesp_abs", "abs.yaml")


def load_config(path=DEFAULT_CONFIG):
    return read_yaml(path)


class Abs:
    def __init__(self, cfg=None):
        cfg = load_config() if cfg is None else cfg
        self.cfg = cfg
        veh, br, mod = cfg["vehicle"], cfg["brakes"], cfg["modulator"]
        self.r = float(veh["wheel_radius"])
        tf, tr = float(veh["track_front"]), float(veh["track_rear"])
        self.half_tracks = (0.5 * tf, 0.5 * tf, 0.5 * tr, 0.5 * tr)
        self.load_params = LoadParams.from_vehicle(veh)
        self.pedal_torque = float(br["pedal_torque"])
        self.max_torque = [float(t) for t in br["max_torque"]]
        self.mu_lock = float(br["mu_lock"])
        self.use_true_slip = bool(mod.get("use_true_slip", False))
        self.dt_nominal = float(mod.get("dt_nominal", 0.005))
        self.speed = SpeedEstimator(self.r, tf, tr, mod["accel_tolerance"], mod["accel_select"])
        self.modulator = BrakeModulator(cfg["fuzzy"]["modulator"], mod["rate_gain"],
                                        mod.get("factor_min", 0.0), mod["slip_rate_tau"],
                                        mod["v_min"])
        self.diagnostics = AbsDiagnostics()

    @classmethod
    def from_yaml(cls, path=DEFAULT_CONFIG):
        return cls(load_config(path))

    def reset(self):
        self.speed.reset()
        self.modulator.reset()

    def step(self, sensors, driver, esp_command, dt, true_slip=None):
        """Brake torque per wheel (N m) and throttle for the plant; never raises.

        ``true_slip`` (ground truth, [4]) is used only if ``use_true_slip`` is set.
        """
        flags = []
        dt = finite_or(dt, self.dt_nominal, "dt", flags)
        if dt <= 0.0:
            flags.append("dt_nonpositive")
            dt = self.dt_nominal
        pedal = clamp(finite_or(driver.brake_pedal, 0.0, "brake_pedal", flags), 0.0, 1.0,
                      "brake_pedal", flags)
        throttle = clamp(finite_or(driver.throttle, 0.0, "throttle", flags), 0.0, 1.0,
                         "throttle", flags)
        cut = clamp(finite_or(getattr(esp_command, "engine_torque_cut", 0.0), 0.0,
                              "engine_torque_cut", flags), 0.0, 100.0, "engine_torque_cut", flags)
        try:
            delta = [finite_or(d, 0.0, f"brake_delta_{i}", flags)
                     for i, d in enumerate(esp_command.brake_delta)]
            if len(delta) != 4:
                raise ValueError
        except (TypeError, ValueError, AttributeError):
            flags.append("brake_delta_invalid")
            delta = [0.0] * 4
        ax = finite_or(sensors.ax, 0.0, "ax", flags)
        ay = finite_or(sensors.ay, 0.0, "ay", flags)
        yaw = finite_or(sensors.yaw_rate, 0.0, "yaw_rate", flags)
        steer = finite_or(sensors.road_wheel_angle, 0.0, "road_wheel_angle", flags)
        wheels = wheel_speeds_or_nan(sensors.wheel_speeds, flags)

        v_ref = self.speed.update(wheels, yaw, ax, steer, dt, flags)
        loads = wheel_loads(ax, ay, self.load_params)
        req = add_corrective(driver_torques(pedal, loads, self.pedal_torque), delta)
        req = cap_torques(req, loads, self.mu_lock, self.r, self.max_torque, flags)
        if self.use_true_slip and true_slip is not None:
            slip = [float(s) for s in true_slip]
        else:
            if self.use_true_slip:
                flags.append("true_slip_missing")
            slip = wheel_slip(wheels, v_ref, yaw, steer, self.r, self.half_tracks)
        demand = [t / m for t, m in zip(req, self.max_torque)]
        k = self.modulator.step(demand, slip, v_ref, dt, flags)
        torque = tuple(ki * t for ki, t in zip(k, req))
        self.diagnostics = AbsDiagnostics(v_ref=v_ref, slip=tuple(slip),
                                          slip_rate=tuple(self.modulator.slip_rate),
                                          loads=tuple(loads), factor=tuple(k),
                                          requested=tuple(req), flags=tuple(flags))
        return Actuators(brake_torque=torque, throttle=throttle * (1.0 - cut / 100.0),
                         flags=tuple(flags))
