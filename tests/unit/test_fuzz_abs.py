"""Fuzzing the ABS core (issue 21 item 8): sequences of periods with arbitrary floats (NaN, +-inf,
huge, subnormal) in every input (sensors, driver, the stability controller's command, dt), mixed
with plausible braking. Properties, from the package README's "Error detection and handling":
``Abs.step`` never raises; every brake torque is finite, >= 0 and within its actuator's
``brakes.max_torque``; the throttle is finite and in [0, 1]; every non-finite input is named by its
flag (``<field>_nan``) and counts as 0 (no brake from a NaN); an out-of-range pedal, throttle or
cut is saturated and flagged."""
import math

from hypothesis import given, strategies as st

from fuzz_support import ANY_FLOAT, counted, examples, finite
from iesp_abs.abs import Abs
from iesp_common.signals import Actuators, DriverInput, EspCommand, Sensors
from iesp_common.validate import as_float

_abs = []


def ecu():
    if not _abs:
        _abs.append(Abs())
    _abs[0].reset()
    return _abs[0]


def period(bad):
    def f(lo, hi):
        return ANY_FLOAT if bad else st.floats(lo, hi)
    return st.fixed_dictionaries({
        "yaw_rate": f(-1.0, 1.0), "ax": f(-10.0, 5.0), "ay": f(-10.0, 10.0),
        "wheels": st.lists(f(0.0, 120.0), min_size=4, max_size=4), "steer": f(-0.1, 0.1),
        "throttle": f(0.0, 1.0), "brake_pedal": f(0.0, 1.0), "clutch": f(0.0, 1.0),
        "brake_delta": st.lists(f(-3000.0, 3000.0), min_size=4, max_size=4), "cut": f(0.0, 100.0),
        "dt": ANY_FLOAT if bad else st.just(0.005)})


PERIODS = st.lists(st.one_of(period(True), period(False)), min_size=1, max_size=8)


def check_period(a, p, act):
    flags = act.flags
    assert isinstance(act, Actuators)
    assert all(finite(t) for t in act.brake_torque) and finite(act.throttle), act
    assert all(0.0 <= t <= m for t, m in zip(act.brake_torque, a.max_torque)), act
    assert 0.0 <= act.throttle <= 1.0, act
    for name, flag in (("yaw_rate", "yaw_rate_nan"), ("ax", "ax_nan"), ("ay", "ay_nan"), ("steer", "road_wheel_angle_nan"),
                       ("throttle", "throttle_nan"), ("brake_pedal", "brake_pedal_nan"), ("cut", "engine_torque_cut_nan"),
                       ("dt", "dt_nan")):
        if not math.isfinite(p[name]):
            assert flag in flags, (name, p, flags)
    for name, flag, hi in (("throttle", "throttle_saturated", 1.0), ("brake_pedal", "brake_pedal_saturated", 1.0),
                           ("cut", "engine_torque_cut_saturated", 100.0)):
        if math.isfinite(p[name]) and not 0.0 <= p[name] <= hi:
            assert flag in flags, (name, p, flags)
    for i, d in enumerate(p["brake_delta"]):
        if not math.isfinite(d):
            assert f"brake_delta_{i}_nan" in flags, (i, p, flags)
    for i, w in enumerate(p["wheels"]):
        if not math.isfinite(w):
            assert f"wheel_speed_{i}_nan" in flags, (i, p, flags)
    if not math.isfinite(p["throttle"]):
        assert act.throttle == 0.0, act
    d = a.diagnostics
    assert d.flags == flags
    assert all(finite(x) and 0.0 <= x for x in d.loads), d


def run_period(a, p):
    s = Sensors(yaw_rate=p["yaw_rate"], ax=p["ax"], ay=p["ay"], wheel_speeds=tuple(p["wheels"]), road_wheel_angle=p["steer"])
    d = DriverInput(road_wheel_angle=p["steer"], throttle=p["throttle"], brake_pedal=p["brake_pedal"], clutch=p["clutch"])
    e = EspCommand(brake_delta=tuple(p["brake_delta"]), engine_torque_cut=p["cut"])
    return a.step(s, d, e, p["dt"])


@examples(3000)
@given(periods=PERIODS)
@counted
def test_any_inputs_give_bounded_finite_actuators_and_their_flags(periods):
    a = ecu()
    for p in periods:
        check_period(a, p, run_period(a, p))


@examples(500)
@given(delta=st.one_of(st.lists(ANY_FLOAT, max_size=6), st.none(), st.text(max_size=3),
                       st.lists(st.one_of(st.none(), st.text(), ANY_FLOAT), max_size=5)),
       pedal=ANY_FLOAT, cut=st.one_of(ANY_FLOAT, st.none(), st.text(max_size=3)))
@counted
def test_a_malformed_corrective_command_is_refused_never_raises(delta, pedal, cut):
    """A corrective command that is not four values (wrong length, None, text): no corrective brake
    (``brake_delta_invalid``); four values of which some are not numbers: those count as 0
    (``brake_delta_<i>_nan``); a cut that is not a number counts as 0 (flagged); bounded actuators."""
    a = ecu()
    wheels = (80.0,) * 4
    act = a.step(Sensors(wheel_speeds=wheels), DriverInput(brake_pedal=pedal), EspCommand(brake_delta=delta,
                                                                                           engine_torque_cut=cut), 0.005)
    assert all(finite(t) and 0.0 <= t <= m for t, m in zip(act.brake_torque, a.max_torque)), act
    if not (isinstance(delta, list) and len(delta) == 4):
        assert "brake_delta_invalid" in act.flags, (delta, act.flags)
        # no corrective brake: the driver's (load-proportional) brake alone
        ref = ecu().step(Sensors(wheel_speeds=wheels), DriverInput(brake_pedal=pedal), EspCommand(), 0.005)
        assert act.brake_torque == ref.brake_torque, (act, ref)
    else:   # four values: each one that is not a number counts as 0, flagged
        for i, d in enumerate(delta):
            if not math.isfinite(as_float(d)):
                assert f"brake_delta_{i}_nan" in act.flags, (delta, act.flags)
    if not math.isfinite(as_float(cut)):
        assert "engine_torque_cut_nan" in act.flags, (cut, act.flags)
