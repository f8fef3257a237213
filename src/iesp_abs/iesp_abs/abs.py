"""ABS ECU core: ``Abs.step(sensors, driver, esp_command, dt) -> Actuators``.

Per period: validate inputs -> reference speed -> loads (eq. 4-8) -> distributor (driver
brake by load + IESP corrective, lock/actuator cap) -> per-wheel fuzzy modulator (slip,
slip rate) -> brake torque = apply factor * request; throttle = driver throttle *
(1 - engine_torque_cut / 100). Never raises: a NaN pedal or corrective torque counts as 0
(no brake command from a NaN), NaN accelerations as 0 (static loads), a NaN wheel speed
gives a NaN slip (modulator holds that wheel); all named in ``flags``.

Compiled with numba: the whole period is one kernel (:func:`abs_tick`) on vectors the ABS builds
once: ``P`` (parameters: the speed estimator's, the loads', the modulator's, then the ABS's own),
``S`` (state: the speed estimator's, the modulator's), ``IO`` (the period's inputs, written by
:meth:`Abs.step`, and outputs), ``F`` (flags as codes, named by :data:`FLAG_TEXT`).
``Abs.diagnostics`` is built from the outputs when read.
"""
import math

from numba import njit
import numpy as np

from iesp_common import fuzzy, loads, speed
from iesp_common.config import config_file, read_yaml
from iesp_common.loads import LoadParams
from iesp_common.signals import AbsDiagnostics, Actuators
from iesp_common.speed import SpeedEstimator
from iesp_common.validate import FlagTable, as_float, clamp, finite_or, flag_buffer, push_flag, wheel_speeds

from . import modulator as mod_
from .distributor import add_corrective_into, cap_torques_into, driver_torques_into
from .modulator import BrakeModulator, modulator_step, wheel_slip_into

DEFAULT_CONFIG = config_file("iesp_abs", "abs.yaml")

# -- parameter vector P
P_SPEED = 0
P_LOADS = P_SPEED + speed.N_PARAMS
P_MOD = P_LOADS + loads.N_PARAMS
P_OWN = P_MOD + mod_.N_PARAMS
PEDAL_TORQUE, MAX_TORQUE, MU_LOCK, WHEEL_RADIUS, HALF_TRACKS, USE_TRUE_SLIP, DT_NOMINAL = \
    P_OWN, P_OWN + 1, P_OWN + 5, P_OWN + 6, P_OWN + 7, P_OWN + 11, P_OWN + 12
N_P = P_OWN + 13
# -- state vector S
S_SPEED = 0
S_MOD = S_SPEED + speed.N_STATE
N_S = S_MOD + mod_.N_STATE
# -- IO vector: inputs (X_DELTA_NAN: for a brake_delta that is not four values, bit i = its
# element i is not a number), then outputs in the order step reads them
X_DT, X_PEDAL, X_THROTTLE, X_CUT, X_DELTA, X_DELTA_OK, X_DELTA_NAN, X_AX, X_AY, X_YAW, X_STEER, X_WHEELS, \
    X_WHEELS_OK, X_TRUE_SLIP, X_HAS_TRUE_SLIP = 0, 1, 2, 3, 4, 8, 9, 10, 11, 12, 13, 14, 18, 19, 23
N_IN = 24
O_TORQUE, O_THROTTLE, O_V_REF, O_SLIP, O_SLIP_RATE, O_LOADS, O_FACTOR, O_REQUESTED = 24, 28, 29, 30, 34, 38, 42, 46
N_IO = 50
# -- flags: the text of each code ({} = its argument; a modulator's: 8 * wheel + fuzzy flag)
FLAG_TEXT = ("dt_nan", "dt_nonpositive", "brake_pedal_nan", "brake_pedal_saturated", "throttle_nan",
             "throttle_saturated", "engine_torque_cut_nan", "engine_torque_cut_saturated", "brake_delta_{}_nan",
             "brake_delta_invalid", "ax_nan", "ay_nan", "yaw_rate_nan", "road_wheel_angle_nan",
             "wheel_speeds_invalid", "wheel_speed_{}_nan", "speed_from_ax_only", "brake_{}_capped",
             "true_slip_missing", "modulator_{}")
(F_DT_NAN, F_DT_NONPOSITIVE, F_PEDAL_NAN, F_PEDAL_SAT, F_THROTTLE_NAN, F_THROTTLE_SAT, F_CUT_NAN, F_CUT_SAT,
 F_DELTA_NAN, F_DELTA_INVALID, F_AX_NAN, F_AY_NAN, F_YAW_NAN, F_STEER_NAN, F_WHEELS_INVALID, F_WHEEL_NAN,
 F_AX_ONLY, F_CAPPED, F_TRUE_SLIP_MISSING, F_MODULATOR) = range(len(FLAG_TEXT))
FLAGS = FlagTable(FLAG_TEXT, lambda code, a: f"{a // 8}_{fuzzy.FLAG_NAMES[a % 8]}" if code == F_MODULATOR else a)


def load_config(path=DEFAULT_CONFIG):
    return read_yaml(path)


@njit(cache=True)
def _inputs(P, IO, F, delta):
    """The input checks: the valid dt, pedal, throttle, torque cut, a_x, a_y, yaw rate, steering;
    the corrective torques into ``delta``."""
    dt = finite_or(IO[X_DT], P[DT_NOMINAL], F, F_DT_NAN)
    if dt <= 0.0:
        push_flag(F, F_DT_NONPOSITIVE, 0)
        dt = P[DT_NOMINAL]
    pedal = clamp(finite_or(IO[X_PEDAL], 0.0, F, F_PEDAL_NAN), 0.0, 1.0, F, F_PEDAL_SAT)
    throttle = clamp(finite_or(IO[X_THROTTLE], 0.0, F, F_THROTTLE_NAN), 0.0, 1.0, F, F_THROTTLE_SAT)
    cut = clamp(finite_or(IO[X_CUT], 0.0, F, F_CUT_NAN), 0.0, 100.0, F, F_CUT_SAT)
    if IO[X_DELTA_OK] != 0.0:
        for i in range(4):
            delta[i] = IO[X_DELTA + i]
            if not math.isfinite(delta[i]):
                push_flag(F, F_DELTA_NAN, i)
                delta[i] = 0.0
    else:
        nan_mask = int(IO[X_DELTA_NAN])
        for i in range(53):
            if nan_mask & (1 << i):
                push_flag(F, F_DELTA_NAN, i)
        push_flag(F, F_DELTA_INVALID, 0)
        delta[:] = 0.0
    ax = finite_or(IO[X_AX], 0.0, F, F_AX_NAN)
    ay = finite_or(IO[X_AY], 0.0, F, F_AY_NAN)
    yaw = finite_or(IO[X_YAW], 0.0, F, F_YAW_NAN)
    steer = finite_or(IO[X_STEER], 0.0, F, F_STEER_NAN)
    if IO[X_WHEELS_OK] == 0.0:
        push_flag(F, F_WHEELS_INVALID, 0)
    return dt, pedal, throttle, cut, ax, ay, yaw, steer


@njit(cache=True)
def abs_tick(P, S, IO, F, fb, ib):
    """One ABS period (see the module docstring); returns the flag count."""
    F[0] = 0
    delta = np.empty(4)
    dt, pedal, throttle, cut, ax, ay, yaw, steer = _inputs(P, IO, F, delta)
    wheels = IO[X_WHEELS:X_WHEELS + 4]
    v_ref, f = speed.speed_update(P[P_SPEED:P_LOADS], S[S_SPEED:S_MOD], wheels, yaw, ax, steer, dt)
    for i in range(4):
        if f & (1 << i):
            push_flag(F, F_WHEEL_NAN, i)
    if f & speed.AX_ONLY:
        push_flag(F, F_AX_ONLY, 0)
    fz = IO[O_LOADS:O_LOADS + 4]
    loads.loads_into(ax, ay, P[P_LOADS:P_MOD], fz)
    req = IO[O_REQUESTED:O_REQUESTED + 4]
    driver_torques_into(pedal, fz, P[PEDAL_TORQUE], req)
    add_corrective_into(req, delta)
    max_torque = P[MAX_TORQUE:MAX_TORQUE + 4]
    capped = cap_torques_into(req, fz, P[MU_LOCK], P[WHEEL_RADIUS], max_torque)
    for i in range(4):
        if capped & (1 << i):
            push_flag(F, F_CAPPED, i)
    slip = IO[O_SLIP:O_SLIP + 4]
    if P[USE_TRUE_SLIP] != 0.0 and IO[X_HAS_TRUE_SLIP] != 0.0:
        slip[:] = IO[X_TRUE_SLIP:X_TRUE_SLIP + 4]
    else:
        if P[USE_TRUE_SLIP] != 0.0:
            push_flag(F, F_TRUE_SLIP_MISSING, 0)
        wheel_slip_into(wheels, v_ref, yaw, steer, P[WHEEL_RADIUS], P[HALF_TRACKS:HALF_TRACKS + 4], slip)
    demand = np.empty(4)
    for i in range(4):
        demand[i] = req[i] / max_torque[i]
    mflags = np.empty(4, dtype=np.int64)
    st_mod = S[S_MOD:N_S]
    modulator_step(P[P_MOD:P_OWN], st_mod, fb, ib, demand, slip, v_ref, dt, mflags)
    for i in range(4):
        for bit in (fuzzy.FLAG_SATURATED, fuzzy.FLAG_NAN, fuzzy.FLAG_NO_RULE):
            if mflags[i] & bit:
                push_flag(F, F_MODULATOR, 8 * i + bit)
        k = st_mod[mod_.K + i]
        IO[O_FACTOR + i] = k
        IO[O_TORQUE + i] = k * req[i]
        IO[O_SLIP_RATE + i] = st_mod[mod_.SLIP_RATE + i]
    IO[O_THROTTLE] = throttle * (1.0 - cut / 100.0)
    IO[O_V_REF] = v_ref
    return F[0]


def _brake_delta(esp_command):
    """``esp_command.brake_delta`` as floats (NaN where not a number), None if it is missing or
    not a sequence."""
    try:
        bd = esp_command.brake_delta
    except AttributeError:
        return None
    try:
        return tuple(map(float, bd))
    except (TypeError, ValueError):
        try:
            return tuple(as_float(d) for d in bd)
        except TypeError:
            return None


class Abs:
    def __init__(self, cfg=None):
        cfg = load_config() if cfg is None else cfg
        self.cfg = cfg
        veh, br, mod = cfg["vehicle"], cfg["brakes"], cfg["modulator"]
        self.r = float(veh["wheel_radius"])
        tf, tr = float(veh["track_front"]), float(veh["track_rear"])
        self.half_tracks = (0.5 * tf, 0.5 * tf, 0.5 * tr, 0.5 * tr)
        self.load_params = LoadParams.from_vehicle(veh)
        self.pedal_torque = float(br["pedal_torque"])
        self.max_torque = [float(t) for t in br["max_torque"]]
        if len(self.max_torque) != 4:
            raise ValueError(f"brakes.max_torque: four values (FL, FR, RL, RR), got {len(self.max_torque)}")
        self.mu_lock = float(br["mu_lock"])
        self.use_true_slip = bool(mod.get("use_true_slip", False))
        self.dt_nominal = float(mod.get("dt_nominal", 0.005))
        self._S = np.zeros(N_S)
        self._io = np.zeros(N_IO)
        self._F = flag_buffer()
        self.speed = SpeedEstimator(self.r, tf, tr, mod["accel_tolerance"], mod["accel_select"],
                                    state=self._S[S_SPEED:S_MOD])
        self.modulator = BrakeModulator(cfg["fuzzy"]["modulator"], mod["rate_gain"],
                                        mod.get("factor_min", 0.0), mod["slip_rate_tau"],
                                        mod["v_min"], state=self._S[S_MOD:N_S])
        self._P = np.concatenate([self.speed.params, self.load_params.array(), self.modulator.params,
                                  [self.pedal_torque, *self.max_torque, self.mu_lock, self.r, *self.half_tracks,
                                   float(self.use_true_slip), self.dt_nominal]]).astype(np.float64)
        assert self._P.size == N_P
        self._diag = AbsDiagnostics()
        self._flags = None        # the last period's flags, while its diagnostics are not built

    @classmethod
    def from_yaml(cls, path=DEFAULT_CONFIG):
        return cls(load_config(path))

    @property
    def diagnostics(self):
        """The last period's :class:`AbsDiagnostics` (built on first read)."""
        if self._flags is not None:
            o = self._io
            self._diag = AbsDiagnostics(v_ref=float(o[O_V_REF]), slip=tuple(o[O_SLIP:O_SLIP + 4].tolist()),
                                        slip_rate=tuple(o[O_SLIP_RATE:O_SLIP_RATE + 4].tolist()),
                                        loads=tuple(o[O_LOADS:O_LOADS + 4].tolist()),
                                        factor=tuple(o[O_FACTOR:O_FACTOR + 4].tolist()),
                                        requested=tuple(o[O_REQUESTED:O_REQUESTED + 4].tolist()), flags=self._flags)
            self._flags = None
        return self._diag

    def reset(self):
        self.speed.reset()
        self.modulator.reset()

    def _load_inputs(self, sensors, driver, esp_command, dt, true_slip):
        """The period's inputs into IO (floats; NaN where a value is not a number)."""
        delta = _brake_delta(esp_command)
        if delta is not None and len(delta) == 4:
            delta_ok, delta_nan = True, 0
        else:
            delta_ok = False
            delta_nan = sum(1 << i for i, d in enumerate(delta or ()) if i < 53 and not math.isfinite(d))
            delta = (0.0,) * 4
        w, ok = wheel_speeds(sensors.wheel_speeds)
        slip = (0.0,) * 4
        if true_slip is not None and self.use_true_slip:
            slip = tuple(float(s) for s in true_slip)
        x = (dt, driver.brake_pedal, driver.throttle, getattr(esp_command, "engine_torque_cut", 0.0), *delta,
             delta_ok, delta_nan, sensors.ax, sensors.ay, sensors.yaw_rate, sensors.road_wheel_angle, *w, ok,
             *slip, true_slip is not None)
        try:
            self._io[:N_IN] = x
        except (TypeError, ValueError):
            self._io[:N_IN] = [as_float(v) for v in x]

    def step(self, sensors, driver, esp_command, dt, true_slip=None):
        """Brake torque per wheel (N m) and throttle for the plant; never raises.

        ``true_slip`` (ground truth, [4]) is used only if ``use_true_slip`` is set.
        """
        self._load_inputs(sensors, driver, esp_command, dt, true_slip)
        abs_tick(self._P, self._S, self._io, self._F, self.modulator.fis.fb, self.modulator.fis.ib)
        self._flags = flags = FLAGS.as_tuple(self._F)
        out = self._io[O_TORQUE:O_THROTTLE + 1].tolist()
        return Actuators(tuple(out[:4]), out[4], flags)   # positional: half the cost of keywords
