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


def wheel_speeds_or_nan(values, flags):
    """Four wheel speeds as floats; if ``values`` is not four numbers, four NaN and
    ``'wheel_speeds_invalid'`` in ``flags`` (single NaN wheels are left to the speed estimator)."""
    try:
        wheels = [float(w) for w in values]
        if len(wheels) == 4:
            return wheels
    except (TypeError, ValueError):
        pass
    flags.append("wheel_speeds_invalid")
    return [math.nan] * 4
