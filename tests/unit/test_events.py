"""Scenario events (iesp_vehicle_sim.events): what a friction patch and a side-wind gust do to the
car, when each starts, how the plant refuses a bad one, and the one dispatch path scenario file ->
ScenarioEvents message -> plant (the graph == in-process check is in
tests/integration/test_scenarios_graph.py)."""
import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from iesp_common.events import POSITION, TIME, EventSpec, events_from
from iesp_common.wheels import WHEEL_NAMES
from iesp_scenario.scenario import ScenarioError, load_scenario, parse_scenario
from iesp_scenario.scenario_node import events_msg
from iesp_tools.inprocess import run_scenario
from iesp_vehicle_sim.events import EVENT_TYPES, Choice, EventError, SideWind
from iesp_vehicle_sim.model import Inputs, Vehicle
from iesp_vehicle_sim.params import load_vehicle_params

ROOT = Path(__file__).resolve().parents[2]
SCEN = ROOT / "scenarios"
SALOON = ROOT / "src" / "iesp_vehicle_sim" / "config" / "saloon.yaml"
T = 0.005


@pytest.fixture(scope="module")
def params():
    return load_vehicle_params(SALOON)


def wheels(*names):
    return tuple(n in names for n in WHEEL_NAMES)


def patch(names, mu=0.1, at=0.0, length=1000.0, trigger=POSITION):
    return EventSpec("friction_patch", trigger, at, wheels(*names), (("mu", mu), ("length", length)))


def wind(force, yaw_moment=0.0, at=0.5, duration=1.0, rise=0.0):
    return EventSpec("side_wind", TIME, at, wheels(), (("force", force), ("yaw_moment", yaw_moment),
                                                       ("duration", duration), ("rise", rise)))


def drive(params, events, seconds, speed=25.0, brake=0.0, record=None):
    """The car straight ahead at ``speed``, steering fixed at 0, clutch pressed, ``brake`` N m on
    every wheel, with ``events``; ``record(vehicle)`` after every period."""
    veh = Vehicle(params, road_mu=0.9)
    veh.reset(speed=speed)
    for e in events:
        veh.add_event(e)
    for _ in range(round(seconds / T)):
        veh.step(Inputs(road_wheel_angle=0.0, clutch=1.0, brake_torque=(brake,) * 4), T)
        if record:
            record(veh)
    return veh


# ------------------------------------------------------------------------- friction patch

def test_braking_with_the_left_wheels_on_ice_yaws_the_car_to_the_right(params):
    """mu-split braking: equal brake torques, the left wheels on mu 0.1, the right on 0.9: the
    right wheels' larger brake force turns the car clockwise (ISO 8855: negative yaw), towards the
    high-friction side; the mirror case the other way by the same amount; no patch: no yaw."""
    brake = 600.0   # N m per wheel (about 5 m/s^2 on dry asphalt): locks a wheel on mu 0.1, not on 0.9
    left = drive(params, [patch(("FL", "RL"))], 1.0, brake=brake)
    right = drive(params, [patch(("FR", "RR"))], 1.0, brake=brake)
    none = drive(params, [], 1.0, brake=brake)
    assert left.r < -0.05 and left.psi < -0.02, (left.r, left.psi)
    assert right.r == pytest.approx(-left.r, rel=1e-6) and right.psi == pytest.approx(-left.psi, rel=1e-6)
    assert abs(none.r) < 1e-12 and abs(none.psi) < 1e-12
    # and the car brakes less than on dry asphalt: the ice wheels give less force
    assert math.hypot(left.u, left.v) > math.hypot(none.u, none.v) + 0.5


def test_the_patch_scales_the_friction_the_front_axle_first_then_the_rear_a_wheelbase_later(params):
    """Every period: a wheel is on the patch exactly while its axle is within [at, at + length) of
    travel (front: the GC's distance; rear: a wheelbase later), and there its friction is scaled
    by mu / road_mu."""
    at, length = 10.0, 5.0
    seen = []
    drive(params, [patch(WHEEL_NAMES, mu=0.3, at=at, length=length)], 1.5, speed=20.0,
          record=lambda v: seen.append((v.distance, tuple(v.env.mu_scale))))
    wb = params.lf + params.lr
    on_front = on_rear = 0
    for s, scale in seen:
        front = at <= s < at + length
        rear = at + wb <= s < at + length + wb
        assert scale == (pytest.approx(0.3 / 0.9) if front else 1.0,) * 2 + (
            pytest.approx(0.3 / 0.9) if rear else 1.0,) * 2, (s, scale)
        on_front, on_rear = on_front + front, on_rear + rear
    assert on_front > 10 and on_rear > 10   # both were on it for several periods


def test_a_patch_on_the_burst_tyre_scales_its_sliding_friction_too(params):
    """The deflated tyre's friction is the road's as well: on a patch of mu 0.45 (half the road's)
    a fully deflated, locked rear-right wheel's longitudinal force halves."""
    def locked_burst(events):
        veh = Vehicle(params, road_mu=0.9)
        veh.reset(speed=20.0)
        veh.start_burst("RR", t_start=0.0, deflation_duration=0.0, mu_long_burst=0.6, mu_trasv_burst=0.6)
        for e in events:
            veh.add_event(e)
        veh.step(Inputs(clutch=1.0, brake_torque=(0.0, 0.0, 0.0, 3000.0)), 0.2)
        gt = veh.ground_truth()
        assert gt.inflation[3] == 0.0 and gt.wheel_speed[3] == 0.0   # deflated and locked
        return gt.long_force[3] / gt.normal_force[3]
    assert locked_burst([patch(("RR",), mu=0.45, trigger=TIME)]) == pytest.approx(0.5 * locked_burst([]), rel=0.02)


# ------------------------------------------------------------------------- side wind

def test_a_side_wind_gust_accelerates_the_car_downwind_by_F_over_m_at_its_onset(params):
    """Right after a step gust starts, the tyres have not yet built side force: the lateral
    acceleration is the wind force over the mass (Newton); the accelerometer reads it too."""
    force = 2000.0
    seen = []
    drive(params, [wind(force, at=0.5)], 0.51, record=lambda v: seen.append(v.ground_truth()))
    before, after = seen[-4], seen[-1]          # t = 0.495 s (no wind yet) and 0.51 s
    assert (before.t, after.t) == (pytest.approx(0.495), pytest.approx(0.51))
    assert abs(before.ay) < 1e-9
    assert after.ay == pytest.approx(force / params.mass, rel=0.1)


def test_a_side_wind_gust_displaces_the_car_downwind_and_mirrors_with_the_wind(params):
    left = drive(params, [wind(2000.0, at=0.5, duration=1.0, rise=0.2)], 2.5)
    right = drive(params, [wind(-2000.0, at=0.5, duration=1.0, rise=0.2)], 2.5)
    calm = drive(params, [wind(0.0)], 2.5)
    assert left.Y > 0.05, left.Y            # downwind: + force pushes to the left
    assert right.Y == pytest.approx(-left.Y, rel=1e-6)
    assert calm.Y == 0.0 and calm.psi == 0.0


def test_a_yaw_moment_alone_turns_the_car_its_way(params):
    ccw = drive(params, [wind(0.0, yaw_moment=2000.0, duration=0.5)], 1.0)
    assert ccw.psi > 0.0 and ccw.r > 0.0 or ccw.psi > 0.001, (ccw.psi, ccw.r)


def test_the_gust_profile_rises_and_falls_with_half_cosines():
    class Car:   # what a handler reads of a vehicle
        events = []
    g = SideWind(wind(1.0, duration=2.0, rise=0.4), Car())
    assert [g.strength(t) for t in (-0.1, 0.0, 0.2, 0.4, 1.0, 1.6, 1.8, 2.0, 2.5)] == pytest.approx(
        [0.0, 0.0, 0.5, 1.0, 1.0, 1.0, 0.5, 0.0, 0.0])
    assert g.strength(0.1) == pytest.approx(0.5 * (1.0 - math.cos(math.pi * 0.25)))
    square = SideWind(wind(1.0, duration=1.0, rise=0.0), Car())
    assert [square.strength(t) for t in (0.0, 0.5, 0.999, 1.0)] == [1.0, 1.0, 1.0, 0.0]


# ------------------------------------------------------------------------- triggers and errors

def test_a_burst_by_position_starts_when_the_car_has_travelled_that_far(params):
    seen = []
    spec = EventSpec("burst", POSITION, 30.0, wheels("RR"), (("mu_long_burst", 0.1), ("mu_trasv_burst", 0.1)))
    drive(params, [spec], 2.0, speed=20.0, record=lambda v: seen.append((v.t, v.distance, v.inflation[3])))
    first = next(i for i, (_, s, _) in enumerate(seen) if s >= 30.0)   # the period in which it starts
    assert all(infl == 1.0 for _, _, infl in seen[:first])
    assert all(infl < 1.0 for _, _, infl in seen[first + 1:])
    assert seen[first][0] == pytest.approx(1.5, abs=0.03)   # 30 m at 20 m/s (coasting: a little slower)


@pytest.mark.parametrize("spec,expected", [
    (EventSpec("tornado", TIME, 1.0), f"event type 'tornado' is unknown (known: {', '.join(EVENT_TYPES)})"),
    (patch(("FL",), mu=1.2), "event friction_patch: field 'mu' = 1.2: must be at most the road's mu = 0.9"),
    (patch(("FL",), mu=0.0), "event friction_patch: field 'mu' = 0.0: must be in [0.05, 1.5]"),
    (patch((), mu=0.5), "event friction_patch: field 'wheels' = (): must be one or more of FL, FR, RL, RR"),
    (EventSpec("friction_patch", TIME, 1.0, wheels("FL"), (("mu", 0.5),)), "field 'length' = None: missing"),
    (EventSpec("friction_patch", TIME, 1.0, wheels("FL"), (("mu", 0.5), ("length", 1.0), ("width", 2.0))),
     "field 'width' = 2.0: no parameter of friction_patch (known: mu, length)"),
    (wind(1e9), "event side_wind: field 'force' = 1000000000.0: must be in [-100000, 100000] N"),
    (wind(100.0, duration=1.0, rise=0.6), "field 'rise' = 0.6: must be at most half the duration (1 s)"),
    (EventSpec("side_wind", TIME, -1.0, wheels(), (("force", 1.0), ("duration", 1.0))),
     "event side_wind: field 'time' = -1.0: must be in [0, 1e+06] s"),
    (EventSpec("burst", TIME, 1.0, wheels("RL", "RR"), (("mu_long_burst", 0.1), ("mu_trasv_burst", 0.1))),
     "event burst: field 'wheels' = ('RL', 'RR'): must be exactly one wheel"),
])
def test_the_plant_refuses_a_bad_event_naming_its_field_and_value(params, spec, expected):
    veh = Vehicle(params, road_mu=0.9)
    with pytest.raises(EventError) as e:
        veh.add_event(spec)
    assert expected in str(e.value)
    assert veh.events == []


def test_every_event_type_has_a_schema_class_with_the_handlers_bounds():
    import json
    schema = json.loads((SCEN / "scenario.schema.json").read_text())
    items = schema["properties"]["events"]["items"]
    assert set(items["discriminator"]["mapping"]) == set(EVENT_TYPES)
    for name, handler in EVENT_TYPES.items():
        ref = items["discriminator"]["mapping"][name].rsplit("/", 1)[1]
        props = schema["$defs"][ref]["properties"]
        for pname, par in handler.PARAMS.items():
            if isinstance(par, Choice):   # a name in the file (its index on the wire)
                assert props[pname]["enum"] == list(par.names), (name, pname)
            else:
                assert par.range.json_schema().items() <= props[pname].items(), (name, pname)


# ------------------------------------------------------------------------- the scenario file and the message

BASE = yaml.safe_load((SCEN / "straight_mu_split_braking.yaml").read_text())


def scenario(**changes):
    d = copy.deepcopy(BASE)
    d.update(changes)
    return d


def test_the_scenario_file_events_reach_the_plant_through_the_message_unchanged():
    d = scenario(burst={"wheel": "RR", "position": 80.0, "mu_long_burst": 0.05, "mu_trasv_burst": 0.05},
                 events=BASE["events"] + [{"type": "side_wind", "time": 1.0, "force": -800.0, "duration": 1.0}])
    sc = parse_scenario(d, "x.yaml", base_dir=SCEN)
    assert [e.type for e in sc.events] == ["burst", "friction_patch", "side_wind"]   # the shorthand first
    burst, ice, gust = sc.events
    assert (burst.trigger, burst.at, burst.param("deflation_duration")) == (POSITION, 80.0, 3.0)   # the default
    assert ice.wheel_names == ("FL", "RL") and ice.param("mu") == 0.15
    assert (gust.param("yaw_moment"), gust.param("rise")) == (0.0, 0.0)
    assert events_from(events_msg(sc.events)) == sc.events


@pytest.mark.parametrize("mutate,expected", [
    (lambda m: setattr(m.events[0], "values", [0.15]), "events[0] ('friction_patch'): fields 'names' and 'values' "
                                                        "have 2 and 1 items"),
    (lambda m: setattr(m.events[0], "values", [math.nan, 1.0]), "events[0] ('friction_patch'): field 'values[0] (mu)' "
                                                                 "= nan: must be finite"),
    (lambda m: setattr(m.events[0], "at", math.inf), "field 'at' = inf: must be finite"),
    (lambda m: setattr(m.events[0], "trigger", 7), "field 'trigger' = 7: must be 0 (time) or 1 (position)"),
    (lambda m: setattr(m.events[0], "names", ["mu", "mu"]), "a parameter is named twice"),
])
def test_a_malformed_events_message_is_refused_naming_the_item_and_field(mutate, expected):
    msg = events_msg(load_scenario(SCEN / "straight_mu_split_braking.yaml").events)
    mutate(msg)
    with pytest.raises(ValueError) as e:
        events_from(msg)
    assert expected in str(e.value)


@pytest.mark.parametrize("events,expected", [
    ([{"type": "friction_patch", "time": 1.0, "wheels": ["FL"], "mu": 0.1}],
     "field 'events[0].length': missing required field"),
    ([{"type": "hail", "time": 1.0}], "field 'events[0].type' = 'hail': must be one of burst, friction_patch, side_wind"),
    ([{"time": 1.0}], "field 'events[0]' = {'time': 1.0}: must be a mapping with a 'type'"),
    ([{"type": "side_wind", "force": 1.0, "duration": 1.0}], "field 'events[0].time' = None: missing: give time [s] or position"),
    ([{"type": "side_wind", "time": 1.0, "position": 2.0, "force": 1.0, "duration": 1.0}],
     "field 'events[0].position' = 2.0: give time (here 1 s) or position, not both"),
    ([{"type": "side_wind", "time": 11.0, "force": 1.0, "duration": 1.0}],
     "field 'events[0].time' = 11.0: must be in [0, 10] s (within end.duration)"),
    ([{"type": "friction_patch", "time": 1.0, "wheels": ["FL", "FL"], "mu": 0.1, "length": 1.0}],
     "field 'events[0].wheels' = ['FL', 'FL']: a wheel is named twice"),
    ([{"type": "friction_patch", "time": 1.0, "wheels": ["FL"], "mu": 0.95, "length": 1.0}],
     "field 'events[0].mu' = 0.95: must be at most the road's mu = 0.9"),
    ([{"type": "side_wind", "time": 1.0, "force": 1.0, "duration": 1.0, "rise": 0.7}],
     "field 'events[0].rise' = 0.7: must be at most half the duration (1 s)"),
    ([{"type": "side_wind", "time": 1.0, "force": 1.0, "duration": 1.0, "wheels": ["FL"]}],
     "field 'events[0].wheels' = ['FL']: unknown key"),
    ([{"type": "burst", "time": 1.0, "wheel": "RR", "mu_long_burst": 0.1, "mu_trasv_burst": 0.1}] * 2,
     "field 'events[1].wheel' = 'RR': that tyre has burst already (one burst per wheel)"),
    ([{"type": "side_wind", "time": 1.0, "force": float("nan"), "duration": 1.0}],
     "field 'events[0].force' = nan: must be finite"),
])
def test_a_bad_event_in_a_scenario_file_is_refused_naming_the_field_and_value(events, expected):
    with pytest.raises(ScenarioError) as e:
        parse_scenario(scenario(events=events), "x.yaml", base_dir=SCEN)
    assert f"x.yaml: {expected}" in str(e.value), str(e.value)


# ------------------------------------------------------------------------- the shipped scenarios, in-process

def test_the_shipped_mu_split_scenario_first_yaws_to_the_high_friction_side():
    sc = load_scenario(SCEN / "straight_mu_split_braking.yaml")
    h = run_scenario(sc, controller="none").history
    braking = (h["t"] > 2.0) & (h["t"] < 3.0)
    assert h["yaw_rate"][braking].min() < -0.05                      # clockwise: to the right (dry) side
    assert h["yaw_rate"][braking].max() < 0.01
    assert np.all(np.abs(h["yaw_rate"][h["t"] < 2.0]) < 0.002)       # on the patch before braking: hardly any


def test_the_shipped_side_wind_scenario_displaces_the_car_downwind():
    sc = load_scenario(SCEN / "straight_side_wind_gust.yaml")
    h = run_scenario(sc, controller="none").history
    gust = (h["t"] > 2.0) & (h["t"] < 3.0)
    assert np.all(np.abs(h["trajectory_error"][h["t"] <= 2.0]) < 1e-9)
    assert h["trajectory_error"][gust].max() > 0.03                  # + = left: downwind of a wind from the right
    assert h["trajectory_error"][gust].min() > -1e-3
