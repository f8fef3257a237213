"""The graph defined once (iesp_common.graph): what is derived from it matches it."""
import re
from pathlib import Path

import pytest

from iesp_common import graph

ROOT = Path(__file__).resolve().parents[2]


def test_the_readme_topic_table_is_the_generated_one():
    readme = (ROOT / "README.md").read_text()
    assert graph.markdown_table() in readme, "README.md's topic table drifted from iesp_common/graph.py: " \
                                             "paste graph.markdown_table() in its place"


def test_start_gates_count_every_subscriber_of_the_graph():
    # the plant waits for controller, ABS and recorder on each sensor topic; for driver, scenario
    # and recorder on ground truth
    assert graph.expected_subscribers("plant", graph.PLANT_GATED_TOPICS) == [
        "/vehicle/imu=3", "/vehicle/wheel_speeds=3", "/vehicle/steering=3", "/vehicle/ground_truth=3"]
    assert graph.expected_subscribers("autopilot") == ["/driver/command=5"]   # ... and the scenario (its flags)
    assert graph.expected_subscribers("controller") == ["/esp/command=2", "/esp/diagnostics=2"]
    assert graph.expected_subscribers("abs", extra=1) == ["/abs/actuators=4"]   # plant, scenario, recorder + 1
    # without a recorder, one fewer everywhere
    present = tuple(n for n in graph.NODES if n != "recorder")
    assert graph.expected_subscribers("abs", present=present) == ["/abs/actuators=2"]


def test_every_topic_is_well_formed_and_the_recorder_records_all():
    assert set(graph.GRAPH_TOPICS) == {t.name for t in graph.TOPICS} and len(graph.TOPICS) == len(graph.GRAPH_TOPICS)
    for t in graph.TOPICS:
        assert re.fullmatch(r"(/[a-z_]+)+", t.name) and re.fullmatch(r"\w+/msg/\w+", t.type), t
        assert t.publisher in graph.NODES and set(t.subscribers) <= set(graph.NODES) and t.publisher not in t.subscribers
        assert "recorder" in t.subscribers and t.qos in (graph.CHAIN, graph.LATCHED)
    assert graph.LATCHED_TOPICS == {"/scenario/trajectory", "/scenario/events"}
    from iesp_tools import bag
    assert bag.GRAPH_TOPICS is graph.GRAPH_TOPICS


def test_the_scenario_node_waits_for_the_readers_its_run_has():
    """The path and the events go out once their readers are matched: the autopilot and the
    recorder read the path, the plant and the recorder the events; the steering robot reads no path."""
    from iesp_scenario.scenario import load_scenario
    from iesp_tools.run import node_parameters
    scenarios = ROOT / "scenarios"

    def gate(name):
        return node_parameters(load_scenario(scenarios / name))["scenario"]["ros__parameters"]["expected_subscribers"]
    assert gate("paper_bend100_rr_burst_iesp.yaml") == ["/scenario/trajectory=2", "/scenario/events=2"]
    assert gate("sine_with_dwell_80kmh_iesp.yaml") == ["/scenario/trajectory=1", "/scenario/events=2"]
    with pytest.raises(KeyError):
        graph.expected_subscribers("scenario", variants=("no_such_driver",))
