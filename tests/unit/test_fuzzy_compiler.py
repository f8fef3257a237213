"""Compiled fuzzy evaluator vs scikit-fuzzy 0.5.0 ControlSystemSimulation (the reference)."""
import math
from pathlib import Path

import numpy as np
import pytest

skfuzzy = pytest.importorskip("skfuzzy")
pytest.importorskip("networkx")  # skfuzzy.control needs it

from iesp_common import fuzzy  # noqa: E402

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")  # inside skfuzzy

ROOT = Path(__file__).resolve().parents[2]
IESP = fuzzy.load_definitions(ROOT / "src/iesp_controller/config/iesp.yaml")
ABS = fuzzy.load_definitions(ROOT / "src/iesp_abs/config/abs.yaml")
TOL = 1e-6  # of the output range


def grid(defn, n):
    axes = [np.linspace(*spec["universe"][:2], n) for spec in defn["inputs"].values()]
    return np.array(np.meshgrid(*axes)).reshape(len(axes), -1).T


def max_rel_diff(defn, points):
    fis = fuzzy.compile_fis(defn)
    system = fuzzy.build_skfuzzy(defn)
    sim = fuzzy.reference_simulation(system)
    lo, hi = fis.output_range
    worst, compared = 0.0, 0
    for p in points:
        ref = fuzzy.skfuzzy_output(system, sim, p)
        val, flags = fis.evaluate(*p)
        if ref is None:
            assert flags & fuzzy.FLAG_NO_RULE and val == fis.safe_value
            continue
        compared += 1
        worst = max(worst, abs(ref - val) / (hi - lo))
    return worst, compared


def test_membership_generators_match_skfuzzy():
    rng = np.random.default_rng(0)
    x = np.linspace(-1.0, 1.0, 157)
    for _ in range(50):
        p = np.sort(rng.uniform(-1.3, 1.3, 4))
        assert np.array_equal(fuzzy.membership(x, ["tri", *p[:3]]), skfuzzy.trimf(x, p[:3]))
        assert np.array_equal(fuzzy.membership(x, ["trap", *p]), skfuzzy.trapmf(x, p))


@pytest.mark.parametrize("name,n", [("delta_m_yaw", 41), ("engine_torque_cut", 2001)])
def test_iesp_controllers_agree_with_skfuzzy_on_dense_grid(name, n):
    defn = IESP[name]
    rng = np.random.default_rng(1)
    lo = [s["universe"][0] for s in defn["inputs"].values()]
    hi = [s["universe"][1] for s in defn["inputs"].values()]
    pts = np.vstack([grid(defn, n), rng.uniform(lo, hi, (300, len(lo)))])
    worst, compared = max_rel_diff(defn, pts)
    assert compared == len(pts)
    assert worst < TOL, worst


def test_abs_modulator_agrees_with_skfuzzy_on_dense_grid():
    worst, compared = max_rel_diff(ABS["modulator"], grid(ABS["modulator"], 13))
    assert compared > 0
    assert worst < TOL, worst


def _random_definition(seed):
    """Breakpoints off the universe grid, overlapping terms, wildcard rules, uncovered holes."""
    rng = np.random.default_rng(seed)

    def terms(lo, hi, n):
        out = {}
        for k in range(n):
            p = np.sort(rng.uniform(lo - 0.2 * (hi - lo), hi + 0.2 * (hi - lo), 4 if k % 2 else 3))
            out[f"t{k}"] = ["trap" if k % 2 else "tri"] + p.tolist()
        return out

    return {"type": "mamdani",
            "inputs": {"a": {"universe": [-1, 1, 37], "terms": terms(-1, 1, 4)},
                       "b": {"universe": [0, 3, 53], "terms": terms(0, 3, 3)}},
            "output": {"name": "y", "universe": [-10, 10, 97], "terms": terms(-10, 10, 6),
                       "safe_value": 0.0},
            "rules": [[a, b, f"t{rng.integers(6)}"] for a in ["t0", "t1", "t2", "t3", None]
                      for b in ["t0", "t1", "t2", None] if (a, b) != (None, None)]}


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_random_definitions_agree(seed):
    defn = _random_definition(seed)
    worst, compared = max_rel_diff(defn, grid(defn, 41))
    assert compared > 0
    assert worst < TOL, worst


def test_out_of_range_is_clipped_like_skfuzzy_and_reported():
    defn = IESP["delta_m_yaw"]
    fis = fuzzy.compile_fis(defn)
    system = fuzzy.build_skfuzzy(defn)
    sim = fuzzy.reference_simulation(system)
    for x in [(0.5, 0.0), (-3.0, 0.3), (0.01, 7.0), (-1.0, -9.0)]:
        val, flags = fis.evaluate(*x)
        assert flags & fuzzy.FLAG_SATURATED
        clipped = [min(max(v, s["universe"][0]), s["universe"][1])
                   for v, s in zip(x, defn["inputs"].values())]
        assert val == pytest.approx(fuzzy.skfuzzy_output(system, sim, clipped), abs=1e-9)
    assert fis.evaluate(0.01, 0.02)[1] == 0


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_nan_input_gives_safe_value_and_flag(bad):
    for defn in (IESP["delta_m_yaw"], IESP["engine_torque_cut"], ABS["modulator"]):
        fis = fuzzy.compile_fis(defn)
        args = [0.0] * len(defn["inputs"])
        args[-1] = bad
        val, flags = fis.evaluate(*args)
        assert val == fis.safe_value and flags & fuzzy.FLAG_NAN
    # skfuzzy pitfall (issue 4): NaN BetaErr with PsidotErr = 0.5 returned a moment
    assert fuzzy.compile_fis(IESP["delta_m_yaw"]).evaluate(math.nan, 0.5) == (0.0, fuzzy.FLAG_NAN)


def test_evaluator_is_stateless_past_skfuzzy_flush_cycle():
    fis = fuzzy.compile_fis(IESP["delta_m_yaw"])
    first = fis.evaluate(0.03, -0.1)
    other = fuzzy.compile_fis(IESP["delta_m_yaw"])
    for k in range(1200):
        fis.evaluate(0.001 * (k % 50), 0.0)
        other.evaluate(-0.05, 0.2)   # a second evaluator shares nothing
    assert fis.evaluate(0.03, -0.1) == first


def test_sugeno_table1_constants():
    fis = fuzzy.compile_fis(IESP["engine_torque_cut"])
    assert fis.evaluate(-0.2)[0] == pytest.approx(0.0)
    assert fis.evaluate(0.05)[0] == pytest.approx(30.0)
    assert fis.evaluate(0.12)[0] == pytest.approx(60.0)
    assert fis.evaluate(0.3)[0] == pytest.approx(95.0)


def test_bad_definition_rejected_at_compile_time():
    defn = _random_definition(1)
    defn["rules"] = [["t0", "nope", "t1"]]
    with pytest.raises(ValueError):
        fuzzy.compile_fis(defn)
