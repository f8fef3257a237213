"""Compile the numerical cores once, into numba's on-disk cache, before anything else runs them.

The cores (plant, tyre models, events, fuzzy evaluator, IESP, linear ESC, ABS, autopilot, path
projection, metrics) are numba ``njit(cache=True)`` functions: the first process that calls one
compiles it (tens of seconds for all of them) and writes the machine code to the ``__pycache__``
beside the installed module (inside ``install/``); every later process loads it in about a second.
``scripts/setup.sh`` runs this after each build, so that neither a demo nor a test (which start
node processes with a start-up timeout) pays the compilation, and six node processes of a graph
never compile the same kernels at once.

It steps, in-process, a short run of every shipped controller (``iesp``, ``linear``, ``none``)
on the paper tyre and on the Pacejka tyre, with one event of each type (a burst, a friction
patch, a side-wind gust), recording the history and the sensor outputs (the paths the nodes take
too). ``python -m iesp_tools.warmup`` prints what it compiled and how long it took.
"""
from __future__ import annotations

import sys
import time

#: simulated time of each warm-up run: every event starts within it
DURATION = 0.2


def scenario(controller: str, tyre_model: str):
    """The paper's example shortened to DURATION, with one event of every type early on."""
    from iesp_common.config import config_file
    from iesp_scenario.scenario import parse_scenario

    data = {
        "name": f"warmup_{controller}_{tyre_model}",
        "car": {"params_file": str(config_file("iesp_vehicle_sim", "saloon.yaml")), "tyre_model": tyre_model},
        "road": {"condition": "dry", "mu": 0.9},
        "trajectory": {"segments": [{"kind": "straight", "length": 20.0},
                                    {"kind": "clothoid", "length": 20.0, "curvature_start": 0.0,
                                     "curvature_end": -0.01},
                                    {"kind": "arc", "length": 100.0, "radius": -100.0}]},
        "initial_speed": 26.389,
        "pedals": {"speed_holder": {"speed": 26.389}, "schedule": [[0.0, 0.0, 0.0], [0.1, 0.0, 0.3]]},
        "events": [{"type": "burst", "time": 0.05, "wheel": "RR", "deflation_duration": 0.1,
                    "mu_long_burst": 0.05, "mu_trasv_burst": 0.05},
                   {"type": "friction_patch", "position": 1.0, "wheels": ["FL", "RL"], "mu": 0.3, "length": 2.0},
                   {"type": "side_wind", "time": 0.02, "force": 500.0, "yaw_moment": 100.0, "duration": 0.1,
                    "rise": 0.02}],
        "controller": controller,
        "end": {"duration": DURATION},
    }
    return parse_scenario(data, source="<warmup>")


def plant_outputs(sc):
    """What the plant node reads every period beyond the in-process mode: the whole ground truth."""
    from iesp_vehicle_sim.model import Inputs, Vehicle

    veh = Vehicle(sc.vehicle_params(), road_mu=sc.road_mu, road=sc.road_condition, dt=sc.integration_step,
                  tyre_model=sc.tyre_model)
    veh.reset(speed=sc.initial_speed)
    for spec in sc.events:
        veh.add_event(spec)
    veh.step(Inputs(), sc.control_period)
    veh.sensors(), veh.ground_truth(), veh.energy()


def warm_up(stream=sys.stdout) -> float:
    """Run the warm-up; returns its wall time (s)."""
    from iesp_common import controllers
    from iesp_tools.inprocess import run_scenario

    t0 = time.perf_counter()
    for tyre_model in ("paper", "pacejka"):
        for controller in ("iesp", "linear", "none"):
            if controller not in controllers.names():
                continue
            t = time.perf_counter()
            sc = scenario(controller, tyre_model)
            run_scenario(sc, record=True)
            plant_outputs(sc)
            stream.write(f"[warmup] {controller:<6} on the {tyre_model} tyre: {time.perf_counter() - t:6.1f} s\n")
            stream.flush()
    return time.perf_counter() - t0


def main() -> int:
    total = warm_up()
    print(f"[warmup] the compiled cores are in numba's cache ({total:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
