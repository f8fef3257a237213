"""ROS 2 node ``abs``: the ABS core in the lockstep chain.

Each period: sensors (IMU, wheel speeds, steering), the driver command and the stability
controller's command stamped t_k in; one ``ActuatorCommand`` (per-wheel brake torque, throttle
after the torque cut) stamped t_k out, to the plant. With ``use_true_slip`` (the paper's
simplification, off by default) the ground truth's slip is read as well.

Degraded mode (issue 21 item 3): when the controller's command of a sample has not come
``esp_command_timeout`` s after every other input of it, the ABS answers that sample with the
driver's brake alone (no corrective torque, no torque cut; flag ``message_missing:/esp/command``);
after two such samples in a row the controller is lost (flag ``node_lost:controller``): the ABS
answers the next samples without waiting for it, until the controller's commands come back (a
restarted controller rejoins).
"""
from __future__ import annotations

from pydantic import Field
from sensor_msgs.msg import Imu

from iesp_common import flags as flags_
from iesp_common import limits
from iesp_common.config import config_file, read_yaml
from iesp_common.graph import BY_NAME
from iesp_common.ros import (CHAIN_QOS, LockstepEcu, declare_parameters, driver_from, esp_from, sensors_from, spin_node,
                             take_alarms)
from iesp_common.schema import StrictModel, number
from iesp_msgs.msg import ActuatorCommand, DriverCommand, EspCommand, Steering, VehicleState, WheelSpeeds

from .abs import Abs

INPUTS = {"imu": (Imu, "vehicle/imu"), "wheels": (WheelSpeeds, "vehicle/wheel_speeds"),
          "steering": (Steering, "vehicle/steering"), "driver": (DriverCommand, "driver/command"),
          "esp": (EspCommand, "esp/command")}


ESP_TOPIC = "/esp/command"
#: the flag of the ABS's degraded mode: it brakes with the driver's pedal alone, the controller lost
CONTROLLER_LOST = flags_.node_lost(BY_NAME[ESP_TOPIC].publisher)


class AbsParameters(StrictModel):
    """The ABS node's parameters (with LockstepEcu's)."""
    config_file: str = Field("", strict=True, description="ABS calibration YAML (vehicle block, brakes, modulator; "
                             "default: the installed config/abs.yaml)")
    esp_command_timeout: number(limits.COMMAND_TIMEOUT, "wall time to wait for the controller's command of a "
                                "sample once every other input is in; then the controller is lost and the ABS "
                                "goes on with the driver's brake alone until its commands come back (keep it below "
                                "the plant's command_timeout)") = 1.0


class AbsNode(LockstepEcu):
    def __init__(self):
        super().__init__("abs", INPUTS, {"/abs/actuators": 1})
        p = declare_parameters(self, AbsParameters, {"config_file": str(config_file("iesp_abs", "abs.yaml"))})
        path = p.config_file
        try:
            self.core = Abs(read_yaml(path))
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError(f"parameter 'config_file' = {path!r}: {e}") from None
        if self.core.use_true_slip:
            self.get_logger().warning("use_true_slip is on: the ABS reads the ground truth's slip (the paper's "
                                      "simplification); a real ECU estimates it")
            self.add_input("truth", VehicleState, "vehicle/ground_truth")
        self.make_optional("esp", p.esp_command_timeout)
        self.pub = self.create_publisher(ActuatorCommand, "abs/actuators", CHAIN_QOS)
        self.get_logger().info(f"ABS, calibration {path}, period {self.control_period * 1e3:g} ms")

    def on_sample(self, stamp, msgs):
        sensors = sensors_from(msgs["imu"], msgs["wheels"], msgs["steering"])
        # without the controller's command (degraded: no corrective torque): one sample missed
        # (message_missing), or the controller lost (node_lost: missed lost_after samples in a row)
        missed = "esp" not in msgs
        lost = missed and "esp" in self.join.lost
        esp = esp_from(EspCommand() if missed else msgs["esp"])
        state = [CONTROLLER_LOST] if lost else [flags_.wire_flag(flags_.MISSING, ESP_TOPIC)] if missed else []
        truth = msgs.get("truth")
        act = self.core.step(sensors, driver_from(msgs["driver"]), esp, self.control_period,
                             true_slip=None if truth is None else tuple(truth.slip_ratio))
        out = ActuatorCommand(brake_torque=list(act.brake_torque), throttle=act.throttle,
                              engine_torque_cut=esp.engine_torque_cut,
                              abs_active=[f < 1.0 for f in self.core.diagnostics.factor],
                              flags=list(dict.fromkeys(list(act.flags) + self.wire_flags() + state + take_alarms(self))),
                              dropped=self.join.dropped)
        out.header.stamp = stamp
        self.publish(self.pub, out)


def main(args=None):
    return spin_node(AbsNode, args, "abs")
