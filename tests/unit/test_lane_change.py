"""ISO 3888 lane changes: the cone geometry for a given car width, the body-outline cone-touch check
on synthetic poses, the speed search on known pass functions, and one small real run each way.

Known answers: the lane widths and gate positions of the standards' formulas for b = 1.8 m; a car
centred in the lanes touches nothing, one shifted by (lane width - b) / 2 + a little touches at the
lane it was shifted in; a car rotated by a known angle has its corners where the rotation puts them;
a monotone pass function with a known threshold is found to 1 km/h in the fewest runs.
"""
import math

import numpy as np
import pytest

from iesp_scenario import lane_change as lc
from iesp_tools import lane_change as tool

B = 1.8          # m, a car width for the geometry tests
OUTLINE = (3.8, 1.0, 0.9)    # m: front, rear, half width (length 4.8 m, b = 1.8 m)


# ------------------------------------------------------------------------- geometry

def test_iso3888_1_lane_widths_and_gates():
    c = lc.course("iso3888-1", B)
    w1, w3, w5 = (ln.width for ln in c.lanes)
    assert (w1, w3, w5) == pytest.approx((1.1 * B + 0.25, 1.2 * B + 0.25, 1.3 * B + 0.25), abs=1e-12)
    assert [(ln.x0, ln.x1) for ln in c.lanes] == [(0.0, 15.0), (45.0, 70.0), (95.0, 110.0)]
    assert c.length == 110.0
    l1, l3, l5 = c.lanes
    assert l1.centre == pytest.approx(0.0, abs=1e-12)
    assert l3.y_right - l1.y_right == pytest.approx(3.5, abs=1e-12)     # near-side lines 3.5 m apart
    assert l5.y_right == pytest.approx(l1.y_right, abs=1e-12)           # lane 5 back in line


def test_iso3888_2_lane_widths_and_gates():
    c = lc.course("iso3888-2", B)
    assert [ln.width for ln in c.lanes] == pytest.approx([1.1 * B + 0.25, B + 1.0, 3.0], abs=1e-12)
    assert [v for ln in c.lanes for v in (ln.x0, ln.x1)] == pytest.approx([0.0, 12.0, 25.5, 36.5, 49.0, 61.0])
    l1, l3, l5 = c.lanes
    assert l3.y_right - l1.y_left == pytest.approx(1.0, abs=1e-12)      # a 1 m gap
    assert l5.y_right == pytest.approx(l1.y_right, abs=1e-12)


def test_a_change_to_the_right_mirrors_the_course():
    left, right = lc.course("iso3888-2", B), lc.course("iso3888-2", B, side=-1.0)
    for a, b in zip(left.lanes, right.lanes):
        assert (b.y_right, b.y_left) == pytest.approx((-a.y_left, -a.y_right))


@pytest.mark.parametrize("bad", [("iso3888-3", B), ("iso3888-1", 0.0), ("iso3888-1", float("nan"))])
def test_bad_standard_or_width_refused(bad):
    with pytest.raises(ValueError):
        lc.course(*bad)


# ------------------------------------------------------------------------- the cone-touch check

def poses_through(c, offset_in=None, shift=0.0, step=0.1):
    """A car driving along +x, straight, at each lane's centre (jumping between lanes inside the
    free sections), ``shift`` m to the left inside the lane numbered ``offset_in``."""
    x = np.arange(-10.0, c.length + 10.0, step)
    y = np.zeros_like(x)
    l1, l3, l5 = c.lanes
    mid2, mid4 = 0.5 * (l1.x1 + l3.x0), 0.5 * (l3.x1 + l5.x0)
    for ln, lo, hi in ((l1, -np.inf, mid2), (l3, mid2, mid4), (l5, mid4, np.inf)):
        sel = (x >= lo) & (x < hi)
        y[sel] = ln.centre + (shift if ln.section == offset_in else 0.0)
    return x, y, np.zeros_like(x)


@pytest.mark.parametrize("standard", lc.STANDARDS)
def test_a_car_centred_in_the_lanes_touches_nothing(standard):
    c = lc.course(standard, 2.0 * OUTLINE[2])
    assert lc.cone_touches(c, *poses_through(c), OUTLINE) == []


@pytest.mark.parametrize("standard", lc.STANDARDS)
@pytest.mark.parametrize("section", [1, 3, 5])
def test_a_car_shifted_by_its_slack_touches_at_that_lane_only(standard, section):
    c = lc.course(standard, 2.0 * OUTLINE[2])
    lane = c.lanes[(section - 1) // 2]
    slack = 0.5 * lane.width - OUTLINE[2]
    assert lc.cone_touches(c, *poses_through(c, section, slack - 0.01), OUTLINE) == []
    touches = lc.cone_touches(c, *poses_through(c, section, slack + 0.01), OUTLINE)
    assert [(t.section, t.side) for t in touches] == [(section, "left")]
    assert touches[0].depth == pytest.approx(0.01, abs=1e-9)
    x, _, _ = poses_through(c)
    k = touches[0].index                                         # first touched as the front reaches the lane
    assert x[k] + OUTLINE[0] >= lane.x0 > x[k - 1] + OUTLINE[0]


def test_rotated_car_corners():
    yaw = math.radians(30.0)
    cx, cy = lc.body_corners(10.0, 2.0, yaw, *OUTLINE)
    front, rear, half = OUTLINE
    c, s = math.cos(yaw), math.sin(yaw)
    want = [(front, half), (front, -half), (-rear, -half), (-rear, half)]
    for k, (lx, ly) in enumerate(want):
        assert cx[0, k] == pytest.approx(10.0 + c * lx - s * ly, abs=1e-12)
        assert cy[0, k] == pytest.approx(2.0 + s * lx + c * ly, abs=1e-12)
    # the front-left corner of a car yawed 90 deg is at (x - half, y + front)
    cx, cy = lc.body_corners(0.0, 0.0, math.pi / 2, *OUTLINE)
    assert (cx[0, 0], cy[0, 0]) == pytest.approx((-half, front), abs=1e-12)


def test_a_yawed_car_touches_by_its_corner_not_its_centre():
    """The GC on the lane centre, the body yawed: the front-left corner goes past the left line by
    exactly front sin(yaw) + half cos(yaw) - w / 2 (the clipped polygon's extreme is that corner)."""
    c = lc.course("iso3888-1", 2.0 * OUTLINE[2])
    l3 = c.lanes[1]
    yaw = math.radians(8.0)
    x = np.array([0.5 * (l3.x0 + l3.x1)])
    touches = lc.cone_touches(c, x, np.array([l3.centre]), np.array([yaw]), OUTLINE)
    reach = OUTLINE[0] * math.sin(yaw) + OUTLINE[2] * math.cos(yaw)        # the front-left corner
    reach_rear = OUTLINE[1] * math.sin(yaw) + OUTLINE[2] * math.cos(yaw)   # the rear-right corner
    assert reach > 0.5 * l3.width > reach_rear    # this yaw crosses the left line only
    assert [(t.section, t.side) for t in touches] == [(3, "left")]
    assert touches[0].depth == pytest.approx(reach - 0.5 * l3.width, abs=1e-12)
    assert lc.clearance(c, x, np.array([l3.centre]), np.array([yaw]), OUTLINE) == pytest.approx(-touches[0].depth)


def test_a_body_over_the_lane_end_is_clipped_at_the_gate():
    """The car ahead of lane 1's exit, crosswise: only the part of the body over x <= x1 counts;
    the crossing of its edge with x = x1 is the extreme (the corners themselves are past the gate)."""
    c = lc.course("iso3888-1", 2.0 * OUTLINE[2])
    l1 = c.lanes[0]
    cx = np.array([[l1.x1 - 1.0, l1.x1 + 1.0, l1.x1 + 1.0, l1.x1 - 1.0]])    # a square 2 m across the gate
    cy = np.array([[l1.y_left - 0.5, l1.y_left + 1.5, l1.y_left + 1.5, l1.y_left - 0.5]])
    y_min, y_max = lc.lateral_extent(cx, cy, l1.x0, l1.x1)
    assert y_max[0] == pytest.approx(l1.y_left + 0.5, abs=1e-12)     # the edge at x1: halfway up
    assert y_min[0] == pytest.approx(l1.y_left - 0.5, abs=1e-12)
    far = cx + 5.0
    assert np.isnan(lc.lateral_extent(far, cy, l1.x0, l1.x1)[1][0])   # not over the lane: no extent


def test_reached_exit_needs_the_whole_body_past_it():
    c = lc.course("iso3888-2", B)
    assert not lc.reached_exit(c, [c.length + OUTLINE[1] - 0.01], OUTLINE)
    assert lc.reached_exit(c, [c.length + OUTLINE[1]], OUTLINE)


# ------------------------------------------------------------------------- the speed search

@pytest.mark.parametrize("threshold", list(range(10, 201, 7)) + [59, 60, 61, 69, 70, 71, 200])
def test_search_finds_a_known_threshold_to_1_kmh_in_the_fewest_runs(threshold):
    calls = []

    def passes(v):
        calls.append(v)
        return v <= threshold

    best, seen = tool.highest_pass(passes, start=60, step=10, lo=10, hi=200)
    assert best == threshold
    assert len(calls) == len(set(calls)) == len(seen)          # no speed run twice
    # the coarse bracket, from 60 in 10 km/h steps: up through every pass to the first fail (none
    # above 200), or down through every fail to the first pass
    if threshold >= 60:
        coarse = (threshold // 10 - 6 + 1) + (1 if threshold // 10 * 10 + 10 <= 200 else 0)
    else:
        coarse = (60 - threshold // 10 * 10) // 10 + 1
    assert sorted(calls[:coarse]) == sorted({60 + 10 * k for k in range(-5, 15)} & set(calls[:coarse]))
    # then the bisection of the 10 km/h bracket: ceil(log2 10) = 4 runs at most, 3 at least
    if threshold < 200:
        assert 3 <= len(calls) - coarse <= 4
    else:
        assert len(calls) == coarse


def test_search_bounds():
    best, _ = tool.highest_pass(lambda v: False, start=60, step=10, lo=10, hi=200)
    assert best is None
    best, seen = tool.highest_pass(lambda v: True, start=60, step=10, lo=10, hi=200)
    assert best == 200 and max(seen) == 200


# ------------------------------------------------------------------------- the path

@pytest.mark.parametrize("standard", lc.STANDARDS)
def test_path_runs_on_the_lane_centres_in_the_gated_lanes(standard):
    """The path of a line (bias, overlap) built from the scenario segments: on its lane-1 line until
    ``overlap`` m before lane 1's exit, within 5 cm of it at the exit, on lane 3's centre over lane
    3's middle and on lane 5's centre in lane 5."""
    from iesp_scenario.scenario import parse_scenario
    car, params, outline = tool.load_car("saloon.yaml")
    c = lc.course(standard, params.body_width)
    bias, overlap = 0.5, 2.0
    sc = parse_scenario(tool.scenario_data(c, car, "none", 60.0, (bias, overlap), outline=outline))
    traj = sc.trajectory()
    run_up = tool.run_up_of(60.0)
    l1, l3, l5 = c.lanes
    y1 = l1.centre - bias * 0.5 * (l1.width - c.b)           # lane 1's line: half its slack to the right

    def y_at(x):
        s, e, _, _ = traj.project(x + run_up, 0.0)
        return -e                        # the point (x, 0) is e left of the path: the path is at y = -e

    assert y_at(l1.x1 - overlap - 0.01) == pytest.approx(y1, abs=1e-9)     # straight until the shift
    assert 0.0 < y_at(l1.x1) - y1 < 0.05
    assert y_at(0.5 * (l3.x0 + l3.x1)) == pytest.approx(l3.centre, abs=1e-6)
    assert y_at(l5.x1) == pytest.approx(l5.centre, abs=1e-6)


def test_lines_cover_the_biases_and_overlaps():
    c = lc.course("iso3888-2", B)
    got = tool.lines(c)
    cap = 0.5 * min(c.sections[::2])                  # 5.5 m: lane 3 keeps a straight between the shifts
    overlaps = sorted({e for _, e in got})
    assert len(got) == len(set(got)) == len(tool.LINE_BIASES) * len(overlaps)
    assert overlaps[0] == 0.0 and cap - tool.LINE_OVERLAP_STEP <= overlaps[-1] < cap
    assert np.allclose(np.diff(overlaps), tool.LINE_OVERLAP_STEP)


def test_saloon_has_a_body_outline():
    _, params, outline = tool.load_car("saloon.yaml")
    assert params.body_width == 1.820
    assert outline[0] + outline[1] == pytest.approx(params.body_length)
    assert outline[0] == pytest.approx(params.lf + params.front_overhang)


def test_car_without_outline_refused_naming_the_field(tmp_path):
    import yaml
    from iesp_common.config import config_file
    data = yaml.safe_load(open(config_file("iesp_vehicle_sim", "saloon.yaml")))
    for k in ("width", "length", "front_overhang"):
        del data["body"][k]
    f = tmp_path / "car.yaml"
    f.write_text(yaml.safe_dump(data))
    with pytest.raises(tool.LaneChangeError, match=r"car\.yaml: field 'body\.width'"):
        tool.load_car(str(f))
    data["body"]["width"] = 1.8
    f.write_text(yaml.safe_dump(data))
    with pytest.raises(tool.LaneChangeError, match=r"body\.length"):
        tool.load_car(str(f))


# ------------------------------------------------------------------------- one real run each way

def test_real_runs_a_low_speed_passes_a_high_one_fails():
    car, params, outline = tool.load_car("saloon.yaml")
    c = lc.course("iso3888-1", params.body_width)
    slow = tool.evaluate(c, car, outline, "none", 50.0, (0.0, 0.0))
    assert slow.passed and slow.touch is None and slow.reached_exit
    fast = tool.evaluate(c, car, outline, "none", 120.0, (0.0, 0.0))
    assert not fast.passed and fast.touch is not None


# ------------------------------------------------------------------------- the command

def test_the_manoeuvre_command_has_both_lane_changes():
    """``iesp-maneuver iso3888-1`` / ``iso3888-2``: the options every subcommand has, one output
    directory for both standards by default."""
    from iesp_tools import maneuver
    ap = maneuver.build_parser()
    a = ap.parse_args(["iso3888-2", "--controller", "none", "--controller", "iesp", "--workers", "2"])
    assert (a.command, a.controller, a.workers, a.car, a.out_name) == ("iso3888-2", ["none", "iesp"], 2,
                                                                        "saloon.yaml", "lane-change")
    assert callable(a.func)
    assert ap.parse_args(["iso3888-1"]).out_name == "lane-change"


@pytest.mark.parametrize("args,words", [
    (["--car", "no_such_car.yaml"], "no_such_car.yaml: no such car file"),
    (["--controller", "no_such_controller"], "no_such_controller"),
    (["--workers", "0"], "--workers 0"),
])
def test_bad_input_exits_2_naming_it_and_writes_nothing(tmp_path, capsys, args, words):
    from iesp_tools import maneuver
    out = tmp_path / "out"
    assert maneuver.main(["iso3888-1", "--out", str(out)] + args) == 2
    assert words in capsys.readouterr().err
    assert not out.exists()


def test_a_car_without_a_body_outline_is_refused_by_all_before_anything_runs(tmp_path, capsys):
    import yaml
    from iesp_common.config import config_file
    from iesp_tools import maneuver
    data = yaml.safe_load(open(config_file("iesp_vehicle_sim", "saloon.yaml")))
    for k in ("width", "length", "front_overhang"):
        del data["body"][k]
    car = tmp_path / "car.yaml"
    car.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    assert maneuver.main(["all", "--car", str(car), "--out", str(out)]) == 2
    assert "body.width" in capsys.readouterr().err
    assert not out.exists()
