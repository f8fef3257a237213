"""The steering robot: an open-loop driver (the "steering machine" of the regulatory tests).

Beside the path-following :class:`~iesp_autopilot.pilot.Autopilot`, selected in the scenario file
(``driver: {kind: steering_robot, ...}``). It turns the steering wheel along a prescribed profile of
time, whatever the car does, and works the pedals from a :class:`~iesp_autopilot.pilot.PedalPlan`
(the scenario's, or "coasting": a speed holder up to the start of steer, then the throttle
released, as FMVSS 126 S7.9 enters its manoeuvres). One call per control period,
``SteeringRobot.step(view, dt) -> DriverInput``, the same interface and output as the autopilot's:
the ECUs cannot tell which driver is in the loop.

Profiles (pure functions of time; steering-wheel angle delta_SW in rad, + = counter-clockwise =
to the left, ISO 8855; ``direction`` d = +1 left, -1 right; t0 the start of steer, tau = t - t0):

* ``sine_with_dwell`` (FMVSS 126 S7.9.5, UN R140 annex 3): amplitude A, frequency f (0.7 Hz), dwell
  D (0.5 s) at the second peak. delta = d A sin(2 pi f tau) for 0 <= tau < 3/(4f); -d A for
  3/(4f) <= tau < 3/(4f) + D; d A sin(2 pi f (tau - D)) up to tau = 1/f + D; 0 before and after.
* ``slowly_increasing`` (FMVSS 126 S7.6): a ramp d min(rate tau, A) (13.5 deg/s), held at A.
* ``step`` (ISO 7401 step input): the same ramp, with a fast rate (the standard: the angle within
  0.15 s); held at A.
* ``table``: piecewise linear through (t_i, delta_i) (times non-decreasing), held before the first
  and after the last point (no direction: the signs are the table's).

The road-wheel angle sent is delta_SW / steering ratio (the car file's ``steering.ratio``, or the
scenario's override). Deterministic, no clocks: the ROS node (``steering_robot_node``) and the
in-process mode give bit-identical commands. ROS-free (numpy, numba through the pilot's pedals).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from iesp_common.signals import DriverInput

from .pilot import PedalPlan, load_config, pedal_state, pedals_and_clutch

PROFILES = ("sine_with_dwell", "slowly_increasing", "step", "table")
DIRECTIONS = {"left": 1.0, "right": -1.0}


def sine_with_dwell(t, t0, amplitude, frequency, dwell):
    """rad, the sine-with-dwell steering-wheel angle at t (first lobe positive; see the module)."""
    tau = t - t0
    quarter3 = 0.75 / frequency
    w = 2.0 * math.pi * frequency
    if tau <= 0.0 or tau >= 1.0 / frequency + dwell:
        return 0.0
    if tau < quarter3:
        return amplitude * math.sin(w * tau)
    if tau < quarter3 + dwell:
        return -amplitude
    return amplitude * math.sin(w * (tau - dwell))


def ramp(t, t0, rate, amplitude):
    """rad, a ramp from 0 at t0 at ``rate`` (rad/s) held at ``amplitude``: the slowly increasing
    steer and the step steer."""
    return 0.0 if t <= t0 else min(rate * (t - t0), amplitude)


def table(t, times, angles):
    """rad, piecewise linear through (times[i], angles[i]), held beyond the ends."""
    return float(np.interp(t, times, angles))


@dataclass(frozen=True)
class SteeringProfile:
    """One steering-wheel angle profile (SI: s, rad, Hz, rad/s). ``amplitude``: A of the sine, the
    end angle of the ramps; ``points``: the table's ((t, angle), ...)."""
    kind: str
    start: float = 0.0
    amplitude: float = 0.0
    direction: float = 1.0
    frequency: float = 0.7
    dwell: float = 0.5
    rate: float = 0.0
    points: tuple = ()

    def __post_init__(self):
        if self.kind not in PROFILES:
            raise ValueError(f"steering profile kind = {self.kind!r}: one of {', '.join(PROFILES)}")
        if self.kind == "table":
            ts = [p[0] for p in self.points]
            if not ts or any(b < a for a, b in zip(ts, ts[1:])):
                raise ValueError(f"steering profile points = {self.points!r}: at least one, times non-decreasing")
        elif self.kind == "sine_with_dwell" and not (self.frequency > 0.0 and self.dwell >= 0.0):
            raise ValueError(f"sine_with_dwell: frequency {self.frequency!r} must be > 0, dwell {self.dwell!r} >= 0")
        elif self.kind != "sine_with_dwell" and not self.rate > 0.0:
            raise ValueError(f"{self.kind}: rate = {self.rate!r} must be > 0")
        object.__setattr__(self, "_times", np.array([p[0] for p in self.points], dtype=float))
        object.__setattr__(self, "_angles", np.array([p[1] for p in self.points], dtype=float))

    def angle(self, t) -> float:
        """rad, the steering-wheel angle at time t."""
        if self.kind == "sine_with_dwell":
            return self.direction * sine_with_dwell(t, self.start, self.amplitude, self.frequency, self.dwell)
        if self.kind == "table":
            return table(t, self._times, self._angles)
        return self.direction * ramp(t, self.start, self.rate, self.amplitude)

    @property
    def end(self) -> float:
        """s, when the profile stops changing (the sine: its completion; a ramp: reaching A)."""
        if self.kind == "sine_with_dwell":
            return self.start + 1.0 / self.frequency + self.dwell
        if self.kind == "table":
            return float(self._times[-1])
        return self.start + self.amplitude / self.rate

    def values(self) -> list:
        """The profile as the node's ``robot.values`` parameter (:func:`profile_from`'s inverse):
        start, amplitude, direction, frequency, dwell, rate, then the table's t, angle pairs."""
        return [float(v) for v in (self.start, self.amplitude, self.direction, self.frequency, self.dwell,
                                   self.rate)] + [float(v) for p in self.points for v in p]


def profile_from(kind: str, values) -> SteeringProfile:
    """The profile of the node's parameters ``robot.profile`` and ``robot.values``
    (:meth:`SteeringProfile.values`); ValueError naming the value otherwise."""
    values = [float(v) for v in values]
    if len(values) < 6 or (len(values) - 6) % 2:
        raise ValueError(f"robot.values = {values!r}: needs start, amplitude, direction, frequency, dwell, rate, "
                         f"then (t, angle) pairs")
    pts = tuple((values[i], values[i + 1]) for i in range(6, len(values), 2))
    return SteeringProfile(kind, *values[:6], points=pts)


class SteeringRobot:
    """The open-loop driver: ``profile`` at the steering wheel, road-wheel angle = profile /
    ``steering_ratio``; pedals from ``pedals`` (the autopilot's pedal code), clutch pressed below
    the autopilot's ``clutch.press_below_speed`` (``cfg``: autopilot.yaml by default)."""

    def __init__(self, profile: SteeringProfile, steering_ratio: float, pedals: PedalPlan | None = None, cfg=None):
        if not (math.isfinite(steering_ratio) and steering_ratio > 0.0):
            raise ValueError(f"steering ratio = {steering_ratio!r}: must be > 0")
        cfg = load_config() if cfg is None else cfg
        self.profile = profile
        self.steering_ratio = float(steering_ratio)
        self.pedals = pedals if pedals is not None else PedalPlan()
        self.clutch_speed = float(cfg["clutch"]["press_below_speed"])
        self.reset()

    def reset(self):
        self._state = pedal_state(self.pedals)

    def step(self, view, dt) -> DriverInput:
        """DriverInput at the sample ``view`` (``pilot.View`` or any object with t and speed)."""
        thr, brk, clutch = pedals_and_clutch(self._state, view.t, view.speed, dt, self.clutch_speed)
        return DriverInput(self.profile.angle(view.t) / self.steering_ratio, thr, brk, clutch)
