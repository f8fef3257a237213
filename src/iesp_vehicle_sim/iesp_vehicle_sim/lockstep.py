"""The plant's side of the lockstep protocol, without ROS.

Sample k is at t_k = k * T. The plant publishes the sensors of sample k, then waits until every
required command stamped t_k has arrived (the driver's, the ABS's), and only then integrates
[t_k, t_k + T] and publishes sample k + 1. Arrival order and CPU load cannot change a result.

A command that has not arrived ``timeout`` seconds (wall clock) after the sample was published
triggers the fail-safe for that period:

* FAILSAFE_HOLD: the last command received on that input is held (the actuators keep their last
  position), for at most ``release_after`` control periods in a row;
* FAILSAFE_RELEASE: after that, the missing input's safe value is used (see ``SAFE``): brakes
  released and throttle closed for the ABS command; steering held, throttle closed, brake pedal
  released for the driver command.

The run goes on either way; every period that hit the timeout is counted and reported. An input
that missed a timeout is *lost* (its node killed or frozen: issue 21 item 3): the next periods do
not wait for it (the fail-safe applies at once, as above) until a command on it arrives again
(any sample's: a late one is still dropped), after which it is awaited again. So a lost ABS costs
one ``timeout``, not one per period, and a restarted one rejoins. The first period (sample 0)
waits ``first_timeout`` (the ECUs' start: loading their compiled cores), the others ``timeout``.
A command stamped for another sample than the one awaited (late, after a timeout) is dropped and
counted; a command whose values are not finite is refused by the caller before it gets here.
"""
from __future__ import annotations

from dataclasses import dataclass, field

FAILSAFE_NONE, FAILSAFE_HOLD, FAILSAFE_RELEASE = 0, 1, 2  # = iesp_msgs/PlantStatus FAILSAFE_*

#: the value used for an input once it has been missing for longer than ``release_after``
SAFE = {
    "driver": {"throttle": 0.0, "brake_pedal": 0.0, "clutch": 0.0},  # road_wheel_angle: held
    "actuators": {"brake_torque": (0.0, 0.0, 0.0, 0.0), "throttle": 0.0},
}


@dataclass
class Decision:
    """What the plant does for the current period."""

    commands: dict               # input name -> command dict actually applied
    failsafe: int = FAILSAFE_NONE
    missing: tuple = ()          # inputs that had not arrived at the timeout (or were not awaited: lost)
    lost: tuple = ()             # inputs not awaited since they missed a timeout


@dataclass
class LockstepGate:
    """Collects the commands answering sample k and decides when, and with what, to advance."""

    required: tuple = ("driver", "actuators")
    timeout: float = 1.0          # s, wall clock, per period
    release_after: int = 100      # consecutive missing periods held before RELEASE (integer: no rounding)
    initial: dict = field(default_factory=dict)  # input -> command used for HOLD before any arrived
    first_timeout: float | None = None           # s, the first period's (None: ``timeout``)

    def __post_init__(self):
        if self.first_timeout is None:
            self.first_timeout = self.timeout
        if min(self.timeout, self.first_timeout) <= 0.0 or int(self.release_after) != self.release_after \
                or self.release_after < 0:
            raise ValueError(f"timeout and first_timeout must be > 0 and release_after a whole number of periods "
                             f">= 0, got {self.timeout}, {self.first_timeout}, {self.release_after}")
        self.lost: set = set()
        self.k = None
        self._published_at = None
        self._got: dict = {}
        self._last: dict = {name: dict(self.initial.get(name, {})) for name in self.required}
        self._missing_since: dict = {name: None for name in self.required}
        self.timeouts = 0
        self.dropped = 0

    def begin(self, k: int, wall_now: float):
        """Sample k has just been published (at wall-clock time wall_now)."""
        self.k, self._published_at = k, wall_now
        self._got = {}

    def offer(self, name: str, k: int, command: dict) -> bool:
        """A command on input ``name`` answering sample k. False (and counted) if not awaited."""
        if name not in self.required:
            raise KeyError(f"unknown lockstep input {name!r}; expected one of {self.required}")
        self.lost.discard(name)     # its node answers again: awaited from now on
        if k != self.k or name in self._got:
            self.dropped += 1
            return False
        self._got[name] = command
        return True

    def ready(self) -> bool:
        """Every input that is awaited (not lost) has answered the current sample."""
        return self.k is not None and all(n in self._got or n in self.lost for n in self.required)

    def poll(self, wall_now: float) -> Decision | None:
        """The decision for this period, or None while still waiting within the timeout."""
        if self.k is None:
            return None
        if not self.ready():
            if wall_now - self._published_at < (self.first_timeout if self.k == 0 else self.timeout):
                return None
            self.timeouts += 1
            self.lost.update(n for n in self.required if n not in self._got)
        missing = tuple(n for n in self.required if n not in self._got)
        commands, failsafe = {}, FAILSAFE_HOLD if missing else FAILSAFE_NONE
        for name in self.required:
            if name in self._got:
                self._last[name] = commands[name] = self._got[name]
                self._missing_since[name] = None
                continue
            since = self._missing_since[name]
            if since is None:
                since = self._missing_since[name] = self.k
            held = dict(self._last[name])
            if self.k - since >= self.release_after:
                held.update(SAFE.get(name, {}))
                failsafe = FAILSAFE_RELEASE
            commands[name] = held
        return Decision(commands=commands, failsafe=failsafe, missing=missing, lost=tuple(sorted(self.lost)))
