"""Sensor imperfections added to the plant's ideal measurements: seeded white noise and constant
bias (``SensorNoise``, the plant node's parameters), then the scenario's sensor faults (offset,
drift, stuck, gain, noise, dropout: the ``sensor_faults`` event types, from their trigger for their
duration).

Figures for choosing them (anchors.md, "Sensors and ECUs"): ESP yaw-rate sensors have offsets of up
to several deg/s before compensation; accelerometers +/-1.5..2 g range. Defaults are zero (ideal
sensors), so the paper's cases are reproduced exactly; the same seed gives the same noise.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from .sensor_faults import SensorFault, channels, with_channels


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
    deterministically for a seed: ``measure`` once per published sample, in sample order (a
    stuck fault holds the previous sample's value, a noise fault draws one deviate per sample)."""

    def __init__(self, noise: SensorNoise, seed: int = 0):
        self.noise = noise
        self.seed = seed
        self._ideal = noise.ideal   # SensorNoise is frozen
        self._rng = np.random.Generator(np.random.PCG64(seed))
        self._faults_key, self._faults = None, ()   # the vehicle's sensor faults: (index, handler)
        self._held = {}   # event index -> its input at the last sample before its window
        self._fault_rng = {}   # event index -> its generator (noise faults)

    def measure(self, s, vehicle=None):
        """The measured sensors of the ideal ``s``: noise and bias, then the sensor faults among
        ``vehicle``'s events (``model.Vehicle``: its ``events`` and ``event_start``; None: no faults)."""
        m = s if self._ideal else self._noisy(s)
        if vehicle is None or not vehicle.events:
            return m
        key = (id(vehicle.events), len(vehicle.events))
        if key != self._faults_key:
            self._faults_key = key
            self._faults = tuple((i, ev) for i, ev in enumerate(vehicle.events) if isinstance(ev, SensorFault))
        return self._faulty(m, vehicle) if self._faults else m

    def _faulty(self, s, vehicle):
        v = None
        for i, f in self._faults:
            where, tau = f.window(s.t, vehicle.event_start(i))
            if where > 0:
                continue
            if v is None:
                v = channels(s)
            x = v[f.channel]
            if where < 0:
                self._held[i] = x
                continue
            e = 0.0
            if f.DRAWS:
                rng = self._fault_rng.get(i)
                if rng is None:   # its own stream: the scenario's seed, the event's index
                    rng = self._fault_rng[i] = np.random.Generator(
                        np.random.PCG64(np.random.SeedSequence(self.seed, spawn_key=(i,))))
                e = float(rng.standard_normal())
            v[f.channel] = f.corrupt(x, tau, self._held.setdefault(i, x), e)
        return s if v is None else with_channels(s, v)

    def _noisy(self, s):
        n = self.noise
        e = self._rng.standard_normal(8)
        return s._replace(
            yaw_rate=s.yaw_rate + n.yaw_rate_bias + n.yaw_rate_std * e[0],
            ax=s.ax + n.ax_bias + n.accel_std * e[1],
            ay=s.ay + n.ay_bias + n.accel_std * e[2],
            wheel_speeds=tuple(w + n.wheel_speed_std * x for w, x in zip(s.wheel_speeds, e[3:7])),
            road_wheel_angle=s.road_wheel_angle + n.steering_std * e[7],
        )
