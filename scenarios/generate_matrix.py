#!/usr/bin/env python3
"""Generate the paper's section-5 test matrix as scenario files.

4 burst wheels x mu_burst (mu_long = mu_trasv) 0.8, 0.6, 0.4, 0.2, 0.05 x trajectory
(straight road with stop aside / 100 m / 50 m RIGHT bend) x speeds x controller (iesp, none;
``--controllers`` adds linear) x engine maximum torque (``--torques``, default: the car file's).

Bends: t = 0 at the beginning of the bend (start of the clothoid entry), burst at 6 s, as the
paper's example. Straight road: burst at 3 s, then braking from 4 s and a 3 m pull-over to the
right (4 clothoids over 100 m starting where the car is at about t = 4.2 s). Deflation 3 s.
Bend speeds above the car's steady lateral limit (0.805 g at 95 km/h on mu 0.9, front-axle
limited: tests/unit/test_vehicle_model.py) are skipped unless --all-speeds.

    python scenarios/generate_matrix.py OUT_DIR [--speeds-kmh 60 80 95 ...] [--controllers iesp none linear]
"""
import argparse
import itertools
import math
from pathlib import Path

import yaml

WHEELS = ("FL", "FR", "RL", "RR")
MU_BURST = (0.8, 0.6, 0.4, 0.2, 0.05)
TRAJECTORIES = ("straight", "bend100", "bend50")
DEFAULT_SPEEDS = {"straight": (95, 130, 160, 200, 250), "bend100": (60, 80, 95), "bend50": (50, 60, 65)}
LAT_LIMIT = 0.805 * 9.80665   # m/s^2, the saloon's measured steady limit (test_vehicle_model.py)


def trajectory(kind, v):
    if kind == "straight":
        start_shift = max(50.0, v * 4.2)
        return [{"kind": "straight", "length": round(start_shift, 3)},
                {"kind": "lateral_shift", "length": 100.0, "offset": -3.0},
                {"kind": "straight", "length": round(v * 25.0 + 100.0, 1)}]
    r = 100.0 if kind == "bend100" else 50.0
    return [{"kind": "clothoid", "length": 0.8 * r, "curvature_start": 0.0, "curvature_end": -1.0 / r},
            {"kind": "arc", "length": round(v * 22.0, 1), "radius": -r},
            {"kind": "clothoid", "length": 0.8 * r, "curvature_start": -1.0 / r, "curvature_end": 0.0},
            {"kind": "straight", "length": 300.0}]


def scenario(kind, v_kmh, wheel, mu, ctrl, torque=None):
    v = v_kmh / 3.6
    straight = kind == "straight"
    t_burst = 3.0 if straight else 6.0
    name = f"{kind}_{v_kmh:g}kmh_{wheel.lower()}_mu{mu:g}_{ctrl}" + (f"_T{torque:g}" if torque else "")
    car = {"params_file": "saloon.yaml"}
    if torque:
        car["max_engine_torque"] = float(torque)
    pedals = {"speed_holder": {"speed": round(v, 4), "until": t_burst, "after": "schedule" if straight else "hold"}}
    if straight:
        pedals["schedule"] = [[0.0, 0.0, 0.0], [t_burst + 1.0, 0.0, 0.0], [t_burst + 2.0, 0.0, 0.25]]
    return name, {
        "name": name,
        "description": f"section-5 matrix: {kind}, {v_kmh:g} km/h, {wheel} burst mu {mu:g}, {ctrl}",
        "car": car, "road": {"condition": "dry", "mu": 0.9},
        "trajectory": {"start": {"x": 0.0, "y": 0.0, "yaw": 0.0}, "segments": trajectory(kind, v)},
        "initial_speed": round(v, 4), "pedals": pedals,
        "burst": {"wheel": wheel, "time": t_burst, "deflation_duration": 3.0, "mu_long_burst": mu, "mu_trasv_burst": mu},
        "controller": ctrl,
        "end": {"duration": 20.0, **({"stop_below_speed": 0.5} if straight else {})},
        "seed": 0, "integration_step": 0.001, "control_period": 0.005,
    }


def generate(out_dir, speeds=None, controllers=("iesp", "none"), torques=(None,), all_speeds=False):
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    for kind in TRAJECTORIES:
        for v_kmh in (speeds or DEFAULT_SPEEDS[kind]):
            if kind != "straight" and not all_speeds:
                r = 100.0 if kind == "bend100" else 50.0
                if (v_kmh / 3.6) ** 2 / r > LAT_LIMIT:
                    continue
            for wheel, mu, ctrl, tq in itertools.product(WHEELS, MU_BURST, controllers, torques):
                name, data = scenario(kind, v_kmh, wheel, mu, ctrl, tq)
                p = out / f"{name}.yaml"
                p.write_text(yaml.safe_dump(data, sort_keys=False))
                files.append(p)
    return files


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out_dir")
    ap.add_argument("--speeds-kmh", type=float, nargs="+", help="speeds for every trajectory (default: per trajectory)")
    ap.add_argument("--controllers", nargs="+", default=["iesp", "none"])
    ap.add_argument("--torques", type=float, nargs="+", help="engine maximum torques, N m (default: the car file's)")
    ap.add_argument("--all-speeds", action="store_true", help="keep bend speeds beyond the car's lateral limit")
    a = ap.parse_args(argv)
    files = generate(a.out_dir, a.speeds_kmh, a.controllers, a.torques or (None,), a.all_speeds)
    print(f"{len(files)} scenarios in {a.out_dir}")


if __name__ == "__main__":
    main()
