"""Calibration: tune a controller's YAML parameters against a training campaign with Optuna.

    iesp-calibrate CONFIG [--out DIR] [--workers N] [--budget N]
    iesp-calibrate --evaluate CALIBRATED.yaml --campaign FILE [--controller NAME] [--out DIR] [--workers N]

A calibration file (see ``campaigns/README.md``, section Calibration)::

    controller: iesp                       # a registered controller
    base: [../src/iesp_controller/config/iesp.yaml]   # ? the files the search starts from (default:
                                           #   the controller's shipped calibration)
    parameters:                            # dotted paths into the controller's calibration (its YAML
      - {path: activation.psi_dot_err, low: 0.01, high: 0.08}      #   files merged: iesp.yaml, linear_esc.yaml)
      - {path: linear_esc.kp_psi_dot, low: 2000.0, high: 40000.0, log: true}
      - {path: [fuzzy.x.terms.PS.2, -fuzzy.x.terms.NS.1], low: 0.02, high: 0.3}   # one value, several
      - {path: [fuzzy.x.inputs.E.terms, fuzzy.x.inputs.E.universe.0, ...], scale: true, low: 0.5, high: 2.0}
    training: ../training.yaml             # a campaign file (its controller axis is replaced)
    constraints:
      passive: [../../scenarios/bend100_no_burst.yaml]   # scenarios where the controller must not act
    cost: {spin: 100.0, ...}               # the weights (defaults below)
    budget: 200                            # trials (complete ones)
    sampler: cmaes                         # or tpe
    seed: 0
    workers: 2
    study: iesp                            # ? default: the file's stem

A parameter's ``path`` is one dotted path or a list of them that take the same value (a leading
``-``: the negated value, for the mirror breakpoint of a symmetric membership function); list
items by index. Each path must exist in the controller's calibration and hold a number, within
[low, high] (the start calibration, called the hand calibration in the reports, is the first trial:
``base``'s files over the controller's shipped calibration, or that alone). ``scale: true``: the value (default 1)
multiplies every float under each path (a whole membership-function set: the fuzzy input or
output scaling; the integer point count of a universe is left alone).

Cost (lower is better; weights ``cost.*``, defaults in :class:`CostModel`). Per training scenario i,
with the run's summary and the same scenario's run without control (``none``, run once and cached
in ``reference.json``)::

    c_i = w_spin * spin_i                                  (spin or heading_spin: 1 / 0)
        + w_departure * departure_i + w_departure_m * min(max_departure_i, departure_cap)
        + w_error * min(e_i / max(e_none_i, error_floor), ratio_cap)
        + w_speed * max(0, v_end_none_i - v_end_i) / v0_i
    cost = mean_i(c_i) + w_constraint * (number of constraint scenarios where the controller acts)

``e`` is the maximum trajectory error (m), ``v_end`` the final speed, ``v0`` the initial speed.
``spin`` is the summary's (speed-gated once the metrics part lands), ``heading_spin``,
``road_departure`` and ``max_departure`` are read when the summary has them (else 0). A
constraint scenario "acts" when the controller's max |DeltaMyaw|, max torque cut or max brake
torque beyond the run without control exceed ``constraints.*_max``. A candidate the controller
refuses (its calibration check: e.g. membership breakpoints out of order) costs ``w_invalid``
and is recorded as such.

Optimiser: an Optuna study (CMA-ES or TPE sampler) in ``OUT/study.sqlite3``, driven by ask/tell:
a trial is asked, its training scenarios run in parallel over ``workers`` processes (in-process,
``iesp_tools.inprocess.run_scenario``), and told. Rerunning the same command continues the study
up to ``budget`` complete trials. On SIGTERM / Ctrl-C the trial in flight is told FAIL (never
counted, and its parameters are not re-used: the sampler asks anew) and the tool exits 130; a
RUNNING trial left by a SIGKILL is marked FAIL at the next start. The sampler's seed is ``seed``
plus the number of trials already in the study (so a resumed session does not replay the first
session's draws); a parameter set identical to a complete trial's is never run again (its cost is
copied). Outputs in OUT: ``<controller>_calibrated.yaml`` (the calibration with the best values,
a provenance header), ``provenance.json``, ``report.md`` and ``convergence.png``.

``objective: module:function`` instead of ``training``: the cost is ``function(params) -> float``
(params by path): for tests of the optimiser (tests/unit/test_calibrate.py) and users' own
objectives; the report then has no scenario tables.
"""
from __future__ import annotations

import argparse
import copy
import hashlib
import importlib
import json
import math
import os
import signal
import statistics
import sys
import time
from concurrent.futures import wait
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Callable, Literal, Optional, Union

import yaml
from pydantic import AfterValidator, ConfigDict, Field, ValidationError

from iesp_common import controllers
from iesp_common.config import excerpt, merge_yaml, read_yaml
from iesp_common.schema import StrictModel, by_rule, error_text

from . import cluster
from .campaign import (CampaignError, _clock, code_fingerprint, get_path, load_campaign, lock_dir, scenario_name,
                       set_path)

#: exit codes: done, stopped (SIGTERM / Ctrl-C), invalid input
EXIT_OK, EXIT_INVALID, EXIT_STOPPED = 0, 2, 130
STUDY_FILE = "study.sqlite3"
REFERENCE_FILE = "reference.json"
NO_CONTROL = "none"


class CalibrationError(ValueError):
    """An invalid calibration file or run: ``<file>: field '<path>' = <value>: <why>``."""


def _fail(src, path, value, why):
    raise CalibrationError(f"{src}: field '{path}' = {excerpt(value)}: {why}")


# ------------------------------------------------------------------------------------ the file

class ParameterModel(StrictModel):
    """One tuned parameter: a value within [low, high] set at one or more dotted paths."""
    path: Union[Annotated[str, Field(strict=True, min_length=1)],
                Annotated[list[Annotated[str, Field(strict=True, min_length=1)]], Field(min_length=1)]] = Field(
        description="dotted path(s) into the controller's calibration; '-' first: the negated value")
    low: float = Field(strict=False, allow_inf_nan=False, description="lower bound")
    high: float = Field(strict=False, allow_inf_nan=False, description="upper bound")
    log: bool = Field(False, strict=True, description="sample on a log scale (low > 0)")
    int: bool = Field(False, strict=True, description="an integer parameter")
    scale: bool = Field(False, strict=True, description="the value multiplies every float under the path(s)")

    @property
    def paths(self) -> list[str]:
        return [self.path] if isinstance(self.path, str) else list(self.path)

    @property
    def name(self) -> str:
        """The Optuna parameter's name (the first path, '*' for a scale)."""
        return ("*" if self.scale else "") + self.paths[0].lstrip("-")


def _finite_positive(v):
    if v is not None and not v > 0:
        from iesp_common.schema import problem
        raise problem("must be > 0", v)
    return v


Weight = Annotated[float, Field(strict=False, allow_inf_nan=False, ge=0.0)]


class CostModel(StrictModel):
    """The cost's weights (see the module docstring for the formula)."""
    spin: Weight = Field(100.0, description="per spinning scenario (spin or heading_spin)")
    departure: Weight = Field(10.0, description="per scenario that leaves the road")
    departure_m: Weight = Field(2.0, description="per m beyond the lane edge (max_departure)")
    departure_cap: Weight = Field(10.0, description="m, max_departure counted at most up to it")
    error: Weight = Field(1.0, description="per unit of max trajectory error / that without control")
    error_floor: Annotated[float, AfterValidator(_finite_positive)] = Field(
        0.1, description="m, the no-control error below it counts as it (no division by ~0)")
    ratio_cap: Weight = Field(10.0, description="the error ratio counted at most up to it")
    speed: Weight = Field(0.5, description="per unit of final speed lost against no control / initial speed")
    constraint: Weight = Field(1000.0, description="per constraint scenario where the controller acts")
    invalid: Weight = Field(1.0e6, description="a candidate the controller's calibration check refuses")


class SineWithDwellModel(StrictModel):
    """The FMVSS 126 sine-with-dwell runs a calibrated controller must pass (``iesp-maneuver``'s
    scenarios and scoring): each amplitude (a multiple of A), both directions, entered coasting at
    80 km/h; a run that fails a criterion of the regulation is a constraint violation."""
    car: Annotated[str, Field(strict=True, min_length=1)] = Field(
        "saloon.yaml", description="the car file (relative to the calibration file, or one of iesp_vehicle_sim's)")
    A_deg: float = Field(strict=False, gt=0.0, le=100.0, description="deg, the steering-wheel angle at 0.3 g "
                         "(the slowly increasing steer's A: iesp-maneuver fmvss126 prints it)")
    amplitudes: list[Annotated[float, Field(ge=1.5, le=15.0)]] = Field(
        [5.0, 6.5], min_length=1, description="multiples of A (the regulation's series: 1.5A .. 6.5A); "
                                              "the lateral displacement is judged from 5A")


class ConstraintsModel(StrictModel):
    """Scenarios where the calibrated controller must stay passive, and what 'acts' means; the
    sine-with-dwell runs it must pass."""
    passive: list[Annotated[str, Field(strict=True, min_length=1)]] = Field(
        default_factory=list, description="scenario files, relative to the calibration file")
    sine_with_dwell: Optional[SineWithDwellModel] = Field(
        None, description="FMVSS 126 sine-with-dwell runs the controller must pass (null: none)")
    delta_m_yaw_max: Weight = Field(1000.0, description="N m, max |DeltaMyaw| allowed")
    torque_cut_max: Weight = Field(5.0, description="%, max engine torque cut allowed")
    brake_torque_max: Weight = Field(200.0, description="N m, max brake torque beyond the run without control")


class CalibrationModel(StrictModel):
    """An iesp-calibrate file."""
    model_config = ConfigDict(title="IESP calibration")
    controller: Annotated[str, Field(strict=True), AfterValidator(by_rule(controllers.name_problem))] = Field(
        description="the registered controller to calibrate")
    parameters: list[ParameterModel] = Field(min_length=1, description="the tuned parameters")
    base: list[Annotated[str, Field(strict=True, min_length=1)]] = Field(
        default_factory=list,
        description="calibration YAML files the search starts from (relative to this file), merged block by "
                    "block in order over the controller's shipped calibration; empty: the shipped one")
    training: Optional[Annotated[str, Field(strict=True, min_length=1)]] = Field(
        None, description="the training campaign file, relative to this file")
    objective: Optional[Annotated[str, Field(strict=True, pattern=r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")]] = Field(
        None, description="module:function(params) -> cost instead of a training set (tests, own objectives)")
    cost: CostModel = Field(default_factory=CostModel)
    constraints: ConstraintsModel = Field(default_factory=ConstraintsModel)
    budget: int = Field(strict=True, ge=1, le=100000, description="complete trials")
    sampler: Literal["cmaes", "tpe"] = Field("cmaes", description="Optuna sampler")
    seed: int = Field(0, strict=True, ge=0, le=2 ** 31 - 1, description="the sampler's seed")
    workers: int = Field(1, strict=True, ge=1, le=256, description="scenario runs at once")
    study: Optional[Annotated[str, Field(strict=True, pattern=r"^[A-Za-z0-9_.-]+$")]] = Field(
        None, description="the study's name (default: the file's stem)")


@dataclass
class Config:
    """A validated calibration file with what it refers to resolved."""
    model: CalibrationModel
    source: Path
    base: dict                        # the controller's calibration (its default files merged)
    defaults: dict                    # parameter name -> the hand calibration's value
    name: str
    training: list = field(default_factory=list)     # [TrainingItem]
    passive: list = field(default_factory=list)      # [TrainingItem]
    swd: list = field(default_factory=list)          # [TrainingItem] of the sine-with-dwell constraint
    training_sha: str = ""


@dataclass
class TrainingItem:
    key: str          # the scenario's name (with the calibrated controller)
    group: str        # "<front|rear|none> <trajectory>"
    data: dict        # the scenario mapping
    source: str
    base_dir: str
    sha: str
    score: Optional[dict] = None   # a sine-with-dwell constraint run: {direction, amplitude_deg, A_deg}


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _floats(node) -> int:
    """How many floats are under ``node``."""
    if isinstance(node, float):
        return 1
    if isinstance(node, dict):
        return sum(_floats(v) for v in node.values())
    if isinstance(node, list):
        return sum(_floats(v) for v in node)
    return 0


def _scaled(node, k):
    """``node`` with every float multiplied by ``k`` (ints, strings, bools left alone)."""
    if isinstance(node, float):
        return node * k
    if isinstance(node, dict):
        return {key: _scaled(v, k) for key, v in node.items()}
    if isinstance(node, list):
        return [_scaled(v, k) for v in node]
    return node


def _check_parameter(src, i, p: ParameterModel, base) -> float:
    """The hand calibration's value of parameter ``i`` (CalibrationError when a path is missing, not
    numeric, the paths disagree, or the bounds are wrong)."""
    where = f"parameters[{i}]"
    if not p.low < p.high:
        _fail(src, f"{where}.high", p.high, f"must be > low ({p.low})")
    if p.log and p.low <= 0:
        _fail(src, f"{where}.low", p.low, "must be > 0 with log: true")
    if p.int and (p.low != int(p.low) or p.high != int(p.high) or p.scale):
        _fail(src, f"{where}.int", p.int, "an integer parameter needs integer bounds and no scale")
    values = []
    for path in p.paths:
        sign, bare = (-1.0, path[1:]) if path.startswith("-") else (1.0, path)
        try:
            node = get_path(base, bare)
        except KeyError as e:
            _fail(src, f"{where}.path", path, f"the controller's calibration has no field {e.args[0]}")
        if p.scale:
            if not _floats(node):
                _fail(src, f"{where}.path", path, f"holds no float to scale: {excerpt(node)}")
            values.append(1.0)
        elif not _is_number(node):
            _fail(src, f"{where}.path", path, f"must hold a number in the controller's calibration, holds {excerpt(node)}")
        else:
            values.append(sign * node)
    if any(abs(v - values[0]) > 1e-12 * max(1.0, abs(values[0])) for v in values):
        _fail(src, f"{where}.path", p.path, f"the paths hold different values (after sign): {values}")
    if not p.low <= values[0] <= p.high:
        _fail(src, f"{where}.low", p.low, f"the start calibration's value {values[0]:g} must lie in [low, high] "
                                          f"= [{p.low:g}, {p.high:g}] (it is the first trial)")
    return int(values[0]) if p.int else float(values[0])


def load_config(path) -> Config:
    """Read and validate a calibration file and what it names (the controller's calibration, the
    training campaign, the constraint scenarios); CalibrationError naming file, field and value."""
    path = Path(path)
    src = str(path)
    top = read_yaml(path, CalibrationError)
    try:
        m = CalibrationModel.model_validate(top)
    except ValidationError as e:
        raise CalibrationError(error_text(src, e)) from None
    if (m.training is None) == (m.objective is None):
        _fail(src, "training", m.training, "give exactly one of training (a campaign file) and objective")
    for i, f in enumerate(m.base):
        try:
            found = (path.parent / f).is_file()
        except OSError as e:   # a name the file system refuses, e.g. a part over 255 bytes (ENAMETOOLONG)
            _fail(src, f"base[{i}]", f, f"not a usable file name: {e.strerror or e}")
        if not found:
            _fail(src, f"base[{i}]", f, f"no such file ({path.parent / f})")
    start = merge_yaml([path.parent / f for f in m.base], CalibrationError) if m.base else None
    base = controllers.calibration(m.controller, start)
    if base is None:
        _fail(src, "controller", m.controller, "names no calibration files (default_config_files): nothing to tune")
    names, defaults = set(), {}
    for i, p in enumerate(m.parameters):
        if p.name in names:
            _fail(src, f"parameters[{i}].path", p.path, "tuned twice")
        names.add(p.name)
        defaults[p.name] = _check_parameter(src, i, p, base)
    try:
        controllers.make_controller(m.controller, base)
    except controllers.ControllerError as e:
        _fail(src, "controller", m.controller, f"its own calibration is refused: {e}")
    cfg = Config(m, path, base, defaults, m.study or path.stem)
    if m.training is not None:
        cfg.training, cfg.training_sha = _training_set(src, path.parent / m.training, m.controller)
    for j, f in enumerate(m.constraints.passive):
        cfg.passive.append(_scenario_item(src, f"constraints.passive[{j}]", path.parent / f, m.controller))
    if m.constraints.sine_with_dwell is not None:
        cfg.swd = _swd_items(src, path.parent, m.constraints.sine_with_dwell, m.controller)
    return cfg


def _swd_items(src, base_dir: Path, swd: SineWithDwellModel, controller: str) -> list:
    """The sine-with-dwell constraint's scenarios (``iesp-maneuver``'s), checked like a scenario file."""
    from iesp_scenario.scenario import ScenarioError, parse_scenario
    from . import maneuver
    out = []
    for amp in swd.amplitudes:
        for direction in ("left", "right"):     # swd.car: resolved by the scenario loader (base_dir, then the package's)
            data = maneuver.swd_scenario(swd.car, controller, amp * swd.A_deg, direction)
            try:
                parse_scenario(data, f"{src}: constraints.sine_with_dwell", base_dir)
            except ScenarioError as e:
                _fail(src, "constraints.sine_with_dwell", swd.model_dump(), f"cannot make its runs: {e}")
            out.append(TrainingItem(data["name"], "sine with dwell", data, f"{src}: constraints.sine_with_dwell",
                                    str(base_dir), _sha(data), {"direction": direction,
                                                                "amplitude_deg": amp * swd.A_deg, "A_deg": swd.A_deg}))
    return out


def _training_set(src, campaign_file: Path, controller: str):
    """The training campaign's scenarios with the calibrated controller (one per point of the other
    axes), and the campaign file's sha256."""
    try:
        meta, items = load_campaign(campaign_file)
        base_name = read_yaml(meta["base"], CampaignError).get("name", "")
    except (CampaignError, OSError) as e:
        _fail(src, "training", str(campaign_file), f"invalid training campaign: {e}")
    out, seen = [], set()
    for it in items:
        p = {**it.params, "controller": controller}
        key = scenario_name(p, base_name)
        if key in seen:
            continue
        seen.add(key)
        data = {**copy.deepcopy(it.data), "controller": controller, "name": key}
        out.append(TrainingItem(key, _group(data, p["trajectory"]), data, f"{campaign_file}: scenario {key}",
                                str(campaign_file.resolve().parent), _sha(data)))
    return out, hashlib.sha256(campaign_file.read_bytes()).hexdigest()


def _scenario_item(src, where, f: Path, controller: str) -> TrainingItem:
    from iesp_scenario.scenario import ScenarioError, parse_scenario
    try:
        data = read_yaml(f, ScenarioError)
        data = {**data, "controller": controller}
        sc = parse_scenario(data, str(f), f.resolve().parent)
    except ScenarioError as e:
        _fail(src, where, str(f), f"invalid scenario: {e}")
    data.setdefault("name", sc.name)    # a file without a name: its stem, as the loader names it
    return TrainingItem(data["name"], _group(data, "none"), data, str(f), str(f.resolve().parent), _sha(data))


def _group(data: dict, trajectory: str) -> str:
    """The report's group of a scenario: burst axle (front / rear / none) and trajectory."""
    b = data.get("burst") or {}
    axle = "none" if not b else ("front" if b.get("wheel", "").startswith("F") else "rear")
    return f"{axle} {trajectory if trajectory != 'none' else data.get('name', '')}"


def _sha(data) -> str:
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()


def config_sha(cfg: Config) -> str:
    """What a study depends on (a resumed study must come from the same file, budget and workers aside)."""
    d = cfg.model.model_dump(exclude={"budget", "workers"})
    return hashlib.sha256(json.dumps({**d, "training_sha": cfg.training_sha}, sort_keys=True).encode()).hexdigest()


def candidate(cfg: Config, params: dict) -> dict:
    """The controller calibration with ``params`` (by parameter name) set."""
    out = copy.deepcopy(cfg.base)
    for p in cfg.model.parameters:
        v = params[p.name]
        for path in p.paths:
            if p.scale:
                set_path(out, path, _scaled(get_path(out, path), float(v)))
            elif path.startswith("-"):
                set_path(out, path[1:], -v)
            else:
                set_path(out, path, v)
    return out


# ------------------------------------------------------------------------------------ the cost

def scenario_cost(run: dict, ref: dict, w: CostModel) -> float:
    """The cost c_i of one training run ``run`` (its summary) against ``ref`` (no control)."""
    spin = bool(run.get("spin")) or bool(run.get("heading_spin"))
    departure = bool(run.get("road_departure"))
    dep_m = min(float(run.get("max_departure") or 0.0), w.departure_cap)
    ratio = min(run["max_trajectory_error"] / max(ref["max_trajectory_error"], w.error_floor), w.ratio_cap)
    v0 = max(run.get("initial_speed") or ref.get("initial_speed") or 1.0, 1.0)
    lost = max(0.0, ref["final_speed"] - run["final_speed"]) / v0
    return w.spin * spin + w.departure * departure + w.departure_m * dep_m + w.error * ratio + w.speed * lost


def acts(run: dict, ref: dict, c: ConstraintsModel) -> bool:
    """Whether the controller acted in a constraint run (``run`` / ``ref``: their ``acts`` figures)."""
    return (run["max_delta_m_yaw"] > c.delta_m_yaw_max or run["max_torque_cut"] > c.torque_cut_max
            or run["max_brake_torque"] - ref["max_brake_torque"] > c.brake_torque_max)


def total_cost(cfg: Config, runs: dict, passive: dict, ref: dict) -> tuple[float, list]:
    """(cost, per-scenario rows) of one trial's training ``runs`` and constraint ``passive`` runs."""
    w = cfg.model.cost
    rows = []
    for it in cfg.training:
        r = runs[it.key]
        rows.append({"key": it.key, "cost": scenario_cost(r, ref[it.key], w), **_kept(r)})
    violations = [it.key for it in cfg.passive if acts(passive[it.key], ref[it.key], cfg.model.constraints)]
    swd_failed = [it.key for it in cfg.swd if not runs[it.key]["swd"]["passed"]]
    mean = statistics.fmean(r["cost"] for r in rows) if rows else 0.0
    figures = ("max_delta_m_yaw", "max_torque_cut", "max_brake_torque")
    return mean + w.constraint * (len(violations) + len(swd_failed)), rows + [
        {"key": k, "violation": True, **{f: passive[k][f] for f in figures},
         "max_brake_torque_none": ref[k]["max_brake_torque"]} for k in violations] + [
        {"key": k, "violation": True, **runs[k]["swd"]} for k in swd_failed]


def _kept(r: dict) -> dict:
    """The figures of a run kept in the study (for the report)."""
    return {"spin": bool(r.get("spin")) or bool(r.get("heading_spin")), "departure": bool(r.get("road_departure")),
            "error": r["max_trajectory_error"], "final_speed": r["final_speed"]}


# ------------------------------------------------------------------------------------ the runs

_SCENARIOS: dict = {}     # (key, sha) -> the parsed scenario, once per worker process


def _scenario(key: str, spec: tuple):
    data, source, base_dir, _score, sha = spec
    if (key, sha) not in _SCENARIOS:
        from iesp_scenario.scenario import parse_scenario
        _SCENARIOS[(key, sha)] = parse_scenario(data, source, base_dir)
    return _SCENARIOS[(key, sha)]


def _run(task):
    """One scenario on a worker: its summary (NaN -> None), with its 'acts' figures when recorded
    (and the sine-with-dwell scoring of a constraint run)."""
    import numpy as np
    from iesp_scenario.scenario import ScenarioError
    from .inprocess import run_scenario
    key, spec, controller, ctl_cfg, record = task
    try:
        sc = _scenario(key, spec)
        res = run_scenario(sc, controller=controller, controller_cfg=ctl_cfg, record=record)
    except ScenarioError as e:
        return key, {"error": str(e)}
    s = {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in res.summary.as_dict().items()}
    s = {k: (bool(v) if isinstance(v, (bool, np.bool_)) else v) for k, v in s.items()}
    s["initial_speed"] = sc.initial_speed
    if record:
        h = res.history
        s.update(max_delta_m_yaw=float(np.abs(h["delta_m_yaw"]).max()), max_torque_cut=float(h["torque_cut"].max()),
                 max_brake_torque=float(h["brake_torque"].max()))
        if spec[3] is not None:
            s["swd"] = _swd_score(sc, h, spec[3])
    s["wall_time"] = res.wall_time
    return key, s


def _swd_score(sc, h: dict, spec: dict) -> dict:
    """The FMVSS 126 verdict of one sine-with-dwell run (``iesp-maneuver``'s scoring): passed, the
    yaw-rate ratios and the lateral displacement (a run the scoring cannot read fails)."""
    from iesp_scenario import fmvss126
    from . import maneuver
    try:
        d = maneuver.score({"kind": "swd", **spec}, maneuver.channels(sc, h))
    except fmvss126.ScoringError as e:
        return {"passed": False, "error": str(e)}
    return {k: d[k] for k in ("passed", "ratio_1000", "ratio_1750", "displacement")}


class Runner:
    """The runs of sets of scenarios with a controller calibration, on the cluster (``cluster.pool``:
    an embedded one of ``workers`` processes, or ``scheduler``'s)."""

    def __init__(self, items: list, workers: int, controller: str, scheduler: str | None = None):
        self.items = {it.key: it for it in items}
        self.specs = {it.key: (it.data, it.source, it.base_dir, it.score, it.sha) for it in items}
        self._stack = ExitStack()
        self.pool = self._stack.enter_context(cluster.pool(workers, scheduler, {controller, NO_CONTROL}))

    def run(self, keys, controller, ctl_cfg, record_keys=()) -> dict:
        """key -> summary of every scenario of ``keys`` (waits in short steps: a signal handler may
        raise while it waits); CalibrationError when a run fails."""
        futs = [self.pool.submit(_run, (k, self.specs[k], controller, ctl_cfg, k in record_keys)) for k in keys]
        while wait(futs, timeout=0.2).not_done:
            pass
        out = dict(f.result() for f in futs)
        bad = {k: r["error"] for k, r in out.items() if "error" in r}
        if bad:
            k = next(iter(bad))
            raise CalibrationError(f"scenario {k} failed: {bad[k]}")
        return out

    def close(self):
        self.pool.shutdown(wait=False, cancel_futures=True)
        self._stack.close()


def reference_runs(cfg: Config, runner: Runner, out: Path, stream) -> dict:
    """The runs without control of every training and constraint scenario: from ``OUT/reference.json``
    when it was made by the same code for the same scenario files, else run now and written there."""
    code = code_fingerprint({cfg.model.controller})
    items = cfg.training + cfg.passive
    path = out / REFERENCE_FILE
    cached = {}
    if path.is_file():
        try:
            d = json.loads(path.read_text())
            if d.get("code_sha") == code:
                cached = {k: v for k, v in d["runs"].items() if k in runner.items and v.get("sha") == runner.items[k].sha}
        except (ValueError, KeyError, AttributeError):
            cached = {}
    todo = [it.key for it in items if it.key not in cached]
    if todo:
        stream.write(f"reference runs without control: {len(todo)} scenario(s)\n")
        stream.flush()
        runs = runner.run(todo, NO_CONTROL, None, {it.key for it in cfg.passive})
        for k, r in runs.items():
            cached[k] = {**r, "sha": runner.items[k].sha}
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps({"code_sha": code, "runs": cached}, indent=1))
        os.replace(tmp, path)
    return cached


def scenario_objective(cfg: Config, runner: Runner, ref: dict) -> Callable:
    """evaluate(params) -> (cost, attrs): the training set and the constraint scenarios run with the
    candidate calibration; a candidate the controller refuses costs ``cost.invalid``."""
    keys = [it.key for it in cfg.training + cfg.passive + cfg.swd]
    record = {it.key for it in cfg.passive + cfg.swd}

    def evaluate(params):
        ctl_cfg = candidate(cfg, params)
        try:
            controllers.make_controller(cfg.model.controller, ctl_cfg)
        except controllers.ControllerError as e:
            return cfg.model.cost.invalid, {"invalid": str(e)}
        runs = runner.run(keys, cfg.model.controller, ctl_cfg, record)
        cost, rows = total_cost(cfg, runs, {it.key: runs[it.key] for it in cfg.passive}, ref)
        return cost, {"runs": rows}
    return evaluate


def plugin_objective(spec: str) -> Callable:
    """The ``objective: module:function`` of a calibration file, as evaluate(params) -> cost."""
    mod, fn = spec.split(":")
    try:
        return getattr(importlib.import_module(mod), fn)
    except (ImportError, AttributeError) as e:
        raise CalibrationError(f"objective {spec!r}: cannot load: {type(e).__name__}: {e}") from None


# ------------------------------------------------------------------------------------ the optimiser

class Stopped(Exception):
    """SIGTERM / Ctrl-C arrived while a trial was being evaluated."""


class _Signals:
    """SIGINT / SIGTERM set ``stop``; while ``interruptible`` they also raise Stopped (a trial being
    evaluated is abandoned at once; the study's writes are never interrupted)."""

    def __init__(self):
        self.stop, self.interruptible = [], False

    def __enter__(self):
        self.old = {s: signal.signal(s, self._handle) for s in (signal.SIGINT, signal.SIGTERM)}
        return self

    def _handle(self, signum, _frame):
        self.stop.append(signum)
        if self.interruptible:
            self.interruptible = False
            raise Stopped()

    def __exit__(self, *exc):
        for s, h in self.old.items():
            signal.signal(s, h)


def distributions(params: list[ParameterModel]) -> dict:
    from optuna.distributions import FloatDistribution, IntDistribution
    return {p.name: (IntDistribution(int(p.low), int(p.high), log=p.log) if p.int
                     else FloatDistribution(p.low, p.high, log=p.log)) for p in params}


def make_sampler(kind: str, seed: int):
    """CMA-ES (its mean starts at the centre of the bounds, sigma a sixth of their width: Optuna's
    defaults; its x0 is deprecated since Optuna 4.9) or multivariate TPE, seeded."""
    import optuna
    if kind == "cmaes":
        return optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False)
    return optuna.samplers.TPESampler(seed=seed, multivariate=True)


def open_study(storage_path: Path, name: str, sampler_kind: str, seed: int, first: dict | None,
               sha: str | None = None):
    """The study ``name`` in SQLite file ``storage_path`` (created, or loaded to resume: the sampler's
    seed is ``seed`` + the number of trials it holds). ``first``: the parameters of trial 0 (the hand
    calibration) in a new study. ``sha``: the config's, checked on resume.
    A RUNNING trial (left by a SIGKILL) is marked FAIL."""
    import optuna
    from optuna.trial import TrialState
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = optuna.storages.RDBStorage(f"sqlite:///{storage_path}")
    try:
        n = len(optuna.load_study(study_name=name, storage=storage).trials)
    except KeyError:
        n = -1
    study = optuna.create_study(study_name=name, storage=storage, direction="minimize", load_if_exists=True,
                                sampler=make_sampler(sampler_kind, seed + max(n, 0)))
    if n < 0:
        study.set_user_attr("config_sha", sha)
        if first is not None:
            study.enqueue_trial(first, user_attrs={"default": True})
    elif sha is not None and study.user_attrs.get("config_sha") != sha:
        raise CalibrationError(f"{storage_path}: study {name!r} was made with another calibration file (parameters, "
                               f"bounds, training set, cost, sampler or seed differ): use another --out or study name")
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        study._storage.set_trial_state_values(t._trial_id, TrialState.FAIL)
    return study


def complete_trials(study):
    from optuna.trial import TrialState
    return study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))


def optimise(study, dists: dict, evaluate: Callable, budget: int, sig: _Signals | None = None,
             stream=sys.stdout) -> int:
    """Ask, evaluate, tell until the study holds ``budget`` complete trials (EXIT_OK) or a signal
    stops it (EXIT_STOPPED: the trial in flight told FAIL). ``evaluate(params) -> cost`` or
    ``(cost, user_attrs)``. A parameter set equal to a complete trial's is told that trial's cost
    without being evaluated again."""
    from optuna.trial import TrialState
    sig = sig or _Signals()
    done = complete_trials(study)
    seen = {_params_key(t.params): t for t in done}
    prog = _Progress(budget, len(done), stream)
    while len(done) < budget:
        if sig.stop:
            return EXIT_STOPPED
        trial = study.ask(dists)
        key = _params_key(trial.params)
        if key in seen:
            trial_attrs = {"reused_from": seen[key].number}
            study._storage.set_trial_user_attr(trial._trial_id, "reused_from", seen[key].number)
            study.tell(trial, seen[key].value)
        else:
            t0 = time.perf_counter()
            try:
                sig.interruptible = True
                try:
                    got = evaluate(dict(trial.params))
                finally:
                    sig.interruptible = False
            except Stopped:
                study.tell(trial, state=TrialState.FAIL)
                return EXIT_STOPPED
            except BaseException:
                study.tell(trial, state=TrialState.FAIL)
                raise
            value, trial_attrs = got if isinstance(got, tuple) else (got, {})
            trial_attrs = {**trial_attrs, "wall_time": time.perf_counter() - t0}
            for k, v in trial_attrs.items():
                study._storage.set_trial_user_attr(trial._trial_id, k, v)
            study.tell(trial, float(value))
        t = study._storage.get_trial(trial._trial_id)
        done.append(t)
        seen.setdefault(key, t)
        prog.update(t, min(x.value for x in done), trial_attrs.get("invalid"))
    return EXIT_OK


def _params_key(params: dict) -> str:
    return json.dumps(params, sort_keys=True)


class _Progress:
    """trial n/budget, its cost, the best, elapsed and ETA: a rewritten line on a terminal, one plain
    line per trial otherwise."""

    def __init__(self, budget, done, stream):
        self.budget, self.done0, self.done, self.stream = budget, done, done, stream
        self.t0, self.tty = time.monotonic(), stream.isatty()

    def update(self, t, best, invalid=None):
        self.done += 1
        el = time.monotonic() - self.t0
        eta = el / (self.done - self.done0) * (self.budget - self.done)
        line = (f"trial {self.done}/{self.budget} (#{t.number}): cost {t.value:.4g}, best {best:.4g}, "
                f"elapsed {_clock(el)}, ETA {_clock(eta)}")
        if invalid:
            line += f"  [refused by the controller: {invalid}]"
        self.stream.write(("\r" + line + "  ") if self.tty and not invalid else line + "\n")
        self.stream.flush()


# ------------------------------------------------------------------------------------ outputs

def tool_version() -> str:
    try:
        from importlib.metadata import version
        return version("iesp_tools")
    except Exception:   # noqa: BLE001 - not installed as a distribution (a source tree)
        return "unknown"


def provenance(cfg: Config, study, best) -> dict:
    return {
        "tool": f"iesp-calibrate (iesp_tools {tool_version()})",
        "code_sha": code_fingerprint({cfg.model.controller}),
        "config": str(cfg.source.resolve()),
        "config_sha256": hashlib.sha256(cfg.source.read_bytes()).hexdigest(),
        "base": [{"file": str((cfg.source.parent / f).resolve()),
                  "sha256": hashlib.sha256((cfg.source.parent / f).read_bytes()).hexdigest()} for f in cfg.model.base],
        "controller": cfg.model.controller,
        "training": None if cfg.model.training is None else str((cfg.source.parent / cfg.model.training).resolve()),
        "training_sha256": cfg.training_sha or None,
        "training_scenarios": len(cfg.training),
        "constraints": [it.key for it in cfg.passive + cfg.swd],
        "objective": cfg.model.objective,
        "cost": "mean_i c_i + w_constraint * violations; c_i = w_spin spin + w_departure departure + "
                "w_departure_m min(max_departure, departure_cap) + w_error min(e / max(e_none, error_floor), "
                "ratio_cap) + w_speed max(0, v_end_none - v_end) / v0",
        "cost_weights": cfg.model.cost.model_dump(),
        "sampler": cfg.model.sampler, "seed": cfg.model.seed, "study": cfg.name,
        "trials": len(complete_trials(study)), "best_trial": best.number, "best_cost": best.value,
        "default_cost": _default_trial(study).value if _default_trial(study) else None,
        "best_params": best.params, "default_params": cfg.defaults,
        "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }


def _default_trial(study):
    return next((t for t in complete_trials(study) if t.user_attrs.get("default")), None)


def write_calibrated(cfg: Config, best, prov: dict, path: Path):
    """The controller's calibration with the best values, a provenance header; checked to load."""
    data = candidate(cfg, best.params)
    controllers.make_controller(cfg.model.controller, controllers.calibration(cfg.model.controller, data))
    head = [f"# {cfg.model.controller} calibration written by {prov['tool']} on {prov['date']}",
            f"# code {prov['code_sha']}",
            f"# config {prov['config']} (sha256 {prov['config_sha256']})",
            f"# training {prov['training']} (sha256 {prov['training_sha256']}; {prov['training_scenarios']} scenarios)",
            f"# constraints (passive, sine with dwell): {', '.join(prov['constraints']) or 'none'}",
            f"# cost: {prov['cost']}",
            f"# weights: {json.dumps(prov['cost_weights'])}",
            f"# sampler {prov['sampler']}, seed {prov['seed']}, {prov['trials']} trials; best cost "
            f"{prov['best_cost']:.6g} (trial {prov['best_trial']}), hand calibration "
            + ("not evaluated" if prov["default_cost"] is None else f"{prov['default_cost']:.6g}"),
            "# tuned: " + ", ".join(f"{k} = {v:.6g}" for k, v in best.params.items()),
            f"# load: controller config_file (graph) or controllers.calibration({cfg.model.controller!r}, this)", ""]
    tmp = path.with_suffix(".tmp")
    tmp.write_text("\n".join(head) + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=120))
    os.replace(tmp, path)


def convergence_plot(study, path: Path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ts = sorted(complete_trials(study), key=lambda t: t.number)
    vals = [t.value for t in ts]
    best = [min(vals[:i + 1]) for i in range(len(vals))]
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(range(1, len(vals) + 1), vals, ".", alpha=0.5, label="cost of the trial")
    ax.plot(range(1, len(vals) + 1), best, "-", drawstyle="steps-post", label="best so far")
    pos = [v for v in vals if v > 0]
    if pos and max(pos) / min(pos) > 100:
        ax.set_yscale("log")
    ax.set_xlabel("complete trial")
    ax.set_ylabel("cost")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def group_table(items: list, columns: dict) -> list[str]:
    """Markdown rows per scenario group: spins, road departures, median / max error (m) of each
    column (label -> {key -> kept figures}) and the median error ratio against ``none``."""
    groups = {}
    for it in items:
        groups.setdefault(it.group, []).append(it.key)
    labels = list(columns)
    head = ["group", "n"] + [f"spins {c}" for c in labels] + [f"departures {c}" for c in labels] + \
        [f"median / max error {c} (m)" for c in labels] + [f"median error / none {c}" for c in labels if c != NO_CONTROL]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for g, keys in sorted(groups.items()):
        row = [g, str(len(keys))]
        row += [str(sum(columns[c][k]["spin"] for k in keys)) for c in labels]
        row += [str(sum(columns[c][k]["departure"] for k in keys)) for c in labels]
        for c in labels:
            e = [columns[c][k]["error"] for k in keys]
            row.append(f"{statistics.median(e):.2f} / {max(e):.2f}")
        for c in labels:
            if c != NO_CONTROL and NO_CONTROL in columns:
                r = [columns[c][k]["error"] / max(columns[NO_CONTROL][k]["error"], 1e-9) for k in keys]
                row.append(f"{statistics.median(r):.2f}")
        lines.append("| " + " | ".join(row) + " |")
    return lines


def write_report(cfg: Config, study, ref: dict, out: Path, prov: dict, workers: int) -> Path:
    """report.md: the provenance, the convergence plot, the parameter table, the training tables."""
    convergence_plot(study, out / "convergence.png")
    best, default = study.best_trial, _default_trial(study)
    ts = complete_trials(study)
    walls = [t.user_attrs["wall_time"] for t in ts if "wall_time" in t.user_attrs]
    lines = [f"# Calibration {cfg.name}: {cfg.model.controller}", "",
             f"{prov['tool']}, code `{prov['code_sha'][:12]}`, {prov['date']}. Config `{prov['config']}`; "
             f"training `{prov['training']}` (sha256 `{(prov['training_sha256'] or '-')[:12]}`, "
             f"{len(cfg.training)} scenarios), constraints: {', '.join(prov['constraints']) or 'none'}.", "",
             f"Sampler {cfg.model.sampler}, seed {cfg.model.seed}, {len(ts)} complete trials "
             f"({len(study.trials) - len(ts)} failed / stopped), {workers} worker(s) in this session; "
             + (f"time per trial: median {statistics.median(walls):.1f} s, total {sum(walls) / 60:.1f} min. "
                if walls else "")
             + f"Best cost {best.value:.4g} (trial {best.number}); hand calibration "
             + (f"{default.value:.4g}." if default else "not evaluated."), "",
             f"Cost: `{prov['cost']}`; weights `{json.dumps(prov['cost_weights'])}`.", "",
             "![convergence](convergence.png)", "", "## Parameters", "",
             "| parameter | low | high | scale | hand calibration | best |", "|---|---|---|---|---|---|"]
    for p in cfg.model.parameters:
        lines.append(f"| `{p.path if isinstance(p.path, str) else ', '.join(p.path)}` | {p.low:g} | {p.high:g} | "
                     f"{'log' if p.log else 'int' if p.int else 'linear'}{' x' if p.scale else ''} | "
                     f"{cfg.defaults[p.name]:.6g} | {best.params[p.name]:.6g} |")
    if cfg.training and default is not None and "runs" in best.user_attrs and "runs" in default.user_attrs:
        cols = {NO_CONTROL: {k: _kept(v) for k, v in ref.items()},
                "hand": {r["key"]: r for r in default.user_attrs["runs"] if "violation" not in r},
                "best": {r["key"]: r for r in best.user_attrs["runs"] if "violation" not in r}}
        lines += ["", "## Training set: before (hand calibration) and after (best)", ""]
        lines += group_table(cfg.training, cols)
        for label, t in (("hand", default), ("best", best)):
            v = [_violation_text(r) for r in t.user_attrs["runs"] if r.get("violation")]
            lines.append(f"\nConstraint violations ({label}): {', '.join(v) or 'none'}.")
    lines += ["", "Validation: `iesp-calibrate --evaluate <this dir>/"
              f"{cfg.model.controller}_calibrated.yaml --campaign <validation campaign>` (never tune on it)."]
    path = out / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def _violation_text(r: dict) -> str:
    """One constraint violation for the report: a passive scenario's action, or a failed sine with dwell."""
    if "passed" in r:
        return (f"{r['key']} (sine with dwell failed: yaw-rate ratios {r.get('ratio_1000', math.nan):.0%} / "
                f"{r.get('ratio_1750', math.nan):.0%} at 1.000 / 1.750 s, displacement "
                f"{r.get('displacement', math.nan):.2f} m{'; ' + r['error'] if r.get('error') else ''})")
    return (f"{r['key']} (max DeltaMyaw {r.get('max_delta_m_yaw', math.nan):.0f} N m, torque cut "
            f"{r.get('max_torque_cut', math.nan):.1f} %, brake {r.get('max_brake_torque', math.nan):.0f} N m "
            f"against {r.get('max_brake_torque_none', math.nan):.0f} without control)")


# ------------------------------------------------------------------------------------ commands

def calibrate(config, out: Path | None = None, workers: int | None = None, budget: int | None = None,
              stream=sys.stdout, scheduler: str | None = None) -> int:
    """Run (or resume) the calibration of ``config``; EXIT_OK when the budget is complete, EXIT_STOPPED."""
    cfg = load_config(config)
    m = cfg.model
    out = Path(out) if out is not None else Path("runs/calibration") / cfg.name
    workers = workers or m.workers
    budget = budget or m.budget
    lock = lock_dir(out, "iesp-calibrate", CalibrationError)
    runner = None
    try:
        study = open_study(out / STUDY_FILE, cfg.name, m.sampler, m.seed, cfg.defaults, config_sha(cfg))
        stream.write(f"calibration {cfg.name}: {m.controller}, {len(m.parameters)} parameters, "
                     f"{len(cfg.training)} training + {len(cfg.passive) + len(cfg.swd)} constraint scenarios, "
                     f"{m.sampler} seed {m.seed}, {len(complete_trials(study))}/{budget} trials done, in {out}\n")
        stream.flush()
        with _Signals() as sig:
            try:
                if m.objective:
                    evaluate, ref = plugin_objective(m.objective), {}
                else:
                    runner = Runner(cfg.training + cfg.passive + cfg.swd, workers, m.controller, scheduler)
                    sig.interruptible = True
                    try:
                        ref = reference_runs(cfg, runner, out, stream)
                    finally:
                        sig.interruptible = False
                    evaluate = scenario_objective(cfg, runner, ref)
                code = optimise(study, distributions(m.parameters), evaluate, budget, sig, stream)
            except Stopped:
                code = EXIT_STOPPED
        if stream.isatty():
            stream.write("\n")
        if code == EXIT_STOPPED:
            stream.write(f"stopped: {len(complete_trials(study))}/{budget} trials done; rerun the same command "
                         f"to resume\n")
            return code
        best = study.best_trial
        prov = provenance(cfg, study, best)
        (out / "provenance.json").write_text(json.dumps(prov, indent=1))
        yml = out / f"{m.controller}_calibrated.yaml"
        write_calibrated(cfg, best, prov, yml)
        rep = write_report(cfg, study, ref, out, prov, workers)
        stream.write(f"best cost {best.value:.6g} (trial {best.number}); {yml}, {out / 'provenance.json'}, {rep}\n")
        return EXIT_OK
    finally:
        if runner is not None:
            runner.close()
        lock.close()


def evaluate_calibrated(calibrated, campaign, controller: str | None = None, out: Path | None = None,
                        workers: int = 1, stream=sys.stdout, scheduler: str | None = None) -> int:
    """Run a calibrated YAML, the controller's shipped (default) calibration and no control on
    ``campaign`` (e.g. the held-out validation set) and write ``OUT/report.md`` with the same group
    tables as training."""
    calibrated = Path(calibrated)
    if controller is None:
        prov = calibrated.parent / "provenance.json"
        if not prov.is_file():
            raise CalibrationError(f"{calibrated}: no provenance.json beside it: give --controller")
        controller = json.loads(prov.read_text())["controller"]
    why = controllers.name_problem(controller)
    if why:
        raise CalibrationError(f"--controller = {controller!r}: {why}")
    from iesp_scenario.scenario import ScenarioError
    try:
        data = read_yaml(calibrated, CalibrationError)
        ctl_cfg = controllers.calibration(controller, data)
        controllers.make_controller(controller, ctl_cfg)
    except (controllers.ControllerError, ScenarioError) as e:
        raise CalibrationError(f"{calibrated}: not a calibration of {controller!r}: {e}") from None
    items, sha = _training_set(str(campaign), Path(campaign), controller)
    out = Path(out) if out is not None else calibrated.parent / f"evaluate-{Path(campaign).stem}"
    lock = lock_dir(out, "iesp-calibrate", CalibrationError)
    runner = Runner(items, workers, controller, scheduler)
    t0 = time.monotonic()
    try:
        keys = [it.key for it in items]
        with _Signals() as sig:
            sig.interruptible = True
            try:
                cols = {}
                for label, ctl, c in ((NO_CONTROL, NO_CONTROL, None), ("default", controller, None),
                                      ("calibrated", controller, ctl_cfg)):
                    stream.write(f"{label}: {len(keys)} scenarios\n")
                    stream.flush()
                    cols[label] = {k: _kept(r) for k, r in runner.run(keys, ctl, c).items()}
            except Stopped:
                stream.write("stopped: nothing written\n")
                return EXIT_STOPPED
            finally:
                sig.interruptible = False
    finally:
        runner.close()
        lock.close()
    lines = [f"# Evaluation of `{calibrated}` on `{campaign}`", "",
             f"{controller}: the calibrated YAML (sha256 `{hashlib.sha256(calibrated.read_bytes()).hexdigest()[:12]}`) "
             f"against the controller's default (shipped) calibration and no control, {len(items)} scenarios (campaign sha256 `{sha[:12]}`), "
             f"code `{code_fingerprint({controller})[:12]}`, {time.strftime('%Y-%m-%dT%H:%M:%S%z')}, "
             f"{(time.monotonic() - t0) / 60:.1f} min with {workers} worker(s).", ""]
    lines += group_table(items, cols)
    lines += ["", "## Runs", "", "| scenario | spin none / default / calibrated | max error none / default / calibrated (m) |",
              "|---|---|---|"]
    for k in keys:
        lines.append(run_row(k, cols))
    (out / "report.md").write_text("\n".join(lines) + "\n")
    (out / "results.json").write_text(json.dumps(cols, indent=1))
    stream.write(f"report: {out / 'report.md'}\n")
    return EXIT_OK


def run_row(key: str, cols: dict) -> str:
    """One scenario's row of the evaluation's per-run table: spin and max error for each column."""
    spins = " / ".join("yes" if cols[c][key]["spin"] else "no" for c in cols)
    errors = " / ".join(f"{cols[c][key]['error']:.2f}" for c in cols)
    return f"| {key} | {spins} | {errors} |"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="iesp-calibrate", description=__doc__.split("\n\n")[0])
    ap.add_argument("config", nargs="?", help="calibration YAML (campaigns/calibration/*.yaml)")
    ap.add_argument("--out", type=Path, help="output directory (default runs/calibration/<study>; with "
                                             "--evaluate: <calibrated's dir>/evaluate-<campaign>)")
    ap.add_argument("--workers", type=int, help="scenario runs at once (default: the file's workers; 1 with --evaluate)")
    ap.add_argument("--budget", type=int, help="complete trials (default: the file's budget)")
    ap.add_argument("--evaluate", type=Path, metavar="CALIBRATED", help="run a calibrated YAML on --campaign")
    ap.add_argument("--campaign", type=Path, help="with --evaluate: the campaign (e.g. the validation set)")
    ap.add_argument("--controller", help="with --evaluate: the controller (default: from provenance.json)")
    cluster.add_arguments(ap, "scenario runs")
    a = ap.parse_args(argv)
    try:
        if a.workers is not None and a.workers < 1:
            raise CalibrationError(f"--workers = {a.workers}: must be >= 1")
        if a.budget is not None and a.budget < 1:
            raise CalibrationError(f"--budget = {a.budget}: must be >= 1")
        if a.evaluate:
            if a.config or not a.campaign:
                raise CalibrationError("--evaluate CALIBRATED needs --campaign FILE and no CONFIG")
            return evaluate_calibrated(a.evaluate, a.campaign, a.controller, a.out, a.workers or 1,
                                       scheduler=a.scheduler)
        if not a.config:
            ap.error("give CONFIG or --evaluate CALIBRATED --campaign FILE")
        return calibrate(a.config, a.out, a.workers, a.budget, scheduler=a.scheduler)
    except (CalibrationError, CampaignError, cluster.ClusterError) as e:
        print(f"iesp-calibrate: {e}", file=sys.stderr)
        return EXIT_INVALID


if __name__ == "__main__":
    sys.exit(main())
