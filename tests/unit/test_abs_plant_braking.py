"""ABS in the loop with the plant core (no DDS): straight-line braking from 100 km/h.

Lockstep as the node graph runs it, every T = 5 ms: plant sensors(t_k) -> driver -> ESP
command -> Abs.step -> plant.step(T). The ABS sees the sensors only; ground truth judges it.

Roads. mu 0.9: the dry curve scaled to 0.9 (the paper's tests). mu 0.3: the *wet* curve shape
scaled to a 0.3 peak (``road="wet", road_mu=0.3``): peak slip 0.131, sliding 0.64 of the peak.
Of Burckhardt's measured surfaces the nearest to a 0.3 peak is wet cobblestone (peak about
0.34 at 14 % slip, sliding about 0.82 of it), so the wet shape has the right peak slip and a
harsher drop past it; the dry shape scaled to 0.3 would put the peak at a dry-asphalt 17 % slip,
the snow shape (peak at 6 % slip) belongs to a 0.19 road. mu_peak is the undamaged tyre's peak.

Lock bound. ABS literature puts the optimum slip at 10-20 % and the ABS control range at
roughly 8-35 % (Bosch Automotive Handbook, "ABS control range"); beyond 30 % the force falls
and the side force is mostly gone. So: |slip| < 0.30 on every wheel, judged after the first
ABS cycle (the first 0.25 s: the brakes rise in 50-80 ms and the first release overshoots) and
above 3 m/s (the ABS lets the request through below v_min = 2 m/s, as production ABS does at
walking pace: a wheel may stop in the last metre).
"""
import math
from pathlib import Path

import pytest

from iesp_common.constants import G
from iesp_common.signals import DriverInput, EspCommand, Sensors
from iesp_common.wheels import FL
from iesp_abs.abs import Abs, load_config
from iesp_vehicle_sim.model import Inputs, Vehicle
from iesp_vehicle_sim.params import load_vehicle_params

T = 0.005                       # s, control period
V0 = 100.0 / 3.6                # m/s
SLIP_BOUND = 0.30
FIRST_CYCLE = 0.25              # s
V_JUDGED = 3.0                  # m/s
DIST_TOL = 0.15                 # stop within 15 % of v^2 / (2 mu_peak g)
ROADS = {"mu0.9": (0.9, "dry"), "mu0.3": (0.3, "wet")}
PARAMS = load_vehicle_params(Path(__file__).resolve().parents[2] / "src" / "iesp_vehicle_sim" / "config" / "saloon.yaml")
CFG = load_config()


def ecu_sensors(s):
    return Sensors(yaw_rate=s.yaw_rate, ax=s.ax, ay=s.ay, wheel_speeds=s.wheel_speeds,
                   road_wheel_angle=s.road_wheel_angle)


def open_loop_torques(pedal, delta=(0.0, 0.0, 0.0, 0.0)):
    """No ABS: the pedal torque shared by the static loads (a plain proportioning valve)."""
    fz = [1.0, 1.0, 0.667, 0.667]   # about the saloon's static front/rear ratio 1.5
    t = [pedal * CFG["brakes"]["pedal_torque"] * f / sum(fz) for f in fz]
    return tuple(max(0.0, a + b) for a, b in zip(t, delta))


def brake_run(road_mu, road, pedal=1.0, delta=(0.0, 0.0, 0.0, 0.0), with_abs=True, t_max=20.0):
    """Brake to rest (or t_max); returns dict of distance, time, ground-truth and ABS traces."""
    veh = Vehicle(PARAMS, road_mu=road_mu, road=road)
    veh.reset(speed=V0)
    ecu = Abs(CFG)
    trace = []
    t = 0.0
    while veh.ground_truth().speed > 0.05 and t < t_max:
        gt = veh.ground_truth()
        if with_abs:
            act = ecu.step(ecu_sensors(veh.sensors()), DriverInput(brake_pedal=pedal),
                           EspCommand(brake_delta=delta), T)
            torque, factor, req = act.brake_torque, ecu.diagnostics.factor, ecu.diagnostics.requested
        else:
            torque = open_loop_torques(pedal, delta)
            factor, req = (1.0,) * 4, torque
        trace.append((t, gt.speed, gt.slip_ratio, factor, req, torque))
        veh.step(Inputs(0.0, 0.0, 0.0, tuple(torque)), T)
        t += T
    return {"distance": veh.ground_truth().x, "time": t, "trace": trace,
            "reference": V0 ** 2 / (2.0 * road_mu * G)}


def max_slip_after_first_cycle(run, wheels=range(4)):
    return max(abs(slip[i]) for t, v, slip, *_ in run["trace"]
               if t > FIRST_CYCLE and v > V_JUDGED for i in wheels)


def release_cycles(run, wheel, drop=0.1):
    """Pressure-release events of one wheel: the apply factor falls by > drop from a local high."""
    n, high, low, releasing = 0, 1.0, 1.0, False
    for _, _v, _, factor, *_ in run["trace"]:
        k = factor[wheel]
        if not releasing:
            high = max(high, k)
            if k < high - drop:
                n, releasing, low = n + 1, True, k
        else:
            low = min(low, k)
            if k > low + drop:
                releasing, high = False, k
    return n


@pytest.fixture(scope="module", params=sorted(ROADS))
def full_pedal(request):
    mu, road = ROADS[request.param]
    return request.param, brake_run(mu, road)


def test_full_pedal_no_lock(full_pedal):
    name, run = full_pedal
    assert max_slip_after_first_cycle(run) < SLIP_BOUND, name


def test_full_pedal_stops_within_15_percent(full_pedal):
    name, run = full_pedal
    ratio = run["distance"] / run["reference"]
    assert 1.0 - DIST_TOL < ratio < 1.0 + DIST_TOL, (name, run["distance"], run["reference"])


def test_abs_cycles_at_production_rates(full_pedal):
    """ABS pressure modulation: about 2-15 cycles per second (anchors.md)."""
    name, run = full_pedal
    rate = release_cycles(run, FL) / run["time"]
    assert 2.0 <= rate <= 15.0, (name, rate)


@pytest.mark.parametrize("name", sorted(ROADS))
def test_without_abs_wheels_lock(name):
    mu, road = ROADS[name]
    run = brake_run(mu, road, with_abs=False, t_max=4.0)
    assert max_slip_after_first_cycle(run) > 0.9


@pytest.mark.parametrize("pedal", [0.15, 0.3])
def test_light_pedal_is_not_modulated(pedal):
    """0.15 / 0.3 pedal (about 0.2 / 0.4 g) on mu 0.9: no release, torque as requested."""
    run = brake_run(0.9, "dry", pedal=pedal, t_max=3.0)
    assert min(min(f) for *_, f, _, _ in run["trace"]) == 1.0
    for *_, req, torque in run["trace"]:
        assert torque == pytest.approx(req)
    assert max_slip_after_first_cycle(run) < 0.05


def test_esp_corrective_brake_applied_and_lock_prevented():
    """+800 N m on FL: applied on its own (light pedal) and held out of lock under full pedal."""
    delta = (800.0, 0.0, 0.0, 0.0)
    light = brake_run(0.9, "dry", pedal=0.1, delta=delta, t_max=1.0)
    _, _, _, _, req, torque = light["trace"][-1]
    assert torque[FL] == pytest.approx(req[FL]) and torque[FL] - torque[1] > 700.0
    low_mu = brake_run(0.3, "wet", pedal=0.1, delta=delta)      # 800 N m alone locks FL on mu 0.3
    assert max_slip_after_first_cycle(low_mu, [FL]) < SLIP_BOUND
    assert release_cycles(low_mu, FL) > 0
    full = brake_run(0.9, "dry", pedal=1.0, delta=delta)
    assert max_slip_after_first_cycle(full) < SLIP_BOUND
    assert math.isfinite(full["distance"])
