"""Trajectory geometry against analytic references, and the fuzzy pilot against scikit-fuzzy."""
import math

import numpy as np
import pytest
from scipy.special import fresnel

from iesp_autopilot.trajectory import Segment, Trajectory, bend, lateral_shift, STRAIGHT, ARC, CLOTHOID


def test_straight_and_arc_closed_form():
    t = Trajectory(1.0, 2.0, 0.3, [Segment.straight(10.0), Segment.arc(50.0, -0.02)])
    assert t.length == pytest.approx(60.0)
    x, y, psi, k = t.pose(10.0)
    assert (x, y) == pytest.approx((1 + 10 * math.cos(0.3), 2 + 10 * math.sin(0.3)), abs=1e-12)
    # arc: centre to the right (curvature < 0), radius 50
    cx, cy = x + 50 * math.sin(0.3), y - 50 * math.cos(0.3)
    for s in (12.0, 35.0, 60.0):
        xs, ys, ps, ks = t.pose(s)
        assert math.hypot(xs - cx, ys - cy) == pytest.approx(50.0, abs=1e-9)
        assert ps == pytest.approx(0.3 - 0.02 * (s - 10.0), abs=1e-12)
        assert ks == -0.02


@pytest.mark.parametrize("s", [5.0, 33.3, 99.0, 150.0])
def test_clothoid_against_fresnel(s):
    c = 1e-4  # curvature rate 1/m^2, from zero curvature
    t = Trajectory(0.0, 0.0, 0.0, [Segment.clothoid(150.0, 0.0, c * 150.0)])
    a = math.sqrt(math.pi / c)
    S, C = fresnel(s / a)
    x, y, psi, k = t.pose(s)
    assert x == pytest.approx(a * C, abs=1e-9)
    assert y == pytest.approx(a * S, abs=1e-9)
    assert psi == pytest.approx(0.5 * c * s * s, abs=1e-12)
    assert k == pytest.approx(c * s, abs=1e-12)


def test_clothoid_arc_length_numerically():
    t = Trajectory(0.0, 0.0, 0.0, [Segment.clothoid(80.0, 0.0, -0.01), Segment.arc(100.0, -0.01),
                                   Segment.clothoid(80.0, -0.01, 0.0)])
    s = np.linspace(0.0, t.length, 26001)
    pts = np.array([t.pose(v)[:2] for v in s])
    assert np.sum(np.hypot(*np.diff(pts, axis=0).T)) == pytest.approx(t.length, rel=1e-7)
    # G1: heading continuous, total turn = -(0.4 + 1.0 + 0.4) rad
    assert t.end_pose[2] == pytest.approx(-1.8, abs=1e-12)


def test_projection_on_arc_and_sign():
    r = 100.0
    t = Trajectory(0.0, 0.0, 0.0, bend(-r, 300.0))  # right arc, centre at (0, -100)
    for ang, off in ((0.3, 0.7), (1.2, -2.0), (2.5, 0.05)):
        rr = r + off  # off > 0: towards the outside of a right bend = LEFT of the path
        px, py = rr * math.sin(ang), -r + rr * math.cos(ang)
        s, e, psi, k = t.project(px, py)
        assert s == pytest.approx(r * ang, abs=1e-7)
        assert e == pytest.approx(off, abs=1e-9)
        assert psi == pytest.approx(-ang, abs=1e-9)
        assert k == pytest.approx(-1 / r)


def test_projection_on_clothoid_is_orthogonal_and_tracks():
    t = Trajectory(0.0, 0.0, 0.0, [Segment.straight(20.0), Segment.clothoid(80.0, 0.0, 0.02),
                                   Segment.arc(50.0, 0.02)])
    rng = np.random.default_rng(1)
    for s_true in np.linspace(0.0, 150.0, 400):
        x, y, psi, _ = t.pose(s_true)
        off = rng.uniform(-3, 3)
        px, py = x - off * math.sin(psi), y + off * math.cos(psi)
        s, e, h, _ = t.project(px, py)
        assert s == pytest.approx(s_true, abs=1e-6)
        assert e == pytest.approx(off, abs=1e-6)


def test_projection_beyond_ends_and_global_recovery():
    t = Trajectory(0.0, 0.0, 0.0, [Segment.straight(100.0)])
    assert t.project(120.0, 1.0)[:2] == pytest.approx((120.0, 1.0))
    assert t.project(-5.0, -2.0)[:2] == pytest.approx((-5.0, -2.0))
    t = Trajectory(0.0, 0.0, 0.0, bend(-50.0, 300.0))
    t.project(0.0, 0.0)
    x, y, _, _ = t.pose(250.0)  # a big jump: the global search finds it
    assert t.project(x, y)[0] == pytest.approx(250.0, abs=1e-6)


def test_lateral_shift_offset_and_parallel_end():
    segs = lateral_shift(-3.0, 80.0)
    assert [s.kind for s in segs] == [CLOTHOID] * 4
    t = Trajectory(0.0, 0.0, 0.0, [Segment.straight(10.0)] + segs)
    assert t.end_pose[1] == pytest.approx(-3.0, abs=1e-9)
    assert t.end_pose[2] == pytest.approx(0.0, abs=1e-12)


def test_segment_validation_and_msg_mapping():
    with pytest.raises(ValueError):
        Segment(ARC, 10.0, 0.01, 0.02)
    with pytest.raises(ValueError):
        Segment(STRAIGHT, -1.0)

    class M:  # duck-typed iesp_msgs/Trajectory
        x0, y0, psi0 = 1.0, 2.0, 0.5
        segments = [type("S", (), dict(kind=2, length=40.0, curvature_start=0.0, curvature_end=-0.01))()]
    t = Trajectory.from_msg(M)
    assert t.to_dict()["segments"][0] == {"kind": 2, "length": 40.0, "curvature_start": 0.0, "curvature_end": -0.01}


def test_fuzzy_pilot_matches_skfuzzy_on_a_grid():
    from iesp_autopilot.pilot import load_config
    from iesp_common.fuzzy import build_skfuzzy, compile_fis, reference_simulation, skfuzzy_output
    defn = load_config()["fuzzy"]["steering"]
    fis = compile_fis(defn)
    system = build_skfuzzy(defn)
    sim = reference_simulation(system)
    lo, hi, _ = defn["output"]["universe"]
    tol = 1e-6 * (hi - lo)
    for ep in np.linspace(-1.2, 1.2, 13):
        for er in np.linspace(-0.9, 0.9, 11):
            ref = skfuzzy_output(system, sim, (ep, er))
            got, flags = fis.evaluate(ep, er)
            assert ref is not None and got == pytest.approx(ref, abs=tol), (ep, er)


def test_pilot_signs_and_limits():
    from iesp_autopilot.pilot import Autopilot, View
    t = Trajectory(0.0, 0.0, 0.0, [Segment.straight(500.0)])
    p = Autopilot(t)
    d = [p.step(View(k * 0.005, 10.0 + k * 0.1, 1.0, 0.0, 0.0, 20.0), 0.005) for k in range(200)]
    assert d[-1].road_wheel_angle < 0.0        # left of the path: steers right
    p2 = Autopilot(t)
    steps = [p2.step(View(k * 0.005, 10.0, 30.0, 0.0, 0.0, 20.0), 0.005).road_wheel_angle for k in range(400)]
    assert max(abs(b - a) for a, b in zip(steps, steps[1:])) <= p2.max_rate * 0.005 + 1e-12
    assert min(steps) >= -p2.max_angle
    assert p2.step(View(3.0, 10.0, 0.0, 0.0, 0.0, 1.0), 0.005).clutch == 1.0
