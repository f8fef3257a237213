"""Per-call cost of Abs.step (ABS ECU tick) on a braking cycle; prints, asserts nothing.

python bench/bench_abs.py
"""
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for pkg in ("iesp_common", "iesp_abs"):
    sys.path.insert(0, str(ROOT / "src" / pkg))

from iesp_common.signals import DriverInput, EspCommand, Sensors  # noqa: E402
from iesp_abs.abs import Abs  # noqa: E402


def inputs(n, r=0.31):
    """n ticks of a hard stop from 25 m/s with the wheels cycling between 0 and 25 % slip."""
    out = []
    for k in range(n):
        v = max(25.0 - 8.0 * 0.005 * k, 3.0)
        slip = 0.125 * (1.0 + ((k // 10) % 2) * 2 - 1)      # square wave 0 / 0.25, 10 Hz
        w = v * (1.0 - slip) / r
        out.append(Sensors(ax=-8.0, wheel_speeds=(w, w, v * 0.95 / r, v * 0.95 / r)))
    return out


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
    print(f"Abs.step: {best * 1e6:.1f} us per call (best of {repeats} x {n}); "
          f"{best / 0.005 * 100:.1f} % of a 5 ms control period")


if __name__ == "__main__":
    main()
