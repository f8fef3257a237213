"""Fill any ROS 2 message with varied, deterministic values (for round-trip tests)."""
import importlib
import random

from rosidl_parser.definition import (AbstractNestedType, AbstractSequence, AbstractString, Array,
                                      BasicType, NamespacedType)

_INT_RANGES = {"int8": (-128, 127), "uint8": (0, 255), "char": (0, 255), "octet": (0, 255),
               "int16": (-2**15, 2**15 - 1), "uint16": (0, 2**16 - 1), "int32": (-2**31, 2**31 - 1),
               "uint32": (0, 2**32 - 1), "int64": (-2**63, 2**63 - 1), "uint64": (0, 2**64 - 1)}


def _value(slot, rng: random.Random):
    if isinstance(slot, BasicType):
        t = slot.typename
        if t in ("float", "double"):
            return rng.uniform(-1e3, 1e3) if t == "double" else float(rng.randint(-1000, 1000)) / 8
        if t == "boolean":
            return rng.random() < 0.5
        lo, hi = _INT_RANGES[t]
        return rng.randint(lo, hi)
    if isinstance(slot, AbstractString):
        return "".join(rng.choice("abcdefghij_XYZ019") for _ in range(rng.randint(0, 12)))
    if isinstance(slot, NamespacedType):
        *pkg, name = slot.namespaced_name()  # e.g. ('std_msgs', 'msg', 'Header')
        return fill(getattr(importlib.import_module(".".join(pkg)), name)(), rng)
    if isinstance(slot, AbstractNestedType):
        n = slot.size if isinstance(slot, Array) else rng.randint(0, 5)
        if isinstance(slot, AbstractSequence) and getattr(slot, "maximum_size", None):
            n = min(n, slot.maximum_size)
        return [_value(slot.value_type, rng) for _ in range(n)]
    raise TypeError(f"unsupported slot type {slot!r}")


def fill(msg, rng: random.Random):
    """Set every field of msg (recursively) to a random value; returns msg."""
    for name, slot in zip(msg.get_fields_and_field_types(), msg.SLOT_TYPES):
        if name == "nanosec":
            setattr(msg, name, rng.randint(0, 999_999_999))
            continue
        setattr(msg, name, _value(slot, rng))
    return msg
