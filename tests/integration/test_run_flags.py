"""The run's flags over DDS (issue 21 item 7): a NaN yaw rate injected between the plant and the
ECUs (a relay node, nan_imu_relay.py) for ten samples reaches the scenario node's summary.json with
the same flags, counts and first times as the same fault injected in-process, and the same metrics
to the last bit."""
from __future__ import annotations

import json
import math

from conftest import HERE, python_cmd, run_until_scenario_ends
from iesp_common import flags
from iesp_scenario.scenario import load_scenario
from iesp_tools import inprocess, run as run_mod
from nan_sensor import nan_yaw_rate_model
from test_recording import short_scenario

NAN_FROM, NAN_N = 400, 10   # samples: t = 2.000 .. 2.045 s


def in_process_with_nan_yaw_rate(sc, monkeypatch):
    monkeypatch.setattr(inprocess, "SensorModel", nan_yaw_rate_model(inprocess.SensorModel, NAN_FROM, NAN_N))
    return inprocess.run_scenario(sc, record=False)


def graph_run_with_relay(tmp_path, scen, *dup):
    """The graph run of ``scen`` with nan_imu_relay.py between the plant and the ECUs; (scenario, summary record)."""
    sc, run_dir, params_file = run_mod.prepare(str(scen), tmp_path / "runs")
    params = run_mod.node_parameters(sc)
    # the plant's IMU goes to the relay only (its start gate: one reader); the relay waits for the IMU's
    # three readers (controller, ABS, recorder) before it relays the first sample
    plant = params["plant"]["ros__parameters"]
    plant["expected_subscribers"] = ["/vehicle/imu=1" if e.startswith("/vehicle/imu=") else e
                                     for e in plant["expected_subscribers"]]
    params_file.write_text(json.dumps(params))   # JSON is YAML
    nodes = [n + " -r vehicle/imu:=vehicle/imu_raw" if n.startswith("iesp_vehicle_sim plant") else n
             for n in run_mod.graph_nodes(sc, params_file)]
    nodes.append(python_cmd(HERE / "nan_imu_relay.py", NAN_FROM, NAN_N, 3, round(sc.control_period * 1e9), *dup))
    results, _ = run_until_scenario_ends(nodes, tmp_path / "logs")
    assert results["scenario"].returncode == 0 and results["scenario"].exited_by_itself, results
    return sc, json.loads((run_dir / "summary.json").read_text())


def test_a_nan_yaw_rate_over_the_wire_is_listed_in_the_graph_summary_as_in_process(tmp_path, monkeypatch):
    scen = short_scenario(tmp_path, 3.0, burst_time=2.5)   # the burst too: its status flags are not listed
    sc, record = graph_run_with_relay(tmp_path, scen)
    expected = in_process_with_nan_yaw_rate(load_scenario(scen), monkeypatch)
    t0 = NAN_FROM * sc.control_period
    names = {(r["source"], r["name"]): r for r in expected.flags}
    for key in (("controller", "yaw_rate_nan"), ("controller", "command_zeroed"), ("abs", "yaw_rate_nan")):
        assert (names[key]["count"], names[key]["first_time"]) == (NAN_N, t0), expected.flags
    assert record["flags"] == expected.flags
    for field, value in expected.summary.as_dict().items():
        graph = record["summary"][field]
        assert graph == value or (graph is None and math.isnan(value)), (field, graph, value)
    assert flags.exit_code(record["flags"]) == 0
    print("\n" + flags.format_flags(record["flags"]))


def test_duplicate_messages_dropped_by_the_ecus_are_listed_with_their_count(tmp_path, monkeypatch):
    """Samples 100..104 of /vehicle/imu sent twice: the controller's and the ABS's joins drop five
    each (reported with the answer to that sample or the next), the run is otherwise unchanged.
    (The NaN yaw rate at sample 400 is this run's end sample: the flags of the last messages are in.)"""
    dup_from, dup_n = 100, 5
    scen = short_scenario(tmp_path, 2.0, burst_time=1.5)
    sc, record = graph_run_with_relay(tmp_path, scen, dup_from, dup_n)
    expected = in_process_with_nan_yaw_rate(load_scenario(scen), monkeypatch)
    dropped = {r["source"]: r for r in record["flags"] if r["kind"] == flags.DROPPED}
    assert set(dropped) == {"controller", "abs"}, record["flags"]
    T = sc.control_period
    for r in dropped.values():
        assert r["name"] == flags.DROPPED_MESSAGES and r["count"] == dup_n, r
        assert r["first_time"] in (dup_from * T, (dup_from + 1) * T), r
    assert [r for r in record["flags"] if r["kind"] != flags.DROPPED] == expected.flags
    assert record["summary"] == {k: (None if isinstance(v, float) and math.isnan(v) else v)
                                 for k, v in expected.summary.as_dict().items()}
    print("\n" + flags.format_flags(record["flags"]))
