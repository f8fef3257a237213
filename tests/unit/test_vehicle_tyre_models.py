"""The pluggable inflated tyre (iesp_vehicle_sim.tyre.InflatedTyre): the registry and the Pacejka
Magic Formula with combined slip, checked against its closed form and the PAC2002 set's quoted
figures; its selection by scenario (car.tyre_model) and a run of the headline case with it."""
import dataclasses
import math
from pathlib import Path

import pytest
import yaml

from iesp_tools.inprocess import run_scenario
from iesp_vehicle_sim.model import Vehicle
from iesp_vehicle_sim.params import ParameterError, load_vehicle_params
from iesp_scenario.scenario import ScenarioError, load_scenario, parse_scenario
from iesp_vehicle_sim.tyre import TYRE_MODELS, InflatedTyre, PacejkaTyre, make_tyre

ROOT = Path(__file__).resolve().parents[2]
SALOON = ROOT / "src" / "iesp_vehicle_sim" / "config" / "saloon.yaml"
DEG = math.pi / 180.0
FZ = 3680.0


@pytest.fixture(scope="module")
def params():
    return load_vehicle_params(SALOON)


@pytest.fixture(scope="module")
def own(params):
    """The coefficient set with its own peaks (pDx1, pDy1): the figures quoted for it."""
    c = params.pacejka
    return PacejkaTyre(c, c.p_dx1, c.p_dy1)


def _mf(b, c, d, e, x):
    return d * math.sin(c * math.atan(b * x - e * (b * x - math.atan(b * x))))


def _argmax(f, lo, hi, n=40000):
    xs = [lo + (hi - lo) * k / n for k in range(n + 1)]
    vals = [f(x) for x in xs]
    k = max(range(len(vals)), key=vals.__getitem__)
    return xs[k], vals[k]


def test_pure_slip_is_the_closed_form_magic_formula(params, own):
    c = params.pacejka
    bx = c.p_kx1 / (c.p_cx1 * c.p_dx1)
    by = c.p_ky1 / (c.p_cy1 * c.p_dy1)
    for sigma in (-1.0, -0.4, -0.08, 0.01, 0.15, 0.5, 1.0):
        mux, muy, _ = own.mu(sigma, 0.0, FZ)
        assert mux == pytest.approx(_mf(bx, c.p_cx1, c.p_dx1, c.p_ex1, sigma), rel=1e-12)
        assert muy == 0.0
    for alpha in (-1.2, -0.3, -0.02, 0.005, 0.148, 0.6):
        mux, muy, _ = own.mu(0.0, alpha, FZ)
        assert muy == pytest.approx(_mf(by, c.p_cy1, c.p_dy1, c.p_ey1, alpha), rel=1e-12)
        assert mux == 0.0
    assert own.pure(0.2, 0.1) == (own.mu(0.2, 0.0, FZ)[0], own.mu(0.0, 0.1, FZ)[1])


def test_pure_slip_has_the_quoted_peaks_and_cornering_stiffness(own):
    """PAC2002 (CommonRoad): mu_x about 1.17 at slip about 0.15, mu_y about 1.05 at about 8.5 deg,
    cornering stiffness about 21.9 Fz per rad."""
    s_p, mx = _argmax(lambda s: own.mu(s, 0.0, FZ)[0], 0.0, 1.0)
    assert mx == pytest.approx(1.1739, rel=1e-6) and s_p == pytest.approx(0.15, abs=0.01)
    a_p, my = _argmax(lambda a: -own.mu(0.0, a, FZ)[1], 0.0, 0.5)
    assert my == pytest.approx(1.0489, rel=1e-6) and a_p / DEG == pytest.approx(8.5, abs=0.5)
    h = 1e-6
    k_y = (own.mu(0.0, h, FZ)[1] - own.mu(0.0, -h, FZ)[1]) / (2 * h)     # d mu_y/d alpha at 0 = B C D
    c = own.coefficients
    bcd = c.p_ky1 / (c.p_cy1 * c.p_dy1) * c.p_cy1 * c.p_dy1
    assert k_y == pytest.approx(bcd, rel=1e-6) and k_y == pytest.approx(-21.9, rel=0.01)
    k_x = (own.mu(h, 0.0, FZ)[0] - own.mu(-h, 0.0, FZ)[0]) / (2 * h)
    assert k_x == pytest.approx(c.p_kx1, rel=1e-6)


def test_sign_convention_and_odd_symmetry(own):
    """ISO 8855: a positive slip angle (contact sliding to the left) gives a force to the right;
    traction slip gives a forward force; mirrored slips give mirrored forces."""
    mux, muy, _ = own.mu(0.05, 3.0 * DEG, FZ)
    assert mux > 0.0 and muy < 0.0
    for sigma in (-0.9, -0.1, 0.0, 0.03, 0.3):
        for alpha in (-0.7, -0.05, 0.0, 0.02, 0.2, 1.4):
            mx, my, g = own.mu(sigma, alpha, FZ)
            assert own.mu(-sigma, -alpha, FZ)[:2] == pytest.approx((-mx, -my), abs=1e-15)
            assert own.mu(sigma, -alpha, FZ) == pytest.approx((mx, -my, g), abs=1e-15)   # left bend = right bend


def test_combined_slip_reduces_each_component(own):
    for alpha in (2.0 * DEG, 6.0 * DEG, 12.0 * DEG):
        lat = [abs(own.mu(s, alpha, FZ)[1]) for s in [k / 50 for k in range(51)]]
        assert all(b < a for a, b in zip(lat, lat[1:])), alpha       # more longitudinal slip, less side force
    for sigma in (0.03, 0.15, -0.5):
        lon = [abs(own.mu(sigma, a * DEG, FZ)[0]) for a in range(0, 21)]
        assert all(b < a for a, b in zip(lon, lon[1:])), sigma      # more slip angle, less longitudinal force


def test_components_never_exceed_their_peaks_nor_reverse(own):
    """Both weights are in [0, 1] (clamped at 0), so each component stays within its own pure-slip
    peak and keeps its pure-slip sign (no force reversal at large slip).

    Not asserted, because it is false for this coefficient set: the resultant staying within the
    larger peak. MF 5.2's product form does not enforce a friction circle; with these PAC2002
    combined-slip coefficients hypot(mu_long, mu_trasv) reaches about 1.05 of max(pDx1, pDy1) near
    sigma = -0.13, alpha = 4 deg (about 1.10 of the road mu once both peaks are scaled to it); the
    package README lists it."""
    c = own.coefficients
    for i in range(-50, 51):
        sigma = i / 50
        for j in range(-45, 46):
            alpha = 2 * j * DEG
            mx, my, g = own.mu(sigma, alpha, FZ)
            assert abs(mx) <= c.p_dx1 * (1 + 1e-12) and abs(my) <= c.p_dy1 * (1 + 1e-12)
            assert mx * sigma >= 0.0 and my * alpha <= 0.0 and g >= 0.0
            assert abs(mx) <= abs(own.pure(sigma, 0.0)[0]) and abs(my) <= abs(own.pure(0.0, alpha)[1])


def test_secant_slope_is_mu_long_over_sigma(own):
    assert own.secant_scale == 1.0
    for sigma in (-1.0, -0.2, -0.01, 0.004, 0.15, 0.7):
        for alpha in (0.0, 0.05, -0.3):
            mx, _, g = own.mu(sigma, alpha, FZ)
            assert g == pytest.approx(mx / sigma, rel=1e-12)
            # a secant from the origin: same sign as the finite difference (mu(sigma) - mu(0))/sigma
            fd = (own.mu(sigma, alpha, FZ)[0] - own.mu(0.0, alpha, FZ)[0]) / sigma
            assert g >= 0.0 and (fd > 0.0) == (g > 0.0)
    for alpha in (0.0, 0.1):   # finite at sigma -> 0: the initial slope
        h = 1e-7
        slope = (own.mu(h, alpha, FZ)[0] - own.mu(-h, alpha, FZ)[0]) / (2 * h)
        assert own.mu(0.0, alpha, FZ)[2] == pytest.approx(slope, rel=1e-6)


def test_road_mu_scales_the_peaks_and_keeps_the_shape(params, own):
    t = make_tyre("pacejka", params, "dry", 0.9)
    s_p, mx = _argmax(lambda s: t.mu(s, 0.0, FZ)[0], 0.0, 1.0)
    a_p, my = _argmax(lambda a: -t.mu(0.0, a, FZ)[1], 0.0, 0.5)
    s_own, _ = _argmax(lambda s: own.mu(s, 0.0, FZ)[0], 0.0, 1.0)
    a_own, _ = _argmax(lambda a: -own.mu(0.0, a, FZ)[1], 0.0, 0.5)
    assert (mx, my) == pytest.approx((0.9, 0.9), rel=1e-6)
    assert (s_p, a_p) == (s_own, a_own)
    assert t.road_mu == 0.9
    # road_mu None: the road condition's own peaks (tyre.roads.<road>)
    wet = make_tyre("pacejka", params, "wet", None)
    assert wet.mu(s_own, 0.0, FZ)[0] == pytest.approx(params.roads["wet"].mu_peak_long, rel=1e-6)


def test_registry_names_the_known_models(params):
    for name, cls in TYRE_MODELS.items():
        assert issubclass(cls, InflatedTyre) and cls.name == name
        tyre = make_tyre(name, params, "dry", 0.9)
        mx, my, g = tyre.mu(0.05, 0.02, FZ)
        assert mx > 0.0 and my < 0.0 and g > 0.0 and tyre.max_slope > 0.0
    with pytest.raises(ValueError) as e:
        make_tyre("magic", params, "dry", 0.9)
    assert "tyre model 'magic': must be a registered tyre model: one of paper, pacejka" in str(e.value)
    with pytest.raises(ValueError, match="one of paper, pacejka"):
        Vehicle(params, tyre_model="magic")
    assert Vehicle(params).tyre_model == "paper" and Vehicle(params).tyre.name == "paper"


def _car_file(tmp_path, edit):
    data = yaml.safe_load(SALOON.read_text())
    edit(data["tyre"])
    path = tmp_path / "car.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_pacejka_coefficients_are_validated(tmp_path):
    path = _car_file(tmp_path, lambda t: t["pacejka"].update(p_ky1=21.92))
    with pytest.raises(ParameterError, match=r"car\.yaml: field 'tyre.pacejka.p_ky1' = 21.92: must be < 0 \(ISO 8855"):
        load_vehicle_params(path)
    path = _car_file(tmp_path, lambda t: t["pacejka"].pop("r_cy1"))
    with pytest.raises(ParameterError, match="field 'tyre.pacejka.r_cy1': missing required field"):
        load_vehicle_params(path)
    path = _car_file(tmp_path, lambda t: t["pacejka"].update(p_hx1=0.001))
    with pytest.raises(ParameterError, match=r"field 'tyre.pacejka.p_hx1' = 0.001: unknown key \(allowed: p_cx1, p_cy1"):
        load_vehicle_params(path)
    # the block is optional; only the pacejka model needs it
    path = _car_file(tmp_path, lambda t: t.pop("pacejka"))
    p = load_vehicle_params(path)
    assert p.pacejka is None and Vehicle(p).tyre.name == "paper"
    with pytest.raises(ParameterError, match="field 'tyre.pacejka' is missing"):
        Vehicle(p, tyre_model="pacejka")


def _scenario_dict(name, **car):
    path = ROOT / "scenarios" / name
    data = yaml.safe_load(path.read_text())
    data["car"].update(car)
    return data, path


def test_scenario_field_tyre_model():
    data, path = _scenario_dict("paper_bend100_rr_burst_iesp.yaml")
    assert parse_scenario(data, source=str(path), base_dir=path.parent).tyre_model == "paper"
    data, path = _scenario_dict("paper_bend100_rr_burst_iesp.yaml", tyre_model="pacejka")
    assert parse_scenario(data, source=str(path), base_dir=path.parent).tyre_model == "pacejka"
    data, path = _scenario_dict("paper_bend100_rr_burst_iesp.yaml", tyre_model="magic")
    with pytest.raises(ScenarioError) as e:
        parse_scenario(data, source=str(path), base_dir=path.parent)
    assert str(e.value) == (f"{path}: field 'car.tyre_model' = 'magic': must be a registered tyre model: "
                            f"one of paper, pacejka")


@pytest.mark.parametrize("name", ["paper_bend100_rr_burst_iesp.yaml", "paper_bend100_rr_burst_none.yaml"])
def test_headline_case_runs_with_the_pacejka_tyre(name):
    data, path = _scenario_dict(name, tyre_model="pacejka")
    sc = parse_scenario(data, source=str(path), base_dir=path.parent)
    res = run_scenario(sc)
    s = res.summary
    assert res.periods == sc.n_periods                   # ran to the end
    for v in (s.max_abs_beta_deg, s.max_trajectory_error, s.mean_trajectory_error, s.max_yaw_rate_error_deg_s,
              s.final_speed, s.distance):
        assert math.isfinite(v)
    # the tyre model is what changed: same case with the paper tyre differs
    paper = run_scenario(dataclasses.replace(sc, tyre_model="paper"), record=False).summary
    assert repr(paper) == repr(run_scenario(load_scenario(path), record=False).summary)   # nan != nan
    assert paper.max_trajectory_error != s.max_trajectory_error
