"""Shared pieces of the property-based (Hypothesis) fuzz tests, ``tests/unit/test_fuzz_*.py``.

The Hypothesis settings profile is registered and loaded by ``tests/conftest.py``: ``ci`` (the
default) is deterministic (``derandomize=True``: the same cases on every run and machine) and writes
no example database (``database=None``: nothing is written into the repository); no deadline (a
case's wall time is not a property: the first call of a core compiles or loads it). A longer local
search: ``HYPOTHESIS_PROFILE=long`` (ten times the cases, random, still no database).

Each fuzz test's budget is ``examples(n)``; every case a test body runs is counted by the
``@counted`` decorator, and the conftest's terminal summary prints the counts per test and their
total (``hypothesis cases: ...``), which the issue asks to be at least 10,000 in CI.
"""
import functools
import math
import os
from collections import Counter

from hypothesis import settings, strategies as st

PROFILES = {"ci": 1, "long": 10}
PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "ci")
#: cases per test = its budget times this (1 in CI)
SCALE = PROFILES.get(PROFILE, 1)

#: test node name -> cases its body ran (the conftest prints them)
CASES: Counter = Counter()


def register_profiles():
    settings.register_profile("ci", derandomize=True, database=None, deadline=None, print_blob=True)
    settings.register_profile("long", derandomize=False, database=None, deadline=None, print_blob=True)
    settings.load_profile(PROFILE if PROFILE in PROFILES else "ci")


def examples(n: int) -> settings:
    """The settings of a fuzz test that runs ``n`` cases in CI (``n * SCALE`` in general)."""
    return settings(max_examples=n * SCALE)


def counted(fn):
    """Count each case the test body runs under its name (in ``CASES``)."""
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        CASES[fn.__module__.rsplit(".", 1)[-1] + "::" + fn.__name__] += 1
        return fn(*args, **kwargs)
    return wrapper


#: any float: NaN, +-inf, +-0, subnormals, huge, and everything between (Hypothesis favours the
#: edges), plus a few physically plausible magnitudes so that the cores' normal branches run too
ANY_FLOAT = st.one_of(st.floats(), st.floats(-1e3, 1e3), st.sampled_from([math.nan, math.inf, -math.inf, 1e308,
                                                                           -1e308, 5e-324, 0.0, -0.0]))


def finite(x) -> bool:
    return isinstance(x, float) and math.isfinite(x)
