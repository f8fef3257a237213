"""The one definition of every bound that both a scenario file and a node enforce.

The scenario schema (``iesp_scenario.scenario``), the plant node's parameter and burst checks
and the ECUs' ``control_period`` check all read these constants, so a scenario the schema accepts
is never refused (or crashed on) by a node later, and the two cannot drift apart. SI units.

Why the lower bounds are where they are:

* ``INTEGRATION_STEP`` >= 10 us: the car model's stiffest mode (tyre vertical, about 1 kHz) is
  resolved about 100 times over; a smaller step only costs time (1e-9 s ran for minutes).
* ``CONTROL_PERIOD`` >= 0.1 ms: ten times a 10 kHz ECU loop; ``T / h`` and ``duration / T`` stay
  well within float resolution (1e-300 passed the whole-multiple check and then broke).
* ``BURST_MU`` >= 0.01: a burst tyre on its rim still has some grip; the tyre model divides by it.
* ``ROAD_MU`` >= 0.05: polished wet ice is about 0.05.
* ``SEED`` in [0, 2**32 - 1]: what numpy's generators take (a float 1e40 crashed the plant).
"""
from __future__ import annotations

import math
from dataclasses import dataclass


def _number(x) -> str:
    return str(x) if isinstance(x, int) else f"{x:g}"


@dataclass(frozen=True)
class Range:
    """A closed or half-open interval of a float parameter, with its unit and meaning (``lo`` may
    be -inf and ``hi`` inf: a half-line; the value itself must always be finite)."""
    lo: float
    hi: float
    unit: str = ""
    lo_open: bool = False
    hi_open: bool = False

    def __contains__(self, value) -> bool:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return False
        try:
            v = float(value)
        except OverflowError:       # an int beyond the floats (YAML reads 10**400 as one)
            return False
        return (math.isfinite(v) and (self.lo < v if self.lo_open else self.lo <= v)
                and (v < self.hi if self.hi_open else v <= self.hi))

    def text(self) -> str:
        """``[lo, hi]`` / ``(lo, hi]``, as in error messages (with the unit, if any)."""
        span = f"{'(' if self.lo_open else '['}{_number(self.lo)}, {_number(self.hi)}{')' if self.hi_open else ']'}"
        return f"{span} {self.unit}" if self.unit else span

    def requirement(self) -> str:
        """The rule as an error message states it: ``in [lo, hi] unit``, or for a half-line
        ``> lo`` / ``>= lo`` / ``< hi`` / ``<= hi`` (with the unit), ``finite`` without bounds."""
        lo, hi = math.isfinite(self.lo), math.isfinite(self.hi)
        if lo and hi:
            return f"in {self.text()}"
        if lo:
            rule = f"{'>' if self.lo_open else '>='} {_number(self.lo)}"
        elif hi:
            rule = f"{'<' if self.hi_open else '<='} {_number(self.hi)}"
        else:
            return "finite"
        return f"{rule} {self.unit}" if self.unit else rule

    def json_schema(self) -> dict:
        """The (finite) bounds as JSON Schema keywords."""
        out = {}
        if math.isfinite(self.lo):
            out["exclusiveMinimum" if self.lo_open else "minimum"] = self.lo
        if math.isfinite(self.hi):
            out["exclusiveMaximum" if self.hi_open else "maximum"] = self.hi
        return out


#: fixed integration step of the car model
INTEGRATION_STEP = Range(1e-5, 0.01, "s")
#: lockstep period T of the plant and every ECU
CONTROL_PERIOD = Range(1e-4, 0.1, "s")
#: a node's start-up wait for its graph (subscribers, publishers, the scenario's events), wall time
STARTUP_TIMEOUT = Range(0.1, 86400.0, "s")
#: the default of every node's ``startup_timeout`` parameter [s]
STARTUP_TIMEOUT_DEFAULT = 120.0
#: a lockstep node's wall-clock wait for a period's command before it goes on without it (the
#: plant's ``command_timeout``, the ABS's ``esp_command_timeout``)
COMMAND_TIMEOUT = Range(1e-3, 600.0, "s")
#: peak friction coefficient of the undamaged tyres
ROAD_MU = Range(0.05, 1.5)
#: initial forward speed of the car
INITIAL_SPEED = Range(0.0, 120.0, "m/s")
#: initial position (x or y) of the car in the map frame
INITIAL_POSITION = Range(-1e6, 1e6, "m")
#: initial heading of the car in the map frame
INITIAL_YAW = Range(-2 * math.pi, 2 * math.pi, "rad")
#: override of the car's maximum engine torque
MAX_ENGINE_TORQUE = Range(0.0, 5000.0, "N m")
#: longitudinal and lateral friction coefficient of the burst tyre
BURST_MU = Range(0.01, 1.5)
#: time from the burst to the fully deflated tyre
DEFLATION_DURATION = Range(0.0, 600.0, "s")
#: seed of the sensor noise (an integer)
SEED = Range(0, 2**32 - 1)
#: a time within a run (a pedal schedule's point, the speed holder's window)
RUN_TIME = Range(0.0, 1e6, "s")
#: a pedal position or throttle
FRACTION = Range(0.0, 1.0)
#: a gain of the driver's speed holder (kp, ki)
SPEED_HOLDER_GAIN = Range(0.0, 100.0)
#: overall steering ratio, steering-wheel angle / road-wheel angle (a car file's steering.ratio,
#: the plant node's steering_ratio)
STEERING_RATIO = Range(1.0, 40.0)
#: [rad] the largest road-wheel angle the plant takes (beyond any car's steering lock); a larger
#: command is refused by the plant node, and a steering robot's profile that would need one by the schema
MAX_ROAD_WHEEL_ANGLE = 0.8


def is_whole_multiple(a: float, b: float, tol: float = 1e-9) -> bool:
    """``a`` is n ``b`` for a whole n >= 1 (within ``tol`` of a whole n): e.g. the control period
    of the integration step."""
    n = a / b
    return n >= 1.0 - tol and abs(n - round(n)) <= tol
