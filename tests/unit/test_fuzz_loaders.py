"""Fuzzing the scenario, campaign and calibration loaders with arbitrary YAML (issue 21 item 8):
shipped files mutated as data (a field replaced by any value PyYAML's safe loader can produce,
deleted, or a key added) and as text (slices deleted, duplicated, replaced; digit runs; explicit
tags; numbers replaced by impossible dates and huge integers; tabs), and arbitrary documents.
Property: a valid scenario (usable: its path and car build) or the project's error, ScenarioError /
CampaignError / CalibrationError, whose message names the file (and, for a field's problem, the
field and its value); never a traceback of another exception type."""
import atexit
import shutil
import tempfile
from pathlib import Path

import yaml
from hypothesis import given, strategies as st

from fuzz_support import YAML_VALUES, counted, examples, mutated, mutated_text
from iesp_scenario.scenario import ScenarioError, load_scenario, parse_scenario
from iesp_tools.campaign import VARY_KEYS, CampaignError, load_campaign

ROOT = Path(__file__).resolve().parents[2]
SCEN = ROOT / "scenarios"
#: one of each kind of scenario: the autopilot with a burst and a speed holder, the steering robot, events
BASES = {name: yaml.safe_load((SCEN / f"{name}.yaml").read_text()) for name in (
    "paper_bend100_rr_burst_iesp", "sine_with_dwell_80kmh_iesp", "straight_side_wind_gust", "straight_rr_burst_stop_aside")}
TMP = Path(tempfile.mkdtemp(prefix="iesp-fuzz-"))
atexit.register(shutil.rmtree, TMP, ignore_errors=True)


def usable(sc):
    """A scenario the loader accepted can be run: its path and car build, its periods count."""
    sc.trajectory()
    sc.vehicle_params()
    assert sc.n_periods > 0


def check_error(e, source):
    msg = str(e)
    assert msg.startswith(source), msg[:500]
    assert len(msg) < 20_000, msg[:500]


@examples(1500)
@given(data=st.one_of(*(mutated(b) for b in BASES.values())))
@counted
def test_a_mutated_scenario_mapping_is_valid_or_a_scenario_error(data):
    try:
        sc = parse_scenario(data, source="fuzz.yaml", base_dir=SCEN)
    except ScenarioError as e:
        check_error(e, "fuzz.yaml: ")
        assert "field '" in str(e), str(e)[:500]
        return
    usable(sc)


@examples(800)
@given(text=st.one_of(*(mutated_text((SCEN / f"{n}.yaml").read_text()) for n in BASES)))
@counted
def test_a_mutated_scenario_file_is_valid_or_a_scenario_error(text):
    path = TMP / "fuzz_case.yaml"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    try:
        sc = load_scenario(path)
    except ScenarioError as e:
        check_error(e, str(path))
        return
    usable(sc)


@examples(500)
@given(data=YAML_VALUES)
@counted
def test_any_yaml_document_is_a_scenario_error(data):
    try:
        parse_scenario(data, source="fuzz.yaml", base_dir=SCEN)
    except ScenarioError as e:
        check_error(e, "fuzz.yaml: ")


#: a campaign of a few runs with named and dotted-path axes, and one of cases
CAMPAIGNS = [
    {"name": "fuzz", "base": str(SCEN / "paper_bend100_rr_burst_iesp.yaml"),
     "vary": {"controller": ["iesp", "none"], "mu_burst": [0.05], "road.mu": [0.9, 0.6]}},
    {"base": str(SCEN / "paper_bend100_rr_burst_iesp.yaml"), "timeout": 60,
     "vary": {"burst_wheel": ["RR"]},
     "cases": [{"trajectory": ["straight"], "speed_kmh": [95]}, {"trajectory": ["bend100"], "speed_kmh": [60],
                                                                 "seed": [1]}]},
]
#: keys a mutation may add to a vary or case mapping: every named axis and some dotted paths
AXIS_KEYS = tuple(VARY_KEYS) + ("road.mu", "burst.deflation_duration", "trajectory.segments.1.radius",
                                 "trajectory.segments.9.radius", "pedals.speed_holder.speed", "end.duration",
                                 "burst", "road", "trajectory.segments.x", "car.params_file", "seed.0")


@examples(1200)
@given(data=st.one_of(*(mutated(c, AXIS_KEYS) for c in CAMPAIGNS)))
@counted
def test_a_mutated_campaign_is_valid_or_a_campaign_error(data):
    path = TMP / "fuzz_campaign.yaml"
    text = yaml.safe_dump(data, allow_unicode=True)
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    try:
        meta, items = load_campaign(path)
    except CampaignError as e:
        check_error(e, str(path))
        return
    assert items
    for it in items[:3]:
        sc = parse_scenario(it.data, "expanded", SCEN)
        usable(sc)


#: a calibration file with an objective (no training runs to expand) and a passive constraint scenario
CALIBRATION = {"controller": "iesp", "objective": "calib_objectives:quadratic", "budget": 5,
               "parameters": [{"path": "activation.beta_err", "low": 0.0, "high": 0.04},
                              {"path": ["activation.psi_dot_err"], "low": 0.01, "high": 0.1, "log": True}],
               "base": [], "constraints": {"passive": ["passive.yaml"], "delta_m_yaw_max": 1000.0},
               "cost": {"spin": 100.0}}
CALIBRATION_KEYS = ("base", "training", "objective", "cost", "constraints", "sampler", "seed", "workers", "study",
                    "passive", "sine_with_dwell", "scale", "int", "log", "path", "low", "high", "car", "A_deg")


@examples(600)
@given(data=mutated(CALIBRATION, CALIBRATION_KEYS), passive=st.one_of(
    st.just(BASES["paper_bend100_rr_burst_iesp"]), mutated(BASES["paper_bend100_rr_burst_iesp"])))
@counted
def test_a_mutated_calibration_file_is_valid_or_a_calibration_error(data, passive):
    """The calibration file (``iesp-calibrate``'s ``load_config``) and the passive constraint scenario
    it names, both mutated: a Config or CalibrationError naming the calibration file."""
    from iesp_tools.calibrate import CalibrationError, load_config
    path = TMP / "fuzz_calibration.yaml"
    path.write_text(yaml.safe_dump(data, allow_unicode=True), encoding="utf-8", errors="surrogatepass")
    (TMP / "passive.yaml").write_text(yaml.safe_dump(passive, allow_unicode=True), encoding="utf-8",
                                      errors="surrogatepass")
    try:
        load_config(path)
    except CalibrationError as e:
        check_error(e, str(path))
