"""The estimation-vs-control diagnostic mode: a controller given the true slip angle, speed and burst
wheel (iesp_common.signals.Truth) uses exactly them; without them it is unchanged; it is refused
for a controller that does not take them, and in graph mode."""
import math
from pathlib import Path

import numpy as np
import pytest

from iesp_common import controllers
from iesp_common.signals import DriverInput, EspCommand, EspDiagnostics, Sensors, Truth
from iesp_controller.iesp import Iesp
from iesp_controller.linear_esc import LinearEsc
from iesp_controller.pipeline import load_config
from iesp_scenario.scenario import ScenarioError, load_scenario
from iesp_tools import inprocess
from iesp_tools.inprocess import run_scenario
from iesp_vehicle_sim.model import Inputs, Vehicle

ROOT = Path(__file__).resolve().parents[2]
SMOKE = ROOT / "campaigns" / "smoke_base.yaml"
DT = 0.005
R_W = 0.31


def inputs(v=25.0, yaw=-0.2, ay=-5.0):
    """A car in a right bend at about v m/s: wheels rolling at v (axle track terms left out)."""
    return (Sensors(yaw_rate=yaw, ax=0.0, ay=ay, wheel_speeds=(v / R_W,) * 4, road_wheel_angle=-0.03),
            DriverInput(road_wheel_angle=-0.03))


@pytest.mark.parametrize("make", [Iesp, LinearEsc])
def test_truth_replaces_the_estimated_speed_slip_angle_and_faulty_wheel(make):
    ctl = make()
    s, d = inputs()
    for _ in range(40):                      # the estimators settle on a sound car
        _, est = ctl.step(s, d, DT)
    assert not any(f.startswith("tyre_fault") for f in est.flags)
    truth = Truth(beta=0.0523, speed=31.25, burst_wheel=3)
    _, diag = ctl.step(s, d, DT, truth=truth)
    assert diag.v_est == 31.25 and diag.beta_est == 0.0523          # exactly the true values
    assert est.v_est != pytest.approx(31.25, abs=1.0)                # and not what it estimated
    assert diag.e_beta == 0.0523 - diag.beta_ref
    assert "tyre_fault_3" in diag.flags and ctl.fault_latched      # the true burst wheel, latched
    # the reference is that of the true speed: the same as a controller whose estimate is 31.25 m/s
    other = make()
    s2, _ = inputs(v=31.25)
    for _ in range(40):
        _, at_v = other.step(s2, d, DT)
    assert at_v.v_est == pytest.approx(31.25, rel=1e-3)
    assert diag.psi_dot_ref == pytest.approx(at_v.psi_dot_ref, rel=2e-3)


def test_no_truth_is_the_default_bit_for_bit_and_truth_is_per_call():
    a, b, c = Iesp(), Iesp(), Iesp()
    for k in range(200):
        s, d = inputs(v=25.0 + 0.01 * k, yaw=-0.2 - 0.001 * k)
        ra = a.step(s, d, DT)
        rb = b.step(s, d, DT, truth=None)
        # c: the true values for 50 ticks (no burst: the speed estimator runs on the same wheels)
        rc = c.step(s, d, DT, truth=Truth(beta=0.01, speed=25.0, burst_wheel=-1) if 50 <= k < 100 else None)
        assert ra == rb
        if 50 <= k < 100:
            assert rc[1].beta_est == 0.01 and rc[1].v_est == 25.0
        else:
            assert rc[1].v_est == ra[1].v_est        # back to its own estimate (that never stopped)


def test_a_pipeline_without_fault_detector_gets_no_burst_wheel():
    cfg = load_config()
    cfg.pop("fault_detector")
    ctl = Iesp(cfg)
    s, d = inputs()
    _, diag = ctl.step(s, d, DT, truth=Truth(beta=0.0, speed=25.0, burst_wheel=2))
    assert not any(f.startswith("tyre_fault") for f in diag.flags) and not ctl.fault_latched
    assert diag.v_est == 25.0


def test_burst_wheel_of_the_plant_is_minus_one_until_the_burst_starts():
    sc = load_scenario(SMOKE)                     # RR burst at 1 s
    veh = Vehicle(sc.vehicle_params(), road_mu=sc.road_mu, road=sc.road_condition, dt=sc.integration_step)
    veh.reset(speed=sc.initial_speed)
    for spec in sc.events:
        veh.add_event(spec)
    seen = []
    for _ in range(300):
        seen.append((round(veh.t, 6), veh.burst_wheel))
        veh.step(Inputs(), DT)
    assert {w for t, w in seen if t < 1.0} == {-1} and {w for t, w in seen if t > 1.0} == {3}


def test_run_scenario_in_truth_mode_gives_the_controller_the_ground_truth():
    sc = load_scenario(SMOKE)
    res = run_scenario(sc, truth=True)
    h = res.history
    # every period the true slip angle (the history's beta is the metrics' unwrapped one: rounding)
    assert np.max(np.abs(h["beta_est"] - h["beta"])) < 1e-12
    normal = run_scenario(sc)
    assert np.max(np.abs(normal.history["beta_est"] - normal.history["beta"])) > 1e-4
    assert normal.summary != res.summary                      # the truth reached the control


class _NoTruth:
    """A plug-in controller from scratch, without truth support."""
    def step(self, sensors, driver, dt):
        return EspCommand(), EspDiagnostics()

    def reset(self):
        pass


def test_truth_mode_refuses_a_controller_that_does_not_take_it(monkeypatch):
    assert controllers.supports_truth(Iesp()) and controllers.supports_truth(LinearEsc)
    assert not controllers.supports_truth(_NoTruth())
    monkeypatch.setattr(controllers, "make_controller", lambda name, cfg=None: _NoTruth())
    sc = load_scenario(SMOKE)
    with pytest.raises(ScenarioError, match=r"smoke_base.yaml: field 'controller' = 'iesp': _NoTruth does not take "
                                            r"the true states"):
        run_scenario(sc, truth=True)
    assert run_scenario(sc).summary.duration == pytest.approx(4.0)    # without truth it runs as before


def test_inprocess_cli_truth_flag(capsys):
    assert inprocess.main([str(SMOKE), "--truth", "--json"]) == 0
    out = capsys.readouterr().out
    assert '"truth": true' in out
    assert not math.isnan(float(out.split('"max_abs_beta_deg":')[1].split(",")[0]))


def test_truth_report_classes_each_spin_and_finds_the_points_no_controller_holds():
    from iesp_tools.campaign_truth import classify, lost_points
    rows = lambda spins: {f"p{i}_{c}": {"name": f"p{i}_{c}", "controller": c, "spin": s}
                          for (i, c), s in spins.items()}
    est = rows({(0, "iesp"): 1, (0, "linear"): 1, (1, "iesp"): 1, (1, "linear"): 0, (2, "iesp"): 0, (2, "linear"): 0})
    tru = rows({(0, "iesp"): 1, (0, "linear"): 1, (1, "iesp"): 0, (1, "linear"): 0, (2, "iesp"): 1, (2, "linear"): 0})
    assert classify(est, tru) == {"p0_iesp": "control", "p0_linear": "control", "p1_iesp": "estimation",
                                  "p1_linear": "held", "p2_iesp": "truth_spin", "p2_linear": "held"}
    assert lost_points(tru) == ["p0"]
