"""Tyre-road contact models of iesp_vehicle_sim (paper 2.1 and 2.1.1)."""
import math

import pytest

from iesp_vehicle_sim.tyre import MagicCurve, PaperTyre, deflated_mu, lateral_load_factor, slips

DEG = math.pi / 180.0


@pytest.fixture
def curves():
    return MagicCurve(1.17, 0.17, 0.76, 1.0), MagicCurve(1.05, 8.5 * DEG, 0.89, 0.5 * math.pi)


def test_pure_curve_has_its_peak_and_sliding_value(curves):
    cx, cy = curves
    for c in (cx, cy):
        grid = [c.x_slide * k / 20000 for k in range(1, 20001)]
        vals = [c(x) for x in grid]
        k = max(range(len(vals)), key=vals.__getitem__)
        assert grid[k] == pytest.approx(c.x_peak, rel=2e-3)
        assert vals[k] == pytest.approx(c.mu_peak, rel=1e-9)
        assert c(c.x_slide) == pytest.approx(c.mu_slide, rel=1e-9)
        assert c(-0.3 * c.x_peak) == pytest.approx(-c(0.3 * c.x_peak))   # odd
    # the PAC2002 lateral set of anchors.md has a cornering stiffness of about 21.9 Fz/rad
    assert cy.stiffness == pytest.approx(21.9, rel=0.1)


def test_scaling_keeps_shape_and_sets_peak(curves):
    cx, _ = curves
    s = cx.scaled(0.9 / 1.17)
    assert s.mu_peak == pytest.approx(0.9)
    assert s.C == pytest.approx(cx.C, rel=1e-6)
    assert s(0.17) == pytest.approx(0.9)


def _mu(cx, cy, sigma, alpha):
    # at the nominal load the load factor is exactly 1: alpha_p = the curve's own
    return PaperTyre(cx, cy, 1.715, 3680.0).mu(sigma, alpha, 3680.0)


def test_paper_tyre_secant_is_mu_long_over_sigma(curves):
    cx, cy = curves
    tyre = PaperTyre(cx, cy, 1.715, 3680.0)
    for sigma, alpha in ((0.05, 0.0), (-0.3, 0.1), (0.9, -0.2)):
        mux, _, g = tyre.mu(sigma, alpha, 3680.0)
        assert g / tyre.secant_scale == pytest.approx(mux / sigma, rel=1e-12)
    _, _, g = tyre.mu(0.0, 0.0, 3680.0)
    assert g / tyre.secant_scale == pytest.approx(cx.stiffness, rel=1e-12)


def test_combined_slip_reduces_to_pure_slip(curves):
    cx, cy = curves
    for sigma in (-1.0, -0.3, -0.05, 0.02, 0.17, 0.6):
        mux, muy, _ = _mu(cx, cy, sigma, 0.0)
        assert mux == pytest.approx(cx(sigma), rel=1e-12) and muy == 0.0
    for alpha in (-0.5, -0.05, 0.01, 0.148, 1.2):
        mux, muy, _ = _mu(cx, cy, 0.0, alpha)
        assert muy == pytest.approx(-cy(alpha), rel=1e-12) and mux == 0.0


def test_friction_ellipse_below_peak(curves):
    """Eq. (1): below the peak the working point lies on the ellipse whose semi-axes are the pure values."""
    cx, cy = curves
    sigma, alpha = -0.06, 3.0 * DEG
    mux, muy, _ = _mu(cx, cy, sigma, alpha)
    s = math.hypot(sigma / cx.x_peak, alpha / cy.x_peak)
    assert s < 1.0
    ax, ay = abs(cx(s * cx.x_peak)), abs(cy(s * cy.x_peak))
    assert (mux / ax) ** 2 + (muy / ay) ** 2 == pytest.approx(1.0, rel=1e-12)
    # combined slip never exceeds the friction limit
    for sg in [k / 50 - 1 for k in range(101)]:
        for al in [k * DEG for k in range(-30, 31, 3)]:
            mx, my, _ = _mu(cx, cy, sg, al)
            assert (mx / cx.mu_peak) ** 2 + (my / cy.mu_peak) ** 2 <= 1.0 + 1e-9


def test_trasv_saturates_past_the_longitudinal_peak(curves):
    """The correction: past sigma_p, |mu_trasv| keeps falling; the naive ellipse would let it recover."""
    cx, cy = curves
    alpha = 4.0 * DEG
    sigmas = [-cx.x_peak * k / 10 for k in range(10, 59)] + [-1.0]
    muy = [abs(_mu(cx, cy, s, alpha)[1]) for s in sigmas]
    assert all(b <= a + 1e-12 for a, b in zip(muy, muy[1:]))
    locked = muy[-1]
    assert locked < 0.2 * abs(cy(alpha))     # a locked wheel has little side force
    naive = abs(cy(alpha)) * math.sqrt(1.0 - (cx(1.0) / cx.mu_peak) ** 2)
    assert naive > 3.0 * locked


def test_deflated_force_opposes_sliding_with_elliptic_polar():
    mu_l, mu_t = 0.3, 0.1
    for ang in (0.0, 0.3, 1.0, 0.5 * math.pi, 2.5, -2.0):
        vs = 5.0
        vx, vy = vs * math.cos(ang), vs * math.sin(ang)
        mx, my, k = deflated_mu(vx, vy, mu_l, mu_t, 1.0)
        mag = math.hypot(mx, my)
        expected = 1.0 / math.sqrt(math.cos(ang) ** 2 / mu_l ** 2 + math.sin(ang) ** 2 / mu_t ** 2)
        assert mag == pytest.approx(expected, rel=1e-12)
        assert mx * vx + my * vy == pytest.approx(-mag * vs, rel=1e-12)   # anti-parallel
    # below v_min the force is viscous (proportional to the sliding speed)
    a = deflated_mu(0.2, 0.0, mu_l, mu_t, 1.0)[0]
    b = deflated_mu(0.4, 0.0, mu_l, mu_t, 1.0)[0]
    assert b == pytest.approx(2 * a)


def test_slips_are_regularised_at_standstill():
    sigma, alpha, den = slips(0.0, 0.0, 0.0, 0.3, 1.0)
    assert (sigma, alpha, den) == (0.0, 0.0, 1.0)
    sigma, _, _ = slips(20.0, 0.0, 0.0, 0.3, 1.0)
    assert sigma == -1.0                      # locked wheel
    sigma, _, _ = slips(0.0, 0.0, 50.0, 0.3, 1.0)
    assert sigma == 1.0                       # spinning on the spot
    sigma, _, _ = slips(0.5, 0.0, 0.0, 0.3, 1.0)
    assert sigma == pytest.approx(-0.5)       # viscous region


def test_lateral_load_factor_is_degressive():
    assert lateral_load_factor(3680.0, 3680.0, 1.715) == pytest.approx(1.0)
    vals = [lateral_load_factor(f, 3680.0, 1.715) for f in (0.0, 1000.0, 3000.0, 5000.0, 8000.0)]
    assert all(b < a for a, b in zip(vals, vals[1:]))
