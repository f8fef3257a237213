"""ROS 2 node ``recorder``: every topic of the graph into a rosbag2/MCAP bag (``bag.BagWriter``).

Subscriptions are raw (``raw=True``): the CDR bytes go to the bag as they come, never deserialised
and serialised again. QoS as the graph's publishers: reliable keep-all (``CHAIN_QOS``) for the
chain, transient local (``LATCHED_QOS``) for ``/scenario/*``. The recorder is not in the lockstep
chain (nobody waits for an answer from it); it loses nothing because it is reliable keep-all and
the run scripts count it in the plant's and the ECUs' ``expected_subscribers``, so sample 0 goes
out only once it is matched.

Subscription order matters for that start gate: the topics the plant's gate does not count
(``/clock``, ``/vehicle/status``) and the ECU outputs are subscribed first, the four gated plant
topics last (``/vehicle/ground_truth`` the very last). A participant announces its readers in
creation order on one reliable discovery channel, so when the plant sees the recorder's
ground-truth reader it has seen all the others.

Stopping: SIGINT or SIGTERM (ROS's own handler is off) makes the node go on taking messages until
none has come for ``drain_quiet`` seconds (at most ``drain_max``), then close the bag: MCAP summary
and ``metadata.yaml`` written. A second signal closes at once. SIGKILL leaves a bag readable up to
its last written chunk (``iesp-bag info --partial``, ``iesp-bag recover``).
"""
from __future__ import annotations

import importlib
import time
from functools import partial
from typing import Annotated, Literal

from pydantic import AfterValidator, Field

from rclpy.node import Node

from iesp_common.graph import PLANT_GATED_TOPICS
from iesp_common.ros import (CHAIN_QOS, LATCHED_QOS, declare_parameters, drop_qos_event_handlers, start_node,
                             stop_signals, teardown)
from iesp_common.schema import StrictModel, integer, number, problem, required

from .bag import (CHUNK_SIZE, COMPRESSIONS, DEFAULT_CHUNK_SIZE, DEFAULT_FLUSH_PERIOD, GRAPH_TOPICS, LATCHED_TOPICS,
                  NON_NEGATIVE_TIME, BagError, BagWriter)

#: subscription order (see the module doc): the plant's gated topics last, ground truth the very last
#: the node's standing wake-up: signals and the drain's end are seen within this [s]
WAKE_PERIOD = 0.02
GATED_LAST = PLANT_GATED_TOPICS


def message_class(msgtype: str):
    """The rclpy message class of ``pkg/msg/Name``."""
    pkg, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def subscription_order(topics):
    return [t for t in topics if t not in GATED_LAST] + [t for t in GATED_LAST if t in topics]


def _graph_topics(topics: list) -> list:
    unknown = [t for t in topics if t not in GRAPH_TOPICS]
    if unknown or not topics:
        raise problem(f"{'unknown topic ' + unknown[0] if unknown else 'empty'} (the graph's topics: "
                      f"{', '.join(GRAPH_TOPICS)})", topics)
    return topics


class RecorderParameters(StrictModel):
    """The recorder's parameters."""
    bag_path: Annotated[str, Field(strict=True), AfterValidator(required("the bag directory to create"))] = Field(
        "", description="bag directory to create (refused if it exists); required")
    topics: Annotated[list[str], AfterValidator(_graph_topics)] = Field(
        list(GRAPH_TOPICS), description="topics to record (default: every topic of the graph)")
    scenario_file: str = Field("", strict=True, description="scenario YAML to embed in the bag (empty: none)")
    chunk_size: integer(CHUNK_SIZE, "MCAP chunk size, uncompressed (what a SIGKILL can lose)") = DEFAULT_CHUNK_SIZE
    compression: Literal[COMPRESSIONS] = Field("zstd", description="chunk compression")
    flush_period: number(NON_NEGATIVE_TIME, "close and fsync the chunk in progress at least this often "
                         "(0: only when full)") = DEFAULT_FLUSH_PERIOD
    drain_quiet: number(NON_NEGATIVE_TIME, "on SIGINT/SIGTERM: close once no message came for this long") = 0.2
    drain_max: number(NON_NEGATIVE_TIME, "on SIGINT/SIGTERM: close after this long at most") = 3.0


class Recorder(Node):
    def __init__(self):
        super().__init__("recorder")
        p = declare_parameters(self, RecorderParameters)
        bag_path, topics, scenario_file = p.bag_path, p.topics, p.scenario_file
        chunk_size, compression, flush_period = p.chunk_size, p.compression, p.flush_period
        self.drain_quiet, self.drain_max = p.drain_quiet, p.drain_max
        try:
            self.writer = BagWriter(bag_path, {t: GRAPH_TOPICS[t] for t in topics}, chunk_size=chunk_size,
                                    compression=compression, flush_period=flush_period,
                                    scenario_file=scenario_file or None)
        except BagError as e:
            raise ValueError(f"parameter 'bag_path' = {bag_path!r}: {e}") from None
        self.received = 0
        self.last_message = time.monotonic()
        self.failed = None
        for topic in subscription_order(topics):
            # relative: under a namespace (/car1) the graph's /vehicle/imu is /car1/vehicle/imu; the
            # bag keeps the graph's names (the tools read any car's bag alike)
            self.create_subscription(message_class(GRAPH_TOPICS[topic]), topic.lstrip("/"),
                                     partial(self._on_message, topic),
                                     LATCHED_QOS if topic in LATCHED_TOPICS else CHAIN_QOS, raw=True)
        # one standing timer wakes the loop in main() (signals, drain) and flushes the chunk in
        # progress; spin_once(timeout_sec=...) would create and destroy a timer at every message
        self.create_timer(WAKE_PERIOD, self.writer.poll)
        ns = self.get_namespace()
        self.get_logger().info(f"recording {len(topics)} topics to {bag_path}"
                               + (f" (under {ns}, kept in the bag under the graph's names)" if ns != "/" else ""))

    def _on_message(self, topic, raw):
        if topic == "/vehicle/status":   # the plant has started the chain: discovery is over
            drop_qos_event_handlers(self)
        if self.failed:
            return
        try:
            self.writer.write(topic, raw)
        except (OSError, ValueError, BagError) as e:   # disk full, ...: stop cleanly, say why
            self.failed = f"cannot write {topic} to {self.writer.path}: {e}"
            self.get_logger().error(self.failed)
        self.received += 1
        self.last_message = time.monotonic()

    def close(self):
        self.writer.close()
        counts = ", ".join(f"{t} {n}" for t, n in self.writer.counts.items())
        self.get_logger().info(f"bag closed: {self.writer.path} ({sum(self.writer.counts.values())} messages: {counts})")


def main(args=None):
    with stop_signals() as stop:
        started = start_node(Recorder, args, "recorder")
        if started is None:
            return 2
        node, executor = started
        code = 0
        try:
            while not stop and not node.failed:
                executor.spin_once()
            if stop:   # drain what is still queued, then close (a second signal: close now)
                t0 = stop[0][1]
                while len(stop) == 1 and not node.failed:
                    now = time.monotonic()
                    if now - max(node.last_message, t0) >= node.drain_quiet or now - t0 >= node.drain_max:
                        break
                    executor.spin_once()
            code = 1 if node.failed else 0
        finally:
            node.close()
            teardown(executor, node)
    return code
