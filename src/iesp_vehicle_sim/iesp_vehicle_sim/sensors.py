"""Sensor imperfections added to the plant's ideal measurements: seeded white noise and constant bias.

Figures for choosing them (anchors.md, "Sensors and ECUs"): ESP yaw-rate sensors have offsets of up
to several deg/s before compensation; accelerometers +/-1.5..2 g range. Defaults are zero (ideal
sensors), so the paper's cases are reproduced exactly; the same seed gives the same noise.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations of white noise and constant biases (SI units)."""

    yaw_rate_std: float = 0.0      # rad/s
    yaw_rate_bias: float = 0.0     # rad/s
    accel_std: float = 0.0         # m/s^2, each of ax, ay
    ax_bias: float = 0.0           # m/s^2
    ay_bias: float = 0.0           # m/s^2
    wheel_speed_std: float = 0.0   # rad/s, each wheel
    steering_std: float = 0.0      # rad, road-wheel angle

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if not math.isfinite(v) or (f.name.endswith("_std") and v < 0.0):
                raise ValueError(f"sensor noise '{f.name}' = {v!r}: must be finite" + (" and >= 0" if f.name.endswith("_std") else ""))

    @property
    def ideal(self) -> bool:
        return all(getattr(self, f.name) == 0.0 for f in fields(self))


class SensorModel:
    """Turns the plant's ideal ``Sensors`` (``model.Sensors``, a named tuple) into measured ones,
    deterministically for a seed."""

    def __init__(self, noise: SensorNoise, seed: int = 0):
        self.noise = noise
        self._ideal = noise.ideal   # SensorNoise is frozen
        self._rng = np.random.Generator(np.random.PCG64(seed))

    def measure(self, s):
        if self._ideal:
            return s
        n = self.noise
        e = self._rng.standard_normal(8)
        return s._replace(
            yaw_rate=s.yaw_rate + n.yaw_rate_bias + n.yaw_rate_std * e[0],
            ax=s.ax + n.ax_bias + n.accel_std * e[1],
            ay=s.ay + n.ay_bias + n.accel_std * e[2],
            wheel_speeds=tuple(w + n.wheel_speed_std * x for w, x in zip(s.wheel_speeds, e[3:7])),
            road_wheel_angle=s.road_wheel_angle + n.steering_std * e[7],
        )
