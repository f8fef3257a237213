"""FMVSS No. 126 (UN GTR 8, UN R140, ISO 19365) scoring, as pure functions of sampled signals.

Everything here takes numpy arrays sampled at the times ``t`` (s; uniform step) and returns numbers:
no simulation, no ROS, so the scoring is tested on synthetic signals whose answers are known
(``tests/unit/test_fmvss126.py``). SI inside: angles rad, yaw rate rad/s, acceleration m/s^2,
displacement m; ISO 8855 signs (+ = to the left). ``direction`` d = +1 when the first steer is to
the left (counter-clockwise), -1 to the right: the functions multiply the signals by d, so the
first lobe of the steer is positive whichever the direction.

The regulation's definitions (FMVSS 126 S6-S7, NHTSA TP-126; the figures in
shared/reference/anchors.md, "Regulatory ESC test"):

* filters: steering-wheel angle 10 Hz, yaw rate and lateral acceleration 6 Hz, "12-pole phaseless
  Butterworth": a 6th-order Butterworth low-pass run forward and backward (:func:`phaseless_lowpass`,
  as scipy's ``filtfilt``: odd extension at both ends, steady-state initial conditions);
* zeroing: each signal less its mean over a range before the steer (:func:`zeroed`); the lateral
  acceleration corrected for the body's roll first (:func:`roll_corrected`);
* beginning of steer (BOS): the first instant the filtered, zeroed steering-wheel angle reaches
  5 deg in the direction of the first steer (:func:`beginning_of_steer`);
* completion of steer (COS): the instant it returns to zero after the dwell's peak
  (:func:`completion_of_steer`);
* the first yaw-rate peak after the steering reversal, psi_dot_peak (:func:`yaw_rate_peak`);
* yaw-rate ratios psi_dot(COS + 1.000 s) / psi_dot_peak <= 35 % and psi_dot(COS + 1.750 s) /
  psi_dot_peak <= 20 % (lateral stability, every run of the series);
* lateral displacement of the centre of gravity at BOS + 1.07 s, the double integral of the
  filtered, zeroed lateral acceleration from BOS, >= 1.83 m for vehicles up to 3500 kg
  (responsiveness, runs at a commanded amplitude of 5A or more) (:func:`lateral_displacement`);
* A: the steering-wheel angle at 0.3 g of the slowly increasing steer, by a linear regression of
  the angle on the lateral acceleration (TP-126's data window 0.1 g to 0.375 g) (:func:`steering_at`);
* the series: 1.5A, 2A, ... in steps of 0.5A up to the greater of 6.5A and 270 deg, at most
  300 deg (:func:`series_amplitudes`).

The step steer's metrics (ISO 7401) are ``iesp_scenario.step_steer``, which uses this module's
:func:`crossing` and :class:`ScoringError`.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy import signal as _signal

#: [m/s^2] standard gravity (the regulation's g)
G = 9.80665
#: [Hz] cut-off of the steering-wheel angle's filter
STEERING_FILTER_HZ = 10.0
#: [Hz] cut-off of the yaw rate's and the lateral acceleration's filter
MOTION_FILTER_HZ = 6.0
#: order of the Butterworth design run forward and backward ("12-pole phaseless")
FILTER_ORDER = 6
#: [rad] the steering-wheel angle that marks the beginning of steer
BOS_ANGLE = math.radians(5.0)
#: [s] after COS, the instants of the two yaw-rate ratios, and their limits
RATIO_TIMES = (1.000, 1.750)
RATIO_LIMITS = (0.35, 0.20)
#: [s] after BOS, the instant of the lateral displacement, and its minimum [m] (GVWR <= 3500 kg)
DISPLACEMENT_TIME = 1.07
DISPLACEMENT_MIN = 1.83
#: the displacement is judged on runs at this many A or more
DISPLACEMENT_FROM_A = 5.0
#: [m/s^2] the lateral acceleration that defines A, and the regression's data window
A_ACCELERATION = 0.3 * G
REGRESSION_WINDOW = (0.1 * G, 0.375 * G)
#: [rad] the series' final amplitude: the greater of 6.5A and 270 deg, at most 300 deg
SERIES_LAST_A = 6.5
SERIES_FLOOR = math.radians(270.0)
SERIES_CAP = math.radians(300.0)


class ScoringError(ValueError):
    """A signal the definitions cannot be applied to (no beginning of steer, no return to zero, ...)."""


# ------------------------------------------------------------------------------ filters

def phaseless_lowpass(x, fs: float, cutoff: float, order: int = FILTER_ORDER) -> np.ndarray:
    """``x`` low-passed by a Butterworth filter of ``order`` at ``cutoff`` Hz (sample rate ``fs``)
    run forward then backward (zero phase, twice the order), as ``scipy.signal.filtfilt`` does:
    the signal extended at both ends by its odd reflection about the end values (3 times the
    transfer function's length, order + 1), each pass started in the steady state of its first value.
    Second-order sections (numerically sound at low cut-offs)."""
    x = np.asarray(x, dtype=float)
    sos = _signal.butter(order, cutoff / (0.5 * fs), output="sos")
    pad = 3 * (order + 1)          # filtfilt's default for the (b, a) form of the same design
    if x.size <= pad:
        raise ScoringError(f"{x.size} samples: the filter needs more than {pad}")
    ext = np.concatenate((2.0 * x[0] - x[pad:0:-1], x, 2.0 * x[-1] - x[-2:-pad - 2:-1]))
    zi = _signal.sosfilt_zi(sos)
    y, _ = _signal.sosfilt(sos, ext, zi=zi * ext[0])
    y, _ = _signal.sosfilt(sos, y[::-1], zi=zi * y[-1])
    return y[::-1][pad:-pad]


def zeroed(t, x, t_end: float) -> np.ndarray:
    """``x`` less its mean over the samples before ``t_end`` (the regulation's zeroing range; the
    whole signal is kept if there are none)."""
    x = np.asarray(x, dtype=float)
    before = np.asarray(t) < t_end
    return x - x[before].mean() if before.any() else x.copy()


def roll_corrected(ay, az, roll) -> np.ndarray:
    """m/s^2, the lateral acceleration of the CG in the horizontal plane from the accelerometer's
    body-frame ``ay`` and ``az`` (specific forces) and the roll angle ``roll`` (rad, ISO 8855):
    ay cos(roll) - az sin(roll) (the regulation's roll correction of the measured channel: a rolled
    body at rest reads ay = g sin(roll), corrected 0)."""
    roll = np.asarray(roll, dtype=float)
    return np.asarray(ay, dtype=float) * np.cos(roll) - np.asarray(az, dtype=float) * np.sin(roll)


def sample_rate(t) -> float:
    """Hz, of uniformly sampled times ``t``."""
    t = np.asarray(t, dtype=float)
    return (t.size - 1) / (t[-1] - t[0])


# ------------------------------------------------------------------------------ instants and values

def crossing(t, x, level: float, after: float = -math.inf) -> float:
    """s, the first instant at or after ``after`` where ``x`` reaches ``level`` from below
    (linear interpolation between samples); ScoringError if it never does."""
    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    idx = np.nonzero((t >= after) & (x >= level))[0]
    if idx.size == 0:
        raise ScoringError(f"the signal never reaches {level:g} after t = {after:g} s")
    i = idx[0]
    if i == 0 or t[i - 1] < after or x[i - 1] >= level:
        return float(t[i])
    return float(t[i - 1] + (level - x[i - 1]) / (x[i] - x[i - 1]) * (t[i] - t[i - 1]))


def value_at(t, x, ti: float) -> float:
    """``x`` at the instant ``ti`` (linear interpolation); ScoringError outside the samples."""
    t = np.asarray(t, dtype=float)
    if not t[0] <= ti <= t[-1]:
        raise ScoringError(f"t = {ti:g} s is outside the run ({t[0]:g} to {t[-1]:g} s)")
    return float(np.interp(ti, t, x))


def beginning_of_steer(t, swa, direction: float = 1.0) -> float:
    """s, BOS: the first instant the steering-wheel angle ``swa`` (rad; filtered, zeroed) reaches
    5 deg in the first steer's ``direction``."""
    return crossing(t, direction * np.asarray(swa, dtype=float), BOS_ANGLE)


def completion_of_steer(t, swa, direction: float = 1.0, bos: float | None = None) -> float:
    """s, COS: the instant the steering-wheel angle returns to zero after the steer's second
    (reversed) peak, the last extreme of the reversed lobe after BOS."""
    t, u = np.asarray(t, dtype=float), direction * np.asarray(swa, dtype=float)
    bos = beginning_of_steer(t, swa, direction) if bos is None else bos
    reversal = crossing(t, -u, 0.0, after=bos)           # the first lobe's end
    lobe = (t >= reversal)
    peak = t[lobe][np.argmin(u[lobe])]
    return crossing(t, u, 0.0, after=peak)


def yaw_rate_peak(t, yaw_rate, swa, direction: float = 1.0, bos: float | None = None) -> tuple:
    """(s, rad/s): the instant and the value of the first local peak of the yaw rate produced by
    the steering reversal (after the steering-wheel angle crosses zero after BOS), in the
    reversed direction: a positive number (the yaw rate times -direction); the largest value to
    the end when it has no local peak (a car still turning away, spinning)."""
    t, u = np.asarray(t, dtype=float), direction * np.asarray(swa, dtype=float)
    r = -direction * np.asarray(yaw_rate, dtype=float)
    bos = beginning_of_steer(t, swa, direction) if bos is None else bos
    after = np.nonzero(t >= crossing(t, -u, 0.0, after=bos))[0]
    seg = r[after]
    peaks = np.nonzero((seg[1:-1] > 0.0) & (seg[1:-1] >= seg[:-2]) & (seg[1:-1] > seg[2:]))[0] + 1
    i = peaks[0] if peaks.size else int(np.argmax(seg))
    if not seg[i] > 0.0:
        raise ScoringError("no yaw rate in the reversed direction after the steering reversal")
    return float(t[after[i]]), float(seg[i])


def yaw_rate_ratios(t, yaw_rate, direction: float, cos: float, peak: float) -> tuple:
    """(psi_dot(COS + 1.000 s), psi_dot(COS + 1.750 s)) / psi_dot_peak, the yaw rate taken in the
    reversed direction like ``peak`` (:func:`yaw_rate_peak`)."""
    r = -direction * np.asarray(yaw_rate, dtype=float)
    return tuple(value_at(t, r, cos + dt) / peak for dt in RATIO_TIMES)


def lateral_displacement(t, ay, bos: float, duration: float = DISPLACEMENT_TIME) -> float:
    """m, the double integral of the lateral acceleration ``ay`` (m/s^2, filtered and zeroed)
    from ``bos`` to ``bos + duration``, starting at rest (the CG's lateral displacement from its
    straight path, the regulation's measure), integrated exactly for the acceleration linear
    between samples, both ends interpolated (:func:`double_integral`)."""
    t, ay = np.asarray(t, dtype=float), np.asarray(ay, dtype=float)
    end = bos + duration
    if not (t[0] <= bos and end <= t[-1]):
        raise ScoringError(f"[{bos:g}, {end:g}] s is outside the run ({t[0]:g} to {t[-1]:g} s)")
    inner = (t > bos) & (t < end)
    tt = np.concatenate(([bos], t[inner], [end]))
    return float(double_integral(tt, np.interp(tt, t, ay))[-1])


def double_integral(t, a) -> np.ndarray:
    """m, the displacement at each of the instants ``t`` (s, increasing) of a body at rest at t[0]
    whose acceleration is ``a`` (m/s^2) linear between them (exact): per step h,
    v += h (a0 + a1) / 2, y += h v0 + h^2 (2 a0 + a1) / 6."""
    t, a = np.asarray(t, dtype=float), np.asarray(a, dtype=float)
    h = np.diff(t)
    v = np.concatenate(([0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * h)))
    return np.concatenate(([0.0], np.cumsum(h * v[:-1] + h * h * (2.0 * a[:-1] + a[1:]) / 6.0)))


def steering_at(swa, ay, acceleration: float = A_ACCELERATION, window=REGRESSION_WINDOW) -> float:
    """rad, the steering-wheel angle at ``acceleration`` (m/s^2; A at 0.3 g) of a slowly increasing
    steer, by the least-squares line of |swa| on |ay| over the samples with |ay| in ``window``."""
    swa, ay = np.abs(np.asarray(swa, dtype=float)), np.abs(np.asarray(ay, dtype=float))
    sel = (ay >= window[0]) & (ay <= window[1])
    if sel.sum() < 2 or np.ptp(ay[sel]) == 0.0:
        raise ScoringError(f"the lateral acceleration never spans the regression window "
                           f"{window[0] / G:g}-{window[1] / G:g} g (max {ay.max() / G:.3f} g)")
    slope, intercept = np.polyfit(ay[sel], swa[sel], 1)
    return float(slope * acceleration + intercept)


def series_amplitudes(a: float) -> list:
    """rad, the sine-with-dwell amplitudes for A = ``a`` (rad): 1.5A, 2A, ... in 0.5A steps while
    below the final amplitude, then the final one: the greater of 6.5A and 270 deg, at most 300 deg."""
    if not a > 0.0:
        raise ScoringError(f"A = {a!r} rad: must be > 0")
    last = min(max(SERIES_LAST_A * a, SERIES_FLOOR), SERIES_CAP)
    out, k = [], 3
    while k * 0.5 * a < last - 1e-9:
        out.append(k * 0.5 * a)
        k += 1
    return out + [last]


# ------------------------------------------------------------------------------ one run

@dataclass(frozen=True)
class SineWithDwellScore:
    """The scoring of one sine-with-dwell run (SI; ``amplitude`` the commanded A of the run)."""
    amplitude: float               # rad, steering-wheel
    direction: float               # +1 left, -1 right
    bos: float                     # s
    cos: float                     # s
    peak_time: float               # s
    peak_yaw_rate: float           # rad/s (in the reversed direction)
    ratio_1000: float              # psi_dot(COS + 1.000) / peak
    ratio_1750: float              # psi_dot(COS + 1.750) / peak
    displacement: float            # m, at BOS + 1.07 s, in the first steer's direction
    judged_displacement: bool      # the run is at 5A or more
    pass_1000: bool
    pass_1750: bool
    pass_displacement: bool | None  # None: not judged on this run

    @property
    def passed(self) -> bool:
        return self.pass_1000 and self.pass_1750 and self.pass_displacement is not False

    def as_dict(self) -> dict:
        return {**asdict(self), "passed": self.passed}


def filtered_signals(t, swa, yaw_rate, ay, zero_before: float) -> tuple:
    """(swa, yaw_rate, ay) filtered (10 / 6 / 6 Hz, phaseless) and zeroed over the samples before
    ``zero_before`` (s): the regulation's processing of the measured channels."""
    fs = sample_rate(t)
    return (zeroed(t, phaseless_lowpass(swa, fs, STEERING_FILTER_HZ), zero_before),
            zeroed(t, phaseless_lowpass(yaw_rate, fs, MOTION_FILTER_HZ), zero_before),
            zeroed(t, phaseless_lowpass(ay, fs, MOTION_FILTER_HZ), zero_before))


def score_sine_with_dwell(t, swa, yaw_rate, ay, direction: float, amplitude: float, a: float,
                          zero_before: float) -> SineWithDwellScore:
    """The FMVSS 126 scoring of one run from its raw channels (``swa`` steering-wheel angle rad,
    ``yaw_rate`` rad/s, ``ay`` lateral acceleration m/s^2, sampled at ``t``): filtered and zeroed
    (:func:`filtered_signals`), BOS, COS, the yaw-rate peak and ratios, the displacement (judged
    when ``amplitude`` >= 5 ``a``)."""
    t = np.asarray(t, dtype=float)
    swa_f, r_f, ay_f = filtered_signals(t, swa, yaw_rate, ay, zero_before)
    bos = beginning_of_steer(t, swa_f, direction)
    cos = completion_of_steer(t, swa_f, direction, bos)
    t_pk, pk = yaw_rate_peak(t, r_f, swa_f, direction, bos)
    r1, r2 = yaw_rate_ratios(t, r_f, direction, cos, pk)
    disp = direction * lateral_displacement(t, ay_f, bos)
    judged = amplitude >= DISPLACEMENT_FROM_A * a - 1e-9
    return SineWithDwellScore(amplitude=amplitude, direction=direction, bos=bos, cos=cos, peak_time=t_pk,
                              peak_yaw_rate=pk, ratio_1000=r1, ratio_1750=r2, displacement=disp,
                              judged_displacement=judged, pass_1000=r1 <= RATIO_LIMITS[0],
                              pass_1750=r2 <= RATIO_LIMITS[1],
                              pass_displacement=(disp >= DISPLACEMENT_MIN) if judged else None)

