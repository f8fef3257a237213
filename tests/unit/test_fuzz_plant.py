"""Fuzzing the plant core's step with extreme actuator commands (issue 21 item 8), as far as its
contract goes (``Vehicle.step``: non-finite inputs raise ValueError and leave the state unchanged;
the node refuses them before, and any out-of-range command, see the package README's "Error
detection and handling"). Sequences of 5 ms periods of arbitrary floats (NaN, +-inf, huge,
subnormal) in the road-wheel angle, throttle, clutch and the four brake torques, mixed with plausible
driving, from a random speed. Properties: a non-finite command raises ValueError naming the inputs,
the state unchanged; any finite command (the model saturates throttle and clutch to [0, 1] and the
brake request to [0, its actuator's maximum]; a road-wheel angle enters only by its cosine and sine,
so even one beyond the steering lock, which the node refuses, ``limits.MAX_ROAD_WHEEL_ANGLE``, is
included) keeps the state, sensors and ground truth finite and the actual brake torques within
[0, max]."""
import math
from pathlib import Path

import pytest
from hypothesis import given, strategies as st

from fuzz_support import ANY_FLOAT, counted, examples, finite
from iesp_common import limits
from iesp_vehicle_sim.model import Inputs, Vehicle
from iesp_vehicle_sim.params import load_vehicle_params

SALOON = Path(__file__).resolve().parents[2] / "src" / "iesp_vehicle_sim" / "config" / "saloon.yaml"
_veh = []


def vehicle(speed):
    if not _veh:
        _veh.append(Vehicle(load_vehicle_params(SALOON), road_mu=0.9, dt=0.001))
    v = _veh[0]
    v.reset(speed=speed)
    return v


def command(bad):
    def f(lo, hi):
        return ANY_FLOAT if bad else st.floats(lo, hi)
    steer = ANY_FLOAT if bad else st.floats(-limits.MAX_ROAD_WHEEL_ANGLE, limits.MAX_ROAD_WHEEL_ANGLE)
    return st.builds(Inputs, road_wheel_angle=steer, throttle=f(0.0, 1.0), clutch=f(0.0, 1.0),
                     brake_torque=st.tuples(f(0.0, 3000.0), f(0.0, 3000.0), f(0.0, 1500.0), f(0.0, 1500.0)))


COMMANDS = st.lists(st.one_of(command(True), command(False)), min_size=1, max_size=20)


@examples(1500)
@given(commands=COMMANDS, speed=st.floats(0.0, 60.0))
@counted
def test_extreme_commands_are_refused_or_keep_the_state_finite(commands, speed):
    veh = vehicle(speed)
    P = veh.params
    tb_max = (P.brake_max_torque_front,) * 2 + (P.brake_max_torque_rear,) * 2
    for u in commands:
        before = veh.state
        vals = (u.road_wheel_angle, u.throttle, u.clutch, *u.brake_torque)
        if not all(math.isfinite(v) for v in vals):
            with pytest.raises(ValueError, match="inputs must be finite"):
                veh.step(u, 0.005)
            assert veh.state == before
            continue
        veh.step(u, 0.005)
        assert all(finite(s) for s in veh.state), (u, veh.state)
        assert all(0.0 <= t <= m for t, m in zip(veh.tb, tb_max)), veh.tb
        s = veh.sensors()
        assert all(finite(v) for v in (s.yaw_rate, s.ax, s.ay, s.az, *s.wheel_speeds, s.road_wheel_angle)), s
        gt = veh.ground_truth()
        assert all(finite(v) for v in (gt.x, gt.y, gt.yaw, gt.speed, gt.beta, *gt.normal_force, *gt.long_force,
                                       *gt.lat_force, gt.engine_torque)), gt
