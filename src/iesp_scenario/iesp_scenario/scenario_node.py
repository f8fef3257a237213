"""ROS 2 node ``scenario``: publishes a scenario's path and burst, scores the run, ends it.

Reads ``scenario_file`` (validated: an invalid file exits with code 2 before anything is published),
publishes the required path on ``/scenario/trajectory`` and the scenario's events (burst, friction
patch, side wind; possibly none) on ``/scenario/events`` (both latched), feeds every ground-truth sample to the same ``metrics.RunMetrics`` as the
in-process mode, and at the scenario's end condition (``iesp_common.run_end``; the plant sends no
sample after it), once the ABS has answered that sample (every message of the run is then out;
at most END_ANSWER_TIMEOUT_S later), writes the summary (JSON) to ``summary_file``, logs it and
exits 0, which ends the run.

The run's flags (``iesp_common.flags``): the scenario node also reads the controller's
``/esp/diagnostics`` (its flags, its join's dropped count), the ABS's ``/abs/actuators`` (the
same), the driver's ``/driver/command`` (its dropped count) and the plant's ``/vehicle/status``
(fail-safe state, dropped and refused commands) into the same ``FlagCollector`` as the in-process
mode; the end waits for each of them (those that have a publisher) to reach the end sample, and
the summary's ``flags`` lists them.

What the scenario node sees on its own wires (``iesp_common.wire.SampleOrder``, flags of source
``scenario``): a second copy of a sample (``dropped_duplicate:<topic>``) or a sample older than
one already received (``dropped_late:<topic>``) is dropped (a ground truth is scored once, in
order; an ECU's report of a period counted once); at the end, the samples up to the end sample
that never came on a topic (``message_missing:<topic>``, one count per sample) and any message
that could not be deserialized (``dropped_malformed:<topic>``).
"""
from __future__ import annotations

import json
import math
import os
from typing import Annotated

from pydantic import AfterValidator, Field

from iesp_common import flags as flags_
from iesp_common.events import TIME
from iesp_common.graph import BY_NAME
from iesp_common.ros import (CHAIN_QOS, LATCHED_QOS, STARTUP_TIMEOUT_DEFAULT, StartupWait, declare_parameters,
                             drop_qos_event_handlers, graph_name, nanoseconds, on_malformed, parse_counts, spin_node)
from iesp_common.wire import SampleOrder
from iesp_common.ros import startup_timeout_type, subscription, take_alarms, unmatched
from iesp_common.schema import StrictModel, by_rule, required
from iesp_msgs.msg import ActuatorCommand, DriverCommand, EspDiagnostics, PlantStatus, ScenarioEvent, ScenarioEvents, Trajectory, TrajectorySegment, VehicleState
from rclpy.node import Node

from .scenario import controller_problem, load_scenario

PROGRESS_EVERY = 2.0  # s of simulated time between progress lines
#: wall time to wait for the ABS's answer to the end sample before ending the run without it [s]
END_ANSWER_TIMEOUT_S = 10.0


def trajectory_msg(spec: dict) -> Trajectory:
    kinds = {"straight": TrajectorySegment.STRAIGHT, "arc": TrajectorySegment.ARC, "clothoid": TrajectorySegment.CLOTHOID}
    msg = Trajectory(x0=spec["x0"], y0=spec["y0"], psi0=spec["psi0"])
    msg.header.frame_id = "map"
    msg.segments = [TrajectorySegment(kind=s["kind"] if isinstance(s["kind"], int) else kinds[s["kind"]],
                                      length=s["length"], curvature_start=s["curvature_start"],
                                      curvature_end=s["curvature_end"]) for s in spec["segments"]]
    return msg


def events_msg(specs) -> ScenarioEvents:
    """The ``ScenarioEvents`` message of the scenario's events (``iesp_common.events.EventSpec``;
    ``iesp_common.ros.events_from`` reads it back)."""
    msg = ScenarioEvents()
    msg.events = [ScenarioEvent(type=e.type, at=float(e.at), wheels=list(e.wheels),
                                trigger=ScenarioEvent.TRIGGER_TIME if e.trigger == TIME else ScenarioEvent.TRIGGER_POSITION,
                                names=[k for k, _ in e.params], values=[float(v) for _, v in e.params])
                  for e in specs]
    return msg


def _controller_or_empty(name: str) -> str | None:
    return None if name == "" else controller_problem(name)


class ScenarioNodeParameters(StrictModel):
    """The scenario node's parameters."""
    scenario_file: Annotated[str, Field(strict=True), AfterValidator(required("the scenario YAML to run"))] = Field(
        "", description="the scenario YAML (scenarios/*.yaml); required")
    summary_file: str = Field("", strict=True, description="where to write the run's summary as JSON (empty: log only)")
    controller: Annotated[str, Field(strict=True), AfterValidator(by_rule(_controller_or_empty))] = Field(
        "", description="the run's controller, when it is not the file's (run_scenario.sh --controller); '': the file's")
    expected_subscribers: list[str] = Field(
        ["/scenario/trajectory=1", "/scenario/events=1"],
        description="'TOPIC=COUNT': publish the path and the events once each has COUNT matched subscribers (every "
                    "reader gets them on the normal path, not only by the latched resend to a late joiner)")
    startup_timeout: startup_timeout_type("those subscribers") = STARTUP_TIMEOUT_DEFAULT


class ScenarioNode(Node):
    def __init__(self):
        super().__init__("scenario")
        p = declare_parameters(self, ScenarioNodeParameters)
        self.summary_file = p.summary_file
        self.scenario = sc = load_scenario(p.scenario_file)   # ScenarioError (a ValueError) names file, field and value
        if p.controller:
            sc.controller = p.controller
        self.metrics = sc.run_metrics()
        self.T = sc.control_period
        self.period_ns = round(self.T * 1e9)
        self.next_progress = PROGRESS_EVERY
        self.pub_traj = self.create_publisher(Trajectory, "scenario/trajectory", LATCHED_QOS)
        self.pub_events = self.create_publisher(ScenarioEvents, "scenario/events", LATCHED_QOS)
        self.flags = flags_.FlagCollector()
        self.order = SampleOrder()    # per topic, the samples received (duplicates, late ones, gaps)
        self.t_newest = 0.0           # the newest ground truth's time (dates a malformed message)
        sub_truth = self.create_subscription(VehicleState, "vehicle/ground_truth", self._on_truth, CHAIN_QOS)
        # the end: once the chain's last ECU (the ABS) has answered the end sample, every message of
        # the run is published (the plant sends nothing after it): the run ends there
        # (guarded, as /driver/command: a foreign publisher's messages are refused, iesp_common.guard)
        sub_act = subscription(self, ActuatorCommand, "abs/actuators", self._on_actuators, CHAIN_QOS)
        # the run's flags: the other ECUs' and the plant's reports of every period
        self.flag_subs = {
            "diagnostics": self.create_subscription(EspDiagnostics, "esp/diagnostics", self._on_diagnostics, CHAIN_QOS),
            "driver": subscription(self, DriverCommand, "driver/command", self._on_driver, CHAIN_QOS),
            "status": self.create_subscription(PlantStatus, "vehicle/status", self._on_status, CHAIN_QOS)}
        self.wire_topics = {}         # subscription's topic name -> its graph name
        for sub in (sub_truth, sub_act, *self.flag_subs.values()):
            self.wire_topics[sub.topic_name] = graph_name(self, sub.topic_name)
            on_malformed(sub, lambda error, topic=self.wire_topics[sub.topic_name]: self._on_malformed(topic, error))
        self.answered = -1          # the newest sample the ABS has answered
        self.reported = {name: -1 for name in self.flag_subs}   # ... and each flag source has reported
        self.end = None             # (k, t) of the end sample, once seen
        self.expected = parse_counts("expected_subscribers", p.expected_subscribers,
                                     ("/scenario/trajectory", "/scenario/events"))
        self.latched = [(self.pub_traj, "/scenario/trajectory", trajectory_msg(sc.trajectory_spec)),
                        (self.pub_events, "/scenario/events", events_msg(sc.events))]
        self.startup = StartupWait(self, p.startup_timeout)
        self._publish_timer = self.create_timer(0.005, self._publish_latched)
        self.get_logger().info(f"scenario {sc.name}: {sc.description} ({sc.duration:g} s, controller {sc.controller})")

    def _publish_latched(self):
        """Publish the path and the events once their subscribers are matched (then never again)."""
        missing = unmatched({t: pub for pub, t, _ in self.latched}, self.expected)
        self.startup.check(missing)
        if missing:
            return
        for pub, _, msg in self.latched:
            pub.publish(msg)
        self.destroy_timer(self._publish_timer)

    def _arrived(self, topic: str, msg) -> int | None:
        """The sample index of ``msg`` on ``topic``, or None for a duplicate or late one (dropped, flagged)."""
        k = self._k(msg)
        verdict = self.order.arrive(topic, k).verdict
        if verdict is None:
            return k
        self.flags.raise_flag("scenario", flags_.wire_flag(verdict, topic), flags_.DROPPED, k * self.T)
        self.get_logger().warning(f"{topic}: sample {k} (t = {k * self.T:.3f} s) dropped: "
                                  f"{'a second copy' if verdict == flags_.DUPLICATE else 'late'}",
                                  throttle_duration_sec=1.0)
        return None

    def _on_malformed(self, topic, error):
        self.flags.raise_flag("scenario", flags_.wire_flag(flags_.MALFORMED, topic), flags_.DROPPED, self.t_newest)
        self.get_logger().error(f"{topic}: a malformed message dropped: {error}", throttle_duration_sec=1.0)

    def _on_truth(self, gt: VehicleState):
        drop_qos_event_handlers(self)   # the chain runs: discovery is over
        k = self._arrived("/vehicle/ground_truth", gt)
        if k is None:
            return
        t = self.t_newest = k * self.T
        self._own_alarms(t)
        scored = (gt.pose.position.x, gt.pose.position.y, gt.yaw, gt.yaw_rate, gt.speed, gt.beta)
        if all(math.isfinite(v) for v in scored):
            self.metrics.update(t, *scored)
        else:   # not scored (a NaN would end in every metric), flagged
            self.flags.raise_flag("scenario", flags_.GROUND_TRUTH_INVALID, flags_.INPUT_INVALID, t)
            self.get_logger().warning(f"t = {t:.3f} s: a ground truth with a non-finite value, not scored",
                                      throttle_duration_sec=1.0)
        if t >= self.next_progress:
            self.get_logger().info(f"t = {t:5.1f} s of {self.scenario.duration:g} s, speed {gt.speed * 3.6:5.1f} km/h")
            self.next_progress += PROGRESS_EVERY
        if self.end is None and self.scenario.finished(k, gt.speed):   # the in-process mode's end condition
            self.end = (k, t)
            self.create_timer(END_ANSWER_TIMEOUT_S, self._answer_timed_out)
            self._finish_if_answered()

    def _k(self, msg) -> int:
        return round(nanoseconds(msg.header.stamp) / self.period_ns)

    def _own_alarms(self, t):
        """The security alarms of the scenario node's own guarded readers, dated ``t``."""
        for name in take_alarms(self):
            self.flags.raise_flag("scenario", name, flags_.SECURITY_ALARM, t)

    def _ecu_report(self, source: str, msg) -> int:
        """An ECU's flags and its join's dropped count of the sample ``msg`` answers; its index."""
        k = self._k(msg)
        self.flags.ecu_flags(source, k * self.T, msg.flags)
        self.flags.counter(source, flags_.DROPPED_MESSAGES, flags_.DROPPED, k * self.T, msg.dropped)
        return k

    def _on_actuators(self, msg: ActuatorCommand):
        if self._arrived("/abs/actuators", msg) is None:
            return
        self.answered = max(self.answered, self._ecu_report("abs", msg))
        self._finish_if_answered()

    def _reported(self, name, k):
        self.reported[name] = max(self.reported[name], k)
        self._finish_if_answered()

    def _on_diagnostics(self, msg: EspDiagnostics):
        if self._arrived("/esp/diagnostics", msg) is None:
            return
        self._reported("diagnostics", self._ecu_report("controller", msg))

    def _on_driver(self, msg: DriverCommand):
        k = self._arrived("/driver/command", msg)
        if k is None:
            return
        self.flags.ecu_flags("driver", k * self.T, msg.flags)
        self.flags.counter("driver", flags_.DROPPED_MESSAGES, flags_.DROPPED, k * self.T, msg.dropped)
        self._reported("driver", k)

    def _on_status(self, msg: PlantStatus):
        """Sample k's status: the fail-safe of the period [t_k-1, t_k] (dated t_k-1), the counts so far."""
        k = self._arrived("/vehicle/status", msg)
        if k is None:
            return
        self.flags.failsafe(max(k - 1, 0) * self.T, msg.failsafe)
        self.flags.ecu_flags("plant", max(k - 1, 0) * self.T, msg.flags)   # its security alarms, same period
        self.flags.counter("plant", flags_.DROPPED_MESSAGES, flags_.DROPPED, k * self.T, msg.dropped)
        self.flags.counter("plant", flags_.COMMAND_REFUSED, flags_.INPUT_INVALID, k * self.T, msg.refused)
        for topic in msg.lost:    # the plant went on without that node's command in the period
            self.flags.raise_flag("plant", flags_.node_lost(BY_NAME[topic].publisher), flags_.LOST_NODE,
                                  max(k - 1, 0) * self.T)
        self._reported("status", k)

    def _finish_if_answered(self):
        """The end, once the ABS has answered the end sample and every flag source that has a
        publisher has reported it."""
        if self.end is None or self.answered < self.end[0]:
            return
        if all(self.reported[name] >= self.end[0] or sub.get_publisher_count() == 0
               for name, sub in self.flag_subs.items()):
            self._finish(self.end[1])

    def _answer_timed_out(self):
        late = (["/abs/actuators"] if self.answered < self.end[0] else []) + [
            sub.topic_name for name, sub in self.flag_subs.items() if self.reported[name] < self.end[0]]
        self.get_logger().warning(f"no end-sample message on {', '.join(late)} within {END_ANSWER_TIMEOUT_S:g} s; "
                                  f"ending the run without it")
        self._finish(self.end[1])

    def _finish(self, t):
        self._own_alarms(t)
        for topic in self.wire_topics.values():   # the samples to the end that never came
            if topic in self.order.newest:        # (a topic without a publisher: none expected)
                lost = self.order.missing(topic, self.end[0])
                if lost:
                    self.flags.raise_flag("scenario", flags_.wire_flag(flags_.MISSING, topic), flags_.DROPPED,
                                          lost[0] * self.T, len(lost))
        summary = self.metrics.summary()
        record = {"scenario": self.scenario.name, "file": str(self.scenario.source),
                  "controller": self.scenario.controller,
                  "summary": {k: (None if isinstance(v, float) and math.isnan(v) else v)
                              for k, v in summary.as_dict().items()},
                  "flags": self.flags.records()}
        if self.summary_file:
            os.makedirs(os.path.dirname(os.path.abspath(self.summary_file)), exist_ok=True)
            tmp = f"{self.summary_file}.tmp"
            with open(tmp, "w") as f:
                json.dump(record, f, indent=2)
            os.replace(tmp, self.summary_file)   # never a half-written summary
        self.get_logger().info(f"run ended at t = {t:g} s\n{summary.format()}\n{flags_.format_flags(record['flags'])}")
        raise SystemExit(0)


def main(args=None):
    return spin_node(ScenarioNode, args, "scenario")
