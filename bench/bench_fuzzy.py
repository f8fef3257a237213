"""Per-call cost: scikit-fuzzy ControlSystemSimulation.compute() vs the compiled evaluator,
and the whole IESP tick, all measured in this run, beside the pure-Python figures before the
numba compilation (bench/results.md 2026-12-12); the first-call compile time with an empty
numba cache against a warm process. Prints only (no asserts on time).

    python bench/bench_fuzzy.py [n_calls]
"""
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for pkg in ("iesp_common", "iesp_controller", "iesp_abs"):
    sys.path.insert(0, str(ROOT / "src" / pkg))

import numpy as np  # noqa: E402
from skfuzzy import control as ctrl  # noqa: E402

from iesp_common import fuzzy  # noqa: E402
from iesp_common.signals import DriverInput, EspCommand, Sensors  # noqa: E402
from iesp_controller.iesp import Iesp  # noqa: E402
from iesp_abs.abs import Abs  # noqa: E402

#: pure-Python cores, bench/results.md 2026-12-12 (us per call)
BEFORE = {"evaluate": 19.7, "cut": 1.2, "tick": "40-56", "abs": "36-91"}

#: a fresh process: import, build and run one tick of each ECU (times the compilation or the cache load)
FIRST_CALL = """
import time; t0 = time.perf_counter()
from iesp_common.signals import DriverInput, EspCommand, Sensors
from iesp_controller.iesp import Iesp
from iesp_abs.abs import Abs
t1 = time.perf_counter()
s = Sensors(wheel_speeds=(80.0, 80.0, 80.0, 80.0), yaw_rate=0.3)
Iesp().step(s, DriverInput(), 0.005); Abs().step(s, DriverInput(brake_pedal=0.5), EspCommand(), 0.005)
print(t1 - t0, time.perf_counter() - t1)
"""


def per_call(fn, args):
    t0 = time.perf_counter()
    for a in args:
        fn(a)
    return (time.perf_counter() - t0) / len(args)


def first_call(cache_dir=None):
    """(import s, first ticks s) in a fresh process; ``cache_dir``: numba cache there (empty: cold)."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path[:3] + [os.environ.get("PYTHONPATH", "")]))
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    out = subprocess.run([sys.executable, "-c", FIRST_CALL], env=env, capture_output=True, text=True, check=True)
    return tuple(float(v) for v in out.stdout.split())


def main(n=2000):
    defs = fuzzy.load_definitions(ROOT / "src/iesp_controller/config/iesp.yaml")
    defn = defs["delta_m_yaw"]
    rng = np.random.default_rng(0)
    pts = [tuple(p) for p in rng.uniform([-0.1, -0.5], [0.1, 0.5], (n, 2))]
    names = list(defn["inputs"])
    system = fuzzy.build_skfuzzy(defn)
    fis = fuzzy.compile_fis(defn)

    def sk(sim):
        def f(p):
            sim.input[names[0]] = p[0]
            sim.input[names[1]] = p[1]
            sim.compute()
            return sim.output["DeltaMyaw"]
        return f

    n_sk = max(50, n // 10)
    t_nocache = per_call(sk(ctrl.ControlSystemSimulation(system, cache=False)), pts[:n_sk])
    t_cache = per_call(sk(ctrl.ControlSystemSimulation(system)), pts[:n_sk])  # novel inputs
    t_hit = per_call(sk(ctrl.ControlSystemSimulation(system)), [pts[0]] * n_sk)   # cache hits
    fis.evaluate(*pts[0])
    t_fis = per_call(lambda p: fis.evaluate(*p), pts)
    fb, ib = fis.tables
    xs = [np.array(p) for p in pts]
    t_tables = per_call(lambda x: fuzzy.evaluate_tables(fb, ib, x), xs)
    cut = fuzzy.compile_fis(defs["engine_torque_cut"])
    t_cut = per_call(lambda p: cut.evaluate(p[0]), pts)

    iesp = Iesp()
    v, r = 26.4, 0.31
    sens = [Sensors(yaw_rate=-0.26 + 0.05 * p[1], ax=-0.5, ay=-6.9 + p[0], road_wheel_angle=-0.05,
                    wheel_speeds=(v / r, v / r + 0.5, v / r - 0.3, v / r + 0.2)) for p in pts]
    drv = DriverInput(road_wheel_angle=-0.05, throttle=0.3)
    iesp.step(sens[0], drv, 0.005)
    t_tick = per_call(lambda s: iesp.step(s, drv, 0.005), sens)
    abs_ = Abs()
    abs_.step(sens[0], DriverInput(brake_pedal=0.3), EspCommand(), 0.005)
    t_abs = per_call(lambda s: abs_.step(s, DriverInput(brake_pedal=0.3), EspCommand(), 0.005), sens)

    us = 1e6
    b = BEFORE
    print(f"DeltaMyaw (2 inputs x 5 MFs, 25 rules, 9 output MFs on 1001 points), {n} calls")
    print(f"  skfuzzy compute(), cache=False       : {t_nocache * us:9.1f} us/call")
    print(f"  skfuzzy compute(), cache=True (novel): {t_cache * us:9.1f} us/call")
    print(f"  skfuzzy compute(), cache hit (best)  : {t_hit * us:9.1f} us/call")
    print(f"  compiled evaluate()                  : {t_fis * us:9.1f} us/call   (before: {b['evaluate']} us)"
          f"   speed-up x{t_nocache / t_fis:.0f} vs skfuzzy (x{t_cache / t_fis:.0f} vs cached)")
    print(f"  compiled evaluate_tables() (njit)    : {t_tables * us:9.1f} us/call   (what an ECU tick runs, "
          "less its call from Python)")
    print(f"  compiled engine torque cut (Sugeno)  : {t_cut * us:9.1f} us/call   (before: {b['cut']} us)")
    print("whole IESP tick (checks, speed, reference, beta, 2 fuzzy, loads, dispenser):")
    print(f"  Iesp.step()                          : {t_tick * us:9.1f} us/tick   (before: {b['tick']} us)"
          f"   one compute() / tick = {t_nocache / t_tick:.0f} (cached novel: {t_cache / t_tick:.0f}, "
          f"cache hit: {t_hit / t_tick:.0f})")
    print(f"  Abs.step() (4 fuzzy modulators)      : {t_abs * us:9.1f} us/tick   (before: {b['abs']} us)")
    with tempfile.TemporaryDirectory() as cold:
        imp_c, first_c = first_call(cold)         # empty cache: compiles every kernel
        imp_w, first_w = first_call(cold)         # the same cache, now filled
    print("first call in a fresh process (import, then the first Iesp and Abs tick):")
    print(f"  empty numba cache (compiles)         : import {imp_c:5.2f} s, first ticks {first_c:6.2f} s")
    print(f"  warm cache (loads the machine code)  : import {imp_w:5.2f} s, first ticks {first_w:6.2f} s")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 2000)
