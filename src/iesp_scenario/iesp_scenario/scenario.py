"""Scenario files (``scenarios/*.yaml``): schema, loader and validator.

One file = one run. Every field is checked before anything starts, by the pydantic models below
(:class:`ScenarioModel`; ``python -m iesp_scenario.scenario --schema`` prints their JSON Schema,
committed as ``scenarios/scenario.schema.json`` for editors). A mistake raises
:class:`ScenarioError` (a ValueError) whose message names the FILE, the FIELD path (e.g.
``burst.wheel``, ``trajectory.segments[2].length``), the bad VALUE (cut to a short excerpt) and the
rule it breaks, one line per problem. Unknown keys are errors (a typo must not pass silently).
Bounds that a node enforces too (the plant's, the ECUs' control period) come from
:mod:`iesp_common.limits`, the one definition both read. Units SI (speeds in m/s, angles rad,
curvature 1/m); axes ISO 8855 (y left, a RIGHT bend has a negative radius/curvature).

Schema (``?`` = optional, with its default)::

    name: str                               # ? file stem; a safe file name: [A-Za-z0-9][A-Za-z0-9_.-]{0,127}
    description: str                        # ? ""
    car:
      params_file: saloon.yaml              # car parameter file: absolute, relative to the scenario
                                            #   file, or a file of iesp_vehicle_sim/config
      max_engine_torque: 320.0              # ? N m, overrides the car file's powertrain.max_engine_torque
      tyre_model: paper                     # ? inflated-tyre model: a name of tyre.TYRE_MODELS (paper | pacejka)
    road:
      condition: dry                        # dry | wet | snow | ice (shape of the undamaged tyre curves)
      mu: 0.9                               # peak friction of the undamaged tyres (paper: 0.9), [0.05, 1.5]
      lane_width: 3.5                       # ? m, the car's lane, centred on the path (road-departure
                                            #   metric), [2, 20], wider than the car (VehicleParams.half_width)
    trajectory:
      start: {x: 0.0, y: 0.0, yaw: 0.0}     # ? start pose (the car starts there, on the path)
      segments:                             # in driving order, at least one
        - {kind: straight, length: 50.0}
        - {kind: clothoid, length: 40.0, curvature_start: 0.0, curvature_end: -0.01}
        - {kind: arc, length: 300.0, radius: -100.0}      # or curvature: -0.01
        - {kind: lateral_shift, length: 80.0, offset: -3.0}  # 4 clothoids, + = to the left
    initial_speed: 26.389                   # m/s, [0, 120]
    pedals:                                 # ? released
      schedule: [[t, throttle, brake], ...] # ? piecewise linear in t (s), values 0..1, t non-decreasing
      speed_holder:                         # ? PI on speed owning the throttle in [from, until)
        speed: 26.389                       # ? m/s, default initial_speed
        from: 0.0                           # ? s
        until: 6.0                          # ? s, null = to the end
        after: schedule                     # ? schedule | hold (keep the last throttle)
        kp: 0.15                            # ? default: autopilot.yaml speed_holder
        ki: 0.08                            # ?
        throttle_initial: 0.07              # ?
    events:                                 # ? [] : what happens to the car, each with a time or a position
      - {type: burst, time: 6.0, wheel: RR, deflation_duration: 3.0, mu_long_burst: 0.05, mu_trasv_burst: 0.05}
      - {type: friction_patch, position: 40.0, wheels: [FL, RL], mu: 0.1, length: 200.0}   # mu <= road.mu
      - {type: side_wind, time: 2.0, force: 3000.0, yaw_moment: 0.0, duration: 2.0, rise: 0.5}
      - {type: sensor_drift, time: 6.0, sensor: yaw_rate, rate: 0.01, duration: 4.0}   # and sensor_offset
                                            #   (offset), sensor_stuck, sensor_gain (gain), sensor_noise
                                            #   (std), sensor_dropout (reads: nan | zero); sensor: yaw_rate |
                                            #   ax | ay | wheel_speed_FL .. _RR | steering_angle; SI units
                                            # time: s of simulated time, [0, end.duration]; position: m
                                            #   travelled by the centre of gravity; the types and their
                                            #   parameters: iesp_vehicle_sim.events (EVENT_TYPES)
    burst:                                  # ? null; shorthand of one burst event (prepended to events)
      wheel: RR                             # FL | FR | RL | RR
      time: 6.0                             # s, start of the deflation, [0, duration] (or position: m)
      deflation_duration: 3.0               # ? s, [0, 600]
      mu_long_burst: 0.05                   # [0.01, 1.5]
      mu_trasv_burst: 0.05                  # [0.01, 1.5]
    driver:                                 # ? null = the autopilot (follows the trajectory, pedals above)
      kind: steering_robot                  # autopilot | steering_robot (open loop, the regulatory tests' robot)
      steering_ratio: null                  # ? steering-wheel / road-wheel angle, default the car file's steering.ratio
      pedals: coast                         # ? coast (speed holder at initial_speed to the start of steer, then
                                            #   released: FMVSS 126) | plan (the pedals section above)
      profile:                              # steering-wheel angle, degrees at the hand wheel, + = to the left
        kind: sine_with_dwell               # sine_with_dwell | slowly_increasing | step | table
        start: 1.0                          # ? s, start of steer (not for table)
        amplitude_deg: 100.0                # deg, (0, 720]: the sine's A, the ramps' final angle (not for table)
        frequency: 0.7                      # ? Hz, sine only, (0, 20]
        dwell: 0.5                          # ? s, sine only: at the second peak, [0, 60]
        rate_deg_s: 13.5                    # ? deg/s, ramps only (default 13.5 slowly_increasing, 500 step)
        direction: left                     # ? left | right: the first steer (not for table)
        points_deg: [[t, angle_deg], ...]   # table only: piecewise linear, times non-decreasing, held beyond
                                            # the profile must end within end.duration and stay within the
                                            #   plant's road-wheel angle (0.8 rad) through the ratio
    controller: iesp                        # a registered controller (iesp | linear | none | plug-ins) or <package>/<executable>
    end:
      duration: 20.0                        # s, (0, 3600]
      stop_below_speed: null                # ? m/s: end earlier once the speed is below it (after 0.5 s)
    seed: 0                                 # ? int in [0, 2**32 - 1] (sensor noise; ideal sensors by default)
    integration_step: 0.001                 # ? s, [1e-5, 0.01]
    control_period: 0.005                   # ? s, [1e-4, 0.1], a whole multiple of integration_step
"""
from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal, Optional, Union

from pydantic import AfterValidator, BeforeValidator, ConfigDict, Field, ValidationError, ValidationInfo
from pydantic import create_model
from pydantic import field_validator, model_validator

from iesp_common import controllers, limits
from iesp_common.config import config_file, excerpt, read_yaml
from iesp_common.events import POSITION as BY_POSITION, TIME as BY_TIME, EventSpec
from iesp_common.limits import Range
from iesp_common.run_end import run_finished
from iesp_common.schema import StrictModel, by_rule, check_files_main, error_text, number, optional_number, problem, within
from iesp_common.wheels import WHEEL_NAMES

from iesp_autopilot.pilot import PedalPlan, SpeedHolder, load_config as load_autopilot_config
from iesp_autopilot.steering_robot import DIRECTIONS, PROFILES, SteeringProfile
from iesp_autopilot.trajectory import Segment, Trajectory, lateral_shift

from iesp_vehicle_sim import events as plant_events
from iesp_vehicle_sim.tyre import DEFAULT_TYRE_MODEL, tyre_model_problem

ROADS = ("dry", "wet", "snow", "ice")
SEGMENT_KINDS = ("straight", "arc", "clothoid", "lateral_shift")
#: a scenario's name names its run directory (``<out>/<name>-...``): one safe path component
NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,127}$"


def external_node(name: str) -> tuple[str, str] | None:
    """(package, executable) of a controller field naming an external node ('<package>/<executable>',
    any language, through the topic contract); None for a registered controller's name."""
    if name.count("/") != 1:
        return None
    pkg, exe = name.split("/")
    return (pkg, exe) if pkg and exe and pkg.strip() == pkg and exe.strip() == exe else None


def controller_problem(name) -> str | None:
    """Why ``name`` is no valid controller field (None: it is a registered controller or an
    external node)."""
    if isinstance(name, str) and external_node(name):
        return None
    why = controllers.name_problem(name)
    return why and why + " or an external node '<package>/<executable>'"


class ScenarioError(ValueError):
    """An invalid scenario: message ``<file>: field '<path>' = <value>: <why>``."""


#: [m] the default lane width: a motorway lane (3.5 m in most of Europe, 3.65 m = 12 ft in the US)
DEFAULT_LANE_WIDTH = 3.5
#: driver.kind: the path-following autopilot (the default) or the open-loop steering robot
AUTOPILOT, STEERING_ROBOT = "autopilot", "steering_robot"
DRIVERS = (AUTOPILOT, STEERING_ROBOT)


@dataclass
class Scenario:
    name: str
    description: str
    source: str                     # the file (or "<dict>")
    car_params_file: Path
    max_engine_torque: Optional[float]
    road_condition: str
    road_mu: float
    trajectory_spec: dict           # x0, y0, psi0, segments (TrajectorySegment fields) after expansion
    initial_speed: float
    pedals: PedalPlan
    events: tuple                   # iesp_common.events.EventSpec, in order (the burst shorthand first)
    controller: str
    duration: float
    stop_below_speed: Optional[float]
    seed: int
    integration_step: float
    control_period: float
    tyre_model: str = DEFAULT_TYRE_MODEL   # inflated-tyre model (tyre.TYRE_MODELS)
    lane_width: float = DEFAULT_LANE_WIDTH   # m, road.lane_width
    driver: str = AUTOPILOT                  # driver.kind: autopilot | steering_robot
    steering_profile: Optional[SteeringProfile] = None   # the steering robot's profile (SI: s, rad)
    steering_ratio: Optional[float] = None   # the steering robot's: the car file's or driver.steering_ratio

    def trajectory(self) -> Trajectory:
        """A fresh Trajectory (projection state is per user)."""
        t = self.trajectory_spec
        return Trajectory(t["x0"], t["y0"], t["psi0"],
                          [Segment(s["kind"], s["length"], s["curvature_start"], s["curvature_end"])
                           for s in t["segments"]])

    def vehicle_params(self):
        """The car's VehicleParams with the scenario's overrides (dataclasses.replace)."""
        from iesp_vehicle_sim.params import ParameterError, load_vehicle_params
        try:
            p = load_vehicle_params(self.car_params_file)
        except ParameterError as e:   # checked at load; the file changed since
            raise ScenarioError(f"{self.source}: field 'car.params_file' = {excerpt(str(self.car_params_file))}: "
                                f"not a valid car parameter file: {e}") from None
        if self.max_engine_torque is not None:
            p = dataclasses.replace(p, max_engine_torque=float(self.max_engine_torque))
        return p

    def run_metrics(self, trajectory=None, params=None):
        """A fresh ``metrics.RunMetrics`` on ``trajectory`` (default: a fresh ``self.trajectory()``)
        with this scenario's lane width and the car's half width (``params``: the VehicleParams
        when the caller has loaded them already; default: ``self.vehicle_params()``)."""
        from .metrics import RunMetrics
        params = params if params is not None else self.vehicle_params()
        return RunMetrics(trajectory if trajectory is not None else self.trajectory(),
                          lane_width=self.lane_width, half_width=params.half_width)

    def events_of(self, type_: str) -> tuple:
        """The events of one type (e.g. ``burst``), in order."""
        return tuple(e for e in self.events if e.type == type_)

    @property
    def n_periods(self) -> int:
        return int(round(self.duration / self.control_period))

    def finished(self, k: int, speed: float) -> bool:
        """The end condition at sample k (time k T) with the car at ``speed`` m/s: the duration is
        reached, or (from 0.5 s on) the car is slower than ``stop_below_speed``
        (``iesp_common.run_end``: the one definition, the plant's too)."""
        return run_finished(k, self.control_period, self.n_periods, self.stop_below_speed, speed)


# ---------------------------------------------------------------------- the schema (pydantic)

LENGTH = Range(0.0, 1e5, "m", lo_open=True)
CURVATURE = Range(-0.5, 0.5, "1/m")
MIN_ABS_RADIUS = 2.0   # m
SPEED = limits.INITIAL_SPEED          # any speed of the car
TIME = limits.RUN_TIME
FRACTION = limits.FRACTION
GAIN = limits.SPEED_HOLDER_GAIN
DURATION = Range(0.0, 3600.0, "s", lo_open=True)
#: [m] road.lane_width: from a narrow lane (2 m, below any car with its mirrors) to a wide test pad
LANE_WIDTH = Range(2.0, 20.0, "m")


class Car(StrictModel):
    """The car: its parameter file and the scenario's overrides of it."""
    # (the class docstring is the schema's description.) A new optional field is one annotated
    # attribute with its default (and a field_validator for a rule of its own); the Scenario
    # dataclass and parse_scenario then pass it on.
    params_file: str = Field(min_length=1, description="car parameter file (YAML): absolute, relative to the "
                             "scenario file, or a file of iesp_vehicle_sim/config (e.g. saloon.yaml)")
    max_engine_torque: optional_number(limits.MAX_ENGINE_TORQUE, "overrides the car file's "
                                        "powertrain.max_engine_torque (null: the car file's)") = None
    tyre_model: Annotated[str, Field(strict=True), AfterValidator(by_rule(tyre_model_problem))] = Field(
        DEFAULT_TYRE_MODEL, description="the inflated-tyre model, a name of iesp_vehicle_sim.tyre.TYRE_MODELS: "
                                        "paper (the paper's curves) or pacejka (Magic Formula with combined slip)")

    @field_validator("params_file")
    @classmethod
    def _car_file(cls, value: str, info: ValidationInfo):
        """The resolved, loaded and valid car file (its own problem is named if it is not); the
        loaded VehicleParams are kept in the context (``car_params``) for the events' checks."""
        from iesp_vehicle_sim.params import ParameterError, load_vehicle_params
        base_dir = Path((info.context or {}).get("base_dir") or Path.cwd())
        p = Path(value)
        candidates = [p] if p.is_absolute() else [base_dir / p, config_file("iesp_vehicle_sim", value)]
        try:
            found = next((c for c in candidates if c.is_file()), None)
        except OSError as e:   # a name the file system refuses, e.g. a part over 255 bytes (ENAMETOOLONG)
            raise problem(f"not a usable file name: {e.strerror or e}", value) from None
        if found is None:
            raise problem("no such car parameter file (looked in " + ", ".join(str(c) for c in candidates) + ")",
                           value)
        try:
            params = load_vehicle_params(found)
        except ParameterError as e:
            raise problem(f"not a valid car parameter file: {e}", value) from None
        if info.context is not None:
            info.context["car_params"] = params
        return found.resolve()


class Road(StrictModel):
    """The road under the undamaged tyres."""
    condition: Literal[ROADS] = Field(description="road condition: the shape of the undamaged tyres' curves")
    mu: number(limits.ROAD_MU, "peak friction coefficient of the undamaged tyres (the paper: 0.9)", unit="1")
    lane_width: number(LANE_WIDTH, "width of the car's lane, centred on the required path: a road departure is "
                       "|trajectory error| beyond lane_width / 2 minus the car's half width") = DEFAULT_LANE_WIDTH


class Start(StrictModel):
    """The start pose of the car (on the path)."""
    x: number(limits.INITIAL_POSITION, "start position x in the map frame") = 0.0
    y: number(limits.INITIAL_POSITION, "start position y in the map frame (ISO 8855: y to the left)") = 0.0
    yaw: number(limits.INITIAL_YAW, "start heading in the map frame (counter-clockwise from x)") = 0.0


class Straight(StrictModel):
    """A straight piece."""
    kind: Literal["straight"]
    length: number(LENGTH, "arc length of the piece")

    def pieces(self) -> list[Segment]:
        return [Segment.straight(self.length)]


class Arc(StrictModel):
    """A piece of constant curvature: exactly one of radius or curvature."""
    model_config = ConfigDict(json_schema_extra={"oneOf": [{"required": ["radius"]}, {"required": ["curvature"]}]})
    kind: Literal["arc"]
    length: number(LENGTH, "arc length of the piece")
    radius: Optional[Annotated[float, Field(strict=True, allow_inf_nan=False)]] = Field(
        None, description=f"radius, |radius| >= {MIN_ABS_RADIUS:g}; < 0: a RIGHT bend [m]")
    curvature: optional_number(CURVATURE, "curvature 1/radius, not 0; < 0: a RIGHT bend") = None

    @field_validator("radius")
    @classmethod
    def _radius(cls, r):
        if r is not None and abs(r) < MIN_ABS_RADIUS:
            raise problem(f"|radius| must be >= {MIN_ABS_RADIUS:g} m (negative = right bend)", r)
        return r

    @field_validator("curvature")
    @classmethod
    def _curvature(cls, k):
        if k == 0.0:
            raise problem("an arc needs a non-zero curvature (use straight)", k)
        return k

    @model_validator(mode="after")
    def _one_of(self):
        if (self.radius is None) == (self.curvature is None):
            raise problem("an arc needs exactly one of 'radius' (m, < 0 = right) or 'curvature' (1/m)",
                           self.model_dump(exclude_unset=True))
        return self

    def pieces(self) -> list[Segment]:
        return [Segment.arc(self.length, 1.0 / self.radius if self.radius is not None else self.curvature)]


class Clothoid(StrictModel):
    """A piece whose curvature changes linearly with the arc length."""
    kind: Literal["clothoid"]
    length: number(LENGTH, "arc length of the piece")
    curvature_start: number(CURVATURE, "curvature at the start of the piece (< 0: right)")
    curvature_end: number(CURVATURE, "curvature at the end of the piece (< 0: right)")

    def pieces(self) -> list[Segment]:
        return [Segment.clothoid(self.length, self.curvature_start, self.curvature_end)]


class LateralShift(StrictModel):
    """Four clothoids that move the path sideways and end parallel to the start heading."""
    kind: Literal["lateral_shift"]
    length: number(LENGTH, "arc length of the whole shift")
    offset: number(Range(-50.0, 50.0, "m"), "sideways offset, + = to the left")

    @model_validator(mode="after")
    def _solvable(self):
        try:
            self.pieces()
        except ValueError as e:
            raise problem(str(e), self.model_dump()) from None
        return self

    def pieces(self) -> list[Segment]:
        return lateral_shift(self.offset, self.length)


SegmentModel = Annotated[Union[Straight, Arc, Clothoid, LateralShift], Field(discriminator="kind")]


class TrajectoryModel(StrictModel):
    """The required path: a start pose and pieces in driving order."""
    model_config = ConfigDict(title="Trajectory")
    start: Start = Field(default_factory=Start, description="start pose; the car starts there, on the path")
    segments: list[SegmentModel] = Field(min_length=1, description="the path's pieces in driving order")


def _schedule_point(v):
    if not (isinstance(v, (list, tuple)) and len(v) == 3):
        raise problem("must be [t, throttle, brake]", v)
    return v


SchedulePoint = Annotated[tuple[number(TIME, "time"), number(FRACTION, "throttle"), number(FRACTION, "brake")],
                          BeforeValidator(_schedule_point)]


class SpeedHolderModel(StrictModel):
    """A PI controller on the speed that owns the throttle in [from, until)."""
    model_config = ConfigDict(title="SpeedHolder")
    speed: optional_number(SPEED, "speed to hold (null: initial_speed)") = None
    from_: number(TIME, "when it takes the throttle") = Field(0.0, alias="from")
    until: optional_number(TIME, "when it lets go of the throttle (null: at the end)") = None
    after: Literal["schedule", "hold"] = Field("schedule", description="afterwards: the schedule's throttle, or "
                                               "hold the last throttle")
    kp: optional_number(GAIN, "proportional gain (null: autopilot.yaml speed_holder.kp)") = None
    ki: optional_number(GAIN, "integral gain (null: autopilot.yaml speed_holder.ki)") = None
    throttle_initial: optional_number(FRACTION, "throttle at the start (null: autopilot.yaml's)") = None

    @model_validator(mode="after")
    def _order(self):
        if self.until is not None and self.until < self.from_:
            raise problem(f"must be in [{self.from_:g}, {TIME.hi:g}] s (not before 'from')", self.until, "until")
        return self


class Pedals(StrictModel):
    """The driver's pedals: a schedule and/or a speed holder (released by default)."""
    schedule: Optional[list[SchedulePoint]] = Field(
        None, description="[[t, throttle, brake], ...]: piecewise linear in t [s] (non-decreasing), pedals 0..1")
    speed_holder: Optional[SpeedHolderModel] = Field(None, description="a PI controller on the speed that owns "
                                                     "the throttle in [from, until) (null: none)")

    @model_validator(mode="after")
    def _times_in_order(self):
        for i, (a, b) in enumerate(zip(self.schedule or [], (self.schedule or [])[1:]), start=1):
            if b[0] < a[0]:
                raise problem(f"times must be non-decreasing (previous {a[0]:g})", b[0], "schedule", i, 0)
        return self


class EventBase(StrictModel):
    """What every event has: when it starts, by time or by position (exactly one)."""
    model_config = ConfigDict(json_schema_extra={"oneOf": [{"required": ["time"]}, {"required": ["position"]}]})
    time: optional_number(plant_events.EVENT_TIME, "start at this simulated time, at most end.duration "
                          "(give time or position)") = None
    position: optional_number(plant_events.EVENT_POSITION, "start once the centre of gravity has travelled "
                              "this far from the start (along the path while the car follows it)") = None

    @model_validator(mode="after")
    def _one_trigger(self):
        if self.time is None and self.position is None:
            raise problem("missing: give time [s] or position [m], when the event starts", None, "time")
        if self.time is not None and self.position is not None:
            raise problem(f"give time (here {self.time:g} s) or position, not both", self.position, "position")
        return self

    def spec(self) -> EventSpec:
        """The event as the plant takes it."""
        handler = _EVENT_OF_MODEL[type(self)]
        names = getattr(self, "wheels", None) or ([self.wheel] if hasattr(self, "wheel") else [])
        return EventSpec(handler.NAME, BY_TIME if self.time is not None else BY_POSITION,
                         self.time if self.time is not None else self.position,
                         tuple(w in names for w in WHEEL_NAMES),
                         tuple((k, par.encode(getattr(self, k))) for k, par in handler.PARAMS.items()))


def _distinct(wheels):
    if len(set(wheels)) != len(wheels):
        raise problem("a wheel is named twice", wheels)
    return wheels


_EVENT_OF_MODEL: dict = {}


def _event_model(handler, tagged=True):
    """The schema class of an event type, generated from its plant handler (``PARAMS``,
    ``WHEELS``, docstring): the plant's bounds are the schema's. ``tagged``: with the ``type``
    key of an ``events`` item (else: the ``burst:`` shorthand)."""
    fields = {}
    if tagged:
        fields["type"] = (Literal[handler.NAME], Field(description="the event type"))
    if handler.WHEELS == plant_events.ONE_WHEEL:
        fields["wheel"] = (Literal[WHEEL_NAMES], Field(description="the wheel it acts on"))
    elif handler.WHEELS == plant_events.SOME_WHEELS:
        fields["wheels"] = (Annotated[list[Literal[WHEEL_NAMES]], Field(min_length=1, max_length=len(WHEEL_NAMES)),
                                      AfterValidator(_distinct)], Field(description="the wheels it acts on"))
    for name, par in handler.PARAMS.items():
        if isinstance(par, plant_events.Choice):   # a name in the file, its index in the EventSpec
            fields[name] = (Annotated[Literal[par.names], Field(description=par.description)],
                            ... if par.default is None else par.names[int(par.default)])
        else:
            fields[name] = (number(par.range, par.description), ... if par.default is None else par.default)
    title = "".join(w.capitalize() for w in handler.NAME.split("_")) + ("Event" if tagged else "")
    model = create_model(title, __base__=EventBase, __doc__=" ".join((handler.__doc__ or "").split()),
                         __module__=__name__, **fields)
    _EVENT_OF_MODEL[model] = handler
    return model


EventModel = Annotated[Union[tuple(_event_model(h) for h in plant_events.EVENT_TYPES.values())],
                       Field(discriminator="type")]
BurstModel = _event_model(plant_events.EVENT_TYPES["burst"], tagged=False)


#: [deg] a steering robot's steering-wheel angle (amplitude; the regulation's unit at the user's edge)
STEERING_WHEEL_ANGLE = Range(0.0, 720.0, "deg", lo_open=True)
#: [deg] a point of a steering robot's table
TABLE_ANGLE = Range(-720.0, 720.0, "deg")
#: [deg/s] a steering robot's ramp rate (slowly increasing steer 13.5; step steer hundreds)
STEERING_RATE = Range(0.0, 5000.0, "deg/s", lo_open=True)
#: [Hz] the sine with dwell's frequency (FMVSS 126: 0.7)
STEERING_FREQUENCY = Range(0.0, 20.0, "Hz", lo_open=True)
#: [s] the sine with dwell's dwell (FMVSS 126: 0.5)
DWELL = Range(0.0, 60.0, "s")
#: which profile fields each kind takes (the others are refused) and needs (no default)
PROFILE_FIELDS = {"sine_with_dwell": ({"start", "amplitude_deg", "frequency", "dwell", "direction"}, {"amplitude_deg"}),
                  "slowly_increasing": ({"start", "amplitude_deg", "rate_deg_s", "direction"}, {"amplitude_deg"}),
                  "step": ({"start", "amplitude_deg", "rate_deg_s", "direction"}, {"amplitude_deg"}),
                  "table": ({"points_deg"}, {"points_deg"})}
#: [deg/s] the default ramp rates: FMVSS 126 S7.6's slowly increasing steer; a step steer within
#: ISO 7401's 200-1000 deg/s
DEFAULT_RATE_DEG_S = {"slowly_increasing": 13.5, "step": 500.0}



def _table_point(v):
    if not (isinstance(v, (list, tuple)) and len(v) == 2):
        raise problem("must be [t, angle_deg]", v)
    return v


TablePoint = Annotated[tuple[number(TIME, "time"), number(TABLE_ANGLE, "steering-wheel angle")],
                       BeforeValidator(_table_point)]


class Profile(StrictModel):
    """A steering robot's steering-wheel angle profile (degrees at the hand wheel, + = to the
    left): sine_with_dwell (FMVSS 126), slowly_increasing (a ramp held at amplitude_deg), step
    (a fast ramp), table (piecewise linear)."""
    kind: Literal[PROFILES] = Field(description="sine_with_dwell | slowly_increasing | step | table")
    start: number(TIME, "start of steer (sine, ramps)") = 1.0
    amplitude_deg: optional_number(STEERING_WHEEL_ANGLE, "steering-wheel amplitude: the sine's A, the ramps' "
                                   "final angle") = None
    frequency: optional_number(STEERING_FREQUENCY, "the sine's frequency (null: 0.7 Hz)") = None
    dwell: optional_number(DWELL, "the dwell at the sine's second peak (null: 0.5 s)") = None
    rate_deg_s: optional_number(STEERING_RATE, "the ramp's rate (null: 13.5 deg/s slowly increasing, "
                                "500 deg/s step)") = None
    direction: Literal[tuple(DIRECTIONS)] = Field("left", description="first steer to the left (counter-clockwise) "
                                                  "or to the right")
    points_deg: Optional[list[TablePoint]] = Field(None, description="table: [[t, angle_deg], ...], times "
                                                   "non-decreasing, held beyond the ends")

    @model_validator(mode="after")
    def _fields_of_kind(self):
        takes, needs = PROFILE_FIELDS[self.kind]
        for name in self.model_fields_set - takes - {"kind"}:
            raise problem(f"not a field of a {self.kind} profile (its fields: {', '.join(sorted(takes))})",
                          getattr(self, name), name)
        for name in sorted(needs):
            if getattr(self, name) is None:
                raise problem(f"missing: a {self.kind} profile needs it", None, name)
        pts = self.points_deg or []
        if self.kind == "table" and not pts:
            raise problem("must be a non-empty list", pts, "points_deg")
        for i, (a, b) in enumerate(zip(pts, pts[1:]), start=1):
            if b[0] < a[0]:
                raise problem(f"times must be non-decreasing (previous {a[0]:g})", b[0], "points_deg", i, 0)
        return self

    def profile(self) -> SteeringProfile:
        """The core's profile (SI: rad, rad/s)."""
        rate = self.rate_deg_s if self.rate_deg_s is not None else DEFAULT_RATE_DEG_S.get(self.kind, 0.0)
        return SteeringProfile(self.kind, start=self.start if self.kind != "table" else (self.points_deg or [[0.0]])[0][0],
                               amplitude=math.radians(self.amplitude_deg or 0.0), direction=DIRECTIONS[self.direction],
                               frequency=0.7 if self.frequency is None else self.frequency,
                               dwell=0.5 if self.dwell is None else self.dwell, rate=math.radians(rate),
                               points=tuple((t, math.radians(a)) for t, a in self.points_deg or ()))


class Driver(StrictModel):
    """Who drives: the path-following autopilot (the default) or the open-loop steering robot."""
    kind: Literal[DRIVERS] = Field(description="autopilot (follows the trajectory) | steering_robot (turns the "
                                   "steering wheel along a profile, open loop)")
    profile: Optional[Profile] = Field(None, description="steering_robot: the steering-wheel angle profile")
    steering_ratio: optional_number(limits.STEERING_RATIO, "steering_robot: steering-wheel / road-wheel angle "
                                    "(null: the car file's steering.ratio)") = None
    pedals: Literal["coast", "plan"] = Field(
        "coast", description="steering_robot: 'coast' (a speed holder at initial_speed up to the start of steer, "
        "then the throttle released, as FMVSS 126) or 'plan' (the scenario's pedals section)")

    @model_validator(mode="after")
    def _fields_of_kind(self):
        if self.kind == AUTOPILOT:
            for name in sorted(self.model_fields_set - {"kind"}):
                raise problem("not a field of the autopilot driver (it follows the trajectory with the pedals "
                              "section)", getattr(self, name), name)
        elif self.profile is None:
            raise problem("missing: the steering robot needs a profile", None, "profile")
        return self


class End(StrictModel):
    """When the run ends."""
    duration: number(DURATION, "simulated time of the run, a whole number of control periods")
    stop_below_speed: optional_number(SPEED, "end earlier once the speed is below it (from 0.5 s on)") = None


def safe_name(name):
    if not re.fullmatch(NAME_PATTERN, name):
        raise problem("must be a safe file name (it names the run directory): a letter or digit, then at most "
                       "127 letters, digits, '_', '.' or '-'", name)
    return name


class ScenarioModel(StrictModel):
    """An IESP scenario file: one run of the car through a tyre burst (SI units, ISO 8855 axes)."""
    model_config = ConfigDict(title="IESP scenario")
    name: Optional[Annotated[str, Field(strict=True, json_schema_extra={"pattern": NAME_PATTERN}),
                             AfterValidator(safe_name)]] = Field(
        None, description="the scenario's name, which names its run directory (default: the file's stem)")
    description: str = Field("", strict=True, description="free text")
    car: Car = Field(description="the car: its parameter file and overrides")
    road: Road = Field(description="the road under the undamaged tyres")
    trajectory: TrajectoryModel = Field(description="the required path the autopilot follows")
    initial_speed: number(limits.INITIAL_SPEED, "initial forward speed (straight-line steady state)")
    pedals: Optional[Pedals] = Field(None, description="the driver's pedals (null: released)")
    events: list[EventModel] = Field(default_factory=list, description="what happens to the car (a burst, a friction "
                                     "patch, a side-wind gust, a sensor fault), each from a time or a position on; "
                                     "in any order")
    burst: Optional[BurstModel] = Field(None, description="the tyre burst, shorthand of one event of type burst "
                                        "before the events (null: none)")
    driver: Optional[Driver] = Field(None, description="who drives (null: the autopilot, following the trajectory)")
    controller: Annotated[str, Field(strict=True), AfterValidator(by_rule(controller_problem))] = Field(
        description="a registered controller (iesp, linear, none, or a plug-in's name) or an external node "
                    "'<package>/<executable>'")
    end: End = Field(description="when the run ends")
    seed: Annotated[int, Field(strict=True), within(limits.SEED)] = Field(
        0, description="seed of the sensor noise (the sensor_noise faults), an integer", json_schema_extra=limits.SEED.json_schema())
    integration_step: number(limits.INTEGRATION_STEP, "fixed integration step of the car model") = 0.001
    control_period: number(limits.CONTROL_PERIOD, "lockstep period T of the plant and the ECUs, a whole "
                            "multiple of integration_step") = 0.005

    @model_validator(mode="after")
    def _consistent(self, info: ValidationInfo):
        h, T = self.integration_step, self.control_period
        if not limits.is_whole_multiple(T, h):
            raise problem(f"must be a whole multiple of integration_step = {h:g}", T, "control_period")
        if not limits.is_whole_multiple(self.end.duration, T, 1e-6):
            raise problem(f"must be a whole number of control periods ({T:g} s)", self.end.duration, "end", "duration")
        located = ([(("burst",), self.burst)] if self.burst is not None else []) + \
            [(("events", i), e) for i, e in enumerate(self.events)]
        for loc, ev in located:
            if ev.time is not None and ev.time > self.end.duration:
                raise problem(f"must be in [0, {self.end.duration:g}] s (within end.duration)", ev.time, *loc, "time")
        car = (info.context or {}).get("car_params")   # loaded by Car._car_file
        if car is None:
            from iesp_vehicle_sim.params import load_vehicle_params
            car = load_vehicle_params(self.car.params_file)
        if self.driver is not None and self.driver.kind == STEERING_ROBOT:
            self._check_robot(car)
        if not self.road.lane_width > 2.0 * car.half_width:
            raise problem(f"must exceed the car's width over the tyres, {2.0 * car.half_width:g} m",
                          self.road.lane_width, "road", "lane_width")
        try:   # the plant's own checks of each event on this car and road
            plant_events.check_events([ev.spec() for _, ev in located], car, self.road.mu)
        except plant_events.EventError as e:
            loc, ev = located[e.index]
            field = "wheel" if e.field == "wheels" and hasattr(ev, "wheel") else e.field
            raise problem(e.why, e.value, *loc, field) from None
        return self


    def _check_robot(self, car):
        """The steering robot's profile within the run, its ratio known, its road-wheel angle
        within the plant's, its pedals said once."""
        d, prof = self.driver, self.driver.profile
        ratio = self.steering_ratio(car)
        if ratio is None:
            raise problem(f"missing: the car file {car.source} has no steering.ratio: give the steering ratio here",
                          None, "driver", "steering_ratio")
        core = prof.profile()
        if core.end > self.end.duration:
            field = {"sine_with_dwell": "dwell" if prof.dwell is not None else "start", "table": "points_deg"}.get(
                prof.kind, "amplitude_deg")
            value = getattr(prof, field)
            raise problem(f"the steer ends at {core.end:g} s, beyond end.duration = {self.end.duration:g} s",
                          value[-1][0] if field == "points_deg" else value, "driver", "profile",
                          *((field, len(value) - 1, 0) if field == "points_deg" else (field,)))
        peak = max([abs(a) for _, a in prof.points_deg or ()] + [prof.amplitude_deg or 0.0])
        if math.radians(peak) / ratio > limits.MAX_ROAD_WHEEL_ANGLE:
            raise problem(f"{peak:g} deg at the steering wheel is {peak / ratio:.1f} deg at the road wheels with the "
                          f"steering ratio {ratio:g}, beyond the plant's "
                          f"{math.degrees(limits.MAX_ROAD_WHEEL_ANGLE):.1f} deg",
                          peak, "driver", "profile", "points_deg" if prof.kind == "table" else "amplitude_deg")
        if d.pedals == "coast" and self.pedals is not None:
            raise problem("the steering robot coasts (driver.pedals: coast): give driver.pedals: plan to drive "
                          "this pedal plan", self.pedals.model_dump(by_alias=True), "pedals")

    def steering_ratio(self, car):
        """The steering robot's ratio: driver.steering_ratio, else the car file's (None: neither)."""
        return self.driver.steering_ratio if self.driver.steering_ratio is not None else car.steering_ratio


def schema() -> dict:
    """The JSON Schema of a scenario file (``scenarios/scenario.schema.json``)."""
    s = ScenarioModel.model_json_schema()
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", **s}


#: the tags of the discriminated unions, by tag key (segments' kind, events' type): error lines
#: leave them out of field paths and list them when a mapping has none
UNION_TAGS = {"kind": SEGMENT_KINDS, "type": tuple(plant_events.EVENT_TYPES)}


# ---------------------------------------------------------------------- entry points

def _default_name(source) -> str:
    """The file's stem as a name: characters outside [A-Za-z0-9_.-] become '_'."""
    name = re.sub(r"[^A-Za-z0-9_.-]", "_", Path(str(source)).stem).lstrip("._-")[:128]
    return name or "scenario"


def parse_scenario(data, source="<dict>", base_dir=None) -> Scenario:
    """Validate a scenario mapping (as loaded from YAML) into a :class:`Scenario`; ScenarioError
    naming ``source``, the field, its value and the rule on any problem. ``base_dir``: where a
    relative ``car.params_file`` is looked for first (default: the working directory)."""
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: field '<top>' = {excerpt(data)}: must be a mapping")
    try:
        m = ScenarioModel.model_validate(data, context={"base_dir": base_dir})
    except ValidationError as e:
        raise ScenarioError(error_text(source, e, union_tags=UNION_TAGS)) from None
    segs = [piece for seg in m.trajectory.segments for piece in seg.pieces()]
    start = m.trajectory.start
    tspec = {"x0": start.x, "y0": start.y, "psi0": start.yaw,
             "segments": [{"kind": s.kind, "length": s.length, "curvature_start": s.curvature_start,
                           "curvature_end": s.curvature_end} for s in segs]}
    ped = m.pedals or Pedals()
    holder = None
    if ped.speed_holder is not None:
        sh, defaults = ped.speed_holder, load_autopilot_config()["speed_holder"]
        holder = SpeedHolder(speed=m.initial_speed if sh.speed is None else sh.speed,
                             kp=defaults["kp"] if sh.kp is None else sh.kp,
                             ki=defaults["ki"] if sh.ki is None else sh.ki,
                             throttle_initial=defaults["throttle_initial"] if sh.throttle_initial is None
                             else sh.throttle_initial,
                             from_time=sh.from_, until=sh.until, after=sh.after)
    events = ((m.burst.spec(),) if m.burst is not None else ()) + tuple(e.spec() for e in m.events)
    pedals = PedalPlan([tuple(p) for p in ped.schedule or []], holder)
    driver, profile, ratio = AUTOPILOT, None, None
    if m.driver is not None and m.driver.kind == STEERING_ROBOT:
        from iesp_vehicle_sim.params import load_vehicle_params
        driver, profile = STEERING_ROBOT, m.driver.profile.profile()
        ratio = m.steering_ratio(load_vehicle_params(m.car.params_file))
        if m.driver.pedals == "coast":
            pedals = coasting(m.initial_speed, profile.start)
    return Scenario(name=m.name or _default_name(source), description=m.description, source=str(source),
                    car_params_file=m.car.params_file, max_engine_torque=m.car.max_engine_torque,
                    road_condition=m.road.condition, road_mu=m.road.mu, trajectory_spec=tspec,
                    initial_speed=m.initial_speed, pedals=pedals,
                    events=events, controller=m.controller, duration=m.end.duration,
                    stop_below_speed=m.end.stop_below_speed, seed=m.seed, integration_step=m.integration_step,
                    control_period=m.control_period, tyre_model=m.car.tyre_model,
                    lane_width=m.road.lane_width, driver=driver, steering_profile=profile, steering_ratio=ratio)


def coasting(speed: float, start: float) -> PedalPlan:
    """The steering robot's "coasting" pedals (FMVSS 126 S7.9.2: the manoeuvre entered at speed,
    throttle released): the autopilot's speed holder (its kp, ki, throttle_initial of
    autopilot.yaml) holds ``speed`` (m/s) until ``start`` (s), then both pedals are released."""
    d = load_autopilot_config()["speed_holder"]
    return PedalPlan((), SpeedHolder(speed=speed, kp=d["kp"], ki=d["ki"], throttle_initial=d["throttle_initial"],
                                     from_time=0.0, until=start, after="schedule"))


def load_scenario(path) -> Scenario:
    """Load and validate ``path``; ScenarioError (naming the file) on any problem."""
    path = Path(path)
    data = read_yaml(path, ScenarioError)
    return parse_scenario(data, source=str(path), base_dir=path.parent)


def main(argv=None) -> int:
    return check_files_main(argv, "python -m iesp_scenario.scenario", "scenario file", schema, load_scenario,
                            ScenarioError, " (scenarios/scenario.schema.json)")


if __name__ == "__main__":
    raise SystemExit(main())
