"""The paper's test drives end to end: every node its own process over DDS (scripts/run_scenario.sh's
code path), scored by the scenario node, and the same numbers as the in-process mode."""
import math
import subprocess
from pathlib import Path

import pytest
import yaml

from conftest import HERE
from hostile_scenarios import write_case
from iesp_tools.inprocess import run_scenario
from iesp_tools.run import run
from iesp_scenario.scenario import load_scenario

ROOT = HERE.parents[1]
SCEN = ROOT / "scenarios"
_cache = {}
_run_dirs = {}   # graph_run's key -> the run's directory (logs, bag)


def graph_run(tmp_path_factory, name, controller=None):
    """Summary of a scenario run through the node graph (cached per session), checked equal to the
    in-process mode's summary to the last bit. ``name``: a file of scenarios/ or a Path."""
    key = (name, controller)
    path = name if isinstance(name, Path) else SCEN / name
    if key not in _cache:
        code, run_dir, record = run(str(path), tmp_path_factory.mktemp("runs"), controller=controller,
                                    timeout=600, quiet=True)
        logs = "\n".join(p.read_text()[-3000:] for p in sorted((run_dir / "logs").glob("*.log")))
        assert code == 0, f"run of {name} failed (code {code}):\n{logs}"
        assert record["controller"] == (controller or load_scenario(path).controller)   # the run's, not the file's
        sc = load_scenario(path)
        if controller:
            sc.controller = controller
        res = run_scenario(sc, record=False)
        inproc = res.summary.as_dict()
        graph = record["summary"]
        assert record["flags"] == res.flags, f"{name}: graph flags {record['flags']} but in-process {res.flags}"
        for field, value in inproc.items():
            same = graph[field] == value or (graph[field] is None and math.isnan(value))
            assert same, f"{name}: graph {field} = {graph[field]!r} but in-process {value!r}"
        _cache[key], _run_dirs[key] = graph, run_dir
    return _cache[key]


def test_autopilot_alone_follows_the_100m_bend_at_95kmh(tmp_path_factory):
    s = graph_run(tmp_path_factory, "bend100_no_burst.yaml")
    assert not s["spin"]
    assert s["max_trajectory_error"] < 0.3, s


def test_paper_example_without_iesp_spins(tmp_path_factory):
    s = graph_run(tmp_path_factory, "paper_bend100_rr_burst_none.yaml")
    assert s["spin"] and s["max_abs_beta_deg"] > 90.0, s


def test_paper_example_with_iesp_keeps_beta_and_the_path(tmp_path_factory):
    s = graph_run(tmp_path_factory, "paper_bend100_rr_burst_iesp.yaml")
    assert not s["spin"], s
    assert s["max_abs_beta_deg"] < 2.5, s
    assert s["max_trajectory_error"] < 0.8, s


def test_pacejka_tyre_through_the_graph_gives_the_in_process_numbers(tmp_path_factory):
    """car.tyre_model reaches the plant node (run.node_parameters -> parameter tyre_model): the
    headline case without IESP on the Pacejka tyre, graph == in-process to the last bit (graph_run)."""
    data = yaml.safe_load((SCEN / "paper_bend100_rr_burst_none.yaml").read_text())
    data["car"]["tyre_model"] = "pacejka"
    path = tmp_path_factory.mktemp("pacejka") / "paper_bend100_rr_burst_none_pacejka.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    s = graph_run(tmp_path_factory, path)
    assert math.isfinite(s["max_abs_beta_deg"]) and math.isfinite(s["max_trajectory_error"]), s
    # not the paper tyre's run (which the in-process check of graph_run would equally accept)
    paper = run_scenario(load_scenario(SCEN / "paper_bend100_rr_burst_none.yaml"), record=False).summary
    assert s["max_trajectory_error"] != paper.max_trajectory_error, s


def test_every_event_type_reaches_the_plant_node_as_in_process(tmp_path_factory):
    """The one dispatch path of scenario events (scenario node -> /scenario/events -> plant node):
    a burst by position (the shorthand), a friction patch (the mu-split) and a side-wind gust in
    one run, graph == in-process to the last bit (graph_run); and they act (not the calm run)."""
    data = yaml.safe_load((SCEN / "straight_mu_split_braking.yaml").read_text())
    data.update(name="all_event_types", end={"duration": 3.0},
                burst={"wheel": "RR", "position": 60.0, "mu_long_burst": 0.3, "mu_trasv_burst": 0.3})
    data["events"].append({"type": "side_wind", "time": 0.5, "force": -1500.0, "yaw_moment": -500.0,
                           "duration": 1.0, "rise": 0.2})
    path = tmp_path_factory.mktemp("events") / "all_event_types.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    assert [e.type for e in load_scenario(path).events] == ["burst", "friction_patch", "side_wind"]
    s = graph_run(tmp_path_factory, path)
    calm = load_scenario(path)
    calm.events = ()
    assert s["max_trajectory_error"] > 10 * run_scenario(calm, record=False).summary.max_trajectory_error, s


def test_sensor_faults_reach_the_ecus_through_the_graph_as_in_process(tmp_path_factory, monkeypatch):
    """Every sensor-fault type (time and position triggers, seeded noise, NaN and open-circuit
    dropouts) on the headline case, through the real node graph: the summary equals the in-process
    run's to the last bit (graph_run), and what the plant published on /vehicle/imu,
    /vehicle/wheel_speeds and /vehicle/steering (the run's bag) is, sample by sample and to the
    last bit (NaN where dropped out), what the in-process mode handed the controller."""
    import iesp_tools.inprocess as inprocess
    from iesp_tools.bag import open_bag
    data = yaml.safe_load((SCEN / "paper_bend100_rr_burst_iesp.yaml").read_text())
    data.update(name="sensor_faults", end={"duration": 9.0}, seed=7, events=[
        {"type": "sensor_offset", "time": 1.0, "sensor": "ax", "offset": 0.3, "duration": 2.0},
        {"type": "sensor_noise", "time": 2.0, "sensor": "yaw_rate", "std": 0.002, "duration": 3.0},
        {"type": "sensor_gain", "position": 50.0, "sensor": "steering_angle", "gain": 1.1, "duration": 2.0},
        {"type": "sensor_stuck", "time": 3.0, "sensor": "wheel_speed_FR", "duration": 1.0},
        {"type": "sensor_drift", "time": 6.0, "sensor": "ay", "rate": 0.5, "duration": 2.0},
        {"type": "sensor_dropout", "time": 7.0, "sensor": "wheel_speed_RL", "reads": "zero", "duration": 0.5},
        {"type": "sensor_dropout", "time": 8.0, "sensor": "yaw_rate", "duration": 0.2}])
    path = tmp_path_factory.mktemp("faults") / "sensor_faults.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    s = graph_run(tmp_path_factory, path)
    calm = load_scenario(path)
    calm.events = calm.events_of("burst")
    assert s != run_scenario(calm, record=False).summary.as_dict()   # the faults act

    seen = []   # what the in-process controller gets, every period
    make = inprocess.make_ecus

    def make_ecus(*a, **k):
        pilot, esp, abs_ = make(*a, **k)
        step = esp.step

        def spied(sensors, driver, dt, **kw):
            seen.append((sensors.yaw_rate, sensors.ax, sensors.ay, *sensors.wheel_speeds, sensors.road_wheel_angle))
            return step(sensors, driver, dt, **kw)
        esp.step = spied
        return pilot, esp, abs_
    monkeypatch.setattr(inprocess, "make_ecus", make_ecus)
    run_scenario(load_scenario(path), record=False)
    bag = open_bag(_run_dirs[(path, None)] / "bag")
    topics = ("/vehicle/imu", "/vehicle/wheel_speeds", "/vehicle/steering")
    got = {t: [m.decode() for m in bag.messages([t])] for t in topics}
    wire = [(i.angular_velocity.z, i.linear_acceleration.x, i.linear_acceleration.y, *[float(w) for w in ws.omega],
             st.road_wheel_angle) for i, ws, st in zip(*(got[t] for t in topics))]
    assert len(wire) == len(seen) == 1801
    same = [all(a == b or (math.isnan(a) and math.isnan(b)) for a, b in zip(x, y)) for x, y in zip(wire, seen)]
    assert all(same), f"first difference at sample {same.index(False)}: {wire[same.index(False)]} vs {seen[same.index(False)]}"
    assert sum(math.isnan(x[0]) for x in wire) == 40 and sum(x[5] == 0.0 for x in wire) == 100


def test_the_shipped_mu_split_braking_scenario_holds_the_lane_with_the_iesp(tmp_path_factory):
    """Left wheels on ice while braking hard from 100 km/h: graph == in-process (graph_run); the
    IESP keeps the car in its lane (no spin, error about 1 m) until it stops."""
    s = graph_run(tmp_path_factory, "straight_mu_split_braking.yaml")
    assert not s["spin"] and s["max_trajectory_error"] < 1.5 and s["final_speed"] < 1.0, s


def test_the_shipped_yaw_rate_drift_scenario_runs_through_the_graph_as_in_process(tmp_path_factory):
    """The headline case with a drifting yaw-rate sensor: graph == in-process to the last bit
    (graph_run); the IESP, believing the sensor (no plausibility monitor yet), loses the car."""
    s = graph_run(tmp_path_factory, "paper_bend100_rr_burst_yaw_drift_iesp.yaml")
    assert s["road_departure"] and s["spin"], s


def test_the_shipped_side_wind_scenario_runs_through_the_graph_as_in_process(tmp_path_factory):
    s = graph_run(tmp_path_factory, "straight_side_wind_gust.yaml")
    assert not s["spin"] and 0.01 < s["max_trajectory_error"] < 0.5, s


def test_front_burst_iesp_avoids_the_spin_and_halves_the_error(tmp_path_factory):
    off = graph_run(tmp_path_factory, "bend100_fl_burst_none.yaml")
    on = graph_run(tmp_path_factory, "bend100_fl_burst_iesp.yaml")
    assert not on["spin"], on
    assert on["max_trajectory_error"] <= 0.5 * off["max_trajectory_error"], (on, off)


def test_the_steering_robot_drives_the_graph_as_in_process(tmp_path_factory):
    """The shipped sine with dwell (driver: steering_robot): the robot's node in the driver's place,
    graph == in-process to the last bit (graph_run); the car was steered (not the path's straight)."""
    s = graph_run(tmp_path_factory, "sine_with_dwell_80kmh_iesp.yaml")
    assert not s["spin"] and s["max_trajectory_error"] > 1.0, s


@pytest.mark.parametrize("controller", ["linear", "none"])
def test_the_same_scenario_runs_with_another_controller(tmp_path_factory, controller):
    s = graph_run(tmp_path_factory, "paper_bend100_rr_burst_iesp.yaml", controller)
    assert s["duration"] == pytest.approx(20.0) and s["distance"] > 100.0
    assert set(s) == set(graph_run(tmp_path_factory, "paper_bend100_rr_burst_iesp.yaml"))


def test_an_invalid_scenario_is_refused_before_any_node_starts(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text((SCEN / "paper_bend100_rr_burst_iesp.yaml").read_text().replace("wheel: RR", "wheel: RX"))
    r = subprocess.run([str(ROOT / "scripts" / "run_scenario.sh"), str(bad), "--out", str(tmp_path / "runs")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    assert f"{bad}: field 'burst.wheel' = 'RX'" in r.stderr, r.stderr
    assert not (tmp_path / "runs").exists()


def test_straight_burst_with_stop_aside(tmp_path_factory):
    """The straight-road burst: brake and pull over 3 m to the right; the car stops on the shoulder."""
    s = graph_run(tmp_path_factory, "straight_rr_burst_stop_aside.yaml")
    assert not s["spin"], s
    assert s["final_speed"] < 1.0 and s["max_trajectory_error"] < 1.0, s


@pytest.mark.parametrize("case", ["not_utf8", "billion_laughs", "five_megabyte_value", "car_file_not_a_car",
                                  "unsafe_name", "burst_mu_tiny"])
def test_a_hostile_scenario_exits_2_with_a_clear_error_and_no_traceback(tmp_path, case):
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    bad, expected = write_case(work, case)
    r = subprocess.run([str(ROOT / "scripts" / "run_scenario.sh"), str(bad), "--out", str(work / "runs")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "Traceback" not in r.stderr, r.stderr
    for part in expected:
        assert part in r.stderr, r.stderr
    assert len(r.stderr) < 1000, r.stderr[:500]
    assert not (work / "runs").exists()
    assert [p.name for p in tmp_path.rglob("*ESCAPED*")] == []
