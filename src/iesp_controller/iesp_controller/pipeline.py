"""The shared pipeline of the shipped stability controllers (paper Figure 10).

input checks -> speed estimate -> reference (eq. 9-14) -> slip-angle estimate -> errors
(eq. 15-17) -> ``_control`` (the only part a controller changes) -> saturation -> dispenser
(eq. 18-22). ``iesp.Iesp`` (fuzzy, the paper's), ``NoControl`` (here) and ``linear_esc.LinearEsc``
differ only in ``_control``; a plug-in controller may subclass ``StabilityController`` the same
way, or implement ``iesp_common.controllers.Controller`` from scratch.

Never raises in ``step``: NaN/inf sensor values are replaced (yaw rate, a_y -> the command is
zeroed: no corrective brake and no torque cut from an invalid input), NaN steering falls back
to the measured road-wheel angle then 0, an invalid dt to the nominal period; every
substitution is named in ``diagnostics.flags``.

Compiled with numba. The stages before the control law are one kernel (:func:`pre`), those after
it another (:func:`post`); a shipped controller fuses them with its compiled law into one kernel
per tick (``iesp.iesp_tick``, ``linear_esc.linear_tick``, :func:`none_tick`), set as its class's
``_tick`` beside its ``_control``. A subclass whose ``_control`` is its own (a plug-in, in
Python) runs ``pre``, its ``_control`` and ``post``: the same stages, two compiled calls. The
kernels work on vectors that the controller builds once: ``P`` (parameters: the blocks of the
speed estimator, loads, reference, beta estimator, fault detector, the pipeline's own, then the
law's), ``S`` (state), ``IO`` (one tick's inputs, written by :meth:`StabilityController.step`,
and outputs), ``F`` (flags as codes, named by :data:`FLAG_TEXT`) and the law's fuzzy tables.
"""
import math

from numba import njit
import numpy as np

from iesp_common import fuzzy, loads, speed
from iesp_common.config import config_file, merge_yaml, read_yaml
from iesp_common.loads import LoadParams
from iesp_common.signals import EspCommand, EspDiagnostics
from iesp_common.speed import SpeedEstimator, pymax, pymin
from iesp_common.validate import FlagTable, as_float, finite_or, flag_buffer, push_flag, wheel_speeds
from iesp_common.wheels import RL, RR

from . import estimator, fault as fault_mod, reference as reference_mod
from .dispenser import dispense_into
from .estimator import EstimatorParams, SlipAngleEstimator
from .fault import FaultParams, TyreFaultDetector, driven_wheels
from .reference import ReferenceParams

#: the hand calibration of the pipeline and the IESP (documented value by value)
DEFAULT_CONFIG = config_file("iesp_controller", "iesp.yaml")
#: the IESP's shipped calibration: ``iesp-calibrate campaigns/calibration/iesp.yaml``'s output
#: (every block; merged over iesp.yaml by ``Iesp.default_config_files``)
IESP_CALIBRATED = config_file("iesp_controller", "iesp_calibrated.yaml")

# -- parameter vector P: the stages' blocks, then the pipeline's own values, then the law's
P_SPEED = 0
P_LOADS = P_SPEED + speed.N_PARAMS
P_REF = P_LOADS + loads.N_PARAMS
P_EST = P_REF + reference_mod.N_PARAMS
P_FAULT = P_EST + estimator.N_PARAMS
P_OWN = P_FAULT + fault_mod.N_PARAMS
DT_NOMINAL, DM_MAX, TRACK_FRONT, TRACK_REAR, WHEEL_RADIUS, WHEEL_OUTLIER, BRAKE_GATE, HAS_FAULT = range(P_OWN, P_OWN + 8)
P_LAW = P_OWN + 8
# -- state vector S
S_SPEED = 0
S_BETA = S_SPEED + speed.N_STATE
S_FAULT = S_BETA + estimator.N_STATE
S_LAST_BRAKE = S_FAULT + fault_mod.N_STATE
S_LAW = S_LAST_BRAKE + 4
N_LAW_STATE = 8
# -- IO vector: the tick's inputs, then its outputs (EspCommand's and EspDiagnostics' values in
# the order step reads them), then what the law and post need
X_DT, X_YAW, X_AY, X_AX, X_STEER_MEAS, X_STEER_CMD, X_PEDAL, X_WHEELS, X_WHEELS_OK = 0, 1, 2, 3, 4, 5, 6, 7, 11
N_IN = 12
O_BRAKE, O_CUT, O_DM, O_BETA, O_BETA_REF, O_PSI_REF, O_PSI_LIMIT, O_PSI_TARGET, O_E_BETA, O_E_PSI, O_LIMIT, O_V = \
    12, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26
O_DT, O_FAULT, O_AX, O_AY = 27, 28, 29, 30
# the diagnostic truth (``step(..., truth=iesp_common.signals.Truth)``, in-process only): T_ON 1
# replaces the estimated speed, slip angle and faulty wheel by T_V, T_BETA, T_WHEEL (-1: none)
T_ON, T_BETA, T_V, T_WHEEL = 31, 32, 33, 34
N_IO = 35
# step builds EspDiagnostics positionally from IO[O_BETA:O_V + 1], then delta_m_yaw, cut, flags
assert tuple(EspDiagnostics.__dataclass_fields__) == (
    "beta_est", "beta_ref", "psi_dot_ref", "psi_dot_limit", "psi_dot_target", "e_beta", "e_psi_dot", "limit",
    "v_est", "delta_m_yaw", "engine_torque_cut", "flags")
# -- pre's verdict
ZEROED, LOW_SPEED, CONTROL = 0, 1, 2
# -- flags: F[0] = count, then (code, argument) pairs; the text of a code, {} = its argument
FLAG_TEXT = ("dt_nan", "dt_nonpositive", "yaw_rate_nan", "ay_nan", "ax_nan", "road_wheel_angle_meas_nan",
             "road_wheel_angle_cmd_nan", "wheel_speeds_invalid", "brake_pedal_nan", "tyre_fault_{}",
             "wheel_{}_rejected", "command_zeroed", "wheel_speed_{}_nan", "speed_from_ax_only", "low_speed",
             "beta_saturated", "delta_m_yaw_saturated", "delta_m_yaw_fis_{}", "torque_cut_fis_{}")
(F_DT_NAN, F_DT_NONPOSITIVE, F_YAW_NAN, F_AY_NAN, F_AX_NAN, F_STEER_MEAS_NAN, F_STEER_CMD_NAN, F_WHEELS_INVALID,
 F_PEDAL_NAN, F_TYRE_FAULT, F_WHEEL_REJECTED, F_COMMAND_ZEROED, F_WHEEL_NAN, F_AX_ONLY, F_LOW_SPEED,
 F_BETA_SATURATED, F_DM_SATURATED, F_DM_FIS, F_CUT_FIS) = range(len(FLAG_TEXT))


def load_config(path=DEFAULT_CONFIG):
    return read_yaml(path)


@njit(cache=True)
def push_fis_flags(F, code, f):
    """The flags of a fuzzy evaluation, in ``fuzzy.FLAG_NAMES`` order, under ``code``."""
    for bit in (fuzzy.FLAG_SATURATED, fuzzy.FLAG_NAN, fuzzy.FLAG_NO_RULE):
        if f & bit:
            push_flag(F, code, bit)


@njit(cache=True)
def dead_band(e, db):
    """Soft threshold: 0 inside +-db, e shifted towards 0 by db outside (continuous, no step)."""
    return math.copysign(abs(e) - db, e) if abs(e) > db else 0.0


@njit(cache=True)
def reject_outlier(wheels, wheel_outlier, F):
    """Leave out of the speed estimate (as NaN) a wheel whose spin rate is more than
    ``wheel_outlier`` (relative) below the median of the others: a locked or burst wheel must
    not drag the reference speed (and with it beta and the references) to zero. At most one
    wheel is left out; none below 1 rad/s median."""
    good = np.empty(4)
    if speed.sort_non_nan(wheels, good) < 4:
        return
    med = 0.5 * (good[1] + good[2])
    if med < 1.0:
        return
    i = 0
    for j in range(1, 4):
        if wheels[j] < wheels[i]:
            i = j
    if wheels[i] < (1.0 - wheel_outlier) * med:
        push_flag(F, F_WHEEL_REJECTED, i)
        wheels[i] = math.nan


@njit(cache=True)
def pre(P, S, IO, F):
    """The stages before the control law: input checks, tyre-fault detector, outlier rejection,
    speed estimate, reference (eq. 9-14), beta estimate, errors (eq. 15-16); returns ZEROED
    (invalid yaw rate or a_y: command nothing), LOW_SPEED or CONTROL. Resets the flags. With
    IO[T_ON] set (the diagnostic truth), T_WHEEL replaces the fault detector's verdict (which is
    not run), T_V the speed estimate and T_BETA the beta estimate, after their updates."""
    F[0] = 0
    dt = finite_or(IO[X_DT], P[DT_NOMINAL], F, F_DT_NAN)
    if dt <= 0.0:
        push_flag(F, F_DT_NONPOSITIVE, 0)
        dt = P[DT_NOMINAL]
    yaw = finite_or(IO[X_YAW], math.nan, F, F_YAW_NAN)
    ay = finite_or(IO[X_AY], math.nan, F, F_AY_NAN)
    ax = finite_or(IO[X_AX], 0.0, F, F_AX_NAN)
    steer_meas = finite_or(IO[X_STEER_MEAS], 0.0, F, F_STEER_MEAS_NAN)
    steer = finite_or(IO[X_STEER_CMD], steer_meas, F, F_STEER_CMD_NAN)
    if IO[X_WHEELS_OK] == 0.0:
        push_flag(F, F_WHEELS_INVALID, 0)
    wheels = IO[X_WHEELS:X_WHEELS + 4].copy()
    p_speed, s_speed = P[P_SPEED:P_LOADS], S[S_SPEED:S_BETA]
    faulty = -1
    truth = IO[T_ON] != 0.0
    if truth and P[HAS_FAULT] != 0.0:   # the true burst wheel replaces the detector's verdict
        faulty = int(IO[T_WHEEL]) if 0.0 <= IO[T_WHEEL] <= 3.0 else -1   # anything else: no burst
        if faulty >= 0:
            push_flag(F, F_TYRE_FAULT, faulty)
            wheels[faulty] = math.nan
    elif P[HAS_FAULT] != 0.0 and math.isfinite(yaw):
        pedal = finite_or(IO[X_PEDAL], 0.0, F, F_PEDAL_NAN)
        braked = 0
        for i in range(4):
            if pedal > 0.0 or abs(S[S_LAST_BRAKE + i]) > P[BRAKE_GATE]:
                braked |= 1 << i
        faulty = fault_mod.fault_update(P[P_FAULT:P_OWN], S[S_FAULT:S_LAST_BRAKE], wheels, yaw, ax, steer_meas,
                                        s_speed[speed.V], s_speed[speed.HAS_V] != 0.0, dt, braked)
        if faulty >= 0:   # a burst / flat tyre's wheel says nothing about the car's speed
            push_flag(F, F_TYRE_FAULT, faulty)
            wheels[faulty] = math.nan
    if not math.isnan(P[WHEEL_OUTLIER]) and faulty < 0:
        reject_outlier(wheels, P[WHEEL_OUTLIER], F)
    IO[O_FAULT] = 1.0 if faulty >= 0 else 0.0
    if math.isnan(yaw) or math.isnan(ay):
        # no meaningful estimate or error: hold the estimators, command nothing
        IO[O_V] = s_speed[speed.V] if s_speed[speed.HAS_V] != 0.0 else 0.0
        IO[O_BETA] = S[S_BETA]
        push_flag(F, F_COMMAND_ZEROED, 0)
        return ZEROED
    v, f = speed.speed_update(p_speed, s_speed, wheels, yaw, ax, steer_meas, dt)
    if truth:
        v = IO[T_V]
    for i in range(4):
        if f & (1 << i):
            push_flag(F, F_WHEEL_NAN, i)
    if f & speed.AX_ONLY:
        push_flag(F, F_AX_ONLY, 0)
    p_ref = P[P_REF:P_EST]
    kin, psi_ref, psi_lim, target, beta_ref, limit = reference_mod.reference_values(steer, v, p_ref, faulty >= 0)
    beta, f = estimator.beta_update(P[P_EST:P_FAULT], S[S_BETA:S_FAULT], v, yaw, ax, ay, dt,
                                    faulty == RL or faulty == RR)
    if truth:
        beta = IO[T_BETA]
    if f & estimator.LOW_SPEED:
        push_flag(F, F_LOW_SPEED, 0)
    if f & estimator.BETA_SATURATED:
        push_flag(F, F_BETA_SATURATED, 0)
    IO[O_BETA], IO[O_BETA_REF], IO[O_PSI_REF], IO[O_PSI_LIMIT], IO[O_PSI_TARGET] = beta, beta_ref, psi_ref, psi_lim, target
    IO[O_E_BETA] = beta - beta_ref                    # eq. 15
    IO[O_E_PSI] = yaw - target                        # eq. 16
    IO[O_LIMIT], IO[O_V], IO[O_DT], IO[O_AX], IO[O_AY] = limit, v, dt, ax, ay
    if v < p_ref[reference_mod.V_MIN]:
        if not f & estimator.LOW_SPEED:
            push_flag(F, F_LOW_SPEED, 0)
        return LOW_SPEED
    return CONTROL


@njit(cache=True)
def post(P, S, IO, F, dm, cut):
    """The stages after the control law: saturation, dispenser (eq. 18-22) on the loads (eq. 4-8);
    appends to the flags; returns their count."""
    if abs(dm) > P[DM_MAX]:
        push_flag(F, F_DM_SATURATED, 0)
        dm = math.copysign(P[DM_MAX], dm)
    cut = pymin(pymax(cut, 0.0), 100.0)
    brake = IO[O_BRAKE:O_BRAKE + 4]
    if dm != 0.0:
        fz = np.empty(4)
        loads.loads_into(IO[O_AX], IO[O_AY], P[P_LOADS:P_REF], fz)
        dispense_into(dm, fz, P[TRACK_FRONT], P[TRACK_REAR], P[WHEEL_RADIUS], brake)
    else:
        brake[:] = 0.0
    S[S_LAST_BRAKE:S_LAST_BRAKE + 4] = brake
    IO[O_CUT] = cut
    IO[O_DM] = dm
    return F[0]


@njit(cache=True)
def none_tick(P, S, IO, F, FF, FI):
    """One period of :class:`NoControl` (no law: 0 N m, no cut)."""
    if pre(P, S, IO, F) == ZEROED:
        return F[0]
    return post(P, S, IO, F, 0.0, 0.0)


FLAGS = FlagTable(FLAG_TEXT, lambda code, a: fuzzy.FLAG_NAMES.get(a) if code in (F_DM_FIS, F_CUT_FIS) else a)
flag_strings = FLAGS.strings
flag_tuple = FLAGS.as_tuple


class StabilityController:
    """Shared pipeline; subclasses implement ``_control``. ``cfg``: the calibration (the blocks
    of ``config/iesp.yaml``); None: the class's ``default_config_files`` merged (its shipped
    calibration)."""
    name = "base"
    #: ``step`` takes ``truth=`` (the in-process diagnostic mode; ``iesp_common.controllers.supports_truth``)
    supports_truth = True
    #: the calibration files of ``cfg=None``, merged block by block in order
    #: (iesp_common.controllers.calibration merges a user's over them)
    default_config_files = (DEFAULT_CONFIG,)

    def __init__(self, cfg=None):
        cfg = merge_yaml(type(self).default_config_files) if cfg is None else cfg
        self.cfg = cfg
        veh = cfg["vehicle"]
        self.track_front = float(veh["track_front"])
        self.track_rear = float(veh["track_rear"])
        self.wheel_radius = float(veh["wheel_radius"])
        self.dt_nominal = float(cfg.get("control", {}).get("dt_nominal", 0.005))
        self.dm_max = float(cfg.get("control", {}).get("delta_m_yaw_max", 5000.0))
        self.ref_params = ReferenceParams.from_config(cfg)
        self.load_params = LoadParams.from_vehicle(veh)
        e = cfg["estimator"]
        self._S = np.zeros(S_LAW + N_LAW_STATE)
        self._io = np.zeros(N_IO)
        self._F = flag_buffer()
        self.speed = SpeedEstimator(self.wheel_radius, self.track_front, self.track_rear,
                                    e["accel_tolerance"], e["accel_select"], state=self._S[S_SPEED:S_BETA])
        self.beta_est = SlipAngleEstimator(EstimatorParams.from_config(cfg), state=self._S[S_BETA:S_FAULT])
        wo = e.get("wheel_outlier")
        self.wheel_outlier = None if wo is None else float(wo)
        fd = cfg.get("fault_detector")
        self.fault = None if fd is None else TyreFaultDetector(
            FaultParams.from_config(cfg), self.wheel_radius, self.track_front, self.track_rear,
            driven_wheels(cfg), state=self._S[S_FAULT:S_LAST_BRAKE])
        fault_params = (self.fault.params if self.fault is not None
                        else TyreFaultDetector(FaultParams(), self.wheel_radius, self.track_front, self.track_rear).params)
        self.brake_gate = float((fd or {}).get("brake_gate", 20.0))
        self._P = np.concatenate([
            self.speed.params, self.load_params.array(), self.ref_params.array(), self.beta_est.params,
            fault_params, [self.dt_nominal, self.dm_max, self.track_front, self.track_rear, self.wheel_radius,
                           math.nan if wo is None else self.wheel_outlier, self.brake_gate,
                           0.0 if self.fault is None else 1.0]]).astype(np.float64)
        assert self._P.size == P_LAW
        self._FF, self._FI = fuzzy.pack_tables(())
        self._F_law = np.zeros_like(self._F)     # the flags of a compiled _control called from Python
        # the fused kernel of the class whose _control this object runs; None: a Python _control
        self._fused = next(c for c in type(self).__mro__ if "_control" in c.__dict__).__dict__.get("_tick")

    def _set_law(self, params, tables=()):
        """The law's parameters (appended to P) and fuzzy systems (for the fused kernel)."""
        self._P = np.concatenate([self._P[:P_LAW], np.asarray(params, dtype=np.float64)])
        self._FF, self._FI = fuzzy.pack_tables(tables)

    def _compiled_control(self, law, *args):
        """``_control`` of a shipped controller called from Python (a plug-in's ``super()._control``):
        its compiled ``law(P, S, F, FF, FI, *args)``, the flags appended to ``flags`` (the last arg)."""
        *args, flags = args
        F = self._F_law
        F[0] = 0
        dm, cut = law(self._P, self._S, F, self._FF, self._FI, *args)
        flags.extend(flag_strings(F))
        return dm, cut

    @property
    def fault_latched(self):
        """A tyre fault is latched (set by ``step`` before ``_control``)."""
        return bool(self._io[O_FAULT])

    @classmethod
    def from_yaml(cls, path=DEFAULT_CONFIG, **kw):
        return cls(load_config(path), **kw)

    def reset(self):
        self.speed.reset()
        self.beta_est.reset()
        self._S[S_LAST_BRAKE:] = 0.0
        self._io[O_FAULT] = 0.0
        if self.fault is not None:
            self.fault.reset()

    def _control(self, e_beta, e_psi_dot, limit, dt, flags):
        """Corrective yaw moment (N m, CCW +) and engine torque cut (%)."""
        raise NotImplementedError

    def _load_inputs(self, sensors, driver, dt):
        """The tick's inputs into IO (floats; NaN where a value is not a number)."""
        w, ok = wheel_speeds(sensors.wheel_speeds)
        x = (dt, sensors.yaw_rate, sensors.ay, sensors.ax, sensors.road_wheel_angle, driver.road_wheel_angle,
             driver.brake_pedal, *w, ok)
        try:
            self._io[:N_IN] = x
        except (TypeError, ValueError):
            self._io[:N_IN] = [as_float(v) for v in x]

    def step(self, sensors, driver, dt, truth=None):
        """One control period: ``(EspCommand, EspDiagnostics)``; never raises. ``truth``
        (``iesp_common.signals.Truth``, the in-process diagnostic mode): its speed, slip angle and
        burst wheel replace the estimates (the burst wheel only in a pipeline with a fault detector),
        in the compiled stages; the diagnostics' ``v_est`` and ``beta_est`` are then the true values."""
        self._load_inputs(sensors, driver, dt)
        io, F = self._io, self._F
        if truth is None:
            io[T_ON] = 0.0
        else:
            io[T_ON:T_WHEEL + 1] = (1.0, as_float(truth.beta), as_float(truth.speed), float(int(truth.burst_wheel)))
        if self._fused is not None:
            n = self._fused(self._P, self._S, io, F, self._FF, self._FI)
            status = ZEROED if n and F[2 * n - 1] == F_COMMAND_ZEROED else CONTROL  # zeroed: its flag last
            flags = flag_tuple(F)
        else:
            status = pre(self._P, self._S, io, F)
            flags = flag_strings(F)
            if status != ZEROED:
                if status == CONTROL:
                    dm, cut = self._control(float(io[O_E_BETA]), float(io[O_E_PSI]), float(io[O_LIMIT]),
                                            float(io[O_DT]), flags)
                else:
                    dm, cut = 0.0, 0.0
                n0 = int(F[0])
                post(self._P, self._S, io, F, as_float(dm), as_float(cut))
                flags += flag_strings(F, n0)
        if status == ZEROED:
            return EspCommand(), EspDiagnostics(v_est=float(io[O_V]), beta_est=float(io[O_BETA]), flags=tuple(flags))
        out = io[O_BRAKE:O_V + 1].tolist()
        cut, dm = out[4], out[5]
        # positional (half the cost of keywords): IO holds beta_est .. v_est in EspDiagnostics' field order
        return (EspCommand(tuple(out[:4]), cut, dm),
                EspDiagnostics(*out[6:], dm, cut, tuple(flags)))


class NoControl(StabilityController):
    """No stability control: zero corrective brake, zero torque cut (diagnostics still filled)."""
    name = "none"
    _tick = staticmethod(none_tick)

    def _control(self, e_beta, e_psi_dot, limit, dt, flags):
        return 0.0, 0.0
