"""Scenario events on the plant: what a burst, a friction patch or a side-wind gust does to the car.

An event is described by an ``iesp_common.events.EventSpec`` (type, trigger, wheels, numeric
parameters), the same for every type from the scenario file to the plant. ``EVENT_TYPES`` maps each
type name to its handler class here (the sensor faults' in ``sensor_faults``, registered at the end
of this module); ``Vehicle.add_event(spec)`` builds the handler (which checks
the parameters in Python: ``EventError`` naming the event, field and value) and appends its row
(``Event.row``: type code, trigger, start state, the kernel's parameters) to the vehicle's event
table. At every evaluation of the forces (every substep) the compiled plant calls ``apply_events``:
it resets the environment (an array, ``ENV_*`` layout; ``Environment`` is its Python view), starts
the events whose trigger is reached and runs the ``KERNEL`` of each started one (an njit function
``KERNEL(p, t0, s0, t, s, env)`` of its parameters ``p``, its start time and distance, the current
time and distance), which writes its share of the environment. The scenario schema of each type
(``iesp_scenario``) is generated from the handler's ``PARAMS`` and ``WHEELS``: adding an event type
is one handler class with its kernel, registered with ``@event_type``, and its test. A parameter
that names one of a few things (the sensor of a fault) is a ``Choice``: a name in the scenario file,
its index as the float the spec and the message carry.

Events that act on what the sensors read rather than on the car (the ``sensor_faults.SensorFault``
types) have a kernel that writes nothing: the event table records when they start, and the plant's
sensor model (``sensors.SensorModel.measure``) applies them to each sample.

Triggers (``EventSpec.trigger``): ``time`` starts the event at the simulated time ``at`` exactly;
``position`` at the first evaluation at which the distance travelled by the centre of gravity
(``Vehicle.distance``, integrated each step) has reached ``at``.
"""
from __future__ import annotations

import math

import numpy as np
from numba import literal_unroll, njit

from iesp_common import limits
from iesp_common.events import POSITION, TIME, EventSpec
from iesp_common.limits import Range
from iesp_common.wheels import N_WHEELS, WHEEL_NAMES

#: the wheels an event type takes: exactly one, one or more, or none (it acts on the body)
ONE_WHEEL, SOME_WHEELS, NO_WHEEL = "one", "some", "none"
#: when an event may start
EVENT_TIME = Range(0.0, 1e6, "s")
EVENT_POSITION = Range(0.0, 1e7, "m")
TRIGGER_RANGES = {TIME: EVENT_TIME, POSITION: EVENT_POSITION}


class EventError(ValueError):
    """An event that cannot be applied: message ``event <type>: field '<name>' = <value>: <why>``
    (``field``, ``value``, ``why`` also as attributes; ``index``: its place in a list checked by
    ``check_events``)."""

    def __init__(self, text, field=None, value=None, why=None):
        super().__init__(text)
        self.field, self.value, self.why, self.index = field, value, why, None


class Param:
    """One numeric parameter of an event type: its range (with the unit), meaning and default
    (None: required)."""
    __slots__ = ("range", "description", "default")

    def __init__(self, range_: Range, description: str, default: float | None = None):
        self.range, self.description, self.default = range_, description, default

    def problem(self, v) -> str | None:
        """Why ``v`` (a float of ``EventSpec.params``) is no value of this parameter (None: it is)."""
        return None if v in self.range else f"must be in {self.range.text()}"

    def encode(self, v) -> float:
        """The float ``EventSpec.params`` carries for the scenario file's value ``v``."""
        return v


class Choice(Param):
    """A parameter that names one of ``names`` (a sensor, a reading): the scenario file gives the
    name, ``EventSpec.params`` and the ``ScenarioEvents`` message carry its index (0, 1, ...) as a
    float, the handler reads the index (``Event.p``) and the name (``Event.name_of``)."""
    __slots__ = ("names",)

    def __init__(self, names, description: str, default: str | None = None):
        self.names = tuple(names)
        super().__init__(Range(0.0, len(self.names) - 1.0), description,
                         None if default is None else float(self.names.index(default)))

    def problem(self, v) -> str | None:
        if v in self.range and float(v) == int(v):
            return None
        return "must be the index of one of " + ", ".join(f"{i} ({n})" for i, n in enumerate(self.names))

    def encode(self, v) -> float:
        return float(self.names.index(v))


# --- the environment: what the events impose on the car at one instant, a float64 array read by the
# compiled forces (``model``); reset to the undisturbed values before the events write their shares
ENV_INFLATION = 0        # [4] 1 inflated ... 0 fully deflated
ENV_MU_SCALE = 4         # [4] road friction under each wheel / the road's
ENV_BURST_MU_LONG = 8    # [4] mu_long of a deflating tyre (0: never burst)
ENV_BURST_MU_TRASV = 12  # [4] mu_trasv of a deflating tyre
ENV_WIND_Y = 16          # N, lateral force at the centre of gravity, yaw frame (+ left)
ENV_WIND_MZ = 17         # N m, yaw moment (+ counter-clockwise)
ENV_WIND = 18            # 1.0: a wind force acts (else the forces are left untouched: no + 0.0)
ENV_SIZE = 19


@njit(cache=True)
def clear_env(env):
    """The undisturbed environment (the burst friction is kept: it is read only below inflation 1)."""
    for i in range(N_WHEELS):
        env[ENV_INFLATION + i] = 1.0
        env[ENV_MU_SCALE + i] = 1.0
    env[ENV_WIND_Y] = 0.0
    env[ENV_WIND_MZ] = 0.0
    env[ENV_WIND] = 0.0


class Environment:
    """Python view of an environment array (``ENV_*`` layout): lists and floats, as the plant's
    ``env`` attribute reports them."""
    __slots__ = ("a",)

    def __init__(self, a):
        self.a = a

    @property
    def inflation(self):
        return self.a[ENV_INFLATION:ENV_INFLATION + N_WHEELS].tolist()

    @property
    def mu_scale(self):
        return self.a[ENV_MU_SCALE:ENV_MU_SCALE + N_WHEELS].tolist()

    @property
    def burst_mu(self):
        """(mu_long, mu_trasv) of each burst tyre, None for a tyre that has not burst."""
        a = self.a.tolist()
        return [(a[ENV_BURST_MU_LONG + i], a[ENV_BURST_MU_TRASV + i]) if a[ENV_BURST_MU_LONG + i] > 0.0 else None
                for i in range(N_WHEELS)]

    @property
    def wind_y(self):
        return float(self.a[ENV_WIND_Y])

    @property
    def wind_mz(self):
        return float(self.a[ENV_WIND_MZ])

    @property
    def wind(self):
        return bool(self.a[ENV_WIND])


# --- the event table: one float64 row per event, in the order added
EV_CODE, EV_TRIGGER, EV_AT, EV_STARTED, EV_T0, EV_S0 = range(6)   # type code, 0 time / 1 position, ...
EV_P = 6                 # the kernel's parameters start here
EV_MAX_PARAMS = 10
EV_WIDTH = EV_P + EV_MAX_PARAMS
TRIGGER_CODES = {TIME: 0.0, POSITION: 1.0}

#: the kernels of the registered types, indexed by ``Event.CODE`` (read by ``apply_events`` when
#: it is compiled: register every type at import)
EVENT_KERNELS = ()


@njit
def apply_events(ev, env, t, s):
    """The environment the events of the table ``ev`` impose at time ``t`` and travelled distance
    ``s``; starts the events whose trigger is reached (time ``at`` exactly: t0 = at; the distance
    at the first evaluation past ``at``: s0 = at). Nothing is touched without events."""
    if ev.shape[0] == 0:
        return
    clear_env(env)
    for e in range(ev.shape[0]):
        row = ev[e]
        if row[EV_STARTED] == 0.0:
            if row[EV_TRIGGER] == 0.0:
                if t < row[EV_AT]:
                    continue
                row[EV_T0] = row[EV_AT]
                row[EV_S0] = s
            else:
                if s < row[EV_AT]:
                    continue
                row[EV_T0] = t
                row[EV_S0] = row[EV_AT]
            row[EV_STARTED] = 1.0
        code = int(row[EV_CODE])
        p = row[EV_P:]
        j = 0
        for kernel in literal_unroll(EVENT_KERNELS):
            if j == code:
                kernel(p, row[EV_T0], row[EV_S0], t, s, env)
            j += 1


EVENT_TYPES: dict = {}


def event_type(name: str):
    """Class decorator: register an event handler under ``name`` (the scenario's ``type``) and its
    ``KERNEL`` under the next type code."""
    def register(cls):
        global EVENT_KERNELS
        cls.NAME = name
        if name not in EVENT_TYPES:
            cls.CODE = len(EVENT_KERNELS)
            EVENT_KERNELS = EVENT_KERNELS + (cls.KERNEL,)
        else:
            cls.CODE = EVENT_TYPES[name].CODE
            EVENT_KERNELS = EVENT_KERNELS[:cls.CODE] + (cls.KERNEL,) + EVENT_KERNELS[cls.CODE + 1:]
        EVENT_TYPES[name] = cls
        return cls
    return register


class Event:
    """Base of the handlers. Subclasses set ``PARAMS`` (name -> Param), ``WHEELS`` and ``KERNEL``
    (an njit function ``apply(p, t0, s0, t, s, env)``); ``bind`` adds rules between
    parameters or against the vehicle and keeps what the kernel needs of it, ``kernel_params`` hands
    it over (default: the ``PARAMS`` values in their order)."""
    NAME = ""
    CODE = -1
    PARAMS: dict = {}
    WHEELS = NO_WHEEL
    KERNEL = None

    def __init__(self, spec: EventSpec, vehicle):
        self.spec = spec
        self.trigger, self.at = spec.trigger, spec.at
        self.wheels = tuple(i for i, on in enumerate(spec.wheels) if on)
        r = TRIGGER_RANGES.get(spec.trigger)
        if r is None or spec.at not in r:
            self.fail(spec.trigger, spec.at, f"must be in {r.text()}" if r else "unknown trigger")
        given = dict(spec.params)
        for name in given:
            if name not in self.PARAMS:
                self.fail(name, given[name], f"no parameter of {self.NAME} (known: {', '.join(self.PARAMS)})")
        self.p = {}
        for name, par in self.PARAMS.items():
            v = given.get(name, par.default)
            if v is None:
                self.fail(name, None, "missing")
            why = par.problem(v)
            if why:
                self.fail(name, v, why)
            self.p[name] = float(v)
        n = len(self.wheels)
        if self.WHEELS == ONE_WHEEL and n != 1:
            self.fail("wheels", spec.wheel_names, "must be exactly one wheel")
        if self.WHEELS == SOME_WHEELS and n == 0:
            self.fail("wheels", spec.wheel_names, "must be one or more of " + ", ".join(WHEEL_NAMES))
        if self.WHEELS == NO_WHEEL and n:
            self.fail("wheels", spec.wheel_names, "this event acts on the body: no wheels")
        why = self.bind(vehicle)
        if why:
            self.fail(*why)

    def name_of(self, param: str) -> str:
        """The name a ``Choice`` parameter's value stands for."""
        return self.PARAMS[param].names[int(self.p[param])]

    def describe(self) -> str:
        """Its parameters as a log line says them: ``sensor yaw_rate, rate 0.02, duration 10``."""
        return ", ".join(f"{k} {self.name_of(k) if isinstance(par, Choice) else format(self.p[k], 'g')}"
                         for k, par in self.PARAMS.items())

    def fail(self, field, value, why):
        raise EventError(f"event {self.NAME}: field '{field}' = {value!r}: {why}", field, value, why)

    def bind(self, vehicle):
        """(field, value, why) of a rule the parameters break (with each other or on
        ``vehicle``), or None."""
        return None

    def kernel_params(self) -> tuple:
        """The floats ``KERNEL`` reads as ``p`` (at most ``EV_MAX_PARAMS``)."""
        return tuple(self.p.values())

    def row(self) -> np.ndarray:
        """This event's row of the event table (not started)."""
        kp = self.kernel_params()
        r = np.zeros(EV_WIDTH)
        r[EV_CODE], r[EV_TRIGGER], r[EV_AT] = self.CODE, TRIGGER_CODES[self.trigger], self.at
        r[EV_P:EV_P + len(kp)] = kp
        return r


@njit(cache=True)
def burst_apply(p, t0, s0, t, s, env):
    """Burst kernel, p = (wheel, deflation_duration, mu_long_burst, mu_trasv_burst)."""
    i = int(p[0])
    dur = p[1]
    if t <= t0:
        iota = 1.0
    elif dur <= 0.0 or t >= t0 + dur:
        iota = 0.0
    else:
        iota = 1.0 - (t - t0) / dur
    env[ENV_INFLATION + i] = iota
    env[ENV_BURST_MU_LONG + i] = p[2]
    env[ENV_BURST_MU_TRASV + i] = p[3]


@event_type("burst")
class Burst(Event):
    """A tyre burst (paper section 2.1.1): the tyre's inflation falls linearly from 1 at the start
    to 0 after ``deflation_duration``; the deflated share of the load is carried by the deflated
    tyre's sliding friction (eq. 2) with the burst's friction coefficients."""
    WHEELS = ONE_WHEEL
    KERNEL = burst_apply
    PARAMS = {
        "deflation_duration": Param(limits.DEFLATION_DURATION, "time from the start to the fully deflated tyre "
                                    "(the paper: 3 s)", 3.0),
        "mu_long_burst": Param(limits.BURST_MU, "longitudinal friction coefficient of the deflated tyre"),
        "mu_trasv_burst": Param(limits.BURST_MU, "lateral friction coefficient of the deflated tyre"),
    }

    def bind(self, vehicle):
        for other in vehicle.events:
            if isinstance(other, Burst) and other.wheels == self.wheels:
                return "wheels", WHEEL_NAMES[self.wheels[0]], "that tyre has burst already (one burst per wheel)"
        return None

    def kernel_params(self):
        return (float(self.wheels[0]), self.p["deflation_duration"], self.p["mu_long_burst"], self.p["mu_trasv_burst"])


@njit(cache=True)
def friction_patch_apply(p, t0, s0, t, s, env):
    """Friction-patch kernel, p = (scale, length, on_FL..on_RR, offset_FL..offset_RR)."""
    d, length = s - s0, p[1]
    for i in range(N_WHEELS):
        if p[2 + i] != 0.0 and 0.0 <= d - p[2 + N_WHEELS + i] < length:
            env[ENV_MU_SCALE + i] *= p[0]


@event_type("friction_patch")
class FrictionPatch(Event):
    """A stretch of road of another friction under the chosen wheels (an ice patch, a mu-split):
    the front axle enters it at the trigger, the rear axle a wheelbase later; it spans ``length``
    m of travel. On it, every friction force of the tyre (inflated curves and the deflated tyre) is
    scaled by ``mu / road_mu``: the curves keep their shape (the road condition's), only their
    height changes. A patch lowers the friction (``mu`` at most the road's): a higher friction
    could break the explicit step's stability bound the plant checks for the road."""
    WHEELS = SOME_WHEELS
    KERNEL = friction_patch_apply
    PARAMS = {
        "mu": Param(limits.ROAD_MU, "peak friction coefficient on the patch, at most the road's"),
        "length": Param(Range(0.0, 1e7, "m", lo_open=True), "length of the patch along the travel"),
    }

    def bind(self, vehicle):
        if self.p["mu"] > vehicle.road_mu * (1.0 + 1e-12):
            return "mu", self.p["mu"], f"must be at most the road's mu = {vehicle.road_mu:g} (a patch lowers the friction)"
        P = vehicle.params
        self.scale = self.p["mu"] / vehicle.road_mu
        # distance the GC travels from the front axle's entry until this wheel enters
        self.offset = {i: (0.0 if i < 2 else P.lf + P.lr) for i in self.wheels}
        return None

    def kernel_params(self):
        on = tuple(1.0 if i in self.offset else 0.0 for i in range(N_WHEELS))
        off = tuple(self.offset.get(i, 0.0) for i in range(N_WHEELS))
        return (self.scale, self.p["length"]) + on + off


@njit(cache=True)
def gust_strength(duration, rise, tau):
    """The gust's profile in [0, 1] at ``tau`` s after its start (``SideWind.strength``)."""
    if tau < 0.0 or tau >= duration:
        return 0.0
    edge = duration - tau if duration - tau < tau else tau    # min(tau, duration - tau)
    return 1.0 if edge >= rise else 0.5 * (1.0 - math.cos(math.pi * edge / rise))


@njit(cache=True)
def side_wind_apply(p, t0, s0, t, s, env):
    """Side-wind kernel, p = (force, yaw_moment, duration, rise)."""
    a = gust_strength(p[2], p[3], t - t0)
    if a > 0.0:
        env[ENV_WIND_Y] += a * p[0]
        env[ENV_WIND_MZ] += a * p[1]
        env[ENV_WIND] = 1.0


@event_type("side_wind")
class SideWind(Event):
    """A side-wind gust: a lateral force at the centre of gravity and a yaw moment (yaw frame,
    ISO 8855: + = to the left / counter-clockwise) that rise with a half cosine over ``rise``,
    hold, and fall the same way to zero at ``duration`` (the gust shape of crosswind tests such as
    ISO 12021). The force acts at the centre of gravity (no roll moment); put the centre of
    pressure's lever arm into ``yaw_moment``."""
    WHEELS = NO_WHEEL
    KERNEL = side_wind_apply
    PARAMS = {
        "force": Param(Range(-1e5, 1e5, "N"), "lateral force at full strength, + = pushes to the left"),
        "yaw_moment": Param(Range(-1e6, 1e6, "N m"), "yaw moment at full strength, + = counter-clockwise", 0.0),
        "duration": Param(Range(0.0, 3600.0, "s", lo_open=True), "from the start to the end of the gust"),
        "rise": Param(Range(0.0, 1800.0, "s"), "rise (and fall) time of the half-cosine ramps", 0.0),
    }

    def bind(self, vehicle):
        if 2.0 * self.p["rise"] > self.p["duration"]:
            return "rise", self.p["rise"], f"must be at most half the duration ({self.p['duration']:g} s)"
        return None

    def strength(self, tau: float) -> float:
        """The gust's profile in [0, 1] at ``tau`` s after its start."""
        return gust_strength(self.p["duration"], self.p["rise"], float(tau))


def make_event(spec: EventSpec, vehicle) -> Event:
    """The handler of ``spec`` for ``vehicle``; EventError naming the type, field and value."""
    cls = EVENT_TYPES.get(spec.type)
    if cls is None:
        raise EventError(f"event type {spec.type!r} is unknown (known: {', '.join(EVENT_TYPES)})")
    return cls(spec, vehicle)


class _Car:
    """What a handler's ``bind`` reads of a vehicle, without building one (``check_events``)."""

    def __init__(self, params, road_mu):
        self.params, self.road_mu, self.events = params, road_mu, []


def check_events(specs, params, road_mu) -> None:
    """Build the handlers of ``specs`` (in order) for a car of ``params`` on a road of peak friction
    ``road_mu``, as ``Vehicle.add_event`` will: the plant's own checks, before a run starts.
    EventError (with ``index``) for the first that fails."""
    car = _Car(params, road_mu)
    for i, spec in enumerate(specs):
        try:
            car.events.append(make_event(spec, car))
        except EventError as e:
            e.index = i
            raise


# the sensor faults (offset, drift, stuck, gain, noise, dropout): event types of their own module,
# registered here, after the base classes they build on (``sensor_faults`` imports this module)
from . import sensor_faults  # noqa: E402,F401
