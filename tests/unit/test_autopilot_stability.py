"""The driver (autopilot) alone is stable at every speed: a 3.5 m lane change and a 1 m step in the
path, 30 to 250 km/h, in-process, no burst, no stability controller (``controller: none``).

Manoeuvres (built by :func:`manoeuvre`, straight road, dry, mu 0.9, speed holder at V):

* lane change: 1 s of straight, then ``lateral_shift`` 3.5 m to the left over 2.5 V m of arc
  (2.5 s; peak path curvature 14 / (2.5 V)^2, i.e. 2.2 m/s^2 of lateral acceleration at any
  speed), then straight to the end;
* step: the car starts 1 m to the LEFT of a straight path (the path is moved 1 m to the right of the
  scenario's start pose; the car starts at the pose), so the lateral error steps to +1 m at t = 0.

The lateral error e (GC, + = left of the path, the metrics' ``trajectory_error``) must be well damped:

* overshoot: lane change, the car passes beyond the target lane by at most 15 % of 3.5 m (0.525 m)
  after the shift; step, the error crosses to the other side by at most 15 % of the 1 m step;
* decay ratio of successive opposite peaks of e after the manoeuvre (peaks above 2 cm): <= 0.3;
* settled: |e| < 0.1 m from ``SETTLE`` s after the manoeuvre's end to the end of the run;
* no sustained oscillation: RMS of e over the last 3 s < 2 cm, RMS of the yaw rate over the last
  3 s < 0.5 deg/s (a limit cycle of the old driver is several deg/s).
"""
import math

import numpy as np
import pytest

from iesp_autopilot.trajectory import Trajectory
from iesp_scenario.scenario import parse_scenario
from iesp_tools.inprocess import run_scenario

SPEEDS_KMH = (30, 60, 95, 130, 160, 200, 250)
LANE = 3.5                 # m, lane change offset
STEP = 1.0                 # m, step of the path (car left of the path)
LEAD = 1.0                 # s of straight before the lane change
SHIFT_TIME = 2.5           # s, the lane change's length over V
SETTLE = 4.0               # s after the manoeuvre's end: |e| < SETTLED from then on
SETTLED = 0.1              # m
OVERSHOOT = 0.15           # of the offset
DECAY = 0.3                # |peak n+1| / |peak n|
PEAK_MIN = 0.02            # m: smaller extrema are not counted as peaks
TAIL = 3.0                 # s at the end for the RMS checks
TAIL_RMS_E = 0.02          # m
TAIL_RMS_R = math.radians(0.5)   # rad/s
DURATION = 12.0            # s


def manoeuvre(kind, speed_kmh, duration=DURATION):
    """The Scenario of a lane change or a step (see the module docstring) at ``speed_kmh``."""
    v = speed_kmh / 3.6
    total = v * (duration + 5.0)
    if kind == "lane_change":
        lead, shift = v * LEAD, v * SHIFT_TIME
        segs = [{"kind": "straight", "length": lead}, {"kind": "lateral_shift", "length": shift, "offset": LANE},
                {"kind": "straight", "length": total - lead - shift}]
    elif kind == "step":
        segs = [{"kind": "straight", "length": total}]
    else:
        raise ValueError(kind)
    sc = parse_scenario({"name": f"driver_{kind}_{speed_kmh}kmh", "car": {"params_file": "saloon.yaml"},
                         "road": {"condition": "dry", "mu": 0.9},
                         "trajectory": {"start": {"x": 0.0, "y": 0.0, "yaw": 0.0}, "segments": segs},
                         "initial_speed": v, "pedals": {"speed_holder": {"speed": v}}, "controller": "none",
                         "end": {"duration": duration}})
    if kind == "step":
        # the path, not the car, moves: the car starts at trajectory_spec's pose, the pilot and the
        # metrics get the path STEP m to its right (Scenario.trajectory shadowed on this instance)
        t = sc.trajectory_spec
        segments = sc.trajectory().segments
        sc.trajectory = lambda: Trajectory(t["x0"], t["y0"] - STEP, t["psi0"], segments)
    return sc


def end_of_manoeuvre(kind):
    """s: when the path's manoeuvre is over (the lane change's end, or 0 for the step)."""
    return LEAD + SHIFT_TIME if kind == "lane_change" else 0.0


def peaks(e, min_abs=PEAK_MIN):
    """Successive extrema of e of alternating sign, |e| > min_abs (the largest of each half-wave)."""
    out = []
    for v in e:
        if abs(v) <= min_abs:
            continue
        if out and math.copysign(1.0, v) == math.copysign(1.0, out[-1]):
            if abs(v) > abs(out[-1]):
                out[-1] = v
        else:
            out.append(v)
    return out


def damping(kind, history):
    """Figures of one run: overshoot (fraction of the offset), decay ratio (worst successive peak
    ratio after the manoeuvre, 0 if fewer than two peaks), settling time after the manoeuvre's end
    (s, inf if never within SETTLED), tail RMS of e (m) and of the yaw rate (rad/s), max |e| (m)."""
    t, e, r = history["t"], history["trajectory_error"], history["yaw_rate"]
    t_end = end_of_manoeuvre(kind)
    after = t >= t_end
    if kind == "lane_change":
        overshoot = max(0.0, float(np.max(e[after]))) / LANE      # + = left of the target lane
        wave = e[after]
    else:
        overshoot = max(0.0, float(-np.min(e))) / STEP            # crossing to the right of the path
        wave = e
    p = peaks(wave)
    ratios = [abs(b) / abs(a) for a, b in zip(p, p[1:])]
    decay = max(ratios) if ratios else 0.0
    outside = np.nonzero(np.abs(e) >= SETTLED)[0]
    t_settle = 0.0 if len(outside) == 0 else float(t[min(outside[-1] + 1, len(t) - 1)]) - t_end
    if len(outside) and outside[-1] == len(t) - 1:
        t_settle = math.inf
    tail = t >= t[-1] - TAIL
    return {"overshoot": overshoot, "decay": decay, "settle": t_settle,
            "rms_e": float(np.sqrt(np.mean(e[tail] ** 2))), "rms_r": float(np.sqrt(np.mean(r[tail] ** 2))),
            "max_e": float(np.max(np.abs(e))), "peaks": p}


_runs = {}


def figures(kind, speed_kmh):
    key = (kind, speed_kmh)
    if key not in _runs:
        res = run_scenario(manoeuvre(kind, speed_kmh), controller="none")
        assert not res.summary.spin, res.summary.format()
        _runs[key] = damping(kind, res.history)
    return _runs[key]


@pytest.mark.parametrize("kind", ["lane_change", "step"])
@pytest.mark.parametrize("speed_kmh", SPEEDS_KMH)
def test_overshoot_bounded(kind, speed_kmh):
    f = figures(kind, speed_kmh)
    assert f["overshoot"] <= OVERSHOOT, f


@pytest.mark.parametrize("kind", ["lane_change", "step"])
@pytest.mark.parametrize("speed_kmh", SPEEDS_KMH)
def test_successive_peaks_decay(kind, speed_kmh):
    f = figures(kind, speed_kmh)
    assert f["decay"] <= DECAY, f


@pytest.mark.parametrize("kind", ["lane_change", "step"])
@pytest.mark.parametrize("speed_kmh", SPEEDS_KMH)
def test_settles_and_no_sustained_oscillation(kind, speed_kmh):
    f = figures(kind, speed_kmh)
    assert f["settle"] <= SETTLE, f
    assert f["rms_e"] < TAIL_RMS_E, f
    assert f["rms_r"] < TAIL_RMS_R, f


def test_manoeuvres_are_what_they_say():
    """The lane change's path ends 3.5 m to the left; the step's path starts 1 m right of the car."""
    lc = manoeuvre("lane_change", 95)
    path = lc.trajectory()
    assert path.pose(path.length)[1] == pytest.approx(LANE, abs=1e-6)
    st = manoeuvre("step", 95)
    assert st.trajectory().project(st.trajectory_spec["x0"], st.trajectory_spec["y0"])[1] == pytest.approx(STEP)


def _cfg_with(**schedule):
    """The shipped config with its speed schedule's columns replaced by ``schedule``'s."""
    from iesp_autopilot.pilot import load_config
    cfg = load_config()
    cfg["speed_schedule"] = dict(cfg["speed_schedule"], **schedule)
    return cfg


def test_speed_schedule_interpolates_between_knots_and_holds_beyond():
    """PreviewErr's preview time is the schedule's at the perceived speed (linear between knots)."""
    from iesp_autopilot.pilot import Autopilot, View
    one = {"kinematic_preview_time": [0.25, 0.25], "preview_error_gain": [1.0, 1.0], "yaw_rate_error_gain": [1.0, 1.0],
           "output_gain": [1.0, 1.0], "integral_gain": [0.0, 0.0]}
    cfg = _cfg_with(speed=[10.0, 30.0], fuzzy_preview_time=[0.4, 1.2], **one)
    path = Trajectory(0.0, 0.0, 0.0, [manoeuvre("step", 95).trajectory().segments[0]])
    for v, t_f in ((5.0, 0.4), (10.0, 0.4), (15.0, 0.6), (25.0, 1.0), (40.0, 1.2)):
        p = Autopilot(path, cfg=cfg)
        p.step(View(0.0, 20.0, 0.5, 0.1, 0.0, v), 0.005)   # a car standing still: its yaw is its direction
        assert p.diagnostics.preview_error == pytest.approx(0.5 + v * t_f * math.sin(0.1), rel=1e-12), v


@pytest.mark.parametrize("change, field", [
    ({"output_gain": [1.0]}, "speed_schedule.output_gain"),
    ({"preview_error_gain": [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, -0.1]}, "speed_schedule.preview_error_gain"),
    ({"speed": [8.0, 16.0, 16.0, 36.0, 44.0, 55.0, 69.0]}, "speed_schedule.speed"),
    ({"fuzzy_preview_time": [0.7, 0.56, 0.7, float("nan"), 0.7, 0.9, 0.9]}, "speed_schedule.fuzzy_preview_time"),
])
def test_bad_speed_schedule_is_refused_naming_the_field(change, field):
    from iesp_autopilot.pilot import Autopilot
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        Autopilot(manoeuvre("step", 95).trajectory(), cfg=_cfg_with(**change))


def test_scalar_beside_the_schedule_is_refused_and_without_it_the_scalars_are_used():
    from iesp_autopilot.pilot import load_config, speed_schedule
    cfg = load_config()
    cfg["fuzzy_pilot"]["preview_time"] = 0.35
    with pytest.raises(ValueError, match=r"fuzzy_pilot\.preview_time = 0\.35: not allowed beside speed_schedule"):
        speed_schedule(cfg)
    del cfg["speed_schedule"]
    cfg["kinematic"]["preview_time"], cfg["fuzzy_pilot"]["integral_gain"] = 0.25, 0.1
    assert speed_schedule(cfg).tolist() == [[0.0, 0.25, 0.35, 1.0, 1.0, 1.0, 0.1]]   # the paper's fixed gains


@pytest.mark.parametrize("change, field", [
    ({"gain": -0.5}, "yaw_observer.gain"),
    ({"time_constant": 0.0}, "yaw_observer.time_constant"),
    ({"fade_acceleration": float("nan")}, "yaw_observer.fade_acceleration"),
    ({"limit": True}, "yaw_observer.limit"),
])
def test_bad_yaw_observer_is_refused_naming_the_field(change, field):
    from iesp_autopilot.pilot import Autopilot, load_config
    cfg = load_config()
    cfg["yaw_observer"] = dict(cfg["yaw_observer"], **change)
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        Autopilot(manoeuvre("step", 95).trajectory(), cfg=cfg)


def test_yaw_observer_steers_against_a_steady_yaw_the_steering_does_not_explain():
    """A car going straight at 20 m/s but yawing right at 0.1 rad/s with the wheels straight: the
    observer's counter-steer grows to the left (positive), within its limit; without the section none."""
    from iesp_autopilot.pilot import Autopilot, View, load_config
    path = Trajectory(0.0, 0.0, 0.0, [manoeuvre("step", 95).trajectory().segments[0]])
    cfg = load_config()
    off = load_config()
    del off["yaw_observer"]
    steer = {}
    for name, c in (("on", cfg), ("off", off)):
        p = Autopilot(path, cfg=c)
        for k in range(200):     # 1 s; the car kept on the path, only its yaw rate is odd
            p.step(View(k * 0.005, 20.0 * k * 0.005, 0.0, 0.0, -0.1, 20.0), 0.005)
        steer[name] = p.delta
    assert 0.02 < steer["on"] - steer["off"] <= cfg["yaw_observer"]["limit"] + 1e-12, steer
