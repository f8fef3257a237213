"""The manoeuvres through the node graph: the steering robot's node drives the same /driver/command
as the in-process robot, so one sine with dwell of the FMVSS 126 series, run through the graph and
scored from its bag, scores exactly as the same scenario in-process (every number, to the last bit)."""
import math

from iesp_tools import maneuver


def test_one_sine_with_dwell_of_the_series_scores_the_same_through_the_graph_and_in_process(tmp_path):
    a_deg = 19.4                                  # the saloon's A (iesp-maneuver fmvss126)
    amp = 5.0 * a_deg                             # judged on all three criteria
    path = maneuver.write(tmp_path, maneuver.swd_scenario("saloon.yaml", "iesp", amp, "right"))
    task = maneuver.task("swd", path, "iesp", "right", "graph", tmp_path, amp, a_deg)
    graph = maneuver.run_case(task)
    inproc = maneuver.run_case({**task, "mode": "inprocess"})
    assert graph["status"] == "ok", graph.get("error")
    assert inproc["status"] == "ok", inproc.get("error")
    for key, value in inproc.items():
        if key != "wall_time":
            assert graph[key] == value, f"{key}: graph {graph[key]!r}, in-process {value!r}"
    # and it is a real run of the manoeuvre: the car yawed both ways and was displaced
    assert inproc["peak_yaw_rate"] > math.radians(10.0) and inproc["displacement"] > 1.0
    assert inproc["judged_displacement"] and 78.0 < inproc["entry_speed_kmh"] < 82.0
