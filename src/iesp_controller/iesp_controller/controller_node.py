"""ROS 2 node ``controller`` (and its aliases ``iesp``, ``linear``, ``none``): any registered
stability-controller core in the lockstep chain.

Each period: sensors (IMU, wheel speeds, steering) and the driver command stamped t_k in, one
``EspCommand`` and one ``EspDiagnostics`` stamped t_k out. This is the controller contract (see
the package README). The core is the controller registered under the ``controller`` parameter in
the entry-point group ``iesp.controllers`` (``iesp_common.controllers``): a plug-in package needs
no node of its own. ``iesp``, ``linear`` and ``none`` are this node with that default.
"""
from __future__ import annotations

from typing import Annotated

from pydantic import AfterValidator, Field
from sensor_msgs.msg import Imu

from iesp_common import controllers
from iesp_common.config import read_yaml
from iesp_common.ros import CHAIN_QOS, LockstepEcu, declare_parameters, driver_from, sensors_from, spin_node, take_alarms
from iesp_common.schema import StrictModel, by_rule
from iesp_msgs.msg import DriverCommand, EspCommand, EspDiagnostics, Steering, WheelSpeeds

INPUTS = {"imu": (Imu, "vehicle/imu"), "wheels": (WheelSpeeds, "vehicle/wheel_speeds"),
          "steering": (Steering, "vehicle/steering"), "driver": (DriverCommand, "driver/command")}


class ControllerParameters(StrictModel):
    """A controller node's parameters (with LockstepEcu's)."""
    controller: Annotated[str, Field(strict=True), AfterValidator(by_rule(controllers.name_problem))] = Field(
        "iesp", description="registered name of the controller core (entry-point group iesp.controllers; default: "
                            "the node's own)")
    config_file: str = Field("", strict=True, description=(
        "calibration YAML whose top-level blocks replace the controller's default blocks "
        "('': the defaults; for iesp, linear and none: config/iesp.yaml, linear also config/linear_esc.yaml)"))


class ControllerNode(LockstepEcu):
    def __init__(self, node_name: str, default_controller: str):
        super().__init__(node_name, INPUTS, {"/esp/command": 1, "/esp/diagnostics": 0})
        p = declare_parameters(self, ControllerParameters, {"controller": default_controller})
        name, cfg_path = p.controller, p.config_file
        try:
            user = None if cfg_path == "" else read_yaml(cfg_path)
            if user is not None and not isinstance(user, dict):
                raise ValueError(f"{cfg_path}: expected a mapping of calibration blocks, got {type(user).__name__}")
            self.core = controllers.make_controller(name, controllers.calibration(name, user))
        except ValueError as e:   # ControllerError is one
            raise ValueError(f"parameter 'controller' = {name!r}, 'config_file' = {cfg_path!r}: {e}") from None
        self.passive = name == "none"
        self.pub_cmd = self.create_publisher(EspCommand, "esp/command", CHAIN_QOS)
        self.pub_diag = self.create_publisher(EspDiagnostics, "esp/diagnostics", CHAIN_QOS)
        files = [str(f) for f in controllers.default_files(name)] + ([cfg_path] if cfg_path else [])
        self.get_logger().info(f"{name} controller, calibration {' + '.join(files) or 'its own (no file)'}, "
                               f"period {self.control_period * 1e3:g} ms")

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
                           engine_torque_cut=diag.engine_torque_cut, speed_est=diag.v_est,
                           flags=list(diag.flags) + self.wire_flags() + take_alarms(self),
                           dropped=self.join.dropped)
        d.header.stamp = stamp
        if diag.flags and "command_zeroed" in diag.flags:
            self.get_logger().warning(f"invalid input, no correction sent: {', '.join(diag.flags)}", throttle_duration_sec=1.0)
        self.publish(self.pub_cmd, out)
        self.publish(self.pub_diag, d)


def main(args=None, default="iesp", node_name="controller"):
    return spin_node(lambda: ControllerNode(node_name, default), args, node_name)


def main_iesp(args=None):
    return main(args, "iesp", "iesp")


def main_linear(args=None):
    return main(args, "linear", "linear")


def main_none(args=None):
    return main(args, "none", "none")
