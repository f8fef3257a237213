"""iesp-calibrate: the optimiser finds a known optimum (CMA-ES and TPE), a study stopped by
SIGTERM resumes with no trial lost or repeated, a bad file is refused (exit 2, naming file,
field and value, nothing written), and a small real calibration runs end to end."""
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from calib_objectives import OPTIMUM, quadratic
from iesp_common import controllers
from iesp_common.config import read_yaml
from iesp_tools import calibrate as cal

ROOT = Path(__file__).resolve().parents[2]
HAND = ROOT / "src" / "iesp_controller" / "config"      # the hand calibrations (iesp.yaml, linear_esc.yaml)
TESTS = ROOT / "tests"
#: a bound just above the shipped calibration's activation.beta_err (the search's start without base:)
START_OUT = math.ceil(controllers.calibration("iesp")["activation"]["beta_err"] * 1000 + 1) / 1000
BOUNDS = [{"path": "activation.beta_err", "low": 0.0, "high": 0.04},
          {"path": "activation.psi_dot_err", "low": 0.01, "high": 0.1}]


def write(tmp_path, name="c.yaml", **top):
    d = {"controller": "iesp", "parameters": BOUNDS, "objective": "calib_objectives:quadratic", "budget": 5, **top}
    p = tmp_path / name
    p.write_text(yaml.safe_dump(d, sort_keys=False))
    return p


def env():
    paths = [str(ROOT / "src" / p) for p in os.listdir(ROOT / "src")] + [str(TESTS), os.environ.get("PYTHONPATH", "")]
    return {**os.environ, "PYTHONPATH": os.pathsep.join(paths)}


# ------------------------------------------------------------------ (a) a known optimum

@pytest.mark.parametrize("sampler, budget, tol", [("cmaes", 60, 0.02), ("tpe", 120, 0.05)])
def test_optimiser_finds_the_minimum_of_a_known_bowl(tmp_path, sampler, budget, tol):
    cfg = cal.load_config(write(tmp_path, sampler=sampler, budget=budget))
    study = cal.open_study(tmp_path / "s.sqlite3", "t", sampler, 3, cfg.defaults)
    seen = []

    def evaluate(params):
        seen.append(params)
        return quadratic(params)
    assert cal.optimise(study, cal.distributions(cfg.model.parameters), evaluate, budget, stream=open(os.devnull, "w")) == 0
    best = study.best_params
    assert len(cal.complete_trials(study)) == budget
    assert seen[0] == cfg.defaults                    # the hand calibration is the first trial
    assert study.best_value < quadratic(cfg.defaults)
    # within tol of each axis' width
    assert abs(best["activation.beta_err"] - OPTIMUM["activation.beta_err"]) < tol * 0.04, best
    assert abs(best["activation.psi_dot_err"] - OPTIMUM["activation.psi_dot_err"]) < tol * 0.09, best


def test_a_parameter_set_already_evaluated_is_not_run_again(tmp_path):
    cfg = cal.load_config(write(tmp_path, sampler="tpe"))
    study = cal.open_study(tmp_path / "s.sqlite3", "t", "tpe", 0, cfg.defaults)
    study.enqueue_trial(cfg.defaults)               # the same point twice in the queue
    calls = []
    cal.optimise(study, cal.distributions(cfg.model.parameters), lambda p: calls.append(p) or quadratic(p), 3,
                 stream=open(os.devnull, "w"))
    ts = cal.complete_trials(study)
    assert len(ts) == 3 and ts[1].params == ts[0].params and ts[1].value == ts[0].value
    assert calls.count(cfg.defaults) == 1 and ts[1].user_attrs["reused_from"] == ts[0].number


# ------------------------------------------------------------------ (b) SIGTERM and resume

def test_sigterm_mid_trial_then_resume_loses_and_repeats_no_trial(tmp_path):
    budget = 8
    log = tmp_path / "evaluations.jsonl"
    cfgf = write(tmp_path, objective="calib_objectives:logged_quadratic", budget=budget, sampler="cmaes")
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "iesp_tools.calibrate", str(cfgf), "--out", str(out)]
    e = {**env(), "IESP_CALIB_TEST_LOG": str(log)}
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=e)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and (not log.exists() or len(log.read_text().splitlines()) < 3):
            time.sleep(0.05)
        assert p.poll() is None, p.communicate(timeout=60)[0]
        time.sleep(0.1)                 # inside the 0.3 s of the third evaluation
        p.send_signal(signal.SIGTERM)
        text = p.communicate(timeout=60)[0]
    finally:
        p.kill()
    assert p.returncode == 130 and "rerun the same command to resume" in text, text
    import optuna
    from optuna.trial import TrialState
    st = optuna.load_study(study_name="c", storage=f"sqlite:///{out / cal.STUDY_FILE}")
    first = [t for t in st.trials if t.state == TrialState.COMPLETE]
    assert 2 <= len(first) < budget and [t.state for t in st.trials].count(TrialState.FAIL) == 1
    assert not (out / "provenance.json").exists()
    r = subprocess.run(cmd, capture_output=True, text=True, env=e, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    st = optuna.load_study(study_name="c", storage=f"sqlite:///{out / cal.STUDY_FILE}")
    done = [t for t in st.trials if t.state == TrialState.COMPLETE]
    assert len(done) == budget and len({t.number for t in done}) == budget
    assert [t.params for t in done[:len(first)]] == [t.params for t in first]     # nothing lost
    evaluated = [json.loads(line) for line in log.read_text().splitlines()]
    keys = [json.dumps(x, sort_keys=True) for x in evaluated]
    assert len(set(keys)) == len(keys), "a parameter set was evaluated twice"
    # every complete trial was evaluated once; the one stopped mid-way is the only extra evaluation
    assert len(evaluated) == budget + 1
    assert {json.dumps(t.params, sort_keys=True) for t in done} <= set(keys)
    assert [t.state for t in st.trials].count(TrialState.FAIL) == 1
    # a third run: the budget is complete, nothing evaluated
    assert subprocess.run(cmd, capture_output=True, text=True, env=e, timeout=120).returncode == 0
    assert len(log.read_text().splitlines()) == budget + 1
    assert (out / "provenance.json").exists() and (out / "iesp_calibrated.yaml").exists()


# ------------------------------------------------------------------ (c) bad files

@pytest.mark.parametrize("change, field, value", [
    ({"controller": "fuzzy9"}, "controller", "'fuzzy9'"),
    ({"parameters": [{"path": "activation.nope", "low": 0.0, "high": 1.0}]}, "parameters[0].path", "'activation.nope'"),
    ({"parameters": [{"path": "fuzzy.delta_m_yaw.inputs.BetaErr.terms.NB.0", "low": 0.0, "high": 1.0}]},
     "parameters[0].path", "'fuzzy.delta_m_yaw.inputs.BetaErr.terms.NB.0'"),          # 'trap': no number
    ({"parameters": [{"path": "activation.beta_err", "low": 0.02, "high": 0.01}]}, "parameters[0].high", "0.01"),
    ({"parameters": [{"path": "activation.beta_err", "low": START_OUT, "high": START_OUT + 0.01}]}, "parameters[0].low",
     repr(START_OUT)),                                   # the start value below [low, high]
    ({"parameters": [{"path": "activation.beta_err", "low": 0.0, "high": 0.04, "log": True}]}, "parameters[0].low", "0.0"),
    ({"budget": 0}, "budget", "0"),
    ({"sampler": "grid"}, "sampler", "'grid'"),
    ({"budget": 5, "colour": 1}, "colour", "1"),
    ({"training": "missing.yaml"}, "training", "'missing.yaml'"),
    ({"base": ["missing.yaml"]}, "base[0]", "'missing.yaml'"),
    # a name the file system refuses (a part over 255 bytes) raised OSError (found by the fuzz tests' probing)
    ({"base": ["b" * 300]}, "base[0]", "'" + "b" * 60 + "'... (300 characters): not a usable file name"),
])
def test_bad_file_exits_2_naming_file_field_value_and_writes_nothing(tmp_path, capsys, change, field, value):
    p = write(tmp_path, **change)
    out = tmp_path / "out"
    assert cal.main([str(p), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert str(p) in err and f"field '{field}' = {value}" in err, err
    assert not out.exists()


def test_a_passive_constraint_scenario_without_a_name_is_named_by_its_file(tmp_path):
    """Found by fuzzing (tests/unit/test_fuzz_loaders.py): a constraint scenario without ``name``
    (optional: the file's stem) raised KeyError 'name'."""
    data = yaml.safe_load((ROOT / "scenarios" / "bend100_no_burst.yaml").read_text())
    del data["name"]
    (tmp_path / "quiet.yaml").write_text(yaml.safe_dump(data))
    cfg = cal.load_config(write(tmp_path, constraints={"passive": ["quiet.yaml"]}))
    assert [it.key for it in cfg.passive] == ["quiet"] and cfg.passive[0].data["name"] == "quiet"


def test_the_search_starts_from_its_base_files_not_from_the_shipped_calibration(tmp_path):
    """``base:`` names the files the search starts from (the hand calibration of the shipped configs,
    campaigns/calibration/*.yaml): its values are the first trial's, whatever the shipped one holds."""
    shipped = controllers.calibration("iesp")
    hand = tmp_path / "hand.yaml"
    hand.write_text(yaml.safe_dump({"activation": {**shipped["activation"], "beta_err": 0.0123, "psi_dot_err": 0.0456}}))
    cfg = cal.load_config(write(tmp_path, base=["hand.yaml"]))
    assert cfg.defaults == {"activation.beta_err": 0.0123, "activation.psi_dot_err": 0.0456}
    assert cfg.base["reference"] == shipped["reference"]          # blocks the base leaves out: the shipped ones
    assert cal.load_config(write(tmp_path, name="d.yaml")).defaults == {
        "activation.beta_err": shipped["activation"]["beta_err"], "activation.psi_dot_err": shipped["activation"]["psi_dot_err"]}


def test_candidate_sets_mirrored_and_scaled_paths():
    cfg = cal.Config(cal.CalibrationModel.model_validate({
        "controller": "iesp", "objective": "m:f", "budget": 1,
        "parameters": [{"path": ["fuzzy.delta_m_yaw.inputs.BetaErr.terms.PS.1",
                                 "-fuzzy.delta_m_yaw.inputs.BetaErr.terms.NS.2"], "low": 0.01, "high": 0.06},
                       {"path": "fuzzy.delta_m_yaw.output", "scale": True, "low": 0.5, "high": 2.0}]}),
        Path("x.yaml"), controllers.calibration("iesp", read_yaml(HAND / "iesp.yaml")), {}, "x")
    out = cal.candidate(cfg, {"fuzzy.delta_m_yaw.inputs.BetaErr.terms.PS.1": 0.05, "*fuzzy.delta_m_yaw.output": 2.0})
    t = out["fuzzy"]["delta_m_yaw"]["inputs"]["BetaErr"]["terms"]
    assert t["PS"][1] == 0.05 and t["NS"][2] == -0.05
    o = out["fuzzy"]["delta_m_yaw"]["output"]
    assert o["universe"] == [-10000.0, 10000.0, 1001] and o["terms"]["P4"] == ["tri", 7500.0, 10000.0, 12500.0]
    assert cfg.base["fuzzy"]["delta_m_yaw"]["output"]["universe"][1] == 5000.0    # the base is untouched
    with pytest.raises(controllers.ControllerError):     # a breakpoint out of order: refused by the controller
        controllers.make_controller("iesp", cal.candidate(cfg, {"fuzzy.delta_m_yaw.inputs.BetaErr.terms.PS.1": 0.2,
                                                                "*fuzzy.delta_m_yaw.output": 1.0}))


def test_cost_ranks_spin_over_departure_over_error_over_speed():
    w = cal.CostModel()
    ref = {"max_trajectory_error": 2.0, "final_speed": 20.0, "initial_speed": 26.0}
    calm = {"max_trajectory_error": 1.0, "final_speed": 20.0, "initial_speed": 26.0}
    assert cal.scenario_cost(calm, ref, w) == pytest.approx(0.5)
    slow = {**calm, "final_speed": 7.0}
    assert cal.scenario_cost(slow, ref, w) == pytest.approx(0.5 + 0.5 * 13.0 / 26.0)
    off = {**calm, "road_departure": True, "max_departure": 0.5}
    spin = {**calm, "spin": True}
    worst = {**calm, "max_trajectory_error": 100.0}       # the ratio is capped
    assert cal.scenario_cost(spin, ref, w) > cal.scenario_cost(off, ref, w) > cal.scenario_cost(worst, ref, w) \
        > cal.scenario_cost(slow, ref, w)
    assert cal.scenario_cost({**calm, "heading_spin": True}, ref, w) == cal.scenario_cost(spin, ref, w)


# ------------------------------------------------------------------ (d) a real small calibration

def test_small_real_calibration_end_to_end(tmp_path):
    camp = tmp_path / "train.yaml"
    camp.write_text(yaml.safe_dump({"name": "train", "base": str(ROOT / "campaigns" / "smoke_base.yaml"),
                                    "vary": {"mu_burst": [0.05, 0.4], "burst_wheel": ["RR"], "controller": ["iesp"]}}))
    passive = tmp_path / "passive.yaml"
    base = yaml.safe_load((ROOT / "campaigns" / "smoke_base.yaml").read_text())
    passive.write_text(yaml.safe_dump({**base, "name": "smoke_no_burst", "burst": None}))
    cfgf = tmp_path / "cal.yaml"
    cfgf.write_text(yaml.safe_dump({
        "controller": "linear", "training": "train.yaml", "constraints": {"passive": ["passive.yaml"]},
        "base": [str(HAND / "iesp.yaml"), str(HAND / "linear_esc.yaml")],      # from the hand gains
        "parameters": [{"path": "linear_esc.kp_beta", "low": 5000.0, "high": 100000.0, "log": True},
                       {"path": "linear_esc.kp_psi_dot", "low": 2000.0, "high": 30000.0}],
        "budget": 4, "sampler": "tpe", "seed": 1, "workers": 2}))
    out = tmp_path / "out"
    assert cal.main([str(cfgf), "--out", str(out)]) == 0
    prov = json.loads((out / "provenance.json").read_text())
    assert prov["trials"] == 4 and prov["training_scenarios"] == 2 and prov["controller"] == "linear"
    assert prov["best_cost"] <= prov["default_cost"] and prov["constraints"] == ["smoke_no_burst"]
    text = (out / "linear_calibrated.yaml").read_text()
    assert "# linear calibration written by iesp-calibrate" in text and prov["training_sha256"] in text
    data = yaml.safe_load(text)
    assert data["linear_esc"]["kp_beta"] == pytest.approx(prov["best_params"]["linear_esc.kp_beta"])
    controllers.make_controller("linear", controllers.calibration("linear", data))
    rep = (out / "report.md").read_text()
    assert "| `linear_esc.kp_beta` | 5000 | 100000 | log |" in rep and "rear smoke" in rep
    assert (out / "convergence.png").stat().st_size > 1000
    ref = json.loads((out / cal.REFERENCE_FILE).read_text())
    assert set(ref["runs"]) == {"smoke_95kmh_rr_mu0.05_linear", "smoke_95kmh_rr_mu0.4_linear", "smoke_no_burst"}
    # the validation side: the calibrated YAML on another campaign
    val = tmp_path / "val.yaml"
    val.write_text(yaml.safe_dump({"name": "val", "base": str(ROOT / "campaigns" / "smoke_base.yaml"),
                                   "vary": {"mu_burst": [0.2], "burst_wheel": ["RL"]}}))
    assert cal.main(["--evaluate", str(out / "linear_calibrated.yaml"), "--campaign", str(val),
                     "--out", str(tmp_path / "v")]) == 0
    vrep = (tmp_path / "v" / "report.md").read_text()
    assert "smoke_95kmh_rl_mu0.2_linear" in vrep and "spins calibrated" in vrep
    # the per-run table: one row per scenario, its three columns the results of none / default / calibrated
    res = json.loads((tmp_path / "v" / "results.json").read_text())
    (row,) = [r for r in vrep.splitlines() if r.startswith("| smoke_95kmh_rl_mu0.2_linear |")]
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[2] == " / ".join(f"{res[c]['smoke_95kmh_rl_mu0.2_linear']['error']:.2f}" for c in res), row


# ------------------------------------------------------------------ (e) the sine-with-dwell constraint

def test_a_sine_with_dwell_the_controller_fails_is_a_constraint_violation(tmp_path):
    """``constraints.sine_with_dwell``: iesp-maneuver's runs at the given multiples of A, both ways,
    scored by the regulation; the saloon without control fails at 5A (yaw rate not recovered,
    campaigns/results/maneuvers), the shipped IESP passes: the cost says so."""
    camp = tmp_path / "train.yaml"
    camp.write_text(yaml.safe_dump({"name": "train", "base": str(ROOT / "campaigns" / "smoke_base.yaml"),
                                    "vary": {"mu_burst": [0.4], "burst_wheel": ["RR"], "controller": ["iesp"]}}))
    costs = {}
    for controller in ("iesp", "none"):
        f = write(tmp_path, name=f"{controller}.yaml", controller=controller, objective=None, training="train.yaml",
                  constraints={"sine_with_dwell": {"A_deg": 20.9, "amplitudes": [5.0]}})
        cfg = cal.load_config(f)
        assert [(it.score["direction"], round(it.score["amplitude_deg"], 2)) for it in cfg.swd] == \
            [("left", 104.5), ("right", 104.5)]
        runner = cal.Runner(cfg.training + cfg.passive + cfg.swd, 2, controller)
        (tmp_path / controller).mkdir()
        try:
            ref = cal.reference_runs(cfg, runner, tmp_path / controller, open(os.devnull, "w"))
            cost, attrs = cal.scenario_objective(cfg, runner, ref)(cfg.defaults)
        finally:
            runner.close()
        costs[controller] = cost
        failed = [r for r in attrs["runs"] if r.get("violation")]
        if controller == "none":
            assert len(failed) == 2 and all(r["ratio_1000"] > 0.35 for r in failed), failed
            assert "sine with dwell failed: yaw-rate ratios" in cal._violation_text(failed[0])
        else:
            assert failed == [], failed
    assert costs["none"] >= 2 * cal.CostModel().constraint > costs["iesp"]


@pytest.mark.parametrize("swd, field", [({"A_deg": -1.0}, "constraints.sine_with_dwell.A_deg"),
                                        ({"A_deg": 20.9, "amplitudes": [1.0]}, "constraints.sine_with_dwell.amplitudes[0]"),
                                        ({"A_deg": 20.9, "car": "nope.yaml"}, "constraints.sine_with_dwell")])
def test_a_bad_sine_with_dwell_constraint_is_refused(tmp_path, capsys, swd, field):
    p = write(tmp_path, constraints={"sine_with_dwell": swd})
    assert cal.main([str(p), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert str(p) in err and f"field '{field}'" in err, err
    assert not (tmp_path / "out").exists()


def test_no_validation_point_is_a_training_point():
    """Issue 17 item 4: the validation campaign is held out. Every training scenario (with its
    controller, name and description set aside: what the car, road, path, burst and driver are)
    differs from every validation scenario, and the shipped calibration files train on
    campaigns/training.yaml."""
    from iesp_tools.campaign import load_campaign

    def points(path):
        out = set()
        for item in load_campaign(path)[1]:
            data = {k: v for k, v in item.data.items() if k not in ("name", "description", "controller")}
            out.add(json.dumps(data, sort_keys=True))
        return out
    training, validation = points(ROOT / "campaigns" / "training.yaml"), points(ROOT / "campaigns" / "validation.yaml")
    assert len(training) == 60 and len(validation) == 64
    assert not training & validation
    for name in ("iesp", "linear"):
        cfg = read_yaml(ROOT / "campaigns" / "calibration" / f"{name}.yaml", ValueError)
        assert (ROOT / "campaigns" / "calibration" / cfg["training"]).resolve() == (ROOT / "campaigns" / "training.yaml")
