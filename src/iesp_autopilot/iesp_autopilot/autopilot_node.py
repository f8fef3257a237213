"""ROS 2 node ``autopilot``: the driver core (``pilot.Autopilot``) in the lockstep chain.

In: the ground truth stamped t_k (a driver sees the road: position, heading, yaw rate, speed; never
the controllers' internals) and the required path on ``/scenario/trajectory`` (latched). Out: one
``DriverCommand`` stamped t_k per sample. Samples that arrive before the path are held and answered
as soon as it comes, so none is skipped. Throttle and brake pedal follow the pedal plan given as
parameters (the paper's driver does not control them): a piecewise-linear schedule and an optional
speed holder.
"""
from __future__ import annotations

import math

from typing import Annotated, Literal

from pydantic import AfterValidator, Field

from iesp_common import limits
from iesp_common.config import config_file, read_yaml
from iesp_common.flags import GROUND_TRUTH_INVALID
from iesp_common.ros import CHAIN_QOS, LATCHED_QOS, LockstepEcu, declare_parameters, nanoseconds, spin_node
from iesp_common.schema import StrictModel, number, problem
from iesp_msgs.msg import DriverCommand, Trajectory as TrajectoryMsg, VehicleState

from .pilot import Autopilot, PedalPlan, SpeedHolder, View, speed_schedule
from .trajectory import Trajectory


def pedal_parameters(plan: PedalPlan) -> dict:
    """The node's parameters for a pedal plan (the inverse of ``AutopilotNode._pedals``)."""
    p = {"pedals.schedule": [float(v) for point in plan.schedule for v in point] or [0.0, 0.0, 0.0],
         "pedals.speed_holder.enabled": plan.speed_holder is not None}
    sh = plan.speed_holder
    if sh is not None:
        p.update({"pedals.speed_holder.speed": sh.speed, "pedals.speed_holder.kp": sh.kp,
                  "pedals.speed_holder.ki": sh.ki, "pedals.speed_holder.throttle_initial": sh.throttle_initial,
                  "pedals.speed_holder.from_time": sh.from_time,
                  "pedals.speed_holder.until": -1.0 if sh.until is None else sh.until,
                  "pedals.speed_holder.after": sh.after})
    return p


def _schedule(values: list) -> list:
    """Flattened (t, throttle, brake_pedal) triples with both pedals in [0, 1]."""
    if len(values) % 3:
        raise problem("needs (t, throttle, brake) triples", values)
    for i in range(0, len(values), 3):
        t, thr, brk = values[i:i + 3]
        if not (0.0 <= thr <= 1.0 and 0.0 <= brk <= 1.0):
            raise problem(f"point {(t, thr, brk)!r}: pedals must be in [0, 1]", values)
    return values


class AutopilotParameters(StrictModel):
    """The autopilot's parameters (with LockstepEcu's); the speed holder's once it is enabled."""
    config_file: str = Field("", strict=True, description="autopilot YAML: gains, reaction delay, steering "
                             "limits, fuzzy pilot definition (default: the installed config/autopilot.yaml)")
    schedule: Annotated[list[Annotated[float, Field(strict=True, allow_inf_nan=False)]],
                        AfterValidator(_schedule)] = Field(
        [0.0, 0.0, 0.0], alias="pedals.schedule", description="pedal schedule, flattened (t, throttle, brake_pedal) "
        "triples, piecewise linear [s, 1, 1]")
    speed_holder: bool = Field(False, strict=True, alias="pedals.speed_holder.enabled",
                               description="a PI speed holder owns the throttle in its window")


class SpeedHolderParameters(StrictModel):
    """The speed holder's parameters (declared when ``pedals.speed_holder.enabled``)."""
    until: Annotated[float, Field(strict=True, allow_inf_nan=False)] = Field(
        -1.0, alias="pedals.speed_holder.until", description="end of the window (< 0: never) [s]")
    after: Literal["schedule", "hold"] = Field("schedule", alias="pedals.speed_holder.after",
                                               description="after the window: 'schedule' or 'hold'")
    speed: number(limits.INITIAL_SPEED, "target speed") = Field(0.0, alias="pedals.speed_holder.speed")
    kp: number(limits.SPEED_HOLDER_GAIN, "proportional gain", "1/(m/s)") = Field(0.0, alias="pedals.speed_holder.kp")
    ki: number(limits.SPEED_HOLDER_GAIN, "integral gain", "1/m") = Field(0.0, alias="pedals.speed_holder.ki")
    throttle_initial: number(limits.FRACTION, "initial throttle (integrator)", "1") = Field(
        0.0, alias="pedals.speed_holder.throttle_initial")
    from_time: number(limits.RUN_TIME, "start of the window") = Field(0.0, alias="pedals.speed_holder.from_time")


def declare_pedals(node, p: AutopilotParameters, cfg) -> PedalPlan:
    """The pedal plan of a driver node's parameters (``p``; the speed holder's declared on ``node``
    when enabled, its defaults from the autopilot YAML ``cfg``): the autopilot's and the steering
    robot's."""
    points = [tuple(p.schedule[i:i + 3]) for i in range(0, len(p.schedule), 3)]
    holder = None
    if p.speed_holder:
        dflt = cfg["speed_holder"]
        h = declare_parameters(node, SpeedHolderParameters, {
            "pedals.speed_holder.kp": float(dflt["kp"]), "pedals.speed_holder.ki": float(dflt["ki"]),
            "pedals.speed_holder.throttle_initial": float(dflt["throttle_initial"])})
        holder = SpeedHolder(speed=h.speed, kp=h.kp, ki=h.ki, throttle_initial=h.throttle_initial,
                             from_time=h.from_time, until=None if h.until < 0.0 else h.until, after=h.after)
    try:
        return PedalPlan(points, holder)
    except ValueError as e:
        raise ValueError(f"parameter 'pedals.schedule': {e}") from None


def answer(node, driver, stamp, gt):
    """One period of a driver node: its core ``driver`` (the autopilot or the steering robot) steps on
    the ground truth ``gt`` at the sample's time k T (exactly as the in-process mode computes it),
    and its DriverInput goes out as the ``DriverCommand`` stamped ``stamp`` on ``node.pub``."""
    T = node.control_period
    t = round(nanoseconds(stamp) / round(T * 1e9)) * T
    view = View(t, gt.pose.position.x, gt.pose.position.y, gt.yaw, gt.yaw_rate, gt.speed)
    drv = driver.step(view, T)
    # a non-finite value of what it reads: flagged (the driver core gives a finite command anyway)
    invalid = [] if all(math.isfinite(v) for v in view[1:]) else [GROUND_TRUTH_INVALID]
    out = DriverCommand(road_wheel_angle=drv.road_wheel_angle, throttle=drv.throttle,
                        brake_pedal=drv.brake_pedal, clutch=drv.clutch, dropped=node.join.dropped,
                        flags=invalid + node.wire_flags())
    out.header.stamp = stamp
    node.publish(node.pub, out)


class AutopilotNode(LockstepEcu):
    def __init__(self):
        super().__init__("autopilot", {"truth": (VehicleState, "vehicle/ground_truth")}, {"/driver/command": 1})
        p = declare_parameters(self, AutopilotParameters,
                               {"config_file": str(config_file("iesp_autopilot", "autopilot.yaml"))})
        path = p.config_file
        try:
            self.cfg = read_yaml(path)
            speed_schedule(self.cfg)          # a bad schedule stops the node here, not at the path's arrival
        except ValueError as e:
            raise ValueError(f"parameter 'config_file': {e}") from None
        self.pedals = self._pedals(p)
        self.pilot = None
        self._waiting: list = []   # samples that came before the path
        self.pub = self.create_publisher(DriverCommand, "driver/command", CHAIN_QOS)
        self.create_subscription(TrajectoryMsg, "scenario/trajectory", self._on_trajectory, LATCHED_QOS)
        self.get_logger().info(f"autopilot, config {path}, waiting for /scenario/trajectory")

    def _pedals(self, p: AutopilotParameters) -> PedalPlan:
        return declare_pedals(self, p, self.cfg)

    def _on_trajectory(self, msg):
        if self.pilot is not None:
            self.get_logger().warning("a second /scenario/trajectory was ignored: the path is fixed for a run")
            return
        try:
            traj = Trajectory.from_msg(msg)
        except ValueError as e:
            self.get_logger().error(f"/scenario/trajectory refused: {e}")
            return
        self.pilot = Autopilot(traj, cfg=self.cfg, pedals=self.pedals)
        self.get_logger().info(f"path of {len(msg.segments)} pieces received")
        waiting, self._waiting = self._waiting, []
        for stamp, msgs in waiting:
            self.on_sample(stamp, msgs)

    def on_sample(self, stamp, msgs):
        if self.pilot is None:
            self._waiting.append((stamp, msgs))
            return
        answer(self, self.pilot, stamp, msgs["truth"])


def main(args=None):
    return spin_node(AutopilotNode, args, "autopilot")
