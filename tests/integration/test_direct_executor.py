"""iesp_common.ros.DirectExecutor, the default executor of the graph's nodes (IESP_EXECUTOR=rclpy for rclpy's): the callbacks
rclpy's own executor would run (subscriptions with and without message info, timers, parameter
services), over real DDS; what it cannot run is refused, not silently dropped."""
import os
import signal
import subprocess
import sys
import threading
import time

import pytest
from rcl_interfaces.srv import DescribeParameters, GetParameters, SetParameters
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter

from conftest import RELIABLE
from iesp_common.launch import DomainLease
from iesp_common.ros import (DirectExecutor, drop_qos_event_handlers, executor_choice, make_executor,
                             restore_qos_event_handlers, spin_node, wait_for_acks)
from iesp_msgs.msg import EspCommand, WheelSpeeds
from test_ecu_nodes import inputs, start_abs


def spin_until(executor, predicate, timeout=60.0):
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, "timed out"
        executor.spin_once(timeout_sec=0.05)


def test_subscriptions_timers_and_qos_handlers(context):
    node = Node("direct_under_test", context=context)
    sender = Node("direct_sender", context=context)
    got, with_info, ticks = [], [], []
    node.create_subscription(WheelSpeeds, "/t/a", got.append, RELIABLE)
    node.create_subscription(WheelSpeeds, "/t/a", lambda m, info: with_info.append(info), RELIABLE)
    node.create_timer(0.01, lambda: ticks.append(time.monotonic()))
    pub = sender.create_publisher(WheelSpeeds, "/t/a", RELIABLE)
    ex = DirectExecutor(context=context)
    ex.add_node(node)
    ex.add_node(sender)
    spin_until(ex, lambda: pub.get_subscription_count() == 2)
    handlers = len(list(node.waitables))
    assert handlers == 2 * (2 + len(list(node.publishers)))   # two default QoS-event handlers each
    for i in range(50):
        pub.publish(WheelSpeeds(omega=[float(i)] * 4))
        if i == 10:
            drop_qos_event_handlers(node)   # mid-stream: nothing lost, nothing run twice
            assert not list(node.waitables)
    spin_until(ex, lambda: len(got) == 50 and len(with_info) == 50 and len(ticks) >= 5)
    assert [m.omega[0] for m in got] == [float(i) for i in range(50)]
    assert all(isinstance(info, dict) and "source_timestamp" in info for info in with_info)   # MessageInfo
    restore_qos_event_handlers(node)
    assert len(list(node.waitables)) == handlers
    ex.shutdown()
    node.destroy_node()   # rclpy's destroy finds the handlers it expects
    sender.destroy_node()


def test_a_message_that_cannot_be_taken_is_dropped_and_reported_not_the_nodes_end(context, monkeypatch):
    """A take that raises (rclpy's "failed to deserialize" on a message of a wrong length, which
    the Fast DDS of the wheels discards before the take, but another rmw may not): that message is
    dropped and the subscription's ``on_malformed`` handler told; the next message is taken."""
    from iesp_common import ros
    node = Node("direct_malformed", context=context)
    sender = Node("direct_malformed_sender", context=context)
    got, malformed = [], []
    sub = node.create_subscription(WheelSpeeds, "/t/m", got.append, RELIABLE)
    ros.on_malformed(sub, malformed.append)
    unhandled = node.create_subscription(WheelSpeeds, "/t/m", lambda m: None, RELIABLE)   # logged only
    pub = sender.create_publisher(WheelSpeeds, "/t/m", RELIABLE)
    real, spoiled = ros._take, {sub: [1], unhandled: [1]}   # each subscription's first take raises

    def take(subscription):
        taken = real(subscription)
        if taken is not None and spoiled.get(subscription) and spoiled[subscription].pop():
            raise ros._rclpy.RMWError("failed to deserialize ROS message")   # that message is gone
        return taken
    monkeypatch.setattr(ros, "_take", take)
    ex = DirectExecutor(context=context)
    ex.add_node(node)
    ex.add_node(sender)
    spin_until(ex, lambda: pub.get_subscription_count() == 2)
    for i in range(3):
        pub.publish(WheelSpeeds(omega=[float(i)] * 4))
    spin_until(ex, lambda: len(got) == 2)
    assert [m.omega[0] for m in got] == [1.0, 2.0] and len(malformed) == 1
    assert "failed to deserialize" in str(malformed[0])
    ex.shutdown()
    node.destroy_node()
    sender.destroy_node()


def test_a_wait_without_work_ends_so_that_a_missed_shutdown_wake_up_cannot_hang_a_node(context):
    node = Node("direct_idle", context=context)
    ex = DirectExecutor(context=context)
    ex.add_node(node)
    ex.spin_once(timeout_sec=0)   # the executor's own wake-up from add_node
    # nothing to do and no timeout given: still returns (after its MAX_WAIT_NS cap). The 60 s only
    # tells a return from a hang; how soon it returns is a matter of the machine's load.
    waiter = threading.Thread(target=ex.spin_once, daemon=True)
    waiter.start()
    waiter.join(timeout=60)
    assert not waiter.is_alive(), "spin_once with nothing to do did not return"
    context.try_shutdown()        # a shutdown whose wake-up nobody sees ...
    with pytest.raises(ExternalShutdownException):
        for _ in range(20):       # ... is seen at the next wait's end
            ex.spin_once()
    ex.shutdown()
    node.destroy_node()


def test_a_node_with_a_service_client_is_refused(context):
    node = Node("direct_client", context=context)
    node.create_client(GetParameters, "/nobody/get_parameters")
    ex = DirectExecutor(context=context)
    ex.add_node(node)
    with pytest.raises(ValueError, match="service clients"):
        ex.spin_once(timeout_sec=0.01)
    ex.shutdown()
    node.destroy_node()


def test_running_ecu_node_answers_parameter_requests(graph, probe):
    """An ECU spun by DirectExecutor still serves its parameters (what ``ros2 param get`` asks),
    also after the chain has started and the node has dropped its QoS-event handlers."""
    graph.env["IESP_EXECUTOR"] = "direct"   # make_executor's default, said explicitly
    g, got, plant = start_abs(graph, probe, "iesp_abs abs --ros-args -p control_period:=0.005")
    for k in range(5):
        msgs = inputs(k)
        esp = EspCommand()
        esp.header.stamp = msgs["imu"].header.stamp
        msgs["esp"] = esp
        plant.send(k, msgs, ["esp", "driver", "imu", "wheels", "steering"])
        probe.spin_until(lambda: len(got) > k, f"the answer to sample {k}", graph=g)  # noqa: B023 - called here
    client = probe.node.create_client(GetParameters, "/abs/get_parameters")
    probe.spin_until(client.service_is_ready, "the abs node's parameter service", graph=g)
    future = client.call_async(GetParameters.Request(names=["control_period", "expected_subscribers"]))
    probe.spin_until(future.done, "the parameter answer", graph=g)
    values = future.result().values
    assert values[0].double_value == 0.005
    assert list(values[1].string_array_value) == ["/abs/actuators=1"]
    probe.node.destroy_client(client)
    # what `ros2 param describe /abs control_period` shows (the range and unit of the node's one
    # validation definition), and `ros2 param set`: refused by ROS, every parameter being read once
    describe = probe.node.create_client(DescribeParameters, "/abs/describe_parameters")
    setter = probe.node.create_client(SetParameters, "/abs/set_parameters")
    probe.spin_until(lambda: describe.service_is_ready() and setter.service_is_ready(), "the parameter services",
                     graph=g)
    future = describe.call_async(DescribeParameters.Request(names=["control_period"]))
    probe.spin_until(future.done, "the parameter description", graph=g)
    d = future.result().descriptors[0]
    assert d.read_only and d.description.endswith("[s]"), d
    assert [(r.from_value, r.to_value) for r in d.floating_point_range] == [(1e-4, 0.1)], d
    future = setter.call_async(SetParameters.Request(parameters=[
        Parameter("control_period", value=0.5).to_parameter_msg()]))
    probe.spin_until(future.done, "the answer to a parameter set", graph=g)
    r = future.result().results[0]
    assert not r.successful and "read-only" in r.reason, r


def _raising_node():
    node = Node("callback_error")

    def fail():
        raise RuntimeError("a callback's own error")
    node.create_timer(0.01, fail)
    return node


def test_spin_node_raises_a_callbacks_error_and_puts_the_signal_handlers_back():
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    with pytest.raises(RuntimeError, match="a callback's own error"):
        spin_node(_raising_node, name="callback_error")
    assert {s: signal.getsignal(s) for s in before} == before


def _wait_for_line(p, text, timeout=30):
    deadline = time.monotonic() + timeout
    while text not in "\n".join(p.lines) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert text in "\n".join(p.lines), "\n".join(p.lines)


@pytest.mark.parametrize("executor", ["direct", "rclpy"])
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_an_idle_node_stops_cleanly_on_sigint_and_sigterm(graph, executor, sig):
    """The ABS waits for its inputs (nothing arrives): the signal alone must end it with exit 0,
    with either executor (spin_node's standing wake-up timer; no rclpy signal thread)."""
    graph.env["IESP_EXECUTOR"] = executor
    g = graph.start("iesp_abs abs")
    p = g.procs[0]
    _wait_for_line(p, "ABS")   # its start-up line: spinning
    os.killpg(p.popen.pid, sig)
    assert p.popen.wait(timeout=60) == 0, "\n".join(p.lines)   # a hang guard, not a speed check


@pytest.mark.parametrize("executor", ["direct", "rclpy"])
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_replay_stops_cleanly_on_sigint_and_sigterm(graph, executor, sig, tmp_path):
    """A replay paced at 1/1000 of real time (it waits between its samples): the signal alone ends
    it with exit 0 and says so, with either executor (the nodes' stop_signals, as for the others)."""
    from iesp_tools.bag import BagWriter, typestore
    ts = typestore()
    T = ts.types
    w = BagWriter(tmp_path / "b", {"/clock": "rosgraph_msgs/msg/Clock"})
    for k in range(10):
        t = T["builtin_interfaces/msg/Time"](sec=k, nanosec=0)
        w.write("/clock", ts.serialize_cdr(T["rosgraph_msgs/msg/Clock"](clock=t), "rosgraph_msgs/msg/Clock"))
    w.close()
    graph.env["IESP_EXECUTOR"] = executor
    g = graph.start(f"iesp_tools replay --ros-args -p bag_path:={tmp_path / 'b'} -p rate:=0.001")
    p = g.procs[0]
    _wait_for_line(p, "10 samples")      # its start-up line: playing, waiting for the second sample
    time.sleep(0.2)
    os.killpg(p.popen.pid, sig)
    assert p.popen.wait(timeout=60) == 0, "\n".join(p.lines)   # a hang guard, not a speed check
    _wait_for_line(p, "replay stopped by a signal", timeout=60)


def test_iesp_executor_picks_the_executor_and_refuses_other_values(monkeypatch, context):
    assert executor_choice({}) == "direct" and executor_choice({"IESP_EXECUTOR": ""}) == "direct"
    assert executor_choice({"IESP_EXECUTOR": "rclpy"}) == "rclpy"
    with pytest.raises(ValueError, match=r"IESP_EXECUTOR='Direct': expected one of direct, rclpy"):
        executor_choice({"IESP_EXECUTOR": "Direct"})
    monkeypatch.setenv("IESP_EXECUTOR", "rclpy")
    assert type(make_executor(context)).__name__ == "SingleThreadedExecutor"
    monkeypatch.delenv("IESP_EXECUTOR")
    assert isinstance(make_executor(context), DirectExecutor)


_TEARDOWN_SCRIPT = """
import sys, time, rclpy
from rclpy.node import Node
from iesp_common.ros import TEARDOWN_DEADLINE_S, spin_node

class StuckAtDestroy(Node):   # what a deadlock inside rmw's teardown looks like from here
    def destroy_node(self):
        if sys.argv[1] == "stuck":
            time.sleep(60)
        return super().destroy_node()

def factory():
    node = StuckAtDestroy("teardown_" + sys.argv[1])
    node.create_timer(0.05, rclpy.try_shutdown)
    return node

code = spin_node(factory, name="teardown")
time.sleep(TEARDOWN_DEADLINE_S + 1.0)   # the caller goes on: the deadline must not fire now
print("returned", code, flush=True)
"""


@pytest.mark.parametrize("case", ["stuck", "clean"])
def test_a_teardown_past_its_deadline_dumps_the_stacks_and_exits_1(case, tmp_path):
    """A node stuck in its teardown (a DDS deadlock) exits with code 1 after TEARDOWN_DEADLINE_S,
    every thread's stack in its stderr; a clean teardown is not cut short afterwards."""
    with DomainLease() as lease:
        env = {**os.environ, "ROS_DOMAIN_ID": str(lease.domain_id)}
        r = subprocess.run([sys.executable, "-c", _TEARDOWN_SCRIPT, case], env=env, capture_output=True,
                           text=True, timeout=120)
    if case == "stuck":
        assert r.returncode == 1, (r.returncode, r.stdout, r.stderr)
        assert "Timeout (0:00:04)!" in r.stderr and "in destroy_node" in r.stderr and "in teardown" in r.stderr
        assert "returned" not in r.stdout   # cut short by the deadline, not after its 60 s sleep
    else:
        assert r.returncode == 0 and "returned 0" in r.stdout, (r.stdout, r.stderr)


def test_a_stopping_node_waits_for_its_subscribers_to_acknowledge(graph, probe):
    """teardown's wait_for_acks: with the subscriber's process frozen (SIGSTOP: its DDS threads
    cannot acknowledge) the wait ends at its budget and says so; once it runs again the message
    is acknowledged. Without the wait, a node stopped right after a publish can lose its last
    message to one subscriber (the recorder) that another (a probe) got."""
    g = graph.start("iesp_abs abs")
    pub = probe.node.create_publisher(WheelSpeeds, "/vehicle/wheel_speeds", RELIABLE)
    probe.wait_matched(pub)
    assert wait_for_acks(probe.node, 10.0)           # nothing unacknowledged yet
    pid = g.procs[0].popen.pid
    os.killpg(pid, signal.SIGSTOP)
    try:
        pub.publish(WheelSpeeds(omega=[1.0] * 4))
        assert not wait_for_acks(probe.node, 0.5)    # the frozen subscriber cannot have acknowledged
    finally:
        os.killpg(pid, signal.SIGCONT)
    assert wait_for_acks(probe.node, 60.0)           # and once it runs, it does
