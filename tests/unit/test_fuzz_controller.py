"""Fuzzing the stability controllers (the shared pipeline with the IESP, linear ESC and no-control
laws, issue 21 item 8): sequences of control periods with arbitrary floats (NaN, +-inf, huge,
subnormal) in every input, mixed with plausible driving. Properties, from the package README's
"Error detection and handling" and its controller contract: ``step`` never raises; the command is
finite, ``|delta_m_yaw| <= control.delta_m_yaw_max``, the torque cut in [0, 100] and every corrective
brake torque within what the dispenser makes of the largest yaw moment; a non-finite yaw rate or
a_y gives the zero command with ``<field>_nan`` and ``command_zeroed``; the other non-finite inputs
are named by their flags."""
import math

import pytest
from hypothesis import given, strategies as st

from fuzz_support import ANY_FLOAT, counted, examples, finite
from iesp_common.signals import DriverInput, EspCommand, Sensors
from iesp_controller.iesp import Iesp
from iesp_controller.linear_esc import LinearEsc
from iesp_controller.pipeline import NoControl

CONTROLLERS = {"iesp": Iesp, "linear": LinearEsc, "none": NoControl}
_built = {}


def controller(name):
    """One controller per law for the whole module (built once: the calibration files are read once),
    reset before each case."""
    if name not in _built:
        _built[name] = CONTROLLERS[name]()
    c = _built[name]
    c.reset()
    return c


#: the inputs of one period: arbitrary floats, or a plausible car (25 m/s give or take) so that the
#: estimators, the reference and the control laws run their normal branches between the bad periods
def period(bad):
    def f(lo, hi):
        return ANY_FLOAT if bad else st.floats(lo, hi)
    return st.fixed_dictionaries({
        "yaw_rate": f(-1.0, 1.0), "ax": f(-10.0, 5.0), "ay": f(-10.0, 10.0),
        "wheels": st.lists(f(0.0, 120.0), min_size=4, max_size=4),
        "steer_meas": f(-0.1, 0.1), "steer_cmd": f(-0.1, 0.1),
        "throttle": f(0.0, 1.0), "brake_pedal": f(0.0, 1.0), "clutch": f(0.0, 1.0),
        "dt": ANY_FLOAT if bad else st.just(0.005)})


PERIODS = st.lists(st.one_of(period(True), period(False)), min_size=1, max_size=8)


def run_period(c, p):
    s = Sensors(yaw_rate=p["yaw_rate"], ax=p["ax"], ay=p["ay"], wheel_speeds=tuple(p["wheels"]),
                road_wheel_angle=p["steer_meas"])
    d = DriverInput(road_wheel_angle=p["steer_cmd"], throttle=p["throttle"], brake_pedal=p["brake_pedal"],
                    clutch=p["clutch"])
    return c.step(s, d, p["dt"])


def check_period(c, p, cmd, diag):
    """The contract of one period's output for its inputs ``p``."""
    flags = diag.flags
    assert isinstance(cmd, EspCommand) and isinstance(flags, tuple)
    out = (*cmd.brake_delta, cmd.engine_torque_cut, cmd.delta_m_yaw)
    assert all(finite(v) for v in out), (out, flags)
    assert abs(cmd.delta_m_yaw) <= c.dm_max, (cmd, flags)
    assert 0.0 <= cmd.engine_torque_cut <= 100.0, (cmd, flags)
    # the dispenser's most on one wheel: 2 r_w |M_F| / c_F with |M_F| <= |dM| (rear: r_w |M_R| / c_R)
    most = 2.0 * c.wheel_radius * c.dm_max / min(c.track_front, c.track_rear) * (1.0 + 1e-12)
    assert all(abs(b) <= most for b in cmd.brake_delta), (cmd, flags)
    assert diag.delta_m_yaw == cmd.delta_m_yaw and diag.engine_torque_cut == cmd.engine_torque_cut
    for name, flag in (("yaw_rate", "yaw_rate_nan"), ("ay", "ay_nan")):
        if not math.isfinite(p[name]):
            assert flag in flags and "command_zeroed" in flags, (p, flags)
    if "command_zeroed" in flags:
        assert cmd == EspCommand(), (cmd, flags)
    for name, flag in (("ax", "ax_nan"), ("steer_meas", "road_wheel_angle_meas_nan"),
                       ("steer_cmd", "road_wheel_angle_cmd_nan"), ("dt", "dt_nan")):
        if not math.isfinite(p[name]):
            assert flag in flags, (name, p, flags)
    if math.isfinite(p["dt"]) and p["dt"] <= 0.0:
        assert "dt_nonpositive" in flags, (p, flags)
    if "command_zeroed" not in flags:
        for i, w in enumerate(p["wheels"]):
            if not math.isfinite(w):
                assert f"wheel_speed_{i}_nan" in flags or f"tyre_fault_{i}" in flags, (i, p, flags)


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
@examples(1500)
@given(periods=PERIODS)
@counted
def test_any_inputs_give_a_bounded_finite_command_and_their_flags(name, periods):
    c = controller(name)
    for p in periods:
        cmd, diag = run_period(c, p)
        check_period(c, p, cmd, diag)


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
@examples(300)
@given(yaw=ANY_FLOAT, ay=ANY_FLOAT, ax=ANY_FLOAT, wheels=st.one_of(
    st.lists(ANY_FLOAT, max_size=6), st.none(), st.text(max_size=3), st.lists(st.one_of(st.none(), st.text()), max_size=4)))
@counted
def test_malformed_wheel_speeds_are_flagged_never_raise(name, yaw, ay, ax, wheels):
    """Wheel speeds that are not four numbers (wrong length, None, text): the flag
    ``wheel_speeds_invalid``, a bounded command."""
    c = controller(name)
    p = {"yaw_rate": yaw, "ax": ax, "ay": ay, "wheels": (0.0,) * 4, "steer_meas": 0.0, "steer_cmd": 0.0,
         "throttle": 0.0, "brake_pedal": 0.0, "clutch": 0.0, "dt": 0.005}
    cmd, diag = c.step(Sensors(yaw_rate=yaw, ax=ax, ay=ay, wheel_speeds=wheels), DriverInput(), 0.005)
    check_period(c, p, cmd, diag)
    four_numbers = isinstance(wheels, list) and len(wheels) == 4 and all(isinstance(w, float) for w in wheels)
    if not four_numbers:
        assert "wheel_speeds_invalid" in diag.flags, (wheels, diag.flags)
