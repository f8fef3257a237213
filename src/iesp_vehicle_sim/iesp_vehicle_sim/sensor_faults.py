"""Sensor faults as scenario events: an offset, a drift, a stuck value, a gain error, added noise or
a dropout of one sensor of the ESP cluster, from a trigger (time or position, as every event) for
a duration.

Each fault type is an event type (``events.event_type``) whose handler is a ``SensorFault``: the
scenario schema, the ``/scenario/events`` message and the plant's event table carry it as any
other event. It leaves the car's forces alone (its kernel writes nothing: the event table only
records when it starts) and acts in the plant's sensor model instead
(``sensors.SensorModel.measure``), on the measured value of its sensor at each sample: the plant
node publishes the faulty value and the in-process mode hands the same value to the ECUs, so
graph and in-process runs stay equal to the last bit.

Window: a fault acts on the samples at times t with t0 <= t < t0 + duration (t0: the trigger's
time, or for a position trigger the first evaluation of the plant at which the distance was
reached; both ends with a tolerance of 1 ns, far below any integration step, so that a window
written in decimal seconds holds the samples it says); before and after, the sensor reads
normally. Faults on the same sensor act in the order of the scenario's events, each on the
output of the ones before it (a plant noise setting, ``SensorNoise``, comes first).

A new sensor fault type: one ``SensorFault`` subclass with its parameters (``PARAMS``, with the
sensor and the duration of ``COMMON``) and ``corrupt``, registered with ``@event_type``.
"""
from __future__ import annotations

import math

from numba import njit

from iesp_common.events import TIME
from iesp_common.limits import Range

from .events import NO_WHEEL, Choice, Event, Param, event_type

#: the sensors a fault can act on, in the order of the channels (``channels``); wheel order FL FR RL RR
SENSORS = ("yaw_rate", "ax", "ay", "wheel_speed_FL", "wheel_speed_FR", "wheel_speed_RL", "wheel_speed_RR",
           "steering_angle")
#: the SI unit of each sensor (steering_angle: the road-wheel angle; /vehicle/steering's
#: steering-wheel angle is it times the steering ratio, so it carries the same fault)
UNITS = ("rad/s", "m/s^2", "m/s^2", "rad/s", "rad/s", "rad/s", "rad/s", "rad")
#: what a dropped-out sensor reads
READINGS = ("nan", "zero")
#: [s] tolerance of a window's ends (sample times are whole multiples of the integration step)
EDGE = 1e-9

#: a value in the sensor's own unit (rad/s, m/s^2 or rad), and the same per second
SIGNAL = Range(-1e4, 1e4)
SIGNAL_RATE = Range(-1e4, 1e4)
_UNIT = "the sensor's unit: rad/s (yaw_rate, wheel speeds), m/s^2 (ax, ay), rad (steering_angle)"


def channels(s) -> list:
    """The sensor values of a ``model.Sensors`` in ``SENSORS`` order."""
    w = s.wheel_speeds
    return [s.yaw_rate, s.ax, s.ay, w[0], w[1], w[2], w[3], s.road_wheel_angle]


def with_channels(s, v):
    """``s`` with the values ``v`` (``SENSORS`` order)."""
    return s._replace(yaw_rate=v[0], ax=v[1], ay=v[2], wheel_speeds=(v[3], v[4], v[5], v[6]), road_wheel_angle=v[7])


@njit(cache=True)
def no_force(p, t0, s0, t, s, env):
    """A sensor fault's kernel: it imposes nothing on the car (the table records its start)."""
    return


class SensorFault(Event):
    """Base of the sensor faults: the sensor, the duration, the window; ``corrupt`` is the fault."""
    WHEELS = NO_WHEEL
    KERNEL = no_force
    COMMON = {
        "sensor": Choice(SENSORS, "the faulty sensor: " + ", ".join(SENSORS)),
        "duration": Param(Range(0.0, 1e6, "s", lo_open=True), "how long the fault lasts from its start"),
    }
    #: the fault takes one standard normal deviate per sample it acts on (from the sensor model's
    #: generator of this event, seeded with the scenario's seed)
    DRAWS = False

    def bind(self, vehicle):
        self.channel = int(self.p["sensor"])
        self.sensor = SENSORS[self.channel]
        self.unit = UNITS[self.channel]
        self.duration = self.p["duration"]
        return None

    def window(self, t: float, started):
        """Where sample time ``t`` lies: (-1, None) before the start, (0, tau) in the window
        (tau = t - t0), (1, None) after it. ``started``: the event table's start time (None: not
        started; read only for a position trigger)."""
        if self.trigger == TIME:
            t0 = self.at
            if t < t0 - EDGE:
                return -1, None
        elif started is None:
            return -1, None
        else:
            t0 = started
        tau = t - t0
        return (0, tau) if tau < self.duration - EDGE else (1, None)

    def corrupt(self, x: float, tau: float, held: float, e: float) -> float:
        """The faulty reading of input ``x`` at ``tau`` s into the window; ``held``: the input at
        the last sample before the window (the first sample's own, for a window from sample 0);
        ``e``: a standard normal deviate (``DRAWS``; else 0)."""
        raise NotImplementedError


def _params(**own):
    return {"sensor": SensorFault.COMMON["sensor"], **own, "duration": SensorFault.COMMON["duration"]}


@event_type("sensor_offset")
class SensorOffset(SensorFault):
    """A sensor offset: the reading is the true value plus ``offset`` (an uncompensated zero
    error, e.g. a yaw-rate sensor's bias of a few deg/s)."""
    PARAMS = _params(offset=Param(SIGNAL, "added to the reading, in " + _UNIT))

    def corrupt(self, x, tau, held, e):
        return x + self.p["offset"]


@event_type("sensor_drift")
class SensorDrift(SensorFault):
    """A sensor drift: the reading is the true value plus ``rate`` times the time since the fault's
    start (a ramp from 0; a temperature drift), and back to the true value after the duration."""
    PARAMS = _params(rate=Param(SIGNAL_RATE, "the offset's growth per second, in " + _UNIT + " per s"))

    def corrupt(self, x, tau, held, e):
        return x + self.p["rate"] * tau


@event_type("sensor_stuck")
class SensorStuck(SensorFault):
    """A stuck sensor: the reading holds the value of the last sample before the fault's start
    (a frozen signal), whatever the car does, until the duration has passed."""
    PARAMS = _params()

    def corrupt(self, x, tau, held, e):
        return held


@event_type("sensor_gain")
class SensorGain(SensorFault):
    """A gain error: the reading is ``gain`` times the true value (1.05: reads 5 % high; -1: a
    sensor mounted the wrong way round)."""
    PARAMS = _params(gain=Param(Range(-100.0, 100.0, "1"), "factor on the reading (1: no error)"))

    def corrupt(self, x, tau, held, e):
        return x * self.p["gain"]


@event_type("sensor_noise")
class SensorNoiseFault(SensorFault):
    """Added noise: white Gaussian noise of standard deviation ``std`` on the reading, one deviate
    per sample from a generator of this event seeded with the scenario's ``seed`` (the same run
    gives the same noise, in the graph and in-process)."""
    PARAMS = _params(std=Param(Range(0.0, 1e4), "standard deviation of the added noise, in " + _UNIT))
    DRAWS = True

    def corrupt(self, x, tau, held, e):
        return x + self.p["std"] * e


@event_type("sensor_dropout")
class SensorDropout(SensorFault):
    """A dropout: the sensor's signal is lost. ``reads: nan``: the message field is NaN (the
    ECUs' invalid-input handling applies); ``reads: zero``: it reads 0 (a wheel-speed sensor's
    open circuit: no pulses, 0 rad/s)."""
    PARAMS = _params(reads=Choice(READINGS, "what the lost signal reads: nan (message field NaN) or zero "
                                  "(0 in the sensor's unit: a wheel-speed sensor's open circuit)", "nan"))

    def corrupt(self, x, tau, held, e):
        return math.nan if self.p["reads"] == 0.0 else 0.0
