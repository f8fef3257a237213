"""ROS 2 node ``replay``: plays a bag back onto the graph, with its ``/clock``.

The recorded CDR bytes are published as they are (raw publish), grouped by bag time (sim time
t_k: every message stamped t_k forms one group, in recording order), with the graph's QoS.

Pacing:

* ``rate > 0``: group t_k goes out at wall time t_start + (t_k - t_0) / rate (1.0: real time).
* ``rate = 0``: as fast as possible. With ``lockstep_answer_topic`` (e.g. ``/esp/command``) the
  replay is the lockstep plant of the node under test: after group t_k it waits until that topic
  carries a message stamped t_k before it sends t_(k+1), for every stamp the recording has an
  answer for on that topic (the stamps the recorded run answered; others are not waited for).
  Exactly one sample is in flight, as in the live graph, so the run is deterministic and is
  paced by the node under test, never faster than it can answer. An answer that does not come
  within ``answer_timeout`` s is logged and counted, and the replay goes on.
* Before the first group the replay waits until each ``expected_subscribers`` topic has its
  count of matched subscribers (and the answer topic a publisher), so nothing is lost at start.

At the end it logs the counts (groups, messages, answers, timeouts) and exits 0, which ends the
graph (``exit_when_done``); 1 if an answer timed out. SIGINT or SIGTERM ends it at once with 0,
as every node of the graph stops (``iesp_common.ros.stop_signals``: no rclpy signal thread).
"""
from __future__ import annotations

import math
import time
from typing import Annotated

from pydantic import AfterValidator, Field
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from iesp_common.limits import Range
from iesp_common.ros import (CHAIN_QOS, LATCHED_QOS, STARTUP_TIMEOUT_DEFAULT, STOP_POLL_S, StartupWait,
                             declare_parameters, parse_counts, start_node, stop_signals, teardown)
from iesp_common.ros import startup_timeout_type, unmatched
from iesp_common.schema import StrictModel, number, required

from .bag import LATCHED_TOPICS, BagError, open_bag, stamp_ns
from .recorder_node import message_class

RATE = Range(0.0, 1e6)
ANSWER_TIMEOUT = Range(0.0, math.inf, "s", lo_open=True)


class ReplayParameters(StrictModel):
    """The replay node's parameters."""
    bag_path: Annotated[str, Field(strict=True), AfterValidator(required("the bag to play"))] = Field(
        "", description="bag to play (directory with metadata.yaml, or a .mcap); required")
    topics: list[str] = Field([""], description="topics to play (default: every topic of the bag)")
    rate: number(RATE, "bag time per wall time; 0: as fast as possible") = 1.0
    lockstep_answer_topic: str = Field("", strict=True, description="rate 0: wait for the answer stamped t_k on "
                                       "this topic before the next sample")
    answer_timeout: number(ANSWER_TIMEOUT, "longest wait for an answer") = 5.0
    expected_subscribers: list[str] = Field([""], description="'TOPIC=COUNT': wait for these matched subscribers "
                                            "before playing")
    startup_timeout: startup_timeout_type("those subscribers (and the answer topic's publisher)") = STARTUP_TIMEOUT_DEFAULT
    partial: bool = Field(False, strict=True, description="play an incomplete bag (recorder killed) up to its last "
                          "complete chunk")
    exit_when_done: bool = Field(True, strict=True, description="exit (code 0) when the bag is played")


class Replay(Node):
    def __init__(self):
        super().__init__("replay")
        p = declare_parameters(self, ReplayParameters)
        bag_path, topics, expected, partial_ok = p.bag_path, p.topics, p.expected_subscribers, p.partial
        self.rate, self.answer_topic, self.answer_timeout = p.rate, p.lockstep_answer_topic, p.answer_timeout
        self.exit_when_done = p.exit_when_done
        self.startup = StartupWait(self, p.startup_timeout)
        try:
            self.bag = open_bag(bag_path, partial=partial_ok)
        except BagError as e:
            raise ValueError(f"parameter 'bag_path' = {bag_path!r}: {e}") from None
        topics = [t for t in topics if t] or list(self.bag.topics)
        missing = [t for t in topics if t not in self.bag.topics]
        if missing:
            raise ValueError(f"parameter 'topics': {missing[0]} is not in {bag_path} (its topics: {', '.join(self.bag.topics)})")
        if self.answer_topic:
            if self.answer_topic in topics:
                raise ValueError(f"parameter 'lockstep_answer_topic' = {self.answer_topic!r}: is also replayed; "
                                 "the answer must come from the node under test")
            if self.answer_topic not in self.bag.topics:
                raise ValueError(f"parameter 'lockstep_answer_topic' = {self.answer_topic!r}: not in {bag_path}, "
                                 "so which stamps get an answer is unknown")
        self.expected = parse_counts("expected_subscribers", [e for e in expected if e], tuple(topics))
        # relative names: under a namespace (-r __ns:=/car1) the bag's /vehicle/imu goes to /car1/vehicle/imu
        self.pubs = {t: self.create_publisher(message_class(self.bag.topics[t]), t.lstrip("/"),
                                              LATCHED_QOS if t in LATCHED_TOPICS else CHAIN_QOS) for t in topics}
        # groups of equal bag time, in order
        self.groups = []
        for m in self.bag.messages(topics):
            if self.groups and self.groups[-1][0] == m.log_time:
                self.groups[-1][1].append((m.topic, m.raw))
            else:
                self.groups.append((m.log_time, [(m.topic, m.raw)]))
        self.to_answer = set()
        self.answers = set()
        if self.answer_topic:
            self.to_answer = {m.log_time for m in self.bag.messages([self.answer_topic])}
            self.sub_answer = self.create_subscription(message_class(self.bag.topics[self.answer_topic]),
                                                       self.answer_topic.lstrip("/"), self._on_answer, CHAIN_QOS,
                                                       raw=True)
        self.timeouts = 0
        self.get_logger().info(f"{bag_path}: {len(self.groups)} samples, {sum(len(g) for _, g in self.groups)} messages "
                               f"on {len(topics)} topics, rate {self.rate:g}"
                               + (f", lockstep on {self.answer_topic}" if self.answer_topic else ""))

    def _on_answer(self, raw):
        self.answers.add(stamp_ns(raw))

    def waiting_for(self) -> list:
        """What the start still waits for, one phrase each (none: play)."""
        missing = [f"{self.answer_topic}: no publisher"] if self.answer_topic and \
            self.sub_answer.get_publisher_count() < 1 else []
        return missing + unmatched({t: self.pubs[t] for t in self.expected}, self.expected)

    def play(self, executor, stop=()):
        """Run the whole replay (spinning ``executor`` while waiting); returns the exit code. A
        signal in ``stop`` (``stop_signals``' list) ends it at the next wait: 0."""
        def spin(timeout):
            executor.spin_once(timeout_sec=timeout)
            if stop:
                raise _Stopped

        try:
            return self._play(spin)
        except _Stopped:
            self.get_logger().info("replay stopped by a signal")
            return 0

    def _play(self, spin):
        while missing := self.waiting_for():
            self.startup.check(missing)
            spin(0.01)
        wall0 = time.monotonic()
        t0 = self.groups[0][0] if self.groups else 0
        sent = 0
        for t, group in self.groups:
            if self.rate > 0:
                due = wall0 + (t - t0) / 1e9 / self.rate
                while (now := time.monotonic()) < due:
                    spin(min(0.01, due - now))
            for topic, raw in group:
                self.pubs[topic].publish(raw)
                sent += 1
            if self.rate == 0 and t in self.to_answer:
                deadline = time.monotonic() + self.answer_timeout
                while t not in self.answers:
                    if time.monotonic() > deadline:
                        self.timeouts += 1
                        self.get_logger().warning(f"no answer stamped {t / 1e9:.3f} s on {self.answer_topic} within "
                                                  f"{self.answer_timeout:g} s; going on", throttle_duration_sec=1.0)
                        break
                    spin(0.005)
        # the last answers (rate > 0, or no lockstep): give the graph time to take what was sent
        end = time.monotonic() + (self.answer_timeout if self.to_answer - self.answers else 0.0)
        while self.to_answer - self.answers and time.monotonic() < end:
            spin(0.01)
        wall = time.monotonic() - wall0
        got = len(self.answers & self.to_answer)
        self.get_logger().info(f"replay done: {len(self.groups)} samples, {sent} messages in {wall:.2f} s"
                               + (f", {got}/{len(self.to_answer)} answers on {self.answer_topic}, "
                                  f"{self.timeouts} timeouts" if self.answer_topic else ""))
        return 1 if self.timeouts else 0


class _Stopped(Exception):
    """SIGINT or SIGTERM during a replay."""


def main(args=None):
    with stop_signals() as stop:
        started = start_node(Replay, args, "replay")
        if started is None:
            return 2
        node, executor = started
        node.create_timer(STOP_POLL_S, lambda: None)   # wakes the waits for a signal (as spin_node)
        code = 0
        try:
            code = node.play(executor, stop)
            while not stop and not node.exit_when_done:
                executor.spin_once()
        except ExternalShutdownException:
            pass
        except SystemExit as e:      # gave up waiting at start-up (StartupWait)
            code = int(e.code or 0)
        finally:
            teardown(executor, node)
    return code
