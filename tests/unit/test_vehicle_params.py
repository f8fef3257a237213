"""Parameter file loading and validation of iesp_vehicle_sim."""
import dataclasses
import json
import math
from pathlib import Path

import pytest
import yaml

from iesp_vehicle_sim.params import (ROAD_CONDITIONS, PacejkaCoefficients, ParameterError, RoadCurves,
                                     load_vehicle_params)

SALOON = Path(__file__).resolve().parents[2] / "src" / "iesp_vehicle_sim" / "config" / "saloon.yaml"


def _variant(tmp_path, edit):
    data = yaml.safe_load(SALOON.read_text())
    edit(data)
    path = tmp_path / "car.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_saloon_loads():
    p = load_vehicle_params(SALOON)
    assert 1400.0 <= p.mass <= 1600.0
    assert p.wheelbase == pytest.approx(2.709)
    assert set(p.roads) == set(ROAD_CONDITIONS)
    assert p.roads["dry"].alpha_peak == pytest.approx(math.radians(8.5))
    kf, kr = p.roll_stiffness()
    assert 0.5 < kf / (kf + kr) < 0.75


def _expect(tmp_path, edit, field, value_text=None):
    path = _variant(tmp_path, edit)
    with pytest.raises(ParameterError) as exc:
        load_vehicle_params(path)
    msg = str(exc.value)
    assert str(path) in msg and f"'{field}'" in msg, msg
    if value_text is not None:
        assert value_text in msg, msg
    return msg


def test_missing_field(tmp_path):
    msg = _expect(tmp_path, lambda d: d["body"].pop("mass"), "body.mass")
    assert "missing" in msg


def test_missing_section(tmp_path):
    _expect(tmp_path, lambda d: d.pop("brakes"), "brakes")


def test_nan(tmp_path):
    _expect(tmp_path, lambda d: d["suspension"].__setitem__("spring_front", float("nan")),
            "suspension.spring_front", "nan")


def test_negative_mass(tmp_path):
    msg = _expect(tmp_path, lambda d: d["body"].__setitem__("mass", -1500.0), "body.mass", "-1500")
    assert "> 0" in msg


def test_non_numeric(tmp_path):
    _expect(tmp_path, lambda d: d["wheel"].__setitem__("radius", "0.31 m"), "wheel.radius", "0.31 m")
    _expect(tmp_path, lambda d: d["wheel"].__setitem__("radius", True), "wheel.radius")


def test_wheelbase_mismatch(tmp_path):
    _expect(tmp_path, lambda d: d["body"].__setitem__("lf", 1.2), "body.wheelbase", "2.709")


def test_road_curve_errors(tmp_path):
    _expect(tmp_path, lambda d: d["tyre"]["roads"]["wet"].__setitem__("mu_slide_long", 0.9),
            "tyre.roads.wet.mu_slide_long")
    _expect(tmp_path, lambda d: d["tyre"]["roads"].pop("ice"), "tyre.roads.ice")
    _expect(tmp_path, lambda d: d["tyre"]["roads"]["dry"].__setitem__("sigma_peak", 1.5),
            "tyre.roads.dry.sigma_peak")


def test_driven_axle(tmp_path):
    _expect(tmp_path, lambda d: d["powertrain"].__setitem__("driven_axle", "4WD"), "powertrain.driven_axle", "4WD")


def test_unreadable_file(tmp_path):
    with pytest.raises(ParameterError, match="cannot read"):
        load_vehicle_params(tmp_path / "nope.yaml")


def _set(section, key, value):
    """An edit setting ``section`` (dotted) ``.key`` to ``value``."""
    def edit(data):
        d = data
        for part in section.split("."):
            d = d[part]
        d[key] = value
    return edit


# one mutation per kind of rule: (section, key, value, the message's value, the rule's words)
RULES = [
    ("body", "inertia_yaw", 0.0, "0.0", "must be > 0"),
    ("body", "drag_area", -0.1, "-0.1", "must be >= 0"),
    ("powertrain", "awd_front_share", 1.5, "1.5", "must be in [0, 1]"),
    ("tyre.roads.snow", "sigma_peak", 0.0, "0.0", "must be in (0, 1)"),
    ("powertrain", "driveline_efficiency", 0.0, "0.0", "must be in (0, 1]"),
    ("burst", "rolling_resistance_factor", 0.5, "0.5", "must be >= 1"),
    ("tyre.roads.dry", "alpha_peak_deg", 45.0, "45.0", "must be in (0, 45) deg"),
    ("tyre.pacejka", "p_cx1", 2.0, "2.0", "must be in (0, 2)"),
    ("tyre.pacejka", "r_ey1", 1.5, "1.5", "must be <= 1"),
    ("tyre.pacejka", "p_ky1", 21.92, "21.92", "must be < 0 (ISO 8855: the side force opposes the slip angle)"),
    ("tyre.pacejka", "r_bx2", float("inf"), "inf", "must be finite"),
    ("suspension", "spring_rear", "24200 N/m", "'24200 N/m'", "must be a number"),
    ("tyre", "nominal_load", "4e3", "'4e3'", "must be a number (YAML reads 4e3 as text: write 4.0e+3)"),
    ("tyre", "nominal_load", "3.68e3", "'3.68e3'", "must be a number (YAML reads 3.68e3 as text: write 3.68e+3)"),
    ("body", "cg_height", 1.6, "1.6", "must be below the track width"),
    ("body", "wheelbase", 2.8, "2.8", "must equal lf + lr = 2.7090 m within 1 mm"),
    ("tyre.roads.ice", "mu_slide_trasv", 0.045, "0.045", "must be < mu_peak_trasv = 0.045"),
    ("tyre.roads.dry", "mu_slide_long", 0.05, "0.05", "gives no valid tyre curve: sliding value 0.05 too low"),
    ("powertrain", "driven_axle", "fwd", "'fwd'", "must be one of FWD, RWD, AWD"),
    ("tyre", "pacejka", [1.0], "[1.0]", "must be a mapping"),
]


@pytest.mark.parametrize("section,key,value,shown,why", RULES, ids=[f"{s}.{k}" for s, k, *_ in RULES])
def test_each_kind_of_rule_names_file_field_and_value(tmp_path, section, key, value, shown, why):
    msg = _expect(tmp_path, _set(section, key, value), f"{section}.{key}")
    assert f"car.yaml: field '{section}.{key}' = {shown}: {why}" in msg, msg


def test_a_long_value_is_excerpted(tmp_path):
    msg = _expect(tmp_path, _set("wheel", "radius", "x" * 5000), "wheel.radius")
    assert "... (5000 characters)" in msg and len(msg) < 400, msg


@pytest.mark.parametrize("section,key", [("", "colour"), ("body", "mas"), ("tyre.roads", "gravel"),
                                         ("tyre.roads.wet", "alpha_peak"), ("tyre.pacejka", "p_hx1")])
def test_an_unknown_key_is_refused_naming_it_and_the_allowed_keys(tmp_path, section, key):
    def edit(data):
        d = data
        for part in filter(None, section.split(".")):
            d = d[part]
        d[key] = 1.0
    field = f"{section}.{key}" if section else key
    msg = _expect(tmp_path, edit, field, "= 1.0: unknown key (allowed: ")
    if section == "body":
        assert "lf, lr, mass," in msg, msg


def test_several_problems_are_listed_one_per_line(tmp_path):
    def edit(data):
        data["body"]["mass"] = -1.0
        data["brakes"].pop("time_constant")
    msg = _expect(tmp_path, edit, "body.mass")
    assert msg.splitlines()[1].endswith("field 'brakes.time_constant': missing required field"), msg


def test_the_name_defaults_to_the_stem_and_must_be_text(tmp_path):
    path = _variant(tmp_path, lambda d: d.pop("name"))
    assert load_vehicle_params(path).name == "car"
    _expect(tmp_path, lambda d: d.__setitem__("name", 7), "name", "= 7: must be a string")


def test_every_shipped_car_file_gives_the_same_params_as_the_hand_written_loader():
    """tests/data/vehicle_params_reference.json: ``dataclasses.asdict`` of each shipped car file as
    the hand-written loader (before the pydantic models, commit c64acd2) loaded it."""
    reference = json.loads((Path(__file__).resolve().parents[1] / "data" / "vehicle_params_reference.json").read_text())
    shipped = sorted(p.name for p in SALOON.parent.glob("*.yaml") if "body" in yaml.safe_load(p.read_text()))
    assert shipped == sorted(reference) == ["saloon.yaml"]
    for name in shipped:
        p = load_vehicle_params(SALOON.parent / name)
        got = dataclasses.asdict(p)
        assert got.pop("source") == SALOON.parent / name
        # the optional sections added after the reference (issue 18): steering.ratio, the body outline
        added = {k: got.pop(k) for k in ("steering_ratio", "body_width", "body_length", "front_overhang")}
        assert added == {"steering_ratio": 16.0, "body_width": 1.82, "body_length": 4.765, "front_overhang": 0.925}
        want = dict(reference[name])
        want.pop("source")
        assert got == want   # exact floats (JSON round-trips them)
        assert all(type(got[k]) is type(want[k]) for k in want)
        assert all(isinstance(c, RoadCurves) for c in p.roads.values())
        assert isinstance(p.pacejka, PacejkaCoefficients)


def test_the_json_schema_has_every_section_with_units_and_bounds(capsys):
    from iesp_vehicle_sim.params import main
    assert main(["--schema", str(SALOON)]) == 0
    out = capsys.readouterr().out
    s = json.loads(out[:out.rindex("}") + 1])
    assert set(s["required"]) == {"body", "suspension", "wheel", "tyre", "powertrain", "brakes", "burst"}
    mass = s["$defs"]["Body"]["properties"]["mass"]
    assert mass["description"] == "total mass [kg]" and mass["exclusiveMinimum"] == 0.0
    assert s["$defs"]["Body"]["additionalProperties"] is False
    assert out.rstrip().endswith(f"{SALOON}: ok")
