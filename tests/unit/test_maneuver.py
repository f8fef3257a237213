"""iesp-maneuver: the scenarios it builds are the regulation's, its verdicts follow the runs'
scores, bad input is refused (exit 2) before anything runs."""
import math

import pytest

from iesp_scenario import fmvss126 as reg
from iesp_scenario.scenario import load_scenario
from iesp_tools import maneuver


def test_the_sine_with_dwell_scenario_is_entered_coasting_at_80_kmh(tmp_path):
    sc = load_scenario(maneuver.write(tmp_path, maneuver.swd_scenario("saloon.yaml", "none", 120.0, "right")))
    p = sc.steering_profile
    assert (p.kind, p.frequency, p.dwell, p.direction) == ("sine_with_dwell", 0.7, 0.5, -1.0)
    assert p.amplitude == pytest.approx(math.radians(120.0)) and p.start == maneuver.STEER_START
    assert sc.initial_speed * 3.6 == pytest.approx(80.0)
    assert sc.pedals.speed_holder.until == maneuver.STEER_START and sc.pedals.schedule == []    # coasting
    assert sc.duration >= p.end + reg.RATIO_TIMES[1]


def test_the_slowly_increasing_steer_holds_the_speed_and_the_step_holds_the_throttle(tmp_path):
    sis = load_scenario(maneuver.write(tmp_path, maneuver.sis_scenario("saloon.yaml", "none", "left")))
    assert sis.steering_profile.rate == pytest.approx(math.radians(13.5)) and sis.pedals.speed_holder.until is None
    step = load_scenario(maneuver.write(tmp_path, maneuver.step_scenario("saloon.yaml", "none", 30.0, "left")))
    assert step.pedals.speed_holder.after == "hold" and step.pedals.speed_holder.until == maneuver.STEER_START


def _run(c, amp, r1, r2, disp, status="ok"):
    s = reg.SineWithDwellScore(amplitude=math.radians(amp), direction=1.0, bos=1.0, cos=2.9, peak_time=2.2,
                               peak_yaw_rate=0.5, ratio_1000=r1, ratio_1750=r2, displacement=disp,
                               judged_displacement=amp >= 100.0, pass_1000=r1 <= 0.35, pass_1750=r2 <= 0.2,
                               pass_displacement=(disp >= 1.83) if amp >= 100.0 else None)
    return {**s.as_dict(), "controller": c, "amplitude_deg": amp, "direction": "left", "status": status}


def test_the_verdict_fails_on_any_criterion_of_any_run_and_counts_them():
    res = {"controllers": ["a", "b", "c"],
           "runs": [_run("a", 60.0, 0.1, 0.05, 1.0), _run("a", 100.0, 0.34, 0.19, 1.9),
                    _run("b", 60.0, 0.36, 0.05, 1.0), _run("b", 100.0, 0.1, 0.05, 1.8),
                    _run("c", 60.0, 0.1, 0.05, 1.0), {**_run("c", 100.0, 0.1, 0.05, 2.0), "status": "failed"}]}
    v = maneuver.verdicts(res)
    assert v["a"]["passed"] and v["a"]["worst_1000"] == 0.34 and v["a"]["min_displacement"] == 1.9
    assert not v["b"]["passed"] and (v["b"]["fail_1000"], v["b"]["fail_1750"], v["b"]["fail_displacement"]) == (1, 0, 1)
    assert not v["c"]["passed"] and v["c"]["failed_runs"] == 1       # a run that did not complete is no pass


def test_bad_input_is_refused_before_anything_runs(tmp_path, capsys):
    assert maneuver.main(["fmvss126", "--controller", "espx", "--out", str(tmp_path / "o")]) == 2
    assert "--controller 'espx'" in capsys.readouterr().err
    assert maneuver.main(["fmvss126", "--car", "nope.yaml", "--out", str(tmp_path / "o")]) == 2
    assert "car.params_file" in capsys.readouterr().err and not (tmp_path / "o" / "report.md").exists()
    assert maneuver.main(["step-steer", "--workers", "0", "--out", str(tmp_path / "o")]) == 2
