"""ROS 2 nodes ``iesp``, ``linear`` and ``none``: a stability-controller core in the lockstep chain.

Each period: sensors (IMU, wheel speeds, steering) and the driver command stamped t_k in, one
``EspCommand`` and one ``EspDiagnostics`` stamped t_k out. This is the controller contract (see
the package README); the three executables differ only in the core they load.
"""
from __future__ import annotations

from sensor_msgs.msg import Imu

from iesp_common.config import config_file, read_yaml
from iesp_common.ros import CHAIN_QOS, LockstepEcu, describe, driver_from, sensors_from, spin_node
from iesp_msgs.msg import DriverCommand, EspCommand, EspDiagnostics, Steering, WheelSpeeds

from .iesp import make_controller

INPUTS = {"imu": (Imu, "/vehicle/imu"), "wheels": (WheelSpeeds, "/vehicle/wheel_speeds"),
          "steering": (Steering, "/vehicle/steering"), "driver": (DriverCommand, "/driver/command")}


def _load_yaml(parameter, path):
    try:
        return read_yaml(path)
    except ValueError as e:
        raise ValueError(f"parameter '{parameter}': {e}") from None


class ControllerNode(LockstepEcu):
    def __init__(self, kind: str):
        super().__init__(kind, INPUTS, {"/esp/command": 1, "/esp/diagnostics": 0})
        cfg_path = self.declare_parameter("config_file", str(config_file("iesp_controller", "iesp.yaml")),
                                          describe("IESP calibration YAML (vehicle block, reference, estimator, fuzzy)")).value
        lin_path = self.declare_parameter("linear_config_file", str(config_file("iesp_controller", "linear_esc.yaml")),
                                          describe("gains of the linear ESC (used by 'linear' only)")).value
        cfg = _load_yaml("config_file", cfg_path)
        lin = _load_yaml("linear_config_file", lin_path) if kind == "linear" else None
        try:
            self.core = make_controller(kind, cfg, lin)
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError(f"parameter 'config_file' = {cfg_path!r}: invalid calibration: {e!r}") from None
        self.passive = kind == "none"
        self.pub_cmd = self.create_publisher(EspCommand, "/esp/command", CHAIN_QOS)
        self.pub_diag = self.create_publisher(EspDiagnostics, "/esp/diagnostics", CHAIN_QOS)
        self.get_logger().info(f"{kind} controller, calibration {cfg_path}, period {self.control_period * 1e3:g} ms")

    def on_sample(self, stamp, msgs):
        sensors = sensors_from(msgs["imu"], msgs["wheels"], msgs["steering"])
        cmd, diag = self.core.step(sensors, driver_from(msgs["driver"]), self.control_period)
        out = EspCommand(brake_torque_request=list(cmd.brake_delta), engine_torque_cut=cmd.engine_torque_cut,
                         delta_m_yaw=cmd.delta_m_yaw)
        out.header.stamp = stamp
        out.status = (EspCommand.STATUS_INPUT_INVALID if "command_zeroed" in diag.flags
                      else EspCommand.STATUS_PASSIVE if self.passive else EspCommand.STATUS_OK)
        d = EspDiagnostics(beta_est=diag.beta_est, beta_ref=diag.beta_ref, psi_dot_ref=diag.psi_dot_ref,
                           psi_dot_limit=diag.psi_dot_limit, psi_dot_target=diag.psi_dot_target, e_beta=diag.e_beta,
                           e_psi_dot=diag.e_psi_dot, limit=diag.limit, delta_m_yaw=diag.delta_m_yaw,
                           engine_torque_cut=diag.engine_torque_cut, speed_est=diag.v_est, flags=list(diag.flags))
        d.header.stamp = stamp
        if diag.flags and "command_zeroed" in diag.flags:
            self.get_logger().warning(f"invalid input, no correction sent: {', '.join(diag.flags)}", throttle_duration_sec=1.0)
        self.publish(self.pub_cmd, out)
        self.publish(self.pub_diag, d)


def main_iesp(args=None):
    return spin_node(lambda: ControllerNode("iesp"), args, "iesp")


def main_linear(args=None):
    return spin_node(lambda: ControllerNode("linear"), args, "linear")


def main_none(args=None):
    return spin_node(lambda: ControllerNode("none"), args, "none")
