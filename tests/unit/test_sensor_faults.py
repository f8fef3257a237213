"""Sensor faults as scenario events (iesp_vehicle_sim.sensor_faults, applied by sensors.SensorModel):
each fault type changes its sensor's reading exactly as specified inside its window and not at all
outside it; the noise is seeded; bad faults are refused naming file, field and value; a fault reaches
the controller's inputs in a closed-loop in-process run; a run without faults is unchanged (the
graph == in-process check of a faulty run: tests/integration/test_scenarios_graph.py)."""
import copy
import math
import statistics
from pathlib import Path

import pytest
import yaml

from iesp_common.events import POSITION, TIME, EventSpec
from iesp_scenario.scenario import ScenarioError, load_scenario, parse_scenario
from iesp_scenario.scenario_node import events_msg
from iesp_common.events import events_from
from iesp_vehicle_sim.events import EVENT_TYPES, EventError
from iesp_vehicle_sim.model import Inputs, Sensors, Vehicle
from iesp_vehicle_sim.params import load_vehicle_params
from iesp_vehicle_sim.sensor_faults import SENSORS, channels
from iesp_vehicle_sim.sensors import SensorModel, SensorNoise

ROOT = Path(__file__).resolve().parents[2]
SCEN = ROOT / "scenarios"
SALOON = ROOT / "src" / "iesp_vehicle_sim" / "config" / "saloon.yaml"
T = 0.005
AT, DURATION = 0.5, 0.25                 # the window: samples 100 .. 149
TIMES = [(5 * k) * 0.001 for k in range(201)]   # the plant's sample times (5 k substeps of 1 ms)
FAULT_TYPES = ("sensor_offset", "sensor_drift", "sensor_stuck", "sensor_gain", "sensor_noise", "sensor_dropout")


@pytest.fixture(scope="module")
def params():
    return load_vehicle_params(SALOON)


def ideal(t):
    """A sensor sample whose every channel changes with time (so that a held value is told apart)."""
    return Sensors(t=t, yaw_rate=0.1 + 0.3 * t, roll_rate=0.0, pitch_rate=0.0, ax=-1.0 + 2.0 * t, ay=5.0 - t,
                   az=9.8, wheel_speeds=(80.0 + t, 81.0 + t, 82.0 - t, 83.0 - 2 * t), road_wheel_angle=0.02 + 0.01 * t)


def fault(type_, sensor, at=AT, duration=DURATION, trigger=TIME, **p):
    values = {"sensor": float(SENSORS.index(sensor)), **p, "duration": duration}
    return EventSpec(type_, trigger, at, params=tuple(values.items()))


def readings(params, specs, seed=0, times=TIMES):
    """(ideal, measured) channel lists at ``times`` with ``specs`` on a plant."""
    veh = Vehicle(params)
    for spec in specs:
        veh.add_event(spec)
    model = SensorModel(SensorNoise(), seed=seed)
    out = []
    for t in times:
        s = ideal(t)
        out.append((channels(s), channels(model.measure(s, veh))))
    return out


def in_window(t, at=AT, duration=DURATION):
    return at - 1e-9 <= t < at + duration - 1e-9


def check_only(sensor, rows, expect):
    """Outside the window every channel reads true, inside only ``sensor``'s differs, as
    ``expect(k, x)`` says (k: the sample, x: its true value)."""
    c = SENSORS.index(sensor)
    assert sum(in_window(t) for t in TIMES) == 50
    for k, (t, (x, y)) in enumerate(zip(TIMES, rows)):
        for j in range(len(SENSORS)):
            if j == c and in_window(t):
                e = expect(k, x[j])
                assert y[j] == e or (math.isnan(e) and math.isnan(y[j])), (t, SENSORS[j], y[j], e)
            else:
                assert y[j] == x[j], (t, SENSORS[j], y[j], x[j])


def test_every_fault_type_is_an_event_type_of_the_plant():
    assert set(FAULT_TYPES) <= set(EVENT_TYPES)


@pytest.mark.parametrize("sensor", SENSORS)
def test_an_offset_adds_to_its_sensor_only_within_its_window(params, sensor):
    rows = readings(params, [fault("sensor_offset", sensor, offset=0.25)])
    check_only(sensor, rows, lambda k, x: x + 0.25)


def test_a_drift_ramps_at_its_rate_from_its_start(params):
    rows = readings(params, [fault("sensor_drift", "yaw_rate", rate=0.02)])
    check_only("yaw_rate", rows, lambda k, x: x + 0.02 * (TIMES[k] - AT))
    first = TIMES.index(next(t for t in TIMES if in_window(t)))
    assert rows[first][1][0] == rows[first][0][0]              # 0 at its start ...
    last = rows[first + 49]
    assert last[1][0] - last[0][0] == pytest.approx(0.02 * (DURATION - T), rel=1e-9)   # ... rate x time at its end


def test_stuck_holds_the_value_of_the_last_sample_before_the_start(params):
    rows = readings(params, [fault("sensor_stuck", "ay")])
    first = next(k for k, t in enumerate(TIMES) if in_window(t))
    before = rows[first - 1][0][2]                  # the true ay of the sample before the window
    check_only("ay", rows, lambda k, x: before)
    assert rows[first][0][2] != before             # the car's ay went on changing


def test_stuck_from_the_first_sample_holds_the_first_sample(params):
    rows = readings(params, [fault("sensor_stuck", "yaw_rate", at=0.0, duration=0.1)])
    assert [y[0] for _, y in rows[:20]] == [rows[0][0][0]] * 20 and rows[20][1][0] == rows[20][0][0]


def test_a_gain_multiplies(params):
    rows = readings(params, [fault("sensor_gain", "wheel_speed_RL", gain=1.07)])
    check_only("wheel_speed_RL", rows, lambda k, x: x * 1.07)


def test_noise_has_its_standard_deviation_and_is_reproducible_with_the_seed(params):
    n = 20000
    times = [k * T for k in range(n)]
    spec = fault("sensor_noise", "ax", at=0.0, duration=1e6, std=0.3)
    rows = readings(params, [spec], seed=11, times=times)
    e = [y[1] - x[1] for x, y in rows]
    assert statistics.stdev(e) == pytest.approx(0.3, rel=4 / math.sqrt(2 * n))          # 4 sigma of s
    assert statistics.mean(e) == pytest.approx(0.0, abs=4 * 0.3 / math.sqrt(n))
    assert all(y[j] == x[j] for x, y in rows for j in range(len(SENSORS)) if j != 1)
    assert readings(params, [spec], seed=11, times=times) == rows                         # the same seed
    assert readings(params, [spec], seed=12, times=times[:50]) != rows[:50]               # another seed


def test_noise_stays_in_its_window_and_two_noise_faults_are_independent(params):
    rows = readings(params, [fault("sensor_noise", "yaw_rate", std=0.01), fault("sensor_noise", "ay", std=0.01)])
    inside = [k for k, t in enumerate(TIMES) if in_window(t)]
    assert all(y[j] == x[j] for k, (x, y) in enumerate(rows) if k not in inside for j in range(len(SENSORS)))
    a = [(y[0] - x[0]) for x, y in (rows[k] for k in inside)]
    b = [(y[2] - x[2]) for x, y in (rows[k] for k in inside)]
    assert all(v != 0.0 for v in a + b) and a != b


@pytest.mark.parametrize("sensor", ["yaw_rate", "ax", "ay", "steering_angle", "wheel_speed_FR"])
def test_a_dropout_reads_nan(params, sensor):
    rows = readings(params, [fault("sensor_dropout", sensor, reads=0.0)])
    check_only(sensor, rows, lambda k, x: math.nan)


def test_a_wheel_speed_sensors_open_circuit_reads_zero(params):
    rows = readings(params, [fault("sensor_dropout", "wheel_speed_FL", reads=1.0)])
    check_only("wheel_speed_FL", rows, lambda k, x: 0.0)


def test_faults_on_one_sensor_act_in_the_events_order(params):
    rows = readings(params, [fault("sensor_offset", "yaw_rate", offset=0.5), fault("sensor_gain", "yaw_rate", gain=2.0)])
    check_only("yaw_rate", rows, lambda k, x: (x + 0.5) * 2.0)


def test_a_position_trigger_starts_the_fault_where_the_car_has_travelled_that_far(params):
    """On a real plant: the fault starts at the first sample at or past the distance's
    evaluation; the stuck reading is the previous sample's wheel speed."""
    veh = Vehicle(params)
    veh.reset(speed=20.0)
    veh.add_event(fault("sensor_stuck", "wheel_speed_RR", at=3.0, duration=0.1, trigger=POSITION))
    model = SensorModel(SensorNoise())
    rows = []
    for _ in range(60):
        s = veh.sensors()
        rows.append((s.t, veh.distance, s.wheel_speeds[3], model.measure(s, veh).wheel_speeds[3]))
        veh.step(Inputs(clutch=1.0, brake_torque=(400.0,) * 4), T)
    first = next(k for k, r in enumerate(rows) if r[2] != r[3])
    assert rows[first - 1][1] < 3.0 <= rows[first][1]          # the first sample past 3 m
    start = veh.event_start(0)
    assert rows[first - 1][0] < start <= rows[first][0]
    assert all(r[3] == rows[first - 1][2] for r in rows if start <= r[0] < start + 0.1 - 1e-9)
    assert all(r[3] == r[2] for r in rows if not start <= r[0] < start + 0.1 - 1e-9)


def test_the_plants_log_line_names_the_sensor(params):
    veh = Vehicle(params)
    veh.add_event(fault("sensor_dropout", "wheel_speed_RL", reads=1.0))
    assert veh.events[0].describe() == "sensor wheel_speed_RL, reads zero, duration 0.25"


def test_no_fault_leaves_the_sensors_untouched(params):
    veh = Vehicle(params)
    s = ideal(0.3)
    assert SensorModel(SensorNoise()).measure(s, veh) is s
    veh.add_event(EventSpec("side_wind", TIME, 0.1, params=(("force", 100.0), ("duration", 1.0))))
    assert SensorModel(SensorNoise()).measure(s, veh) is s


# ------------------------------------------------------------------ scenario files and messages

BASE = yaml.safe_load((SCEN / "paper_bend100_rr_burst_iesp.yaml").read_text())


def scenario_with(*events, **top):
    d = copy.deepcopy(BASE)
    d["events"] = list(events)
    d.update(top)
    return d


def test_the_scenario_file_names_the_sensor_and_the_message_carries_it_as_the_plant_takes_it():
    sc = parse_scenario(scenario_with(
        {"type": "sensor_drift", "time": 5.0, "sensor": "yaw_rate", "rate": 0.02, "duration": 10.0},
        {"type": "sensor_dropout", "position": 40.0, "sensor": "wheel_speed_RL", "reads": "zero", "duration": 1.0},
        {"type": "sensor_stuck", "time": 1.0, "sensor": "steering_angle", "duration": 0.5}), base_dir=SCEN)
    burst, drift, drop, stuck = sc.events
    assert drift.params == (("sensor", 0.0), ("rate", 0.02), ("duration", 10.0))
    assert (drop.trigger, drop.at) == (POSITION, 40.0)
    assert drop.params == (("sensor", 5.0), ("reads", 1.0), ("duration", 1.0))
    assert stuck.params == (("sensor", 7.0), ("duration", 0.5))
    assert events_from(events_msg(sc.events)) == sc.events        # scenario node -> plant, unchanged
    dropout = load_scenario_default_reads()
    assert dropout.param("reads") == 0.0                        # reads: nan by default


def load_scenario_default_reads():
    sc = parse_scenario(scenario_with({"type": "sensor_dropout", "time": 1.0, "sensor": "ax", "duration": 1.0}),
                        base_dir=SCEN)
    return sc.events[1]


@pytest.mark.parametrize("event, field, value, rule", [
    ({"type": "sensor_offset", "time": 1.0, "sensor": "yaw_rte", "offset": 0.1, "duration": 1.0},
     "events[0].sensor", "'yaw_rte'", "yaw_rate"),
    ({"type": "sensor_offset", "time": 1.0, "sensor": "yaw_rate", "offset": 0.1, "duration": -1.0},
     "events[0].duration", "-1.0", "(0, 1e+06] s"),
    ({"type": "sensor_gain", "time": 1.0, "sensor": "ax", "gain": float("nan"), "duration": 1.0},
     "events[0].gain", "nan", "finite"),
    ({"type": "sensor_noise", "time": 1.0, "sensor": "ax", "std": -0.1, "duration": 1.0},
     "events[0].std", "-0.1", "must be in [0, 10000]"),
    ({"type": "sensor_drift", "time": 1.0, "sensor": "ay", "duration": 1.0},
     "events[0].rate", None, "missing"),
    ({"type": "sensor_stuck", "time": 1.0, "sensor": "ay", "duration": 1.0, "offset": 1.0},
     "events[0].offset", "1.0", ""),
    ({"type": "sensor_dropout", "time": 1.0, "sensor": "ay", "duration": 1.0, "reads": "zeros"},
     "events[0].reads", "'zeros'", "zero"),
    ({"type": "sensor_stuck", "time": 30.0, "sensor": "ay", "duration": 1.0},
     "events[0].time", "30.0", "within end.duration"),
])
def test_a_bad_fault_is_refused_naming_file_field_and_value(event, field, value, rule):
    with pytest.raises(ScenarioError) as e:
        parse_scenario(scenario_with(event), source="faults.yaml", base_dir=SCEN)
    text = str(e.value)
    head = f"faults.yaml: field '{field}'" + (f" = {value}" if value else "")
    assert head in text and rule in text, text


@pytest.mark.parametrize("spec, field", [
    (EventSpec("sensor_offset", TIME, 1.0, params=(("sensor", 8.0), ("offset", 0.1), ("duration", 1.0))), "sensor"),
    (EventSpec("sensor_offset", TIME, 1.0, params=(("sensor", 1.5), ("offset", 0.1), ("duration", 1.0))), "sensor"),
    (EventSpec("sensor_offset", TIME, 1.0, params=(("sensor", 0.0), ("offset", 0.1), ("duration", 0.0))), "duration"),
    (EventSpec("sensor_dropout", TIME, 1.0, params=(("sensor", 0.0), ("reads", 2.0), ("duration", 1.0))), "reads"),
])
def test_the_plant_refuses_a_bad_fault_from_the_wire(params, spec, field):
    with pytest.raises(EventError, match=f"event {spec.type}: field '{field}' = "):
        Vehicle(params).add_event(spec)


# ------------------------------------------------------------------ closed loop, in-process

def spy_on_controller(monkeypatch):
    """The sensors and diagnostic flags the controller gets every period of an in-process run."""
    import iesp_tools.inprocess as inprocess
    seen = []
    make = inprocess.make_ecus

    def make_ecus(*a, **k):
        pilot, esp, abs_ = make(*a, **k)
        step = esp.step

        def spied(sensors, driver, dt, **kw):
            cmd, diag = step(sensors, driver, dt, **kw)
            seen.append((sensors.yaw_rate, sensors.ay, tuple(sensors.wheel_speeds), tuple(diag.flags)))
            return cmd, diag
        esp.step = spied
        return pilot, esp, abs_
    monkeypatch.setattr(inprocess, "make_ecus", make_ecus)
    return seen


def headline(*events, duration=7.5):
    d = scenario_with(*events, end={"duration": duration})
    return parse_scenario(d, source="headline_faults.yaml", base_dir=SCEN)


def test_a_fault_reaches_the_controllers_inputs_in_closed_loop(monkeypatch):
    """The headline bend, IESP on: a yaw-rate dropout from 6.5 s for 0.5 s reaches the controller
    as NaN on exactly those samples, which it flags (yaw_rate_nan) exactly then; a stuck a_y from
    6.0 s for 0.25 s holds the previous sample's a_y while the car's goes on changing."""
    from iesp_tools.inprocess import run_scenario
    seen = spy_on_controller(monkeypatch)
    run_scenario(headline({"type": "sensor_dropout", "time": 6.5, "sensor": "yaw_rate", "duration": 0.5},
                          {"type": "sensor_stuck", "time": 6.0, "sensor": "ay", "duration": 0.25}), record=False)
    t = [k * T for k in range(len(seen))]
    assert len(seen) == 1501
    lost = [k for k, s in enumerate(seen) if math.isnan(s[0])]
    assert lost == list(range(1300, 1400))
    assert [k for k, s in enumerate(seen) if "yaw_rate_nan" in s[3]] == lost
    held = seen[1199][1]
    assert [k for k, s in enumerate(seen) if s[1] == held] == list(range(1199, 1250)), t[1199]
    # without the faults the controller sees a_y change over those samples
    seen.clear()
    run_scenario(headline(), record=False)
    assert len({s[1] for s in seen[1199:1250]}) == 51 and not any(math.isnan(s[0]) for s in seen)


def test_a_fault_that_changes_nothing_leaves_the_run_bit_identical(monkeypatch):
    """A unit gain on every sensor (x * 1.0 == x) through the whole run: the same summary to the
    last bit as without it (the fault's path through the plant's event table and sensor model
    perturbs nothing)."""
    from iesp_tools.inprocess import run_scenario
    gains = [{"type": "sensor_gain", "time": 0.0, "sensor": s, "gain": 1.0, "duration": 100.0} for s in SENSORS]
    with_faults = run_scenario(headline(*gains), record=False).summary.as_dict()
    without = run_scenario(headline(), record=False).summary.as_dict()
    assert repr(with_faults) == repr(without)


def test_the_shipped_yaw_drift_scenario_differs_from_the_clean_run_only_from_the_drifts_start():
    from iesp_tools.inprocess import run_scenario
    drift = load_scenario(SCEN / "paper_bend100_rr_burst_yaw_drift_iesp.yaml")
    (ev,) = drift.events_of("sensor_drift")
    assert ev.param("rate") == 0.02 and ev.at == 5.0
    clean = load_scenario(SCEN / "paper_bend100_rr_burst_iesp.yaml")
    a, b = run_scenario(drift).history, run_scenario(clean).history
    k = round(5.0 / T)
    assert (a["delta_m_yaw"][:k + 1] == b["delta_m_yaw"][:k + 1]).all()
    assert (a["delta_m_yaw"][k + 1:] != b["delta_m_yaw"][k + 1:]).any()
