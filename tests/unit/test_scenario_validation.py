"""Scenario files: the shipped ones load; mistakes are refused naming file, field and value."""
import copy
from pathlib import Path

import pytest
import yaml

from iesp_common.config import config_file
from iesp_scenario.scenario import ScenarioError, load_scenario, parse_scenario

SCEN = Path(__file__).resolve().parents[2] / "scenarios"
BASE = yaml.safe_load((SCEN / "paper_bend100_rr_burst_iesp.yaml").read_text())


@pytest.mark.parametrize("path", sorted(SCEN.glob("*.yaml")), ids=lambda p: p.name)
def test_shipped_scenarios_load(path):
    sc = load_scenario(path)
    assert sc.trajectory().length > 100.0
    assert sc.n_periods * sc.control_period == pytest.approx(sc.duration)


def test_paper_example_fields():
    sc = load_scenario(SCEN / "paper_bend100_rr_burst_iesp.yaml")
    (burst,) = sc.events
    assert burst.type == "burst" and burst.wheel_names == ("RR",) and (burst.trigger, burst.at) == ("time", 6.0)
    assert burst.param("mu_long_burst") == 0.05 and burst.param("deflation_duration") == 3.0
    assert sc.road_mu == 0.9 and sc.controller == "iesp"
    assert sc.lane_width == 3.5   # the default of road.lane_width
    assert sc.initial_speed * 3.6 == pytest.approx(95.0, abs=1e-3)
    assert sc.trajectory().curvature(200.0) == pytest.approx(-0.01)  # a RIGHT bend


def _bad(mutate):
    d = copy.deepcopy(BASE)
    mutate(d)
    with pytest.raises(ScenarioError) as e:
        parse_scenario(d, source="bad.yaml", base_dir=SCEN)
    return str(e.value)


@pytest.mark.parametrize("mutate, field, words", [
    (lambda d: d["burst"].update(wheel="RX"), "burst.wheel", "FL, FR, RL, RR"),
    (lambda d: d["burst"].update(mu_long_burst=0.0), "burst.mu_long_burst", "[0.01, 1.5]"),
    (lambda d: d["burst"].update(time=25.0), "burst.time", "[0, 20]"),
    (lambda d: d["burst"].update(whee="RR"), "burst.whee", "unknown key"),
    (lambda d: d.update(controler="iesp"), "controler", "unknown key"),
    (lambda d: d.update(controller="espx"), "controller", "package"),
    (lambda d: d.update(initial_speed="fast"), "initial_speed", "number"),
    (lambda d: d.update(initial_speed=True), "initial_speed", "number"),
    (lambda d: d["road"].update(mu=-0.1), "road.mu", "[0.05, 1.5]"),
    (lambda d: d["road"].update(condition="gravel"), "road.condition", "dry"),
    (lambda d: d["road"].update(lane_width=1.5), "road.lane_width", "[2, 20]"),
    (lambda d: d["road"].update(lane_width=1.7), "road.lane_width", "[2, 20]"),
    (lambda d: d["road"].update(lane_width=25.0), "road.lane_width", "[2, 20]"),
    (lambda d: d["car"].update(params_file="nope.yaml"), "car.params_file", "no such"),
    (lambda d: d["car"].update(max_engine_torque=float("nan")), "car.max_engine_torque", "finite"),
    (lambda d: d["trajectory"]["segments"][1].update(radius=0.5), "trajectory.segments[1].radius", ">= 2 m"),
    (lambda d: d["trajectory"]["segments"][1].update(curvature=0.01), "trajectory.segments[1]", "exactly one"),
    (lambda d: d["trajectory"]["segments"][0].update(kind="spiral"), "trajectory.segments[0].kind", "lateral_shift"),
    (lambda d: d["trajectory"]["segments"][0].update(length=-3), "trajectory.segments[0].length", "(0,"),
    (lambda d: d["trajectory"].update(segments=[]), "trajectory.segments", "non-empty"),
    (lambda d: d.update(control_period=0.0055), "control_period", "whole multiple"),
    (lambda d: d["end"].update(duration=20.002), "end.duration", "whole number"),
    (lambda d: d.pop("end"), "end", "missing"),
    (lambda d: d.update(seed=-1), "seed", "[0, 4294967295]"),
    (lambda d: d.update(pedals={"schedule": [[2.0, 0.1, 0.0], [1.0, 0.1, 0.0]]}), "pedals.schedule[1][0]", "non-decreasing"),
    (lambda d: d.update(pedals={"schedule": [[0.0, 1.5, 0.0]]}), "pedals.schedule[0][1]", "[0, 1]"),
    (lambda d: d["pedals"]["speed_holder"].update(after="coast"), "pedals.speed_holder.after", "schedule, hold"),
])
def test_mistakes_name_file_field_value_and_reason(mutate, field, words):
    msg = _bad(mutate)
    assert msg.startswith("bad.yaml: field '" + field + "'"), msg
    assert words in msg, msg


def test_file_errors_name_the_file(tmp_path):
    p = tmp_path / "broken.yaml"
    p.write_text("car: [unclosed\n")
    with pytest.raises(ScenarioError, match="broken.yaml: not valid YAML"):
        load_scenario(p)
    with pytest.raises(ScenarioError, match="missing.yaml: cannot read"):
        load_scenario(tmp_path / "missing.yaml")
    p.write_text("- just a list\n")
    with pytest.raises(ScenarioError, match="must be a mapping"):
        load_scenario(p)


def test_engine_torque_override_reaches_the_plant_params():
    d = copy.deepcopy(BASE)
    d["car"]["max_engine_torque"] = 200.0
    sc = parse_scenario(d, source="x.yaml", base_dir=SCEN)
    assert sc.vehicle_params().max_engine_torque == 200.0


def test_matrix_generator(tmp_path):
    import importlib.util
    spec = importlib.util.spec_from_file_location("generate_matrix", SCEN / "generate_matrix.py")
    gm = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gm)
    files = gm.generate(tmp_path)
    names = {f.stem for f in files}
    assert "bend100_95kmh_rr_mu0.05_iesp" in names and "bend100_95kmh_rr_mu0.05_none" in names
    assert {n.split("_")[0] for n in names} == {"straight", "bend100", "bend50"}
    assert len({n.split("_")[3] for n in names}) == 5  # mu 0.8 .. 0.05
    for f in files[::37]:
        load_scenario(f)


def test_the_committed_json_schema_is_the_generated_one():
    """scenarios/scenario.schema.json (what editors check the files with) is not out of date:
    regenerate it with `python -m iesp_scenario.scenario --schema > scenarios/scenario.schema.json`."""
    import json
    from iesp_scenario.scenario import schema
    assert json.loads((SCEN / "scenario.schema.json").read_text()) == schema()


def test_the_schema_names_each_field_with_its_unit_and_bounds():
    import json
    s = json.loads((SCEN / "scenario.schema.json").read_text())
    top = s["properties"]
    assert s["additionalProperties"] is False and s["title"] == "IESP scenario"
    assert "[m/s]" in top["initial_speed"]["description"]
    assert top["integration_step"]["minimum"] == 1e-5 and "[s]" in top["integration_step"]["description"]
    assert top["seed"]["maximum"] == 2**32 - 1
    burst = s["$defs"]["Burst"]["properties"]
    assert burst["mu_long_burst"]["minimum"] == 0.01 and burst["mu_long_burst"]["description"]
    segments = s["$defs"]["TrajectoryModel"]["properties"]["segments"]
    assert segments["items"]["discriminator"]["propertyName"] == "kind"
    assert set(segments["items"]["discriminator"]["mapping"]) == {"straight", "arc", "clothoid", "lateral_shift"}
    for name, d in [("<top>", s)] + list(s["$defs"].items()):
        for field, f in d["properties"].items():
            assert f.get("description") or field == "kind", f"{name}.{field} has no description"


@pytest.mark.parametrize("path", sorted(SCEN.glob("*.yaml")), ids=lambda p: p.name)
def test_shipped_scenarios_name_the_schema_on_their_first_line(path):
    assert path.read_text().splitlines()[0] == "# yaml-language-server: $schema=scenario.schema.json"


def test_the_bounds_the_nodes_enforce_are_the_schemas():
    """One definition: the plant and the ECUs read iesp_common.limits, and so does the schema."""
    from iesp_common import limits
    from iesp_scenario.scenario import schema
    s = schema()
    top, defs = s["properties"], s["$defs"]
    for field, r in (("integration_step", limits.INTEGRATION_STEP), ("control_period", limits.CONTROL_PERIOD),
                     ("initial_speed", limits.INITIAL_SPEED), ("seed", limits.SEED)):
        assert (top[field]["minimum"], top[field]["maximum"]) == (r.lo, r.hi), field
    assert (defs["Road"]["properties"]["mu"]["minimum"], defs["Road"]["properties"]["mu"]["maximum"]) == \
        (limits.ROAD_MU.lo, limits.ROAD_MU.hi)
    for field, r in (("mu_long_burst", limits.BURST_MU), ("mu_trasv_burst", limits.BURST_MU),
                     ("deflation_duration", limits.DEFLATION_DURATION)):
        f = defs["Burst"]["properties"][field]
        assert (f["minimum"], f["maximum"]) == (r.lo, r.hi), field
    core = Path(__file__).resolve().parents[2] / "src" / "iesp_vehicle_sim" / "iesp_vehicle_sim"
    plant = (core / "plant_node.py").read_text() + (core / "events.py").read_text()   # node + event handlers
    for name in ("ROAD_MU", "INTEGRATION_STEP", "CONTROL_PERIOD", "INITIAL_SPEED", "BURST_MU", "DEFLATION_DURATION",
                 "SEED", "MAX_ENGINE_TORQUE"):
        assert f"limits.{name}" in plant, name


def test_a_number_written_1e_3_is_explained():
    d = copy.deepcopy(BASE)
    d["integration_step"] = "1e-3"
    with pytest.raises(ScenarioError, match=r"write 1\.0e-3"):
        parse_scenario(d, source="x.yaml", base_dir=SCEN)


def test_several_problems_are_listed_one_per_line():
    d = copy.deepcopy(BASE)
    d["road"]["mu"] = 7.0
    d["initial_speed"] = -1.0
    lines = _bad_lines(d)
    assert lines == ["bad.yaml: field 'road.mu' = 7.0: must be in [0.05, 1.5]",
                     "bad.yaml: field 'initial_speed' = -1.0: must be in [0, 120] m/s"], lines


def test_a_default_name_from_an_odd_file_name_is_a_safe_name(tmp_path):
    p = tmp_path / "my scenario (v2).yaml"
    p.write_text((SCEN / "bend100_no_burst.yaml").read_text().replace("name: bend100_no_burst\n", ""))
    assert load_scenario(p).name == "my_scenario__v2_"


def _bad_lines(d):
    with pytest.raises(ScenarioError) as e:
        parse_scenario(d, source="bad.yaml", base_dir=SCEN)
    return str(e.value).splitlines()


def test_a_lane_narrower_than_the_car_is_refused_and_a_wider_one_is_kept(tmp_path):
    """road.lane_width must exceed the car's width over the tyres, 2 x VehicleParams.half_width:
    a 2.2 m lane holds the saloon (1.552 + 0.205 = 1.757 m) but not a car of 2.1 m tracks
    (2.1 + 0.205 = 2.305 m); the metrics' lane edge is lane_width / 2 - half_width."""
    from iesp_scenario import metrics
    d = copy.deepcopy(BASE)
    d["road"]["lane_width"] = 2.2
    sc = parse_scenario(d, source="ok.yaml", base_dir=SCEN)
    assert sc.lane_width == 2.2
    assert sc.run_metrics()._acc[metrics._EDGE] == pytest.approx(1.1 - 0.5 * (1.552 + 0.205), abs=1e-12)
    car = yaml.safe_load(config_file("iesp_vehicle_sim", "saloon.yaml").read_text())
    car["body"].update(track_front=2.1, track_rear=2.1)
    (tmp_path / "wide.yaml").write_text(yaml.safe_dump(car))
    d["car"]["params_file"] = str(tmp_path / "wide.yaml")
    with pytest.raises(ScenarioError) as e:
        parse_scenario(d, source="bad.yaml", base_dir=SCEN)
    assert str(e.value).startswith("bad.yaml: field 'road.lane_width' = 2.2: must exceed the car's width over "
                                   "the tyres, 2.305 m"), str(e.value)
