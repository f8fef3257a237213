"""Bad messages on the wire (issue 21 item 4): wire_fault_node.py between a sender and its readers
drops, delays, duplicates, reorders and corrupts chosen samples of one topic; every receiver
refuses or flags them as its contract says, no node crashes, and the run's summary counts what
happened (its ``flags``).

Each test is a 2 s graph run of the paper's bend (``test_recording.short_scenario``) with the
plant's ``command_timeout`` at 2 s: every period whose command does not come costs 2 s of wall
time and one fail-safe period. The faults are spaced (tens of samples apart), so each one's
effect is a period of its own; the counts asserted are those of the lockstep protocol, which no
CPU load can change (a period longer than 2 s of wall time, on a machine so loaded that one
message takes 2 s, would add a fail-safe period).
"""
from __future__ import annotations

import json
import math

from conftest import HERE, python_cmd, run_until_scenario_ends
from iesp_common import flags, graph
from iesp_scenario.scenario import load_scenario
from iesp_tools import inprocess, run as run_mod
from test_recording import short_scenario

COMMAND_TIMEOUT = 2.0      # s: the plant's wait for a command that does not come
RUN_LIMIT_S = 300.0        # s: a run that does not end by then failed


def wire_run(tmp_path, topic: str, *faults: str, duration: float = 2.0):
    """The graph run of the bend with wire_fault_node.py on ``topic`` (its sender's output remapped
    to ``<topic>_raw``); (scenario, summary record, {(source, name): count} of its flags, the
    injector's log)."""
    scen = short_scenario(tmp_path, duration, burst_time=duration, name="wire")   # the bend; no burst in it
    sc, run_dir, params_file = run_mod.prepare(str(scen), tmp_path / "runs")
    params = run_mod.node_parameters(sc)
    plant = params["plant"]["ros__parameters"]
    plant["command_timeout"] = COMMAND_TIMEOUT
    sender = graph.BY_NAME[topic].publisher
    if sender == "plant":   # the plant's start gate: its one reader is now the injector
        plant["expected_subscribers"] = [f"{topic}=1" if e.startswith(topic + "=") else e
                                         for e in plant["expected_subscribers"]]
    params_file.write_text(json.dumps(params))   # JSON is YAML
    rel = topic.lstrip("/")
    nodes = [spec + (f" -r {rel}:={rel}_raw" if exe == sender else "")
             for (_, exe, _), spec in zip(run_mod.node_commands(sc, params_file), run_mod.graph_nodes(sc, params_file))]
    assert sum(f"{rel}:={rel}_raw" in n for n in nodes) == 1, nodes
    readers = len(graph.BY_NAME[topic].subscribers)
    injector = python_cmd(HERE / "wire_fault_node.py", topic, readers, round(sc.control_period * 1e9), *faults)
    nodes.append(injector.replace("cmd:", "cmd(wire_fault):", 1))
    by_name, g = run_until_scenario_ends(nodes, tmp_path / "logs", limit=RUN_LIMIT_S)
    results = list(by_name.values())
    logs = {p.spec.name: "\n".join(p.lines) for p in g.procs}
    # nothing crashed: the scenario node ended the run, every other node was stopped cleanly
    by_name = {r.name: r for r in results}
    ended = [r for r in results if r.exited_by_itself]
    assert by_name["scenario"].returncode == 0 and by_name["scenario"].exited_by_itself, \
        (ended, {r.name: logs[r.name][-3000:] for r in ended})
    bad = [r for r in results if r.name != "scenario" and (r.exited_by_itself or r.failed)]
    assert not bad, (bad, {r.name: logs[r.name][-3000:] for r in bad})
    record = json.loads((run_dir / "summary.json").read_text())
    print("\n" + flags.format_flags(record["flags"]))
    return sc, record, {(r["source"], r["name"]): r["count"] for r in record["flags"]}, logs["wire_fault"]


def wire(name: str, topic: str) -> str:
    return flags.wire_flag(name, topic)


DROPPED, REFUSED = flags.DROPPED_MESSAGES, flags.COMMAND_REFUSED
MISSING, DUP, LATE = flags.MISSING, flags.DUPLICATE, flags.LATE


def test_abs_to_plant_and_scenario(tmp_path):
    """/abs/actuators: NaN, inf and -500 N m refused by the plant (each a fail-safe period);
    duplicates and the late copy of a reordered sample dropped by the plant's gate and by the
    scenario node; a dropped and a truncated message missing: a fail-safe period each, and a sample
    missing at the scenario node; the truncated one reaches the guarded readers (their own
    serialized take, iesp_common.guard), which find it malformed: refused by the plant (counted),
    dropped_malformed at the scenario node."""
    t = "/abs/actuators"
    _, record, got, _ = wire_run(tmp_path, t, "nan:100", "inf:120", "out_of_range:140", "duplicate:160:2",
                              "reorder:200", "drop:220", "truncated:240")
    assert got == {("plant", REFUSED): 4, ("plant", "failsafe_hold"): 6, ("plant", DROPPED): 3,
                   ("scenario", wire(DUP, t)): 2, ("scenario", wire(LATE, t)): 1,
                   ("scenario", wire(MISSING, t)): 2, ("scenario", wire(flags.MALFORMED, t)): 1}, record["flags"]


def test_plant_imu_to_controller_and_abs(tmp_path):
    """/vehicle/imu: duplicates dropped by both ECUs' joins; an infinite and a NaN yaw rate are
    invalid inputs at both (the controller's command zeroed); a finite but impossible one (10 rad/s,
    one sample) is not detected: no range check (asserted as it is); a dropped and a truncated sample:
    neither ECU answers it (the plant's fail-safe), both flag the sample missing, the ABS the
    controller's command missing too, the scenario node the ABS's and the controller's answers."""
    t = "/vehicle/imu"
    _, record, got, _ = wire_run(tmp_path, t, "duplicate:100:2", "inf:200", "nan:220", "out_of_range:240",
                              "drop:260", "truncated:280")
    assert got == {("controller", DROPPED): 2, ("abs", DROPPED): 2,
                   ("controller", "yaw_rate_nan"): 2, ("controller", "command_zeroed"): 2, ("abs", "yaw_rate_nan"): 2,
                   ("controller", wire(MISSING, t)): 2, ("abs", wire(MISSING, t)): 2,
                   ("abs", wire(MISSING, "/esp/command")): 2, ("plant", "failsafe_hold"): 2,
                   ("scenario", wire(MISSING, "/abs/actuators")): 2,
                   ("scenario", wire(MISSING, "/esp/diagnostics")): 2}, record["flags"]


def test_controller_to_abs(tmp_path):
    """/esp/command: duplicates and the late copy of a reordered sample dropped by the ABS's join; a
    NaN and an infinite brake request and a 150 % torque cut flagged by the ABS (substituted,
    saturated); the reordered, the dropped and the truncated sample: the ABS answers it without the
    controller's command after esp_command_timeout (the driver's brake alone, issue 21 item 3; so
    no fail-safe at the plant) and flags that command missing (each alone: the controller is not
    lost); the truncated one reaches the ABS's guarded reader (its own serialized take), which
    finds it malformed (dropped_malformed)."""
    t = "/esp/command"
    _, record, got, _ = wire_run(tmp_path, t, "duplicate:100:2", "reorder:150", "nan:200", "inf:210",
                              "out_of_range:220", "drop:260", "truncated:280")
    assert got == {("abs", DROPPED): 3, ("abs", wire(MISSING, t)): 3, ("abs", wire(flags.MALFORMED, t)): 1,
                   ("abs", "brake_delta_0_nan"): 2, ("abs", "engine_torque_cut_saturated"): 1}, record["flags"]


def test_plant_ground_truth_to_driver_and_scenario(tmp_path):
    """/vehicle/ground_truth: duplicates dropped by the driver's join and by the scenario node; a
    dropped and a truncated sample: the driver does not answer it (the plant's fail-safe, and no
    ECU answers it either), the driver flags it missing, the scenario node every sample it lost;
    a NaN x: flagged invalid by the driver and by the scenario node (which does not score it)."""
    t = "/vehicle/ground_truth"
    _, record, got, _ = wire_run(tmp_path, t, "duplicate:100:2", "drop:150", "truncated:200", "nan:250")
    two = {wire(MISSING, x) for x in (t, "/abs/actuators", "/esp/diagnostics", "/driver/command")}
    assert got == {("driver", DROPPED): 2, ("scenario", wire(DUP, t)): 2, ("driver", wire(MISSING, t)): 2,
                   ("plant", "failsafe_hold"): 2,
                   ("controller", wire(MISSING, "/driver/command")): 2, ("abs", wire(MISSING, "/driver/command")): 2,
                   ("abs", wire(MISSING, "/esp/command")): 2, **{("scenario", n): 2 for n in two},
                   ("driver", flags.GROUND_TRUTH_INVALID): 1, ("scenario", flags.GROUND_TRUTH_INVALID): 1}, record["flags"]


def test_a_delay_within_the_timeouts_changes_nothing(tmp_path):
    """/vehicle/imu, 20 samples each 0.3 s late (the plant waits 2 s): nothing flagged, and the run's
    summary is the in-process run's to the last bit."""
    sc, record, got, log = wire_run(tmp_path, "/vehicle/imu", "delay:100:20:0.3")
    assert [f"sample {k}: delay" in log for k in range(99, 121)] == [False] + [True] * 20 + [False], log
    expected = inprocess.run_scenario(load_scenario(sc.source), record=False)
    assert got == {} and expected.flags == []
    assert record["summary"] == {k: (None if isinstance(v, float) and math.isnan(v) else v)
                                 for k, v in expected.summary.as_dict().items()}
