"""The launch file of full Jazzy installs (``ros2 launch iesp_tools scenario.launch.py``): its
nodes are the graph's, with the parameters ``scripts/run_scenario.sh`` gives them. ROS 2 launch
(``launch``, ``launch_ros``) is not on PyPI: where it does not import, the test is skipped."""
import importlib.util
from pathlib import Path

import pytest

# launch_ros first: src/iesp_tools/launch/ (this file's directory, on the unit tests' path) would
# pass for a "launch" namespace package where ROS 2 launch is missing
launch_ros = pytest.importorskip("launch_ros", reason="ROS 2 launch (launch, launch_ros) is not on PyPI (no wheels): "
                                                      "the launch file is tested on a full Jazzy install only")

ROOT = Path(__file__).resolve().parents[2]
LAUNCH_FILE = ROOT / "src" / "iesp_tools" / "launch" / "scenario.launch.py"
SCENARIO = ROOT / "scenarios" / "paper_bend100_rr_burst_iesp.yaml"


def test_the_launch_file_starts_the_graphs_nodes_with_the_run_scripts_parameters(tmp_path):
    from launch import LaunchContext
    from launch.actions import OpaqueFunction
    from launch_ros.actions import Node

    from iesp_common import graph
    from iesp_scenario.scenario import load_scenario
    from iesp_tools import run

    spec = importlib.util.spec_from_file_location("scenario_launch", LAUNCH_FILE)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    ld = mod.generate_launch_description()
    assert {a.name for a in ld.get_launch_arguments()} == {"scenario", "controller", "out", "namespace"}
    ctx = LaunchContext()
    ctx.launch_configurations.update(scenario=str(SCENARIO), controller="linear", out=str(tmp_path), namespace="/car1")
    actions = [a for e in ld.entities if isinstance(e, OpaqueFunction) for a in e.execute(ctx)]
    nodes = [a for a in actions if isinstance(a, Node)]
    run_dir = next(tmp_path.iterdir())
    sc = load_scenario(SCENARIO)
    sc.controller = "linear"
    want = run.node_commands(sc, run_dir / "params.yaml")
    assert [(n.node_package, n.node_executable) for n in nodes] == [(p, e) for p, e, _ in want]
    assert len(nodes) == len(graph.NODES)
    # the params.yaml the run scripts write, with the controller given
    assert (run_dir / "params.yaml").read_text() == __import__("yaml").safe_dump(
        run.node_parameters(sc, namespace="/car1"), sort_keys=False)
