"""The running graph is the one iesp_common.graph defines: every topic's publisher, subscribers
and type, read from DDS discovery while a scenario runs through the real nodes. A node that gains
or drops a subscription fails here, not by stalling the lockstep start it is counted in."""
import time

import yaml

from conftest import DISCOVERY_TIMEOUT
from iesp_common import graph as topology
from iesp_tools import run as run_mod
from iesp_scenario.scenario import load_scenario
from test_recording import short_scenario


def endpoints(node, topic):
    """({(node, type)} publishing, {(node, type)} subscribing) of ``topic``, the probe left out."""
    pubs = {(i.node_name, i.topic_type) for i in node.get_publishers_info_by_topic(topic)}
    subs = {(i.node_name, i.topic_type) for i in node.get_subscriptions_info_by_topic(topic)
            if i.node_name != "test_probe"}
    return pubs, subs


def test_the_running_graph_matches_its_definition(graph, probe, tmp_path):
    scen = short_scenario(tmp_path, 3.0, burst_time=1.0)
    sc = load_scenario(scen)
    params_file = tmp_path / "params.yaml"
    params_file.write_text(yaml.safe_dump(run_mod.node_parameters(sc), sort_keys=False))
    g = graph.start(*run_mod.graph_nodes(sc, params_file))
    want = {t.name: ({(t.publisher, t.type)}, {(n, t.type) for n in t.subscribers}) for t in topology.TOPICS}
    got = {}

    def matches():
        got.update({name: endpoints(probe.node, name) for name in want})
        return got == want
    try:
        probe.spin_until(matches, "every topic's endpoints as iesp_common.graph defines them",
                         timeout=DISCOVERY_TIMEOUT, graph=g)
    except AssertionError as e:
        diff = {t: {"defined": want[t], "running": got.get(t)} for t in want if got.get(t) != want[t]}
        raise AssertionError(f"{e}\n" + "\n".join(f"{t}: {d}" for t, d in diff.items())) from None
    # and the run goes to its end with those gates (the scenario node exits by itself)
    deadline = time.monotonic() + 300
    scenario = next(p for p in g.procs if p.spec.name == "scenario")
    while scenario.popen.poll() is None and time.monotonic() < deadline:
        probe.executor.spin_once(timeout_sec=0.05)
    assert scenario.popen.returncode == 0, "\n".join(scenario.lines[-30:])
    g.stop(first=run_mod.CHAIN_HEAD)
