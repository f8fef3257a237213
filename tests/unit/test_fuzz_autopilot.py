"""Fuzzing the autopilot core (issue 21 item 8): sequences of views with arbitrary floats (NaN,
+-inf, huge, subnormal) in every field the driver sees over the wire (position, yaw, yaw rate,
speed: ``/vehicle/ground_truth``), mixed with plausible driving on the headline scenario's path. The
sample time and period are the node's (k T, T: from the stamp and the validated control period).
Properties: ``Autopilot.step`` never raises; the command is finite, the road-wheel angle within
``steering.max_angle``, throttle and brake pedal in [0, 1] (the pedal plan's), the clutch 0 or 1; a
non-finite input makes the fuzzy pilot answer its safe value with its nan flag (README, "Assumptions
/ known limits")."""
import math
from pathlib import Path

from hypothesis import given, strategies as st

from fuzz_support import ANY_FLOAT, counted, examples, finite
from iesp_autopilot.pilot import Autopilot, View
from iesp_scenario.scenario import load_scenario

SCENARIO = load_scenario(Path(__file__).resolve().parents[2] / "scenarios" / "paper_bend100_rr_burst_iesp.yaml")
T = SCENARIO.control_period
_pilot = []


def pilot():
    if not _pilot:
        _pilot.append(Autopilot(SCENARIO.trajectory(), pedals=SCENARIO.pedals))
    _pilot[0].reset()
    return _pilot[0]


def view(bad):
    def f(lo, hi):
        return ANY_FLOAT if bad else st.floats(lo, hi)
    return st.tuples(f(-50.0, 700.0), f(-300.0, 50.0), f(-3.2, 3.2), f(-1.0, 1.0), f(0.0, 40.0))


VIEWS = st.lists(st.one_of(view(True), view(False)), min_size=1, max_size=60)


@examples(1500)
@given(views=VIEWS, k0=st.integers(0, 4000))
@counted
def test_any_view_gives_a_finite_command_within_the_limits(views, k0):
    p = pilot()
    for j, (x, y, yaw, yaw_rate, speed) in enumerate(views):
        d = p.step(View((k0 + j) * T, x, y, yaw, yaw_rate, speed), T)
        out = (d.road_wheel_angle, d.throttle, d.brake_pedal, d.clutch)
        assert all(finite(v) for v in out), (out, p.diagnostics)
        assert abs(d.road_wheel_angle) <= p.max_angle, d
        assert 0.0 <= d.throttle <= 1.0 and 0.0 <= d.brake_pedal <= 1.0 and d.clutch in (0.0, 1.0), d
        assert math.isfinite(p.delta) and math.isfinite(p.trim), p.diagnostics
