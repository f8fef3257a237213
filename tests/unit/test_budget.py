"""The friction budget of a burst scenario (iesp_scenario.budget) against a hand calculation."""
from pathlib import Path

import pytest

from iesp_scenario.budget import friction_budget, tightest_curvature
from iesp_scenario.scenario import ScenarioError, load_scenario, parse_scenario
import yaml

ROOT = Path(__file__).resolve().parents[2]
HEADLINE = ROOT / "scenarios" / "paper_bend100_rr_burst_iesp.yaml"


def test_headline_case_by_hand():
    # the saloon (config/saloon.yaml): m 1500 kg, lf 1.084, lr 1.625 (l 2.709), h 0.55 m, tracks
    # 1.552 / 1.551 m; roll stiffness (spring + 2 x bar in series with the 200 kN/m tyre, 0.5 t^2 k):
    # front 0.5 * 1.552^2 * 66200 * 2e5 / 266200 = 59901 N m/rad, rear 0.5 * 1.551^2 * 34200 * 2e5 / 234200
    # = 35129 N m/rad: 63.03 % of the transfer at the front.
    # 95 km/h = 26.3889 m/s on R 100 m: a_y = 6.9637 m/s^2; m a_y h = 5745.1 N m;
    # front transfer 5745.1 * 0.6303 / 1.552 = 2333.3 N, rear 5745.1 * 0.3697 / 1.551 = 1369.3 N.
    # Static: front 1500 g 1.625 / 2.709 / 2 = 4411.9 N per wheel, rear 2943.1 N per wheel.
    # Right bend: the left wheels outer. RR (inner rear): 2943.1 - 1369.3 = 1573.8 N on mu 0.05.
    b = friction_budget(load_scenario(HEADLINE))
    assert b.curvature == pytest.approx(-0.01) and b.lateral_acceleration == pytest.approx(6.9637, rel=1e-4)
    assert b.loads == pytest.approx((4411.9 + 2333.3, 4411.9 - 2333.3, 2943.1 + 1369.3, 2943.1 - 1369.3), rel=2e-4)
    assert b.mu == (0.9, 0.9, 0.9, 0.05)
    assert b.demand == pytest.approx(1500 * 6.9637, rel=1e-4)                          # 10445.6 N
    assert b.grip == pytest.approx(0.9 * (1500 * 9.80665 - 1573.8) + 0.05 * 1573.8, rel=2e-4)   # 11901 N
    assert b.ratio == pytest.approx(10445.6 / 11901.3, rel=3e-4)                       # 0.878: within
    # the rear axle must give 1.084 / 2.709 of it, 4179.8 N, from 0.9 * 4312.4 + 0.05 * 1573.8 = 3959.9 N
    assert b.demand_rear == pytest.approx(4179.8, rel=2e-4) and b.grip_rear == pytest.approx(3959.9, rel=2e-4)
    assert b.ratio_rear > 1.0 > b.ratio_front


def test_the_burst_wheel_side_and_the_road_mu_and_a_straight():
    data = yaml.safe_load(HEADLINE.read_text())
    data["burst"]["wheel"] = "RL"                 # the outer rear: more load on the burst tyre
    outer = friction_budget(parse_scenario(data, "x", HEADLINE.parent))
    inner = friction_budget(load_scenario(HEADLINE))
    assert outer.grip < inner.grip and outer.grip_rear < inner.grip_rear and outer.demand == inner.demand
    data["road"]["mu"] = 0.45                     # half the grip of the sound tyres
    wet = friction_budget(parse_scenario(data, "x", HEADLINE.parent))
    assert wet.grip == pytest.approx(0.45 * (1500 * 9.80665 - wet.loads[2]) + 0.05 * wet.loads[2], rel=1e-9)
    assert wet.ratio > 1.0                          # 0.71 g on a 0.45 road: lost on physical grounds
    data["trajectory"]["segments"] = [{"kind": "straight", "length": 100.0},
                                      {"kind": "lateral_shift", "length": 120.0, "offset": -3.0},
                                      {"kind": "straight", "length": 500.0}]
    straight = parse_scenario(data, "x", HEADLINE.parent)
    # 8 d / L^2 (the expansion's clothoids solve the offset exactly: within 0.1 %)
    assert abs(tightest_curvature(straight)) == pytest.approx(8 * 3.0 / 120.0 ** 2, rel=1e-3)
    assert friction_budget(straight, speed=30.0).lateral_acceleration == pytest.approx(
        900 * abs(tightest_curvature(straight)), rel=1e-12)
    data["burst"] = None
    with pytest.raises(ScenarioError, match="field 'burst'"):
        friction_budget(parse_scenario(data, "x", HEADLINE.parent))


def test_holdable_speed_is_where_the_worst_ratio_reaches_one():
    from iesp_scenario.budget import friction_budget, holdable_speed
    sc = load_scenario(HEADLINE)
    v = holdable_speed(sc)
    assert 0.0 < v < sc.initial_speed                     # the rear axle (ratio 1.056) asks to slow down
    worst = lambda s: max((b := friction_budget(sc, s)).ratio, b.ratio_front, b.ratio_rear)
    assert worst(v) <= 1.0 < worst(v + 2e-3)
