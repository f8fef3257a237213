"""Test double on one wire of the graph (issue 21 item 4): relays a sender's output, remapped at
launch to ``<topic>_raw``, onto ``<topic>`` for its readers, and spoils chosen samples on the way.

Usage: wire_fault_node.py TOPIC READERS PERIOD_NS FAULT...

* TOPIC: a topic of ``iesp_common.graph`` (its type is the graph's): /vehicle/imu, /abs/actuators,
  /esp/command, /vehicle/ground_truth (the topics ``SPOIL`` knows how to corrupt; any chain topic
  for the other faults);
* READERS: its matched readers to wait for before anything is relayed (every message is queued
  until then: a sample relayed before its reader matched would be lost, and the lockstep chain
  would wait for it at start-up);
* FAULT: ``KIND:FROM[:N[:ARG]]``, samples FROM .. FROM + N - 1 (the sample index is the stamp /
  PERIOD_NS) get KIND:
  ``drop`` (not relayed), ``delay`` (relayed ARG s of wall time later, order kept: the messages
  after it wait behind it), ``duplicate`` (relayed twice), ``reorder`` (relayed after the next
  message), ``nan`` / ``inf`` / ``out_of_range`` (one field set so, ``SPOIL``), ``truncated``
  (the serialized message cut by 8 bytes and published as bytes: a message of the wrong length,
  which the typed API cannot build, the chain's arrays being fixed-length).

Relative topic names, as every node of the graph uses (a namespace still applies).
"""
from __future__ import annotations

import importlib
import math
import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.serialization import serialize_message

from iesp_common.graph import BY_NAME
from iesp_common.ros import CHAIN_QOS, nanoseconds

KINDS = ("drop", "delay", "duplicate", "reorder", "nan", "inf", "out_of_range", "truncated")
#: bytes cut off a truncated message
CUT = 8


def _imu(m, v):
    m.angular_velocity.z = v


def _actuators(m, v):
    m.brake_torque[0] = v


def _esp(m, v):
    m.brake_torque_request[0] = v


def _esp_range(m, v):
    m.engine_torque_cut = v


def _truth(m, v):
    m.pose.position.x = v


#: topic -> (field setter for nan / inf, (setter, value) for out_of_range)
SPOIL = {
    "/vehicle/imu": (_imu, (_imu, 10.0)),                        # yaw rate [rad/s]: beyond any ESC gyro
    "/abs/actuators": (_actuators, (_actuators, -500.0)),        # brake torque FL [N m] < 0
    "/esp/command": (_esp, (_esp_range, 150.0)),                 # engine torque cut [%] > 100
    "/vehicle/ground_truth": (_truth, (_truth, 1e12)),           # x [m]
}


def parse_fault(text: str) -> tuple:
    parts = text.split(":")
    if parts[0] not in KINDS or not 2 <= len(parts) <= 4:
        raise SystemExit(f"wire_fault_node: fault {text!r}: expected KIND:FROM[:N[:ARG]], KIND one of {KINDS}")
    first, n = int(parts[1]), int(parts[2]) if len(parts) > 2 else 1
    return parts[0], first, n, float(parts[3]) if len(parts) > 3 else 0.0


class WireFault(Node):
    def __init__(self, topic: str, readers: int, period_ns: int, faults):
        super().__init__("wire_fault")
        self.topic, self.readers, self.period_ns, self.faults = topic, readers, period_ns, faults
        pkg, _, name = BY_NAME[topic].type.split("/")
        self.msg_type = getattr(importlib.import_module(f"{pkg}.msg"), name)
        rel = topic.lstrip("/")
        self.pub = self.create_publisher(self.msg_type, rel, CHAIN_QOS)
        self.create_subscription(self.msg_type, rel + "_raw", self._on_msg, CHAIN_QOS)
        self.queue: list = []        # (wall time to send at, message or bytes), in order
        self.reordered = None        # a message held back until the next one is queued
        self.matched = False
        self.create_timer(0.002, self._flush)

    def _fault(self, k: int):
        for kind, first, n, arg in self.faults:
            if first <= k < first + n:
                return kind, arg
        return None, 0.0

    def _on_msg(self, msg):
        k = round(nanoseconds(msg.header.stamp) / self.period_ns)
        kind, arg = self._fault(k)
        now = time.monotonic()
        out = [(now, msg)]
        if kind == "drop":
            out = []
        elif kind == "delay":
            out = [(now + arg, msg)]
        elif kind == "duplicate":
            out = [(now, msg), (now, msg)]
        elif kind in ("nan", "inf"):
            SPOIL[self.topic][0](msg, math.nan if kind == "nan" else math.inf)
        elif kind == "out_of_range":
            setter, value = SPOIL[self.topic][1]
            setter(msg, value)
        elif kind == "truncated":
            out = [(now, serialize_message(msg)[:-CUT])]
        if kind is not None:
            self.get_logger().info(f"{self.topic} sample {k}: {kind}")
        if kind == "reorder":
            self.reordered, out = msg, []
        elif self.reordered is not None and out:
            out.append((now, self.reordered))
            self.reordered = None
        self.queue.extend(out)
        self._flush()

    def _flush(self):
        if not self.matched:
            self.matched = self.pub.get_subscription_count() >= self.readers
            if not self.matched:
                return
        now = time.monotonic()
        while self.queue and self.queue[0][0] <= now:
            self.pub.publish(self.queue.pop(0)[1])


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    topic, readers, period_ns = argv[0], int(argv[1]), int(argv[2])
    faults = [parse_fault(f) for f in argv[3:]]
    rclpy.init()
    node = WireFault(topic, readers, period_ns, faults)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
