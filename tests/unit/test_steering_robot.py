"""The steering robot (open-loop driver): its profiles as functions of time, its scenario schema
(the autopilot stays the default; mistakes refused naming file, field and value), and its run."""
import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from iesp_autopilot.pilot import View
from iesp_autopilot.steering_robot import SteeringProfile, SteeringRobot, profile_from, sine_with_dwell
from iesp_scenario.scenario import AUTOPILOT, STEERING_ROBOT, ScenarioError, load_scenario, parse_scenario

SCEN = Path(__file__).resolve().parents[2] / "scenarios"
ROBOT = yaml.safe_load((SCEN / "sine_with_dwell_80kmh_iesp.yaml").read_text())


def test_the_sine_with_dwell_has_its_quarter_peaks_dwell_and_end():
    a, f, d, t0 = 2.0, 0.7, 0.5, 1.0
    assert sine_with_dwell(t0, t0, a, f, d) == 0.0
    assert sine_with_dwell(t0 + 0.25 / f, t0, a, f, d) == pytest.approx(a)           # first peak
    assert sine_with_dwell(t0 + 0.5 / f, t0, a, f, d) == pytest.approx(0.0, abs=1e-12)  # reversal
    for tau in (0.75 / f, 0.75 / f + 0.2, 0.75 / f + d - 1e-9):                       # the dwell
        assert sine_with_dwell(t0 + tau, t0, a, f, d) == pytest.approx(-a)
    assert sine_with_dwell(t0 + 0.875 / f + d, t0, a, f, d) == pytest.approx(a * math.sin(2 * math.pi * 0.875))
    assert sine_with_dwell(t0 + 1.0 / f + d, t0, a, f, d) == 0.0 == sine_with_dwell(t0 + 5.0, t0, a, f, d)
    p = SteeringProfile("sine_with_dwell", start=t0, amplitude=a, direction=-1.0)
    assert p.angle(t0 + 0.25 / f) == pytest.approx(-a) and p.end == pytest.approx(t0 + 1 / f + d)


def test_ramps_steps_and_tables():
    sis = SteeringProfile("slowly_increasing", start=1.0, amplitude=math.radians(90.0), rate=math.radians(13.5))
    assert sis.angle(1.0 + 2.0) == pytest.approx(math.radians(27.0))
    assert sis.angle(100.0) == pytest.approx(math.radians(90.0)) and sis.end == pytest.approx(1.0 + 90.0 / 13.5)
    step = SteeringProfile("step", start=0.5, amplitude=0.5, direction=-1.0, rate=10.0)
    assert step.angle(0.5) == 0.0 and step.angle(0.52) == pytest.approx(-0.2) and step.angle(3.0) == -0.5
    tab = SteeringProfile("table", points=((1.0, 0.0), (2.0, 0.4), (3.0, -0.2)))
    assert [tab.angle(t) for t in (0.0, 1.5, 2.5, 9.0)] == pytest.approx([0.0, 0.2, 0.1, -0.2])
    assert profile_from("table", tab.values()) == tab


def test_the_robot_sends_the_profile_through_the_ratio_and_coasts_after_the_holder():
    from iesp_scenario.scenario import coasting
    prof = SteeringProfile("step", start=1.0, amplitude=math.radians(32.0), rate=math.radians(400.0))
    robot = SteeringRobot(prof, 16.0, coasting(22.0, 1.0))
    before = robot.step(View(0.5, 0, 0, 0, 0, 21.9), 0.005)
    after = robot.step(View(1.5, 0, 0, 0, 0, 21.9), 0.005)
    assert before.road_wheel_angle == 0.0 and before.throttle > 0.0      # the speed holder pushes
    assert after.road_wheel_angle == pytest.approx(math.radians(2.0)) and after.throttle == 0.0
    assert after.brake_pedal == 0.0 and after.clutch == 0.0


def test_the_autopilot_stays_the_default_driver():
    for path in sorted(SCEN.glob("*.yaml")):
        sc = load_scenario(path)
        assert (sc.driver == STEERING_ROBOT) == ("driver" in yaml.safe_load(path.read_text())), path
    sc = load_scenario(SCEN / "bend100_no_burst.yaml")
    assert sc.driver == AUTOPILOT and sc.steering_profile is None


def test_the_shipped_robot_scenario_reads_the_car_files_ratio_and_coasts():
    sc = load_scenario(SCEN / "sine_with_dwell_80kmh_iesp.yaml")
    assert sc.driver == STEERING_ROBOT and sc.steering_ratio == 16.0
    assert sc.steering_profile.amplitude == pytest.approx(math.radians(150.0))
    holder = sc.pedals.speed_holder
    assert holder.until == 1.0 and holder.speed == pytest.approx(22.2222) and sc.pedals.schedule == []


def _bad(mutate):
    d = copy.deepcopy(ROBOT)
    mutate(d)
    with pytest.raises(ScenarioError) as e:
        parse_scenario(d, source="bad.yaml", base_dir=SCEN)
    return str(e.value)


def _profile(**kw):
    return lambda d: d["driver"]["profile"].update(**kw)


@pytest.mark.parametrize("mutate, field, words", [
    (_profile(amplitude_deg=-30.0), "driver.profile.amplitude_deg", "(0, 720] deg"),
    (_profile(frequency=0.0), "driver.profile.frequency", "(0, 20] Hz"),
    (_profile(dwell=3.0), "driver.profile.dwell", "beyond end.duration = 5.2 s"),
    (lambda d: (d["driver"]["profile"].pop("dwell"), _profile(start=4.0)(d)), "driver.profile.start",
     "beyond end.duration"),
    (lambda d: (d["driver"].update(steering_ratio=10.0), _profile(amplitude_deg=500.0)(d)),
     "driver.profile.amplitude_deg", "beyond the plant's"),
    (_profile(kind="zigzag"), "driver.profile.kind", "sine_with_dwell"),
    (_profile(rate_deg_s=10.0), "driver.profile.rate_deg_s", "not a field of a sine_with_dwell"),
    (_profile(direction="up"), "driver.profile.direction", "left, right"),
    (lambda d: d["driver"]["profile"].pop("amplitude_deg"), "driver.profile.amplitude_deg", "missing"),
    (lambda d: d["driver"].update(profile={"kind": "table", "points_deg": [[0.0, 0.0], [2.0, 9.0], [1.0, 0.0]]}),
     "driver.profile.points_deg[2][0]", "non-decreasing"),
    (lambda d: d["driver"].update(profile={"kind": "table", "points_deg": [[0.0, 0.0], [9.0, 9.0]]}),
     "driver.profile.points_deg[1][0]", "beyond end.duration"),
    (lambda d: d["driver"].update(profile={"kind": "step", "amplitude_deg": 20.0, "rate_deg_s": 0.0}),
     "driver.profile.rate_deg_s", "(0, 5000] deg/s"),
    (lambda d: d["driver"].update(steering_ratio=0.5), "driver.steering_ratio", "[1, 40]"),
    (lambda d: d["driver"].update(kind="human"), "driver.kind", "autopilot, steering_robot"),
    (lambda d: d["driver"].pop("profile"), "driver.profile", "needs a profile"),
    (lambda d: d.update(driver={"kind": "autopilot", "pedals": "coast"}), "driver.pedals", "not a field"),
    (lambda d: d.update(pedals={"schedule": [[0.0, 0.2, 0.0]]}), "pedals", "driver.pedals: plan"),
])
def test_invalid_manoeuvres_are_refused_naming_file_field_and_value(mutate, field, words):
    msg = _bad(mutate)
    assert msg.startswith("bad.yaml: field '" + field + "'"), msg
    assert words in msg, msg


def test_a_car_without_a_steering_ratio_needs_one_in_the_scenario(tmp_path):
    car = yaml.safe_load((Path(__file__).resolve().parents[2] / "src/iesp_vehicle_sim/config/saloon.yaml").read_text())
    car.pop("steering")
    (tmp_path / "car.yaml").write_text(yaml.safe_dump(car))
    d = copy.deepcopy(ROBOT)
    d["car"]["params_file"] = str(tmp_path / "car.yaml")
    with pytest.raises(ScenarioError, match="field 'driver.steering_ratio'.*no steering.ratio"):
        parse_scenario(d, source="bad.yaml")
    d["driver"]["steering_ratio"] = 18.0
    assert parse_scenario(d, source="ok.yaml").steering_ratio == 18.0


def test_an_in_process_run_is_driven_by_the_profile():
    """The in-process mode uses the robot: the steering follows the profile over the ratio to the
    last bit, the throttle is released at the start of steer."""
    from iesp_tools.inprocess import run_scenario
    sc = load_scenario(SCEN / "sine_with_dwell_80kmh_iesp.yaml")
    h = run_scenario(sc, controller="none").history
    want = np.array([sc.steering_profile.angle(t) / 16.0 for t in h["t"]])
    assert np.array_equal(h["steering"], want)
    assert h["throttle"][h["t"] >= 1.0].max() == 0.0 and h["throttle"][h["t"] < 1.0].max() > 0.0
    assert abs(h["yaw_rate"]).max() > math.radians(10.0)      # the car answered the steer
