"""Scenario events on the plant: what a burst, a friction patch or a side-wind gust does to the car.

An event is described by an ``iesp_common.events.EventSpec`` (type, trigger, wheels, numeric
parameters), the same for every type from the scenario file to the plant. ``EVENT_TYPES`` maps each
type name to its handler class here; ``Vehicle.add_event(spec)`` builds the handler (which checks
the parameters: ``EventError`` naming the event, field and value), and every evaluation of the
forces the vehicle calls ``apply`` of each event that has started, which writes its share of the
vehicle's environment (``Environment``). The scenario schema of each type (``iesp_scenario``) is
generated from the handler's ``PARAMS`` and ``WHEELS``: adding an event type is one handler class
registered with ``@event_type`` and its test.

Triggers (``EventSpec.trigger``): ``time`` starts the event at the simulated time ``at`` exactly;
``position`` at the first evaluation at which the distance travelled by the centre of gravity
(``Vehicle.distance``, integrated each step) has reached ``at``.
"""
from __future__ import annotations

import math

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


class Environment:
    """What the events impose on the car at one instant, read by ``Vehicle._forces``; reset to the
    undisturbed values before the events write their shares."""
    __slots__ = ("inflation", "burst_mu", "mu_scale", "wind_y", "wind_mz", "wind")

    def __init__(self):
        self.inflation = [1.0] * N_WHEELS       # 1 inflated ... 0 fully deflated
        self.burst_mu = [None] * N_WHEELS       # (mu_long, mu_trasv) of a deflating tyre
        self.mu_scale = [1.0] * N_WHEELS        # road friction under each wheel / the road's
        self.wind_y = 0.0                       # N, lateral force at the centre of gravity, yaw frame (+ left)
        self.wind_mz = 0.0                      # N m, yaw moment (+ counter-clockwise)
        self.wind = False                       # a wind force acts (else the forces are left untouched)

    def clear(self):
        for i in range(N_WHEELS):
            self.inflation[i] = 1.0
            self.mu_scale[i] = 1.0
        self.wind_y = self.wind_mz = 0.0
        self.wind = False


EVENT_TYPES: dict = {}


def event_type(name: str):
    """Class decorator: register an event handler under ``name`` (the scenario's ``type``)."""
    def register(cls):
        cls.NAME = name
        EVENT_TYPES[name] = cls
        return cls
    return register


class Event:
    """Base of the handlers. Subclasses set ``PARAMS`` (name -> Param), ``WHEELS`` and implement
    ``apply``; ``bind`` adds rules between parameters or against the vehicle and keeps what
    ``apply`` needs of it."""
    NAME = ""
    PARAMS: dict = {}
    WHEELS = NO_WHEEL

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
            if v not in par.range:
                self.fail(name, v, f"must be in {par.range.text()}")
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
        self.t0 = self.s0 = None   # time and travelled distance at the start (None: not yet)

    def fail(self, field, value, why):
        raise EventError(f"event {self.NAME}: field '{field}' = {value!r}: {why}", field, value, why)

    def bind(self, vehicle):
        """(field, value, why) of a rule the parameters break (with each other or on
        ``vehicle``), or None."""
        return None

    def started(self, t: float, s: float) -> bool:
        """Start the event when its trigger is reached (time ``at`` exactly; the distance at the
        first evaluation past ``at``); True once it has."""
        if self.t0 is None:
            if self.trigger == TIME:
                if t < self.at:
                    return False
                self.t0, self.s0 = self.at, s
            else:
                if s < self.at:
                    return False
                self.t0, self.s0 = t, self.at
        return True

    def apply(self, env: Environment, t: float, s: float):
        raise NotImplementedError


@event_type("burst")
class Burst(Event):
    """A tyre burst (paper section 2.1.1): the tyre's inflation falls linearly from 1 at the start
    to 0 after ``deflation_duration``; the deflated share of the load is carried by the deflated
    tyre's sliding friction (eq. 2) with the burst's friction coefficients."""
    WHEELS = ONE_WHEEL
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

    def apply(self, env, t, s):
        i = self.wheels[0]
        t0, dur = self.t0, self.p["deflation_duration"]
        if t <= t0:
            env.inflation[i] = 1.0
        elif dur <= 0.0 or t >= t0 + dur:
            env.inflation[i] = 0.0
        else:
            env.inflation[i] = 1.0 - (t - t0) / dur
        env.burst_mu[i] = (self.p["mu_long_burst"], self.p["mu_trasv_burst"])


@event_type("friction_patch")
class FrictionPatch(Event):
    """A stretch of road of another friction under the chosen wheels (an ice patch, a mu-split):
    the front axle enters it at the trigger, the rear axle a wheelbase later; it spans ``length``
    m of travel. On it, every friction force of the tyre (inflated curves and the deflated tyre) is
    scaled by ``mu / road_mu``: the curves keep their shape (the road condition's), only their
    height changes. A patch lowers the friction (``mu`` at most the road's): a higher friction
    could break the explicit step's stability bound the plant checks for the road."""
    WHEELS = SOME_WHEELS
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

    def apply(self, env, t, s):
        d, length = s - self.s0, self.p["length"]
        for i, off in self.offset.items():
            if 0.0 <= d - off < length:
                env.mu_scale[i] *= self.scale


@event_type("side_wind")
class SideWind(Event):
    """A side-wind gust: a lateral force at the centre of gravity and a yaw moment (yaw frame,
    ISO 8855: + = to the left / counter-clockwise) that rise with a half cosine over ``rise``,
    hold, and fall the same way to zero at ``duration`` (the gust shape of crosswind tests such as
    ISO 12021). The force acts at the centre of gravity (no roll moment); put the centre of
    pressure's lever arm into ``yaw_moment``."""
    WHEELS = NO_WHEEL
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
        dur, rise = self.p["duration"], self.p["rise"]
        if tau < 0.0 or tau >= dur:
            return 0.0
        edge = min(tau, dur - tau)
        return 1.0 if edge >= rise else 0.5 * (1.0 - math.cos(math.pi * edge / rise))

    def apply(self, env, t, s):
        a = self.strength(t - self.t0)
        if a > 0.0:
            env.wind_y += a * self.p["force"]
            env.wind_mz += a * self.p["yaw_moment"]
            env.wind = True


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
