"""The node graph, defined once: every topic with its type, QoS, publisher and subscribers.

The run scripts' start-up gating (each publisher's ``expected_subscribers``), the recorder's topic
list and the README's topic table are all derived from :data:`TOPICS`; a test starts the real
graph and checks every topic's publishers, subscribers and types against it (a node that gains
or loses a subscription fails that test instead of silently stalling the lockstep start).

Nodes: ``plant``, ``autopilot`` (the driver), ``controller`` (any stability controller, the
topic contract), ``abs``, ``scenario``, ``recorder``. QoS: ``chain`` = reliable, keep all,
volatile (``iesp_common.ros.CHAIN_QOS``: nothing of the lockstep chain is ever dropped);
``latched`` = reliable, keep last 10, transient local (``LATCHED_QOS``: a late joiner still gets
the scenario's path and events). ROS-free: usable without rclpy.
"""
from __future__ import annotations

from dataclasses import dataclass

CHAIN, LATCHED = "chain", "latched"
NODES = ("plant", "autopilot", "controller", "abs", "scenario", "recorder")


@dataclass(frozen=True)
class Topic:
    name: str
    type: str                     # ROS interface name, pkg/msg/Name
    qos: str                      # CHAIN or LATCHED
    publisher: str                # the node that publishes it
    subscribers: tuple            # the nodes that subscribe to it (the recorder records every topic)
    doc: str                      # what it carries, for the README table


TOPICS = (
    Topic("/clock", "rosgraph_msgs/msg/Clock", CHAIN, "plant", ("recorder",),
          "simulated time t_k of each sample"),
    Topic("/vehicle/imu", "sensor_msgs/msg/Imu", CHAIN, "plant", ("controller", "abs", "recorder"),
          "yaw rate, longitudinal and lateral acceleration"),
    Topic("/vehicle/wheel_speeds", "iesp_msgs/msg/WheelSpeeds", CHAIN, "plant", ("controller", "abs", "recorder"),
          "wheel spin rates, FL FR RL RR"),
    Topic("/vehicle/steering", "iesp_msgs/msg/Steering", CHAIN, "plant", ("controller", "abs", "recorder"),
          "measured road-wheel angle"),
    Topic("/vehicle/ground_truth", "iesp_msgs/msg/VehicleState", CHAIN, "plant", ("autopilot", "scenario", "recorder"),
          "the true state (the driver uses the pose only; no ECU reads it)"),
    Topic("/vehicle/status", "iesp_msgs/msg/PlantStatus", CHAIN, "plant", ("scenario", "recorder"),
          "lockstep step, fail-safe state"),
    Topic("/driver/command", "iesp_msgs/msg/DriverCommand", CHAIN, "autopilot", ("plant", "controller", "abs", "scenario",
                                                                                 "recorder"),
          "steering, throttle, brake pedal, clutch"),
    Topic("/esp/command", "iesp_msgs/msg/EspCommand", CHAIN, "controller", ("abs", "recorder"),
          "corrective brake torques, engine torque cut, DeltaMyaw"),
    Topic("/esp/diagnostics", "iesp_msgs/msg/EspDiagnostics", CHAIN, "controller", ("scenario", "recorder"),
          "the controller's estimates, references and flags"),
    Topic("/abs/actuators", "iesp_msgs/msg/ActuatorCommand", CHAIN, "abs", ("plant", "scenario", "recorder"),
          "brake torque per wheel, throttle after the cut"),
    Topic("/scenario/trajectory", "iesp_msgs/msg/Trajectory", LATCHED, "scenario", ("autopilot", "recorder"),
          "the required path"),
    Topic("/scenario/events", "iesp_msgs/msg/ScenarioEvents", LATCHED, "scenario", ("plant", "recorder"),
          "the scenario's events to inject (burst, friction patch, side wind)"),
)
BY_NAME = {t.name: t for t in TOPICS}
#: executables that may take a node's place, and which of that node's subscriptions they do not
#: have: the steering robot (open loop, iesp_autopilot) is the node ``autopilot`` without the path
VARIANTS = {"steering_robot": ("autopilot", ("/scenario/trajectory",))}
#: the plant's start gate counts the subscribers of these (its other topics are not waited for);
#: the recorder subscribes to them last, ground truth the very last (see recorder_node)
PLANT_GATED_TOPICS = ("/vehicle/imu", "/vehicle/wheel_speeds", "/vehicle/steering", "/vehicle/ground_truth")
#: topic -> ROS type of every topic (the recorder records these)
GRAPH_TOPICS = {t.name: t.type for t in TOPICS}
LATCHED_TOPICS = frozenset(t.name for t in TOPICS if t.qos == LATCHED)


def published_by(node: str) -> tuple:
    return tuple(t for t in TOPICS if t.publisher == node)


def subscribed_by(node: str) -> tuple:
    return tuple(t for t in TOPICS if node in t.subscribers)


def expected_subscribers(node: str, topics=None, extra: int = 0, present=NODES, variants=()) -> list:
    """``TOPIC=COUNT`` entries for ``node``'s start gate: each topic it publishes (or only those
    in ``topics``) with the number of its subscribers among the ``present`` nodes, plus
    ``extra`` (say, a test's own probe); ``variants``: the executables running, a node's own name
    or one of :data:`VARIANTS` in its node's place (whose missing subscriptions are not counted);
    any other name is a KeyError."""
    missing = {(VARIANTS[v][0], name) for v in variants if v not in NODES for name in VARIANTS[v][1]}
    pubs = [t for t in published_by(node) if topics is None or t.name in topics]
    return [f"{t.name}={sum(s in present and (s, t.name) not in missing for s in t.subscribers) + extra}" for t in pubs]


def markdown_table() -> str:
    """The README's topic table."""
    short = lambda typ: typ.replace("/msg/", "/")   # noqa: E731
    rows = ["| topic | type | what | from → to | QoS |", "|---|---|---|---|---|"]
    for t in TOPICS:
        qos = "reliable, keep all" if t.qos == CHAIN else "reliable, transient local"
        rows.append(f"| `{t.name}` | `{short(t.type)}` | {t.doc} | {t.publisher} → {', '.join(t.subscribers)} | {qos} |")
    return "\n".join(rows)
