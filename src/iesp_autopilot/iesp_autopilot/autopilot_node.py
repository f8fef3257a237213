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

from iesp_common.config import config_file, read_yaml
from iesp_common.ros import CHAIN_QOS, LATCHED_QOS, LockstepEcu, describe, nanoseconds, spin_node
from iesp_msgs.msg import DriverCommand, Trajectory as TrajectoryMsg, VehicleState

from .pilot import Autopilot, PedalPlan, SpeedHolder, View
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


class AutopilotNode(LockstepEcu):
    def __init__(self):
        super().__init__("autopilot", {"truth": (VehicleState, "/vehicle/ground_truth")}, {"/driver/command": 1})
        d = self.declare_parameter
        path = d("config_file", str(config_file("iesp_autopilot", "autopilot.yaml")),
                 describe("autopilot YAML: gains, reaction delay, steering limits, fuzzy pilot definition")).value
        try:
            self.cfg = read_yaml(path)
        except ValueError as e:
            raise ValueError(f"parameter 'config_file': {e}") from None
        self.pedals = self._pedals()
        self.pilot = None
        self._waiting: list = []   # samples that came before the path
        self.pub = self.create_publisher(DriverCommand, "/driver/command", CHAIN_QOS)
        self.create_subscription(TrajectoryMsg, "/scenario/trajectory", self._on_trajectory, LATCHED_QOS)
        self.get_logger().info(f"autopilot, config {path}, waiting for /scenario/trajectory")

    def _pedals(self) -> PedalPlan:
        d = self.declare_parameter
        sched = d("pedals.schedule", [0.0, 0.0, 0.0],
                  describe("pedal schedule, flattened (t, throttle, brake_pedal) triples, piecewise linear", "s, 1, 1")).value
        if len(sched) % 3 or not all(math.isfinite(v) for v in sched):
            raise ValueError(f"parameter 'pedals.schedule' = {list(sched)!r}: needs finite (t, throttle, brake) triples")
        points = [tuple(sched[i:i + 3]) for i in range(0, len(sched), 3)]
        for t, thr, brk in points:
            if not (0.0 <= thr <= 1.0 and 0.0 <= brk <= 1.0):
                raise ValueError(f"parameter 'pedals.schedule' point {(t, thr, brk)!r}: pedals must be in [0, 1]")
        holder = None
        dflt = self.cfg["speed_holder"]
        if d("pedals.speed_holder.enabled", False, describe("a PI speed holder owns the throttle in its window")).value:
            until = d("pedals.speed_holder.until", -1.0, describe("end of the window (< 0: never)", "s")).value
            after = d("pedals.speed_holder.after", "schedule", describe("after the window: 'schedule' or 'hold'")).value
            if after not in ("schedule", "hold"):
                raise ValueError(f"parameter 'pedals.speed_holder.after' = {after!r}: must be 'schedule' or 'hold'")
            holder = SpeedHolder(speed=d("pedals.speed_holder.speed", 0.0, describe("target speed", "m/s")).value,
                                 kp=d("pedals.speed_holder.kp", float(dflt["kp"]), describe("proportional gain", "1/(m/s)")).value,
                                 ki=d("pedals.speed_holder.ki", float(dflt["ki"]), describe("integral gain", "1/m")).value,
                                 throttle_initial=d("pedals.speed_holder.throttle_initial", float(dflt["throttle_initial"]),
                                                    describe("initial throttle (integrator)", "1")).value,
                                 from_time=d("pedals.speed_holder.from_time", 0.0, describe("start of the window", "s")).value,
                                 until=None if until < 0.0 else until, after=after)
        try:
            return PedalPlan(points, holder)
        except ValueError as e:
            raise ValueError(f"parameter 'pedals.schedule': {e}") from None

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
        gt = msgs["truth"]
        T = self.control_period
        t = round(nanoseconds(stamp) / round(T * 1e9)) * T   # k T, exactly as the in-process mode computes it
        drv = self.pilot.step(View(t, gt.pose.position.x, gt.pose.position.y, gt.yaw, gt.yaw_rate, gt.speed), T)
        out = DriverCommand(road_wheel_angle=drv.road_wheel_angle, throttle=drv.throttle,
                            brake_pedal=drv.brake_pedal, clutch=drv.clutch)
        out.header.stamp = stamp
        self.publish(self.pub, out)


def main(args=None):
    return spin_node(AutopilotNode, args, "autopilot")
