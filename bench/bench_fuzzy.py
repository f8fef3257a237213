"""Per-call cost: scikit-fuzzy ControlSystemSimulation.compute() vs the compiled evaluator,
and the whole IESP tick, all measured in this run. Prints only (no asserts on time).

    python bench/bench_fuzzy.py [n_calls]
"""
import sys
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


def per_call(fn, args):
    t0 = time.perf_counter()
    for a in args:
        fn(a)
    return (time.perf_counter() - t0) / len(args)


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
    t_fis = per_call(lambda p: fis.evaluate(*p), pts)
    cut = fuzzy.compile_fis(defs["engine_torque_cut"])
    t_cut = per_call(lambda p: cut.evaluate(p[0]), pts)

    iesp = Iesp()
    v, r = 26.4, 0.31
    sens = [Sensors(yaw_rate=-0.26 + 0.05 * p[1], ax=-0.5, ay=-6.9 + p[0], road_wheel_angle=-0.05,
                    wheel_speeds=(v / r, v / r + 0.5, v / r - 0.3, v / r + 0.2)) for p in pts]
    drv = DriverInput(road_wheel_angle=-0.05, throttle=0.3)
    t_tick = per_call(lambda s: iesp.step(s, drv, 0.005), sens)
    abs_ = Abs()
    t_abs = per_call(lambda s: abs_.step(s, DriverInput(brake_pedal=0.3), EspCommand(), 0.005), sens)

    us = 1e6
    print(f"DeltaMyaw (2 inputs x 5 MFs, 25 rules, 9 output MFs on 1001 points), {n} calls")
    print(f"  skfuzzy compute(), cache=False       : {t_nocache * us:9.1f} us/call")
    print(f"  skfuzzy compute(), cache=True (novel): {t_cache * us:9.1f} us/call")
    print(f"  skfuzzy compute(), cache hit (best)  : {t_hit * us:9.1f} us/call")
    print(f"  compiled evaluate()                  : {t_fis * us:9.1f} us/call"
          f"   speed-up x{t_nocache / t_fis:.0f} (x{t_cache / t_fis:.0f} vs cached)")
    print(f"  compiled engine torque cut (Sugeno)  : {t_cut * us:9.1f} us/call")
    print("whole IESP tick (checks, speed, reference, beta, 2 fuzzy, loads, dispenser):")
    print(f"  Iesp.step()                          : {t_tick * us:9.1f} us/tick"
          f"   one compute() / tick = {t_nocache / t_tick:.0f} (cached novel: {t_cache / t_tick:.0f}, cache hit: {t_hit / t_tick:.0f})")
    print(f"  Abs.step() (4 fuzzy modulators)      : {t_abs * us:9.1f} us/tick")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 2000)
