"""In-process mode: the node graph's cores stepped in one Python process, in lockstep order.

At sample k (t_k = k T, T = control period):

1. the plant publishes sensors(t_k) (through the same seeded ``SensorModel`` as the plant node,
   which applies the scenario's sensor faults)
   and ground truth(t_k) (here only its planar motion, ``Vehicle.motion``, and the inflation);
2. the autopilot answers ``DriverInput`` from the ground-truth view (t, x, y, yaw, yaw_rate, speed);
3. the controller answers ``(EspCommand, EspDiagnostics)`` from (sensors, driver input);
4. the ABS answers ``Actuators`` from (sensors, driver input, ESP command);
5. the plant integrates [t_k, t_k + T] holding Inputs(road_wheel_angle = driver.road_wheel_angle,
   throttle = actuators.throttle, clutch = driver.clutch, brake_torque = actuators.brake_torque).

The scenario's events (burst, friction patch, side wind, sensor faults) are added to the plant before sample 0
(as the plant node does with the latched /scenario/events before its lockstep start), so each
starts exactly at its trigger. The metrics are fed the
ground truth of every sample 0..N (N = duration / T). Each per-period call is a plain function of
the previous messages' values, so the ROS nodes (messages mapped 1:1 onto these dataclasses,
float64 fields) give bit-identical results.

Diagnostic mode (``truth=True``, ``--truth``; in-process only): at step 3 the controller is also
given the ground truth's slip angle, longitudinal speed and burst wheel (``signals.Truth``), which
replace its estimates: how much of a failure is estimation and how much control.

CLI: ``python -m iesp_tools.inprocess scenarios/x.yaml [--controller none] [--plot out.png] [--truth]``.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass

import numpy as np

from iesp_common import flags as flags_
from iesp_common.signals import Sensors as EcuSensors, Truth

from iesp_scenario.metrics import Summary
from iesp_vehicle_sim.model import Inputs, Vehicle
from iesp_scenario.scenario import STEERING_ROBOT, Scenario, ScenarioError, external_node, load_scenario
from iesp_vehicle_sim.sensors import SensorModel, SensorNoise

HISTORY_FIELDS = ("t", "x", "y", "yaw", "beta", "yaw_rate", "speed", "s", "trajectory_error", "medium_error",
                  "yaw_rate_error", "steering", "throttle", "brake_pedal", "brake_torque", "torque_cut",
                  "delta_m_yaw", "beta_est", "inflation", "ay", "az", "roll")


@dataclass
class Result:
    scenario: Scenario
    summary: Summary
    history: dict                 # name -> numpy array (brake_torque, inflation: shape (n, 4))
    wall_time: float              # s
    periods: int
    flags: list = None            # the run's flags (iesp_common.flags.FlagCollector.records), [] when none

    @property
    def real_time_factor(self):
        return self.summary.duration / self.wall_time if self.wall_time > 0 else math.inf


def make_ecus(scenario, controller=None, pilot_cfg=None, controller_cfg=None, abs_cfg=None):
    """(driver, controller, abs) cores for a scenario (controller name and config overrides optional:
    None = the packages' default YAML files); the driver is the scenario's: the autopilot or the
    steering robot (``driver.kind``; ``pilot_cfg``: autopilot.yaml for either)."""
    from iesp_abs.abs import Abs
    from iesp_autopilot.pilot import Autopilot
    from iesp_common import controllers

    kind = controller or scenario.controller
    if external_node(kind):
        raise ScenarioError(f"{scenario.source}: field 'controller' = {kind!r}: an external node cannot run "
                            f"in-process (use the node graph); in-process runs a registered controller: "
                            f"{', '.join(controllers.names())}")
    try:
        esp = controllers.make_controller(kind, controllers.calibration(kind) if controller_cfg is None else controller_cfg)
    except controllers.ControllerError as e:
        raise ScenarioError(f"{scenario.source}: field 'controller' = {kind!r}: {e}") from None
    if scenario.driver == STEERING_ROBOT:
        from iesp_autopilot.steering_robot import SteeringRobot
        pilot = SteeringRobot(scenario.steering_profile, scenario.steering_ratio, scenario.pedals, cfg=pilot_cfg)
    else:
        pilot = Autopilot(scenario.trajectory(), cfg=pilot_cfg, pedals=scenario.pedals)
    return pilot, esp, Abs(abs_cfg)


def run_scenario(scenario: Scenario, controller=None, record=True, pilot_cfg=None, controller_cfg=None,
                 abs_cfg=None, truth=False, flags=None) -> Result:
    """Run ``scenario`` in-process; ``controller`` overrides the scenario's controller field, the
    ``*_cfg`` dicts the default calibration files (for tuning and tests). ``truth``: the
    estimation-vs-control diagnostic mode: the controller gets the true slip angle, longitudinal
    speed and burst wheel (from the burst's start) of every period instead of its estimates
    (``iesp_common.signals.Truth``); a ScenarioError for a controller that does not take them.
    ``flags``: the ``iesp_common.flags.FlagCollector`` to feed (default: a new one), fed the
    controller's and the ABS's flags of every period as the scenario node is (no DDS here: no
    message is ever dropped, no command missing); ``Result.flags`` lists them."""
    wall0 = time.perf_counter()
    params = scenario.vehicle_params()
    T = scenario.control_period
    veh = Vehicle(params, road_mu=scenario.road_mu, road=scenario.road_condition, dt=scenario.integration_step,
                  tyre_model=scenario.tyre_model)
    tspec = scenario.trajectory_spec
    veh.reset(x=tspec["x0"], y=tspec["y0"], psi=tspec["psi0"], speed=scenario.initial_speed)
    for spec in scenario.events:
        veh.add_event(spec)
    sensor_model = SensorModel(SensorNoise(), seed=scenario.seed)
    pilot, esp, abs_ = make_ecus(scenario, controller, pilot_cfg, controller_cfg, abs_cfg)
    if truth:
        check_truth(esp, controller or scenario.controller, scenario.source)
    # shares the pilot's memo of projections (the steering robot has no path: the metrics' own)
    metrics = scenario.run_metrics(pilot.trajectory.twin() if hasattr(pilot, "trajectory") else None, params)
    view = _View()   # the driver's view, refilled every period (the pilot keeps values, not the object)
    # positional construction (half the cost of keywords), its field order checked once
    sensors_of = _positional(EcuSensors, "yaw_rate", "ax", "ay", "wheel_speeds", "road_wheel_angle")
    inputs_of = _positional(Inputs, "road_wheel_angle", "throttle", "clutch", "brake_torque")
    rows = []
    collector = flags_.FlagCollector() if flags is None else flags
    k = 0
    while True:
        t = k * T
        s_raw = sensor_model.measure(veh.sensors(), veh)
        gt = veh.motion()
        sensors = sensors_of(s_raw.yaw_rate, s_raw.ax, s_raw.ay, tuple(s_raw.wheel_speeds), s_raw.road_wheel_angle)
        m = metrics.update(t, gt.x, gt.y, gt.yaw, gt.yaw_rate, gt.speed, gt.beta)
        view.t, view.x, view.y, view.yaw, view.yaw_rate, view.speed = t, gt.x, gt.y, gt.yaw, gt.yaw_rate, gt.speed
        driver = pilot.step(view, T)
        if truth:
            cmd, diag = esp.step(sensors, driver, T, truth=Truth(gt.beta, gt.speed * math.cos(gt.beta), veh.burst_wheel))
        else:
            cmd, diag = esp.step(sensors, driver, T)
        act = abs_.step(sensors, driver, cmd, T)
        if diag.flags:
            collector.ecu_flags("controller", t, diag.flags)
        if act.flags:
            collector.ecu_flags("abs", t, act.flags)
        if record:
            rows.append((t, gt.x, gt.y, gt.yaw, m.beta, gt.yaw_rate, gt.speed, m.s, m.trajectory_error,
                         m.medium_error, m.yaw_rate_error, driver.road_wheel_angle, act.throttle,
                         driver.brake_pedal, tuple(act.brake_torque), cmd.engine_torque_cut, cmd.delta_m_yaw,
                         diag.beta_est, tuple(veh.inflation), sensors.ay, s_raw.az, veh.phi))
        if scenario.finished(k, gt.speed):
            break
        veh.step(inputs_of(driver.road_wheel_angle, act.throttle, driver.clutch, tuple(act.brake_torque)), T)
        k += 1
    history = {}
    if record:
        cols = list(zip(*rows))
        history = {name: np.array(col, dtype=float) for name, col in zip(HISTORY_FIELDS, cols)}
    return Result(scenario=scenario, summary=metrics.summary(), history=history,
                  wall_time=time.perf_counter() - wall0, periods=k, flags=collector.records())


def check_truth(esp, name, source="<scenario>"):
    """A ScenarioError unless the controller ``esp`` (registered as ``name``) takes the true states
    (``iesp_common.controllers.supports_truth``)."""
    from iesp_common import controllers
    if not controllers.supports_truth(esp):
        raise ScenarioError(f"{source}: field 'controller' = {name!r}: {type(esp).__name__} does not take the true "
                            f"states (no 'supports_truth = True' and step(..., truth=)): it cannot run in truth mode")


def _positional(cls, *names):
    """``cls`` (a dataclass or a named tuple) once its leading fields are checked to be ``names``."""
    import dataclasses   # here, not at the top: the module's first lines are another change's
    have = getattr(cls, "_fields", None) or tuple(f.name for f in dataclasses.fields(cls))
    if tuple(have[:len(names)]) != names:
        raise TypeError(f"{cls.__name__} fields {have} do not start with {names}: update run_scenario")
    return cls


class _View:
    """What the driver sees (the fields of ``iesp_autopilot.pilot.View``), reused period after period."""
    __slots__ = ("t", "x", "y", "yaw", "yaw_rate", "speed")

    def __init__(self, t=0.0, x=0.0, y=0.0, yaw=0.0, yaw_rate=0.0, speed=0.0):
        self.t, self.x, self.y, self.yaw, self.yaw_rate, self.speed = t, x, y, yaw, yaw_rate, speed


def plot(result: Result, path):
    """beta, yaw rate, trajectory error vs time (the events' starts marked) into ``path`` (PNG)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .bag import mark_times

    h, sc = result.history, result.scenario
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    ax[0].plot(h["t"], np.degrees(h["beta"]))
    ax[0].set_ylabel("beta (deg)")
    ax[1].plot(h["t"], np.degrees(h["yaw_rate"]), label="yaw rate")
    ax[1].plot(h["t"], np.degrees(h["yaw_rate"] - h["yaw_rate_error"]), "--", label="path V kappa")
    ax[1].set_ylabel("yaw rate (deg/s)")
    ax[1].legend(loc="best")
    ax[2].plot(h["t"], h["trajectory_error"], label="instantaneous (+ left)")
    ax[2].plot(h["t"], h["medium_error"], label="medium (running mean |e|)")
    ax[2].set_ylabel("trajectory error (m)")
    ax[2].legend(loc="best")
    ax[3].plot(h["t"], h["delta_m_yaw"] / 1000.0, label="DeltaMyaw (kN m)")
    ax[3].plot(h["t"], np.degrees(h["steering"]), label="road-wheel angle (deg)")
    ax[3].plot(h["t"], h["speed"] * 3.6 / 10.0, label="speed (10 km/h)")
    ax[3].legend(loc="best")
    ax[3].set_xlabel("t (s)")
    mark_times(ax, [(t0, e.label()) for e in sc.events if (t0 := e.start_time(h["t"], h["x"], h["y"])) is not None])
    for a in ax:
        a.grid(True, alpha=0.3)
    fig.suptitle(f"{sc.name} ({result.summary.max_abs_beta_deg:.1f} deg max |beta|, "
                 f"{result.summary.max_trajectory_error:.2f} m max error)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m iesp_tools.inprocess",
                                 description="Run a scenario in-process (no DDS) and print its summary.")
    ap.add_argument("scenario", help="scenario YAML file")
    ap.add_argument("--controller", help="override the scenario's controller: any registered one (iesp, linear, none, plug-ins)")
    ap.add_argument("--plot", metavar="PNG", help="write beta / yaw rate / trajectory error plots")
    ap.add_argument("--json", action="store_true", help="print the summary as JSON")
    ap.add_argument("--truth", action="store_true", help="diagnostic mode: the controller gets the true slip "
                    "angle, speed and burst wheel instead of its estimates (estimation vs control)")
    a = ap.parse_args(argv)
    try:
        sc = load_scenario(a.scenario)
        res = run_scenario(sc, controller=a.controller, record=bool(a.plot), truth=a.truth)
    except ScenarioError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if a.json:
        d = res.summary.as_dict()
        d.update(scenario=sc.name, controller=a.controller or sc.controller, truth=a.truth, wall_time=res.wall_time,
                 flags=res.flags)
        print(json.dumps(d, indent=1))
    else:
        print(f"{sc.name} [{a.controller or sc.controller}{', truth' if a.truth else ''}]: {res.summary.format()}")
        print(flags_.format_flags(res.flags))
        print(f"wall time {res.wall_time:.2f} s, real-time factor {res.real_time_factor:.1f}")
    if a.plot:
        plot(res, a.plot)
        print(f"plot: {a.plot}")
    return flags_.exit_code(res.flags)   # 0, or 4 / 5 for a security alarm / a lost node (iesp_common.flags)


if __name__ == "__main__":
    sys.exit(main())
