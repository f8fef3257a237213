"""Scenario files (``scenarios/*.yaml``): schema, loader and validator.

One file = one run. Every field is checked before anything starts; a mistake raises
:class:`ScenarioError` (a ValueError) whose message names the FILE, the FIELD path (e.g.
``burst.wheel``), the bad VALUE and the rule it breaks. Unknown keys are errors (a typo must
not pass silently). Units SI (speeds in m/s, angles rad, curvature 1/m); axes ISO 8855
(y left, a RIGHT bend has a negative radius/curvature).

Schema (``?`` = optional, with its default)::

    name: str                               # ? file stem
    description: str                        # ? ""
    car:
      params_file: saloon.yaml              # car parameter file: absolute, relative to the scenario
                                            #   file, or a file of iesp_vehicle_sim/config
      max_engine_torque: 320.0              # ? N m, overrides the car file's powertrain.max_engine_torque
      tyre_model: paper                     # ? inflated-tyre model: a name of tyre.TYRE_MODELS (paper | pacejka)
    road:
      condition: dry                        # dry | wet | snow | ice (shape of the undamaged tyre curves)
      mu: 0.9                               # peak friction of the undamaged tyres (paper: 0.9), (0, 1.5]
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
    burst:                                  # ? null = no burst
      wheel: RR                             # FL | FR | RL | RR
      time: 6.0                             # s, start of the deflation, [0, duration]
      deflation_duration: 3.0               # s, [0, 600]
      mu_long_burst: 0.05                   # (0, 1.2]
      mu_trasv_burst: 0.05                  # (0, 1.2]
    controller: iesp                        # a registered controller (iesp | linear | none | plug-ins) or <package>/<executable>
    end:
      duration: 20.0                        # s, (0, 3600]
      stop_below_speed: null                # ? m/s: end earlier once the speed is below it (after 0.5 s)
    seed: 0                                 # ? int >= 0 (sensor noise; ideal sensors by default)
    integration_step: 0.001                 # ? s, (0, 0.01]
    control_period: 0.005                   # ? s, a whole multiple of integration_step
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Optional


from iesp_common import controllers
from iesp_common.config import config_file, read_yaml
from iesp_common.wheels import WHEEL_NAMES

from iesp_autopilot.pilot import PedalPlan, SpeedHolder, load_config as load_autopilot_config
from iesp_autopilot.trajectory import Segment, Trajectory, lateral_shift

from .tyre import DEFAULT_TYRE_MODEL, tyre_model_problem

ROADS = ("dry", "wet", "snow", "ice")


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
    if isinstance(name, str) and (external_node(name) or name in controllers.names()):
        return None
    return (f"must be a registered controller ({', '.join(controllers.names()) or 'none installed'}; entry-point "
            f"group {controllers.ENTRY_POINT_GROUP}) or an external node '<package>/<executable>'")


class ScenarioError(ValueError):
    """An invalid scenario: message ``<file>: field '<path>' = <value>: <why>``."""


@dataclass(frozen=True)
class Burst:
    wheel: str
    time: float
    deflation_duration: float
    mu_long_burst: float
    mu_trasv_burst: float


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
    burst: Optional[Burst]
    controller: str
    duration: float
    stop_below_speed: Optional[float]
    seed: int
    integration_step: float
    control_period: float
    tyre_model: str = DEFAULT_TYRE_MODEL   # inflated-tyre model (tyre.TYRE_MODELS)

    def trajectory(self) -> Trajectory:
        """A fresh Trajectory (projection state is per user)."""
        t = self.trajectory_spec
        return Trajectory(t["x0"], t["y0"], t["psi0"],
                          [Segment(s["kind"], s["length"], s["curvature_start"], s["curvature_end"])
                           for s in t["segments"]])

    def vehicle_params(self):
        """The car's VehicleParams with the scenario's overrides (dataclasses.replace)."""
        from .params import load_vehicle_params
        p = load_vehicle_params(self.car_params_file)
        if self.max_engine_torque is not None:
            p = dataclasses.replace(p, max_engine_torque=float(self.max_engine_torque))
        return p

    @property
    def n_periods(self) -> int:
        return int(round(self.duration / self.control_period))

    def finished(self, k: int, speed: float) -> bool:
        """The end condition at sample k (time k T) with the car at ``speed`` m/s: the duration is
        reached, or (from 0.5 s on) the car is slower than ``stop_below_speed``. The one definition
        used by the in-process mode and by the scenario node."""
        stop_v = self.stop_below_speed
        return k >= self.n_periods or (stop_v is not None and k * self.control_period >= 0.5 and speed < stop_v)


# ---------------------------------------------------------------------- validation helpers

class _V:
    def __init__(self, source):
        self.source = source

    def fail(self, path, value, why):
        raise ScenarioError(f"{self.source}: field '{path}' = {value!r}: {why}")

    def mapping(self, path, value, required, optional=()):
        if not isinstance(value, dict):
            self.fail(path or "<top>", value, "must be a mapping")
        allowed = set(required) | set(optional)
        for k in value:
            if k not in allowed:
                self.fail(f"{path}.{k}" if path else str(k), value[k],
                          f"unknown key (allowed: {', '.join(sorted(allowed))})")
        for k in required:
            if k not in value:
                self.fail(f"{path}.{k}" if path else k, None, "missing required field")
        return value

    def number(self, path, value, lo=-math.inf, hi=math.inf, lo_open=False, hi_open=False):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(path, value, "must be a number")
        v = float(value)
        if not math.isfinite(v):
            self.fail(path, value, "must be finite")
        if v < lo or v > hi or (lo_open and v == lo) or (hi_open and v == hi):
            self.fail(path, value, f"must be in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}")
        return v

    def choice(self, path, value, options):
        if value not in options:
            self.fail(path, value, f"must be one of {', '.join(options)}")
        return value

    def string(self, path, value):
        if not isinstance(value, str) or not value:
            self.fail(path, value, "must be a non-empty string")
        return value


def _resolve_params_file(v, path, value, base_dir):
    p = Path(value)
    candidates = [p] if p.is_absolute() else [base_dir / p, config_file("iesp_vehicle_sim", value)]
    for c in candidates:
        if c.is_file():
            return c.resolve()
    v.fail(path, value, "no such car parameter file (looked in " + ", ".join(str(c) for c in candidates) + ")")


def _segments(v, raw):
    v_list = raw
    if not isinstance(v_list, list) or not v_list:
        v.fail("trajectory.segments", raw, "must be a non-empty list of pieces")
    out = []
    for i, seg in enumerate(v_list):
        p = f"trajectory.segments[{i}]"
        if not isinstance(seg, dict) or "kind" not in seg:
            v.fail(p, seg, "must be a mapping with a 'kind' (straight, arc, clothoid, lateral_shift)")
        kind = v.choice(f"{p}.kind", seg["kind"], ("straight", "arc", "clothoid", "lateral_shift"))
        if kind == "straight":
            v.mapping(p, seg, ("kind", "length"))
            out.append(Segment.straight(v.number(f"{p}.length", seg["length"], 0.0, 1e5, lo_open=True)))
        elif kind == "arc":
            v.mapping(p, seg, ("kind", "length"), ("radius", "curvature"))
            length = v.number(f"{p}.length", seg["length"], 0.0, 1e5, lo_open=True)
            if ("radius" in seg) == ("curvature" in seg):
                v.fail(p, seg, "an arc needs exactly one of 'radius' (m, < 0 = right) or 'curvature' (1/m)")
            if "radius" in seg:
                r = v.number(f"{p}.radius", seg["radius"])
                if abs(r) < 2.0:
                    v.fail(f"{p}.radius", seg["radius"], "|radius| must be >= 2 m (negative = right bend)")
                k = 1.0 / r
            else:
                k = v.number(f"{p}.curvature", seg["curvature"], -0.5, 0.5)
                if k == 0.0:
                    v.fail(f"{p}.curvature", seg["curvature"], "an arc needs a non-zero curvature (use straight)")
            out.append(Segment.arc(length, k))
        elif kind == "clothoid":
            v.mapping(p, seg, ("kind", "length", "curvature_start", "curvature_end"))
            out.append(Segment.clothoid(v.number(f"{p}.length", seg["length"], 0.0, 1e5, lo_open=True),
                                        v.number(f"{p}.curvature_start", seg["curvature_start"], -0.5, 0.5),
                                        v.number(f"{p}.curvature_end", seg["curvature_end"], -0.5, 0.5)))
        else:
            v.mapping(p, seg, ("kind", "length", "offset"))
            length = v.number(f"{p}.length", seg["length"], 0.0, 1e5, lo_open=True)
            offset = v.number(f"{p}.offset", seg["offset"], -50.0, 50.0)
            try:
                out.extend(lateral_shift(offset, length))
            except ValueError as e:
                v.fail(p, seg, str(e))
    return out


def parse_scenario(data, source="<dict>", base_dir=None) -> Scenario:
    """Validate a scenario mapping (as loaded from YAML) into a :class:`Scenario`."""
    v = _V(source)
    base_dir = Path(base_dir) if base_dir is not None else Path.cwd()
    top = v.mapping("", data, ("car", "road", "trajectory", "initial_speed", "controller", "end"),
                    ("name", "description", "pedals", "burst", "seed", "integration_step", "control_period"))
    name = v.string("name", top["name"]) if "name" in top else Path(str(source)).stem
    desc = top.get("description", "")
    if not isinstance(desc, str):
        v.fail("description", desc, "must be a string")

    car = v.mapping("car", top["car"], ("params_file",), ("max_engine_torque", "tyre_model"))
    params_file = _resolve_params_file(v, "car.params_file", v.string("car.params_file", car["params_file"]), base_dir)
    met = car.get("max_engine_torque")
    if met is not None:
        met = v.number("car.max_engine_torque", met, 0.0, 5000.0)
    tyre_model = car.get("tyre_model", DEFAULT_TYRE_MODEL)
    why = tyre_model_problem(tyre_model)
    if why:
        v.fail("car.tyre_model", tyre_model, why)

    road = v.mapping("road", top["road"], ("condition", "mu"))
    cond = v.choice("road.condition", road["condition"], ROADS)
    mu = v.number("road.mu", road["mu"], 0.0, 1.5, lo_open=True)

    tr = v.mapping("trajectory", top["trajectory"], ("segments",), ("start",))
    start = v.mapping("trajectory.start", tr.get("start", {"x": 0.0, "y": 0.0, "yaw": 0.0}), (), ("x", "y", "yaw"))
    x0 = v.number("trajectory.start.x", start.get("x", 0.0), -1e6, 1e6)
    y0 = v.number("trajectory.start.y", start.get("y", 0.0), -1e6, 1e6)
    psi0 = v.number("trajectory.start.yaw", start.get("yaw", 0.0), -2 * math.pi, 2 * math.pi)
    segs = _segments(v, tr["segments"])
    tspec = {"x0": x0, "y0": y0, "psi0": psi0,
             "segments": [{"kind": s.kind, "length": s.length, "curvature_start": s.curvature_start,
                           "curvature_end": s.curvature_end} for s in segs]}

    v0 = v.number("initial_speed", top["initial_speed"], 0.0, 120.0)

    end = v.mapping("end", top["end"], ("duration",), ("stop_below_speed",))
    duration = v.number("end.duration", end["duration"], 0.0, 3600.0, lo_open=True)
    stop_v = end.get("stop_below_speed")
    if stop_v is not None:
        stop_v = v.number("end.stop_below_speed", stop_v, 0.0, 120.0)

    ped = v.mapping("pedals", top.get("pedals") or {}, (), ("schedule", "speed_holder"))
    sched_raw = ped.get("schedule") or []
    if not isinstance(sched_raw, list):
        v.fail("pedals.schedule", sched_raw, "must be a list of [t, throttle, brake]")
    sched, t_prev = [], -math.inf
    for i, pt in enumerate(sched_raw):
        p = f"pedals.schedule[{i}]"
        if not isinstance(pt, (list, tuple)) or len(pt) != 3:
            v.fail(p, pt, "must be [t, throttle, brake]")
        t = v.number(f"{p}[0]", pt[0], 0.0, 1e6)
        if t < t_prev:
            v.fail(f"{p}[0]", pt[0], f"times must be non-decreasing (previous {t_prev:g})")
        t_prev = t
        sched.append((t, v.number(f"{p}[1]", pt[1], 0.0, 1.0), v.number(f"{p}[2]", pt[2], 0.0, 1.0)))
    holder = None
    if ped.get("speed_holder") is not None:
        sh = v.mapping("pedals.speed_holder", ped["speed_holder"], (),
                       ("speed", "from", "until", "after", "kp", "ki", "throttle_initial"))
        defaults = load_autopilot_config()["speed_holder"]
        speed = v.number("pedals.speed_holder.speed", sh.get("speed", v0), 0.0, 120.0)
        t_from = v.number("pedals.speed_holder.from", sh.get("from", 0.0), 0.0, 1e6)
        until = sh.get("until")
        if until is not None:
            until = v.number("pedals.speed_holder.until", until, t_from, 1e6)
        after = v.choice("pedals.speed_holder.after", sh.get("after", "schedule"), ("schedule", "hold"))
        holder = SpeedHolder(speed=speed,
                             kp=v.number("pedals.speed_holder.kp", sh.get("kp", defaults["kp"]), 0.0, 100.0),
                             ki=v.number("pedals.speed_holder.ki", sh.get("ki", defaults["ki"]), 0.0, 100.0),
                             throttle_initial=v.number("pedals.speed_holder.throttle_initial",
                                                       sh.get("throttle_initial", defaults["throttle_initial"]), 0.0, 1.0),
                             from_time=t_from, until=until, after=after)
    pedals = PedalPlan(sched, holder)

    burst = None
    if top.get("burst") is not None:
        b = v.mapping("burst", top["burst"], ("wheel", "time", "mu_long_burst", "mu_trasv_burst"),
                      ("deflation_duration",))
        wheel = v.choice("burst.wheel", b["wheel"], WHEEL_NAMES)
        bt = v.number("burst.time", b["time"], 0.0, duration)
        dd = v.number("burst.deflation_duration", b.get("deflation_duration", 3.0), 0.0, 600.0)
        burst = Burst(wheel, bt, dd, v.number("burst.mu_long_burst", b["mu_long_burst"], 0.0, 1.2, lo_open=True),
                      v.number("burst.mu_trasv_burst", b["mu_trasv_burst"], 0.0, 1.2, lo_open=True))

    ctrl = top["controller"]
    why = controller_problem(ctrl)
    if why:
        v.fail("controller", ctrl, why)

    seed = top.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        v.fail("seed", seed, "must be an integer >= 0")
    h = v.number("integration_step", top.get("integration_step", 0.001), 0.0, 0.01, lo_open=True)
    T = v.number("control_period", top.get("control_period", 0.005), 0.0, 0.1, lo_open=True)
    n = T / h
    if abs(n - round(n)) > 1e-9:
        v.fail("control_period", top.get("control_period", 0.005),
               f"must be a whole multiple of integration_step = {h:g}")
    nd = duration / T
    if abs(nd - round(nd)) > 1e-6:
        v.fail("end.duration", end["duration"], f"must be a whole number of control periods ({T:g} s)")
    return Scenario(name=name, description=desc, source=str(source), car_params_file=params_file,
                    max_engine_torque=met, road_condition=cond, road_mu=mu, trajectory_spec=tspec,
                    initial_speed=v0, pedals=pedals, burst=burst, controller=ctrl, duration=duration,
                    stop_below_speed=stop_v, seed=seed, integration_step=h, control_period=T,
                    tyre_model=tyre_model)


def load_scenario(path) -> Scenario:
    """Load and validate ``path``; ScenarioError (naming the file) on any problem."""
    path = Path(path)
    data = read_yaml(path, ScenarioError)
    return parse_scenario(data, source=str(path), base_dir=path.parent)
