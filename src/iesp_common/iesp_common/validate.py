"""Per-tick input checks shared by the ECU cores: never raise, name what was wrong."""
import math


def finite_or(value, fallback, name, flags):
    """``value`` as float if finite, else ``fallback``; appends ``'<name>_nan'`` to ``flags``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = math.nan
    if math.isfinite(v):
        return v
    flags.append(f"{name}_nan")
    return fallback


def clamp(value, lo, hi, name, flags):
    """``value`` clipped to [lo, hi]; appends ``'<name>_saturated'`` to ``flags`` if clipped."""
    if value < lo:
        flags.append(f"{name}_saturated")
        return lo
    if value > hi:
        flags.append(f"{name}_saturated")
        return hi
    return value
