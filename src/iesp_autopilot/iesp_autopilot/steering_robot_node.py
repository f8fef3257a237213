"""ROS 2 node ``steering_robot`` (node name ``autopilot``: the driver's place in the graph): the
open-loop steering robot (``steering_robot.SteeringRobot``) in the lockstep chain.

In: the ground truth stamped t_k (its time and speed only: the profile is a function of time, the
speed holder of the coasting pedals needs the speed). Out: one ``DriverCommand`` stamped t_k per
sample, the very message the autopilot publishes, on the same topic: the ECUs cannot tell which
driver is in the loop. It takes the autopilot's parameters (config_file, pedals.*) and:

* ``robot.profile``: sine_with_dwell | slowly_increasing | step | table;
* ``robot.values``: the profile (``SteeringProfile.values``: start [s], amplitude [rad],
  direction [+1 left, -1 right], frequency [Hz], dwell [s], rate [rad/s], then the table's
  (t [s], angle [rad]) pairs), steering-wheel angles;
* ``robot.steering_ratio``: steering-wheel angle / road-wheel angle.

The run scripts set them from the scenario's ``driver`` section (``iesp_tools.run.node_parameters``).
It does not read /scenario/trajectory (the path is only the metrics' reference).
"""
from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from iesp_common import limits
from iesp_common.config import config_file, read_yaml
from iesp_common.ros import CHAIN_QOS, LockstepEcu, declare_parameters, spin_node
from iesp_common.schema import number
from iesp_msgs.msg import DriverCommand, VehicleState

from .autopilot_node import AutopilotParameters, answer, declare_pedals
from .steering_robot import PROFILES, SteeringRobot, profile_from


class RobotParameters(AutopilotParameters):
    """The steering robot's parameters: the autopilot's (its YAML for the clutch and the speed
    holder's defaults, the pedals) and the profile."""
    profile: Literal[PROFILES] = Field("step", alias="robot.profile", description="the steering-wheel angle profile")
    values: list[Annotated[float, Field(strict=True, allow_inf_nan=False)]] = Field([0.0, 0.0, 1.0, 0.7, 0.5, 1.0], alias="robot.values",
                                description="start, amplitude, direction, frequency, dwell, rate, then (t, angle) "
                                "pairs [s, rad, 1, Hz, s, rad/s, (s, rad)]")
    steering_ratio: number(limits.STEERING_RATIO, "steering-wheel angle / road-wheel angle", "1") = Field(
        16.0, alias="robot.steering_ratio")


class SteeringRobotNode(LockstepEcu):
    def __init__(self):
        super().__init__("autopilot", {"truth": (VehicleState, "vehicle/ground_truth")}, {"/driver/command": 1})
        p = declare_parameters(self, RobotParameters,
                               {"config_file": str(config_file("iesp_autopilot", "autopilot.yaml"))})
        try:
            cfg = read_yaml(p.config_file)
            profile = profile_from(p.profile, p.values)
        except ValueError as e:
            raise ValueError(f"parameter 'robot.values' / 'config_file': {e}") from None
        self.robot = SteeringRobot(profile, p.steering_ratio, declare_pedals(self, p, cfg), cfg)
        self.pub = self.create_publisher(DriverCommand, "driver/command", CHAIN_QOS)
        self.get_logger().info(f"steering robot, profile {p.profile} {p.values}, ratio {p.steering_ratio:g}")

    def on_sample(self, stamp, msgs):
        answer(self, self.robot, stamp, msgs["truth"])


def main(args=None):
    return spin_node(SteeringRobotNode, args, "steering_robot")
