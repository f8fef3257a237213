"""The ECUs' own calibration blocks must match the saloon they are calibrated for.

An ECU does not read the plant's parameter file (it is calibrated), so ``vehicle:`` in
src/iesp_abs/config/abs.yaml and src/iesp_controller/config/iesp.yaml repeat the car's figures.
These tests keep them from drifting from src/iesp_vehicle_sim/config/saloon.yaml.

Tolerances (relative): 2 % for measured quantities (mass, geometry, CG height, rolling radius):
what a calibration from weighing and measuring the car gets; 5 % for the roll stiffness ratio
K_rollF/K_rollR, a derived figure (springs, bars and tyres, ``VehicleParams.roll_stiffness()``);
1 % for the brake actuator limits, which are a data-sheet value: the ABS must not ask for more
than the actuator gives (its modulator's Demand input is request / max_torque).
"""
from pathlib import Path

import pytest
import yaml

from iesp_vehicle_sim.params import load_vehicle_params

ROOT = Path(__file__).resolve().parents[2] / "src"
SALOON = load_vehicle_params(ROOT / "iesp_vehicle_sim" / "config" / "saloon.yaml")
ABS_YAML = ROOT / "iesp_abs" / "config" / "abs.yaml"
IESP_YAML = ROOT / "iesp_controller" / "config" / "iesp.yaml"

MEASURED, DERIVED, DATASHEET = 0.02, 0.05, 0.01


def plant_vehicle(p=SALOON):
    """The saloon's figures under the ECUs' ``vehicle:`` key names, with a tolerance each."""
    kf, kr = p.roll_stiffness()
    return {"mass": (p.mass, MEASURED), "lf": (p.lf, MEASURED), "lr": (p.lr, MEASURED),
            "track_front": (p.track_front, MEASURED), "track_rear": (p.track_rear, MEASURED),
            "h_g": (p.cg_height, MEASURED), "wheel_radius": (p.wheel_radius, MEASURED),
            "k_roll_ratio": (kf / kr, DERIVED)}


def vehicle_block(path):
    with open(path) as f:
        return yaml.safe_load(f)["vehicle"]


@pytest.mark.parametrize("key", list(plant_vehicle()))
def test_abs_vehicle_matches_saloon(key):
    want, tol = plant_vehicle()[key]
    assert vehicle_block(ABS_YAML)[key] == pytest.approx(want, rel=tol), key


@pytest.mark.parametrize("key", list(plant_vehicle()))
def test_iesp_vehicle_matches_saloon(key):
    want, tol = plant_vehicle()[key]
    assert vehicle_block(IESP_YAML)[key] == pytest.approx(want, rel=tol), key


def test_abs_brake_limits_match_actuators():
    with open(ABS_YAML) as f:
        br = yaml.safe_load(f)["brakes"]
    p = SALOON
    want = [p.brake_max_torque_front] * 2 + [p.brake_max_torque_rear] * 2
    assert br["max_torque"] == pytest.approx(want, rel=DATASHEET)
    # full pedal must be able to lock every wheel on the best road (else the ABS is never needed)
    l = p.lf + p.lr
    mu_best = max(r.mu_peak_long for r in p.roads.values())
    assert br["pedal_torque"] > mu_best * p.mass * 9.80665 * p.wheel_radius
    assert br["mu_lock"] >= mu_best - 0.1
    assert l == pytest.approx(p.wheelbase)
