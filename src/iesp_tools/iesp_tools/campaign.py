"""Campaigns: a YAML file that expands into many scenarios, run in parallel, resumable, with a report.

    iesp-campaign run campaigns/paper.yaml [--workers N] [--mode graph|inprocess] [--truth] [--out DIR]
    iesp-campaign report DIR
    iesp-campaign truth-report TRUTH_DIR ESTIMATES_DIR     # estimation vs control (campaign_truth.py)

A campaign file (see ``campaigns/README.md``)::

    name: paper                              # ? default: the file's stem
    description: ...                         # ?
    base: ../scenarios/paper_bend100_rr_burst_iesp.yaml   # relative to the campaign file
    timeout: 600                             # ? s, wall-clock limit of one graph run
    vary:                                    # every key optional; the product of all lists
      burst_wheel: [FL, FR, RL, RR]          # or "none" (no burst)
      mu_burst: [0.8, 0.05]                  # sets burst.mu_long_burst and burst.mu_trasv_burst
      trajectory: [straight, bend100, bend75_left]   # or "none" (the base file's path and pedals)
      speed_kmh: [95, 130]                   # or per trajectory: {straight: [95, 250], bend100: [60, 95]}
      max_engine_torque: [null, 200]         # N m; null = the car file's
      controller: [iesp, linear, none]
      seed: [0]
      burst_time: [4.5]                      # s, on a preset (default: the preset's)
      road.mu: [0.9, 0.6]                    # any other key: a field of the scenario by its dotted
      burst.deflation_duration: [0.1, 3.0]   #   path (list items by index: trajectory.segments.1.radius),
                                             #   set after the named axes above

Trajectories (t = 0 at the start of the path; ``scenarios/generate_matrix.py`` writes this expansion as files):
``straight``: burst at 3 s, brake pedal 0.25 from 4 s to 5 s on, and a 3 m pull-over to the right
(4 clothoids over 4 s of travel, at least 100 m, from where the car is at about 4.2 s: 0.15 g at
most), end at 20 s or below 0.5 m/s;
``bend<R>`` / ``bend<R>_left`` (``bend100``, ``bend50``: the paper's): right / left bend of R m
(0.8 R clothoid entry, arc), burst at 6 s, throttle held after the burst, 20 s. A speed holder keeps
the speed until the burst; ``burst_time`` moves the burst and what follows it. A bend speed beyond
90 % of the car's lateral limit on the scenario's road, or a burst less than 1 s into the arc, is
refused. ``cases:`` (a list of vary mappings, each with vary's axes) makes a campaign a union of
products (``campaigns/README.md``).

The expanded scenarios are written to ``DIR/scenarios/<name>.yaml`` (each can be run alone with
``scripts/run_scenario.sh``) and all validated before the first run. Results go to
``DIR/results.sqlite`` (table ``results``, one row per scenario, keyed by its name, which encodes
its parameters; the named axes as columns, every axis, dotted paths included, as JSON in column
``params``: a new axis needs no new column) as each run finishes, and to
``DIR/results.csv``. A rerun skips every scenario whose row is ``ok`` for the same scenario file
content (sha256), mode and code (``code_sha``: sha256 of the packages' Python and config files);
a killed campaign loses only its runs in flight. Table ``events`` logs
each run's submission (``start``) and end with the invocation (``session``). The runs execute on
Dask (``cluster.pool``: an embedded cluster of ``--workers`` processes, or ``--scheduler``'s). Graph runs keep their directory
(params, logs, summary.json, bag) under ``DIR/runs/``.
"""
from __future__ import annotations

import argparse
import csv
import fcntl
import hashlib
import itertools
import json
import math
import os
import re
import signal
import sqlite3
import subprocess
import sys
import time
from concurrent.futures import FIRST_COMPLETED, wait
from dataclasses import dataclass
from pathlib import Path

import yaml

from typing import Annotated, Literal, Optional, Union

from pydantic import AfterValidator, ConfigDict, Discriminator, Field, Tag, ValidationError, model_validator

from iesp_common import flags as flags_, limits
from iesp_common.constants import G
from iesp_common.config import excerpt, read_yaml
from iesp_common.limits import Range
from iesp_common.schema import StrictModel, by_rule, error_text, number, optional_number, problem, within
from iesp_common.wheels import WHEEL_NAMES

from iesp_scenario.scenario import ScenarioError, controller_problem, external_node, parse_scenario, safe_name

from . import cluster
from .cluster import ClusterError, pool

#: the fixed trajectory presets; a bend is any ``bend<R>`` (right) or ``bend<R>_left`` (see BEND)
TRAJECTORIES = ("none", "straight")
#: the bend presets' names: radius in whole metres, right by default (the paper's bends), ``_left``
BEND = re.compile(r"^bend([1-9][0-9]*)(_left)?$")
BEND_RADIUS = Range(20.0, 2000.0, "m")
#: the saloon's steady lateral limit per unit road mu (0.805 g measured on mu 0.9, front-axle
#: limited: README), taken as proportional to the road's mu for wet and snow roads
LATERAL_LIMIT_PER_MU = 0.805 / 0.9
#: a bend preset's speed may ask at most this share of that limit before the burst (95 km/h on
#: 100 m, the paper's case, is 0.71 g = 88 %; 70 km/h on 50 m, 0.77 g = 96 %, already slides)
BEND_MARGIN = 0.9
#: s in the arc before a bend preset's burst (the paper's slowest bend, 60 km/h on 100 m, has 1.2 s)
BEND_SETTLE = 1.0
VARY_KEYS = ("burst_wheel", "mu_burst", "trajectory", "speed_kmh", "max_engine_torque", "controller", "seed",
             "burst_time")
PARAMS = ("trajectory", "speed_kmh", "burst_wheel", "mu_burst", "max_engine_torque", "controller", "seed",
          "burst_time")
#: the Summary fields kept per run (metrics.Summary: spin speed-gated; the last six since issue 17)
METRICS = ("duration", "max_abs_beta_deg", "spin", "spin_time", "max_trajectory_error", "mean_trajectory_error",
           "max_yaw_rate_error_deg_s", "final_speed", "distance", "spin_speed", "heading_spin", "heading_spin_time",
           "road_departure", "departure_time", "max_departure")
#: the METRICS that are verdicts (stored as 0 / 1)
VERDICTS = ("spin", "heading_spin", "road_departure")
COLUMNS = ("name",) + PARAMS + ("status", "exit_code", "mode") + METRICS + ("flags",) + (
    "error", "wall_time", "run_dir", "worker", "scenario_sha", "code_sha", "session", "finished_at", "params")
#: a dotted-path axis: scenario keys, list items by index (road.mu, trajectory.segments.1.radius)
PATH_AXIS = re.compile(r"^[a-z_][a-z0-9_]*(\.([a-z_][a-z0-9_]*|[0-9]+))*$")
#: the scenario fields each named axis writes: a path axis may not write them too
NAMED_WRITES = {"burst_wheel": ("burst.wheel",), "mu_burst": ("burst.mu_long_burst", "burst.mu_trasv_burst"),
                "controller": ("controller",), "seed": ("seed",), "burst_time": ("burst.time", "pedals"),
                "trajectory": ("trajectory", "pedals", "end", "initial_speed", "burst.time"),
                "speed_kmh": ("initial_speed", "pedals.speed_holder.speed"),
                "max_engine_torque": ("car.max_engine_torque",)}
#: s between two rewrites of results.csv while a campaign runs (it is written whole; results.sqlite
#: gets every row as it arrives, and the CSV is complete when the campaign ends or stops)
CSV_EVERY_S = 2.0
#: the packages whose code and calibration files make a result (their fingerprint is in every row)
#: (iesp_tools: the in-process mode and the run orchestration; its TOOL_MODULES are left out)
CODE_PACKAGES = ("iesp_common", "iesp_vehicle_sim", "iesp_scenario", "iesp_tools", "iesp_autopilot", "iesp_abs",
                 "iesp_controller")


#: iesp_tools modules that compute no result (left out of the code fingerprint: a change to the
#: campaign runner, its report or the calibration tool reruns nothing)
TOOL_MODULES = ("campaign", "calibrate", "cluster")


class CampaignError(ValueError):
    """An invalid campaign: ``<file>: field '<path>' = <value>: <why>``."""


# ------------------------------------------------------------------------------------ expansion

@dataclass
class Item:
    name: str
    params: dict          # PARAMS -> value
    data: dict            # the scenario mapping
    path: Path | None = None
    sha: str = ""


def _fail(src, path, value, why):
    raise CampaignError(f"{src}: field '{path}' = {excerpt(value)}: {why}")


def _distinct(values):
    if values is not None and len(set(map(repr, values))) != len(values):
        raise problem("has duplicate values", values)
    return values


def _values(item, description):
    """A non-empty list of distinct ``item`` values (a vary key)."""
    return Annotated[Optional[Annotated[list[item], Field(min_length=1), AfterValidator(_distinct)]],
                     Field(description=description)]


SPEED_KMH = Range(0.0, 430.0, "km/h")
#: a preset's burst time [s]: at least 1 s of settled driving before it, 6 s of run after it
BURST_TIME = Range(1.0, 14.0, "s")
SpeedList = Annotated[list[number(SPEED_KMH, "initial speed")], Field(min_length=1), AfterValidator(_distinct)]


def bend_of(kind: str) -> tuple[float, float] | None:
    """(radius [m], direction: -1 right, +1 left) of a bend preset's name, None for another preset."""
    m = BEND.match(kind)
    return None if m is None else (float(m.group(1)), 1.0 if m.group(2) else -1.0)


def trajectory_problem(kind) -> str | None:
    """Why ``kind`` is not a trajectory preset (None: it is one)."""
    if kind in TRAJECTORIES:
        return None
    bend = bend_of(kind) if isinstance(kind, str) else None
    if bend is None:
        return f"must be one of {', '.join(TRAJECTORIES)} or a bend bend<R> (right) / bend<R>_left, R in whole m"
    if bend[0] not in BEND_RADIUS:
        return f"bend radius must be {BEND_RADIUS.requirement()}"
    return None


Trajectory = Annotated[str, Field(strict=True), AfterValidator(by_rule(trajectory_problem))]


class Vary(StrictModel):
    """The campaign's axes: every key is optional; the scenarios are the product of all lists."""
    burst_wheel: _values(Literal[WHEEL_NAMES + ("none",)], "tyre that bursts, or none (no burst)") = None
    mu_burst: _values(number(limits.BURST_MU, "friction coefficient"), "sets burst.mu_long_burst and "
                      "burst.mu_trasv_burst [1]") = None
    trajectory: _values(Trajectory, "a preset path (straight, bend<R>, bend<R>_left), or none (the base "
                        "file's path and pedals)") = None
    speed_kmh: Optional[Annotated[
        Union[Annotated[SpeedList, Tag("<list>")],
              Annotated[dict[Trajectory, SpeedList], Tag("<per trajectory>")]],
        Discriminator(lambda v: "<per trajectory>" if isinstance(v, dict) else "<list>")]] = Field(
        None, description="initial speeds [km/h], or per trajectory: {straight: [95, 250], bend100: [60, 95]}")
    max_engine_torque: _values(Optional[Annotated[float, Field(strict=True, allow_inf_nan=False),
                                                  within(limits.MAX_ENGINE_TORQUE)]],
                               "car.max_engine_torque [N m]; null: the car file's") = None
    controller: _values(Annotated[str, Field(strict=True), AfterValidator(by_rule(controller_problem))],
                        "a registered controller or '<package>/<executable>'") = None
    seed: _values(Annotated[int, Field(strict=True), within(limits.SEED)],
                  "seed of the sensor noise") = None
    burst_time: _values(number(BURST_TIME, "burst time"), "time of the burst on a trajectory preset, "
                        "from the start of the path (default: the preset's, 3 s straight, 6 s bends); "
                        "the speed is held until it and the straight's braking and pull-over follow it") = None

    @model_validator(mode="wrap")
    @classmethod
    def _speeds_per_trajectory(cls, data, handler):
        """Speeds per trajectory: those of exactly the trajectories varied (errors quote the file's value)."""
        m = handler(data)
        if isinstance(m.speed_kmh, dict):
            trajectories = m.trajectory or ["none"]
            for t in m.speed_kmh:
                if t not in trajectories:
                    raise problem(f"not a trajectory of vary.trajectory ({', '.join(trajectories)})",
                                  data["speed_kmh"][t], "speed_kmh", t)
            for t in trajectories:
                if t not in m.speed_kmh:
                    raise problem("missing: give the speeds of every trajectory", None, "speed_kmh", t)
        return m


class CampaignModel(StrictModel):
    """An IESP campaign file: a base scenario and the axes it is varied along."""
    model_config = ConfigDict(title="IESP campaign")
    name: Optional[Annotated[str, Field(strict=True), AfterValidator(safe_name)]] = Field(
        None, description="the campaign's name, which names its output directory (default: the file's stem)")
    description: str = Field("", strict=True, description="free text")
    base: str = Field(min_length=1, strict=True, description="the base scenario file, relative to the campaign file")
    timeout: optional_number(Range(0.0, 1e6, "s", lo_open=True), "wall-clock limit of one graph run") = None
    vary: Optional[Vary] = Field(None, description="the axes (null: the base scenario alone)")
    cases: Optional[Annotated[list[dict], Field(min_length=1)]] = Field(
        None, description="a list of products, each a vary mapping with the axes of vary (the ones every case "
                          "shares; a key in both is an error); the campaign is their union (e.g. snow roads only "
                          "at the speeds the car can take there)")


class _Cases(StrictModel):
    """The cases of a campaign, each with the shared axes of its vary (validated as one mapping each)."""
    cases: list[Vary]


#: s of travel over which the straight preset pulls over 3 m: the 4 clothoids' peak curvature is
#: 8 d / L^2, so the peak lateral acceleration is 8 d / T^2 = 1.5 m/s^2 (0.15 g) at every speed
#: (a fixed 100 m would ask 0.76 g at 200 km/h and 1.18 g at 250)
STOP_ASIDE_TIME = 4.0


def trajectory_preset(kind: str, v: float, burst_time: float | None = None) -> dict:
    """Segments, pedals, burst time and end of a trajectory preset at speed v (m/s): ``straight``,
    or a bend ``bend<R>`` (right, as the paper's) / ``bend<R>_left`` of radius R m."""
    if kind == "straight":
        tb = 3.0 if burst_time is None else burst_time   # pull-over from where the car is 1.2 s after it
        return {"segments": [{"kind": "straight", "length": round(max(50.0, v * (tb + 1.2)), 3)},
                             {"kind": "lateral_shift", "length": round(max(100.0, v * STOP_ASIDE_TIME), 1),
                              "offset": -3.0},
                             {"kind": "straight", "length": round(v * 25.0 + 100.0, 1)}],
                "pedals": {"speed_holder": {"speed": round(v, 4), "until": tb, "after": "schedule"},
                           "schedule": [[0.0, 0.0, 0.0], [tb + 1.0, 0.0, 0.0], [tb + 2.0, 0.0, 0.25]]},
                "burst_time": tb, "end": {"duration": tb + 17.0, "stop_below_speed": 0.5}}
    r, side = bend_of(kind)
    k = side / r
    tb = 6.0 if burst_time is None else burst_time
    return {"segments": [{"kind": "clothoid", "length": 0.8 * r, "curvature_start": 0.0, "curvature_end": k},
                         {"kind": "arc", "length": round(v * (tb + 16.0), 1), "radius": side * r},
                         {"kind": "clothoid", "length": 0.8 * r, "curvature_start": k, "curvature_end": 0.0},
                         {"kind": "straight", "length": 300.0}],
            "pedals": {"speed_holder": {"speed": round(v, 4), "until": tb, "after": "hold"}},
            "burst_time": tb, "end": {"duration": tb + 14.0}}


def scenario_name(p: dict, base_name: str) -> str:
    traj = base_name if p["trajectory"] == "none" else p["trajectory"]
    wheel = "noburst" if p["burst_wheel"] == "none" else f"{p['burst_wheel'].lower()}_mu{p['mu_burst']:g}"
    name = f"{traj}_{p['speed_kmh']:g}kmh_{wheel}_{p['controller'].replace('/', '-')}"
    if p["max_engine_torque"] is not None:
        name += f"_T{p['max_engine_torque']:g}"
    name += f"_s{p['seed']}" if p["seed"] else ""
    name += f"_tb{p['burst_time']:g}" if p.get("burst_time") is not None else ""
    for k, v in path_axes(p).items():   # road.mu = 0.6 -> _road.mu0.6
        name += "_" + re.sub(r"[^A-Za-z0-9_.+-]", "-", f"{k}{'-' if isinstance(v, dict) else ''}{axis_label(v)}")
    return name


def axis_label(v, sep: str = "-") -> str:
    """A dotted-path axis value as a scenario name's suffix: a number with %g, a mapping (a whole
    event, say) as its values joined by ``sep``, its ``type`` first and the others by key, so that
    the name does not depend on the order the file writes them in (``{type: sensor_drift, sensor:
    yaw_rate, rate: 0.02, time: 4, duration: 10}`` -> ``sensor_drift-10-0.02-yaw_rate-4``),
    anything else as JSON."""
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, dict):
        keys = sorted(v, key=lambda k: (k != "type", k))
        return sep.join(axis_label(v[k], sep) for k in keys)
    return json.dumps(v, separators=(",", ":")).strip('"')


def _split_axes(raw):
    """A vary mapping split into (named axes for the model, dotted-path keys)."""
    if not isinstance(raw, dict):
        return raw, []
    keys = [k for k in raw if k not in VARY_KEYS]
    return {k: v for k, v in raw.items() if k not in keys}, keys


def load_campaign(path) -> tuple[dict, list[Item]]:
    """Read and validate a campaign file; (campaign mapping, expanded scenarios, each validated).
    A file gives one product (``vary``) or a list of them (``cases``): the scenarios of every case,
    a point given by two cases run once."""
    path = Path(path)
    src = str(path)
    top = read_yaml(path, CampaignError)
    # the named axes are the model's; any other key of vary (of each case) is a dotted-path axis
    # (checked below, against the base scenario)
    raw_vary = top.get("vary") if isinstance(top, dict) else None
    raw_cases = top.get("cases") if isinstance(top, dict) else None
    data = dict(top) if isinstance(top, dict) else top
    if isinstance(raw_vary, dict):
        data["vary"] = _split_axes(raw_vary)[0]
    if isinstance(raw_cases, list):
        for i, c in enumerate(raw_cases):
            both = sorted(set(c) & set(raw_vary), key=str) if isinstance(c, dict) and isinstance(raw_vary, dict) else []
            if both:
                _fail(src, f"cases[{i}].{both[0]}", c[both[0]], "is an axis of vary already (vary: the axes every "
                      "case shares; give it in one place)")
    try:
        m = CampaignModel.model_validate(data)
    except ValidationError as e:
        raise CampaignError(error_text(src, e)) from None
    name = m.name or path.stem
    base_path = (path.parent / m.base).resolve()
    try:
        base = read_yaml(base_path, ScenarioError)
    except ScenarioError as e:
        _fail(src, "base", m.base, f"cannot read the base scenario: {e}")
    try:
        base_sc = parse_scenario(base, str(base_path), base_path.parent)
    except ScenarioError as e:
        _fail(src, "base", m.base, f"invalid base scenario: {e}")
    shared = raw_vary if isinstance(raw_vary, dict) else {}
    if m.cases is None:
        products = [("vary", m.vary or Vary(), shared)]
    else:   # each case with the shared axes (checked as one vary mapping: e.g. speeds per trajectory)
        merged = [{**shared, **c} for c in raw_cases]
        try:
            cases = _Cases.model_validate({"cases": [_split_axes(c)[0] for c in merged]}).cases
        except ValidationError as e:
            raise CampaignError(error_text(src, e)) from None
        products = [(f"cases[{i}]", c, raw) for i, (c, raw) in enumerate(zip(cases, merged))]
    items, seen = [], {}
    for where, vary, raw in products:
        for it in _expand_product(src, where, vary, raw, base, base_path, base_sc, m.description, seen):
            items.append(it)
    for it in items:
        try:
            parse_scenario(it.data, f"{src}: scenario {it.name} ({params_text(it.params)})", base_path.parent)
        except ScenarioError as e:
            raise CampaignError(str(e)) from None
    return {"name": name, "description": m.description, "timeout": m.timeout, "source": src,
            "base": str(base_path)}, items


def _expand_product(src, where, vary: Vary, raw: dict, base, base_path, base_sc, description, seen):
    """The scenarios of one product of axes (``where``: vary or cases[<i>], for the errors);
    ``seen``: name -> parameters of the points expanded so far (shared by the cases)."""
    paths = {k: _path_axis(src, k, raw, base, where) for k in _split_axes(raw)[1]}
    b = base.get("burst") or {}
    lists = {
        "burst_wheel": vary.burst_wheel or [b.get("wheel", "none")],
        "mu_burst": vary.mu_burst or [b.get("mu_long_burst")],
        "trajectory": vary.trajectory or ["none"],
        "max_engine_torque": vary.max_engine_torque or [(base.get("car") or {}).get("max_engine_torque")],
        "controller": vary.controller or [base_sc.controller],
        "seed": vary.seed or [base_sc.seed],
        "burst_time": vary.burst_time or [None],
    }
    if vary.speed_kmh is None:
        speed_of = {t: [round(base_sc.initial_speed * 3.6, 3)] for t in lists["trajectory"]}
    elif isinstance(vary.speed_kmh, dict):
        speed_of = vary.speed_kmh
    else:
        speed_of = {t: vary.speed_kmh for t in lists["trajectory"]}
    if "burst" not in base or base["burst"] is None:
        if any(w != "none" for w in lists["burst_wheel"]) and lists["mu_burst"] == [None]:
            _fail(src, f"{where}.mu_burst", None, "the base scenario has no burst: give mu_burst")
    if vary.burst_time is not None and "none" in lists["trajectory"]:
        _fail(src, f"{where}.burst_time", raw.get("burst_time"), "a burst time needs a trajectory preset "
              "(vary.trajectory): the base's own path keeps its burst time (vary burst.time for it)")
    items = []
    for traj in lists["trajectory"]:
        for wheel, mu, v_kmh, torque, ctrl, seed, tb, *at in itertools.product(
                lists["burst_wheel"], lists["mu_burst"], speed_of[traj], lists["max_engine_torque"],
                lists["controller"], lists["seed"], lists["burst_time"], *paths.values()):
            p = {"trajectory": traj, "speed_kmh": float(v_kmh), "burst_wheel": wheel,
                 "mu_burst": None if wheel == "none" or mu is None else float(mu),
                 "max_engine_torque": torque, "controller": ctrl, "seed": seed,
                 "burst_time": None if tb is None else float(tb), **dict(zip(paths, at))}
            nm = scenario_name(p, base_sc.name)
            if nm in seen:
                if p == seen[nm]:
                    continue    # e.g. burst_wheel none x several mu, or a point of two cases: one run
                _fail(src, where, raw, f"two scenarios would be named {nm}")
            seen[nm] = p
            it = Item(nm, p, expand(base, base_path, p, nm, description))
            _check_bend_speed(src, where, it)
            items.append(it)
    return items


def _check_bend_speed(src, where, it: Item):
    """A bend preset's speed must be one the car can take before the burst on the scenario's road:
    V^2 / R within BEND_MARGIN of the lateral limit LATERAL_LIMIT_PER_MU * road mu * g; and its
    burst must come in steady cornering, BEND_SETTLE s into the arc at least."""
    bend = bend_of(it.params["trajectory"])
    if bend is None:
        return
    v = it.params["speed_kmh"] / 3.6
    if v <= 0.0:
        _fail(src, f"{where}.speed_kmh", it.params["speed_kmh"], f"scenario {it.name}: a bend preset needs a speed "
              "above 0 (the car would never reach its arc)")
    road = it.data.get("road")
    mu = road.get("mu") if isinstance(road, dict) else None
    if isinstance(mu, bool) or not isinstance(mu, (int, float)):
        return          # a road.mu that is no number (a dotted axis): the scenario's validation names it
    mu = float(mu)
    ay, limit = v * v / bend[0], LATERAL_LIMIT_PER_MU * mu * G
    if ay > BEND_MARGIN * limit:
        _fail(src, f"{where}.speed_kmh", it.params["speed_kmh"],
              f"scenario {it.name}: {ay / G:.2f} g on the {bend[0]:g} m bend is beyond {BEND_MARGIN:.0%} of the car's "
              f"lateral limit on road mu {mu:g} ({limit / G:.2f} g): the car would slide before the burst")
    entry = 0.8 * bend[0] / v   # the clothoid entry's travel time (trajectory_preset)
    tb = it.data["burst"]["time"] if it.data.get("burst") else None
    if tb is not None and tb < entry + BEND_SETTLE:
        _fail(src, f"{where}.burst_time", tb, f"scenario {it.name}: the burst must come at least {BEND_SETTLE:g} s "
              f"into the arc (the entry takes {entry:.1f} s at this speed): give a later burst_time")



def _path_axis(src, key, vary, base, where="vary"):
    """The values of the dotted-path axis ``key``, after checking that the field exists in the
    base scenario (write an optional field there to vary it: a typo must not become a new axis)
    and that no named axis of the same campaign writes that field."""
    if not isinstance(key, str) or not PATH_AXIS.match(key):
        _fail(src, f"{where}.{key}", vary[key], f"unknown key: neither a named axis ({', '.join(VARY_KEYS)}) "
                                             "nor a dotted path of a scenario field (e.g. road.mu)")
    try:
        get_path(base, key)
    except KeyError as e:
        _fail(src, f"{where}.{key}", vary[key], f"the base scenario has no field {e.args[0]} "
                                             f"(named axes: {', '.join(VARY_KEYS)})")
    for axis, writes in NAMED_WRITES.items():
        hit = [w for w in writes if key == w or key.startswith(w + ".") or w.startswith(key + ".")]
        if axis in vary and hit:
            _fail(src, f"{where}.{key}", vary[key], f"the named axis {where}.{axis} sets {hit[0]} already")
    values = vary[key]
    if not isinstance(values, list) or not values:
        _fail(src, f"{where}.{key}", values, "must be a non-empty list")
    try:   # (the values go into the scenario names and the results' JSON params column)
        texts = {json.dumps(v, sort_keys=True) for v in values}
    except (TypeError, ValueError):   # bytes, dates, sets, a mapping with non-string keys
        _fail(src, f"{where}.{key}", values, "must hold plain values (numbers, strings, booleans, null, and lists "
              "or mappings of them with string keys)")
    if len(texts) != len(values):
        _fail(src, f"{where}.{key}", values, "has duplicate values")
    return values


def path_axes(p: dict) -> dict:
    """The dotted-path axes of a point's parameters (in the campaign's order)."""
    return {k: v for k, v in p.items() if k not in PARAMS}


#: the named axes shown in a scenario's description only when given (added after the first ones,
#: so that the scenarios of a campaign without them stay the same files)
OPTIONAL_PARAMS = ("burst_time",)


def params_text(p: dict) -> str:
    return ", ".join(f"{k}={p[k]}" for k in (*PARAMS, *path_axes(p)) if not (k in OPTIONAL_PARAMS and p.get(k) is None))


def get_path(tree, path: str):
    """The node at ``path`` (dotted; a part of digits indexes a list, any other part keys a
    mapping); KeyError naming the first part that is missing."""
    node, parts = tree, path.split(".")
    for i, part in enumerate(parts):
        if isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        elif isinstance(node, dict) and not part.isdigit() and part in node:
            node = node[part]
        else:
            raise KeyError(".".join(parts[:i + 1]))
    return node


def set_path(d: dict, path: str, value):
    """Set the field at ``path`` (dotted, list items by index) of the scenario mapping ``d``."""
    *parents, leaf = path.split(".")
    for part in parents:
        d = d[int(part)] if isinstance(d, list) else d[part]
    if isinstance(d, list):
        d[int(leaf)] = value
    else:
        d[leaf] = value


def expand(base: dict, base_path: Path, p: dict, name: str, description: str) -> dict:
    """The scenario mapping of one point of the campaign."""
    d = json.loads(json.dumps(base))     # deep copy
    d["name"] = name
    d["description"] = f"campaign {description!r}: {params_text(p)}".strip()
    car = d["car"]
    pf = Path(car["params_file"])
    if not pf.is_absolute() and (base_path.parent / pf).is_file():
        car["params_file"] = str((base_path.parent / pf).resolve())   # the expanded file lives elsewhere
    if p["max_engine_torque"] is None:
        car.pop("max_engine_torque", None)
    else:
        car["max_engine_torque"] = p["max_engine_torque"]
    v = round(p["speed_kmh"] / 3.6, 4)
    burst_time = (d.get("burst") or {}).get("time", 6.0)
    if p["trajectory"] == "none":
        d["initial_speed"] = v
        sh = (d.get("pedals") or {}).get("speed_holder")
        if sh is not None:
            sh["speed"] = v
    else:
        pre = trajectory_preset(p["trajectory"], v, p.get("burst_time"))
        d["trajectory"] = {"start": {"x": 0.0, "y": 0.0, "yaw": 0.0}, "segments": pre["segments"]}
        d["pedals"], d["end"], d["initial_speed"] = pre["pedals"], pre["end"], v
        burst_time = pre["burst_time"]
    if p["burst_wheel"] == "none":
        d["burst"] = None
    else:
        d["burst"] = {"wheel": p["burst_wheel"], "time": burst_time,
                      "deflation_duration": (d.get("burst") or {}).get("deflation_duration", 3.0),
                      "mu_long_burst": p["mu_burst"], "mu_trasv_burst": p["mu_burst"]}
    d["controller"], d["seed"] = p["controller"], p["seed"]
    for k, v in path_axes(p).items():
        if not (d["burst"] is None and k.startswith("burst.")):   # no burst: nothing of it to set
            set_path(d, k, v)
    return d


def write_scenarios(items: list[Item], out: Path):
    """Write each expanded scenario as DIR/scenarios/<name>.yaml (unchanged files are not rewritten)."""
    sdir = out / "scenarios"
    sdir.mkdir(parents=True, exist_ok=True)
    for it in items:
        text = yaml.safe_dump(it.data, sort_keys=False)
        it.path, it.sha = sdir / f"{it.name}.yaml", hashlib.sha256(text.encode()).hexdigest()
        if not it.path.exists() or it.path.read_text() != text:
            it.path.write_text(text)


# ------------------------------------------------------------------------------------ results

def open_db(path: Path) -> sqlite3.Connection:
    db = sqlite3.connect(str(path), timeout=30)
    cols = ", ".join(f"{c} {'TEXT PRIMARY KEY' if c == 'name' else ''}" for c in COLUMNS)
    db.execute(f"CREATE TABLE IF NOT EXISTS results ({cols})")
    have = {r[1] for r in db.execute("PRAGMA table_info(results)")}
    for c in COLUMNS:
        if c not in have:     # a table of an older version of this module
            db.execute(f"ALTER TABLE results ADD COLUMN {c}")
    db.execute("CREATE TABLE IF NOT EXISTS events (name TEXT, session TEXT, event TEXT, time REAL, info TEXT)")
    db.commit()
    return db


def code_fingerprint(controller_names=()) -> str:
    """sha256 of the Python files and config/*.yaml of the packages that compute a result, as this
    process imports them (TOOL_MODULES excepted: a change to the report or the calibration tool reruns nothing),
    and of the top-level package of each plug-in controller in ``controller_names`` that lives
    outside them (so a changed plug-in reruns its scenarios)."""
    import importlib
    from iesp_common import controllers
    from iesp_common.config import config_file
    h = hashlib.sha256()
    registered = controllers.registered()
    plugins = sorted({registered[n].module.split(".")[0] for n in controller_names if n in registered}
                     - set(CODE_PACKAGES))
    for pkg in (*CODE_PACKAGES, *plugins):
        d = Path(importlib.import_module(pkg).__file__).resolve().parent
        files = [f for f in sorted(d.rglob("*.py")) if not f.name.startswith(TOOL_MODULES)]
        if pkg in CODE_PACKAGES:
            cfg = config_file(pkg, "x").parent
            files += sorted(cfg.glob("*.yaml")) if cfg.is_dir() else []
        for f in files:
            h.update(f"{pkg}/{f.relative_to(d) if f.is_relative_to(d) else 'config/' + f.name}\0".encode())
            h.update(f.read_bytes())
    return h.hexdigest()


def git_commit() -> str | None:
    """The git commit of the source tree this module runs from (short hash, "+src changes" when
    src/ has uncommitted changes), for the report's first lines; None outside a git checkout."""
    src = Path(__file__).resolve().parents[2]   # src/iesp_tools/iesp_tools/campaign.py -> src/
    try:
        head = subprocess.run(["git", "-C", str(src), "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, timeout=10)
        dirty = subprocess.run(["git", "-C", str(src), "status", "--porcelain", "--", "."], capture_output=True,
                               text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    if head.returncode != 0:
        return None
    return head.stdout.strip() + (" +src changes" if dirty.returncode == 0 and dirty.stdout.strip() else "")


def finished(db, items: list[Item], mode: str, code: str | None = None) -> set:
    """Names of the scenarios already run to their end with the same file content, mode and code."""
    done = {(n, s, m, c) for n, s, m, c in
            db.execute("SELECT name, scenario_sha, mode, code_sha FROM results WHERE status = 'ok'")}
    return {it.name for it in items if (it.name, it.sha, mode, code) in done}


def record(db, row: dict):
    db.execute(f"INSERT OR REPLACE INTO results ({', '.join(COLUMNS)}) VALUES ({', '.join('?' * len(COLUMNS))})",
               [row.get(c) for c in COLUMNS])
    db.execute("INSERT INTO events VALUES (?, ?, 'end', ?, ?)", (row["name"], row["session"], time.time(), row["status"]))
    db.commit()


def read_results(db) -> list[dict]:
    """Every row, with its dotted-path axes (from column ``params``) as keys of their own. A table
    of an older version of this module (not opened by :func:`open_db`) gives the columns it has."""
    have = {r[1] for r in db.execute("PRAGMA table_info(results)")}
    cols = [c for c in COLUMNS if c in have]
    cur = db.execute(f"SELECT {', '.join(cols)} FROM results ORDER BY name")
    rows = []
    for r in cur:
        row = dict(zip(cols, r))
        row.update(path_axes(json.loads(row["params"])) if row.get("params") else {})
        rows.append(row)
    return rows


def export_csv(db, path: Path):
    rows = read_results(db)
    cols = list(COLUMNS[:-1]) + sorted({k for r in rows for k in r} - set(COLUMNS))   # the JSON as its axes
    tmp = path.with_suffix(".csv.tmp")
    with tmp.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for r in rows:
            w.writerow([r.get(c) for c in cols])
    os.replace(tmp, path)


def finished_runs(d: Path) -> dict:
    """The finished runs (status ok) of a campaign directory by name: from its results.sqlite,
    or from a kept results.csv (campaigns/results/...) where there is no database."""
    d = Path(d)
    if (d / "results.sqlite").is_file():
        with sqlite3.connect(d / "results.sqlite") as db:
            return {r["name"]: r for r in read_results(db) if r["status"] == "ok"}
    if (d / "results.csv").is_file():
        with (d / "results.csv").open(newline="") as f:
            rows = list(csv.DictReader(f))
        def value(m, v):   # the CSV holds repr()s: float() reads them back exactly
            return None if v in ("", "None") else int(v) if m in VERDICTS else float(v)
        return {r["name"]: {**r, **{m: value(m, r[m]) for m in METRICS if m in r}} for r in rows if r["status"] == "ok"}
    raise CampaignError(f"{d}: no results.sqlite or results.csv (not a campaign directory)")


def _close(x, y, rtol) -> bool:
    if x == y:
        return True
    if rtol is None or x is None or y is None:
        return False
    return abs(x - y) <= rtol * max(abs(x), abs(y))


def compare(dir_a: Path, dir_b: Path, stream=None, rtol: float | None = None) -> int:
    """Compare the finished runs of two campaign directories (e.g. the graph and the in-process
    mode of one campaign, or a new code version against kept results), metric by metric.
    ``rtol`` None: exactly; 0: every run finished in both is the same to the last bit, 1: some
    differ (listed). With ``rtol``: 0 when every run has the same spin verdict and every metric of
    a run that does not spin is within ``rtol`` (relative); a spinning run's metrics beyond it are
    listed as chaotic but do not fail. CampaignError: a directory holds no results."""
    stream = stream or sys.stdout
    a, b = finished_runs(dir_a), finished_runs(dir_b)
    both = sorted(a.keys() & b.keys())
    has = lambda runs, m: all(m in r for r in runs.values())   # a result of an older version lacks some
    metrics = [m for m in METRICS if has(a, m) and has(b, m)]
    differ = [(n, m, a[n][m], b[n][m]) for n in both for m in metrics if not _close(a[n][m], b[n][m], rtol)]
    codes = {r.get("code_sha") for r in (*a.values(), *b.values())}
    tol = "to the last bit" if rtol is None else f"within {rtol:g} relative"
    stream.write(f"{len(both)} runs finished in both ({len(a)} in {dir_a}, {len(b)} in {dir_b}); "
                 f"{len(both) - len({n for n, *_ in differ})} the same {tol} in every metric ({', '.join(metrics)})\n")
    for d, runs in ((dir_a, a), (dir_b, b)):
        missing = [m for m in METRICS if not has(runs, m)]
        if missing:
            stream.write(f"not compared: {', '.join(missing)} (missing in {d}, a result of an older version)\n")
    if len(codes) > 1:
        stream.write(f"note: the runs come from {len(codes)} different versions of the code (code_sha)\n")
    failing = differ
    if rtol is not None:
        verdicts = [n for n in both if a[n]["spin"] != b[n]["spin"]]
        stream.write(f"spin verdict: {len(both) - len(verdicts)} of {len(both)} the same"
                     + (f"; differs in {', '.join(verdicts[:20])}" if verdicts else "") + "\n")
        failing = [d for d in differ if d[0] in verdicts or not a[d[0]]["spin"]]
        chaotic = [d for d in differ if d not in failing]
        if chaotic:
            stream.write(f"spinning runs whose metrics differ beyond {rtol:g} (chaotic after the spin; not a "
                         f"failure): {len({n for n, *_ in chaotic})}\n")
            for n, m, x, y in chaotic[:20]:
                stream.write(f"  {n}: {m} {x!r} vs {y!r}\n")
    for n, m, x, y in failing[:20]:
        stream.write(f"  {n}: {m} {x!r} vs {y!r}\n")
    if len(failing) > 20:
        stream.write(f"  ... and {len(failing) - 20} more differences\n")
    return 1 if failing else 0


# ------------------------------------------------------------------------------------ running

def run_one(task: dict) -> dict:
    """Run one scenario (in a worker process); a result row without the campaign's columns."""
    t0 = time.perf_counter()
    if task["mode"] == "inprocess":
        from .inprocess import run_scenario
        from iesp_scenario.scenario import load_scenario
        res = run_scenario(load_scenario(task["path"]), record=False, truth=task.get("truth", False))
        s, flag_records = res.summary.as_dict(), res.flags
        code, run_dir = 0, None
    else:
        from .run import run
        code, run_dir, rec = run(task["path"], Path(task["runs_dir"]), timeout=task["timeout"], quiet=True)
        s = (rec or {}).get("summary") or {}
        flag_records = (rec or {}).get("flags")
        run_dir = str(run_dir)
    row = {k: None if isinstance(v := s.get(k), float) and math.isnan(v) else v for k in METRICS}
    row.update({k: None if row[k] is None else int(bool(row[k])) for k in VERDICTS})
    status = "ok" if code == 0 and s else ("interrupted" if code == flags_.EXIT_INTERRUPTED else "failed")
    # flags: how many times the run's flags were raised (iesp_common.flags; None without a summary)
    row["flags"] = None if flag_records is None else flags_.count(flag_records)
    row.update(exit_code=code, status=status, run_dir=run_dir, wall_time=time.perf_counter() - t0, worker=cluster.where(),
               error=None if status == "ok" else f"exit code {code}" + (f"; logs in {run_dir}/logs" if run_dir else ""))
    return row


def _clock(s: float) -> str:
    if not math.isfinite(s):
        return "--:--"
    s = int(s)
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


class Progress:
    def __init__(self, total: int, skipped: int, stream=sys.stdout):
        self.total, self.done, self.failed, self.new = total, skipped, 0, 0
        self.t0, self.stream, self.tty = time.monotonic(), stream, stream.isatty()

    def line(self) -> str:
        el = time.monotonic() - self.t0
        eta = el / self.new * (self.total - self.done) if self.new else math.inf
        return f"{self.done}/{self.total} done, {self.failed} failed, elapsed {_clock(el)}, ETA {_clock(eta)}"

    def update(self, name: str, status: str, wall: float):
        self.done += 1
        self.new += 1
        self.failed += status != "ok"
        if self.tty:
            n = int(30 * self.done / max(self.total, 1))
            self.stream.write(f"\r[{'#' * n}{'.' * (30 - n)}] {self.line()}  ")
            if status != "ok":
                self.stream.write(f"\n{name}: {status}\n")
        else:
            self.stream.write(f"{self.line()}  ({name}: {status}, {wall:.1f} s)\n")
        self.stream.flush()


def run_label(mode: str, truth: bool) -> str:
    """The results' ``mode`` of a run: graph, inprocess, or inprocess-truth (the diagnostic mode,
    so that a table never mixes runs with estimates and runs with the true states)."""
    return f"{mode}-truth" if truth else mode


def check_truth_controllers(src: str, names) -> None:
    """A CampaignError naming the first controller of ``names`` that does not take the true states."""
    from iesp_common import controllers
    for name in sorted(set(names)):
        try:
            ctl = controllers.make_controller(name, controllers.calibration(name))
        except controllers.ControllerError as e:
            raise CampaignError(f"{src}: field 'vary.controller' = {name!r}: {e}") from None
        if not controllers.supports_truth(ctl):
            raise CampaignError(f"{src}: field 'vary.controller' = {name!r}: {type(ctl).__name__} does not take the "
                                f"true states (no 'supports_truth = True'): it cannot run with --truth")


def lock_dir(out: Path, tool: str, error=CampaignError):
    """Create ``out`` and hold an exclusive lock on it for this process (the open lock file: keep
    it until done); ``error`` naming the directory if another process of ``tool`` holds it."""
    out.mkdir(parents=True, exist_ok=True)
    lock = (out / ".lock").open("w")
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        lock.close()
        raise error(f"{out}: another {tool} is running in this directory") from None
    return lock


def run_campaign(campaign_file, out: Path | None = None, workers: int = 1, mode: str = "graph",
                 stream=sys.stdout, truth: bool = False, scheduler: str | None = None) -> int:
    """Expand, validate, write and run a campaign; 0 when every scenario ran, 1 on failures, 130 when stopped.
    ``truth``: the in-process diagnostic mode (the controllers get the true slip angle, speed and
    burst wheel; results recorded with mode ``inprocess-truth``)."""
    if truth and mode != "inprocess":
        raise CampaignError(f"--truth with --mode {mode}: the true states exist only in-process (use --mode inprocess)")
    meta, items = load_campaign(campaign_file)
    label = run_label(mode, truth)
    out = Path(out) if out is not None else Path("runs/campaigns") / (meta["name"] + ("" if mode == "graph" else "-" + label))
    if mode == "inprocess":
        bad = [it for it in items if external_node(it.params["controller"])]
        if bad:
            raise CampaignError(f"{meta['source']}: field 'vary.controller' = {bad[0].params['controller']!r}: "
                                f"an external controller cannot run in-process (use --mode graph)")
    if truth:
        check_truth_controllers(meta["source"], (it.params["controller"] for it in items))
    lock = lock_dir(out, "iesp-campaign", CampaignError)  # noqa: F841 - held (open) until this function returns
    write_scenarios(items, out)
    (out / "campaign.json").write_text(json.dumps({**meta, "mode": label, "scenarios": len(items),
                                                   "git": git_commit()}, indent=1))
    db = open_db(out / "results.sqlite")
    code = code_fingerprint({it.params["controller"] for it in items})
    skip = finished(db, items, label, code)
    other = db.execute("SELECT count(*) FROM results WHERE status = 'ok' AND code_sha IS NOT ?", (code,)).fetchone()[0]
    todo = [it for it in items if it.name not in skip]
    session = f"{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}"
    timeout = meta["timeout"] or None
    from .run import default_timeout
    stream.write(f"campaign {meta['name']}: {len(items)} scenarios in {out} ({label}); "
                 f"{len(skip)} already done, {len(todo)} to run\n")
    if other:
        stream.write(f"  ({other} earlier results were made with other code (code_sha): those are run again)\n")
    stream.flush()
    prog = Progress(len(items), len(skip), stream)
    stop = []
    old = {s: signal.signal(s, lambda signum, _f: stop.append(signum)) for s in (signal.SIGINT, signal.SIGTERM)}
    running = {}
    csv_due = 0.0
    try:
        with pool(workers, scheduler, {it.params["controller"] for it in items}, code, stream) as ex:
            # every run submitted at once (the scheduler queues them and feeds the workers, those
            # joining later too; event 'start': submitted); a stop cancels what has not finished
            for it in todo:
                task = {"mode": mode, "truth": truth, "path": str(it.path), "runs_dir": str(out / "runs"),
                        "timeout": timeout or default_timeout(it.data["end"]["duration"])}
                running[ex.submit(run_one, task)] = it
            db.executemany("INSERT INTO events VALUES (?, ?, 'start', ?, NULL)",
                           [(it.name, session, time.time()) for it in todo])
            db.commit()
            while running and not stop:
                done, _ = wait(list(running), timeout=0.5, return_when=FIRST_COMPLETED)
                for fut in done:
                    it = running.pop(fut)
                    try:
                        row = fut.result()
                    except ClusterError:
                        raise
                    except Exception as e:   # noqa: BLE001 - a run's crash (or its worker's) is a failed run
                        row = {"status": "failed", "exit_code": None, "run_dir": None, "wall_time": None,
                               "error": f"{type(e).__name__}: {e}"}
                        stream.write(f"\n{it.name}: worker error {row['error']}\n")
                    if row["status"] == "interrupted":
                        continue     # stopped by a signal on the worker's side: run again next time
                    row.update(name=it.name, **{k: it.params[k] for k in PARAMS}, params=json.dumps(it.params),
                               mode=label, scenario_sha=it.sha, code_sha=code, session=session,
                               finished_at=time.strftime("%Y-%m-%dT%H:%M:%S"))
                    record(db, row)
                    if time.monotonic() > csv_due:     # results.sqlite has every row; the CSV follows
                        export_csv(db, out / "results.csv")
                        csv_due = time.monotonic() + CSV_EVERY_S
                    prog.update(it.name, row["status"], row["wall_time"] or 0.0)
            ex.shutdown(wait=False, cancel_futures=True)   # after a stop: the runs in flight are lost
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        export_csv(db, out / "results.csv")
        db.close()
    if prog.tty:
        stream.write("\n")
    if stop:
        stream.write(f"campaign stopped: {prog.line()}; rerun the same command to resume\n")
        return 130
    stream.write(f"campaign {meta['name']}: {prog.line()}; results in {out / 'results.sqlite'} and "
                 f"{out / 'results.csv'}; report: iesp-campaign report {out}\n")
    return 1 if prog.failed else 0


# ------------------------------------------------------------------------------------ CLI

def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="iesp-campaign", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="expand and run a campaign file (resumes where it stopped)")
    r.add_argument("campaign", help="campaign YAML (campaigns/*.yaml)")
    r.add_argument("--workers", type=int, default=1, help="worker processes of the embedded cluster: runs at once "
                   "(default 1; with --scheduler the cluster's workers)")
    cluster.add_arguments(r)
    r.add_argument("--mode", choices=("graph", "inprocess"), default="graph",
                   help="graph: every node its own process over DDS (default); inprocess: the same cores in one process")
    r.add_argument("--out", type=Path, help="campaign directory (default runs/campaigns/<name>[-inprocess[-truth]])")
    r.add_argument("--truth", action="store_true", help="in-process only: the controllers get the true slip angle, "
                   "speed and burst wheel instead of their estimates (estimation vs control; mode inprocess-truth)")
    p = sub.add_parser("report", help="write DIR/report.md with figures from a campaign's results")
    p.add_argument("dir", type=Path, help="campaign directory")
    c = sub.add_parser("compare", help="compare the finished runs of two campaign directories (results.sqlite, "
                                       "or a kept results.csv), exactly (exit 0: all the same, 1: some differ)")
    c.add_argument("dir_a", type=Path)
    c.add_argument("dir_b", type=Path)
    c.add_argument("--rtol", type=float, default=None,
                   help="relative tolerance: the same spin verdict everywhere and non-spinning runs within it "
                        "(spinning runs beyond it are listed, chaotic); default: exact")
    tr = sub.add_parser("truth-report", help="estimation vs control: a --truth campaign's spins against the same "
                                             "campaign's with estimates, and the friction budget of the lost points")
    tr.add_argument("truth_dir", type=Path, help="campaign directory of the --truth run")
    tr.add_argument("estimates_dir", type=Path, help="campaign directory (or kept results) of the run with estimates")
    tr.add_argument("--out", type=Path, help="report file (default TRUTH_DIR/truth_report.md)")
    a = ap.parse_args(argv)
    try:
        if a.cmd == "run":
            if a.workers < 1:
                raise CampaignError(f"--workers = {a.workers}: must be >= 1")
            return run_campaign(a.campaign, a.out, a.workers, a.mode, truth=a.truth, scheduler=a.scheduler)
        if a.cmd == "compare":
            return compare(a.dir_a, a.dir_b, rtol=a.rtol)
        if a.cmd == "truth-report":
            from .campaign_truth import write_truth_report
            print(f"report: {write_truth_report(a.truth_dir, a.estimates_dir, a.out)}")
            return 0
        from .campaign_report import write_report
        path = write_report(a.dir)
        print(f"report: {path}")
        return 0
    except (CampaignError, ScenarioError, ClusterError) as e:
        print(f"iesp-campaign: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:     # output piped into e.g. head: the runs in flight were stopped
        return 1


if __name__ == "__main__":
    sys.exit(main())
