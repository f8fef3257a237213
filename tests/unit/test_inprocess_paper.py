"""The paper's results, in-process (the same cores and lockstep order as the node graph).

Each 20 s scenario is 4000 control periods, about 1.1-1.5 s of wall time here.
"""
import math
from pathlib import Path

import numpy as np
import pytest

from iesp_tools.inprocess import main, run_scenario
from iesp_scenario.scenario import load_scenario

SCEN = Path(__file__).resolve().parents[2] / "scenarios"
_cache = {}


def result(name, controller=None):
    key = (name, controller)
    if key not in _cache:
        _cache[key] = run_scenario(load_scenario(SCEN / f"{name}.yaml"), controller=controller)
    return _cache[key]


def test_a_autopilot_alone_follows_the_100m_bend_at_95kmh():
    s = result("bend100_no_burst").summary
    assert not s.spin
    assert s.max_trajectory_error < 0.3, s.format()
    assert s.final_speed * 3.6 == pytest.approx(95.0, abs=1.0)


def test_b_paper_example_iesp_off_spins():
    s = result("paper_bend100_rr_burst_none").summary
    assert s.spin and s.max_abs_beta_deg > 90.0, s.format()
    assert s.spin_time > 6.0  # after the burst


def test_c_paper_example_iesp_on_trajectory_error_within_0_8m():
    s = result("paper_bend100_rr_burst_iesp").summary
    assert not s.spin
    assert s.max_trajectory_error < 0.8, s.format()


def test_c_paper_example_iesp_on_beta_below_2_5deg():
    s = result("paper_bend100_rr_burst_iesp").summary
    assert s.max_abs_beta_deg < 2.5, s.format()


def test_d_front_burst_iesp_avoids_spin_and_halves_the_error():
    on = result("bend100_fl_burst_iesp").summary
    off = result("bend100_fl_burst_none").summary
    assert not on.spin, on.format()
    assert on.max_trajectory_error <= 0.5 * off.max_trajectory_error, (on.format(), off.format())
    assert on.mean_trajectory_error <= 0.5 * off.mean_trajectory_error


@pytest.mark.parametrize("controller", ["linear", "none"])
def test_e_same_scenario_runs_with_other_controllers(controller):
    r = result("paper_bend100_rr_burst_iesp", controller)
    s = r.summary
    assert r.periods == 4000 and s.duration == pytest.approx(20.0)
    assert math.isfinite(s.max_abs_beta_deg) and math.isfinite(s.max_trajectory_error)
    if controller == "none":
        assert s.spin  # same as the scenario with controller: none
        assert s == result("paper_bend100_rr_burst_none").summary
    else:
        assert np.any(r.history["delta_m_yaw"] != 0.0)


def test_histories_and_burst_timing():
    r = result("paper_bend100_rr_burst_iesp")
    h = r.history
    assert len(h["t"]) == 4001 and h["t"][-1] == pytest.approx(20.0)
    assert h["brake_torque"].shape == (4001, 4)
    i6 = int(round(6.0 / 0.005))
    assert h["inflation"][i6, 3] == 1.0 and h["inflation"][i6 + 200, 3] < 1.0  # RR deflates from 6 s
    # the medium error (Fig. 15) is the running mean of |e|: check it against the history's own e
    e = np.abs(h["trajectory_error"])
    assert np.allclose(h["medium_error"], np.cumsum(e) / np.arange(1, len(e) + 1), rtol=1e-12, atol=1e-15)
    assert r.summary.mean_trajectory_error == pytest.approx(float(np.mean(e)), rel=1e-12)
    assert r.summary.max_trajectory_error == float(np.max(e))


def test_deterministic_bit_identical():
    sc = load_scenario(SCEN / "bend100_fl_burst_iesp.yaml")
    import dataclasses
    sc = dataclasses.replace(sc, duration=8.0)
    a, b = run_scenario(sc), run_scenario(sc)
    for k in a.history:
        assert np.array_equal(a.history[k], b.history[k]), k


def test_stop_aside_pulls_over_and_stops():
    r = run_scenario(load_scenario(SCEN / "straight_rr_burst_stop_aside.yaml"))
    h = r.history
    assert not r.summary.spin and r.summary.final_speed < 0.5
    assert r.summary.max_trajectory_error < 0.5
    assert h["y"][-1] == pytest.approx(-3.0, abs=0.5)  # on the shoulder, 3 m to the right


def test_cli_prints_summary_and_plots(tmp_path, capsys):
    png = tmp_path / "x.png"
    assert main([str(SCEN / "straight_rr_burst_stop_aside.yaml"), "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "max |beta|" in out and png.stat().st_size > 1000
    bad = tmp_path / "bad.yaml"
    bad.write_text("controller: iesp\n")
    assert main([str(bad)]) == 2


def test_f_iesp_stays_passive_in_normal_cornering_no_limit_cycle():
    """No burst: the IESP must not intervene in the driver's normal, stable cornering (0.71 g,
    |e_beta| <= 0.8 deg, |e_psi_dot| <= 2.2 deg/s with the driver alone) nor make the yaw rate
    oscillate with the driver's steering (a 2 Hz, +-8 deg/s limit cycle and 2700 N m moments
    without the activation dead bands)."""
    on = result("bend100_no_burst", "iesp").history
    off = result("bend100_no_burst", "none").history
    after_entry = on["t"] > 3.5      # the 80 m clothoid ends at 3.0 s
    assert np.abs(on["delta_m_yaw"][after_entry]).max() < 1000.0
    assert np.abs(on["delta_m_yaw"]).max() < 1000.0
    dev = np.degrees(np.abs(on["yaw_rate"] - off["yaw_rate"]))
    assert dev.max() < 2.0, dev.max()                     # deg/s
    assert np.abs(on["torque_cut"]).max() < 5.0           # no torque cut below the adherence limit
    assert result("bend100_no_burst", "iesp").summary.max_trajectory_error < 0.3
