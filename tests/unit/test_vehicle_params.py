"""Parameter file loading and validation of iesp_vehicle_sim."""
import math
from pathlib import Path

import pytest
import yaml

from iesp_vehicle_sim.params import ROAD_CONDITIONS, ParameterError, load_vehicle_params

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
