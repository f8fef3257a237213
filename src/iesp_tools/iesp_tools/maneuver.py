"""``iesp-maneuver``: the standard open-loop manoeuvres, driven by the steering robot and scored.

* ``iesp-maneuver fmvss126 [--controller NAME ...] [--car FILE] [--out DIR] [--workers N]
  [--mode inprocess|graph]``: the FMVSS No. 126 procedure (UN R140, ISO 19365). Per controller:
  the slowly increasing steer at 80 km/h (13.5 deg/s, left and right, the speed held) gives A, the
  steering-wheel angle at 0.3 g (linear regression; the mean of the two directions' |A|); then
  the sine-with-dwell series (0.7 Hz, 500 ms dwell) from 1.5A in 0.5A steps up to the greater of
  6.5A and 270 deg (at most 300 deg), both directions, each entered coasting at 80 km/h (a speed
  holder to the start of steer, then the throttle released). Scored by
  ``iesp_scenario.fmvss126`` (yaw-rate ratios at COS + 1.000 s and + 1.750 s on every run, the
  lateral displacement at BOS + 1.07 s on the runs at 5A or more).
* ``iesp-maneuver step-steer [...]``: the ISO 7401 step steer at 80 km/h to the steering-wheel
  angle of 4 m/s^2 on the slowly increasing steer's line (or ``--amplitude-deg``), 500 deg/s,
  throttle held from the start of steer, left and right: the yaw-rate response time (50 % steer to
  90 % of the steady yaw rate), peak response time, overshoot and gain per controller, scored by
  ``iesp_scenario.step_steer``.
* ``iesp-maneuver iso3888-1`` / ``iso3888-2 [--controller NAME ...] [--car FILE] [--out DIR]
  [--workers N]``: the ISO 3888 double lane changes through the autopilot (``iesp_tools.lane_change``,
  in-process): the highest entry speed without a cone touched per controller, and a tyre burst at
  the entry.
* ``iesp-maneuver all [...]``: the four above into ``DIR/fmvss126-<car>/``, ``DIR/step-steer-<car>/``
  (the step steer on the A of the FMVSS 126 run, no second slowly increasing steer) and
  ``DIR/lane-change-<car>/``, then ``DIR/report.md``: the FMVSS 126 verdicts, the step-steer figures
  and the lane-change maximum speeds per controller in one report (each procedure's own report
  beside it).

The FMVSS 126 and step-steer commands write its scenario files (``DIR/scenarios/*.yaml``, valid scenario files: any one
reruns alone with ``python -m iesp_tools.inprocess``), ``DIR/results.json``, ``DIR/report.md``
and the figures (``DIR/*.png``). Runs go in parallel through the campaign runner's worker
machinery (``campaign.run_one``'s process pool set-up and ``campaign.Progress``), in-process by
default (``--mode graph``: every run through the node graph, its bag read back: the same numbers).
Degrees of steering-wheel angle and km/h at this user-facing edge (the regulation's units); SI
inside. Exit code 0 when every run ran (whatever the verdicts), 1 when a run failed, 2 for bad input
(nothing written).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np
import yaml

from iesp_scenario import fmvss126 as reg
from iesp_scenario import step_steer as iso7401
from iesp_scenario.scenario import ScenarioError, load_scenario, parse_scenario

from . import cluster
from .campaign import Progress, git_commit

#: [m/s] the regulation's entry speed, 80 km/h
ENTRY_SPEED = 80.0 / 3.6
#: [s] the start of steer of every manoeuvre (the speed holder has the car at speed before it)
STEER_START = 1.0
#: [s] the regulation's zeroing range ends here, clear of the phaseless filters' reach before the steer
ZERO_BEFORE = STEER_START - 0.2
#: [s] simulated after the sine's completion: COS + 1.75 s and the filters' edge
SWD_TAIL = 2.25
#: [deg] the slowly increasing steer's final angle: past 0.5 g on any car the scenarios' plant takes
SIS_FINAL_DEG = 120.0
#: [m/s^2] the step steer's steady lateral acceleration (ISO 7401: 4 m/s^2)
STEP_ACCELERATION = 4.0
#: [deg/s] the step steer's rate (ISO 7401: the step within 0.15 s, 200-500 deg/s and more)
STEP_RATE_DEG_S = 500.0
#: [s] the step steer's run after the start of steer, and the steady window at its end
STEP_RUN, STEP_STEADY = 5.0, 1.5
#: the road: dry, peak friction 0.9 (FMVSS 126 S6.2.2: a peak braking coefficient of at least 0.9)
ROAD = {"condition": "dry", "mu": 0.9}
#: the path the metrics measure against (the robot does not follow it)
STRAIGHT = {"segments": [{"kind": "straight", "length": 2000.0}]}
DEFAULT_CONTROLLERS = ("iesp", "linear", "none")
DEFAULT_CAR = "saloon.yaml"


class ManeuverError(ValueError):
    """Bad input of the command (a car file, a controller, an option); the lane changes' errors
    (``lane_change.LaneChangeError``) are ManeuverErrors too."""


def write_text_atomic(path: Path, text: str):
    """Write ``text`` to ``path`` through a temporary file renamed over it: a reader never sees a
    half-written report."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    tmp.replace(path)


# ------------------------------------------------------------------------------ scenarios

def run_duration(d: float) -> float:
    """s, ``d`` rounded up to a whole number of 50 ms (a whole number of control periods)."""
    return round(math.ceil(d / 0.05 - 1e-9) * 0.05, 6)


def scenario_base(name: str, description: str, car, controller: str, trajectory: dict, initial_speed: float,
                  duration: float, pedals=None) -> dict:
    """The scenario mapping every manoeuvre builds on (the steering robot's here, the lane changes'
    in ``lane_change.scenario_data``): the car file, the road (ROAD), the path, the entry speed
    [m/s], the controller, the run's end (``duration`` s rounded up by :func:`run_duration`) and
    the pedals section when given."""
    d = {"name": name, "description": description, "car": {"params_file": str(car)}, "road": dict(ROAD),
         "trajectory": trajectory, "initial_speed": initial_speed, "controller": controller,
         "end": {"duration": run_duration(duration)}}
    if pedals:
        d["pedals"] = pedals
    return d


def scenario(name: str, car: str, controller: str, profile: dict, duration: float, pedals=None) -> dict:
    """A scenario mapping driven by the steering robot: 80 km/h on the straight, ``profile`` (the
    schema's driver.profile, degrees), coasting unless ``pedals`` (the schema's pedals section)."""
    d = scenario_base(name, f"{name}: steering robot, {profile['kind']}", car, controller, STRAIGHT, ENTRY_SPEED,
                      duration, pedals)
    d["driver"] = {"kind": "steering_robot", "pedals": "plan" if pedals else "coast", "profile": profile}
    return d


def sis_scenario(car, controller, direction) -> dict:
    """The slowly increasing steer (FMVSS 126 S7.6): 13.5 deg/s at 80 km/h held by the speed holder."""
    prof = {"kind": "slowly_increasing", "start": STEER_START, "amplitude_deg": SIS_FINAL_DEG, "rate_deg_s": 13.5,
            "direction": direction}
    return scenario(f"sis_{controller}_{direction}", car, controller, prof,
                    STEER_START + SIS_FINAL_DEG / 13.5 + 0.5, pedals={"speed_holder": {}})


def swd_scenario(car, controller, amplitude_deg, direction) -> dict:
    """One sine with dwell (FMVSS 126 S7.9), entered coasting at 80 km/h."""
    prof = {"kind": "sine_with_dwell", "start": STEER_START, "amplitude_deg": round(amplitude_deg, 6),
            "frequency": 0.7, "dwell": 0.5, "direction": direction}
    return scenario(f"swd_{controller}_{amplitude_deg:.1f}deg_{direction}", car, controller, prof,
                    STEER_START + 1.0 / 0.7 + 0.5 + SWD_TAIL)


def step_scenario(car, controller, amplitude_deg, direction) -> dict:
    """An ISO 7401 step steer: throttle held from the start of steer (the speed holder's last)."""
    prof = {"kind": "step", "start": STEER_START, "amplitude_deg": round(amplitude_deg, 6),
            "rate_deg_s": STEP_RATE_DEG_S, "direction": direction}
    return scenario(f"step_{controller}_{amplitude_deg:.1f}deg_{direction}", car, controller, prof,
                    STEER_START + STEP_RUN, pedals={"speed_holder": {"until": STEER_START, "after": "hold"}})


def write(out: Path, data: dict) -> Path:
    """Validate, then write one scenario file (a ScenarioError naming it, and nothing written)."""
    path = out / "scenarios" / f"{data['name']}.yaml"
    parse_scenario(data, source=str(path), base_dir=path.parent)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


# ------------------------------------------------------------------------------ one run (a worker)

def channels(sc, h: dict) -> dict:
    """The channels of an in-process run of scenario ``sc`` from its history ``h``: t, steering-wheel
    angle (the robot's command times the ratio), yaw rate, lateral acceleration (the IMU's,
    corrected for the roll angle as the regulation corrects it), y, speed."""
    return {"t": h["t"], "swa": h["steering"] * sc.steering_ratio, "yaw_rate": h["yaw_rate"],
            "ay": reg.roll_corrected(h["ay"], h["az"], h["roll"]), "y": h["y"], "speed": h["speed"]}


def signals_inprocess(path: str) -> dict:
    """The channels (:func:`channels`) of one in-process run of the scenario file ``path``."""
    from .inprocess import run_scenario
    sc = load_scenario(path)
    return channels(sc, run_scenario(sc, record=True).history)


def signals_graph(path: str, runs_dir: str) -> dict:
    """The same channels of one run through the node graph, read from its bag (samples 0..N of the
    scenario, joined by stamp)."""
    from .bag import open_bag, stamp_ns_msg
    from .run import run
    sc = load_scenario(path)
    code, run_dir, rec = run(path, Path(runs_dir), timeout=600.0, quiet=True)
    if code != 0 or not rec or not rec.get("bag"):
        raise RuntimeError(f"graph run of {path} failed (exit code {code}); logs in {run_dir}/logs")
    bag = open_bag(rec["bag"])
    period = round(sc.control_period * 1e9)
    n = sc.n_periods + 1
    cols = {k: np.full(n, np.nan) for k in ("swa", "yaw_rate", "ay", "az", "roll", "y", "speed")}
    for m in bag.messages(["/vehicle/ground_truth", "/vehicle/imu", "/driver/command"]):
        msg = m.decode()
        k = round(stamp_ns_msg(msg.header.stamp) / period)
        if k >= n:
            continue
        if m.topic == "/vehicle/ground_truth":
            cols["yaw_rate"][k], cols["y"][k], cols["speed"][k] = msg.yaw_rate, msg.pose.position.y, msg.speed
            cols["roll"][k] = msg.roll
        elif m.topic == "/vehicle/imu":
            cols["ay"][k], cols["az"][k] = msg.linear_acceleration.y, msg.linear_acceleration.z
        else:
            cols["swa"][k] = msg.road_wheel_angle * sc.steering_ratio
    missing = [k for k, v in cols.items() if np.isnan(v).any()]
    if missing:
        raise RuntimeError(f"{rec['bag']}: samples missing in {', '.join(missing)}")
    return {"t": np.arange(n) * sc.control_period, "ay": reg.roll_corrected(cols.pop("ay"), cols.pop("az"),
                                                                            cols.pop("roll")), **cols}


def run_case(task: dict) -> dict:
    """Run one manoeuvre and score it (in a worker process): the task's ``kind`` (sis, swd, step),
    ``path``, ``mode``; returns the scores and the traces for the figures, or the error."""
    t0 = time.perf_counter()
    out = {k: task[k] for k in ("kind", "controller", "direction", "amplitude_deg", "path")}
    try:
        s = signals_inprocess(task["path"]) if task["mode"] == "inprocess" else \
            signals_graph(task["path"], task["runs_dir"])
        out.update(score(task, s), status="ok")
    except (reg.ScoringError, RuntimeError, ScenarioError) as e:
        out.update(status="failed", error=f"{type(e).__name__}: {e}")
    out["wall_time"] = time.perf_counter() - t0
    return out


def score(task: dict, s: dict) -> dict:
    """The scores of one run's channels ``s`` for its kind."""
    t, d = s["t"], 1.0 if task["direction"] == "left" else -1.0
    entry = {"entry_speed_kmh": float(np.interp(STEER_START, t, s["speed"]) * 3.6)}
    if task["kind"] == "sis":
        swa, _, ay = reg.filtered_signals(t, s["swa"], s["yaw_rate"], s["ay"], ZERO_BEFORE)
        return {**entry, "A_deg": math.degrees(reg.steering_at(swa, ay)),
                "slope_deg_per_ms2": math.degrees(reg.steering_at(swa, ay, 1.0) - reg.steering_at(swa, ay, 0.0))}
    if task["kind"] == "step":
        r_f = reg.phaseless_lowpass(s["yaw_rate"], reg.sample_rate(t), reg.MOTION_FILTER_HZ)
        r = iso7401.step_response(t, s["swa"], r_f, steady_window=STEP_STEADY)
        return {**entry, **r.as_dict(), "trace_t": t[::4].tolist(), "trace_r": (d * s["yaw_rate"][::4]).tolist()}
    sc = reg.score_sine_with_dwell(t, s["swa"], s["yaw_rate"], s["ay"], d, math.radians(task["amplitude_deg"]),
                                   math.radians(task["A_deg"]), ZERO_BEFORE)
    swa_f, r_f, ay_f = reg.filtered_signals(t, s["swa"], s["yaw_rate"], s["ay"], ZERO_BEFORE)
    tt = np.concatenate(([sc.bos], t[t > sc.bos]))
    disp = d * reg.double_integral(tt, np.interp(tt, t, ay_f))
    truth = d * (float(np.interp(sc.bos + reg.DISPLACEMENT_TIME, t, s["y"])) - float(np.interp(sc.bos, t, s["y"])))
    scores = {k: v for k, v in sc.as_dict().items() if k not in ("amplitude", "direction")}   # the task's own
    return {**entry, **scores, "displacement_truth": truth, "trace_t": t[::4].tolist(),
            "trace_r": (d * r_f[::4]).tolist(), "trace_disp_t": (tt[::4] - sc.bos).tolist(),
            "trace_disp": disp[::4].tolist()}


def run_all(tasks: list, workers: int, stream=sys.stdout) -> list:
    """Run the tasks on the cluster (``cluster.pool``: an embedded one of ``workers`` processes, or
    ``$IESP_SCHEDULER``'s, which ``--scheduler`` sets), progress lines on ``stream``; the results in
    the tasks' order."""
    prog = Progress(len(tasks), 0, stream)
    results = [None] * len(tasks)
    with cluster.pool(workers, names={t["controller"] for t in tasks}, stream=stream) as pool:
        futs = {pool.submit(run_case, task): i for i, task in enumerate(tasks)}
        for fut in futs:   # in order; the pool runs them as workers free up
            i = futs[fut]
            results[i] = fut.result()
            prog.update(Path(tasks[i]["path"]).stem, results[i]["status"], results[i]["wall_time"])
    return results


def task(kind, path, controller, direction, mode, out, amplitude_deg=None, A_deg=None) -> dict:
    return {"kind": kind, "path": str(path), "controller": controller, "direction": direction, "mode": mode,
            "runs_dir": str(out / "runs"), "amplitude_deg": amplitude_deg, "A_deg": A_deg}


# ------------------------------------------------------------------------------ the procedures

def find_A(car, controllers, out, mode, workers, stream) -> dict:
    """Per controller: the slowly increasing steer both ways and A (deg, the mean of |A|), the
    line's slope (deg per m/s^2) and the runs."""
    tasks = [task("sis", write(out, sis_scenario(car, c, d)), c, d, mode, out) for c in controllers
             for d in ("left", "right")]
    stream.write(f"slowly increasing steer: {len(tasks)} runs\n")
    res = run_all(tasks, workers, stream)
    failed = [r for r in res if r["status"] != "ok"]
    if failed:
        raise RuntimeError("slowly increasing steer failed: " + "; ".join(r["error"] for r in failed))
    return {c: {"A_deg": round(float(np.mean([abs(r["A_deg"]) for r in res if r["controller"] == c])), 1),
                "slope": float(np.mean([r["slope_deg_per_ms2"] for r in res if r["controller"] == c])),
                "runs": [r for r in res if r["controller"] == c]} for c in controllers}


def fmvss126(car, controllers, out: Path, mode="inprocess", workers=2, stream=sys.stdout) -> dict:
    """The whole FMVSS 126 procedure per controller; writes results.json, report.md and figures."""
    sis = find_A(car, controllers, out, mode, workers, stream)
    tasks = []
    for c in controllers:
        a = sis[c]["A_deg"]
        amps = [math.degrees(x) for x in reg.series_amplitudes(math.radians(a))]
        stream.write(f"{c}: A = {a:.1f} deg; sine with dwell at {len(amps)} amplitudes "
                     f"({amps[0]:.1f} to {amps[-1]:.1f} deg), both directions\n")
        tasks += [task("swd", write(out, swd_scenario(car, c, x, d)), c, d, mode, out, x, a)
                  for x in amps for d in ("left", "right")]
    res = run_all(tasks, workers, stream)
    result = {"car": str(car), "mode": mode, "git": git_commit(), "date": time.strftime("%Y-%m-%d %H:%M UTC",
              time.gmtime()), "controllers": list(controllers),
              "A": {c: {k: v for k, v in sis[c].items() if k != "runs"} | {"runs": [_brief(r) for r in sis[c]["runs"]]}
                    for c in controllers},
              "runs": res}
    write_results(out, result)
    figures = fmvss126_figures(result, out)
    write_text_atomic(out / "report.md", fmvss126_report(result, figures))
    return result


def step_steer(car, controllers, out: Path, mode="inprocess", workers=2, amplitude_deg=None,
               stream=sys.stdout, sis=None) -> dict:
    """The step steer per controller, both directions; writes results.json, report.md, a figure.
    The step's angle: ``amplitude_deg``, else 4 m/s^2 on the slowly increasing steer's line, from
    ``sis`` (an FMVSS 126 result's ``A``: per controller A_deg and slope) or run here."""
    if amplitude_deg is None and sis is None:
        sis = find_A(car, controllers, out, mode, workers, stream)
    tasks = []
    for c in controllers:
        amp = amplitude_deg if amplitude_deg is not None else \
            sis[c]["A_deg"] + sis[c]["slope"] * (STEP_ACCELERATION - reg.A_ACCELERATION)
        tasks += [task("step", write(out, step_scenario(car, c, amp, d)), c, d, mode, out, amp) for d in ("left", "right")]
    res = run_all(tasks, workers, stream)
    result = {"car": str(car), "mode": mode, "git": git_commit(),
              "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "controllers": list(controllers), "runs": res}
    write_results(out, result)
    fig = step_figure(result, out)
    write_text_atomic(out / "report.md", step_report(result, fig))
    return result


def _brief(r: dict) -> dict:
    return {k: v for k, v in r.items() if not k.startswith("trace")}


def write_results(out: Path, result: dict):
    """``out/results.json``: every run's scores (SI; the traces, only for the figures, left out)."""
    write_text_atomic(out / "results.json", json.dumps({**result, "runs": [_brief(r) for r in result["runs"]]},
                                                       indent=1))


# ------------------------------------------------------------------------------ reports

def verdicts(result: dict) -> dict:
    """Per controller: worst ratios, smallest judged displacement, failures per criterion, verdict."""
    out = {}
    for c in result["controllers"]:
        runs = [r for r in result["runs"] if r["controller"] == c]
        ok = [r for r in runs if r["status"] == "ok"]
        judged = [r for r in ok if r["judged_displacement"]]
        v = {"runs": len(runs), "failed_runs": len(runs) - len(ok),
             "worst_1000": max((r["ratio_1000"] for r in ok), default=math.nan),
             "worst_1750": max((r["ratio_1750"] for r in ok), default=math.nan),
             "min_displacement": min((r["displacement"] for r in judged), default=math.nan),
             "fail_1000": sum(not r["pass_1000"] for r in ok), "fail_1750": sum(not r["pass_1750"] for r in ok),
             "fail_displacement": sum(r["pass_displacement"] is False for r in judged), "judged": len(judged)}
        v["passed"] = v["failed_runs"] == 0 and not (v["fail_1000"] or v["fail_1750"] or v["fail_displacement"])
        out[c] = v
    return out


def _pf(flag) -> str:
    return "-" if flag is None else ("PASS" if flag else "**FAIL**")


def verdict_table(result: dict) -> list:
    """The FMVSS 126 verdict per controller as markdown table lines (:func:`verdicts`)."""
    v = verdicts(result)
    lines = ["| controller | A [deg] | worst yaw ratio at 1.000 s | worst at 1.750 s | smallest displacement at >= 5A "
             "[m] | runs failing (1.000 s / 1.750 s / displacement) | verdict |", "|---|---|---|---|---|---|---|"]
    for c in result["controllers"]:
        x = v[c]
        lines.append(f"| {c} | {result['A'][c]['A_deg']:.1f} | {x['worst_1000']:.1%} | {x['worst_1750']:.1%} | "
                     f"{x['min_displacement']:.2f} | {x['fail_1000']} / {x['fail_1750']} / {x['fail_displacement']} "
                     f"of {x['runs']} ({x['judged']} judged on displacement)"
                     + (f", {x['failed_runs']} runs did not complete" if x["failed_runs"] else "")
                     + f" | {'PASS' if x['passed'] else '**FAIL**'} |")
    return lines


def fmvss126_report(result: dict, figures: list) -> str:
    lim1, lim2 = reg.RATIO_LIMITS
    lines = [f"# FMVSS 126 sine with dwell: {Path(result['car']).name}", "",
             f"`iesp-maneuver fmvss126`, {result['date']}, code {result['git']}, mode {result['mode']}. "
             f"Steering robot at 80 km/h on a dry road of peak friction {ROAD['mu']}; the slowly increasing steer "
             f"(13.5 deg/s, speed held) gives A at 0.3 g (regression over 0.1-0.375 g, mean of left and right); "
             f"the sine with dwell (0.7 Hz, 500 ms dwell) from 1.5A in 0.5A steps to max(6.5A, 270 deg) "
             f"(at most 300 deg), both directions, entered coasting. Criteria: yaw rate at COS + 1.000 s "
             f"<= {lim1:.0%} and at COS + 1.750 s <= {lim2:.0%} of the first peak after the steering reversal "
             f"(every run); lateral displacement of the CG at BOS + 1.07 s >= {reg.DISPLACEMENT_MIN} m (runs at "
             f">= 5A; the double integral of the 6 Hz-filtered lateral acceleration, as the regulation; the "
             f"ground truth's beside it). Filters: 12-pole phaseless Butterworth, 10 Hz steering, 6 Hz yaw rate "
             f"and lateral acceleration.", "",
             "## Verdict", ""] + verdict_table(result)
    for c in result["controllers"]:
        a = result["A"][c]
        lines += ["", f"## {c}", "",
                  "A: " + ", ".join(f"{r['direction']} {r['A_deg']:.2f} deg (entry {r['entry_speed_kmh']:.1f} km/h)"
                                    for r in a["runs"]) + f"; A = {a['A_deg']:.1f} deg.", "",
                  "| amplitude [deg] | direction | entry [km/h] | peak yaw rate [deg/s] | ratio 1.000 s | | "
                  "ratio 1.750 s | | displacement [m] (truth) | |", "|---|---|---|---|---|---|---|---|---|---|"]
        for r in (r for r in result["runs"] if r["controller"] == c):
            if r["status"] != "ok":
                lines.append(f"| {r['amplitude_deg']:.1f} | {r['direction']} | - | run failed: {r['error']} |||||||")
                continue
            lines.append(f"| {r['amplitude_deg']:.1f} | {r['direction']} | {r['entry_speed_kmh']:.1f} | "
                         f"{math.degrees(r['peak_yaw_rate']):.1f} | {r['ratio_1000']:.1%} | {_pf(r['pass_1000'])} | "
                         f"{r['ratio_1750']:.1%} | {_pf(r['pass_1750'])} | {r['displacement']:.2f} "
                         f"({r['displacement_truth']:.2f}) | {_pf(r['pass_displacement'])} |")
    lines += ["", "## Figures", ""] + [f"![{f}]({f})" for f in figures]
    return "\n".join(lines) + "\n"


def fmvss126_figures(result: dict, out: Path) -> list:
    """Per controller: the yaw rate of every run (in the first steer's direction) and the lateral
    displacement from BOS, left and right; and the ratios and displacements against amplitude."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    files = []
    for c in result["controllers"]:
        runs = [r for r in result["runs"] if r["controller"] == c and r["status"] == "ok"]
        fig, ax = plt.subplots(2, 2, figsize=(12, 8), sharex="row")
        amps = sorted({r["amplitude_deg"] for r in runs})
        cmap = plt.get_cmap("viridis")
        for j, d in enumerate(("left", "right")):
            for r in (r for r in runs if r["direction"] == d):
                col = cmap(amps.index(r["amplitude_deg"]) / max(1, len(amps) - 1))
                ax[0, j].plot(r["trace_t"], np.degrees(r["trace_r"]), color=col, lw=0.8)
                ax[1, j].plot(r["trace_disp_t"], r["trace_disp"], color=col, lw=0.8)
            ax[0, j].set_title(f"{c}, first steer {d}: yaw rate (6 Hz)", fontsize=9)
            ax[0, j].set_xlabel("t [s]")
            ax[0, j].set_ylabel("yaw rate [deg/s], + = first steer's way")
            ax[1, j].axvline(reg.DISPLACEMENT_TIME, color="k", ls="--", lw=0.8)
            ax[1, j].axhline(reg.DISPLACEMENT_MIN, color="r", ls="--", lw=0.8)
            ax[1, j].set_title("lateral displacement from BOS (double integral of a_y)", fontsize=9)
            ax[1, j].set_xlim(0.0, 2.0)
            ax[1, j].set_xlabel("t - BOS [s]")
            ax[1, j].set_ylabel("displacement [m]")
            for a in ax[:, j]:
                a.grid(True, alpha=0.3)
        sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(amps[0], amps[-1]))
        fig.colorbar(sm, ax=ax, label="amplitude [deg]")
        name = f"fmvss126_traces_{c}.png"
        fig.savefig(out / name, dpi=80)
        plt.close(fig)
        files.append(name)
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
    for c in result["controllers"]:
        for d, m in (("left", "o-"), ("right", "s--")):
            runs = [r for r in result["runs"] if r["controller"] == c and r["direction"] == d and r["status"] == "ok"]
            x = [r["amplitude_deg"] / result["A"][c]["A_deg"] for r in runs]
            for a, key in zip(ax, ("ratio_1000", "ratio_1750", "displacement")):
                a.plot(x, [r[key] * (100.0 if key != "displacement" else 1.0) for r in runs], m, ms=3,
                       label=f"{c} {d}")
    for a, lim, title in zip(ax, (35.0, 20.0, reg.DISPLACEMENT_MIN),
                             ("yaw rate at COS + 1.000 s [% of peak]", "yaw rate at COS + 1.750 s [% of peak]",
                              "lateral displacement at BOS + 1.07 s [m]")):
        a.axhline(lim, color="r", ls="--", lw=0.8)
        a.set_title(title)
        a.set_xlabel("amplitude / A")
        a.grid(True, alpha=0.3)
    ax[2].axvline(reg.DISPLACEMENT_FROM_A, color="k", ls=":", lw=0.8)
    ax[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "fmvss126_criteria.png", dpi=80)
    plt.close(fig)
    return files + ["fmvss126_criteria.png"]


def step_report(result: dict, figure: str) -> str:
    lines = [f"# Step steer (ISO 7401): {Path(result['car']).name}", "",
             f"`iesp-maneuver step-steer`, {result['date']}, code {result['git']}, mode {result['mode']}. "
             f"Steering robot at 80 km/h, a step of the steering-wheel angle at {STEP_RATE_DEG_S:g} deg/s to the angle "
             f"of {STEP_ACCELERATION:g} m/s^2 on the slowly increasing steer's regression line, throttle held from the "
             f"start of steer. Response time: from 50 % of the steer to 90 % of the steady yaw rate (the mean of "
             f"the last {STEP_STEADY:g} s; yaw rate 6 Hz phaseless); peak response time: from 50 % of the steer "
             f"to the yaw rate's peak ('-': no peak above the steady value); overshoot: peak / steady - 1; "
             f"gain: steady yaw rate / steady steering-wheel angle (`iesp_scenario.step_steer`).", ""]
    return "\n".join(lines + step_table(result) + ["", f"![{figure}]({figure})"]) + "\n"


def step_table(result: dict) -> list:
    """The step-steer figures per controller and direction as markdown table lines."""
    lines = ["| controller | direction | amplitude [deg] | steady yaw rate [deg/s] | response time [s] | "
             "peak response time [s] | overshoot | gain [1/s] |", "|---|---|---|---|---|---|---|---|"]
    for r in result["runs"]:
        if r["status"] != "ok":
            lines.append(f"| {r['controller']} | {r['direction']} | {r['amplitude_deg']:.1f} | run failed: "
                         f"{r['error']} |||||")
            continue
        peak = "-" if r["peak_response_time"] is None else f"{r['peak_response_time']:.3f}"
        lines.append(f"| {r['controller']} | {r['direction']} | {r['amplitude_deg']:.1f} | "
                     f"{math.degrees(r['steady_yaw_rate']):.2f} | {r['response_time']:.3f} | {peak} | "
                     f"{r['overshoot']:.1%} | {r['gain']:.3f} |")
    return lines


def step_figure(result: dict, out: Path) -> str:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(9, 5))
    for r in (r for r in result["runs"] if r["status"] == "ok"):
        ax.plot(r["trace_t"], np.degrees(r["trace_r"]), "-" if r["direction"] == "left" else "--",
                label=f"{r['controller']} {r['direction']}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("yaw rate [deg/s] (+ = the steer's direction)")
    ax.set_title("step steer at 80 km/h")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "step_steer.png", dpi=80)
    plt.close(fig)
    return "step_steer.png"


# ------------------------------------------------------------------------------ all of them

def all_maneuvers(car, controllers, out: Path, mode="inprocess", workers=2, stream=sys.stdout) -> dict:
    """FMVSS 126, the step steer (on FMVSS 126's A) and both ISO 3888 lane changes, each in its
    directory below ``out`` (``<procedure>-<car>``, with its own report), then ``out/report.md``
    with the figures of all four per controller (:func:`combined_report`)."""
    from . import lane_change
    lane_change.load_car(car)        # a car without a body outline is refused before anything runs
    stem = Path(car).stem
    fm = fmvss126(car, controllers, out / f"fmvss126-{stem}", mode, workers, stream)
    st = step_steer(car, controllers, out / f"step-steer-{stem}", mode, workers, stream=stream, sis=fm["A"])
    procedures = []
    for std in lane_change.lc.STANDARDS:
        stream.write(f"{std}: speed searches and bursts (in-process)\n")
        p = lane_change.run_procedure(std, controllers, car, workers)
        lane_change.write_report(p, out / f"lane-change-{stem}")
        procedures.append(p)
    write_text_atomic(out / "report.md", combined_report(out, fm, st, procedures))
    return {"fmvss126": fm, "step_steer": st, "lane_change": procedures}


def combined_report(out: Path, fm: dict, st: dict, procedures: list) -> str:
    """The one report of ``iesp-maneuver all``: the FMVSS 126 verdicts, the step-steer figures and
    the lane-change maximum speeds per controller, with links to each procedure's report."""
    from . import lane_change
    stem = Path(fm["car"]).stem
    fdir, sdir, ldir = f"fmvss126-{stem}", f"step-steer-{stem}", f"lane-change-{stem}"
    lines = [f"# Standard manoeuvres: {Path(fm['car']).name}", "",
             f"`iesp-maneuver all`, {fm['date']}, code {fm['git']}; FMVSS 126 and step steer mode {fm['mode']}, "
             f"the lane changes in-process. Each procedure's own report has the definitions and every run.", "",
             f"## FMVSS 126 sine with dwell ([report]({fdir}/report.md))", ""] + verdict_table(fm) + [
             "", f"![FMVSS 126 criteria]({fdir}/fmvss126_criteria.png)", "",
             f"## Step steer, ISO 7401 ([report]({sdir}/report.md))", ""] + step_table(st) + [
             "", f"![step steer]({sdir}/step_steer.png)", "",
             f"## ISO 3888 double lane changes ([report]({ldir}/lane_change.md))", ""] + \
        lane_change.speed_table(procedures)
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------ CLI

def _common(p):
    """The options every subcommand has (the lane changes' too: ``lane_change.add_commands``)."""
    p.add_argument("--controller", action="append", metavar="NAME",
                   help=f"a registered controller (repeat for several; default: {', '.join(DEFAULT_CONTROLLERS)})")
    p.add_argument("--car", default=DEFAULT_CAR, help=f"car parameter file (default: the shipped {DEFAULT_CAR})")
    p.add_argument("--out", type=Path, help="output directory (default: runs/maneuvers/<procedure>-<car>; "
                   "all: runs/maneuvers)")
    p.add_argument("--workers", type=int, default=2, help="worker processes of the embedded cluster (default 2)")
    cluster.add_arguments(p)


def _mode(p):
    p.add_argument("--mode", choices=("inprocess", "graph"), default="inprocess",
                   help="in-process (default) or every run through the node graph")


def _failed_runs(result: dict) -> int:
    return 1 if any(r["status"] != "ok" for r in result["runs"]) else 0


def _print_verdicts(result: dict, stream):
    for c, v in verdicts(result).items():
        stream.write(f"  {c}: {'PASS' if v['passed'] else 'FAIL'} (worst ratios {v['worst_1000']:.1%} / "
                     f"{v['worst_1750']:.1%}, smallest displacement {v['min_displacement']:.2f} m)\n")


def _run_fmvss126(a, out, car, stream) -> int:
    result = fmvss126(car, a.controller or DEFAULT_CONTROLLERS, out, a.mode, a.workers, stream)
    stream.write(f"report: {out / 'report.md'}\n")
    _print_verdicts(result, stream)
    return _failed_runs(result)


def _run_step(a, out, car, stream) -> int:
    result = step_steer(car, a.controller or DEFAULT_CONTROLLERS, out, a.mode, a.workers, a.amplitude_deg, stream)
    stream.write(f"report: {out / 'report.md'}\n")
    return _failed_runs(result)


def _run_all(a, out, car, stream) -> int:
    res = all_maneuvers(car, tuple(a.controller or DEFAULT_CONTROLLERS), out, a.mode, a.workers, stream)
    stream.write(f"report: {out / 'report.md'}\n")
    _print_verdicts(res["fmvss126"], stream)
    return max(_failed_runs(res["fmvss126"]), _failed_runs(res["step_steer"]))


def build_parser() -> argparse.ArgumentParser:
    from . import lane_change
    ap = argparse.ArgumentParser(prog="iesp-maneuver", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("fmvss126", help="the FMVSS 126 sine-with-dwell procedure and its scoring")
    _common(p)
    _mode(p)
    p.set_defaults(func=_run_fmvss126, out_name="fmvss126")
    p = sub.add_parser("step-steer", help="ISO 7401 step steer: yaw-rate response time and overshoot")
    _common(p)
    _mode(p)
    p.add_argument("--amplitude-deg", type=float, help="steering-wheel step [deg] (default: 4 m/s^2 on the "
                   "slowly increasing steer's line)")
    p.set_defaults(func=_run_step, out_name="step-steer")
    lane_change.add_commands(sub, _common)      # iso3888-1, iso3888-2
    p = sub.add_parser("all", help="FMVSS 126, step steer and both ISO 3888 lane changes, and one report of all")
    _common(p)
    _mode(p)
    p.set_defaults(func=_run_all, out_name=None)
    return ap


def main(argv=None, stream=sys.stdout) -> int:
    a = build_parser().parse_args(argv)
    car = str(Path(a.car).resolve()) if Path(a.car).is_file() else a.car   # else: a file of iesp_vehicle_sim/config
    out = a.out or (Path("runs/maneuvers") / (f"{a.out_name}-{Path(car).stem}" if a.out_name else ""))
    try:
        if a.workers < 1:
            raise ManeuverError(f"--workers {a.workers}: must be at least 1")
        if a.scheduler:      # every run of the procedure goes there (cluster.pool reads it)
            os.environ[cluster.SCHEDULER_ENV] = a.scheduler
        from iesp_common import controllers
        for c in a.controller or DEFAULT_CONTROLLERS:
            why = controllers.name_problem(c)
            if why:
                raise ManeuverError(f"--controller {c!r}: {why}")
        return a.func(a, out, car, stream)
    except (ManeuverError, ScenarioError, cluster.ClusterError) as e:
        print(f"iesp-maneuver: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:
        print(f"iesp-maneuver: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
