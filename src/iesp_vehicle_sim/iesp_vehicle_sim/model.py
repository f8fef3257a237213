"""Car plant: rigid 6-DOF body on four massless wheels (spin + vertical travel), 14 DOF.

Paper section 2, completed with standard vehicle dynamics where the paper is silent. See the
package README (sections Model, Parameters, Assumptions and known limits, References) for the
equations, parameters, assumptions and references. Scalar ``math`` code on
Python floats (deterministic: same inputs -> bit-identical states). No ROS.

Frames (ISO 8855 / REP-103): world x/y (ENU-like), z up; body x forward, y left, z up; yaw psi
positive counter-clockwise, roll phi positive right side down, pitch theta positive nose down.
Planar velocities (u, v) and yaw rate r are expressed in the yaw frame (heading-aligned,
horizontal); roll and pitch are small angles of the body about its GC.
"""
import math
from dataclasses import dataclass
from typing import NamedTuple

from iesp_common import limits
from iesp_common.constants import G
from iesp_common.events import TIME, EventSpec
from iesp_common.wheels import N_WHEELS, WHEEL_NAMES

from .events import Environment, make_event
from .params import ROAD_CONDITIONS, ParameterError
from .tyre import DEFAULT_TYRE_MODEL, deflated_mu, make_tyre, slips

MAX_BURST_MU = limits.BURST_MU.hi  # upper bound of the burst tyre's mu_long / mu_trasv (regularisation check)

STATE_NAMES = (
    ("x", "y", "psi", "u", "v", "r", "z", "w", "phi", "p", "theta", "q")
    + tuple(f"omega_{n}" for n in WHEEL_NAMES)
    + tuple(f"zw_{n}" for n in WHEEL_NAMES)
    + tuple(f"brake_{n}" for n in WHEEL_NAMES)
)


@dataclass
class Inputs:
    """Plant inputs held over one ``step``: the driver's and the ECUs' commands."""
    road_wheel_angle: float = 0.0      # rad, both front wheels, + = left
    throttle: float = 0.0              # [0, 1], already reduced by any ESP torque cut
    clutch: float = 0.0                # 0 = pedal released (engaged), 1 = pressed (disengaged)
    brake_torque: tuple = (0.0, 0.0, 0.0, 0.0)  # N m requested per wheel (FL, FR, RL, RR)


@dataclass(frozen=True)
class Sensors:
    """What the ESP sensor cluster measures (ideal, noise-free; the node adds noise and bias)."""
    t: float
    yaw_rate: float          # rad/s, body z component of the angular velocity
    roll_rate: float         # rad/s, body x
    pitch_rate: float        # rad/s, body y
    ax: float                # m/s^2, specific force along body x (accelerometer: includes gravity on a pitched body)
    ay: float                # m/s^2, specific force along body y (includes g sin(roll))
    az: float                # m/s^2, specific force along body z (about +g at rest)
    wheel_speeds: tuple      # rad/s, (FL, FR, RL, RR)
    road_wheel_angle: float  # rad


@dataclass(frozen=True)
class GroundTruth:
    t: float
    x: float
    y: float
    z: float                 # GC height change from static (m)
    roll: float
    pitch: float
    yaw: float
    vx: float                # m/s, yaw frame (heading-aligned, horizontal)
    vy: float
    vz: float
    yaw_rate: float
    roll_rate: float
    pitch_rate: float
    beta: float              # atan2(vy, vx), rad
    speed: float             # horizontal speed, m/s
    ax: float                # m/s^2, GC acceleration in the yaw frame (dv/dt - v r, ...), no gravity
    ay: float
    road_wheel_angle: float  # rad, applied to both front wheels
    slip_ratio: tuple        # per wheel, regularised sigma in [-1, 1]
    slip_angle: tuple        # per wheel, rad (ISO: + for a contact sliding to the left)
    normal_force: tuple      # per wheel, N
    long_force: tuple        # per wheel, N, in the wheel frame
    lat_force: tuple         # per wheel, N, in the wheel frame
    inflation: tuple         # per wheel, 1 inflated ... 0 fully deflated
    wheel_speed: tuple       # per wheel, rad/s
    brake_torque: tuple      # per wheel, N m, actual (after the hydraulic lag)
    drive_torque: tuple      # per wheel, N m, from the differential
    engine_torque: float     # N m at the crank
    suspension_travel: tuple  # per wheel, m from static equilibrium, + = compression


class Motion(NamedTuple):
    """The planar-motion fields of ``GroundTruth`` (same names and values), without the rest."""
    t: float
    x: float
    y: float
    yaw: float
    yaw_rate: float
    speed: float             # horizontal speed, m/s
    beta: float              # atan2(vy, vx), rad


class _Forces(NamedTuple):
    """Everything ``Vehicle._forces`` computes at one instant (yaw-frame body forces, per-wheel lists)."""
    fx: float            # N, tyre forces + aero drag, yaw frame
    fy: float
    fz: float            # N, sum of the vertical tyre loads
    mx: float            # N m, about the GC
    my: float
    mz: float
    zw_rate: list        # m/s, wheel vertical travel rates
    normal_force: list
    long_force: list     # N, wheel frame
    lat_force: list
    slip_ratio: list
    slip_angle: list
    drive_torque: list
    road_wheel_angle: float


class Vehicle:
    """The plant. ``step(inputs, duration)`` integrates fixed substeps of ``dt``.

    road: one of ``params.ROAD_CONDITIONS``; road_mu: if given, both peaks of the undamaged
    tyre's curves are scaled to it (the paper uses 0.9), else the road's own peaks are used.
    tyre_model: the inflated tyre, a name of ``tyre.TYRE_MODELS`` (default ``paper``), built once
    as ``self.tyre`` (``tyre.InflatedTyre``); the burst's deflated tyre is the same for all.
    """

    def __init__(self, params, road_mu=0.9, road="dry", dt=1e-3, tyre_model=DEFAULT_TYRE_MODEL):
        if road not in ROAD_CONDITIONS:
            raise ValueError(f"road must be one of {', '.join(ROAD_CONDITIONS)}, got {road!r}")
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and 0.0 < dt <= 0.01):
            raise ValueError(f"dt must be in (0, 0.01] s, got {dt!r}")
        if road_mu is not None and not (math.isfinite(road_mu) and road_mu > 0.0):
            raise ValueError(f"road_mu must be > 0, got {road_mu!r}")
        P = self.params = params
        self.dt = float(dt)
        self.road = road
        self.tyre = make_tyre(tyre_model, P, road, road_mu)   # ValueError naming the known models
        self.tyre_model = tyre_model
        self.road_mu = self.tyre.road_mu
        self._check_regularisation("tyre.low_speed_velocity", P.low_speed_velocity, self.tyre.max_slope)
        self._v_defl = P.deflated_sliding_velocity
        self._check_regularisation("tyre.deflated_sliding_velocity", self._v_defl, MAX_BURST_MU)
        self._x = (P.lf, P.lf, -P.lr, -P.lr)
        self._y = (0.5 * P.track_front, -0.5 * P.track_front, 0.5 * P.track_rear, -0.5 * P.track_rear)
        l = P.lf + P.lr
        ff = P.mass * G * P.lr / (2.0 * l)
        fr = P.mass * G * P.lf / (2.0 * l)
        self.static_loads = (ff, ff, fr, fr)
        self._ks = (P.spring_front, P.spring_front, P.spring_rear, P.spring_rear)
        self._cs = (P.damper_front, P.damper_front, P.damper_rear, P.damper_rear)
        self._karb = (P.antiroll_front, P.antiroll_front, P.antiroll_rear, P.antiroll_rear)
        self._tb_max = (P.brake_max_torque_front,) * 2 + (P.brake_max_torque_rear,) * 2
        self._tb_rate = (P.brake_max_rate_front,) * 2 + (P.brake_max_rate_rear,) * 2
        if P.driven_axle == "FWD":
            self._drive_share = (0.5, 0.5, 0.0, 0.0)
        elif P.driven_axle == "RWD":
            self._drive_share = (0.0, 0.0, 0.5, 0.5)
        else:
            f = P.awd_front_share
            self._drive_share = (0.5 * f, 0.5 * f, 0.5 * (1.0 - f), 0.5 * (1.0 - f))
        # products of (frozen) parameters that _forces would otherwise recompute every call
        self._zw_free = tuple(f / P.tyre_vertical_stiffness for f in self.static_loads)  # m, inflated tyre lifts off above
        self._t_avail_max = P.max_overall_ratio * P.max_engine_torque   # N m at the wheels, below the power limit
        self._rr_burst_gain = P.deflated_rolling_resistance_factor - 1.0
        self._drag_gain = 0.5 * P.air_density * P.drag_area             # drag = this * |v| * v
        self.reset()

    def _check_regularisation(self, field_name, v_reg, k_max):
        """Stability of the explicit body step against a viscous low-speed tyre force of gradient
        k_max*N/v_reg per unit load: needs dt*k_max*g/v_reg <= 0.5 (burst mu is at most MAX_BURST_MU)."""
        ratio = self.dt * k_max * G / v_reg
        if ratio > 0.5:
            raise ParameterError(
                f"{self.params.source}: field '{field_name}' = {v_reg} m/s is too low for dt = {self.dt} s "
                f"(dt*K*g/v = {ratio:.2f} > 0.5; need >= {2.0 * self.dt * k_max * G:.3f} m/s)")

    # ------------------------------------------------------------------ state
    def reset(self, x=0.0, y=0.0, psi=0.0, speed=0.0):
        """Straight-line steady state: body level at static equilibrium, wheels rolling at ``speed``."""
        self.t = 0.0
        self._k = 0  # substep counter: t = k dt exactly
        self.X, self.Y, self.psi = float(x), float(y), float(psi)
        self.u, self.v, self.r = float(speed), 0.0, 0.0
        self.z = self.w = self.phi = self.p = self.theta = self.q = 0.0
        r0 = self.params.wheel_radius
        self.omega = [float(speed) / r0] * N_WHEELS
        self.zw = [0.0] * N_WHEELS
        self.tb = [0.0] * N_WHEELS
        self.distance = 0.0               # m travelled by the GC (the events' position trigger)
        self.events = []                  # events.Event handlers, in the order added
        self.env = Environment()          # what they impose now
        self.inflation = self.env.inflation
        self._delta = 0.0
        self._engine_torque = 0.0
        self._evaluate(Inputs())

    @property
    def state(self):
        """Copy of the state vector, ordered as ``STATE_NAMES`` (tuple of floats)."""
        return (self.X, self.Y, self.psi, self.u, self.v, self.r, self.z, self.w, self.phi, self.p,
                self.theta, self.q, *self.omega, *self.zw, *self.tb)

    def add_event(self, spec: EventSpec):
        """Add a scenario event (``iesp_common.events.EventSpec``: a burst, a friction patch, a side
        wind, ... see ``events.EVENT_TYPES``); it acts from its trigger on. ``events.EventError``
        (a ValueError) naming the type, field and value if it cannot be applied."""
        self.events.append(make_event(spec, self))
        self._evaluate_events()

    def start_burst(self, wheel, t_start=None, deflation_duration=None, mu_long_burst=0.05, mu_trasv_burst=0.05):
        """Schedule a tyre burst (``add_event`` of a ``burst``): inflation falls linearly from 1 at
        ``t_start`` (default: now) to 0 after ``deflation_duration`` (default: the parameter
        file's, 3 s in the paper)."""
        flags = tuple(w == (WHEEL_NAMES[wheel] if isinstance(wheel, int) and 0 <= wheel < N_WHEELS else wheel)
                      for w in WHEEL_NAMES)
        if not any(flags):
            raise ValueError(f"wheel must be one of {', '.join(WHEEL_NAMES)} or 0..3, got {wheel!r}")
        dur = self.params.deflation_duration if deflation_duration is None else deflation_duration
        self.add_event(EventSpec("burst", TIME, self.t if t_start is None else t_start, flags,
                                 (("deflation_duration", dur), ("mu_long_burst", mu_long_burst),
                                  ("mu_trasv_burst", mu_trasv_burst))))

    # ------------------------------------------------------------------ integration
    def step(self, inputs, duration=None):
        """Hold ``inputs`` and integrate ``round(duration/dt)`` substeps (default one substep)."""
        n = 1 if duration is None else int(round(duration / self.dt))
        if duration is not None and (n < 1 or abs(n * self.dt - duration) > 1e-9 * max(1.0, duration)):
            raise ValueError(f"duration {duration!r} s is not a whole number of dt = {self.dt} s steps")
        vals = (inputs.road_wheel_angle, inputs.throttle, inputs.clutch, *inputs.brake_torque)
        if len(vals) != 7 or not all(map(math.isfinite, vals)):
            raise ValueError(f"inputs must be finite with four brake torques, got {inputs!r}")
        for _ in range(n):
            self._substep(inputs)
        self._evaluate(inputs)

    def _evaluate_events(self):
        """The environment the events impose at the current time and travelled distance."""
        if not self.events:
            return
        env, t, s = self.env, self.t, self.distance
        env.clear()
        for ev in self.events:
            if ev.started(t, s):
                ev.apply(env, t, s)

    def _forces(self, inputs, implicit_dt):
        """All forces at the current state; with implicit_dt > 0 also advances wheel spin and brakes.

        The one place where the physics lives (``_substep`` integrates, ``_evaluate`` reports).
        """
        P = self.params
        self._evaluate_events()
        env = self.env
        infl = env.inflation
        burst_mu = env.burst_mu
        mu_scale = env.mu_scale
        delta = inputs.road_wheel_angle
        cd, sd = math.cos(delta), math.sin(delta)
        u, v, r = self.u, self.v, self.r
        z, phi, theta = self.z, self.phi, self.theta
        w, p, q = self.w, self.p, self.q
        xs, ys = self._x, self._y
        kt = P.tyre_vertical_stiffness
        r0 = P.wheel_radius
        dr = P.deflated_radius_drop
        vmin = P.low_speed_velocity
        v_defl = self._v_defl
        tyre_mu = self.tyre.mu            # bound once: one call per wheel
        sec_scale = self.tyre.secant_scale
        ks, cs, karb, fz0, zw_free = self._ks, self._cs, self._karb, self.static_loads, self._zw_free
        omega, zw, tb = self.omega, self.zw, self.tb

        # --- suspension and vertical loads (massless wheel: tyre force = strut force)
        s = [0.0] * 4
        fz = [0.0] * 4
        for i in range(4):
            s[i] = zw[i] - (z + ys[i] * phi - xs[i] * theta)
            d = zw_free[i] - zw[i] - dr * (1.0 - infl[i])
            if d > 0.0:
                fz[i] = kt * d
        farb_f = karb[0] * (s[0] - s[1])
        farb_r = karb[2] * (s[2] - s[3])
        farb = (farb_f, -farb_f, farb_r, -farb_r)
        zwd = [0.0] * 4
        for i in range(4):
            zwd[i] = (w + ys[i] * p - xs[i] * q) + (fz[i] - fz0[i] - ks[i] * s[i] - farb[i]) / cs[i]

        # --- powertrain: throttle -> engine torque (ideal gearbox, torque and power limits) -> open diff
        share = self._drive_share
        thr = min(max(inputs.throttle, 0.0), 1.0) * (1.0 - min(max(inputs.clutch, 0.0), 1.0))
        # power-weighted driven-wheel speed: sum(T_i omega_i) = t_axle * w_axle (shares sum to 1)
        w_axle = (share[0] * omega[0] + share[1] * omega[1] + share[2] * omega[2] + share[3] * omega[3]
                  if thr > 0.0 else 0.0)
        t_avail = self._t_avail_max
        if w_axle > 1.0 and P.max_power < t_avail * w_axle:
            t_avail = P.max_power / w_axle
        t_axle = thr * t_avail * P.driveline_efficiency
        self._engine_torque = thr * P.max_engine_torque

        # --- per wheel: brakes, tyre forces, wheel spin
        spin = implicit_dt > 0.0
        if spin:
            tb_max, tb_rate, tau_b = self._tb_max, self._tb_rate, P.brake_time_constant
            j_dt = P.wheel_inertia / implicit_dt
        breq = inputs.brake_torque
        rr0, rr_gain = P.rolling_resistance, self._rr_burst_gain
        fxw = [0.0] * 4
        fyw = [0.0] * 4
        sig = [0.0] * 4
        alp = [0.0] * 4
        tdrive = [0.0] * 4
        fx_sum = fy_sum = mz = mx = my = 0.0
        h = P.cg_height + z
        for i in range(4):
            om = omega[i]
            if spin:
                # hydraulic brake: first-order lag with rate limit, request saturated to [0, max]
                # (min(max(b, 0.0), max) spelled out: the same comparisons, no builtin calls)
                req = breq[i]
                req = 0.0 if 0.0 > req else req
                req = tb_max[i] if tb_max[i] < req else req
                rate = (req - tb[i]) / tau_b
                lim = tb_rate[i]
                rate = lim if rate > lim else (-lim if rate < -lim else rate)
                tb_new = tb[i] + rate * implicit_dt
                tb[i] = req if (rate > 0.0 and tb_new > req) or (rate < 0.0 and tb_new < req) else tb_new
            xi, yi = xs[i], ys[i]
            vx = u - r * yi
            vy = v + r * xi
            if i < 2:
                vx, vy = vx * cd + vy * sd, -vx * sd + vy * cd
            n = fz[i]
            nm = n * mu_scale[i]       # the load times the road's friction under this wheel (relative)
            iota = infl[i]
            lost = 1.0 - iota          # deflated share
            rad = r0 - dr * lost
            sg, al, den = slips(vx, vy, om, rad, vmin)
            sig[i], alp[i] = sg, al
            fx = fy = kx = 0.0
            if iota > 0.0:
                mux, muy, g = tyre_mu(sg, al, n)
                fx = iota * mux * nm
                fy = iota * muy * nm
                # secant dFx/domega: d mu_long/d sigma = g/sec_scale, d sigma/d omega = rad/den
                kx = iota * nm * g * rad / (sec_scale * den)
            if iota < 1.0:
                mu_l, mu_t = burst_mu[i]
                dmx, dmy, k = deflated_mu(vx - om * rad, vy, mu_l, mu_t, v_defl)
                c = lost * nm
                fx += c * dmx
                fy += c * dmy
                kx += c * k * rad
            td = share[i] * t_axle
            tdrive[i] = td
            if spin:
                # linearly implicit spin update with Coulomb brake + rolling-resistance torque (stick/slip)
                rr = rr0 * (1.0 + rr_gain * lost)
                a = j_dt + rad * kx
                t_fric = tb[i] + rr * n * rad
                om_free = om + (td - rad * fx) / a
                lim = t_fric / a
                if om_free > lim:
                    om_new = om_free - lim
                elif om_free < -lim:
                    om_new = om_free + lim
                else:
                    om_new = 0.0
                fx += kx * (om_new - om)
                omega[i] = om_new
            fxw[i], fyw[i] = fx, fy
            if i < 2:
                fx, fy = fx * cd - fy * sd, fx * sd + fy * cd
            fx_sum += fx
            fy_sum += fy
            mz += xi * fy - yi * fx
            mx += yi * n
            my -= xi * n
        mx += h * fy_sum
        my -= h * fx_sum
        vh = math.sqrt(u * u + v * v)
        kd = self._drag_gain * vh
        fx_body = fx_sum - kd * u
        fy_body = fy_sum - kd * v
        if env.wind:
            fy_body += env.wind_y
            mz += env.wind_mz
        fz_sum = fz[0] + fz[1] + fz[2] + fz[3]
        return _Forces(fx_body, fy_body, fz_sum, mx, my, mz, zwd, fz, fxw, fyw, sig, alp, tdrive, delta)

    def _substep(self, inputs):
        P = self.params
        dt = self.dt
        fx, fy, fzs, mx, my, mz, zwd, _, _, _, _, _, _, _ = self._forces(inputs, dt)
        m = P.mass
        u, v, r = self.u, self.v, self.r
        # semi-implicit (symplectic) Euler: velocities first, then positions with the new velocities
        self.u = u1 = u + (fx / m + v * r) * dt
        self.v = v1 = v + (fy / m - u * r) * dt
        self.r = r1 = r + mz / P.inertia_yaw * dt
        self.w = w1 = self.w + (fzs / m - G) * dt
        self.p = p1 = self.p + mx / P.inertia_roll * dt
        self.q = q1 = self.q + my / P.inertia_pitch * dt
        psi = self.psi
        c, s_ = math.cos(psi), math.sin(psi)
        self.X += (u1 * c - v1 * s_) * dt
        self.distance += math.sqrt(u1 * u1 + v1 * v1) * dt
        self.Y += (u1 * s_ + v1 * c) * dt
        self.psi = psi + r1 * dt
        self.z += w1 * dt
        self.phi += p1 * dt
        self.theta += q1 * dt
        zw = self.zw
        for i in range(4):
            zw[i] += zwd[i] * dt
        self._k += 1
        self.t = self._k * dt

    def _evaluate(self, inputs):
        self._out = self._forces(inputs, 0.0)

    # ------------------------------------------------------------------ outputs
    def _specific_force(self):
        out, m = self._out, self.params.mass
        return out.fx / m, out.fy / m, out.fz / m

    def sensors(self):
        """Ideal IMU + wheel speeds + steering at the current time.

        The accelerometer reads the specific force (non-gravitational force / m) rotated into the
        rolled and pitched body frame: f_b = Rx(phi)^T Ry(theta)^T f_yawframe, so a rolled body at rest
        reads ay = g sin(phi) (sign per ISO roll), az = g cos. Gyro: body rates from the Euler rates.
        """
        fx, fy, fz = self._specific_force()
        cph, sph = math.cos(self.phi), math.sin(self.phi)
        cth, sth = math.cos(self.theta), math.sin(self.theta)
        f1 = cth * fx - sth * fz
        f3 = sth * fx + cth * fz
        return Sensors(
            t=self.t,
            yaw_rate=-self.q * sph + self.r * cth * cph,
            roll_rate=self.p - self.r * sth,
            pitch_rate=self.q * cph + self.r * cth * sph,
            ax=f1, ay=cph * fy + sph * f3, az=-sph * fy + cph * f3,
            wheel_speeds=tuple(self.omega), road_wheel_angle=self._out.road_wheel_angle)

    def motion(self):
        """The planar motion at the current time (``ground_truth()`` restricted to ``Motion``'s fields)."""
        return Motion(self.t, self.X, self.Y, self.psi, self.r, math.hypot(self.u, self.v), math.atan2(self.v, self.u))

    def ground_truth(self):
        out = self._out
        fx, fy, _ = self._specific_force()
        mo = self.motion()
        return GroundTruth(
            t=self.t, x=self.X, y=self.Y, z=self.z, roll=self.phi, pitch=self.theta, yaw=self.psi,
            vx=self.u, vy=self.v, vz=self.w, yaw_rate=self.r, roll_rate=self.p, pitch_rate=self.q,
            beta=mo.beta, speed=mo.speed,
            ax=fx, ay=fy, road_wheel_angle=out.road_wheel_angle,
            slip_ratio=tuple(out.slip_ratio), slip_angle=tuple(out.slip_angle), normal_force=tuple(out.normal_force),
            long_force=tuple(out.long_force), lat_force=tuple(out.lat_force), inflation=tuple(self.inflation),
            wheel_speed=tuple(self.omega), brake_torque=tuple(self.tb), drive_torque=tuple(out.drive_torque),
            engine_torque=self._engine_torque, suspension_travel=self.suspension_travel())

    def suspension_travel(self):
        """Per-wheel travel from static equilibrium (m, + = compression): wheel minus body corner."""
        return tuple(self.zw[i] - (self.z + self._y[i] * self.phi - self._x[i] * self.theta) for i in range(N_WHEELS))

    def energy(self):
        """Mechanical energy (J): kinetic (body, wheel spin) + gravity + springs (suspension, anti-roll, tyre)."""
        P = self.params
        e = 0.5 * P.mass * (self.u ** 2 + self.v ** 2 + self.w ** 2)
        e += 0.5 * (P.inertia_roll * self.p ** 2 + P.inertia_pitch * self.q ** 2 + P.inertia_yaw * self.r ** 2)
        e += 0.5 * P.wheel_inertia * sum(om * om for om in self.omega)
        e += P.mass * G * self.z
        kt = P.tyre_vertical_stiffness
        s = self.suspension_travel()
        for i in range(4):
            s0 = self.static_loads[i] / self._ks[i]
            e += 0.5 * self._ks[i] * (s[i] + s0) ** 2
            d = self.static_loads[i] / kt - self.zw[i] - P.deflated_radius_drop * (1.0 - self.inflation[i])
            if d > 0.0:
                e += 0.5 * kt * d * d
        e += 0.5 * self._karb[0] * (s[0] - s[1]) ** 2 + 0.5 * self._karb[2] * (s[2] - s[3]) ** 2
        return e
