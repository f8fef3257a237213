"""Per-call cost of Abs.step (ABS ECU tick) on a braking cycle, beside the pure-Python figure
before the numba compilation (bench/results.md 2026-12-12), and the first-call compile time of
the ABS kernel with an empty numba cache against a warm one; prints, asserts nothing.

python bench/bench_abs.py
"""
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for pkg in ("iesp_common", "iesp_abs"):
    sys.path.insert(0, str(ROOT / "src" / pkg))

from iesp_common.signals import DriverInput, EspCommand, Sensors  # noqa: E402
from iesp_abs.abs import Abs  # noqa: E402

BEFORE_US = "36-91"   # pure-Python Abs.step, bench/results.md 2026-12-12

FIRST_CALL = """
import time; t0 = time.perf_counter()
from iesp_common.signals import DriverInput, EspCommand, Sensors
from iesp_abs.abs import Abs
t1 = time.perf_counter()
Abs().step(Sensors(ax=-8.0, wheel_speeds=(70.0, 70.0, 80.0, 80.0)), DriverInput(brake_pedal=1.0), EspCommand(), 0.005)
print(t1 - t0, time.perf_counter() - t1)
"""


def inputs(n, r=0.31):
    """n ticks of a hard stop from 25 m/s with the wheels cycling between 0 and 25 % slip."""
    out = []
    for k in range(n):
        v = max(25.0 - 8.0 * 0.005 * k, 3.0)
        slip = 0.125 * (1.0 + ((k // 10) % 2) * 2 - 1)      # square wave 0 / 0.25, 10 Hz
        w = v * (1.0 - slip) / r
        out.append(Sensors(ax=-8.0, wheel_speeds=(w, w, v * 0.95 / r, v * 0.95 / r)))
    return out


def first_call(cache_dir):
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir,
               PYTHONPATH=os.pathsep.join(sys.path[:2] + [os.environ.get("PYTHONPATH", "")]))
    out = subprocess.run([sys.executable, "-c", FIRST_CALL], env=env, capture_output=True, text=True, check=True)
    return tuple(float(v) for v in out.stdout.split())


def main(n=2000, repeats=5):
    sensors = inputs(n)
    driver, esp = DriverInput(brake_pedal=1.0), EspCommand(brake_delta=(300.0, 0.0, 0.0, 0.0))
    best = float("inf")
    for _ in range(repeats):
        a = Abs()
        t0 = time.perf_counter()
        for s in sensors:
            a.step(s, driver, esp, 0.005)
        best = min(best, (time.perf_counter() - t0) / n)
    print(f"Abs.step: {best * 1e6:.1f} us per call (best of {repeats} x {n}; before: {BEFORE_US} us); "
          f"{best / 0.005 * 100:.2f} % of a 5 ms control period")
    with tempfile.TemporaryDirectory() as cold:
        imp_c, first_c = first_call(cold)
        imp_w, first_w = first_call(cold)
    print(f"first Abs tick in a fresh process: empty numba cache {first_c:.2f} s (import {imp_c:.2f} s), "
          f"warm cache {first_w:.2f} s (import {imp_w:.2f} s)")


if __name__ == "__main__":
    main()
