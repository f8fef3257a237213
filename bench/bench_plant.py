"""Cost of the iesp_vehicle_sim plant core per simulated second and its real-time factor.

Run: python bench/bench_plant.py [--seconds 20] [--dt 0.001]
No assertions on time: it prints what it measures (and the machine), for the README and the issue.
The plant is compiled with numba (issue 16): the bench also reports the first-call compile time
in a fresh process, with an empty numba cache (cold) and with the cache filled (warm), and quotes
the pure-Python cost before the compilation.
"""
import argparse
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for pkg in ("iesp_vehicle_sim", "iesp_common"):
    sys.path.insert(0, str(ROOT / "src" / pkg))

from iesp_common.wheels import RR  # noqa: E402
from iesp_vehicle_sim.model import Inputs, Vehicle  # noqa: E402
from iesp_vehicle_sim.params import load_vehicle_params  # noqa: E402

PERIOD = 0.005
#: us per 1 ms substep of the pure-Python plant, bench/results.md of 2026-12-12 (before issue 16)
BEFORE = {"straight": 23.0, "bend": 23.1, "burst": 17.6, "burst+io": 20.9}

_FIRST_CALL = """
import sys, time
sys.path[:0] = {paths!r}
t0 = time.perf_counter()
from iesp_vehicle_sim.model import Vehicle
from iesp_vehicle_sim.params import load_vehicle_params
t1 = time.perf_counter()
Vehicle(load_vehicle_params({saloon!r}))
print(t1 - t0, time.perf_counter() - t1)
"""


def scenario(veh, kind, seconds):
    """Integrate ``seconds`` of one scenario in control periods; return wall time (s)."""
    v = 95.0 / 3.6
    veh.reset(speed=v)
    with_outputs = kind.endswith("+io")
    if kind.startswith("burst"):
        veh.start_burst(RR, t_start=2.0, mu_long_burst=0.05, mu_trasv_burst=0.05)
    steer = -0.057 if kind.startswith(("bend", "burst")) else 0.0
    inp = Inputs(road_wheel_angle=steer, throttle=0.15, brake_torque=(0.0, 0.0, 0.0, 0.0))
    n = int(round(seconds / PERIOD))
    t0 = time.perf_counter()
    for k in range(n):
        if with_outputs:          # what a node does each period: read sensors and truth, new inputs
            veh.sensors()
            veh.ground_truth()
            inp = Inputs(road_wheel_angle=steer, throttle=0.15, brake_torque=(10.0 * (k % 3), 0.0, 0.0, 0.0))
        veh.step(inp, PERIOD)
    return time.perf_counter() - t0


def first_call():
    """(import s, first Vehicle s) in fresh processes: cold = a copy of the package with no numba
    cache, warm = the same copy again (its cache now filled)."""
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(sys.modules["iesp_vehicle_sim"].__file__).parent
        shutil.copytree(src, Path(tmp) / "iesp_vehicle_sim", ignore=shutil.ignore_patterns("__pycache__"))
        common = Path(sys.modules["iesp_common"].__file__).parent.parent
        code = _FIRST_CALL.format(paths=[tmp, str(common)],
                                  saloon=str(ROOT / "src" / "iesp_vehicle_sim" / "config" / "saloon.yaml"))
        out = []
        for _ in ("cold", "warm"):
            r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
            out.append(tuple(float(v) for v in r.stdout.split()))
        return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per scenario")
    ap.add_argument("--dt", type=float, default=1e-3, help="integration step (s)")
    ap.add_argument("--repeat", type=int, default=3, help="repeats; the best is reported")
    args = ap.parse_args()
    params = load_vehicle_params(ROOT / "src" / "iesp_vehicle_sim" / "config" / "saloon.yaml")
    veh = Vehicle(params, road_mu=0.9, dt=args.dt)
    print(f"iesp_vehicle_sim plant core, dt = {args.dt * 1e3:g} ms, control period {PERIOD * 1e3:g} ms, "
          f"{args.seconds:g} s simulated per run, best of {args.repeat}")
    print(f"python {platform.python_version()} on {platform.machine()}, {os.cpu_count()} CPUs, "
          f"{platform.processor() or platform.platform()}")
    print(f"{'scenario':<22}{'us/substep':>12}{'ms per sim s':>14}{'real-time x':>13}{'before us':>11}{'speed-up':>10}")
    for kind in ("straight", "bend", "burst", "burst+io"):
        wall = min(scenario(veh, kind, args.seconds) for _ in range(args.repeat))
        per_sim_s = wall / args.seconds
        us = per_sim_s * args.dt * 1e6
        print(f"{kind:<22}{us:>12.2f}{per_sim_s * 1e3:>14.2f}{1.0 / per_sim_s:>13.0f}{BEFORE[kind]:>11.1f}"
              f"{BEFORE[kind] / us:>9.1f}x")
    print("straight: 95 km/h, throttle held; bend: steady -0.057 rad steer; burst: + RR burst (mu 0.05) at 2 s;")
    print("+io: also sensors() and ground_truth() every 5 ms period, as the plant node does.")
    print("us/substep includes the Python boundary: one compiled call per 5 ms period (5 substeps + outputs).")
    print("before: the pure-Python plant, bench/results.md of 2026-12-12 (dt 1 ms; not re-measured here).")
    (ci, cv), (wi, wv) = first_call()
    print(f"first call in a fresh process: import {ci:.2f} s + first Vehicle {cv:.2f} s with an empty numba "
          f"cache (compiles); import {wi:.2f} s + {wv:.2f} s with the cache filled")


if __name__ == "__main__":
    main()
