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


def _step_run(c, direction, response, peak, overshoot):
    return {"controller": c, "direction": direction, "amplitude_deg": 28.0, "status": "ok",
            "steady_yaw_rate": math.radians(10.8), "response_time": response, "peak_response_time": peak,
            "overshoot": overshoot, "gain": 0.39}


def test_the_combined_report_has_the_fmvss_verdicts_the_step_figures_and_the_lane_change_speeds():
    """``iesp-maneuver all``'s report: one FMVSS 126 row per controller with its verdict, the step
    steer's figures of every run (a response without a peak shown as '-'), and per controller the
    highest pass speed of each lane change and its bursts passed."""
    from pathlib import Path

    from iesp_scenario import lane_change as lc
    from iesp_tools import lane_change
    fm = {"car": "/x/saloon.yaml", "date": "d", "git": "g", "mode": "inprocess", "controllers": ["a", "b"],
          "A": {"a": {"A_deg": 20.9}, "b": {"A_deg": 21.0}},
          "runs": [_run("a", 100.0, 0.1, 0.05, 2.0), _run("b", 100.0, 0.5, 0.3, 2.0)]}
    st = {"runs": [_step_run("a", "left", 0.187, 0.31, 0.042), _step_run("b", "right", 0.215, None, 0.0)]}

    def burst(c, passed, spin):
        return lane_change.Run(56.0, c, "RL", (0.0, 0.0), passed, None, True, 0.1, spin, 1.0)

    procs = [lane_change.Procedure(lc.course(std, 1.82), "saloon.yaml",
                                   [{"controller": "a", "best": best_a}, {"controller": "b", "best": None}],
                                   56.0, [burst("a", True, False), burst("b", False, True)], (3.0, 1.8, 0.91))
             for std, best_a in (("iso3888-1", 106), ("iso3888-2", 61))]
    text = maneuver.combined_report(Path("out"), fm, st, procs)
    fmvss = [ln for ln in text.splitlines() if ln.startswith("| a | 20.9") or ln.startswith("| b | 21.0")]
    assert len(fmvss) == 2 and fmvss[0].endswith("| PASS |") and fmvss[1].endswith("| **FAIL** |")
    step = [ln for ln in text.splitlines() if "| 28.0 |" in ln]
    assert "| 0.187 | 0.310 | 4.2% |" in step[0] and "| 0.215 | - | 0.0% |" in step[1]
    lane = [ln for ln in text.splitlines() if ln.startswith(("| a | 106", "| b | < 10"))]
    assert lane[0] == "| a | 106 | 1 / 1 | 61 | 1 / 1 |"
    assert lane[1] == "| b | < 10 (fails at 10) | 0 / 1, 1 spin | < 10 (fails at 10) | 0 / 1, 1 spin |"
    assert "fmvss126-saloon/fmvss126_criteria.png" in text and "step-steer-saloon/step_steer.png" in text
    assert "lane-change-saloon/lane_change.md" in text


def test_every_subcommand_is_on_the_one_command():
    ap = maneuver.build_parser()
    for cmd in ("fmvss126", "step-steer", "iso3888-1", "iso3888-2", "all"):
        assert ap.parse_args([cmd]).command == cmd


def test_all_runs_the_four_procedures_into_their_directories_and_writes_one_report(tmp_path, monkeypatch):
    """The wiring of ``all`` with the procedures stubbed (each is tested on its own): FMVSS 126,
    then the step steer on FMVSS 126's A (no second slowly increasing steer), then both lane
    changes into one directory, and report.md last."""
    from iesp_tools import lane_change
    calls = []
    fm = {"car": "saloon.yaml", "date": "d", "git": "g", "mode": "inprocess", "controllers": ["none"],
          "A": {"none": {"A_deg": 20.9, "slope": 1.0}}, "runs": [_run("none", 100.0, 0.1, 0.05, 2.0)]}
    st = {"runs": [_step_run("none", "left", 0.2, None, 0.0)]}

    def fake_fmvss126(car, controllers, out, mode, workers, stream):
        calls.append(("fmvss126", out.name))
        return fm

    def fake_step(car, controllers, out, mode, workers, amplitude_deg=None, stream=None, sis=None):
        calls.append(("step", out.name, sis))
        return st

    def fake_procedure(std, controllers, car, workers):
        calls.append((std,))
        from iesp_scenario import lane_change as lc
        return lane_change.Procedure(lc.course(std, 1.82), car, [{"controller": "none", "best": 90}], None, [],
                                     (3.0, 1.8, 0.91))

    monkeypatch.setattr(maneuver, "fmvss126", fake_fmvss126)
    monkeypatch.setattr(maneuver, "step_steer", fake_step)
    monkeypatch.setattr(lane_change, "run_procedure", fake_procedure)
    monkeypatch.setattr(lane_change, "write_report", lambda p, out: calls.append(("write", out.name)))
    assert maneuver.main(["all", "--controller", "none", "--out", str(tmp_path)]) == 0
    assert calls == [("fmvss126", "fmvss126-saloon"), ("step", "step-steer-saloon", fm["A"]), ("iso3888-1",),
                     ("write", "lane-change-saloon"), ("iso3888-2",), ("write", "lane-change-saloon")]
    text = (tmp_path / "report.md").read_text()
    assert "| none | 90 | - | 90 | - |" in text
