"""Reference model eq. 9-14 and errors eq. 15-17 against hand computation."""
import math

import pytest

from iesp_common.constants import G
from iesp_controller.reference import ReferenceParams, reference

P = ReferenceParams(wheelbase=2.7, b=1.5, k_us=0.0012, k_ps=0.0055, mu_y_max=0.9, v_min=3.0)


def test_linear_range_selects_eq10():
    # V = 20 m/s, delta = 0.02 rad (left): eq. 9 = tan(.02)/2.7*20 = 0.148168 rad/s
    # eq. 10 = eq. 9 / (1 + 0.0012*400) = 0.148168 / 1.48 = 0.100114; eq. 14 = 0.9*9.80665/20 = 0.441299
    r = reference(0.02, 20.0, P)
    assert r.psi_dot_kin == pytest.approx(math.tan(0.02) / 2.7 * 20.0)
    assert r.psi_dot_ref == pytest.approx(0.1001136, rel=1e-5)
    assert r.psi_dot_limit == pytest.approx(0.441299, rel=1e-6)
    assert r.psi_dot_target == pytest.approx(r.psi_dot_ref)
    # eq. 11: beta_ref = curvature (b - k_ps V^2) = 0.1001136/20 * (1.5 - 2.2) = -0.0035040
    assert r.beta_ref == pytest.approx(0.1001136 / 20 * (1.5 - 0.0055 * 400), rel=1e-5)
    assert r.limit == pytest.approx(0.1001136 - 0.441299, rel=1e-5)


def test_friction_limit_selected_and_sign_kept_in_right_bend():
    # V = 30, delta = -0.1 (right): eq. 9 = -1.11485, eq. 10 = -1.11485/2.08 = -0.535987;
    # eq. 14 = 0.9 * G / 30 -> target = -0.9 * G / 30 (lowest magnitude, sign of the steering)
    r = reference(-0.1, 30.0, P)
    assert r.psi_dot_ref == pytest.approx(math.tan(-0.1) / 2.7 * 30 / 2.08)
    assert r.psi_dot_limit == pytest.approx(0.9 * G / 30)
    assert r.psi_dot_target == pytest.approx(-0.9 * G / 30)
    assert r.beta_ref == pytest.approx(-0.9 * G / 30 / 30 * (1.5 - 0.0055 * 900))
    assert r.limit == pytest.approx(abs(r.psi_dot_ref) - 0.9 * G / 30)
    assert r.limit > 0


def test_eq9_selected_when_it_is_lowest():
    p = ReferenceParams(wheelbase=2.7, b=1.5, k_us=-0.0005, k_ps=0.0, mu_y_max=0.9)
    r = reference(0.01, 15.0, p)          # negative k_us: eq. 10 > eq. 9
    assert abs(r.psi_dot_ref) > abs(r.psi_dot_kin)
    assert r.psi_dot_target == pytest.approx(r.psi_dot_kin)


def test_straight_and_low_speed():
    r = reference(0.0, 25.0, P)
    assert r.psi_dot_target == 0.0 and r.beta_ref == 0.0
    r = reference(0.3, 1.0, P)            # eq. 14 floored at v_min
    assert r.psi_dot_limit == pytest.approx(0.9 * G / 3.0)
