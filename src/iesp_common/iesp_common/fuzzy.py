"""Fuzzy systems defined once (a plain dict, usually from YAML), evaluated two ways.

* :func:`build_skfuzzy` builds the scikit-fuzzy ``ControlSystem`` of a definition: the
  reference, used by tests and ``bench/`` only (scikit-fuzzy is never imported at run time).
* :func:`compile_fis` builds a :class:`CompiledFis`: a numpy/pure-Python evaluator that
  reproduces ``ControlSystemSimulation.compute()`` of scikit-fuzzy 0.5.0 to rounding error,
  at a small fraction of its cost, and never raises on bad inputs.

Definition (one output per system)::

    type: mamdani | sugeno
    inputs:                       # order = argument order of CompiledFis.evaluate
      BetaErr:
        universe: [-0.2, 0.2, 401]  # min, max, number of points (numpy.linspace)
        terms: {NB: [trap, a, b, c, d], NS: [tri, a, b, c], ...}
    output:
      name: DeltaMyaw
      safe_value: 0.0             # returned (with a flag) for NaN input or no rule firing
      # mamdani:
      universe: [-5000, 5000, 1001]
      terms: {N4: [tri, a, b, c], ...}
      # sugeno (zero order): constants instead of terms/universe
      constants: {Z: 0, S: 30, M: 60, B: 95}
    rules:                        # one row per rule: a term per input (null = any), then output term
      - [NB, NB, N2]

Semantics (those of scikit-fuzzy 0.5.0, ``control/controlsystem.py``):

* fuzzification: the membership of a crisp value is ``np.interp`` of the membership function
  *sampled on the input universe* (so breakpoints between grid points are rounded exactly as
  scikit-fuzzy rounds them);
* rule firing: AND = min over the rule's antecedent terms; accumulation per output term = max
  over the rules (Mamdani); a zero-order Sugeno output is ``sum_r w_r z_r / sum_r w_r`` over
  the rules (the reference accumulates by sum to match);
* Mamdani centroid: scikit-fuzzy clips each output term at its cut, *upsamples* the output
  universe with the points where each sampled term crosses its cut level
  (``_interp_universe_fast``), takes the max of the clipped terms on that upsampled grid and
  integrates the piecewise-linear interpolant exactly (``defuzz.centroid``). The compiled
  evaluator does the same algebra without building the grid: the integral and first moment
  of the interpolant on the plain universe are two dot products with precomputed trapezoid
  weights, then each universe interval that contains crossing points is re-integrated with
  those points inserted. Max of the aggregate between grid points (where two terms
  intersect) is *not* resolved, exactly as in scikit-fuzzy.

Guards (scikit-fuzzy pitfalls, see issue 4): an input outside its universe is clipped to it
and reported with ``FLAG_SATURATED``; a NaN/inf input returns ``safe_value`` with
``FLAG_NAN``; no rule firing (zero area) returns ``safe_value`` with ``FLAG_NO_RULE``. The
evaluator's only state is a bounded memo of Mamdani centroids keyed by the exact cut levels
(the centroid is a pure function of them, and a few cut vectors, such as a single rule firing
fully, recur all the time), so a result never depends on the call history: the evaluator is
shared freely and has no flush cycle.
"""
from bisect import bisect_left, bisect_right
import math

import numpy as np

FLAG_SATURATED = 1   # an input was outside its universe and was clipped to it
FLAG_NAN = 2         # an input was NaN/inf: safe_value returned
FLAG_NO_RULE = 4     # no rule fired (or zero output area): safe_value returned
FLAG_NAMES = {FLAG_SATURATED: "saturated", FLAG_NAN: "nan_input", FLAG_NO_RULE: "no_rule"}

CENTROID_MEMO_SIZE = 256  # centroids remembered per evaluator (the memo is emptied when full)


def flag_names(flags):
    """Names of the bits set in ``flags`` (a tuple of str; empty when flags == 0)."""
    return tuple(name for bit, name in FLAG_NAMES.items() if flags & bit)


def universe(spec):
    """numpy universe of ``[min, max, n_points]``."""
    lo, hi, n = spec
    if not (hi > lo and int(n) >= 2):
        raise ValueError(f"bad universe {spec!r}: need min < max and n >= 2")
    return np.linspace(float(lo), float(hi), int(n))


def _trimf(x, a, b, c):
    """Triangle sampled on x, same algebra as skfuzzy.trimf."""
    y = np.zeros(len(x))
    if a != b:
        i = (a < x) & (x < b)
        y[i] = (x[i] - a) / float(b - a)
    if b != c:
        i = (b < x) & (x < c)
        y[i] = (c - x[i]) / float(c - b)
    y[x == b] = 1.0
    return y


def membership(x, mf):
    """Membership function ``[kind, *params]`` sampled on ``x``.

    ``tri a b c`` and ``trap a b c d`` (a <= b <= c <= d) reproduce skfuzzy.trimf/trapmf
    sample for sample (checked by a test); numpy only, so the compiled evaluator does not
    need scikit-fuzzy.
    """
    kind, *p = mf
    p = [float(v) for v in p]
    if any(q > r for q, r in zip(p, p[1:])) or len(p) != {"tri": 3, "trap": 4}.get(kind):
        raise ValueError(f"bad membership function {mf!r}: tri a b c / trap a b c d, sorted")
    x = np.asarray(x, dtype=float)
    if kind == "tri":
        return _trimf(x, *p)
    a, b, c, d = p
    y = np.ones(len(x))
    i = x <= b
    y[i] = _trimf(x[i], a, b, b)
    i = x >= c
    y[i] = _trimf(x[i], c, c, d)
    y[(x < a) | (x > d)] = 0.0
    return y


def _rules(defn):
    """Rules as (tuple of (input index, term name) pairs, output term), validated."""
    names = list(defn["inputs"])
    out = defn["output"]
    out_terms = out["constants"] if defn["type"] == "sugeno" else out["terms"]
    rules = []
    for row in defn["rules"]:
        if len(row) != len(names) + 1:
            raise ValueError(f"rule {row!r}: expected {len(names)} antecedents and an output term")
        ants = tuple((j, t) for j, t in enumerate(row[:-1]) if t is not None)
        for j, t in ants:
            if t not in defn["inputs"][names[j]]["terms"]:
                raise ValueError(f"rule {row!r}: {names[j]} has no term {t!r}")
        if not ants or row[-1] not in out_terms:
            raise ValueError(f"rule {row!r}: empty antecedent or unknown output term")
        rules.append((ants, row[-1]))
    return rules


# ---------------------------------------------------------------- reference (scikit-fuzzy)

def build_skfuzzy(defn):
    """scikit-fuzzy ``ControlSystem`` of a definition (reference for tests and bench only).

    A Sugeno output is represented by a consequent with a narrow triangle at each constant,
    accumulated by sum; its crisp value is read with :func:`skfuzzy_output` (weighted average
    of the term activations), not from ``sim.output``.
    """
    import skfuzzy as fuzz
    from skfuzzy import control as ctrl

    def sk_mf(x, mf):  # scikit-fuzzy's own generators: the test also checks membership()
        kind, *p = mf
        return fuzz.trimf(x, p) if kind == "tri" else fuzz.trapmf(x, p)

    ants = []
    for name, spec in defn["inputs"].items():
        a = ctrl.Antecedent(universe(spec["universe"]), name)
        for t, mf in spec["terms"].items():
            a[t] = sk_mf(a.universe, mf)
        ants.append(a)
    out = defn["output"]
    if defn["type"] == "mamdani":
        cons = ctrl.Consequent(universe(out["universe"]), out["name"],
                               defuzzify_method=out.get("defuzzify", "centroid"))
        for t, mf in out["terms"].items():
            cons[t] = sk_mf(cons.universe, mf)
    else:
        z = np.array(sorted(set(float(v) for v in out["constants"].values())))
        h = max(1e-3, float(np.ptp(z)) * 1e-3)
        u = np.unique(np.concatenate([z, z - h, z + h]))
        cons = ctrl.Consequent(u, out["name"])
        for t, v in out["constants"].items():
            cons[t] = sk_mf(u, ["tri", v - h, v, v + h])
        cons.accumulation_method = lambda a, b: a + b
    rules = []
    for ants_r, t_out in _rules(defn):
        term = None
        for j, t in ants_r:
            term = ants[j][t] if term is None else term & ants[j][t]
        rules.append(ctrl.Rule(term, cons[t_out]))
    system = ctrl.ControlSystem(rules)
    system.iesp_definition = defn
    return system


def reference_simulation(system):
    """A ``ControlSystemSimulation`` for :func:`skfuzzy_output`: one per system (two
    simulations of one ControlSystem share inputs), caching on and no flush (with cache off
    scikit-fuzzy clears the term activations that a Sugeno read needs)."""
    from skfuzzy import control as ctrl

    return ctrl.ControlSystemSimulation(system, cache=True, flush_after_run=2 ** 62)


def skfuzzy_output(system, sim, inputs):
    """Set ``inputs`` (sequence, definition order) on ``sim``, compute, return the crisp output.

    ``sim`` from :func:`reference_simulation`. Returns None where scikit-fuzzy gives no
    output (no rule fired).
    """
    defn = system.iesp_definition
    for name, x in zip(defn["inputs"], inputs):
        sim.input[name] = x
    sim.compute()
    name = defn["output"]["name"]
    if defn["type"] == "mamdani":
        return sim.output.get(name)
    cons = next(c for c in system.consequents if c.label == name)
    num = den = 0.0
    for t, v in defn["output"]["constants"].items():
        w = cons[t].membership_value[sim]
        if w is not None:
            num += float(w) * float(v)
            den += float(w)
    return num / den if den > 0 else None


# ---------------------------------------------------------------- compiled evaluator

def _unimodal_edges(x, m):
    """Rising and falling runs of a sampled unimodal MF, for cut-crossing search.

    Returns (rise_m, rise_x, fall_negm, fall_x): rise_m non-decreasing, fall_negm = -m on
    the falling run (non-decreasing). Raises if the sampled MF is not unimodal.
    """
    peak_lo = int(np.argmax(m))
    peak_hi = len(m) - 1 - int(np.argmax(m[::-1]))
    if np.any(np.diff(m[:peak_lo + 1]) < 0) or np.any(np.diff(m[peak_hi:]) > 0) \
            or np.any(m[peak_lo:peak_hi + 1] != m[peak_lo]):
        raise ValueError("compiled evaluator needs unimodal output membership functions")
    return (m[:peak_lo + 1].tolist(), x[:peak_lo + 1].tolist(),
            (-m[peak_hi:]).tolist(), x[peak_hi:].tolist())


class CompiledFis:
    """Exact, fast evaluator of one fuzzy definition (see module docstring): results depend on
    the inputs only (its one piece of state is a memo of centroids).

    ``evaluate(*inputs) -> (value, flags)``; never raises for float inputs.
    """

    def __init__(self, defn):
        self.definition = defn
        self.kind = defn["type"]
        if self.kind not in ("mamdani", "sugeno"):
            raise ValueError(f"unknown fuzzy system type {self.kind!r}")
        self.input_names = tuple(defn["inputs"])
        out = defn["output"]
        self.output_name = out["name"]
        self.safe_value = float(out.get("safe_value", 0.0))
        # inputs: universes and sampled MFs as Python lists (scalar access is faster)
        self._in = []
        flat = {}
        for j, (_name, spec) in enumerate(defn["inputs"].items()):
            u = universe(spec["universe"])
            mfs = [membership(u, mf) for mf in spec["terms"].values()]
            # per grid interval: value and slope of every term (np.interp's formula)
            base = [m[:-1].tolist() for m in mfs]
            slope = [(np.diff(m) / np.diff(u)).tolist() for m in mfs]
            first = len(flat)
            for t in spec["terms"]:
                flat[(j, t)] = len(flat)
            self._in.append((u.tolist(), float(u[0]), float(u[-1]), len(u) - 2, tuple(zip(slope, base)), first))
        self._n_mu = len(flat)
        if self.kind == "mamdani":
            out_terms = list(out["terms"])
        else:
            out_terms = list(out["constants"])
            self._z = [float(out["constants"][t]) for t in out_terms]
        self.output_terms = tuple(out_terms)
        self._n_out = len(out_terms)
        # rules as (first antecedent's mu index, the other antecedents' indices, output term index)
        self._rules = []
        for ants, t in _rules(defn):
            idx = tuple(flat[a] for a in ants)
            self._rules.append((idx[0], idx[1:], out_terms.index(t)))
        # the same grouped by first antecedent, for the Mamdani max (which the rule order cannot change):
        # ((first antecedent, ((other antecedents, output term), ...)), ...)
        groups = {}
        for i0, rest, k in self._rules:
            groups.setdefault(i0, []).append((rest, k))
        self._rules_by_first = tuple((i0, tuple(g)) for i0, g in groups.items())
        if self.kind == "mamdani":
            self._compile_centroid(out)
            self.output_range = (float(self._u[0]), float(self._u[-1]))
        else:
            self.output_range = (min(self._z), max(self._z))

    def _compile_centroid(self, out):
        if out.get("defuzzify", "centroid") != "centroid":
            raise ValueError("compiled evaluator supports centroid defuzzification only")
        u = universe(out["universe"])
        m = np.array([membership(u, mf) for mf in out["terms"].values()])
        self._u, self._M = u, m
        self._ul, self._Ml = u.tolist(), m.tolist()
        dx = np.diff(u)
        # area = w.y, moment = v.y for the linear interpolant of y on u (exact integrals)
        w = np.zeros_like(u)
        v = np.zeros_like(u)
        w[:-1] += 0.5 * dx
        w[1:] += 0.5 * dx
        v[:-1] += dx * dx / 6.0 + 0.5 * u[:-1] * dx
        v[1:] += dx * dx / 3.0 + 0.5 * u[:-1] * dx
        self._w, self._v = w, v
        nz = [np.flatnonzero(row) for row in m]
        self._supp = [(int(i[0]), int(i[-1]) + 1) if len(i) else (0, 0) for i in nz]
        self._edges = [_unimodal_edges(u, row) for row in m]
        self._y = np.zeros_like(u)
        # per term: its support's views of the aggregate and of the sampled MF, a scratch row
        self._clip = [(self._y[s:e], m[k, s:e], np.empty(e - s)) for k, (s, e) in enumerate(self._supp)]
        self._centroid_memo = {}   # tuple of cut levels -> _centroid(cuts)

    # -- per call ------------------------------------------------------------------------
    def evaluate(self, *x):
        """Crisp output and flags for crisp inputs ``x`` (definition order)."""
        flags = 0
        mu = [0.0] * self._n_mu
        for xi, (u, lo, hi, i_max, terms, k) in zip(x, self._in):
            xi = float(xi)
            if not math.isfinite(xi):
                return self.safe_value, FLAG_NAN
            if xi < lo or xi > hi:
                flags |= FLAG_SATURATED
                xi = lo if xi < lo else hi
            i = bisect_right(u, xi) - 1
            if i > i_max:
                i = i_max
            d = xi - u[i]
            for slope, base in terms:      # the input's terms are mu[k], mu[k + 1], ...
                mu[k] = slope[i] * d + base[i]
                k += 1
        # rules: AND = min, accumulation = max (Mamdani) / per-rule weights (Sugeno)
        if self.kind == "sugeno":
            num = den = 0.0
            z = self._z
            for i0, rest, k in self._rules:
                w = mu[i0]
                for i in rest:
                    if mu[i] < w:
                        w = mu[i]
                if w > 0.0:
                    num += w * z[k]
                    den += w
            if den <= 0.0:
                return self.safe_value, flags | FLAG_NO_RULE
            return num / den, flags
        cuts = [0.0] * self._n_out
        for i0, group in self._rules_by_first:
            w0 = mu[i0]
            if w0 <= 0.0:
                continue
            for rest, k in group:
                w = w0
                for i in rest:
                    if mu[i] < w:
                        w = mu[i]
                if w > cuts[k]:
                    cuts[k] = w
        cuts = tuple(cuts)
        memo = self._centroid_memo
        if cuts in memo:
            value = memo[cuts]
        else:
            value = self._centroid(cuts)
            if len(memo) >= CENTROID_MEMO_SIZE:
                memo.clear()
            memo[cuts] = value
        if value is None:
            return self.safe_value, flags | FLAG_NO_RULE
        return value, flags

    def _centroid(self, cuts):
        """scikit-fuzzy's upsampled centroid of max_k min(cut_k, mf_k); None if empty."""
        active = [k for k, c in enumerate(cuts) if c > 0.0]
        if not active:
            return None
        y = self._y
        y.fill(0.0)
        clip = self._clip
        seg, mf, _ = clip[active[0]]
        np.minimum(mf, cuts[active[0]], out=seg)     # = max(0, that): the MFs are >= +0.0
        for k in active[1:]:
            seg, mf, scratch = clip[k]
            np.maximum(seg, np.minimum(mf, cuts[k], out=scratch), out=seg)
        area = float(self._w @ y)
        mom = float(self._v @ y)
        # crossing points of each active term with its cut level (skfuzzy's upsampling)
        u = self._ul
        pts = set()
        for k in active:
            c = cuts[k]
            rm, rx, fnm, fx = self._edges[k]
            i = bisect_left(rm, c) - 1
            if 0 <= i < len(rm) - 1:
                pts.add(rx[i] + (c - rm[i]) * (rx[i + 1] - rx[i]) / (rm[i + 1] - rm[i]))
            i = bisect_right(fnm, -c) - 1
            if 0 <= i < len(fnm) - 1:
                pts.add(fx[i] + (-c - fnm[i]) * (fx[i + 1] - fx[i]) / (fnm[i + 1] - fnm[i]))
        if pts:
            # each universe interval holding crossing points is re-integrated through them:
            # its chord taken off, the segments through the points (in order) added
            Ml, supp = self._Ml, self._supp
            # (sampled MF, cut, first and end interval where the MF is not 0 at both ends)
            clipped = [(Ml[k], cuts[k], supp[k][0] - 1, supp[k][1]) for k in active]
            j_last = len(u) - 2
            j_open = -1
            for p in sorted(pts):
                j = bisect_right(u, p) - 1
                if j < 0 or j > j_last or p == u[j]:
                    continue          # on a grid point (or outside): union1d adds nothing
                t = (p - u[j]) / (u[j + 1] - u[j])
                a = 0.0
                for row, c, j0, j1 in clipped:
                    if j0 <= j < j1:      # elsewhere the term is exactly 0 on the interval
                        mk = row[j] + (row[j + 1] - row[j]) * t
                        mk = c if c < mk else mk
                        if mk > a:
                            a = mk
                if j != j_open:
                    if j_open >= 0:   # xa, x1, ya, y1 were set when j_open was
                        da, dm = _segment(xa, x1, ya, y1)  # noqa: F821
                        area += da
                        mom += dm
                    j_open = j
                    x0, x1 = u[j], u[j + 1]
                    y0, y1 = y.item(j), y.item(j + 1)
                    da, dm = _segment(x0, x1, y0, y1)
                    area -= da
                    mom -= dm
                    xa, ya = x0, y0
                da, dm = _segment(xa, p, ya, a)
                area += da
                mom += dm
                xa, ya = p, a
            if j_open >= 0:
                da, dm = _segment(xa, x1, ya, y1)
                area += da
                mom += dm
        if area <= 0.0:
            return None
        return mom / area


def _segment(x0, x1, y0, y1):
    """Exact area and first moment of the linear segment (x0, y0)-(x1, y1)."""
    d = x1 - x0
    return 0.5 * d * (y0 + y1), d * d / 3.0 * (y1 + 0.5 * y0) + 0.5 * x0 * d * (y0 + y1)


def compile_fis(defn):
    """Compiled evaluator of a definition (see :class:`CompiledFis`)."""
    return CompiledFis(defn)


def load_definitions(path):
    """Dict of fuzzy definitions from a YAML file's ``fuzzy:`` section."""
    from .config import read_yaml
    return read_yaml(path)["fuzzy"]
