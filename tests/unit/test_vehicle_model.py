"""Physics of the iesp_vehicle_sim plant core: the issue's "Done when" checks and a few more."""
import math
from pathlib import Path

import pytest

from iesp_common.wheels import FL, FR, RL, RR
from iesp_vehicle_sim.model import G, STATE_NAMES, Inputs, Vehicle
from iesp_vehicle_sim.params import ParameterError, load_vehicle_params
from iesp_vehicle_sim.tyre import lateral_load_factor

SALOON = Path(__file__).resolve().parents[2] / "src" / "iesp_vehicle_sim" / "config" / "saloon.yaml"
PERIOD = 0.005  # control period of the closed loop


@pytest.fixture(scope="module")
def params():
    return load_vehicle_params(SALOON)


def _speed_hold(veh, v_ref, state, kp=0.3, ki=0.2, ff=0.05):
    """Test-side PI cruise control on the throttle; ``state`` is a one-element list (integral)."""
    e = v_ref - veh.ground_truth().speed
    state[0] += e * PERIOD
    return min(max(ff + kp * e + ki * state[0], 0.0), 1.0)


def _single_track(veh):
    """Linear single-track model from the same parameters: axle cornering stiffnesses at the static
    loads and the understeer gradient K_us = m/l (lr/C_f - lf/C_r) (Gillespie eq. 6-15)."""
    P = veh.params
    cy = veh.tyre.curve_trasv

    def axle(fz):
        return 2.0 * fz * cy.stiffness * lateral_load_factor(fz, P.nominal_load, P.lateral_stiffness_load_sensitivity)

    cf, cr = axle(veh.static_loads[FL]), axle(veh.static_loads[RL])
    return P.mass / P.wheelbase * (P.lr / cf - P.lf / cr)


# ---------------------------------------------------------------- static
def test_static_loads_sum_and_split(params):
    veh = Vehicle(params)
    veh.step(Inputs(), 2.0)
    fz = veh.ground_truth().normal_force
    mg = params.mass * G
    assert sum(fz) == pytest.approx(mg, rel=5e-3)
    front = (fz[FL] + fz[FR]) / mg
    assert front == pytest.approx(params.lr / params.wheelbase, rel=5e-3)
    assert fz[FL] == pytest.approx(fz[FR], rel=5e-3) and fz[RL] == pytest.approx(fz[RR], rel=5e-3)
    # the car stays exactly at rest and the accelerometer reads +g up
    gt, s = veh.ground_truth(), veh.sensors()
    assert abs(gt.x) < 1e-9 and abs(gt.z) < 1e-9 and abs(gt.pitch) < 1e-9
    assert s.az == pytest.approx(G, rel=1e-9) and abs(s.ax) < 1e-9 and abs(s.ay) < 1e-9


# ---------------------------------------------------------------- steady cornering
@pytest.mark.parametrize("delta", [0.018, -0.018])
def test_steady_cornering_matches_single_track_and_load_transfer(params, delta):
    veh = Vehicle(params, road_mu=0.9)
    v_ref = 20.0
    veh.reset(speed=v_ref)
    cruise = [0.0]
    for _ in range(int(10.0 / PERIOD)):
        veh.step(Inputs(road_wheel_angle=delta, throttle=_speed_hold(veh, v_ref, cruise)), PERIOD)
    gt = veh.ground_truth()
    v, r, ay = gt.speed, gt.yaw_rate, gt.ay
    assert abs(ay) < 0.3 * G and abs(ay) > 0.2 * G
    assert math.copysign(1, r) == math.copysign(1, delta) == math.copysign(1, ay)  # ISO: left turn r > 0
    k_us = _single_track(veh)
    assert k_us > 0.0                                  # the car understeers
    radius = v / r
    delta_lin = params.wheelbase / radius + k_us * ay
    r_lin = v * delta / (params.wheelbase + k_us * v * v)
    assert delta == pytest.approx(delta_lin, rel=0.05)
    assert r == pytest.approx(r_lin, rel=0.05)
    # lateral load transfer, eq. (6)-(8); per-wheel transfer = (left - right)/2 per axle
    fz = gt.normal_force
    d_front = (fz[FL] - fz[FR]) / 2.0
    d_rear = (fz[RL] - fz[RR]) / 2.0
    c = 0.5 * (params.track_front + params.track_rear)
    d_roll = -params.mass / c * params.cg_height * ay     # eq. 6 (outer wheels gain load)
    kf, kr = params.roll_stiffness()
    d_rear_eq = d_roll / (1.0 + kf / kr)                 # eq. 7
    d_front_eq = d_roll - d_rear_eq                      # eq. 8
    assert d_front + d_rear == pytest.approx(d_roll, rel=0.05)
    assert d_rear == pytest.approx(d_rear_eq, rel=0.05)
    assert d_front == pytest.approx(d_front_eq, rel=0.05)
    # sensors: gyro and accelerometer agree with the truth up to the roll angle's gravity component
    s = veh.sensors()
    assert s.yaw_rate == pytest.approx(r, rel=1e-3)
    assert s.ay == pytest.approx(ay * math.cos(gt.roll) + G * math.sin(gt.roll), rel=1e-3, abs=1e-3)
    assert s.road_wheel_angle == delta


def _steady_corner(params, delta, v_ref, t_end=10.0, t_ramp=2.0):
    """Constant-speed steady cornering: steer ramped to ``delta`` over t_ramp, PI speed hold."""
    veh = Vehicle(params, road_mu=0.9, road="dry")
    veh.reset(speed=v_ref)
    cruise = [0.0]
    while veh.t < t_end - 1e-9:
        d = delta * min(1.0, veh.t / t_ramp)
        veh.step(Inputs(road_wheel_angle=d, throttle=_speed_hold(veh, v_ref, cruise, ff=0.1)), PERIOD)
    return veh.ground_truth()


def test_steady_lateral_limit_at_95kmh_is_front_axle_friction_limited(params):
    """Steady lateral limit at 26.4 m/s on mu 0.9 (constant speed, steer sweep to the top of the
    ay(delta) curve): 0.805 g at 7-8 deg road-wheel angle, right turn as in the paper.

    With F <= mu N per wheel the car cannot exceed mu g; the losses (RCVD ch. 7, Pacejka 2012) are:
    the FWD front axle carries lr/l = 60 % of the lateral force and all the drive force, about
    1.7 kN at the limit (aero 0.27 kN, rolling 0.18 kN, induced drag Fy sin(alpha) of 1.1 kN front
    and 0.3 kN rear); the open differential gives the inner front wheel, which lateral load transfer
    (h/t = 0.35, 63 % front roll stiffness) has unloaded to 1.7 kN, half of that drive force, so it
    spins (sigma 0.2) and the axle gets 94 % of mu Fz_front laterally instead of the friction-circle
    97.7 %; the load-sensitive alpha_p (6.8 deg inner, 14 deg outer) costs < 1 % on its own since the
    curves are flat at their peaks. So the front axle saturates (about 0.86 of 0.9 used) while the
    rear is at about 0.75 (limit understeer) and in all the tyres deliver about 91 % of mu m g.
    Switching each loss off moves the limit to: h = 0.05 m 0.888 g, AWD 0.833 g, no aero and rolling
    resistance 0.824 g, pKy2 -> inf 0.840 g. The paper's R = 100 m at 95 km/h (6.96 m/s^2) is
    then 88 % of the limit: "close to the tyre limit" with some margin.
    """
    v_ref = 26.4
    mu = 0.9
    runs = {deg: _steady_corner(params, math.radians(-deg), v_ref) for deg in (5.0, 6.0, 7.0, 8.0, 9.0)}
    ays = {deg: -gt.ay for deg, gt in runs.items()}
    top = max(ays, key=ays.get)
    gt, a_lim = runs[top], ays[top]
    assert abs(gt.speed - v_ref) < 0.2                       # speed actually held at the limit
    assert ays[9.0] < a_lim and ays[5.0] < a_lim             # the sweep brackets the top of the curve
    assert 0.87 * mu * G < a_lim < mu * G                    # measured 0.894 mu g
    fz, fx, fy = gt.normal_force, gt.long_force, gt.lat_force
    used = [math.hypot(fx[i], fy[i]) for i in range(4)]
    front = (used[FL] + used[FR]) / (mu * (fz[FL] + fz[FR]))
    rear = (used[RL] + used[RR]) / (mu * (fz[RL] + fz[RR]))
    assert front > 0.93 and rear < 0.9                       # front-limited (measured 0.96 / 0.83)
    assert sum(used) > 0.88 * mu * params.mass * G           # measured 0.91 of the per-wheel friction
    assert fx[FL] > 0.0 and fx[FR] > 0.0 and gt.slip_ratio[FR] > gt.slip_ratio[FL]   # inner front spins
    paper_ay = (95.0 / 3.6) ** 2 / 100.0
    assert paper_ay < 0.92 * a_lim                           # measured 0.88


# ---------------------------------------------------------------- braking
def _brake_from(veh, controller, v0=100.0 / 3.6, t_max=15.0):
    veh.reset(speed=v0)
    slips = []
    while veh.t < t_max:
        gt = veh.ground_truth()
        veh.step(Inputs(brake_torque=controller(gt)), 1e-3)
        if veh.t > 0.3:
            slips.append(gt.slip_ratio)
        if veh.u < 0.01:
            break
    return veh.X, slips


def test_braking_at_friction_peak(params):
    veh = Vehicle(params, road_mu=0.9)
    sig_p, mu_p, rw = veh.tyre.curve_long.x_peak, veh.tyre.curve_long.mu_peak, params.wheel_radius

    def at_peak(gt):   # test-side slip controller: peak torque from the load, P term on the slip error
        return tuple(max(0.0, mu_p * gt.normal_force[i] * rw + 2e4 * (gt.slip_ratio[i] + sig_p)) for i in range(4))

    dist, slips = _brake_from(veh, at_peak)
    v0 = 100.0 / 3.6
    expected = v0 * v0 / (2.0 * mu_p * G)
    assert dist == pytest.approx(expected, rel=0.10)
    held = [s for row in slips[:-300] for s in row]   # until the last 0.3 s (low speed)
    assert sum(held) / len(held) == pytest.approx(-sig_p, rel=0.1)


def test_braking_locked_wheels(params):
    veh = Vehicle(params, road_mu=0.9)
    dist, slips = _brake_from(veh, lambda gt: (5000.0,) * 4)
    assert all(s == -1.0 for row in slips[:-1000] for s in row)  # locked (until v < v_N)
    mu_s = veh.tyre.curve_long(1.0)
    v0 = 100.0 / 3.6
    assert mu_s == pytest.approx(0.9 * 0.76 / 1.17, rel=1e-6)
    assert dist == pytest.approx(v0 * v0 / (2.0 * mu_s * G), rel=0.10)


def test_brake_to_rest_without_chatter(params):
    veh = Vehicle(params, road_mu=0.9)
    veh.reset(speed=10.0)
    us, oms = [], []
    for _ in range(int(6.0 / PERIOD)):
        veh.step(Inputs(brake_torque=(800.0, 800.0, 400.0, 400.0)), PERIOD)
        us.append(veh.u)
        oms.append(tuple(veh.omega))
    stop = next(k for k, u in enumerate(us) if u < 1e-3)
    assert stop * PERIOD < 4.0
    assert min(us) > -1e-9                               # never rolls backwards
    assert all(om == (0.0, 0.0, 0.0, 0.0) for om in oms[stop:])   # wheels held, no sign flips
    assert abs(us[-1]) < 1e-9
    gt = veh.ground_truth()
    assert abs(gt.pitch_rate) < 1e-3                     # the pitch rebound has died out


# ---------------------------------------------------------------- coast-down
def test_coast_down_loses_energy_monotonically_and_stops(params):
    veh = Vehicle(params, road_mu=0.9)
    veh.reset(speed=8.0)
    energies, us = [veh.energy()], []
    while veh.t < 80.0:
        veh.step(Inputs(), PERIOD)
        energies.append(veh.energy())
        us.append(veh.u)
    e0 = energies[0]
    gains = [b - a for a, b in zip(energies, energies[1:])]
    assert max(gains) <= 1e-9 * e0                        # never gains (float rounding only)
    ke0 = 0.5 * params.mass * 8.0 ** 2 + 2.0 * params.wheel_inertia * (8.0 / params.wheel_radius) ** 2
    assert e0 - energies[-1] == pytest.approx(ke0, rel=1e-3)   # all kinetic energy dissipated, back to static
    stop = next(k for k, u in enumerate(us) if u < 1e-4)
    assert 40.0 < stop * PERIOD < 75.0                    # rolling resistance 0.012 -> about 68 s from 8 m/s
    assert all(0.0 <= u < 1e-4 for u in us[stop:])        # stays at rest, no oscillation
    assert veh.omega == [0.0, 0.0, 0.0, 0.0]


# ---------------------------------------------------------------- burst
def _bend_run(params, mu_burst, radius, t_burst=6.0, t_end=16.0, wheel=RR):
    """Paper Fig. 13 set-up without controller: a test-side driver finds the steady-state steer and
    throttle for the bend by feedback until the burst, then holds both."""
    v = 95.0 / 3.6
    veh = Vehicle(params, road_mu=0.9)
    veh.reset(speed=v)
    if mu_burst is not None:
        veh.start_burst(wheel, t_start=t_burst, deflation_duration=3.0, mu_long_burst=mu_burst,
                        mu_trasv_burst=mu_burst)
    r_ref = v / radius if radius else 0.0
    delta = math.atan(params.wheelbase / radius) if radius else 0.0
    cruise, thr = [0.0], 0.1
    rows = []
    while veh.t < t_end - 1e-9:
        gt = veh.ground_truth()
        if veh.t < t_burst - 1e-9:
            delta += 5.0 * (r_ref - gt.yaw_rate) * PERIOD
            thr = _speed_hold(veh, v, cruise, ff=0.1)
        rows.append((veh.t, gt))
        veh.step(Inputs(road_wheel_angle=delta, throttle=thr), PERIOD)
    rows.append((veh.t, veh.ground_truth()))
    return veh, rows, delta


def test_fig13_rear_right_burst_in_right_bend_spins(params):
    veh, rows, delta = _bend_run(params, 0.05, radius=-100.0)
    pre = [gt for t, gt in rows if 5.0 <= t < 6.0]
    assert delta < 0.0                                    # right bend: negative steer ...
    assert all(gt.yaw_rate < 0.0 for gt in pre)           # ... and negative yaw rate
    assert sum(gt.yaw_rate for gt in pre) / len(pre) == pytest.approx(-95.0 / 3.6 / 100.0, rel=0.03)
    assert all(abs(gt.beta) < math.radians(5.0) for gt in pre)
    spin = [t for t, gt in rows if abs(gt.beta) > 0.5 * math.pi]
    assert spin, "no spin"
    # the spin follows the burst within 6 s (3 s deflation, then the yaw diverges; 10.65 s here), not
    # merely before the run's end at 16 s
    assert 6.0 < spin[0] < 12.0, spin[0]
    assert rows[-1][1].inflation[RR] == 0.0 and rows[-1][1].inflation[FL] == 1.0


@pytest.mark.parametrize("mu_burst", [None, 0.8])
def test_fig13_bend_without_burst_or_with_a_grippy_flat_does_not_spin(params, mu_burst):
    _, rows, _ = _bend_run(params, mu_burst, radius=-100.0)
    assert all(abs(gt.beta) < math.radians(6.0) for _, gt in rows)


def test_straight_burst_deviation_grows_as_mu_burst_falls(params):
    """Lateral deviation at the end of the 3 s deflation, steering and throttle held (see README)."""
    dev = {}
    for mu in (0.8, 0.4, 0.2, 0.05):
        _, rows, _ = _bend_run(params, mu, radius=0.0, t_burst=2.0, t_end=5.0)
        dev[mu] = abs(rows[-1][1].y)
    assert dev[0.8] < dev[0.4] < dev[0.2] < dev[0.05]
    assert dev[0.05] > 1.2 * dev[0.8]


def test_deflation_schedule_radius_and_rolling_resistance(params):
    veh = Vehicle(params, road_mu=0.9)
    v = 20.0
    veh.reset(speed=v)
    veh.start_burst("RL", t_start=1.0, deflation_duration=2.0, mu_long_burst=0.8, mu_trasv_burst=0.8)
    cruise = [0.0]
    infl = {}
    while veh.t < 8.0 - 1e-9:
        veh.step(Inputs(throttle=_speed_hold(veh, v, cruise)), PERIOD)
        infl[round(veh.t, 3)] = veh.ground_truth().inflation[RL]
    assert infl[1.0] == 1.0 and infl[2.0] == pytest.approx(0.5) and infl[3.0] == 0.0
    gt = veh.ground_truth()
    # the flat rolls on a smaller radius: it spins faster than the sound rear wheel
    f_rr = params.rolling_resistance * params.deflated_rolling_resistance_factor
    v_slide = f_rr / 0.8 * params.deflated_sliding_velocity   # regularised Coulomb creep carrying the drag
    ratio = gt.wheel_speed[RL] / gt.wheel_speed[RR]
    r0 = params.wheel_radius
    assert ratio == pytest.approx((1.0 - v_slide / v) * r0 / (r0 - params.deflated_radius_drop), rel=0.005)
    # and drags: its longitudinal force is about -30 x 0.012 of its load
    assert gt.long_force[RL] == pytest.approx(-f_rr * gt.normal_force[RL], rel=0.1)
    # the corner drops: less load on the flat and on its diagonal, more on the other two
    assert gt.normal_force[RL] < gt.normal_force[RR] and gt.normal_force[FR] < gt.normal_force[FL]


# ---------------------------------------------------------------- powertrain, determinism, API
def test_full_throttle_is_power_limited_and_clutch_disengages(params):
    veh = Vehicle(params, road_mu=0.9)
    veh.reset(speed=60.0 / 3.6)
    veh.step(Inputs(throttle=1.0), 0.5)
    u0 = veh.u
    veh.step(Inputs(throttle=1.0), 0.5)
    gt = veh.ground_truth()
    assert gt.engine_torque == params.max_engine_torque
    power = sum(gt.drive_torque[i] * gt.wheel_speed[i] for i in range(4))
    assert power == pytest.approx(params.max_power * params.driveline_efficiency, rel=1e-6)
    assert gt.drive_torque[RL] == gt.drive_torque[RR] == 0.0          # FWD
    assert gt.drive_torque[FL] == gt.drive_torque[FR]                 # open differential
    # longitudinal balance (within 5 %): (m + sum J/r^2) a = P eta/(v (1 + sigma)) - aero drag - rolling
    # resistance; the driven tyres' slip sigma turns part of the power into slip losses
    v = 0.5 * (u0 + veh.u)
    sigma = gt.slip_ratio[FL]
    assert 0.0 < sigma < veh.tyre.curve_long.x_peak
    drag = 0.5 * params.air_density * params.drag_area * v * v
    m_eff = params.mass + 4.0 * params.wheel_inertia / params.wheel_radius ** 2
    a_expected = (power / (v * (1.0 + sigma)) - drag - params.rolling_resistance * params.mass * G) / m_eff
    assert (veh.u - u0) / 0.5 == pytest.approx(a_expected, rel=0.05)
    veh.reset(speed=0.0)
    veh.step(Inputs(throttle=1.0, clutch=1.0), 1.0)
    assert abs(veh.u) < 1e-9 and veh.ground_truth().engine_torque == 0.0


def test_deterministic(params):
    def run():
        veh = Vehicle(params, road_mu=0.9)
        veh.reset(speed=25.0)
        veh.start_burst(FL, t_start=0.5, mu_long_burst=0.3, mu_trasv_burst=0.2)
        for k in range(400):
            veh.step(Inputs(road_wheel_angle=0.02 * math.sin(k * 0.01), throttle=0.2,
                            brake_torque=(100.0 * (k % 7), 0.0, 50.0, 0.0)), PERIOD)
        return veh.state

    a, b = run(), run()
    assert a == b and len(a) == len(STATE_NAMES)


def test_step_validates_inputs(params):
    veh = Vehicle(params)
    with pytest.raises(ValueError, match="whole number"):
        veh.step(Inputs(), 0.0055)
    with pytest.raises(ValueError, match="finite"):
        veh.step(Inputs(throttle=float("nan")), PERIOD)
    with pytest.raises(ValueError, match="road"):
        Vehicle(params, road="gravel")
    veh.step(Inputs(), PERIOD)
    assert veh.t == pytest.approx(PERIOD, abs=1e-15)


def test_low_road_conditions_give_lower_grip(params):
    """Braking with locked wheels on each road's own curves: deceleration follows the sliding mu."""
    decel = {}
    for road in ("dry", "wet", "snow", "ice"):
        veh = Vehicle(params, road_mu=None, road=road)
        veh.reset(speed=15.0)
        veh.step(Inputs(brake_torque=(3000.0,) * 4), 0.5)
        u0 = veh.u
        veh.step(Inputs(brake_torque=(3000.0,) * 4), 0.5)
        decel[road] = (u0 - veh.u) / 0.5
        v = 0.5 * (u0 + veh.u)
        drag = 0.5 * params.air_density * params.drag_area * v * v / params.mass
        assert decel[road] == pytest.approx(params.roads[road].mu_slide_long * G + drag, rel=0.05)
    assert decel["dry"] > decel["wet"] > decel["snow"] > decel["ice"]


def test_step_size_converges_and_too_large_a_step_is_refused(params):
    dists = []
    for dt in (1e-3, 5e-4):
        veh = Vehicle(params, road_mu=0.9, dt=dt)
        veh.reset(speed=20.0)
        while veh.u > 0.01:
            veh.step(Inputs(road_wheel_angle=0.01, brake_torque=(900.0, 900.0, 300.0, 300.0)), 0.005)
        dists.append(math.hypot(veh.X, veh.Y))
    assert dists[0] == pytest.approx(dists[1], rel=2e-3)
    with pytest.raises(ParameterError, match="tyre.low_speed_velocity"):
        Vehicle(params, dt=5e-3)
