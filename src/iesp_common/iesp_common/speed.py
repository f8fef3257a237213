"""Vehicle speed from wheel speeds and the longitudinal accelerometer (ESP/ABS reference speed).

Method: each wheel's rolling speed ``omega * r_w`` is brought to the CG's longitudinal speed
(front wheels times cos(steer); the yaw-rate track term ``+- yaw_rate * track / 2`` removed);
then, with ax the measured longitudinal acceleration:

* braking (ax < -accel_select): braked wheels under-read, so the fastest wheel is a lower
  bound: v = max(fastest wheel, v_prev + (ax - accel_tolerance) dt) - while every wheel slips
  the estimate is the integral of the measured deceleration, and it snaps back up to a wheel
  that spins up in an ABS release;
* traction (ax > accel_select): driven wheels over-read, the slowest wheel is an upper bound:
  v = min(slowest wheel, v_prev + (ax + accel_tolerance) dt);
* otherwise the mean of the two middle wheels;

each step limited to +-accel_max * dt (sensor spikes). NaN wheel speeds are left out;
with none valid the estimate integrates ax alone (flagged).
"""
import math

from .wheels import FL, FR, RL, RR


class SpeedEstimator:
    def __init__(self, wheel_radius, track_front, track_rear, accel_tolerance=0.5, accel_select=0.5, accel_max=15.0):
        self.r = float(wheel_radius)
        self.half_track = (0.5 * track_front, 0.5 * track_front, 0.5 * track_rear, 0.5 * track_rear)
        self.tol = float(accel_tolerance)
        self.select = float(accel_select)
        self.jump = float(accel_max)
        self.v = None

    def reset(self, v=None):
        self.v = v

    def update(self, wheel_speeds, yaw_rate, ax, steer, dt, flags):
        """Speed estimate (m/s, >= 0); appends flag strings to ``flags``."""
        c = math.cos(steer)
        side = (1.0, -1.0, 1.0, -1.0)   # left wheels run slower in a CCW (left) turn
        vs = []
        for i in (FL, FR, RL, RR):
            w = wheel_speeds[i]
            if w is None or not math.isfinite(w):
                flags.append(f"wheel_speed_{i}_nan")
                continue
            v = w * self.r * (c if i in (FL, FR) else 1.0) + side[i] * yaw_rate * self.half_track[i]
            vs.append(v)
        if not vs:
            flags.append("speed_from_ax_only")
            if self.v is None:
                return 0.0
            self.v = max(0.0, self.v + ax * dt)
            return self.v
        vs.sort()
        prev = self.v
        if prev is None:
            self.v = max(0.0, 0.5 * (vs[(len(vs) - 1) // 2] + vs[len(vs) // 2]))
            return self.v
        jump = self.jump * dt
        if ax < -self.select:      # braking: the fastest wheel is a lower bound of the speed
            v = max(vs[-1], prev + (ax - self.tol) * dt)
            v = min(v, prev + jump)
        elif ax > self.select:     # traction: the slowest wheel is an upper bound
            v = min(vs[0], prev + (ax + self.tol) * dt)
            v = max(v, prev - jump)
        else:                      # coasting: wheels are honest, median with a rate limit
            n = len(vs)
            v = min(max(0.5 * (vs[(n - 1) // 2] + vs[n // 2]), prev - jump), prev + jump)
        self.v = max(0.0, v)
        return self.v
