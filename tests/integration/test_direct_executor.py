"""iesp_common.ros.DirectExecutor, the opt-in executor of the graph's nodes (IESP_EXECUTOR=direct): the callbacks
rclpy's own executor would run (subscriptions with and without message info, timers, parameter
services), over real DDS; what it cannot run is refused, not silently dropped."""
import threading
import time

import pytest
import rclpy
from rcl_interfaces.srv import GetParameters
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from conftest import RELIABLE
from iesp_common.launch import DomainLease
from iesp_common.ros import DirectExecutor, drop_qos_event_handlers, restore_qos_event_handlers, spin_node
from iesp_msgs.msg import EspCommand, WheelSpeeds
from test_ecu_nodes import inputs, start_abs


@pytest.fixture
def context():
    with DomainLease() as lease:
        ctx = rclpy.Context()
        rclpy.init(context=ctx, domain_id=lease.domain_id)
        yield ctx
        ctx.try_shutdown()


def spin_until(executor, predicate, timeout=20.0):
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


def test_a_wait_without_work_ends_so_that_a_missed_shutdown_wake_up_cannot_hang_a_node(context):
    node = Node("direct_idle", context=context)
    ex = DirectExecutor(context=context)
    ex.add_node(node)
    ex.spin_once(timeout_sec=0)   # the executor's own wake-up from add_node
    t0 = time.monotonic()
    ex.spin_once()                # nothing to do and no timeout given: still returns
    assert time.monotonic() - t0 < 2.0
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
    graph.env["IESP_EXECUTOR"] = "direct"   # make_executor: DirectExecutor is opt-in
    g, got, plant = start_abs(graph, probe, "iesp_abs abs --ros-args -p control_period:=0.005")
    for k in range(5):
        msgs = inputs(k)
        esp = EspCommand()
        esp.header.stamp = msgs["imu"].header.stamp
        msgs["esp"] = esp
        plant.send(k, msgs, ["esp", "driver", "imu", "wheels", "steering"])
        probe.spin_until(lambda: len(got) > k, f"the answer to sample {k}", graph=g)
    client = probe.node.create_client(GetParameters, "/abs/get_parameters")
    probe.spin_until(client.service_is_ready, "the abs node's parameter service", graph=g)
    future = client.call_async(GetParameters.Request(names=["control_period", "expected_subscribers"]))
    probe.spin_until(future.done, "the parameter answer", graph=g)
    values = future.result().values
    assert values[0].double_value == 0.005
    assert list(values[1].string_array_value) == ["/abs/actuators=1"]
    probe.node.destroy_client(client)


def _raising_node(then_shut_down: bool):
    def factory():
        node = Node("stop_race")

        def take_interrupted():   # what a SIGINT in the middle of a message take looks like
            if then_shut_down:
                threading.Timer(0.1, rclpy.try_shutdown).start()   # rclpy's signal thread, a moment later
            raise RuntimeError("Unable to convert call argument '0' to Python object")
        node.create_timer(0.01, take_interrupted)
        return node
    return factory


def test_spin_node_takes_a_runtime_error_then_shutdown_as_a_clean_stop():
    assert spin_node(_raising_node(then_shut_down=True), name="stop_race") == 0


def test_spin_node_raises_a_runtime_error_when_the_context_stays_up():
    with pytest.raises(RuntimeError, match="Unable to convert"):
        spin_node(_raising_node(then_shut_down=False), name="stop_race")
