"""ISO 3888-1 / ISO 3888-2 double lane changes through the autopilot: the highest entry speed
without a cone touched, per controller, and the same lane change with a tyre burst at its entry.

    iesp-maneuver iso3888-1 [--controller NAME ...] [--car FILE] [--out DIR] [--workers N]
    iesp-maneuver iso3888-2 ...

(``add_commands(subparsers, common)`` adds the two subcommands to the manoeuvre command,
``iesp_tools.maneuver``, whose ``all`` runs them after FMVSS 126 and the step steer.)

The course (cone lanes for the car's width b = ``body.width``, the body-outline check) is
``iesp_scenario.lane_change``. Here:

* the path (:func:`path_segments`) of a driver's line (bias, overlap): the scenario file's
  segments: a straight run-up in lane 1, ``bias`` of the lane's slack ((w1 - b) / 2) right of its
  centre (towards the near side), a ``lateral_shift`` (four clothoids) to lane 3's centre over
  section 2 plus ``overlap`` m into lanes 1 and 3, a straight in lane 3, a second ``lateral_shift``
  to lane 5's centre over section 4 plus the same overlaps, then straight through section 5 and a
  run-out;
* the driver's line: a test driver finds the line over practice runs; here the lines of
  :func:`lines` (LINE_BIASES x overlaps on a LINE_OVERLAP_STEP grid below half the shortest gated
  section) are tried in order at each speed until one passes (:func:`evaluate_best`);
* the entry: the car starts on the path at the entry speed (straight-line steady state) with
  ``RUN_UP_TIME`` s (at least ``RUN_UP_MIN`` m) of run-up. ISO 3888-1: the speed held through the
  course by the pilot's speed holder; ISO 3888-2: the throttle released at the entry gate (the speed
  holder until the car reaches it, then the pedals released, gear engaged: the engine's drag and the
  rolling resistance slow the car), as the MathWorks Vehicle Dynamics Blockset's Lane Change block
  does for the two (it holds the acceleration command for ISO 3888-1 and commands zero acceleration
  for ISO 3888-2);
* a run passes when no gated lane's boundary is crossed by the body at any sample and the whole
  body has passed the exit gate;
* the highest pass speed (:func:`highest_pass`): whole km/h, from ``START_KMH`` up (or down) in
  ``STEP_KMH`` steps to a pass/fail bracket, then bisection to 1 km/h; each evaluation is the
  best-of-lines of that speed, each line one in-process run (``inprocess.run_scenario``). It
  assumes passing is monotone in the speed (one threshold); where it is not, a speed below the
  reported one may fail (every speed run is listed in the report);
* the burst: at ``BURST_MARGIN_KMH`` below the highest pass speed of ``none`` (the lowest of the
  controllers run when ``none`` is not among them), each wheel bursts as the CG crosses the entry
  gate (position trigger), deflated in ``BURST_DEFLATION`` s (a blowout, anchors.md: often under
  0.1 s) to the paper's mu_burst ``BURST_MU``; reported per wheel and controller: pass / fail (and
  where), the max trajectory error and the spin (``metrics.Summary`` over the whole run), on the
  line of the controller's best no-burst run at that speed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from iesp_common.wheels import WHEEL_NAMES
from iesp_scenario import lane_change as lc
from iesp_scenario.scenario import parse_scenario

from . import cluster
from .maneuver import DEFAULT_CAR, DEFAULT_CONTROLLERS, ManeuverError, scenario_base, write_text_atomic

#: s of run-up before the entry gate at the entry speed (at least RUN_UP_MIN m)
RUN_UP_TIME = 2.0
RUN_UP_MIN = 30.0
#: m of straight path after the exit gate
RUN_OUT = 60.0
#: the driver's lines (lines()): the path in lane 1 at these shares of the lane's slack towards its
#: near side, and the lateral shifts' overlap into the gated lanes on a grid of LINE_OVERLAP_STEP m
LINE_BIASES = (0.0, 0.25, 0.5, 0.75)
LINE_OVERLAP_STEP = 1.0
#: the speed search [km/h]: first speed, coarse step, bounds
START_KMH, STEP_KMH, MIN_KMH, MAX_KMH = 60, 10, 10, 200
#: the burst runs: km/h below the pass speed of none, deflation time [s], mu_long = mu_trasv of the burst tyre
BURST_MARGIN_KMH = 5
BURST_DEFLATION = 0.1
BURST_MU = 0.05
#: the run's end: s after the rear has passed the exit at the entry speed (the -2 car coasts slower)
END_MARGIN = 2.0
#: a figure's traces keep every n-th sample
PLOT_DECIMATION = 4


#: a body outline for a path when none is given: (front, rear, half width) [m], a 4.8 m x 1.8 m car
_DEFAULT_OUTLINE = (3.0, 1.8, 0.9)


class LaneChangeError(ManeuverError):
    """Bad input of the lane-change procedure (file, field, value)."""


def path_start(c: lc.Course, bias: float) -> float:
    """[m] y of the path in lane 1: ``bias`` of the lane's slack ((width - b) / 2) towards its near side."""
    l1 = c.lanes[0]
    near = -1.0 if c.lanes[1].centre > l1.centre else 1.0
    return l1.centre + near * bias * 0.5 * (l1.width - c.b)


def path_segments(c: lc.Course, run_up: float, line) -> list:
    """The scenario file's ``trajectory.segments`` through the course for a driver's ``line`` =
    (bias, overlap) (module docstring): from y = path_start(c, bias), each lateral shift reaching
    ``overlap`` m into the gated lanes on either side of its free section."""
    bias, overlap = line
    l1, l3, l5 = c.lanes
    s1, s2, s3, s4, s5 = c.sections
    e = overlap
    return [{"kind": "straight", "length": round(run_up + l1.x1 - e, 6)},
            {"kind": "lateral_shift", "length": round(s2 + 2.0 * e, 6), "offset": round(l3.centre - path_start(c, bias), 6)},
            {"kind": "straight", "length": round(s3 - 2.0 * e, 6)},
            {"kind": "lateral_shift", "length": round(s4 + 2.0 * e, 6), "offset": round(l5.centre - l3.centre, 6)},
            {"kind": "straight", "length": round(s5 - e + RUN_OUT, 6)}]


def lines(c: lc.Course) -> list:
    """The driver's lines (bias, overlap) through the course, in the order tried: LINE_BIASES x
    overlaps 0, LINE_OVERLAP_STEP, ... below half the shortest gated section (straights remain)."""
    cap = 0.5 * min(c.sections[::2])
    return [(float(b), float(e)) for e in np.arange(0.0, cap, LINE_OVERLAP_STEP) for b in LINE_BIASES]


def run_up_of(speed_kmh: float) -> float:
    """[m] run-up before the entry gate at ``speed_kmh``."""
    return max(RUN_UP_MIN, RUN_UP_TIME * speed_kmh / 3.6)


def scenario_data(c: lc.Course, car_file, controller: str, speed_kmh: float, line=(0.0, 0.0), burst_wheel=None,
                  outline=None) -> dict:
    """The scenario mapping of one lane change at entry speed ``speed_kmh`` along ``line`` (bias,
    overlap) (optional burst of ``burst_wheel`` at the entry gate); ``outline``: the car's (front,
    rear, half width) for the end time."""
    v = speed_kmh / 3.6
    run_up = run_up_of(speed_kmh)
    rear = (outline or _DEFAULT_OUTLINE)[1]
    t_entry = run_up / v
    if c.standard == "iso3888-2":      # the throttle released at the entry gate
        pedals = {"speed_holder": {"speed": v, "until": round(t_entry, 6), "after": "schedule"},
                  "schedule": [[0.0, 0.0, 0.0]]}
    else:                              # the speed held through the course
        pedals = {"speed_holder": {"speed": v}}
    data = scenario_base(
        f"{c.standard}_{speed_kmh:g}kmh_b{line[0]:g}_e{line[1]:g}_{(burst_wheel or 'noburst').lower()}_{controller}",
        f"{c.title} at {speed_kmh:g} km/h" + (f", {burst_wheel} burst at the entry" if burst_wheel else ""),
        car_file, controller, {"start": {"x": 0.0, "y": round(path_start(c, line[0]), 6), "yaw": 0.0},
                               "segments": path_segments(c, run_up, line)},
        v, (run_up + c.length + rear) / v + END_MARGIN, pedals)
    if burst_wheel is not None:
        data["burst"] = {"wheel": burst_wheel, "position": round(run_up, 6), "deflation_duration": BURST_DEFLATION,
                         "mu_long_burst": BURST_MU, "mu_trasv_burst": BURST_MU}
    return data


@dataclass
class Run:
    """One lane change run and its verdict (course-frame traces, decimated, for the figures)."""
    speed_kmh: float
    controller: str
    burst_wheel: str | None
    line: tuple                     # (bias, overlap) of the path (lines())
    passed: bool
    touch: lc.Touch | None          # the first boundary crossed (None: none)
    reached_exit: bool
    max_trajectory_error: float     # m, whole run
    spin: bool
    max_abs_beta_deg: float
    x: np.ndarray = field(repr=False, default=None)
    y: np.ndarray = field(repr=False, default=None)
    yaw: np.ndarray = field(repr=False, default=None)
    touch_pose: tuple | None = None  # (x, y, yaw) at the first touch
    clearance: float = math.nan     # m, the body's least distance to a cone boundary (< 0: crossed)
    lines_tried: int = 1            # runs made for this speed (evaluate_best)
    line_passes: bool | None = None  # a burst run: whether its line passes without the burst

    def verdict(self) -> str:
        if self.passed:
            return "pass"
        if self.touch is not None:
            return f"touch (lane {self.touch.section}, {self.touch.side}, {self.touch.depth:.2f} m)"
        return "did not reach the exit"


def load_car(car):
    """(path, VehicleParams, body outline) of a car file (name in iesp_vehicle_sim/config or a
    path); LaneChangeError naming the file and field when it is invalid or has no body outline."""
    from iesp_common.config import config_file
    from iesp_vehicle_sim.params import ParameterError, load_vehicle_params
    p = Path(car)
    path = p if p.is_file() else config_file("iesp_vehicle_sim", str(car))
    if not Path(path).is_file():
        raise LaneChangeError(f"{car}: no such car file (nor in iesp_vehicle_sim/config)")
    try:
        params = load_vehicle_params(path)
        return Path(path).resolve(), params, params.body_outline()
    except (ParameterError, ValueError) as e:
        raise LaneChangeError(str(e)) from None


def evaluate(c: lc.Course, car_file, outline, controller: str, speed_kmh: float, line=(0.0, 0.0),
             burst_wheel=None) -> Run:
    """One in-process run of the lane change along ``line`` and its verdict."""
    from .inprocess import run_scenario
    data = scenario_data(c, car_file, controller, speed_kmh, line, burst_wheel, outline)
    sc = parse_scenario(data, source=f"<{data['name']}>")
    res = run_scenario(sc, record=True)
    h = res.history
    x = h["x"] - run_up_of(speed_kmh)
    touches = lc.cone_touches(c, x, h["y"], h["yaw"], outline)
    touch = touches[0] if touches else None
    reached = lc.reached_exit(c, x, outline)
    s = res.summary
    d = PLOT_DECIMATION
    return Run(speed_kmh, controller, burst_wheel, line=tuple(line), passed=not touches and reached, touch=touch,
               reached_exit=reached,
               max_trajectory_error=s.max_trajectory_error, spin=bool(s.spin), max_abs_beta_deg=s.max_abs_beta_deg,
               x=x[::d], y=h["y"][::d], yaw=h["yaw"][::d],
               touch_pose=None if touch is None else (x[touch.index], h["y"][touch.index], h["yaw"][touch.index]),
               clearance=lc.clearance(c, x, h["y"], h["yaw"], outline))


def evaluate_best(c: lc.Course, car_file, outline, controller: str, speed_kmh: float) -> Run:
    """The driver's best line at ``speed_kmh``: the lines of :func:`lines` tried in order until one
    passes (that run), else the failing run that crossed a boundary the least (a run that did not
    reach the exit counts as the worst). ``Run.lines_tried`` counts the runs."""
    best = None
    for n, line in enumerate(lines(c), start=1):
        r = evaluate(c, car_file, outline, controller, speed_kmh, line)
        r.lines_tried = n
        if r.passed:
            return r
        if best is None or _badness(r) < _badness(best):
            best = r
    best.lines_tried = n
    return best


def _badness(r: Run) -> float:
    return r.touch.depth if r.touch is not None else math.inf


def highest_pass(passes, start=START_KMH, step=STEP_KMH, lo=MIN_KMH, hi=MAX_KMH):
    """(highest passing speed or None, {speed: result}) for ``passes(speed_kmh) -> truthy``,
    assumed monotone (passes below a threshold, fails above), in whole km/h within [lo, hi]: from
    ``start`` up (after a pass) or down (after a fail) in ``step``s to a pass / fail bracket, then
    bisection to 1 km/h; each speed evaluated once. None: it fails at ``lo``; ``hi``: it passes there."""
    if not (isinstance(step, int) and step >= 1 and lo <= start <= hi):
        raise ValueError(f"need an integer step >= 1 and lo <= start <= hi, got step {step!r}, {lo}, {start}, {hi}")
    seen = {}

    def ok(v):
        if v not in seen:
            seen[v] = passes(v)
        return bool(seen[v])

    if ok(start):
        good = start
        while True:
            v = min(good + step, hi)
            if v == good:
                return good, seen
            if not ok(v):
                bad = v
                break
            good = v
    else:
        bad = start
        while True:
            v = max(bad - step, lo)
            if v == bad:
                return None, seen
            if ok(v):
                good = v
                break
            bad = v
    while bad - good > 1:
        mid = (good + bad) // 2
        if ok(mid):
            good = mid
        else:
            bad = mid
    return good, seen


def _search_task(task: dict) -> dict:
    """A worker's job: the highest pass speed of one controller (runs kept: the highest pass and
    the lowest fail above it, for the figure)."""
    c = lc.course(task["standard"], task["b"])
    runs = {}

    def passes(v):
        runs[v] = evaluate_best(c, task["car_file"], task["outline"], task["controller"], v)
        return runs[v].passed

    best, seen = highest_pass(passes)
    fails_above = [v for v, p in seen.items() if not p and (best is None or v > best)]
    keep = {v: runs[v] for v in ([best] if best is not None else []) + ([min(fails_above)] if fails_above else [])}
    return {"controller": task["controller"], "best": best, "evaluations": sorted(seen.items()), "runs": keep,
            "n_runs": sum(r.lines_tried for r in runs.values())}


def _burst_task(task: dict) -> list:
    """A worker's job: one controller's burst runs at the burst speed, each wheel, along the line
    of its best no-burst run at that speed (the line the driver knows)."""
    c = lc.course(task["standard"], task["b"])
    ref = evaluate_best(c, task["car_file"], task["outline"], task["controller"], task["speed"])
    runs = [evaluate(c, task["car_file"], task["outline"], task["controller"], task["speed"], ref.line, w)
            for w in WHEEL_NAMES]
    for r in runs:
        r.line_passes = ref.passed
    return runs


@dataclass
class Procedure:
    """The results of one standard's procedure."""
    course: lc.Course
    car: str
    searches: list          # _search_task results, in controller order
    burst_speed: float | None
    burst_runs: list        # Run, controllers x wheels
    outline: tuple          # the car's body outline (front, rear, half width) [m], for the figure


def run_procedure(standard: str, controllers=DEFAULT_CONTROLLERS, car=DEFAULT_CAR, workers: int = 1) -> Procedure:
    """The speed searches of every controller, then the burst runs at the burst speed (the
    controllers' names are checked by the command, ``maneuver.main``, and by the scenario files)."""
    car_file, params, outline = load_car(car)
    c = lc.course(standard, params.body_width)
    base = {"standard": standard, "b": params.body_width, "car_file": str(car_file), "outline": outline}
    tasks = [dict(base, controller=n) for n in controllers]
    with cluster.pool(workers, names=controllers) as pool:
        searches = list(pool.map(_search_task, tasks))
        by_name = {s["controller"]: s["best"] for s in searches}
        ref = by_name.get("none") if "none" in by_name else min((v for v in by_name.values() if v is not None),
                                                                default=None)
        burst_speed = None if ref is None else max(MIN_KMH, ref - BURST_MARGIN_KMH)
        bursts = [] if burst_speed is None else [r for rs in pool.map(
            _burst_task, [dict(base, controller=n, speed=burst_speed) for n in controllers]) for r in rs]
    return Procedure(c, str(car_file), searches, burst_speed, bursts, outline)


# ---------------------------------------------------------------------------------- report

def _speed(v):
    return "< %d (fails at %d)" % (MIN_KMH, MIN_KMH) if v is None else ("%d" % v if v < MAX_KMH else ">= %d" % v)


def _line(r: Run) -> str:
    return f"bias {r.line[0]:g}, overlap {r.line[1]:g} m"


def report_section(p: Procedure, figure: str) -> str:
    """The markdown section of one standard: the course, the speed table, the burst table."""
    c = p.course
    w = [ln.width for ln in c.lanes]
    md = [f"## {c.title}", "",
          f"Car `{Path(p.car).name}`, b = {c.b:.3f} m. Sections {' / '.join(f'{s:g}' for s in c.sections)} m; "
          f"lanes 1, 3, 5: {w[0]:.3f} / {w[1]:.3f} / {w[2]:.3f} m wide, centred at y = "
          f"{c.lanes[0].centre:.3f} / {c.lanes[1].centre:.3f} / {c.lanes[2].centre:.3f} m (a change to the left). "
          + ("Speed held through the course." if c.standard == "iso3888-1" else
             "Throttle released at the entry gate."), "",
          "| controller | highest entry speed without a cone touched (km/h) | its line | first failing speed above: "
          "its least-bad line's verdict | speeds (+ pass, - fail) | runs |",
          "|---|---|---|---|---|---|"]
    for s in p.searches:
        runs = s["runs"]
        good = runs.get(s["best"])
        fails = [r for r in runs.values() if not r.passed]
        fail = f"{fails[0].speed_kmh:g}: {fails[0].verdict()} ({_line(fails[0])})" if fails else "-"
        speeds = ", ".join(f"{v:g}{'+' if ok else '-'}" for v, ok in s["evaluations"])
        line = f"{_line(good)}; least clearance {100.0 * good.clearance:.1f} cm" if good else "-"
        md.append(f"| {s['controller']} | {_speed(s['best'])} | {line} | {fail} | {speeds} | "
                  f"{s['n_runs']} |")
    md += ["", f"Each speed: the driver's lines ({len(lines(c))}: bias x overlap, `lines()`) tried in order until "
           "one passes; each try one in-process run.", ""]
    if p.burst_speed is not None:
        md += [f"Tyre burst at the entry gate at {p.burst_speed:g} km/h ({BURST_MARGIN_KMH} km/h below the "
               f"highest pass speed of `none`), deflated in {BURST_DEFLATION:g} s to mu {BURST_MU:g}, on the line of "
               "the controller's best no-burst run at that speed:", "",
               "| controller | wheel | line (passes without the burst?) | verdict | max trajectory error (m) | "
               "max abs beta (deg) | spin |",
               "|---|---|---|---|---|---|---|"]
        for r in p.burst_runs:
            md.append(f"| {r.controller} | {r.burst_wheel} | {_line(r)} ({'yes' if r.line_passes else 'no'}) | "
                      f"{r.verdict()} | "
                      f"{r.max_trajectory_error:.2f} | {r.max_abs_beta_deg:.1f} | {'yes' if r.spin else 'no'} |")
        md.append("")
    md += [f"![{c.title}: paths through the cones]({figure})", ""]
    return "\n".join(md)


def _draw_course(ax, c: lc.Course):
    for ln in c.lanes:
        for y in (ln.y_right, ln.y_left):
            ax.plot([ln.x0, ln.x1], [y, y], color="orange", lw=1.5)
    pts = c.cones()
    ax.plot(pts[:, 0], pts[:, 1], "^", color="orange", ms=5)


def _draw_body(ax, pose, outline, color):
    cx, cy = lc.body_corners(*pose, *outline)
    ax.fill(cx[0], cy[0], facecolor="none", edgecolor=color, lw=1.2)


def plot_procedure(p: Procedure, path, outline):
    """The paths through the cones: per controller, the highest pass and the first fail above it
    (the body drawn where it first touched), and the burst runs."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    c = p.course
    n = len(p.searches)
    fig, axes = plt.subplots(n, 2, figsize=(13, 2.6 * n + 0.6), squeeze=False, sharex=True, sharey=True)
    colours = dict(zip(WHEEL_NAMES, ("tab:blue", "tab:green", "tab:purple", "tab:brown")))
    for i, s in enumerate(p.searches):
        ax = axes[i][0]
        _draw_course(ax, c)
        for v, r in sorted(s["runs"].items()):
            col = "tab:green" if r.passed else "tab:red"
            ax.plot(r.x, r.y, color=col, lw=1.2, label=f"{v:g} km/h: {'pass' if r.passed else 'fail'}")
            if r.touch_pose is not None:
                _draw_body(ax, r.touch_pose, outline, col)
        ax.set_title(f"{s['controller']}: highest pass {_speed(s['best'])} km/h", fontsize=9)
        ax.legend(fontsize=7, loc="lower right")
        ax = axes[i][1]
        _draw_course(ax, c)
        for r in (r for r in p.burst_runs if r.controller == s["controller"]):
            ax.plot(r.x, r.y, color=colours[r.burst_wheel], lw=1.0,
                    label=f"{r.burst_wheel}: {'pass' if r.passed else 'fail'}")
            if r.touch_pose is not None:
                _draw_body(ax, r.touch_pose, outline, colours[r.burst_wheel])
        ax.set_title(f"{s['controller']}: burst at the entry, {p.burst_speed} km/h", fontsize=9)
        ax.legend(fontsize=7, loc="lower right")
    for ax in axes.flat:
        ax.set_xlim(-15.0, c.length + 15.0)
        ax.set_ylim(-3.0, 6.5)
        ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("x from the entry gate (m)")
    for row in axes:
        row[0].set_ylabel("y (m)")
    fig.suptitle(f"{c.title}, b = {c.b:.3f} m (GC paths; body outline at the first cone touched)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def write_report(p: Procedure, out: Path) -> Path:
    """``out/<standard>.md`` and its figure ``out/<standard>_paths.png``, then ``out/lane_change.md``
    (a title and the sections of both standards present in ``out``). Written to temporary files
    first and renamed: nothing half-written."""
    out.mkdir(parents=True, exist_ok=True)
    std = p.course.standard
    fig = out / f"{std}_paths.png"
    tmp_fig = out / f".{std}_paths.tmp.png"
    plot_procedure(p, tmp_fig, p.outline)
    section = report_section(p, fig.name)
    write_text_atomic(out / f"{std}.md", section)
    tmp_fig.replace(fig)
    parts = ["# ISO 3888 double lane changes", "",
             "Written by `iesp-maneuver iso3888-1` / `iso3888-2` (or `all`); "
             "see `src/iesp_tools/README.md`, \"Lane changes\", for the path, the entry and the pass criterion.", ""]
    for s in lc.STANDARDS:
        f = out / f"{s}.md"
        if f.is_file():
            parts.append(f.read_text())
    report = out / "lane_change.md"
    write_text_atomic(report, "\n".join(parts))
    return report


def speed_table(procedures: list) -> list:
    """Markdown table lines: per controller, the highest pass speed of each procedure and its burst
    runs passed (of the four wheels), for the combined report of ``iesp-maneuver all``."""
    names = [s["controller"] for s in procedures[0].searches] if procedures else []
    head = ["controller"]
    for p in procedures:
        head += [f"{p.course.title}: highest pass [km/h]",
                 f"burst at the entry at {p.burst_speed:g} km/h: passed" if p.burst_speed is not None else
                 "burst at the entry: not run (no pass speed)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for n in names:
        row = [n]
        for p in procedures:
            best = next(s["best"] for s in p.searches if s["controller"] == n)
            bursts = [r for r in p.burst_runs if r.controller == n]
            spins = sum(r.spin for r in bursts)
            row += [_speed(best), f"{sum(r.passed for r in bursts)} / {len(bursts)}" + (f", {spins} spin"
                                                                                         if spins else "")
                    if bursts else "-"]
        lines.append("| " + " | ".join(row) + " |")
    return lines


# ---------------------------------------------------------------------------------- CLI

def _command(standard):
    def run(a, out, car, stream) -> int:
        p = run_procedure(standard, tuple(a.controller or DEFAULT_CONTROLLERS), car, a.workers)
        report = write_report(p, Path(out))
        for s in p.searches:
            stream.write(f"{standard} {s['controller']}: highest pass {_speed(s['best'])} km/h "
                         f"({len(s['evaluations'])} speeds, {s['n_runs']} runs)\n")
        stream.write(f"report: {report}\n")
        return 0
    return run


def add_commands(subparsers, common):
    """Add ``iso3888-1`` and ``iso3888-2`` to the manoeuvre command's argparse ``subparsers``,
    ``common(parser)`` adding the options every subcommand has (``maneuver._common``); both write to
    one directory (default ``runs/maneuvers/lane-change-<car>``), whose ``lane_change.md`` has both."""
    for std in lc.STANDARDS:
        sp = subparsers.add_parser(std, help=f"{lc.TITLES[std]}: highest entry speed without a cone touched, "
                                   "per controller, and a tyre burst at the entry (in-process)",
                                   description=__doc__.split("\n\n")[0])
        common(sp)
        sp.set_defaults(func=_command(std), out_name="lane-change")
