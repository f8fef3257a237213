"""Cost of the iesp_vehicle_sim plant core per simulated second and its real-time factor.

Run: python bench/bench_plant.py [--seconds 20] [--dt 0.001]
No assertions on time: it prints what it measures (and the machine), for the README and the issue.
"""
import argparse
import os
import platform
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for pkg in ("iesp_vehicle_sim", "iesp_common"):
    sys.path.insert(0, str(ROOT / "src" / pkg))

from iesp_common.wheels import RR  # noqa: E402
from iesp_vehicle_sim.model import Inputs, Vehicle  # noqa: E402
from iesp_vehicle_sim.params import load_vehicle_params  # noqa: E402

PERIOD = 0.005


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
    print(f"{'scenario':<22}{'us/substep':>12}{'ms per sim s':>14}{'real-time x':>13}")
    for kind in ("straight", "bend", "burst", "burst+io"):
        wall = min(scenario(veh, kind, args.seconds) for _ in range(args.repeat))
        per_sim_s = wall / args.seconds
        print(f"{kind:<22}{per_sim_s * args.dt * 1e6:>12.1f}{per_sim_s * 1e3:>14.1f}{1.0 / per_sim_s:>13.1f}")
    print("straight: 95 km/h, throttle held; bend: steady -0.057 rad steer; burst: + RR burst (mu 0.05) at 2 s;")
    print("+io: also sensors() and ground_truth() every 5 ms period, as the plant node does.")


if __name__ == "__main__":
    main()
