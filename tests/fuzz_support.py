"""Shared pieces of the property-based (Hypothesis) fuzz tests, ``tests/unit/test_fuzz_*.py``.

The Hypothesis settings profile is registered and loaded by ``tests/conftest.py``: ``ci`` (the
default) is deterministic (``derandomize=True``: the same cases on every run and machine) and writes
no example database (``database=None``: nothing is written into the repository); no deadline (a
case's wall time is not a property: the first call of a core compiles or loads it); Hypothesis's
own cache goes to the temporary directory (``register_profiles``). A longer local
search: ``HYPOTHESIS_PROFILE=long`` (ten times the cases, random, still no database).

Each fuzz test's budget is ``examples(n)``; every case a test body runs is counted by the
``@counted`` decorator, and the conftest's terminal summary prints the counts per test and their
total (``hypothesis cases: ...``), which the issue asks to be at least 10,000 in CI.
"""
import functools
import math
import os
import re
import tempfile
from collections import Counter
from pathlib import Path

from hypothesis import settings, strategies as st
from hypothesis.configuration import set_hypothesis_home_dir

PROFILES = {"ci": 1, "long": 10}
PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "ci")
#: cases per test = its budget times this (1 in CI)
SCALE = PROFILES.get(PROFILE, 1)

#: test node name -> cases its body ran (the conftest prints them)
CASES: Counter = Counter()


def register_profiles():
    """The profiles, the one of ``HYPOTHESIS_PROFILE`` loaded; Hypothesis's own files (its cache of
    the constants in the code under test: even without a database it writes one) go to
    ``$TMPDIR/iesp-hypothesis`` (or ``HYPOTHESIS_STORAGE_DIRECTORY``), not into the working tree."""
    if not os.environ.get("HYPOTHESIS_STORAGE_DIRECTORY"):
        set_hypothesis_home_dir(Path(tempfile.gettempdir()) / "iesp-hypothesis")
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


# ------------------------------------------------------------------ YAML data and its mutations

#: every scalar PyYAML's safe loader can produce (bytes from !!binary, dates, sets from !!set), with
#: the floats above and short or numeric-looking text (an integer beyond Python's 4300-digit str
#: limit cannot come out of the loader, which fails on it: ``mutated_text``'s digit runs try that)
YAML_SCALARS = st.one_of(
    st.none(), st.booleans(), st.integers(), st.sampled_from([2 ** 64, -(2 ** 63) - 1, 10 ** 400]),
    ANY_FLOAT, st.text(max_size=12), st.sampled_from(["", "nan", ".inf", "1e999", "0x10", "RR", "iesp", "none", "~",
                                                      "../../etc/passwd", "a" * 200, "b" * 300, "\x00", "\u202e", "null"]),
    st.binary(max_size=8), st.dates(), st.datetimes())
YAML_KEYS = st.one_of(st.text(max_size=12), st.integers(-3, 3), st.none(), st.booleans(), st.floats(allow_nan=False),
                      st.dates())
YAML_VALUES = st.recursive(
    YAML_SCALARS,
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(YAML_KEYS, inner, max_size=4),
                            st.sets(st.text(max_size=4), max_size=3)),
    max_leaves=12)


def tree_paths(node, path=()):
    """Every path (a tuple of keys and list indexes) into a YAML tree, the root's () first."""
    yield path
    if isinstance(node, dict):
        for k, v in node.items():
            yield from tree_paths(v, path + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from tree_paths(v, path + (i,))


def _parent(tree, path):
    for k in path[:-1]:
        tree = tree[k]
    return tree


@st.composite
def mutated(draw, base, extra_keys=(), n_max=3):
    """A deep copy of the YAML tree ``base`` with 1 to ``n_max`` mutations, each at a node drawn from
    the tree as it is then: replaced by an arbitrary YAML value, deleted, given a new key (one of
    ``extra_keys`` or an arbitrary one) with an arbitrary value, or (a list) given an extra item."""
    import copy
    tree = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, n_max))):
        paths = list(tree_paths(tree))
        path = draw(st.sampled_from(paths))
        op = draw(st.sampled_from(["replace", "delete", "add"]))
        node = _parent(tree, path + (None,)) if path else tree
        if op == "replace" and path:
            _parent(tree, path)[path[-1]] = draw(YAML_VALUES)
        elif op == "delete" and path:
            del _parent(tree, path)[path[-1]]
        elif op == "add" and isinstance(node, dict):
            key = draw(st.sampled_from(extra_keys) | YAML_KEYS) if extra_keys else draw(YAML_KEYS)
            node[key] = draw(YAML_VALUES)
        elif op == "add" and isinstance(node, list):
            node.insert(draw(st.integers(0, len(node))), draw(YAML_VALUES))
        elif not path:
            if draw(st.booleans()):
                tree = draw(YAML_VALUES)       # the whole document: anything
                break
    return tree


#: YAML's explicit tags of the safe loader's types
TAGS = ["!!int", "!!float", "!!bool", "!!null", "!!str", "!!timestamp", "!!binary", "!!set", "!!omap", "!!pairs",
        "!!seq", "!!map", "!!python/object", "!foo"]
#: a number's replacements: impossible dates and times, huge or odd integers and floats
ODD_NUMBERS = ["2020-13-45", "2020-02-30", "2001-12-14t21:59:43.10-99:00", "9" * 4301, "-" + "1" * 5000, "0x", "0o9",
               "0b2", "1_0", "190:20:30", "1e999", "-.inf", ".nan", "0.", "1e", "~", "[]", "{}", "''", "!!int x",
               "!!timestamp x", "!!bool maybe", "!!float ''"]


@st.composite
def mutated_text(draw, text):
    """YAML text ``text`` with 1 to 3 edits: a slice deleted, duplicated or replaced by arbitrary
    text (YAML punctuation favoured), a run of digits, or a tab inserted."""
    for _ in range(draw(st.integers(1, 3))):
        n = len(text)
        i = draw(st.integers(0, n))
        j = draw(st.integers(i, min(n, i + 40)))
        op = draw(st.sampled_from(["delete", "duplicate", "insert", "digits", "tab", "tag", "number"]))
        if op == "delete":
            text = text[:i] + text[j:]
        elif op == "duplicate":
            text = text[:j] + text[i:j] + text[j:]
        elif op == "insert":
            piece = draw(st.text(alphabet=st.sampled_from(list(":-[]{},&*!|>'\"%@`#?\n ") + ["\t", "a", "1", "."])
                                 | st.characters(), max_size=10))
            text = text[:i] + piece + text[i:]
        elif op == "digits":
            text = text[:i] + "9" * draw(st.sampled_from([20, 400, 4301, 5000])) + text[j:]
        elif op == "tag":     # an explicit tag before a value (or anywhere)
            text = text[:i] + draw(st.sampled_from(TAGS)) + " " + text[i:]
        elif op == "number":  # a number of the file (the n-th) replaced by a value of another shape
            numbers = list(re.finditer(r"(?<![\w.])-?\d+(\.\d+)?(?![\w.])", text))
            if numbers:
                m = numbers[draw(st.integers(0, len(numbers) - 1))]
                text = text[:m.start()] + draw(st.sampled_from(ODD_NUMBERS)) + text[m.end():]
        else:
            text = text[:i] + "\t" + text[i:]
    return text
