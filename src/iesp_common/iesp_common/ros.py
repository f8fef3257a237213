"""ROS 2 plumbing shared by the nodes (the only module of iesp_common that imports rclpy).

* QoS profiles of the graph: ``CHAIN_QOS`` for the lockstep chain (reliable, keep all: nothing
  dropped, backpressure instead of loss), ``LATCHED_QOS`` for scenario events (transient local:
  a late subscriber still gets them).
* ``LockstepEcu``: the base of every ECU node (driver, stability controller, ABS). It joins its
  inputs by stamp and calls ``on_sample(stamp, msgs)`` once per complete sample; outputs are sent
  with ``publish``, which holds them (in order) until the output topic has the number of matched
  subscribers given by the ``expected_subscribers`` parameter (so no subscriber misses the first
  sample while the graph is still being discovered).
* 1:1 mappings between messages and the cores' dataclasses (``iesp_common.signals``): the node
  graph and the in-process mode see bit-identical values.
"""
from __future__ import annotations

import sys
from functools import partial

import rclpy
from builtin_interfaces.msg import Time
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSDurabilityPolicy, QoSHistoryPolicy, QoSProfile, QoSReliabilityPolicy

from .signals import DriverInput, EspCommand, Sensors
from .stampjoin import StampJoin

CHAIN_QOS = QoSProfile(history=QoSHistoryPolicy.KEEP_ALL, reliability=QoSReliabilityPolicy.RELIABLE,
                       durability=QoSDurabilityPolicy.VOLATILE)
LATCHED_QOS = QoSProfile(history=QoSHistoryPolicy.KEEP_LAST, depth=10, reliability=QoSReliabilityPolicy.RELIABLE,
                         durability=QoSDurabilityPolicy.TRANSIENT_LOCAL)


def stamp_of(t: float) -> Time:
    """Time message of t seconds (rounded to the nanosecond)."""
    ns = int(round(t * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def nanoseconds(stamp: Time) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def seconds_of(stamp: Time) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


# -- messages <-> core dataclasses --------------------------------------------------------------
def sensors_from(imu, wheels, steering) -> Sensors:
    return Sensors(yaw_rate=imu.angular_velocity.z, ax=imu.linear_acceleration.x, ay=imu.linear_acceleration.y,
                   wheel_speeds=tuple(float(w) for w in wheels.omega), road_wheel_angle=steering.road_wheel_angle)


def driver_from(msg) -> DriverInput:
    return DriverInput(road_wheel_angle=msg.road_wheel_angle, throttle=msg.throttle,
                       brake_pedal=msg.brake_pedal, clutch=msg.clutch)


def esp_from(msg) -> EspCommand:
    return EspCommand(brake_delta=tuple(float(b) for b in msg.brake_torque_request),
                      engine_torque_cut=msg.engine_torque_cut, delta_m_yaw=msg.delta_m_yaw)


def describe(description: str, unit: str = "") -> ParameterDescriptor:
    return ParameterDescriptor(description=description + (f" [{unit}]" if unit else ""))


def parse_counts(parameter: str, items, topics) -> dict:
    """``["topic=count", ...]`` -> {topic: count}, for the listed topics only (ValueError naming the item)."""
    counts = {}
    for item in items:
        topic, _, count = str(item).partition("=")
        if topic not in topics or not count.isdigit():
            raise ValueError(f"parameter '{parameter}' item {item!r}: expected 'TOPIC=COUNT' with TOPIC one of "
                             f"{', '.join(topics)} and COUNT a whole number")
        counts[topic] = int(count)
    return counts


class LockstepEcu(Node):
    """An ECU of the lockstep chain: ``inputs`` maps a name to (message type, topic); ``outputs``
    maps each output topic to the number of matched subscribers it waits for by default."""

    def __init__(self, name: str, inputs: dict, outputs: dict):
        super().__init__(name)
        self.control_period = self.declare_parameter(
            "control_period", 0.005, describe("lockstep period T, the dt given to the core", "s")).value
        if not (isinstance(self.control_period, float) and 1e-4 <= self.control_period <= 0.1):
            raise ValueError(f"parameter 'control_period' = {self.control_period!r}: must be in [0.0001, 0.1] s")
        items = self.declare_parameter(
            "expected_subscribers", [f"{t}={n}" for t, n in outputs.items()],
            describe("'TOPIC=COUNT' per output: hold the output until it has COUNT matched subscribers "
                     "(start-up: nobody misses the first sample)")).value
        self.expected = {**outputs, **parse_counts("expected_subscribers", items, tuple(outputs))}
        self.join = StampJoin(())
        self._held: list = []  # (publisher, message) waiting for subscribers, in order
        self._released: set = set()  # output topics whose start-up gate has opened
        self._hold_timer = None
        for key, (msg_type, topic) in inputs.items():
            self.add_input(key, msg_type, topic)

    def add_input(self, key, msg_type, topic):
        """One more input of the join (only at construction, before any message arrives)."""
        self.join = StampJoin(self.join.names + (key,))
        self.create_subscription(msg_type, topic, partial(self._on_input, key), CHAIN_QOS)

    def _on_input(self, key, msg):
        full = self.join.offer(key, nanoseconds(msg.header.stamp), msg)
        if full is not None:
            self.on_sample(msg.header.stamp, full)

    def on_sample(self, stamp, msgs: dict):
        raise NotImplementedError

    def publish(self, publisher, msg):
        """Publish now, or once the outputs have their subscribers (order kept)."""
        if not self._held and self._matched(publisher):
            publisher.publish(msg)
            return
        self._held.append((publisher, msg))
        if self._hold_timer is None:
            self._hold_timer = self.create_timer(0.005, self._flush)

    def _matched(self, publisher) -> bool:
        """Start-up gate only: once an output has had its subscribers, it is never held again (a
        subscriber that leaves mid-run, e.g. a recorder stopped first, must not stall the chain)."""
        if publisher.topic_name in self._released:
            return True
        if publisher.get_subscription_count() >= self.expected.get(publisher.topic_name, 1):
            self._released.add(publisher.topic_name)
            return True
        return False

    def _flush(self):
        while self._held and self._matched(self._held[0][0]):
            pub, msg = self._held.pop(0)
            pub.publish(msg)
        if not self._held:
            self.destroy_timer(self._hold_timer)
            self._hold_timer = None


def construct(factory, name):
    """The node ``factory()`` builds, or None after printing why it refuses to start (a bad
    parameter or file: ValueError) and shutting rclpy down; the caller then exits with code 2."""
    try:
        return factory()
    except ValueError as e:
        print(f"{name}: refusing to start: {e}", file=sys.stderr)
        rclpy.try_shutdown()
        return None


def spin_node(factory, args=None, name="node") -> int:
    """main() of a node: construct (a bad parameter exits 2 with the reason), spin, shut down cleanly."""
    rclpy.init(args=args)
    node = construct(factory, name)
    if node is None:
        return 2
    code = 0
    try:
        rclpy.spin(node)
    except SystemExit as e:
        code = int(e.code or 0)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        # SIGINT shuts the context down from rclpy's signal handler; a message take in progress at
        # that moment raises a RuntimeError from the C layer instead of ExternalShutdownException
        # (seen in CI, about once in a hundred stops): a clean stop, not a failure
        if node.context.ok():
            raise
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return code
