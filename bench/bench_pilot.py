"""Per-call cost of the driver and the scoring on the headline scenario; prints, asserts nothing.

python bench/bench_pilot.py

The headline scenario (scenarios/paper_bend100_rr_burst_iesp.yaml) is run once in-process; its
ground-truth samples are then replayed, in the closed loop's order, into

* ``RunMetrics.update`` and ``Autopilot.step`` (interleaved as in ``inprocess.run_scenario``, so the
  pilot's delayed projections find the metrics' ones in the shared memo), each call timed alone;
* the steering fuzzy system's ``evaluate`` on the pilot's own inputs, called alone from Python
  (``Autopilot.step`` now runs it inside its one compiled call, so the pilot's own part is the
  difference, no longer timed apart);
* ``Trajectory.project`` on the samples (a fresh path: no memo hit, the local Newton search);
* the in-process loop's own statements per period (the _View, the EcuSensors, the history row,
  the plant Inputs).

The pilot's commands are checked equal to the closed loop's (the replay is the same sequence of
views). "before" = the pure-Python figures measured by this script on the same machine before
the cores were compiled (quoted below); "after" = this run.
"""
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
for pkg in ("iesp_common", "iesp_vehicle_sim", "iesp_autopilot", "iesp_scenario", "iesp_controller", "iesp_abs",
            "iesp_tools"):
    sys.path.insert(0, str(ROOT / "src" / pkg))

from iesp_scenario.scenario import load_scenario  # noqa: E402
from iesp_tools import inprocess  # noqa: E402

SCENARIO = ROOT / "scenarios" / "paper_bend100_rr_burst_iesp.yaml"
# us per call, pure Python (commit 0f5224a), this script (the loop's statements as they were then:
# a new _View per period, keyword construction) on the same machine just before the compiled run
# quoted in the report (2 shared cores, load about 2; best of two runs). The fuzzy evaluator is
# another engineer's core (still pure Python when these were taken).
BEFORE = {"Autopilot.step": 53.5, "  fis.evaluate alone": 30.0,
          "RunMetrics.update": 15.9, "Trajectory.project": 8.0, "loop overhead": 2.8}


class RecordedFis:
    """Stands for the steering fuzzy system: answers the recorded (output, flags) in order (to time
    the pilot's own part without the evaluator)."""

    def __init__(self, answers):
        self._next = iter(answers).__next__

    def evaluate(self, *x):
        return self._next()


def replay(sc, h, T, answers=None):
    """Per-call seconds of metrics.update and pilot.step (arrays), the fuzzy system's inputs and
    answers, the pilot's commands: one pass interleaved as in the closed loop (the fuzzy system
    replaced by ``answers``, a list of its recorded answers, if given)."""
    pilot, _, _ = inprocess.make_ecus(sc)
    metrics = sc.run_metrics(pilot.trajectory.twin())
    fis = pilot.fis
    if answers is not None:
        pilot.fis = RecordedFis(answers)
    pc = time.perf_counter
    View = inprocess._View
    rows = list(zip(*(h[f].tolist() for f in ("t", "x", "y", "yaw", "yaw_rate", "speed", "beta"))))
    t_m, t_p, fuzzy_inputs, steering = [], [], [], []
    for t, x, y, yaw, r, v, beta in rows:
        view = View(t, x, y, yaw, r, v)
        a = pc()
        metrics.update(t, x, y, yaw, r, v, beta)
        b = pc()
        d = pilot.step(view, T)
        c = pc()
        t_m.append(b - a)
        t_p.append(c - b)
        dg = pilot.diagnostics
        fuzzy_inputs.append((dg.preview_error, dg.yaw_rate_error))
        steering.append(d.road_wheel_angle)
    answers = [fis.evaluate(*x) for x in fuzzy_inputs] if answers is None else answers
    return np.array(t_m), np.array(t_p), fuzzy_inputs, answers, steering


def per_call(fn, items):
    """Seconds per call of fn(*item) for each item (perf_counter around each call)."""
    pc = time.perf_counter
    out = np.empty(len(items))
    for i, args in enumerate(items):
        a = pc()
        fn(*args)
        out[i] = pc() - a
    return out


def timer_cost(n=20000):
    """Seconds that two perf_counter calls around nothing read (taken off every per-call figure)."""
    return float(np.median(per_call(lambda: None, [()] * n)))


def robust_mean(samples, chunk=10):
    """Mean per call of repeated per-call timings (repeats, n) on a shared, noisy machine: the
    calls are cut into chunks of consecutive calls, each chunk's best repeat is kept (a chunk
    rarely loses the CPU in all repeats), so the run's mix of cheap and dear calls is kept."""
    a = np.asarray(samples)
    n = a.shape[1] // chunk * chunk
    return float(a[:, :n].reshape(a.shape[0], -1, chunk).sum(axis=2).min(axis=0).sum() / n)


def time_loop_overhead(sc, h):
    """The loop's statements around the cores' calls (as in run_scenario; before: a new _View per
    period and keyword construction of the sensors and plant inputs; now one refilled view and
    positional construction), with recorded values."""
    from iesp_common.signals import DriverInput, Sensors
    from iesp_vehicle_sim.model import Inputs, Vehicle
    veh = Vehicle(sc.vehicle_params(), road_mu=sc.road_mu, road=sc.road_condition, dt=sc.integration_step)
    s_raw, gt = veh.sensors(), veh.motion()
    _, esp, abs_ = inprocess.make_ecus(sc)
    driver = DriverInput()
    cmd, diag = esp.step(Sensors(), driver, sc.control_period)
    act = abs_.step(Sensors(), driver, cmd, sc.control_period)
    m = sc.run_metrics().update(0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0)
    T = sc.control_period
    view = inprocess._View()
    sensors_of = inprocess._positional(inprocess.EcuSensors, "yaw_rate", "ax", "ay", "wheel_speeds", "road_wheel_angle")
    inputs_of = inprocess._positional(Inputs, "road_wheel_angle", "throttle", "clutch", "brake_torque")
    rows = []

    def period(k):
        t = k * T
        sensors_of(s_raw.yaw_rate, s_raw.ax, s_raw.ay, tuple(s_raw.wheel_speeds), s_raw.road_wheel_angle)
        view.t, view.x, view.y, view.yaw, view.yaw_rate, view.speed = t, gt.x, gt.y, gt.yaw, gt.yaw_rate, gt.speed
        rows.append((t, gt.x, gt.y, gt.yaw, m.beta, gt.yaw_rate, gt.speed, m.s, m.trajectory_error,
                     m.medium_error, m.yaw_rate_error, driver.road_wheel_angle, act.throttle,
                     driver.brake_pedal, tuple(act.brake_torque), cmd.engine_torque_cut, cmd.delta_m_yaw,
                     diag.beta_est, tuple(veh.inflation)))
        sc.finished(k, gt.speed)
        inputs_of(driver.road_wheel_angle, act.throttle, driver.clutch, tuple(act.brake_torque))

    return per_call(period, [(k,) for k in range(len(h["t"]))])


def main(repeats=7):
    sc = load_scenario(SCENARIO)
    T = sc.control_period
    inprocess.run_scenario(sc, record=False)   # warm-up: numba's start-up and cache loads are not the loop's
    run = inprocess.run_scenario(sc)
    h = run.history
    timings = {name: [] for name in BEFORE}
    for _ in range(repeats):
        t_m, t_p, fin, answers, steering = replay(load_scenario(SCENARIO), h, T)
        t_f = per_call(inprocess.make_ecus(sc)[0].fis.evaluate, fin)
        traj = load_scenario(SCENARIO).trajectory()           # a fresh path: no memo
        timings["Autopilot.step"].append(t_p)
        timings["  fis.evaluate alone"].append(t_f)
        timings["RunMetrics.update"].append(t_m)
        timings["Trajectory.project"].append(per_call(traj.project, list(zip(h["x"].tolist(), h["y"].tolist()))))
        timings["loop overhead"].append(time_loop_overhead(sc, h))
    zero = timer_cost()
    after = {name: (robust_mean(v) - zero) * 1e6 for name, v in timings.items() if v}
    same = list(steering) == list(h["steering"])
    print(f"{SCENARIO.name}: {len(h['t'])} samples replayed x {repeats}; the pilot's commands "
          f"{'equal' if same else 'DIFFER from'} the closed loop's; timer cost {zero * 1e6:.2f} us taken off")
    print(f"  {'us per call':28s} {'before':>8s} {'after':>8s}  {'x':>6s}")
    for name, b in BEFORE.items():
        if name not in after:
            continue
        v = after[name]
        print(f"  {name:28s} {b:8.2f} {v:8.2f}  {b / v:6.1f}")
    own = after["Autopilot.step"] + after["RunMetrics.update"] + after["loop overhead"]
    print(f"  driver (its fuzzy system included) + scoring + loop: {own:.2f} us per {T * 1e3:g} ms period "
          f"(the 100 x real-time budget is {T * 1e6 / 100:.0f} us for everything)")
    print(f"  whole closed loop (second run in this process, wall): {run.wall_time / run.periods * 1e6:.1f} us per period, "
          f"{run.real_time_factor:.1f} x real time")


if __name__ == "__main__":
    main()
