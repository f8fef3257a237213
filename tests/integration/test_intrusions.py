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

from conftest import HERE, python_cmd
from iesp_common import flags, graph
from iesp_common.launch import DomainLease, Graph, graph_env, parse_node
from iesp_scenario.scenario import load_scenario
from iesp_tools import inprocess, run as run_mod
from test_recording import short_scenario

#: the sources whose guard raises the alarm of each topic: its receivers (the scenario node's
#: own readers report as "run"; the recorder records, it applies nothing)
RECEIVERS = {"/esp/command": {"abs"}, "/abs/actuators": {"plant", "run"},
             "/driver/command": {"plant", "controller", "abs", "run"}}
SOURCE_OF = {"plant": "plant", "controller": "controller", "abs": "abs", "scenario": "run"}


def test_the_receivers_are_the_graphs():
    for topic, sources in RECEIVERS.items():
        assert {SOURCE_OF[n] for n in graph.BY_NAME[topic].subscribers if n != "recorder"} == sources


def graph_run_with_rogue(tmp_path, scen, topic):
    """The graph run of ``scen`` with rogue_node.py forging ``topic``; (scenario, summary record, rogue's log)."""
    sc, run_dir, params_file = run_mod.prepare(str(scen), tmp_path / "runs")
    nodes = run_mod.graph_nodes(sc, params_file)
    nodes.append("cmd(rogue): " + python_cmd(HERE / "rogue_node.py", topic, len(graph.BY_NAME[topic].subscribers)).removeprefix("cmd: "))
    lease = DomainLease()
    g = Graph([parse_node(n) for n in nodes], graph_env(lease.domain_id), tmp_path / "logs")
    try:
        g.start()
        deadline = time.monotonic() + 300.0
        while not g.wait(timeout=0.1):     # until a node exits: the scenario node, at the end
            assert time.monotonic() < deadline, "the run did not end:\n" + "\n".join(
                p.spec.name + ": " + "\n".join(p.lines[-10:]) for p in g.procs)
    finally:
        results = {r.name: r for r in g.stop(first=run_mod.CHAIN_HEAD)}
        lease.release()
    assert results["scenario"].returncode == 0 and results["scenario"].exited_by_itself, results
    return sc, json.loads((run_dir / "summary.json").read_text()), g.output("rogue")


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    scen = short_scenario(tmp_path_factory.mktemp("clean"), 2.0, burst_time=1.0)
    return scen, inprocess.run_scenario(load_scenario(scen), record=False)


@pytest.mark.parametrize("topic", list(RECEIVERS))
def test_a_forged_command_from_a_second_process_is_detected_ignored_and_reported(tmp_path, clean, topic):
    scen, expected = clean
    sc, record, rogue_log = graph_run_with_rogue(tmp_path, scen, topic)
    first = re.search(r"forged first sample (\d+)", rogue_log)
    n = re.search(r"forged (\d+)$", rogue_log, re.M)
    assert first and n and int(n.group(1)) > 100, rogue_log     # it forged through the run
    t_forged = int(first.group(1)) * 1e-9
    T = sc.control_period
    alarms = [r for r in record["flags"] if r["kind"] == flags.SECURITY_ALARM]
    assert {r["source"] for r in alarms} == RECEIVERS[topic], record["flags"]
    for r in alarms:
        assert r["name"] == flags.foreign_publisher(topic), r
        # detected within one control period of the first forged message
        assert t_forged - 1e-9 <= r["first_time"] <= t_forged + T + 1e-9, (r, t_forged)
        print(f"{topic}: {r['source']} alarm at {r['first_time']:.3f} s, first forged message {t_forged:.3f} s, "
              f"{r['count']} periods")
    # ignored: the clean run's metrics to the last bit and its flags (none but the alarms)
    assert record["summary"] == {k: (None if isinstance(v, float) and math.isnan(v) else v)
                                 for k, v in expected.summary.as_dict().items()}
    assert [r for r in record["flags"] if r["kind"] != flags.SECURITY_ALARM] == expected.flags
    assert flags.exit_code(record["flags"]) == flags.EXIT_SECURITY_ALARM == 4
    print("\n" + flags.format_flags(record["flags"]))
