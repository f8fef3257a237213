"""ROS 2 node ``abs``: the ABS core in the lockstep chain.

Each period: sensors (IMU, wheel speeds, steering), the driver command and the stability
controller's command stamped t_k in; one ``ActuatorCommand`` (per-wheel brake torque, throttle
after the torque cut) stamped t_k out, to the plant. With ``use_true_slip`` (the paper's
simplification, off by default) the ground truth's slip is read as well.
"""
from __future__ import annotations

from pydantic import Field
from sensor_msgs.msg import Imu

from iesp_common.config import config_file, read_yaml
from iesp_common.ros import (CHAIN_QOS, LockstepEcu, declare_parameters, driver_from, esp_from, sensors_from, spin_node,
                             take_alarms)
from iesp_common.schema import StrictModel
from iesp_msgs.msg import ActuatorCommand, DriverCommand, EspCommand, Steering, VehicleState, WheelSpeeds

from .abs import Abs

INPUTS = {"imu": (Imu, "vehicle/imu"), "wheels": (WheelSpeeds, "vehicle/wheel_speeds"),
          "steering": (Steering, "vehicle/steering"), "driver": (DriverCommand, "driver/command"),
          "esp": (EspCommand, "esp/command")}


class AbsParameters(StrictModel):
    """The ABS node's parameter (with LockstepEcu's)."""
    config_file: str = Field("", strict=True, description="ABS calibration YAML (vehicle block, brakes, modulator; "
                             "default: the installed config/abs.yaml)")


class AbsNode(LockstepEcu):
    def __init__(self):
        super().__init__("abs", INPUTS, {"/abs/actuators": 1})
        path = declare_parameters(self, AbsParameters, {"config_file": str(config_file("iesp_abs", "abs.yaml"))}).config_file
        try:
            self.core = Abs(read_yaml(path))
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError(f"parameter 'config_file' = {path!r}: {e}") from None
        if self.core.use_true_slip:
            self.get_logger().warning("use_true_slip is on: the ABS reads the ground truth's slip (the paper's "
                                      "simplification); a real ECU estimates it")
            self.add_input("truth", VehicleState, "vehicle/ground_truth")
        self.pub = self.create_publisher(ActuatorCommand, "abs/actuators", CHAIN_QOS)
        self.get_logger().info(f"ABS, calibration {path}, period {self.control_period * 1e3:g} ms")

    def on_sample(self, stamp, msgs):
        sensors = sensors_from(msgs["imu"], msgs["wheels"], msgs["steering"])
        esp = esp_from(msgs["esp"])
        truth = msgs.get("truth")
        act = self.core.step(sensors, driver_from(msgs["driver"]), esp, self.control_period,
                             true_slip=None if truth is None else tuple(truth.slip_ratio))
        out = ActuatorCommand(brake_torque=list(act.brake_torque), throttle=act.throttle,
                              engine_torque_cut=esp.engine_torque_cut,
                              abs_active=[f < 1.0 for f in self.core.diagnostics.factor],
                              flags=list(act.flags) + take_alarms(self), dropped=self.join.dropped)
        out.header.stamp = stamp
        self.publish(self.pub, out)


def main(args=None):
    return spin_node(AbsNode, args, "abs")
