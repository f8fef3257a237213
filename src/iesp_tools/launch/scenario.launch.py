"""Run a scenario through the node graph with ROS 2 launch (a full Jazzy install):

    ros2 launch iesp_tools scenario.launch.py scenario:=scenarios/paper_bend100_rr_burst_iesp.yaml
    ros2 launch iesp_tools scenario.launch.py scenario:=FILE controller:=linear out:=runs
    ros2 launch iesp_tools scenario.launch.py scenario:=FILE namespace:=/car1     # one car of several

The same nodes with the same parameters as ``scripts/run_scenario.sh``: ``iesp_tools.run.prepare``
makes the run directory ``OUT/<scenario>-<controller>-<time>-<pid>/`` with its params.yaml, and
``iesp_tools.run.node_commands`` gives the six nodes and the outputs each takes on its command line
(built from the one graph definition, ``iesp_common.graph``). The scenario node ends the run at the
scenario's end (its summary in the run directory); launch then shuts every other node down.
Unlike ``run_scenario.sh`` it does not lease a private DDS domain: set ``ROS_DOMAIN_ID`` yourself
when other graphs run on the same network.
"""
from pathlib import Path

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, LogInfo, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def _graph(context):
    from iesp_tools import run

    controller = LaunchConfiguration("controller").perform(context) or None
    namespace = LaunchConfiguration("namespace").perform(context) or None
    sc, run_dir, params_file = run.prepare(LaunchConfiguration("scenario").perform(context),
                                           Path(LaunchConfiguration("out").perform(context)), controller,
                                           namespace=namespace)
    nodes = [Node(package=pkg, executable=exe, namespace=namespace,
                  parameters=[str(params_file), extra] if extra else [str(params_file)], output="screen")
             for pkg, exe, extra in run.node_commands(sc, params_file)]
    scenario = next(n for n, (pkg, _, _) in zip(nodes, run.node_commands(sc, params_file)) if pkg == "iesp_scenario")
    return [LogInfo(msg=f"scenario {sc.name} ({sc.controller}), files in {run_dir}"), *nodes,
            RegisterEventHandler(OnProcessExit(target_action=scenario, on_exit=[
                EmitEvent(event=Shutdown(reason="the scenario node ended the run"))]))]


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("scenario", description="the scenario YAML to run (scenarios/*.yaml)"),
        DeclareLaunchArgument("controller", default_value="",
                              description="a registered controller (iesp, linear, none, a plug-in's) or "
                                          "package/executable, instead of the file's ('': the file's)"),
        DeclareLaunchArgument("out", default_value="runs", description="directory of the run directories"),
        DeclareLaunchArgument("namespace", default_value="", description="every node under this namespace "
                              "(/car1: several cars in one domain); '': none"),
        OpaqueFunction(function=_graph),
    ])
