"""Car plant: rigid 6-DOF body on four massless wheels (spin + vertical travel), 14 DOF.

Paper section 2, completed with standard vehicle dynamics where the paper is silent. See the
package README (sections Model, Parameters, Assumptions and known limits, References) for the
equations, parameters, assumptions and references. No ROS.

The physics (``_forces``, ``_substep``) is compiled with numba (``njit``, no fastmath: IEEE
arithmetic in the same operation order as the pure-Python code it replaced, so the states are
bit-identical to it, and deterministic). ``Vehicle`` keeps the state, parameters, environment and
event table in float64 arrays and calls one compiled function per ``step`` (all its substeps and
the evaluation of the outputs), ``plant_kernel``, with the tyre model as an argument; validation and the
output dataclasses stay in Python at the boundary.

Frames (ISO 8855 / REP-103): world x/y (ENU-like), z up; body x forward, y left, z up; yaw psi
positive counter-clockwise, roll phi positive right side down, pitch theta positive nose down.
Planar velocities (u, v) and yaw rate r are expressed in the yaw frame (heading-aligned,
horizontal); roll and pitch are small angles of the body about its GC.
"""
import hashlib
import math
import sys
import warnings
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit
from numba.core.errors import NumbaExperimentalFeatureWarning

from iesp_common import constants, limits
from iesp_common.constants import G
from iesp_common.events import TIME, EventSpec
from iesp_common.wheels import N_WHEELS, WHEEL_NAMES

from . import events as _events_module
from . import tyre as _tyre_module
from .events import (ENV_BURST_MU_LONG, ENV_BURST_MU_TRASV, ENV_INFLATION, ENV_MU_SCALE, ENV_SIZE, ENV_WIND,
                     ENV_WIND_MZ, ENV_WIND_Y, EV_STARTED, EV_T0, EV_WIDTH, Environment, apply_events, clear_env, make_event)
from .params import ROAD_CONDITIONS, ParameterError
from .tyre import DEFAULT_TYRE_MODEL, TYRE_MODELS, deflated_mu, inflated_mu, make_tyre, model_index, slips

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


class Sensors(NamedTuple):
    """What the ESP sensor cluster measures (ideal, noise-free; the node adds noise and bias).

    Immutable, as a frozen dataclass, but a named tuple: built every period, at a quarter of the
    cost (``_replace`` makes a changed copy)."""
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


# --- array layouts of the compiled plant
# state (STATE_NAMES order)
_X, _Y, _PSI, _U, _V, _R, _Z, _W, _PHI, _P, _THETA, _Q = range(12)
_OMEGA, _ZW, _TB = 12, 16, 20                 # [4] each
N_STATES = 24
# clock: substep counter k (a float holding an integer), t = k dt, distance travelled by the GC
_C_K, _C_T, _C_S = range(3)
# parameters (products of the frozen VehicleParams precomputed once)
_P_XW, _P_YW, _P_KS, _P_CS, _P_KARB, _P_FZ0, _P_ZWFREE, _P_SHARE, _P_TBMAX, _P_TBRATE = range(0, 40, 4)  # [4] each
(_P_KT, _P_R0, _P_DR, _P_VMIN, _P_VDEFL, _P_SEC, _P_TAVAIL, _P_PMAX, _P_ETA, _P_TEMAX, _P_TAUB, _P_J,
 _P_RR0, _P_RRGAIN, _P_H, _P_DRAG, _P_M, _P_IZ, _P_IX, _P_IY, _P_DT, _P_SIZE) = range(40, 62)
# outputs of the last evaluation (body forces and moments, yaw frame; per-wheel [4] blocks)
_O_FX, _O_FY, _O_FZ, _O_MX, _O_MY, _O_MZ, _O_DELTA, _O_TE = range(8)
_O_FZW, _O_FXW, _O_FYW, _O_SIG, _O_ALP, _O_TD, _O_ZWD, _O_S, _O_SIZE = range(8, 44, 4)
# the workspace: one array holding state, clock, environment, outputs, parameters and (from _WS_TC
# to its end) the tyre's coefficients, so that a call of the compiled plant unboxes two arrays
_WS_X = 0
_WS_CLK = _WS_X + N_STATES
_WS_ENV = _WS_CLK + 3
_WS_OUT = _WS_ENV + ENV_SIZE
_WS_PP = _WS_OUT + _O_SIZE
_WS_TC = _WS_PP + _P_SIZE


@njit
def _clamp01(x):
    """min(max(x, 0.0), 1.0) with Python's comparisons (the same result for signed zeros)."""
    x = 0.0 if 0.0 > x else x
    return 1.0 if 1.0 < x else x


@njit
def _forces(model, tc, x, clk, pp, env, ev, delta, cd, sd, throttle, clutch, breq, implicit_dt, out):
    """All forces at the current state into ``out``; with implicit_dt > 0 also advances wheel spin
    and brakes (in ``x``). ``model``: the inflated tyre's index (``tyre.model_index``), ``tc`` its
    coefficients; ``cd``, ``sd``: cos and sin of the road-wheel angle ``delta`` (held over a step).

    The one place where the physics lives (``_substep`` integrates, the evaluation reports).
    """
    apply_events(ev, env, clk[_C_T], clk[_C_S])
    u, v, r = x[_U], x[_V], x[_R]
    z, phi, theta = x[_Z], x[_PHI], x[_THETA]
    w, p, q = x[_W], x[_P], x[_Q]
    kt = pp[_P_KT]
    r0 = pp[_P_R0]
    dr = pp[_P_DR]
    vmin = pp[_P_VMIN]
    v_defl = pp[_P_VDEFL]
    sec_scale = pp[_P_SEC]

    # --- suspension and vertical loads (massless wheel: tyre force = strut force)
    for i in range(4):
        out[_O_S + i] = x[_ZW + i] - (z + pp[_P_YW + i] * phi - pp[_P_XW + i] * theta)
        d = pp[_P_ZWFREE + i] - x[_ZW + i] - dr * (1.0 - env[ENV_INFLATION + i])
        out[_O_FZW + i] = kt * d if d > 0.0 else 0.0
    farb_f = pp[_P_KARB] * (out[_O_S] - out[_O_S + 1])
    farb_r = pp[_P_KARB + 2] * (out[_O_S + 2] - out[_O_S + 3])
    for i in range(4):
        farb = (farb_f if i == 0 else -farb_f) if i < 2 else (farb_r if i == 2 else -farb_r)
        out[_O_ZWD + i] = ((w + pp[_P_YW + i] * p - pp[_P_XW + i] * q)
                           + (out[_O_FZW + i] - pp[_P_FZ0 + i] - pp[_P_KS + i] * out[_O_S + i] - farb) / pp[_P_CS + i])

    # --- powertrain: throttle -> engine torque (ideal gearbox, torque and power limits) -> open diff
    thr = _clamp01(throttle) * (1.0 - _clamp01(clutch))
    # power-weighted driven-wheel speed: sum(T_i omega_i) = t_axle * w_axle (shares sum to 1)
    w_axle = (pp[_P_SHARE] * x[_OMEGA] + pp[_P_SHARE + 1] * x[_OMEGA + 1] + pp[_P_SHARE + 2] * x[_OMEGA + 2]
              + pp[_P_SHARE + 3] * x[_OMEGA + 3]) if thr > 0.0 else 0.0
    t_avail = pp[_P_TAVAIL]
    if w_axle > 1.0 and pp[_P_PMAX] < t_avail * w_axle:
        t_avail = pp[_P_PMAX] / w_axle
    t_axle = thr * t_avail * pp[_P_ETA]
    out[_O_TE] = thr * pp[_P_TEMAX]

    # --- per wheel: brakes, tyre forces, wheel spin
    spin = implicit_dt > 0.0
    tau_b = pp[_P_TAUB]
    j_dt = pp[_P_J] / implicit_dt if spin else 0.0
    rr0, rr_gain = pp[_P_RR0], pp[_P_RRGAIN]
    fx_sum = fy_sum = mz = mx = my = 0.0
    h = pp[_P_H] + z
    for i in range(4):
        om = x[_OMEGA + i]
        if spin:
            # hydraulic brake: first-order lag with rate limit, request saturated to [0, max]
            req = breq[i]
            req = 0.0 if 0.0 > req else req
            tb_max = pp[_P_TBMAX + i]
            req = tb_max if tb_max < req else req
            tb = x[_TB + i]
            rate = (req - tb) / tau_b
            lim = pp[_P_TBRATE + i]
            rate = lim if rate > lim else (-lim if rate < -lim else rate)
            tb_new = tb + rate * implicit_dt
            x[_TB + i] = req if (rate > 0.0 and tb_new > req) or (rate < 0.0 and tb_new < req) else tb_new
        xi, yi = pp[_P_XW + i], pp[_P_YW + i]
        vx = u - r * yi
        vy = v + r * xi
        if i < 2:
            vx, vy = vx * cd + vy * sd, -vx * sd + vy * cd
        n = out[_O_FZW + i]
        nm = n * env[ENV_MU_SCALE + i]       # the load times the road's friction under this wheel (relative)
        iota = env[ENV_INFLATION + i]
        lost = 1.0 - iota                    # deflated share
        rad = r0 - dr * lost
        sg, al, den = slips(vx, vy, om, rad, vmin)
        out[_O_SIG + i] = sg
        out[_O_ALP + i] = al
        fx = fy = kx = 0.0
        if iota > 0.0:
            mux, muy, g = inflated_mu(model, tc, sg, al, n)
            fx = iota * mux * nm
            fy = iota * muy * nm
            # secant dFx/domega: d mu_long/d sigma = g/sec_scale, d sigma/d omega = rad/den
            kx = iota * nm * g * rad / (sec_scale * den)
        if iota < 1.0:
            dmx, dmy, k = deflated_mu(vx - om * rad, vy, env[ENV_BURST_MU_LONG + i], env[ENV_BURST_MU_TRASV + i],
                                      v_defl)
            c = lost * nm
            fx += c * dmx
            fy += c * dmy
            kx += c * k * rad
        td = pp[_P_SHARE + i] * t_axle
        out[_O_TD + i] = td
        if spin:
            # linearly implicit spin update with Coulomb brake + rolling-resistance torque (stick/slip)
            rr = rr0 * (1.0 + rr_gain * lost)
            a = j_dt + rad * kx
            t_fric = x[_TB + i] + rr * n * rad
            om_free = om + (td - rad * fx) / a
            lim = t_fric / a
            if om_free > lim:
                om_new = om_free - lim
            elif om_free < -lim:
                om_new = om_free + lim
            else:
                om_new = 0.0
            fx += kx * (om_new - om)
            x[_OMEGA + i] = om_new
        out[_O_FXW + i] = fx
        out[_O_FYW + i] = fy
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
    kd = pp[_P_DRAG] * vh
    fx_body = fx_sum - kd * u
    fy_body = fy_sum - kd * v
    if env[ENV_WIND] != 0.0:
        fy_body += env[ENV_WIND_Y]
        mz += env[ENV_WIND_MZ]
    out[_O_FX] = fx_body
    out[_O_FY] = fy_body
    out[_O_FZ] = out[_O_FZW] + out[_O_FZW + 1] + out[_O_FZW + 2] + out[_O_FZW + 3]
    out[_O_MX] = mx
    out[_O_MY] = my
    out[_O_MZ] = mz
    out[_O_DELTA] = delta


@njit
def _substep(model, tc, x, clk, pp, env, ev, delta, cd, sd, throttle, clutch, breq, out):
    """One fixed step dt: semi-implicit (symplectic) Euler, velocities first, then positions with
    the new velocities (wheel spin and brakes advanced inside ``_forces``)."""
    dt = pp[_P_DT]
    _forces(model, tc, x, clk, pp, env, ev, delta, cd, sd, throttle, clutch, breq, dt, out)
    fx, fy, fzs, mx, my, mz = out[_O_FX], out[_O_FY], out[_O_FZ], out[_O_MX], out[_O_MY], out[_O_MZ]
    m = pp[_P_M]
    u, v, r = x[_U], x[_V], x[_R]
    x[_U] = u1 = u + (fx / m + v * r) * dt
    x[_V] = v1 = v + (fy / m - u * r) * dt
    x[_R] = r1 = r + mz / pp[_P_IZ] * dt
    x[_W] = w1 = x[_W] + (fzs / m - G) * dt
    x[_P] = p1 = x[_P] + mx / pp[_P_IX] * dt
    x[_Q] = q1 = x[_Q] + my / pp[_P_IY] * dt
    psi = x[_PSI]
    c, s_ = math.cos(psi), math.sin(psi)
    x[_X] += (u1 * c - v1 * s_) * dt
    clk[_C_S] += math.sqrt(u1 * u1 + v1 * v1) * dt
    x[_Y] += (u1 * s_ + v1 * c) * dt
    x[_PSI] = psi + r1 * dt
    x[_Z] += w1 * dt
    x[_PHI] += p1 * dt
    x[_THETA] += q1 * dt
    for i in range(4):
        x[_ZW + i] += out[_O_ZWD + i] * dt
    clk[_C_K] += 1.0
    clk[_C_T] = clk[_C_K] * dt


_PLANT_KERNELS = {}


def _dependencies_key():
    """Hash of what the cached ``run`` compiles in from other files (the registered tyre and event
    kernels and the modules they live in, the constants): numba's cache checks only the file of the
    cached function, so a change there must change the key (``run``'s closure)."""
    kernels = list(_tyre_module.TYRE_KERNELS) + list(_events_module.EVENT_KERNELS)
    names = list(TYRE_MODELS) + list(_events_module.EVENT_TYPES)
    files = {_tyre_module.__file__, _events_module.__file__, constants.__file__}
    files.update(sys.modules[k.py_func.__module__].__file__ for k in kernels)
    h = hashlib.sha256(repr(names).encode())
    for f in sorted(files):
        with open(f, "rb") as fh:
            h.update(fh.read())
    return h.hexdigest()


def plant_kernel():
    """The compiled plant, one per process (numba's on-disk cache keeps the machine code between
    processes; the key includes ``_dependencies_key``).

    ``run(ws, ev, model, n, delta, throttle, clutch, b_FL, b_FR, b_RL, b_RR)`` (``ws``: the workspace,
    ``_WS_*`` layout; ``ev``: the event table): n >= 0: checks the inputs are finite (else returns 1 and changes nothing), integrates n
    substeps with them and evaluates the outputs into ``out``, returns 0; n < 0: only evaluates
    the events at the current time and distance (``Vehicle.add_event``). ``model``, ``tc``: the
    inflated tyre's index in ``TYRE_MODELS`` and coefficients.
    """
    deps = _dependencies_key()
    if deps not in _PLANT_KERNELS:
        run = _build_run(deps)
        with warnings.catch_warnings():
            # numba types the tuples of registered kernels (literal_unroll) with its "experimental"
            # first-class function types; the calls are direct. Compile (or load) now, quietly.
            warnings.simplefilter("ignore", NumbaExperimentalFeatureWarning)
            run(np.zeros(_WS_TC + 1), np.zeros((0, EV_WIDTH)), 0, -1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        _PLANT_KERNELS[deps] = run
    return _PLANT_KERNELS[deps]


def _build_run(deps):
    """``run`` of ``plant_kernel``; ``deps`` (unused in the body) is in the closure, hence in
    numba's cache key."""

    @njit(cache=True)
    def run(ws, ev, model, n, delta, throttle, clutch, b0, b1, b2, b3):
        if False:
            deps   # noqa: B018 (in the closure: the cache key)
        x, clk, env = ws[_WS_X:_WS_CLK], ws[_WS_CLK:_WS_ENV], ws[_WS_ENV:_WS_OUT]
        out, pp, tc = ws[_WS_OUT:_WS_PP], ws[_WS_PP:_WS_TC], ws[_WS_TC:]
        if n < 0:
            apply_events(ev, env, clk[_C_T], clk[_C_S])
            return 0
        if not (math.isfinite(delta) and math.isfinite(throttle) and math.isfinite(clutch) and math.isfinite(b0)
                and math.isfinite(b1) and math.isfinite(b2) and math.isfinite(b3)):
            return 1
        breq = (b0, b1, b2, b3)
        cd, sd = math.cos(delta), math.sin(delta)
        for _ in range(n):
            _substep(model, tc, x, clk, pp, env, ev, delta, cd, sd, throttle, clutch, breq, out)
        _forces(model, tc, x, clk, pp, env, ev, delta, cd, sd, throttle, clutch, breq, 0.0, out)
        return 0

    return run


def _state_field(i, doc):
    return property(lambda self: float(self._s[i]), doc=doc)


class Vehicle:
    """The plant. ``step(inputs, duration)`` integrates fixed substeps of ``dt``.

    road: one of ``params.ROAD_CONDITIONS``; road_mu: if given, both peaks of the undamaged
    tyre's curves are scaled to it (the paper uses 0.9), else the road's own peaks are used.
    tyre_model: the inflated tyre, a name of ``tyre.TYRE_MODELS`` (default ``paper``), built once
    as ``self.tyre`` (``tyre.InflatedTyre``); the burst's deflated tyre is the same for all.

    The state lives in a float64 array (``state`` and the named properties read it); ``step`` is
    one call of the compiled plant (``plant_kernel``).
    """

    X = _state_field(_X, "world x (m)")
    Y = _state_field(_Y, "world y (m)")
    psi = _state_field(_PSI, "yaw (rad)")
    u = _state_field(_U, "yaw-frame forward speed (m/s)")
    v = _state_field(_V, "yaw-frame lateral speed (m/s)")
    r = _state_field(_R, "yaw rate (rad/s)")
    z = _state_field(_Z, "heave from static (m)")
    w = _state_field(_W, "heave rate (m/s)")
    phi = _state_field(_PHI, "roll (rad)")
    p = _state_field(_P, "roll rate (rad/s)")
    theta = _state_field(_THETA, "pitch (rad)")
    q = _state_field(_Q, "pitch rate (rad/s)")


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
        pp = np.zeros(_P_SIZE)
        for at, vals in ((_P_XW, self._x), (_P_YW, self._y), (_P_KS, self._ks), (_P_CS, self._cs),
                         (_P_KARB, self._karb), (_P_FZ0, self.static_loads), (_P_ZWFREE, self._zw_free),
                         (_P_SHARE, self._drive_share), (_P_TBMAX, self._tb_max), (_P_TBRATE, self._tb_rate)):
            pp[at:at + N_WHEELS] = vals
        for at, val in ((_P_KT, P.tyre_vertical_stiffness), (_P_R0, P.wheel_radius), (_P_DR, P.deflated_radius_drop),
                        (_P_VMIN, P.low_speed_velocity), (_P_VDEFL, self._v_defl), (_P_SEC, self.tyre.secant_scale),
                        (_P_TAVAIL, self._t_avail_max), (_P_PMAX, P.max_power), (_P_ETA, P.driveline_efficiency),
                        (_P_TEMAX, P.max_engine_torque), (_P_TAUB, P.brake_time_constant), (_P_J, P.wheel_inertia),
                        (_P_RR0, P.rolling_resistance), (_P_RRGAIN, self._rr_burst_gain), (_P_H, P.cg_height),
                        (_P_DRAG, self._drag_gain), (_P_M, P.mass), (_P_IZ, P.inertia_yaw), (_P_IX, P.inertia_roll),
                        (_P_IY, P.inertia_pitch), (_P_DT, self.dt)):
            pp[at] = val
        tc = np.asarray(self.tyre.coeffs, dtype=np.float64)
        self._ws = ws = np.zeros(_WS_TC + len(tc))     # views of it: _s, _clk, _env, _out
        ws[_WS_PP:_WS_TC] = pp
        ws[_WS_TC:] = tc
        self._s, self._clk, self._env = ws[_WS_X:_WS_CLK], ws[_WS_CLK:_WS_ENV], ws[_WS_ENV:_WS_OUT]
        self._out = ws[_WS_OUT:_WS_PP]
        self._model = model_index(tyre_model)
        self._run = plant_kernel()
        self._last_duration, self._last_n = None, 1    # step's last duration and its substeps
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
        st = self._s
        st[:] = 0.0
        st[_X], st[_Y], st[_PSI], st[_U] = float(x), float(y), float(psi), float(speed)
        st[_OMEGA:_OMEGA + N_WHEELS] = float(speed) / self.params.wheel_radius
        self._clk[:] = 0.0                # k, t = k dt, distance travelled by the GC (the position trigger)
        self.events = []                  # events.Event handlers, in the order added
        self._ev = np.zeros((0, EV_WIDTH))  # their rows (type code, trigger, start state, parameters)
        self._env[:] = 0.0                # what they impose now (no burst friction)
        clear_env(self._env)
        self._call(0, Inputs())

    def _call(self, n, inputs):
        """The compiled plant: n substeps with ``inputs`` and the outputs (n < 0: the events only)."""
        bt = inputs.brake_torque
        if len(bt) != N_WHEELS or self._run(
                self._ws, self._ev, self._model, n,
                float(inputs.road_wheel_angle), float(inputs.throttle), float(inputs.clutch),
                float(bt[0]), float(bt[1]), float(bt[2]), float(bt[3])):
            raise ValueError(f"inputs must be finite with four brake torques, got {inputs!r}")

    @property
    def state(self):
        """Copy of the state vector, ordered as ``STATE_NAMES`` (tuple of floats)."""
        return tuple(self._s.tolist())

    @property
    def omega(self):
        """Wheel spin (rad/s), FL FR RL RR (a list copy)."""
        return self._s[_OMEGA:_OMEGA + N_WHEELS].tolist()

    @property
    def zw(self):
        """Wheel vertical travel (m), a list copy."""
        return self._s[_ZW:_ZW + N_WHEELS].tolist()

    @property
    def tb(self):
        """Actual brake torques (N m), a list copy."""
        return self._s[_TB:_TB + N_WHEELS].tolist()

    @property
    def t(self):
        """Simulated time, k dt exactly (s)."""
        return float(self._clk[_C_T])

    @property
    def distance(self):
        """Distance travelled by the GC (m): the events' position trigger."""
        return float(self._clk[_C_S])

    @property
    def env(self):
        """What the events impose now (``events.Environment`` view: inflation, mu_scale, wind...)."""
        return Environment(self._env)

    @property
    def inflation(self):
        """Per-wheel inflation, 1 inflated ... 0 fully deflated (a list copy)."""
        return self._env[ENV_INFLATION:ENV_INFLATION + N_WHEELS].tolist()

    @property
    def burst_wheel(self) -> int:
        """The wheel (0..3, FL FR RL RR) of the first tyre burst that has started by now, -1 before
        any (the true burst wheel of the in-process diagnostic mode)."""
        for ev, row in zip(self.events, self._ev):
            if isinstance(ev, _events_module.Burst) and row[EV_STARTED] != 0.0:
                return int(ev.wheels[0])
        return -1

    def event_start(self, i: int):
        """When ``events[i]`` started [s] (a time trigger: its time; a position trigger: the first
        evaluation at which the distance was reached), None while it has not."""
        row = self._ev[i]
        return float(row[EV_T0]) if row[EV_STARTED] != 0.0 else None

    def add_event(self, spec: EventSpec):
        """Add a scenario event (``iesp_common.events.EventSpec``: a burst, a friction patch, a side
        wind, ... see ``events.EVENT_TYPES``); it acts from its trigger on. ``events.EventError``
        (a ValueError) naming the type, field and value if it cannot be applied."""
        ev = make_event(spec, self)
        self.events.append(ev)
        self._ev = np.vstack((self._ev, ev.row()))
        self._call(-1, Inputs())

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
        """Hold ``inputs`` and integrate ``round(duration/dt)`` substeps (default one substep), in
        one call of the compiled plant; non-finite inputs raise ValueError (state unchanged)."""
        if duration == self._last_duration:     # the same period as the last call's: checked then
            n = self._last_n
        else:
            n = 1 if duration is None else int(round(duration / self.dt))
            if duration is not None and (n < 1 or abs(n * self.dt - duration) > 1e-9 * max(1.0, duration)):
                raise ValueError(f"duration {duration!r} s is not a whole number of dt = {self.dt} s steps")
            self._last_duration, self._last_n = duration, n
        self._call(n, inputs)

    # ------------------------------------------------------------------ outputs
    # (one tolist() of the workspace up to the parameters per call: Python floats, the same arithmetic as before)
    def _specific_force(self, ws):
        m = self.params.mass
        return ws[_WS_OUT + _O_FX] / m, ws[_WS_OUT + _O_FY] / m, ws[_WS_OUT + _O_FZ] / m

    def sensors(self):
        """Ideal IMU + wheel speeds + steering at the current time.

        The accelerometer reads the specific force (non-gravitational force / m) rotated into the
        rolled and pitched body frame: f_b = Rx(phi)^T Ry(theta)^T f_yawframe, so a rolled body at rest
        reads ay = g sin(phi) (sign per ISO roll), az = g cos. Gyro: body rates from the Euler rates.
        """
        st = self._s[:_ZW].tolist()        # only what is read: the state up to the wheel spins ...
        o = self._out[:_O_TE].tolist()      # ... and the body forces and steering
        m = self.params.mass
        fx, fy, fz = o[_O_FX] / m, o[_O_FY] / m, o[_O_FZ] / m
        phi, theta, p, q, r = st[_PHI], st[_THETA], st[_P], st[_Q], st[_R]
        cph, sph = math.cos(phi), math.sin(phi)
        cth, sth = math.cos(theta), math.sin(theta)
        f1 = cth * fx - sth * fz
        f3 = sth * fx + cth * fz
        # in the field order (t, yaw_rate, roll_rate, pitch_rate, ax, ay, az, wheel_speeds, road_wheel_angle)
        return tuple.__new__(Sensors, (float(self._clk[_C_T]), -q * sph + r * cth * cph, p - r * sth,
                                       q * cph + r * cth * sph, f1, cph * fy + sph * f3, -sph * fy + cph * f3,
                                       tuple(st[_OMEGA:_OMEGA + N_WHEELS]), o[_O_DELTA]))

    def motion(self):
        """The planar motion at the current time (``ground_truth()`` restricted to ``Motion``'s fields)."""
        x, y, psi, u, v, r = self._s[:_Z].tolist()
        # tuple.__new__: a NamedTuple's own __new__ is a Python function, twice the cost
        return tuple.__new__(Motion, (float(self._clk[_C_T]), x, y, psi, r, math.hypot(u, v), math.atan2(v, u)))

    def ground_truth(self):
        ws = self._ws[:_WS_PP].tolist()
        fx, fy, _ = self._specific_force(ws)
        x, y, psi, u, v, r, z, w, phi, p, theta, q = ws[_WS_X:_WS_X + _OMEGA]

        def wheels(at):
            return tuple(ws[at:at + N_WHEELS])
        o = _WS_OUT
        return GroundTruth(
            t=ws[_WS_CLK + _C_T], x=x, y=y, z=z, roll=phi, pitch=theta, yaw=psi,
            vx=u, vy=v, vz=w, yaw_rate=r, roll_rate=p, pitch_rate=q,
            beta=math.atan2(v, u), speed=math.hypot(u, v),
            ax=fx, ay=fy, road_wheel_angle=ws[o + _O_DELTA],
            slip_ratio=wheels(o + _O_SIG), slip_angle=wheels(o + _O_ALP), normal_force=wheels(o + _O_FZW),
            long_force=wheels(o + _O_FXW), lat_force=wheels(o + _O_FYW), inflation=wheels(_WS_ENV + ENV_INFLATION),
            wheel_speed=wheels(_WS_X + _OMEGA), brake_torque=wheels(_WS_X + _TB),
            drive_torque=wheels(o + _O_TD), engine_torque=ws[o + _O_TE], suspension_travel=self._travel(ws))

    def _travel(self, ws):
        z, phi, theta = ws[_WS_X + _Z], ws[_WS_X + _PHI], ws[_WS_X + _THETA]
        return tuple(ws[_WS_X + _ZW + i] - (z + self._y[i] * phi - self._x[i] * theta) for i in range(N_WHEELS))

    def suspension_travel(self):
        """Per-wheel travel from static equilibrium (m, + = compression): wheel minus body corner."""
        return self._travel(self._ws[:_WS_PP].tolist())

    def energy(self):
        """Mechanical energy (J): kinetic (body, wheel spin) + gravity + springs (suspension, anti-roll, tyre)."""
        P = self.params
        st = self._s.tolist()
        u, v, r, z, w, p, q = st[_U], st[_V], st[_R], st[_Z], st[_W], st[_P], st[_Q]
        e = 0.5 * P.mass * (u ** 2 + v ** 2 + w ** 2)
        e += 0.5 * (P.inertia_roll * p ** 2 + P.inertia_pitch * q ** 2 + P.inertia_yaw * r ** 2)
        e += 0.5 * P.wheel_inertia * sum(om * om for om in self.omega)
        e += P.mass * G * z
        kt = P.tyre_vertical_stiffness
        s = self.suspension_travel()
        infl = self.inflation
        for i in range(4):
            s0 = self.static_loads[i] / self._ks[i]
            e += 0.5 * self._ks[i] * (s[i] + s0) ** 2
            d = self.static_loads[i] / kt - st[_ZW + i] - P.deflated_radius_drop * (1.0 - infl[i])
            if d > 0.0:
                e += 0.5 * kt * d * d
        e += 0.5 * self._karb[0] * (s[0] - s[1]) ** 2 + 0.5 * self._karb[2] * (s[2] - s[3]) ** 2
        return e
