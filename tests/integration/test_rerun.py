"""A run repeated node by node from its params.yaml, as the README shows it (issue 20): the same
summary, and a bag with the same messages per topic; bags end at the scenario's end (the plant
publishes no sample after it), so two runs of one scenario hold the same messages."""
from __future__ import annotations

import json

from conftest import run_until_scenario_ends
from iesp_tools import run as run_mod
from iesp_tools.bag import open_bag
from test_recording import PERIOD_NS, short_scenario

#: the README's node-by-node rerun ("Running a scenario"), in the run's directory: every node with
#: the run's params.yaml, the outputs of this rerun on the command line
RERUN = ["iesp_tools recorder --ros-args --params-file {d}/params.yaml -p bag_path:={out}/bag",
         "iesp_scenario scenario --ros-args --params-file {d}/params.yaml -p summary_file:={out}/summary.json",
         "iesp_vehicle_sim plant --ros-args --params-file {d}/params.yaml",
         "iesp_autopilot autopilot --ros-args --params-file {d}/params.yaml",
         "iesp_controller controller --ros-args --params-file {d}/params.yaml",
         "iesp_abs abs --ros-args --params-file {d}/params.yaml"]


def by_hand(run_dir, out, log_dir, timeout=300.0) -> dict:
    """The six nodes started one by one from ``run_dir``'s params.yaml until the scenario node ends
    the run; the graph's results by node name."""
    results, _ = run_until_scenario_ends([c.format(d=run_dir, out=out) for c in RERUN], log_dir, limit=timeout,
                                         what="the rerun")
    return results


def test_a_run_repeated_node_by_node_from_its_params_file_and_bags_that_end_at_the_scenarios_end(tmp_path):
    scen = short_scenario(tmp_path, 2.0, burst_time=1.0)
    runs = []
    for _ in range(2):
        code, run_dir, rec = run_mod.run(str(scen), tmp_path / "runs", timeout=300, quiet=True)
        assert code == 0, (run_dir / "logs").iterdir()
        runs.append(run_dir)
    first = open_bag(runs[0] / "bag")
    # the bag ends at the scenario's end: the last ground truth is the end sample (2 s), and two
    # runs of the scenario hold the same messages on every topic
    truth = [m.log_time for m in first.messages(["/vehicle/ground_truth"])]
    assert truth[-1] == round(2.0 * 1e9 / PERIOD_NS) * PERIOD_NS, truth[-3:]
    assert first.counts == open_bag(runs[1] / "bag").counts
    assert first.counts["/vehicle/ground_truth"] == 401 and first.counts["/abs/actuators"] == 401, first.counts
    # params.yaml names no output of the run: the same file starts it again, node by node
    params = (runs[0] / "params.yaml").read_text()
    assert "bag_path" not in params and "summary_file" not in params
    out = tmp_path / "rerun"
    results = by_hand(runs[0], out, tmp_path / "rerun-logs")
    assert results["scenario"].returncode == 0 and results["scenario"].exited_by_itself
    assert all(not r.failed for r in results.values()), results
    assert json.loads((out / "summary.json").read_text()) == json.loads((runs[0] / "summary.json").read_text())
    assert open_bag(out / "bag").counts == first.counts
