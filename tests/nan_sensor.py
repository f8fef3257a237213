"""A test double of the in-process sensor model: the yaw rate NaN at samples ``first`` ..
``first + n - 1`` of a run (the flags tests, unit and over DDS, inject the same fault)."""
from __future__ import annotations

import math


def nan_yaw_rate_model(base, first: int, n: int):
    """A subclass of ``base`` (``iesp_tools.inprocess.SensorModel``) with that NaN yaw rate."""
    class NanYawRate(base):
        k = 0

        def measure(self, s, vehicle=None):
            out = super().measure(s, vehicle)
            if first <= self.k < first + n:
                out = out._replace(yaw_rate=math.nan)
            self.k += 1
            return out
    return NanYawRate
