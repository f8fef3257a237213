"""A scenario event as data: what the scenario file says, the ``/scenario/events`` message carries
and the plant's event handler (``iesp_vehicle_sim.events``) is built from.

One shape for every event type, so the path scenario file -> scenario node -> message -> plant
(and scenario -> plant in the in-process mode) is the same for all of them: a new event type adds
a plant handler (and with it its schema), no message, node or tool code. ROS-free.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .wheels import N_WHEELS, WHEEL_NAMES

#: triggers: ``at`` is a simulated time [s], or the distance travelled by the car's centre of
#: gravity since the start [m] (along the path while the car follows it)
TIME, POSITION = "time", "position"
TRIGGERS = (TIME, POSITION)


@dataclass(frozen=True)
class EventSpec:
    """One event: its ``type`` (a name of the plant's event registry), when it starts (``trigger``
    and ``at``), the wheels it acts on (FL, FR, RL, RR; all False: it acts on the body) and its
    numeric parameters in SI units (``params``: (name, value) pairs)."""
    type: str
    trigger: str
    at: float
    wheels: tuple = (False,) * N_WHEELS
    params: tuple = ()

    def __post_init__(self):
        if self.trigger not in TRIGGERS:
            raise ValueError(f"event {self.type!r}: trigger {self.trigger!r} must be one of {', '.join(TRIGGERS)}")
        if len(self.wheels) != N_WHEELS:
            raise ValueError(f"event {self.type!r}: wheels must be {N_WHEELS} flags (FL, FR, RL, RR)")

    def param(self, name: str) -> float:
        """The value of parameter ``name`` (KeyError if the event has none)."""
        for k, v in self.params:
            if k == name:
                return v
        raise KeyError(f"event {self.type!r} has no parameter {name!r}")

    @property
    def wheel_names(self) -> tuple:
        return tuple(n for n, on in zip(WHEEL_NAMES, self.wheels) if on)

    def start_time(self, t, x, y):
        """When the event starts on a run's samples (times ``t``, GC positions ``x``, ``y``): a
        time trigger at its time; a position trigger at the first sample at which the distance
        travelled (summed from sample to sample) reaches ``at``; None if the run ends first."""
        if self.trigger == TIME:
            return self.at if len(t) and self.at <= t[-1] + 1e-9 else None
        s = 0.0
        for k in range(1, len(t)):
            s += math.hypot(x[k] - x[k - 1], y[k] - y[k - 1])
            if s >= self.at:
                return float(t[k])
        return None

    def label(self) -> str:
        """A short text for plots and logs: ``burst RR at 6 s``."""
        unit = "s" if self.trigger == TIME else "m"
        where = f" {'+'.join(self.wheel_names)}" if any(self.wheels) else ""
        return f"{self.type}{where} at {self.at:g} {unit}"


def events_from(msg) -> tuple:
    """The ``EventSpec`` of each item of an ``iesp_msgs/ScenarioEvents`` message (rclpy's or one
    decoded from a bag); ValueError naming the item and field of a malformed one (names and values
    of unequal length, a NaN, an unknown trigger). The parameters' ranges are the plant's event
    handlers' to check."""
    out = []
    for i, ev in enumerate(msg.events):
        where = f"events[{i}] ({ev.type!r})"
        triggers = {ev.TRIGGER_TIME: TIME, ev.TRIGGER_POSITION: POSITION}
        if ev.trigger not in triggers:
            raise ValueError(f"{where}: field 'trigger' = {ev.trigger}: must be {ev.TRIGGER_TIME} (time) or "
                             f"{ev.TRIGGER_POSITION} (position)")
        if len(ev.names) != len(ev.values):
            raise ValueError(f"{where}: fields 'names' and 'values' have {len(ev.names)} and {len(ev.values)} items")
        values = [float(v) for v in ev.values]
        for name, v in (("at", float(ev.at)), *zip((f"values[{j}] ({n})" for j, n in enumerate(ev.names)), values)):
            if not math.isfinite(v):
                raise ValueError(f"{where}: field '{name}' = {v!r}: must be finite")
        if len(set(ev.names)) != len(ev.names):
            raise ValueError(f"{where}: field 'names' = {list(ev.names)!r}: a parameter is named twice")
        out.append(EventSpec(ev.type, triggers[ev.trigger], float(ev.at), tuple(bool(w) for w in ev.wheels),
                             tuple(zip(ev.names, values))))
    return tuple(out)
