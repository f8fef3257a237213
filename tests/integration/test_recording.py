"""Recording, replay and inspection over DDS: the recorder in a scenario run (run_scenario.sh's code
path), its bag read with rosbags' AnyReader and with mcap's reader, the counts against an
independent subscriber, SIGKILL and SIGINT of a recorder mid-run, a recorded run replayed into a
controller node, and iesp-bag on the result."""
import json
import math
import os
import signal
import struct
import subprocess
import time
from functools import partial
from pathlib import Path

import pytest
import yaml

from conftest import HERE
from iesp_tools import run as run_mod
from iesp_tools.bag import GRAPH_TOPICS, LATCHED_TOPICS, analyse, open_bag, read_rosbags, summary_record
from iesp_scenario.scenario import load_scenario

ROOT = HERE.parents[1]
PAPER = ROOT / "scenarios" / "paper_bend100_rr_burst_iesp.yaml"
PLANT_TOPICS = ("/clock", "/vehicle/imu", "/vehicle/wheel_speeds", "/vehicle/steering", "/vehicle/ground_truth",
                "/vehicle/status")
ECU_TOPICS = ("/driver/command", "/esp/command", "/esp/diagnostics", "/abs/actuators")
PERIOD_NS = 5_000_000


def short_scenario(dir_: Path, duration: float, burst_time: float | None = None, name="short") -> Path:
    """The paper's example (IESP on) cut to ``duration`` s (burst optionally moved)."""
    data = yaml.safe_load(PAPER.read_text())
    data["name"] = name
    data["end"] = {"duration": duration}
    data["car"]["params_file"] = str((PAPER.parent / data["car"]["params_file"]).resolve()) \
        if (PAPER.parent / data["car"]["params_file"]).exists() else data["car"]["params_file"]
    if burst_time is not None:
        data["burst"]["time"] = burst_time
    data["pedals"]["speed_holder"]["until"] = min(data["pedals"]["speed_holder"]["until"], duration)
    path = dir_ / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def stamps(msgs):
    return [struct.unpack_from("<iI", m, 4) for m in msgs]


def ns(raw):
    sec, nsec = struct.unpack_from("<iI", raw, 4)
    return sec * 1_000_000_000 + nsec


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """The paper's example to 7 s (burst at 6 s) through run_scenario.sh's code path, recorder included."""
    d = tmp_path_factory.mktemp("recorded")
    scen = short_scenario(d, 7.0, name="paper_to_7s")
    code, run_dir, record = run_mod.run(str(scen), d / "runs", timeout=300, quiet=True)
    logs = "\n".join(p.read_text()[-2000:] for p in sorted((run_dir / "logs").glob("*.log")))
    assert code == 0, f"run failed (code {code}):\n{logs}"
    return run_dir, record, load_scenario(scen)


def by_topic(items):
    out = {}
    for topic, raw in items:
        out.setdefault(topic, []).append(bytes(raw))
    return out


def test_a_run_is_recorded_complete_and_both_readers_agree(recorded):
    run_dir, record, sc = recorded
    bagdir = run_dir / "bag"
    assert record["bag"] == str(bagdir)
    meta = yaml.safe_load((bagdir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["storage_identifier"] == "mcap" and meta["version"] == 9
    meta_counts = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    assert set(meta_counts) == set(GRAPH_TOPICS)

    # rosbags' AnyReader
    any_msgs = by_topic((t, raw) for t, _, _, raw in read_rosbags(bagdir))
    # mcap's own reader, straight on the file (not through bag.py)
    from mcap.reader import make_reader
    with open(bagdir / meta["relative_file_paths"][0], "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        for sch in summary.schemas.values():
            assert sch.encoding == "ros2msg" and sch.data, sch.name   # definitions embedded
        assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
        assert {ci.compression for ci in summary.chunk_indexes} == {"zstd"}
        mcap_msgs = by_topic((ch.topic, m.data) for _, ch, m in reader.iter_messages(log_time_order=False))
    assert any_msgs == mcap_msgs   # same bytes, same order per topic
    counts = {t: len(v) for t, v in mcap_msgs.items()}
    assert counts == {t: n for t, n in meta_counts.items() if n} and all(meta_counts.values())

    # the counts published, from the lockstep protocol: the plant published samples 0..K (each
    # topic once per sample); each ECU answered 0..J, J = K - 1 or K (sample K + 1 needs answer K)
    K = max(ns(r) for r in mcap_msgs["/vehicle/status"]) // PERIOD_NS
    for t in PLANT_TOPICS:
        assert [ns(r) for r in mcap_msgs[t]] == [k * PERIOD_NS for k in range(K + 1)], t
    for t in ECU_TOPICS:
        J = len(mcap_msgs[t]) - 1
        assert J in (K - 1, K) and [ns(r) for r in mcap_msgs[t]] == [k * PERIOD_NS for k in range(J + 1)], t
    assert counts["/scenario/trajectory"] == counts["/scenario/events"] == 1
    assert K >= sc.n_periods   # the run went to the scenario's end
    print(f"\ncounts: plant topics {K + 1} each, ECU topics {[counts[t] for t in ECU_TOPICS]}, "
          f"bag {os.path.getsize(bagdir / meta['relative_file_paths'][0])} bytes, {len(summary.chunk_indexes)} chunks")

    # metrics from the bag's ground truth == the live summary, to the last bit
    assert summary_record(analyse(open_bag(bagdir)))["summary"] == record["summary"]


def _bump(params: dict, n: int):
    """+n on every expected_subscribers count of the run's parameters."""
    for node in params.values():
        rp = node.get("ros__parameters", {})
        if "expected_subscribers" in rp:
            rp["expected_subscribers"] = [f"{t}={int(c) + n}" for t, c in (i.split("=") for i in rp["expected_subscribers"])]


def _probe_counter(probe):
    from rclpy.qos import QoSDurabilityPolicy, QoSHistoryPolicy, QoSProfile, QoSReliabilityPolicy

    from iesp_tools.recorder_node import message_class
    chain = QoSProfile(history=QoSHistoryPolicy.KEEP_ALL, reliability=QoSReliabilityPolicy.RELIABLE,
                       durability=QoSDurabilityPolicy.VOLATILE)
    latched = QoSProfile(history=QoSHistoryPolicy.KEEP_LAST, depth=10, reliability=QoSReliabilityPolicy.RELIABLE,
                         durability=QoSDurabilityPolicy.TRANSIENT_LOCAL)
    seen = {t: [] for t in GRAPH_TOPICS}

    def on(topic, raw):
        seen[topic].append(ns(raw))
    for t, typ in GRAPH_TOPICS.items():
        probe.node.create_subscription(message_class(typ), t, partial(on, t), latched if t in LATCHED_TOPICS else chain,
                                       raw=True)
    return seen


def throttled(predicate, period):
    """predicate, evaluated at most once per ``period`` s of wall time (False in between): for a
    costly check inside a spin loop. Only the cost depends on the period, never the outcome."""
    last = {"t": -math.inf}

    def check():
        now = time.monotonic()
        if now - last["t"] < period:
            return False
        last["t"] = now
        return predicate()
    return check


def test_recorder_loses_nothing_and_survives_sigkill_and_sigint(graph, probe, tmp_path):
    """One run, four witnesses: the run's recorder (stopped at the end), an independent subscriber
    (the test's probe), a recorder killed with SIGKILL mid-run and one stopped with SIGINT mid-run."""
    scen = short_scenario(tmp_path, 3.0, burst_time=1.0)
    sc = load_scenario(scen)
    params = run_mod.node_parameters(sc)
    # the plant's start gate waits for the probe and both extra recorders; the ECUs' output gate for
    # the probe only: LockstepEcu holds an output whenever it has fewer matched subscribers than
    # expected, so a subscriber that leaves mid-run (the killed recorders) would stall the chain
    _bump(params, 1)
    params["plant"]["ros__parameters"]["expected_subscribers"] = [
        f"{t}={int(c) + 2}" for t, c in (i.split("=") for i in params["plant"]["ros__parameters"]["expected_subscribers"])]
    for name in ("recorder_kill", "recorder_int"):
        # plant topics only: a subscriber of an ECU output would count in the ECUs' gates
        params[name] = {"ros__parameters": {"bag_path": str(tmp_path / name), "scenario_file": str(scen),
                                            "topics": list(PLANT_TOPICS) + sorted(LATCHED_TOPICS)}}
    params_file = tmp_path / "params.yaml"
    params_file.write_text(yaml.safe_dump(params, sort_keys=False))
    seen = _probe_counter(probe)
    nodes = run_mod.graph_nodes(sc, params_file) + [
        f"iesp_tools recorder --ros-args --params-file {params_file} -r __node:={n}" for n in ("recorder_kill", "recorder_int")]
    g = graph.start(*nodes)
    procs = {p.spec.name: p for p in g.procs}
    # mid-run, once each extra recorder holds ground truth past t = 1.5 s (after the burst) in its
    # file on disk, kill one recorder and interrupt the other: what is on disk then must survive
    from iesp_tools.bag import BagError
    on_disk = {}

    def written_past(t_ns):
        for name in ("recorder_kill", "recorder_int"):
            try:
                gt = [m.log_time for m in open_bag(tmp_path / name, partial=True).messages(["/vehicle/ground_truth"])]
            except (BagError, FileNotFoundError):   # not created yet, or no magic yet
                gt = []
            on_disk[name] = gt[-1] if gt else -1
        return all(v >= t_ns for v in on_disk.values())
    probe.spin_until(throttled(lambda: written_past(1_500_000_000), 0.2),
                     "both extra recorders' files holding ground truth at t = 1.5 s", timeout=300, graph=g)
    kill_t = seen["/vehicle/ground_truth"][-1]
    os.killpg(procs["recorder.1"].popen.pid, signal.SIGKILL)
    os.killpg(procs["recorder.2"].popen.pid, signal.SIGINT)
    assert procs["recorder.2"].popen.wait(timeout=60) == 0
    # the run goes on to the scenario's end: a recorder is never in the chain
    deadline = time.monotonic() + 120
    while procs["scenario"].popen.poll() is None and time.monotonic() < deadline:
        probe.executor.spin_once(timeout_sec=0.02)
    assert procs["scenario"].popen.returncode == 0
    results = g.stop(first=run_mod.CHAIN_HEAD)
    assert not [r for r in results if r.name not in ("recorder.1",) and r.failed], results

    # 1. the run's recorder holds exactly what the independent subscriber got: nothing lost. The
    # probe may still have messages queued: spin until it has at least what the bag holds (the
    # timeout only guards against a hang; a message the probe never gets shows in the diff)
    bag = open_bag(tmp_path / "bag")
    got = {t: [m.log_time for m in bag.messages([t])] for t in GRAPH_TOPICS}
    try:
        probe.spin_until(lambda: all(len(seen[t]) >= len(got[t]) for t in GRAPH_TOPICS),
                         "the probe to have received what the recorder recorded", timeout=60)
    except AssertionError:
        pass   # reported below, topic by topic
    diff = {t: (len(got[t]), len(seen[t]), sorted(set(seen[t]) ^ set(got[t]))[:5]) for t in GRAPH_TOPICS if got[t] != seen[t]}
    assert not diff, diff
    assert all(len(seen[t]) >= sc.n_periods + 1 for t in PLANT_TOPICS)
    print(f"\nrecorder vs probe: {', '.join(f'{t} {len(v)}' for t, v in got.items())}")

    # 2. SIGKILL: no metadata.yaml, no MCAP summary; refused unless partial; readable up to its last chunk
    kdir = tmp_path / "recorder_kill"
    assert not (kdir / "metadata.yaml").exists()
    with pytest.raises(BagError, match="incomplete bag"):
        open_bag(kdir)
    part = open_bag(kdir, partial=True)
    assert not part.complete
    gt = [m.log_time for m in part.messages(["/vehicle/ground_truth"])]
    assert gt == [k * PERIOD_NS for k in range(len(gt))]    # a clean prefix: every sample up to the last chunk
    for t in PLANT_TOPICS:
        assert [m.log_time for m in part.messages([t])] == seen[t][:part.counts[t]], t
    lost = (kill_t - gt[-1]) / 1e9
    print(f"SIGKILL at sim t = {kill_t / 1e9:.3f} s: partial bag {part.size} bytes, {sum(part.counts.values())} messages "
          f"in {part.chunks} chunks, ground truth up to {gt[-1] / 1e9:.3f} s (lost {lost:.3f} s)")
    # everything on disk before the kill is still readable (how much more the kill lost depends
    # on how far the recorder had got: printed, not asserted)
    assert part.scenario_yaml is not None and gt[-1] >= on_disk["recorder_kill"] >= 1_500_000_000
    rec = subprocess.run([str(ROOT / "scripts" / "iesp-bag"), "recover", str(kdir), str(tmp_path / "recovered")],
                         capture_output=True, text=True, timeout=300)
    assert rec.returncode == 0, rec.stderr
    assert open_bag(tmp_path / "recovered").counts == part.counts

    # 3. SIGINT: complete bag with metadata.yaml, counts = what came until the signal
    idir = tmp_path / "recorder_int"
    ib = open_bag(idir)
    assert ib.complete and (idir / "metadata.yaml").exists()
    meta = yaml.safe_load((idir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]} == ib.counts
    igt = [m.log_time for m in ib.messages(["/vehicle/ground_truth"])]
    assert igt == seen["/vehicle/ground_truth"][:len(igt)] and igt[-1] >= on_disk["recorder_int"] >= 1_500_000_000
    print(f"SIGINT at sim t = {kill_t / 1e9:.3f} s: complete bag up to {igt[-1] / 1e9:.3f} s, {sum(ib.counts.values())} messages")


def test_a_recorded_run_replayed_into_a_controller_gives_the_recorded_commands(recorded, graph, tmp_path):
    run_dir, _, _ = recorded
    bag = run_dir / "bag"
    played = ["/clock", "/vehicle/imu", "/vehicle/wheel_speeds", "/vehicle/steering", "/driver/command"]
    params = {
        "replay": {"ros__parameters": {"bag_path": str(bag), "topics": played, "rate": 0.0,
                                       "lockstep_answer_topic": "/esp/command", "answer_timeout": 60.0,
                                       "expected_subscribers": [f"{t}=1" for t in played[1:]]}},
        "recorder": {"ros__parameters": {"bag_path": str(tmp_path / "replayed"),
                                         "topics": ["/esp/command", "/esp/diagnostics"]}},
        # no scenario node here (in the run it reads /esp/diagnostics for the run's flags)
        "controller": {"ros__parameters": {"expected_subscribers": ["/esp/command=2", "/esp/diagnostics=1"]}},
    }
    pf = tmp_path / "replay.yaml"
    pf.write_text(yaml.safe_dump(params))
    # the recorded run's own parameters for the controller, its start gate of this graph: /esp/command=2
    # (replay, recorder), /esp/diagnostics=1 (recorder)
    g = graph.start(f"iesp_controller controller --ros-args --params-file {run_dir / 'params.yaml'} --params-file {pf}",
                    f"iesp_tools recorder --ros-args --params-file {pf}",
                    f"iesp_tools replay --ros-args --params-file {pf}")
    t0 = time.monotonic()
    assert g.wait(timeout=300), "replay did not finish"
    replay = next(p for p in g.procs if p.spec.name == "replay")
    assert replay.popen.returncode == 0, "\n".join(replay.lines[-20:])
    wall = time.monotonic() - t0
    g.stop()
    rec = open_bag(bag)
    new = open_bag(tmp_path / "replayed")
    for t in ("/esp/command", "/esp/diagnostics"):
        a = [m.raw for m in rec.messages([t])]
        b = [m.raw for m in new.messages([t])]
        assert len(a) > 1000 and a == b, f"{t}: {len(a)} recorded, {len(b)} replayed, first difference at " \
                                         f"{next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), min(len(a), len(b)))}"
    print(f"\nreplayed {len(a)} samples open-loop into a new iesp node: /esp/command and /esp/diagnostics equal "
          f"byte for byte ({wall:.1f} s wall, lockstep on /esp/command)")


def test_iesp_bag_plots_the_paper_example(recorded, tmp_path):
    run_dir, _, _ = recorded
    out = tmp_path / "plots"
    r = subprocess.run([str(ROOT / "scripts" / "iesp-bag"), "plot", str(run_dir / "bag"), "--out", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    files = sorted(out.glob("*.png"))
    assert [f.stem for f in files] == sorted(["beta_yaw_rate", "trajectory_error", "path", "brakes"])
    for f in files:
        data = f.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000, (f, len(data))
        w, h = struct.unpack(">II", data[16:24])
        assert w >= 500 and h >= 500


def iesp_bag(*args):
    r = subprocess.run([str(ROOT / "scripts" / "iesp-bag"), *map(str, args)], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_iesp_bag_metrics_and_compare_give_each_run_its_own_summary(recorded, tmp_path):
    """metrics: recomputed from the bag, equal to what the live scenario node wrote. compare: one
    column per run, each that run's values (a second, different run: the bag cut at 3 s)."""
    run_dir, _, _ = recorded
    live = json.loads((run_dir / "summary.json").read_text())
    rec = json.loads(iesp_bag("metrics", run_dir / "bag"))
    assert rec["summary"] == live["summary"] and rec["scenario"] == live["scenario"] == "paper_to_7s"
    # the same run cut at t = 3 s: every message stamped up to then, the latched path and burst
    # included (they carry log time 0, but the recorder may get them seconds into the run: Fast
    # DDS sends a transient-local history after its next heartbeat, so a cut by file position
    # may hold no path at all)
    from iesp_tools.bag import rewrite
    full = open_bag(run_dir / "bag")
    cut = tmp_path / "cut"
    rewrite(full, cut, keep=lambda m: m.log_time <= 3_000_000_000)
    part = json.loads(iesp_bag("metrics", cut))["summary"]
    assert part["duration"] == pytest.approx(3.0) and full.end_ns / 1e9 > 6.0   # before the burst at 6 s: no spin, a smaller error
    assert part["max_trajectory_error"] < live["summary"]["max_trajectory_error"]
    out = iesp_bag("compare", run_dir / "bag", cut, "--out", tmp_path / "cmp", "--labels", "full,cut")
    lines = out.splitlines()
    assert lines[0].split() == ["full", "cut"], out
    table = {line[:27].strip(): line[27:].split() for line in lines[1:10]}
    assert table["controller"] == ["iesp", "iesp"]
    for name, key, fmt in (("max |beta| [deg]", "max_abs_beta_deg", "{:.2f}"),
                           ("max trajectory error [m]", "max_trajectory_error", "{:.3f}"),
                           ("mean trajectory error [m]", "mean_trajectory_error", "{:.3f}"),
                           ("max yaw-rate error [deg/s]", "max_yaw_rate_error_deg_s", "{:.2f}")):
        assert table[name] == [fmt.format(live["summary"][key]), fmt.format(part[key])], (name, out)
    assert table["final speed [km/h]"] == [f"{live['summary']['final_speed'] * 3.6:.1f}", f"{part['final_speed'] * 3.6:.1f}"]
    assert table["spin"] == table["heading spin"] == table["road departure"] == ["no", "no"]
    assert sorted(p.name for p in (tmp_path / "cmp").glob("compare_*.png")) == \
        sorted(f"compare_{f}.png" for f in ("beta_yaw_rate", "trajectory_error", "path", "brakes"))
