"""ROS 2 plumbing shared by the nodes (the only module of iesp_common that imports rclpy).

* QoS profiles of the graph: ``CHAIN_QOS`` for the lockstep chain (reliable, keep all: nothing
  dropped, backpressure instead of loss), ``LATCHED_QOS`` for scenario events (transient local:
  a late subscriber still gets them).
* ``LockstepEcu``: the base of every ECU node (driver, stability controller, ABS). It joins its
  inputs by stamp and calls ``on_sample(stamp, msgs)`` once per complete sample; outputs are sent
  with ``publish``, which holds them (in order) until the output topic has the number of matched
  subscribers given by the ``expected_subscribers`` parameter (so no subscriber misses the first
  sample while the graph is still being discovered).
* ``DirectExecutor``: a single-threaded executor that runs each ready callback in place (rclpy's
  SingleThreadedExecutor costs about 3 times the CPU per message; see its doc). The nodes' default
  (``make_executor``; ``IESP_EXECUTOR=rclpy`` picks rclpy's executor instead).
* ``spin_node`` (a node's main), ``start_node`` and ``teardown``: SIGINT/SIGTERM through Python handlers
  (``stop_signals``; rclpy's signal handling off), a deadline on the teardown, faulthandler on.
* ``drop_qos_event_handlers``: once the chain runs, a node takes rclpy's default QoS-event
  handlers out of its wait set (they cost a wait-set entry at every wake-up; see its doc).
* ``subscription``: every receiver of a command topic (``iesp_common.guard.GUARDED_TOPICS``)
  subscribes through it: each message is taken with its publisher's GID (``GuardedSubscription``)
  and only the topic's own publisher's reach the callback; ``take_alarms`` gives the security
  alarms (``foreign_publisher:<topic>``) for the node's next report.
* 1:1 mappings between messages and the cores' dataclasses (``iesp_common.signals``): the node
  graph and the in-process mode see bit-identical values.
"""
from __future__ import annotations

import ctypes
import faulthandler
import math
import os
import signal
import sys
import time
from collections.abc import Sequence
from contextlib import contextmanager
from functools import partial
from typing import Literal, get_args, get_origin

import rclpy
from builtin_interfaces.msg import Time
from pydantic import Field, ValidationError
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from rclpy.qos import QoSDurabilityPolicy, QoSHistoryPolicy, QoSProfile, QoSReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.subscription import Subscription
from rclpy.utilities import timeout_sec_to_nsec
from rclpy.waitable import NumberOfEntities, Waitable

from . import limits, schema
from .config import excerpt
from .flags import EXIT_STARTUP_TIMEOUT   # a node that gave up waiting for its graph at start-up
from .flags import MALFORMED, MISSING, wire_flag
from .graph import BY_NAME
from .guard import GUARDED_TOPICS, RETRY_S, PublisherGuard
from .launch import watch_launcher
from .signals import DriverInput, EspCommand, Sensors
from .stampjoin import StampJoin
from .wire import SampleOrder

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


#: the environment variable that picks the nodes' executor, and its values
EXECUTOR_VARIABLE, EXECUTORS = "IESP_EXECUTOR", ("direct", "rclpy")


def executor_choice(environ=None) -> str:
    """``IESP_EXECUTOR`` from the environment: "direct" (the default) or "rclpy" (ValueError otherwise)."""
    value = (os.environ if environ is None else environ).get(EXECUTOR_VARIABLE, "") or EXECUTORS[0]
    if value not in EXECUTORS:
        raise ValueError(f"environment variable {EXECUTOR_VARIABLE}={value!r}: expected one of {', '.join(EXECUTORS)}")
    return value


def make_executor(context=None):
    """The executor the nodes spin with: ``DirectExecutor``, or rclpy's SingleThreadedExecutor when
    the environment sets ``IESP_EXECUTOR=rclpy``. DirectExecutor makes the graph about 1.4 times
    faster (bench_graph); results are the same with either (graph == in-process, bit for bit)."""
    if executor_choice() == "direct":
        return DirectExecutor(context=context)
    return SingleThreadedExecutor(context=context)


#: spin_node's longest wait between two looks at its stop signals (a Python signal handler runs
#: once the executor's wait returns): how late, at worst, a node idle in its wait sees a SIGINT [s]
STOP_POLL_S = 0.05
#: DirectExecutor's longest wait: how late, at worst, a node sees that its context was shut down
MAX_WAIT_NS = 100_000_000
#: the errors a subscription's take raises for a message that cannot be deserialized
TAKE_ERRORS = (_rclpy.RCLError, _rclpy.RMWError)
_MALFORMED_HANDLER = "_iesp_on_malformed"


def on_malformed(subscription, handler) -> None:
    """``handler(error)`` is called (by ``DirectExecutor``) for each message of ``subscription``
    that could not be taken (deserialized): the message is dropped, the node goes on."""
    setattr(subscription, _MALFORMED_HANDLER, handler)


def _take(subscription):
    """The next message of a ready subscription, (message, info) or None."""
    return subscription.handle.take_message(subscription.msg_type, subscription.raw)


def _malformed(subscription, error) -> None:
    handler = getattr(subscription, _MALFORMED_HANDLER, None)
    if handler is not None:
        handler(error)
    else:
        rclpy.logging.get_logger("direct_executor").error(
            f"{subscription.topic_name}: a message that could not be taken was dropped: {error}")


class DirectExecutor(Executor):
    """Single-threaded executor: one wait, then every ready callback called directly, in the
    order timers, subscriptions, services, guard conditions, other waitables (QoS events).
    A message whose take raises (it cannot be deserialized: a wrong length, say; rclpy's executor
    would end the node with the error) is dropped and the subscription's ``on_malformed`` handler
    told; the Fast DDS of the PyPI wheels discards such a message itself (a line on stderr for a
    message with a sequence, nothing for one of fixed size), so the receiver sees nothing at all: a receiver of the lockstep chain sees the gap in the topic's
    samples instead (``LockstepEcu``, the scenario node).

    Why: rclpy's SingleThreadedExecutor wraps each callback in a Task, rebuilds the wait set in
    Python from every entity with a context manager per handle, and triggers its guard condition
    twice per callback, which costs a second wake-up per message. Measured on the 2-core machine
    (a message ping-pong between two processes): 250 us of CPU per round trip with it, 74 us with
    this loop; in the lockstep graph, where every period is about 30 such message events, this
    is what bounds the real-time factor (bench/bench_graph.py prints the CPU per period).

    A wait lasts at most ``MAX_WAIT_NS`` (spin_once may return without having run anything; rclpy's
    spin loops), so that a shutdown whose wake-up was missed is still seen. (It was added while a
    rare hung node stop was blamed on this executor; the hang was in Fast DDS's teardown and came
    with rclpy's executor too: see ``iesp_common.launch.Graph.stop``.)

    Same callbacks, same results: plain (not coroutine) callbacks of subscriptions (message only,
    or message and info), timers, services and guard conditions, and any Waitable. Not supported:
    service clients and ``create_task`` futures (none of this project's nodes uses them; a node
    that does is refused with ValueError) and concurrent callback groups (one thread)."""

    def __init__(self, *, context=None):
        super().__init__(context=context)
        self._wait_set, self._wait_set_size = None, None

    def spin_once(self, timeout_sec: float | None = None) -> None:
        nodes = self.get_nodes()
        subs = [e for n in nodes for e in n.subscriptions]
        timers = [e for n in nodes for e in n.timers]
        services = [e for n in nodes for e in n.services]
        waitables = [e for n in nodes for e in n.waitables]
        guards = [e for n in nodes for e in n.guards]
        if any(True for n in nodes for _ in n.clients):
            raise ValueError("DirectExecutor: a node has service clients; spin it with rclpy's SingleThreadedExecutor")
        count = NumberOfEntities(len(subs), len(guards) + 2, len(timers), 0, len(services))
        for w in waitables:
            count += w.get_num_entities()
        size = (count.num_subscriptions, count.num_guard_conditions, count.num_timers, count.num_clients,
                count.num_services, count.num_events)
        if size != self._wait_set_size:
            self._wait_set, self._wait_set_size = _rclpy.WaitSet(*size, self._context.handle), size
        ws = self._wait_set
        ws.clear_entities()
        for e in subs:
            ws.add_subscription(e.handle)
        for e in timers:
            ws.add_timer(e.handle)
        for e in services:
            ws.add_service(e.handle)
        for e in (*guards, self._guard, self._sigint_gc):
            ws.add_guard_condition(e.handle)
        for w in waitables:
            w.add_to_wait_set(ws)
        timeout_ns = timeout_sec_to_nsec(timeout_sec)
        ws.wait(MAX_WAIT_NS if timeout_ns < 0 or timeout_ns > MAX_WAIT_NS else timeout_ns)
        if self._is_shutdown:
            return
        if not self._context.ok():
            raise ExternalShutdownException()
        ready = ws.get_ready_entities("timer")
        for e in timers:
            if e.handle.pointer in ready and e.handle.is_timer_ready():
                e.handle.call_timer()
                e.callback()
        ready = ws.get_ready_entities("subscription")
        for e in subs:
            if e.handle.pointer in ready:
                try:
                    taken = _take(e)
                except TAKE_ERRORS as error:   # malformed (wrong length, ...): dropped, not the node's end
                    _malformed(e, error)
                    continue
                if taken is not None:
                    if e._callback_type is Subscription.CallbackType.MessageOnly:
                        e.callback(taken[0])
                    else:
                        e.callback(*taken)
        ready = ws.get_ready_entities("service")
        for e in services:
            if e.handle.pointer in ready:
                request, header = e.handle.service_take_request(e.srv_type.Request)
                if header is not None:
                    e.send_response(e.callback(request, e.srv_type.Response()), header)
        ready = ws.get_ready_entities("guard_condition")
        for e in guards:
            if e.handle.pointer in ready and e.callback is not None:
                e.callback()
        for w in waitables:
            if w.is_ready(ws):
                coroutine = w.execute(w.take_data())
                try:
                    coroutine.send(None)
                except StopIteration:
                    pass
                else:
                    raise ValueError(f"DirectExecutor: waitable {w!r} awaited something; it cannot run here")


def drop_qos_event_handlers(node: Node) -> None:
    """Take the default QoS-event handlers ("incompatible QoS" / "incompatible type" warnings, two
    per publisher and per subscription) of ``node`` out of its executor's wait set; idempotent.

    Called once a node's part of the chain runs (an ECU: a complete sample in, every output
    matched to its expected subscribers; the plant: started), so by then discovery is over and
    an incompatibility has been reported (or has kept the chain from starting). rclpy rebuilds the
    wait set with every handler at every wake-up; in this graph they were about 20 % of each
    node's CPU (bench_graph, before and after). An endpoint that joins later with an incompatible
    QoS is still reported by its own handlers. ``restore_qos_event_handlers`` puts them back
    before the node is destroyed (rclpy's destroy expects them)."""
    if getattr(node, "_dropped_qos_handlers", None) is not None:
        return
    node._dropped_qos_handlers = []
    for entity in (*node.publishers, *node.subscriptions):
        handlers, entity.event_handlers = list(entity.event_handlers), []
        for h in handlers:
            node.remove_waitable(h)
        node._dropped_qos_handlers.append((entity, handlers))


def restore_qos_event_handlers(node: Node) -> None:
    for entity, handlers in getattr(node, "_dropped_qos_handlers", None) or ():
        entity.event_handlers = handlers
        for h in handlers:
            node.add_waitable(h)
    node._dropped_qos_handlers = None


# -- node parameters ----------------------------------------------------------------------------
def describe(description: str, unit: str = "") -> ParameterDescriptor:
    """A plain descriptor (description and unit) of a parameter declared by hand; a node's
    parameters are declared from a model (:func:`declare_parameters`)."""
    return ParameterDescriptor(description=schema.described(description, unit))


def parameter_descriptor(name: str, field, default) -> ParameterDescriptor:
    """The ROS descriptor of the parameter ``name`` that the pydantic field ``field`` (its default
    ``default``) defines: its description (with the unit), read-only (every node reads its
    parameters once, at start), the field's Range as a FloatingPointRange / IntegerRange (when both
    bounds are finite; ROS ranges are closed, an open end is in ``additional_constraints``) and a
    string field's choices in ``additional_constraints``."""
    d = ParameterDescriptor(name=name, description=field.description or "", read_only=True)
    r = schema.range_of(field)
    if r is not None:
        d.additional_constraints = f"must be {r.requirement()}"
        if math.isfinite(r.lo) and math.isfinite(r.hi) and not isinstance(default, bool):
            if isinstance(default, int):
                d.integer_range = [IntegerRange(from_value=int(r.lo), to_value=int(r.hi), step=0)]
            elif isinstance(default, float):
                d.floating_point_range = [FloatingPointRange(from_value=float(r.lo), to_value=float(r.hi), step=0.0)]
    if get_origin(field.annotation) is Literal:
        d.additional_constraints = "one of " + ", ".join(map(str, get_args(field.annotation)))
    return d


#: what a parameter of the default's type must be, as an error says it
_ROS_TYPE_WORDS = {bool: "a boolean (true or false)", int: "an integer", float: "a double", str: "a string"}
_ROS_ARRAY_WORDS = {bool: "a list of booleans", int: "a list of integers", float: "a list of doubles",
                    str: "a list of strings"}


def _type_words(default) -> str:
    if isinstance(default, (list, tuple)):
        return _ROS_ARRAY_WORDS.get(type(default[0]) if default else None, "a list")
    return _ROS_TYPE_WORDS.get(type(default), type(default).__name__)


def declare_parameters(node: Node, model, defaults: dict | None = None):
    """Declare one ROS parameter per field of the pydantic ``model`` (a ``schema.StrictModel``; the
    parameter's name is the field's alias or name, its default and type the field's default or
    ``defaults[name]`` (a default known at run time only), its descriptor
    :func:`parameter_descriptor`), read them (the overrides of the command line or a
    parameter file) and validate them with the model's rules; returns the model instance.

    ValueError (the node refuses to start, ``construct``) on a value of the wrong type, or one the
    model refuses (NaN, out of its range, not one of its choices, a rule of its own), one line per
    problem: ``parameter '<name>' = <value>: <why>``."""
    values, problems = {}, []
    for name, field in model.model_fields.items():
        key = field.alias or name
        default = (defaults or {}).get(key, field.get_default(call_default_factory=True))
        try:
            values[key] = node.declare_parameter(key, default, parameter_descriptor(key, field, default)).value
        except (InvalidParameterTypeException, InvalidParameterValueException) as e:
            # refused by rclpy (its type, or out of the descriptor's range): the value as given
            given = node.declare_parameter(key, None, ParameterDescriptor(dynamic_typing=True)).value
            if isinstance(e, InvalidParameterTypeException):
                hint = f" (write {given}.0)" if type(given) is int and type(default) is float else ""
                problems.append(f"parameter '{key}' = {excerpt(given)}: must be {_type_words(default)}{hint}")
            values[key] = given
    if problems:
        raise ValueError("\n".join(problems))
    # an array parameter's value may be an array.array: the model's lists are lists
    values = {k: list(v) if isinstance(v, Sequence) and not isinstance(v, (str, list)) else v
              for k, v in values.items()}
    try:
        return model.model_validate(values)
    except ValidationError as e:
        raise ValueError(parameter_error_text(e)) from None


def parameter_error_text(e: ValidationError) -> str:
    """The model's problems with the node's parameters, one ``parameter '<name>' = <value>: <why>``
    per line (at most ``schema.MAX_LISTED_PROBLEMS``)."""
    lines = []
    for err in e.errors()[:schema.MAX_LISTED_PROBLEMS]:
        path, value, why = schema.problem_parts(err)
        lines.append(f"parameter '{path}'" + ("" if value is schema.MISSING else f" = {excerpt(value)}") + f": {why}")
    if e.error_count() > schema.MAX_LISTED_PROBLEMS:
        lines.append(f"... and {e.error_count() - schema.MAX_LISTED_PROBLEMS} more problems")
    return "\n".join(lines)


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


#: s between two "waiting for" lines of a node's start-up wait
STARTUP_REPORT_S = 5.0
STARTUP_TIMEOUT_DEFAULT = limits.STARTUP_TIMEOUT_DEFAULT   # every node's startup_timeout default [s]


def startup_timeout_type(what: str):
    """The annotated type of a node's ``startup_timeout`` parameter: the wall time to wait for
    ``what`` at start-up (default STARTUP_TIMEOUT_DEFAULT, given by the model)."""
    return schema.number(limits.STARTUP_TIMEOUT, f"start-up: wall time to wait for {what} before giving up with "
                         f"exit code {EXIT_STARTUP_TIMEOUT}")


def unmatched(publishers: dict, expected: dict) -> list:
    """One phrase per topic of ``publishers`` (graph name -> publisher) with fewer matched
    subscribers than ``expected`` (graph name -> count, 1 if absent): "/vehicle/imu: 1 of 3
    subscribers"; none: every one matched."""
    out = []
    for topic, pub in publishers.items():
        have, need = pub.get_subscription_count(), expected.get(topic, 1)
        if have < need:
            out.append(f"{topic}: {have} of {need} subscribers")
    return out


class StartupWait:
    """A node's start-up wait for its graph. ``check(missing)``, called while it waits, with one
    phrase per thing still missing ("/vehicle/imu: 1 of 3 subscribers"): every STARTUP_REPORT_S an
    info line naming them; ``timeout`` s after the node's start a fatal line naming them and
    SystemExit(EXIT_STARTUP_TIMEOUT) (the node exits non-zero)."""

    def __init__(self, node: Node, timeout: float):
        self.node, self.timeout = node, timeout
        self.t0 = time.monotonic()
        self._next_report = self.t0 + STARTUP_REPORT_S

    def check(self, missing: list) -> None:
        if not missing:
            return
        now = time.monotonic()
        what = "; ".join(missing)
        if now - self.t0 > self.timeout:
            self.node.get_logger().fatal(f"gave up waiting for the graph after {self.timeout:g} s (startup_timeout): "
                                         f"still missing {what}")
            raise SystemExit(EXIT_STARTUP_TIMEOUT)
        if now >= self._next_report:
            self.node.get_logger().info(f"waiting {now - self.t0:.0f} s for {what} (giving up after "
                                        f"{self.timeout:g} s, startup_timeout)")
            self._next_report = now + STARTUP_REPORT_S


class EcuParameters(schema.StrictModel):
    """The parameters every ECU node has (``LockstepEcu``)."""
    control_period: schema.number(limits.CONTROL_PERIOD, "lockstep period T, the dt given to the core") = 0.005
    startup_timeout: startup_timeout_type("the output topics' subscribers") = STARTUP_TIMEOUT_DEFAULT
    expected_subscribers: list[str] = Field(
        ["/topic=1"], description="'TOPIC=COUNT' per output: hold the output until it has COUNT matched "
                                  "subscribers (start-up: nobody misses the first sample); default: the node's outputs")


def graph_name(node: Node, topic: str) -> str:
    """The graph's name (``iesp_common.graph``: "/vehicle/imu") of a topic as the node resolved it:
    the nodes use relative names, so under a namespace ("/car1") the topic is "/car1/vehicle/imu"."""
    ns = node.get_namespace().rstrip("/")
    return topic[len(ns):] if ns and topic.startswith(ns + "/") else topic


class LockstepEcu(Node):
    """An ECU of the lockstep chain: ``inputs`` maps a name to (message type, topic); ``outputs``
    maps each output topic to the number of matched subscribers it waits for by default."""

    def __init__(self, name: str, inputs: dict, outputs: dict):
        super().__init__(name)
        p = declare_parameters(self, EcuParameters, {"expected_subscribers": [f"{t}={n}" for t, n in outputs.items()]})
        self.control_period = p.control_period
        self.startup = StartupWait(self, p.startup_timeout)
        self.expected = {**outputs, **parse_counts("expected_subscribers", p.expected_subscribers, tuple(outputs))}
        self.join = StampJoin(())
        self.period_ns = round(self.control_period * 1e9)
        self.order = SampleOrder()   # per input: the samples received since the newest complete one
        self._completed = None       # the newest complete sample (None: none yet; a node started or
        #                              restarted mid-run counts no gap before its first sample)
        self._topics: dict = {}      # input -> its graph topic name
        self._wire: list = []        # wire flags (iesp_common.flags.WIRE_FLAGS) since the last output
        self._held: list = []  # (publisher, message) waiting for subscribers, in order
        self._released: set = set()  # output topics whose start-up gate has opened
        self._hold_timer = None
        for key, (msg_type, topic) in inputs.items():
            self.add_input(key, msg_type, topic)

    def add_input(self, key, msg_type, topic):
        """One more input of the join (only at construction, before any message arrives)."""
        self.join = StampJoin(self.join.names + (key,), optional=self.join.optional)
        sub = subscription(self, msg_type, topic, partial(self._on_input, key), CHAIN_QOS)   # guarded: command topics
        self._topics[key] = graph_name(self, sub.topic_name)
        on_malformed(sub, partial(self._on_malformed, self._topics[key]))

    def make_optional(self, key, timeout: float):
        """Input ``key`` may be given up on (issue 21 item 3: its node lost or frozen): a sample
        that holds every other input but not this one ``timeout`` s of wall time after it was
        first seen so (``startup_timeout`` for the first sample: the cores' start) is answered
        without it (``on_sample`` gets no ``key``), and the input is *lost*: the next samples are
        answered without waiting for it, until it sends again (StampJoin)."""
        self.join = StampJoin(self.join.names, optional=self.join.optional | {key})
        self.optional_timeout = timeout
        self._waiting_since = None       # (stamp, wall time) of the sample that lacks optional inputs only
        self.create_timer(min(0.02, timeout / 10), self._expire_optional)

    def _expire_optional(self):
        waiting = self.join.waiting()
        if waiting is None:
            self._waiting_since = None
            return
        now = time.monotonic()
        if self._waiting_since is None or self._waiting_since[0] != waiting[0]:
            self._waiting_since = (waiting[0], now)
            return
        timeout = self.optional_timeout if self.join.last is not None else self.startup.timeout
        if now - self._waiting_since[1] < timeout:
            return
        self._waiting_since = None
        topics = ", ".join(self._topics[k] for k in waiting[1])
        self.get_logger().error(f"no {topics} for sample t = {waiting[0] * 1e-9:.3f} s within {timeout:g} s: its "
                                f"node is lost; going on without it until it sends again")
        for stamp, msgs in self.join.expire(waiting[0]):
            self._note_skipped(round(stamp / self.period_ns))
            self.on_sample(next(iter(msgs.values())).header.stamp, msgs)

    def _on_malformed(self, topic, error):
        self.get_logger().error(f"{topic}: a malformed message dropped: {error}", throttle_duration_sec=1.0)
        self._wire.append(wire_flag(MALFORMED, topic))

    def wire_flags(self) -> list:
        """The wire flags seen since the last call, each once (an output's ``flags`` carry them): an
        input that never came for a sample skipped between two complete ones
        (``message_missing:<topic>``: lost on the wire, discarded by the DDS layer as malformed, or
        never sent), a malformed message dropped (``dropped_malformed:<topic>``). Duplicates and late
        messages are the join's dropped count."""
        names, self._wire = list(dict.fromkeys(self._wire)), []
        return names

    def _on_input(self, key, msg):
        stamp = nanoseconds(msg.header.stamp)
        k = round(stamp / self.period_ns)
        self.order.arrive(key, k)
        back = key in self.join.lost
        full = self.join.offer(key, stamp, msg)
        if back:
            self.get_logger().warning(f"{self._topics[key]} is back (t = {seconds_of(msg.header.stamp):.3f} s)")
        if full is not None:
            self._note_skipped(k)
            self.on_sample(msg.header.stamp, full)

    def _note_skipped(self, k):
        """Sample k is complete: the inputs missing from the samples skipped since the last one."""
        previous, self._completed = self._completed, k
        if previous is None:
            previous = k - 1
        for key in self.join.names:
            lost = [j for j in range(previous + 1, k) if not self.order.seen(key, j)]
            if lost:
                self.get_logger().warning(f"{self._topics[key]}: no message for {len(lost)} sample(s) from "
                                          f"t = {lost[0] * self.period_ns * 1e-9:.3f} s", throttle_duration_sec=1.0)
                self._wire.append(wire_flag(MISSING, self._topics[key]))
        self.order.forget_below(k)

    def on_sample(self, stamp, msgs: dict):
        raise NotImplementedError

    def publish(self, publisher, msg):
        """Publish now, or once the outputs have their subscribers (order kept)."""
        if not self._held and self._matched(publisher):
            publisher.publish(msg)
            if len(self._released) == len(self.expected):   # inputs joined, outputs matched: running
                drop_qos_event_handlers(self)
            return
        self._held.append((publisher, msg))
        if self._hold_timer is None:
            self._hold_timer = self.create_timer(0.005, self._flush)

    def _matched(self, publisher) -> bool:
        """Start-up gate only: once an output has had its subscribers, it is never held again (a
        subscriber that leaves mid-run, e.g. a recorder stopped first, must not stall the chain)."""
        topic = graph_name(self, publisher.topic_name)
        if topic in self._released:
            return True
        if publisher.get_subscription_count() >= self.expected.get(topic, 1):
            self._released.add(topic)
            return True
        return False

    def _flush(self):
        while self._held and self._matched(self._held[0][0]):
            pub, msg = self._held.pop(0)
            pub.publish(msg)
        if not self._held:
            self.destroy_timer(self._hold_timer)
            self._hold_timer = None
            return
        pub = self._held[0][0]
        self.startup.check(unmatched({graph_name(self, pub.topic_name): pub}, self.expected))


def construct(factory, name):
    """The node ``factory()`` builds, or None after printing why it refuses to start (a bad
    parameter, file or ``IESP_EXECUTOR``: ValueError) and shutting rclpy down; the caller then
    exits with code 2.

    Also turns ``faulthandler`` on for the node's process: a crash in native code (SIGSEGV,
    SIGABRT, ...) writes the Python stack of every thread to stderr (the node's log)."""
    faulthandler.enable()
    try:
        executor_choice()   # a bad IESP_EXECUTOR is refused like a bad parameter
        return factory()
    except ValueError as e:
        print(f"{name}: refusing to start: {e}", file=sys.stderr)
        rclpy.try_shutdown()
        return None


#: a node's teardown (its entities, rclpy, the DDS participant) taking longer than this is taken
#: for a deadlock in the DDS layer: every thread's Python stack goes to the log, and the process
#: exits with code 1 (before the launcher's 5 s SIGINT grace runs out) [s]
TEARDOWN_DEADLINE_S = 4.0
#: of it, the longest a stopping node waits in all for its subscribers to acknowledge its messages
ACK_WAIT_S = 1.0


def teardown(executor, node) -> None:
    """The end of a node's main: shut the executor down, destroy the node and shut rclpy down
    (rmw_shutdown deletes the DDS participant: 8 of the 12 threads it added are gone after it,
    the rest are Fast DDS's process-wide ones), under a deadline.

    A teardown longer than ``TEARDOWN_DEADLINE_S`` is taken for a deadlock in the DDS layer:
    faulthandler's C watchdog (it needs no GIL, which a thread blocked inside an rmw call may
    hold) writes every thread's Python stack to stderr (the node's log) and exits with code 1.
    The deadline is cancelled at the end, so that a caller that goes on (a test, a notebook) is
    not cut short later."""
    faulthandler.dump_traceback_later(TEARDOWN_DEADLINE_S, exit=True)
    executor.shutdown()
    wait_for_acks(node, ACK_WAIT_S)
    restore_qos_event_handlers(node)
    release_guarded(node)
    node.destroy_node()
    rclpy.try_shutdown()
    faulthandler.cancel_dump_traceback_later()


def wait_for_acks(node, budget_s: float) -> bool:
    """Wait, at most ``budget_s`` in all, until every subscriber has acknowledged every message of
    the node's reliable publishers. Fast DDS drops a deleted writer's unacknowledged samples: a
    node stopped right after a publish (the chain's head, stopped first) could deliver its last
    message to one subscriber and not to another, a busy recorder. A subscriber that is gone
    without unmatching (killed) is waited for until the budget runs out. False if it did, or if
    the context is already shut down (then nothing can be delivered any more)."""
    from rclpy.duration import Duration
    if not node.context.ok():
        return False
    end = time.monotonic() + budget_s
    for pub in list(node.publishers):
        left = end - time.monotonic()
        try:
            if left <= 0.0 or not pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))):
                return False
        except RuntimeError:   # rclpy's RCLError: the context went down meanwhile
            return False
    return True


@contextmanager
def stop_signals():
    """Inside: SIGINT and SIGTERM append (signal number, monotonic time) to the yielded list, and
    nothing else (no exception, no thread); the previous handlers are put back on leaving.

    A node's process starts rclpy with ``SignalHandlerOptions.NO`` and stops through these
    instead: rclpy's own handler triggers every executor's SIGINT guard condition from a thread of
    its own, and in the paper campaign that thread once triggered one that the executor, shutting
    down after the same SIGINT, was destroying (SIGSEGV in ``rcl_trigger_guard_condition``: the
    kernel's log names it for both node crashes it holds, an autopilot's in the paper campaign and
    a linear ESC's earlier). Its KeyboardInterrupt could also land inside a message take (a
    RuntimeError out of pybind11, which spin_node had to tell from a real error)."""
    got = []
    old = {s: signal.signal(s, lambda signum, _frame: got.append((signum, time.monotonic())))
           for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield got
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)


def start_node(factory, args, name):
    """The start of a node's main, inside ``stop_signals``: rclpy up with its own signal handling
    off, the node built (``construct``), its executor (``make_executor``) holding it; returns
    (node, executor), or None when the node refuses to start (the caller exits 2)."""
    watch_launcher()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = construct(factory, name)
    if node is None:
        return None
    executor = make_executor()
    executor.add_node(node)
    return node, executor


def spin_node(factory, args=None, name="node") -> int:
    """main() of a node: construct (a bad parameter exits 2 with the reason), spin until SIGINT or
    SIGTERM (``stop_signals``, from before the node exists) or until the context is shut down,
    tear down (``teardown``)."""
    with stop_signals() as stop:
        started = start_node(factory, args, name)
        if started is None:
            return 2
        node, executor = started
        # a standing timer wakes the loop (rclpy's spin_once(timeout_sec) makes a timer per call)
        node.create_timer(STOP_POLL_S, lambda: None)
        code = 0
        try:
            while not stop:
                executor.spin_once()
        except SystemExit as e:
            code = int(e.code or 0)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        finally:
            teardown(executor, node)
    return code


# -- the publisher guard of the command topics (issue 21 item 5; the decisions: iesp_common.guard) --
class _RmwGid(ctypes.Structure):
    _fields_ = [("implementation_identifier", ctypes.c_char_p), ("data", ctypes.c_uint8 * 16)]   # RMW_GID_STORAGE_SIZE


class _RmwMessageInfo(ctypes.Structure):   # rmw/types.h, rmw_message_info_t (Jazzy)
    _fields_ = [("source_timestamp", ctypes.c_int64), ("received_timestamp", ctypes.c_int64),
                ("publication_sequence_number", ctypes.c_uint64), ("reception_sequence_number", ctypes.c_uint64),
                ("publisher_gid", _RmwGid), ("from_intra_process", ctypes.c_bool)]


class _Allocator(ctypes.Structure):        # rcutils_allocator_t
    _fields_ = [(f, ctypes.c_void_p) for f in ("allocate", "deallocate", "reallocate", "zero_allocate", "state")]


class _SerializedMessage(ctypes.Structure):   # rcutils_uint8_array_t = rmw_serialized_message_t
    _fields_ = [("buffer", ctypes.POINTER(ctypes.c_uint8)), ("buffer_length", ctypes.c_size_t),
                ("buffer_capacity", ctypes.c_size_t), ("allocator", _Allocator)]


_RCL_RET_SUBSCRIPTION_TAKE_FAILED = 401
_rcl_lib = None


def _rcl():
    """librcl and librcutils, the very libraries rclpy loaded (found by their sonames)."""
    global _rcl_lib
    if _rcl_lib is None:
        rcl, rcutils = ctypes.CDLL("librcl.so"), ctypes.CDLL("librcutils.so")
        rcutils.rcutils_get_default_allocator.restype = _Allocator
        rcutils.rcutils_uint8_array_init.argtypes = [ctypes.POINTER(_SerializedMessage), ctypes.c_size_t,
                                                     ctypes.POINTER(_Allocator)]
        rcl.rcl_take_serialized_message.argtypes = [ctypes.c_void_p, ctypes.POINTER(_SerializedMessage),
                                                    ctypes.POINTER(_RmwMessageInfo), ctypes.c_void_p]
        _rcl_lib = (rcl, rcutils)
    return _rcl_lib


class GuardedSubscription(Waitable):
    """A subscription whose every message goes through a ``PublisherGuard`` before its callback.

    rclpy's ``MessageInfo`` (Jazzy: source and received timestamps, sequence numbers) does not
    carry the publisher's GID, which rmw's ``rmw_message_info_t`` does: the message is taken here
    with ``rcl_take_serialized_message`` (ctypes, on the subscription's own rcl handle) and
    deserialized with ``rclpy.serialization``, so each message comes with its publisher's GID.
    The subscription is taken out of the node's subscriptions (no executor takes it), and this
    waitable waits on it instead (DirectExecutor and rclpy's executors run waitables)."""

    def __init__(self, node: Node, sub: Subscription, callback, guard):
        super().__init__(sub.callback_group)
        self.node, self.sub, self.callback, self.guard = node, sub, callback, guard
        self.malformed = 0
        self._buffer = _SerializedMessage()
        rcl, rcutils = _rcl()
        allocator = rcutils.rcutils_get_default_allocator()
        if rcutils.rcutils_uint8_array_init(ctypes.byref(self._buffer), 0, ctypes.byref(allocator)) != 0:
            raise RuntimeError("rcutils_uint8_array_init failed")
        self._info = _RmwMessageInfo()
        self._timer = None
        self._logged: set = set()

    def __enter__(self):
        self.sub.handle.__enter__()

    def __exit__(self, t, v, tb):
        self.sub.handle.__exit__(t, v, tb)

    def get_num_entities(self):
        return NumberOfEntities(1, 0, 0, 0, 0)

    def add_to_wait_set(self, wait_set):
        wait_set.add_subscription(self.sub.handle)

    def is_ready(self, wait_set) -> bool:
        return self.sub.handle.pointer in wait_set.get_ready_entities("subscription")

    def take_data(self):
        """(serialized message, publisher GID), or None when nothing was there."""
        rcl, _ = _rcl()
        with self.sub.handle:
            rc = rcl.rcl_take_serialized_message(ctypes.c_void_p(self.sub.handle.pointer), ctypes.byref(self._buffer),
                                                 ctypes.byref(self._info), None)
        if rc == _RCL_RET_SUBSCRIPTION_TAKE_FAILED:
            return None
        if rc != 0:
            raise RuntimeError(f"{self.sub.topic_name}: rcl_take_serialized_message returned {rc}")
        return ctypes.string_at(self._buffer.buffer, self._buffer.buffer_length), bytes(self._info.publisher_gid.data)

    async def execute(self, taken):
        if taken is None:
            return
        data, gid = taken
        try:
            msg = deserialize_message(data, self.sub.msg_type)
        except Exception as e:   # noqa: BLE001 - a message that does not deserialize is dropped, not fatal
            self.malformed += 1
            _malformed(self.sub, e)   # its on_malformed handler (a flag), as DirectExecutor's take does
            return
        self._apply(self.guard.offer(gid, msg, time.monotonic()))

    def _poll(self):
        self._apply(self.guard.poll(time.monotonic()))

    def _apply(self, messages):
        for gid, state in self.guard.state.items():
            if state == "foreign" and gid not in self._logged:
                self._logged.add(gid)
                self.node.get_logger().error(f"SECURITY ALARM: {self.guard.describe(gid)} is not the topic's "
                                             f"publisher ({self.guard.expected[1].rstrip('/')}/{self.guard.expected[0]}): "
                                             f"its messages are refused")
            elif state == "retired" and gid not in self._logged:
                self._logged.add(gid)
                self.node.get_logger().warning(f"{self.guard.describe(gid)}: silent, replaced by a new publisher of "
                                               f"its node (restarted); a later message of it is refused")
        waiting = bool(self.guard.undecided())
        if waiting and self._timer is None:
            self._timer = self.node.create_timer(RETRY_S, self._poll)
        elif not waiting and self._timer is not None:
            self.node.destroy_timer(self._timer)
            self._timer = None
        for m in messages:
            self.callback(m)


def subscription(node: Node, msg_type, topic: str, callback, qos):
    """``node.create_subscription`` for every subscription of the chain: on a command topic
    (``iesp_common.guard.GUARDED_TOPICS``) a guarded one (``GuardedSubscription``: only the
    messages of the topic's publisher, ``iesp_common.graph``, reach ``callback``; a foreign
    publisher raises an alarm that ``take_alarms`` gives), any other a plain one. Returns the
    rclpy Subscription (its publisher count, topic name)."""
    sub = node.create_subscription(msg_type, topic, callback, qos)
    name = graph_name(node, sub.topic_name)
    if name not in GUARDED_TOPICS:
        return sub
    resolved = sub.topic_name

    def lookup():
        return [(bytes(e.endpoint_gid)[:16], (e.node_name, e.node_namespace))
                for e in node.get_publishers_info_by_topic(resolved)]

    guard = PublisherGuard(name, (BY_NAME[name].publisher, node.get_namespace()), lookup)
    node._subscriptions.remove(sub)   # taken by the waitable, not by the executor
    for handler in sub.event_handlers:   # its QoS-event handlers: not waited on any more either
        node.remove_waitable(handler)
        handler.destroy()
    sub.event_handlers = []
    waitable = GuardedSubscription(node, sub, callback, guard)
    node.add_waitable(waitable)
    if not hasattr(node, "_guarded"):
        node._guarded = []
    node._guarded.append(waitable)
    sub.guard = guard
    return sub


def take_alarms(node: Node) -> list:
    """The security alarms (``foreign_publisher:<topic>``) of the node's guarded subscriptions
    raised since the last call: a node puts them in its next diagnostics."""
    return [a for w in getattr(node, "_guarded", ()) for a in w.guard.take_alarms()]


def release_guarded(node: Node) -> None:
    """Give the guarded subscriptions back to the node before it is destroyed (rclpy destroys them)."""
    for w in getattr(node, "_guarded", ()):
        if w in node.waitables:
            node.remove_waitable(w)
        if w._timer is not None:
            node.destroy_timer(w._timer)
            w._timer = None
        node._subscriptions.append(w.sub)
    node._guarded = []
