"""Per-tick input checks shared by the ECU cores: never raise, name what was wrong.

The cores are compiled with numba, so a flag is a code in a flag buffer ``F`` (int64: ``F[0]``
the count, then (code, argument) pairs, in the order the checks ran); each ECU names its codes
in a :class:`FlagTable`, which turns a buffer into the flag strings of its diagnostics.
"""
import math

from numba import njit
import numpy as np

N_FLAGS_MAX = 64


def flag_buffer():
    """An empty flag buffer."""
    return np.zeros(1 + 2 * N_FLAGS_MAX, dtype=np.int64)


@njit(cache=True)
def push_flag(F, code, arg):
    """Append flag ``code`` with ``arg`` to the buffer (a full buffer drops it)."""
    n = F[0]
    if n < N_FLAGS_MAX:
        F[1 + 2 * n] = code
        F[2 + 2 * n] = arg
        F[0] = n + 1


@njit(cache=True)
def finite_or(value, fallback, F, code):
    """``value`` if finite, else ``fallback`` and flag ``code`` (``'<name>_nan'``)."""
    if math.isfinite(value):
        return value
    push_flag(F, code, 0)
    return fallback


@njit(cache=True)
def clamp(value, lo, hi, F, code):
    """``value`` clipped to [lo, hi]; flag ``code`` (``'<name>_saturated'``) if clipped."""
    if value < lo:
        push_flag(F, code, 0)
        return lo
    if value > hi:
        push_flag(F, code, 0)
        return hi
    return value


def as_float(value):
    """``float(value)``, NaN where that fails (the checks then flag it as a NaN)."""
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def wheel_speeds(values):
    """``(four floats, True)``, or ``(four NaN, False)`` if ``values`` is not four numbers
    (single NaN wheels are left to the speed estimator)."""
    try:
        w = tuple(map(float, values))
        if len(w) == 4:
            return w, True
    except (TypeError, ValueError):
        pass
    return (math.nan,) * 4, False


class FlagTable:
    """The names of an ECU's flag codes: ``texts[code]``, its ``{}`` replaced by ``arg(code, a)``
    (default: the argument ``a`` itself)."""

    #: the most flag sets remembered (a period's flags are usually one of a few sets)
    CACHE_MAX = 4096

    def __init__(self, texts, arg=None):
        self.texts = tuple(texts)
        self.arg = arg or (lambda code, a: a)
        self._cache = {}

    def as_tuple(self, F, start=0):
        """The flag strings of buffer ``F`` from its entry ``start`` on (a tuple); the strings of
        a set of (code, argument) pairs are built once and remembered."""
        n = int(F[0])
        if n <= start:
            return ()
        key = tuple(F[1 + 2 * start:1 + 2 * n].tolist())
        out = self._cache.get(key)
        if out is None:
            if len(self._cache) >= self.CACHE_MAX:
                self._cache.clear()
            out = self._cache[key] = tuple(self.texts[c].format(self.arg(c, a)) for c, a in zip(key[::2], key[1::2]))
        return out

    def strings(self, F, start=0):
        """The flag strings of buffer ``F`` from its entry ``start`` on (a new list)."""
        return list(self.as_tuple(F, start))
