"""Peer for the in-process mode: CommonRoad's multi-body model (commonroad-vehicle-models 3.0.2,
29 states, parameters_vehicle2 = BMW 320i) stepped with a fixed 1 ms RK4 over 20 s of cornering at
95 km/h, against this project's in-process mode on the paper's headline scenario (plant + driver +
IESP + ABS), both timed in this one run. The peer is installed for the benchmark only, into
bench/.venv-peer (created on first use; not part of the project's environment).

Run inside the workspace environment: source scripts/env.sh; python bench/bench_peer.py
"""
import subprocess
import venv
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
PEER_VENV = HERE / ".venv-peer"
PEER = "commonroad-vehicle-models==3.0.2"

PEER_CODE = r'''
import math, time
from vehiclemodels.init_mb import init_mb
from vehiclemodels.parameters_vehicle2 import parameters_vehicle2
from vehiclemodels.vehicle_dynamics_mb import vehicle_dynamics_mb
p = parameters_vehicle2()
v = 95 / 3.6
delta = -math.atan((p.a + p.b) / 100.0)  # about a 100 m right bend
x = init_mb([0.0, 0.0, delta, v, 0.0, v / -100.0, 0.0], p)
u = [0.0, 0.0]
h, n = 0.001, 20000
calls = 0
def f(x):
    global calls
    calls += 1
    return vehicle_dynamics_mb(x, u, p)
t0 = time.perf_counter()
for _ in range(n):
    k1 = f(x)
    k2 = f([xi + 0.5 * h * ki for xi, ki in zip(x, k1)])
    k3 = f([xi + 0.5 * h * ki for xi, ki in zip(x, k2)])
    k4 = f([xi + h * ki for xi, ki in zip(x, k3)])
    x = [xi + h / 6.0 * (a + 2 * b + 2 * c + d) for xi, a, b, c, d in zip(x, k1, k2, k3, k4)]
wall = time.perf_counter() - t0
print(f"{n * h / wall} {wall / calls * 1e6} {len(x)}")
'''


def peer_python() -> Path:
    py = PEER_VENV / "bin" / "python"
    if not py.exists():
        print(f"installing {PEER} into {PEER_VENV} (benchmark only)", flush=True)
        venv.create(PEER_VENV, with_pip=True)
        subprocess.run([str(py), "-m", "pip", "install", "-q", "--disable-pip-version-check", PEER], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return py


def main():
    from iesp_tools.inprocess import run_scenario
    from iesp_scenario.scenario import load_scenario

    r = subprocess.run([str(peer_python()), "-c", PEER_CODE], capture_output=True, text=True, check=True)
    peer_rtf, us_per_call, n_states = (float(v) for v in r.stdout.split())
    sc = load_scenario(ROOT / "scenarios" / "paper_bend100_rr_burst_iesp.yaml")
    first = run_scenario(sc, record=False)   # the process's first run also loads numba and its cache
    res = max((run_scenario(sc, record=False) for _ in range(3)), key=lambda r: r.real_time_factor)
    print(f"CommonRoad multi-body model ({int(n_states)} states, parameters_vehicle2), RK4 at 1 ms, 20 s at 95 km/h: "
          f"{peer_rtf:.2f} x real time ({us_per_call:.0f} us per derivative call)")
    print(f"this project, in-process (14-DOF plant at 1 ms + driver + IESP + ABS every 5 ms), headline scenario: "
          f"{res.real_time_factor:.2f} x real time (best of 3 after a first run; the first, with numba's start-up "
          f"and cache loads, {first.real_time_factor:.2f} x)")
    print(f"ratio: {res.real_time_factor / peer_rtf:.1f} x the peer's factor (target 10; in-process target 100 x real time)")


if __name__ == "__main__":
    main()
