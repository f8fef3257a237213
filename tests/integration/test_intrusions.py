"""A rogue publisher on the brake path (issue 21 item 5): a second process on the run's DDS domain
(rogue_node.py) answers every /vehicle/imu sample with a correctly stamped, harmful command on
/esp/command, /abs/actuators or /driver/command. Every receiver of the topic refuses its messages
(only the topic's own publisher, iesp_common.graph, is applied: iesp_common.guard), raises the
security alarm ``foreign_publisher:<topic>`` within one control period of the first forged
message, the summary lists it (exit code 4), and the run's metrics are the clean run's to the last
bit (the in-process run of the same scenario, which the graph run equals)."""
from __future__ import annotations

import json
import math
import re
import time

import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from conftest import HERE, python_cmd, run_until_scenario_ends
from iesp_common import flags, graph
from iesp_common.ros import CHAIN_QOS, DirectExecutor, release_guarded, stamp_of, subscription, take_alarms
from iesp_msgs.msg import EspCommand
from iesp_scenario.scenario import load_scenario
from iesp_tools import inprocess, run as run_mod
from test_recording import short_scenario

#: [periods] the most simulated time from the first forged stamp to its alarm accepted here (the
#: forger's own wall-clock lag behind the chain; measured 0 to 2 periods)
LAG_PERIODS = 10
#: the sources whose guard raises the alarm of each topic: its receivers (the scenario node's
#: own readers report as "scenario"; the recorder records, it applies nothing)
RECEIVERS = {"/esp/command": {"abs"}, "/abs/actuators": {"plant", "scenario"},
             "/driver/command": {"plant", "controller", "abs", "scenario"}}
SOURCE_OF = {"plant": "plant", "controller": "controller", "abs": "abs", "scenario": "scenario"}


def test_the_receivers_are_the_graphs():
    for topic, sources in RECEIVERS.items():
        assert {SOURCE_OF[n] for n in graph.BY_NAME[topic].subscribers if n != "recorder"} == sources


def graph_run_with_rogue(tmp_path, scen, topic, executor="direct"):
    """The graph run of ``scen`` with rogue_node.py forging ``topic``, the nodes spinning with
    ``executor`` (IESP_EXECUTOR); (scenario, summary record, rogue's log)."""
    sc, run_dir, params_file = run_mod.prepare(str(scen), tmp_path / "runs")
    nodes = run_mod.graph_nodes(sc, params_file)
    nodes.append("cmd(rogue): " + python_cmd(HERE / "rogue_node.py", topic, len(graph.BY_NAME[topic].subscribers)).removeprefix("cmd: "))
    results, g = run_until_scenario_ends(nodes, tmp_path / "logs", {"IESP_EXECUTOR": executor})
    assert results["scenario"].returncode == 0 and results["scenario"].exited_by_itself, results
    return sc, json.loads((run_dir / "summary.json").read_text()), g.output("rogue")


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    scen = short_scenario(tmp_path_factory.mktemp("clean"), 6.0, burst_time=1.0)   # the rogue forges after 1 s of wall time
    return scen, inprocess.run_scenario(load_scenario(scen), record=False)


@pytest.mark.parametrize("topic, executor", [(t, "direct") for t in RECEIVERS] + [("/esp/command", "rclpy")])
def test_a_forged_command_from_a_second_process_is_detected_ignored_and_reported(tmp_path, clean, topic, executor):
    """(The guarded subscription is a Waitable: rclpy's executor runs it as DirectExecutor does.)"""
    scen, expected = clean
    sc, record, rogue_log = graph_run_with_rogue(tmp_path, scen, topic, executor)
    first = re.search(r"forged first sample (\d+)", rogue_log)
    n = re.search(r"forged (\d+)$", rogue_log, re.M)
    assert first and n and int(n.group(1)) > 100, rogue_log     # it forged through the run
    t_forged = int(first.group(1)) * 1e-9
    T = sc.control_period
    alarms = [r for r in record["flags"] if r["kind"] == flags.SECURITY_ALARM]
    assert {r["source"] for r in alarms} == RECEIVERS[topic], record["flags"]
    for r in alarms:
        assert r["name"] == flags.foreign_publisher(topic), r
        # detected in the receiver's first output after the first forged message arrived: one
        # period after its stamp when the forger keeps up with the lockstep chain (which runs
        # faster than real time: a forger a few ms of wall time late is some periods late in
        # simulated time, as a fresh-clone CI showed, 2 periods); bounded here at LAG_PERIODS
        assert t_forged - 1e-9 <= r["first_time"] <= t_forged + LAG_PERIODS * T + 1e-9, (r, t_forged)
        print(f"{topic}: {r['source']} alarm at {r['first_time']:.3f} s, first forged message {t_forged:.3f} s, "
              f"{r['count']} periods")
    # ignored: the clean run's metrics to the last bit and its flags (none but the alarms)
    assert record["summary"] == {k: (None if isinstance(v, float) and math.isnan(v) else v)
                                 for k, v in expected.summary.as_dict().items()}
    assert [r for r in record["flags"] if r["kind"] != flags.SECURITY_ALARM] == expected.flags
    assert flags.exit_code(record["flags"]) == flags.EXIT_SECURITY_ALARM == 4
    print("\n" + flags.format_flags(record["flags"]))


# -- the guarded subscription itself, over real DDS in one process -------------------------------
def spin_until(executor, predicate, what, timeout=60.0):
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        executor.spin_once(timeout_sec=0.05)


def command(i: int) -> EspCommand:
    m = EspCommand(brake_torque_request=[float(i), 0.0, 0.0, 0.0])
    m.header.stamp = stamp_of(i * 0.005)
    return m


@pytest.mark.parametrize("executor", ["direct", "rclpy"])
def test_the_guarded_subscription_applies_the_topics_publisher_and_refuses_a_second_one(context, executor):
    receiver = Node("abs", context=context)
    got = []
    sub = subscription(receiver, EspCommand, "esp/command", lambda m: got.append(m.brake_torque_request[0]), CHAIN_QOS)
    assert sub.guard.expected == ("controller", "/") and sub not in list(receiver.subscriptions)
    real, rogue = Node("controller", context=context), Node("rogue", context=context)
    pub_real = real.create_publisher(EspCommand, "esp/command", CHAIN_QOS)
    pub_rogue = rogue.create_publisher(EspCommand, "esp/command", CHAIN_QOS)
    ex = DirectExecutor(context=context) if executor == "direct" else SingleThreadedExecutor(context=context)
    for n in (receiver, real, rogue):
        ex.add_node(n)
    spin_until(ex, lambda: pub_real.get_subscription_count() == 1 and pub_rogue.get_subscription_count() == 1,
               "the receiver to match both writers")
    for i in range(20):
        pub_rogue.publish(command(1000 + i))   # the forged one first, every time
        pub_real.publish(command(i))
    spin_until(ex, lambda: len(got) == 20, "the real publisher's 20 messages")
    spin_until(ex, lambda: sub.guard.refused == 20, "the 20 forged messages refused")
    assert got == [float(i) for i in range(20)]                  # in order, nothing of the rogue's
    assert take_alarms(receiver) == [flags.foreign_publisher("/esp/command")] and take_alarms(receiver) == []
    # the controller restarted: a new publisher of that node, trusted once the old one has left
    real.destroy_node()
    spin_until(ex, lambda: all(e.node_name != "controller" for e in receiver.get_publishers_info_by_topic("/esp/command")),
               "the old controller to leave the graph")
    again = Node("controller", context=context)
    pub_again = again.create_publisher(EspCommand, "esp/command", CHAIN_QOS)
    ex.add_node(again)
    spin_until(ex, lambda: pub_again.get_subscription_count() == 1, "the restarted controller to match")
    pub_again.publish(command(20))
    pub_rogue.publish(command(1020))
    spin_until(ex, lambda: len(got) == 21 and sub.guard.refused == 21, "the restarted controller's message")
    assert got[-1] == 20.0 and take_alarms(receiver) == [flags.foreign_publisher("/esp/command")]
    ex.shutdown()
    release_guarded(receiver)
    for n in (receiver, rogue, again):
        n.destroy_node()


def test_a_sole_publisher_of_another_node_is_held_then_applied_in_order(context):
    """A test probe or an external tool alone on the topic: applied after SOLE_WAIT_S, none lost."""
    receiver = Node("abs", context=context)
    got = []
    sub = subscription(receiver, EspCommand, "esp/command", lambda m: got.append(m.brake_torque_request[0]), CHAIN_QOS)
    probe = Node("probe", context=context)
    pub = probe.create_publisher(EspCommand, "esp/command", CHAIN_QOS)
    ex = DirectExecutor(context=context)
    ex.add_node(receiver)
    ex.add_node(probe)
    spin_until(ex, lambda: pub.get_subscription_count() == 1, "the receiver to match the probe")
    for i in range(5):
        pub.publish(command(i))
    spin_until(ex, lambda: sub.guard.undecided(), "the probe's first message to be held")
    assert got == []
    spin_until(ex, lambda: len(got) == 5, "the held messages after the sole wait")
    assert got == [0.0, 1.0, 2.0, 3.0, 4.0] and sub.guard.refused == 0 and take_alarms(receiver) == []
    ex.shutdown()
    release_guarded(receiver)
    receiver.destroy_node()
    probe.destroy_node()
