"""Fuzzy systems defined once (a plain dict, usually from YAML), evaluated two ways.

* :func:`build_skfuzzy` builds the scikit-fuzzy ``ControlSystem`` of a definition: the
  reference, used by tests and ``bench/`` only (scikit-fuzzy is never imported at run time).
* :func:`compile_fis` builds a :class:`CompiledFis`: the definition compiled into two flat
  arrays that the numba-compiled evaluator :func:`evaluate_tables` runs on; it reproduces
  ``ControlSystemSimulation.compute()`` of scikit-fuzzy 0.5.0 to rounding error, at a small
  fraction of its cost, and never raises on bad inputs. The ECU ticks (``iesp_controller``,
  ``iesp_abs``) call :func:`evaluate_tables` from their own compiled code.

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
evaluator has no state, so a result never depends on the call history: the evaluator is shared
freely and has no flush cycle.

Compiled with numba (``njit``, ``cache=True``: the machine code is cached in ``__pycache__``
beside this module, so only the first process after an install compiles). The same operations
in the same order as the pure-Python evaluator it replaced, so the results are the same bits;
the two dot products of the centroid are BLAS ``ddot`` calls, as numpy's ``@`` is.
"""
import math

from numba import njit
import numpy as np

FLAG_SATURATED = 1   # an input was outside its universe and was clipped to it
FLAG_NAN = 2         # an input was NaN/inf: safe_value returned
FLAG_NO_RULE = 4     # no rule fired (or zero output area): safe_value returned
FLAG_NAMES = {FLAG_SATURATED: "saturated", FLAG_NAN: "nan_input", FLAG_NO_RULE: "no_rule"}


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
#
# A definition is compiled into two flat arrays, ``fb`` (float64) and ``ib`` (int64): a few
# scalars at the head of ``ib``, then the [start, end) of every section below (in ``fb`` for the
# F_ sections, in ``ib`` for the I_ ones). Two arrays whatever the definition, so that a compiled
# ECU tick takes its fuzzy systems as plain arguments (each array argument of a numba function
# costs about 0.1 us at a call from Python). ``evaluate_tables(fb, ib, x)`` is the njit evaluator;
# ECU kernels call it directly, ``CompiledFis.evaluate`` from Python.

_KIND, _N_IN, _N_MU, _N_RULES, _N_OUT, _HEAD = 0, 1, 2, 3, 4, 5   # scalars, then section bounds
_MAMDANI, _SUGENO = 0, 1
# float sections
F_LO, F_HI, F_U, F_SLOPE, F_BASE, F_SAFE, F_Z, F_UOUT, F_M, F_W, F_V, F_RM, F_RX, F_FNM, F_FX = range(15)
# int sections
I_UOFF, I_N, I_TOFF, I_NTERMS, I_ANT, I_OUT, I_SUPP_LO, I_SUPP_HI, I_ROFF, I_FOFF = range(15, 25)
_N_SECTIONS = 25


@njit(cache=True)
def _fsec(fb, ib, s):
    """Float section ``s`` of the tables (a view)."""
    return fb[ib[_HEAD + 2 * s]:ib[_HEAD + 2 * s + 1]]


@njit(cache=True)
def _isec(ib, s):
    """Int section ``s`` of the tables (a view)."""
    return ib[ib[_HEAD + 2 * s]:ib[_HEAD + 2 * s + 1]]


@njit(cache=True)
def bisect_left(a, x):
    """``bisect.bisect_left`` on a sorted float array."""
    lo, hi = 0, a.size
    while lo < hi:
        mid = (lo + hi) // 2
        if a[mid] < x:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(cache=True)
def bisect_right(a, x):
    """``bisect.bisect_right`` on a sorted float array."""
    lo, hi = 0, a.size
    while lo < hi:
        mid = (lo + hi) // 2
        if x < a[mid]:
            hi = mid
        else:
            lo = mid + 1
    return lo


@njit(cache=True)
def _fuzzify(fb, ib, x, mu):
    """Memberships of every input term into ``mu`` (np.interp on the sampled MFs, as scikit-fuzzy);
    returns the flags (FLAG_NAN: stop, the rest of ``mu`` is not set)."""
    lo_, hi_, uu = _fsec(fb, ib, F_LO), _fsec(fb, ib, F_HI), _fsec(fb, ib, F_U)
    slope, base = _fsec(fb, ib, F_SLOPE), _fsec(fb, ib, F_BASE)
    uoff, npts, toff, nterms = _isec(ib, I_UOFF), _isec(ib, I_N), _isec(ib, I_TOFF), _isec(ib, I_NTERMS)
    flags = 0
    k = 0
    for j in range(ib[_N_IN]):
        xi = x[j]
        if not math.isfinite(xi):
            return FLAG_NAN
        lo, hi = lo_[j], hi_[j]
        if xi < lo or xi > hi:
            flags |= FLAG_SATURATED
            xi = lo if xi < lo else hi
        n = npts[j]
        u = uu[uoff[j]:uoff[j] + n]
        i = bisect_right(u, xi) - 1
        if i > n - 2:
            i = n - 2
        d = xi - u[i]
        for t in range(nterms[j]):      # the input's terms are mu[k], mu[k + 1], ...
            o = toff[j] + t * (n - 1) + i
            mu[k] = slope[o] * d + base[o]
            k += 1
    return flags


@njit(cache=True)
def _firing(mu, ant, r, n_in):
    """Firing strength of rule ``r``: AND = min over its antecedents (first one first)."""
    w = mu[ant[r * n_in]]
    for c in range(1, n_in):
        i = ant[r * n_in + c]
        if i < 0:
            break
        if mu[i] < w:
            w = mu[i]
    return w


@njit(cache=True)
def evaluate_tables(fb, ib, x):
    """``(value, flags)`` of the compiled definition ``(fb, ib)`` for inputs ``x`` (float array,
    definition order); never raises (see the module docstring for the guards)."""
    safe = _fsec(fb, ib, F_SAFE)[0]
    mu = np.empty(ib[_N_MU])
    flags = _fuzzify(fb, ib, x, mu)
    if flags & FLAG_NAN:
        return safe, FLAG_NAN
    ant, out = _isec(ib, I_ANT), _isec(ib, I_OUT)
    n_in = ib[_N_IN]
    if ib[_KIND] == _SUGENO:       # weighted mean of the constants, in rule order
        z = _fsec(fb, ib, F_Z)
        num = 0.0
        den = 0.0
        for r in range(ib[_N_RULES]):
            w = _firing(mu, ant, r, n_in)
            if w > 0.0:
                num += w * z[out[r]]
                den += w
        if den <= 0.0:
            return safe, flags | FLAG_NO_RULE
        return num / den, flags
    cuts = np.zeros(ib[_N_OUT])    # accumulation = max over the rules of each output term
    for r in range(ib[_N_RULES]):
        w = _firing(mu, ant, r, n_in)
        if w > cuts[out[r]]:
            cuts[out[r]] = w
    area, mom = _centroid(fb, ib, cuts)
    if area <= 0.0:
        return safe, flags | FLAG_NO_RULE
    return mom / area, flags


@njit(cache=True)
def _segment(x0, x1, y0, y1):
    """Exact area and first moment of the linear segment (x0, y0)-(x1, y1)."""
    d = x1 - x0
    return 0.5 * d * (y0 + y1), d * d / 3.0 * (y1 + 0.5 * y0) + 0.5 * x0 * d * (y0 + y1)


@njit(cache=True)
def _cut_crossings(fb, ib, cuts):
    """Sorted distinct points where each active output term crosses its cut level (the points
    scikit-fuzzy's ``_interp_universe_fast`` adds to the output universe)."""
    rm_, rx_, fnm_, fx_ = _fsec(fb, ib, F_RM), _fsec(fb, ib, F_RX), _fsec(fb, ib, F_FNM), _fsec(fb, ib, F_FX)
    roff, foff = _isec(ib, I_ROFF), _isec(ib, I_FOFF)
    pts = np.empty(2 * cuts.size)
    n = 0
    for k in range(cuts.size):
        c = cuts[k]
        if not c > 0.0:
            continue
        rm, rx = rm_[roff[k]:roff[k + 1]], rx_[roff[k]:roff[k + 1]]
        i = bisect_left(rm, c) - 1
        if 0 <= i < rm.size - 1:
            pts[n] = rx[i] + (c - rm[i]) * (rx[i + 1] - rx[i]) / (rm[i + 1] - rm[i])
            n += 1
        fnm, fx = fnm_[foff[k]:foff[k + 1]], fx_[foff[k]:foff[k + 1]]
        i = bisect_right(fnm, -c) - 1
        if 0 <= i < fnm.size - 1:
            pts[n] = fx[i] + (-c - fnm[i]) * (fx[i + 1] - fx[i]) / (fnm[i + 1] - fnm[i])
            n += 1
    return pts[:_sorted_distinct(pts, n)]


@njit(cache=True)
def _sorted_distinct(a, n):
    """Sort ``a[:n]`` in place (insertion sort: a few points) and drop repeats (a set's
    semantics); returns the new length."""
    m = 0
    for i in range(n):
        p = a[i]
        j = m
        while j > 0 and a[j - 1] > p:
            j -= 1
        if j > 0 and a[j - 1] == p:
            continue
        for q in range(m, j, -1):
            a[q] = a[q - 1]
        a[j] = p
        m += 1
    return m


@njit(cache=True)
def _centroid(fb, ib, cuts):
    """Area and first moment of scikit-fuzzy's upsampled aggregate max_k min(cut_k, mf_k)
    (area 0 when no term is active)."""
    u, mf, wt, vt = _fsec(fb, ib, F_UOUT), _fsec(fb, ib, F_M), _fsec(fb, ib, F_W), _fsec(fb, ib, F_V)
    s_lo, s_hi = _isec(ib, I_SUPP_LO), _isec(ib, I_SUPP_HI)
    n = u.size
    y = np.zeros(n)
    first = True
    for k in range(cuts.size):
        c = cuts[k]
        if not c > 0.0:
            continue
        row = mf[k * n:(k + 1) * n]
        for i in range(s_lo[k], s_hi[k]):       # branch-free: the loop vectorises
            m = row[i] if row[i] < c else c      # = max(0, that): the MFs are >= +0.0
            y[i] = m if m > y[i] else y[i]
        first = False
    if first:
        return 0.0, 0.0
    area = np.dot(wt, y)       # BLAS ddot, as numpy's ``@`` (same summation order, same bits)
    mom = np.dot(vt, y)
    pts = _cut_crossings(fb, ib, cuts)
    # each universe interval holding crossing points is re-integrated through them: its chord
    # taken off, the segments through the points (in order) added
    j_last = n - 2
    j_open = -1
    xa = x1 = ya = y1 = 0.0
    for p in pts:
        j = bisect_right(u, p) - 1
        if j < 0 or j > j_last or p == u[j]:
            continue          # on a grid point (or outside): union1d adds nothing
        t = (p - u[j]) / (u[j + 1] - u[j])
        a = 0.0
        for k in range(cuts.size):
            c = cuts[k]
            if c > 0.0 and s_lo[k] - 1 <= j < s_hi[k]:   # elsewhere the term is exactly 0 on the interval
                mk = mf[k * n + j] + (mf[k * n + j + 1] - mf[k * n + j]) * t
                mk = c if c < mk else mk
                if mk > a:
                    a = mk
        if j != j_open:
            if j_open >= 0:
                da, dm = _segment(xa, x1, ya, y1)
                area += da
                mom += dm
            j_open = j
            x0, x1 = u[j], u[j + 1]
            y0, y1 = y[j], y[j + 1]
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
    return area, mom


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
    return m[:peak_lo + 1], x[:peak_lo + 1], -m[peak_hi:], x[peak_hi:]


def _pack(sections):
    """The two table arrays of ``sections`` ({section index: array}); see F_/I_ above."""
    head = [0] * (_HEAD + 2 * _N_SECTIONS)
    fparts, iparts = [], []
    fn, inn = 0, len(head)
    for s in range(_N_SECTIONS):
        a = sections.get(s, ())
        if s < I_UOFF:
            a = np.asarray(a, dtype=np.float64).ravel()
            head[_HEAD + 2 * s], fn = fn, fn + a.size
            head[_HEAD + 2 * s + 1] = fn
            fparts.append(a)
        else:
            a = np.asarray(a, dtype=np.int64).ravel()
            head[_HEAD + 2 * s], inn = inn, inn + a.size
            head[_HEAD + 2 * s + 1] = inn
            iparts.append(a)
    fb = np.concatenate(fparts)
    ib = np.concatenate([np.asarray(head, dtype=np.int64)] + iparts)
    return fb, ib


class CompiledFis:
    """Exact, fast evaluator of one fuzzy definition (see module docstring): the definition
    compiled into the tables ``(fb, ib)`` that the njit :func:`evaluate_tables` runs on. It has
    no state: results depend on the inputs only.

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
        sec = {F_SAFE: [self.safe_value]}
        flat = {}
        lo, hi, uu, slope, base, uoff, npts, toff, nterms = [], [], [], [], [], [], [], [], []
        for j, (_name, spec) in enumerate(defn["inputs"].items()):
            u = universe(spec["universe"])
            lo.append(u[0])
            hi.append(u[-1])
            uoff.append(sum(len(v) for v in uu))
            npts.append(len(u))
            toff.append(sum(len(v) for v in slope))
            nterms.append(len(spec["terms"]))
            uu.append(u)
            for t, mf in spec["terms"].items():
                m = membership(u, mf)
                slope.append(np.diff(m) / np.diff(u))   # per grid interval, np.interp's formula
                base.append(m[:-1])
                flat[(j, t)] = len(flat)
        sec.update({F_LO: lo, F_HI: hi, F_U: np.concatenate(uu), F_SLOPE: np.concatenate(slope),
                    F_BASE: np.concatenate(base), I_UOFF: uoff, I_N: npts, I_TOFF: toff, I_NTERMS: nterms})
        if self.kind == "mamdani":
            out_terms = list(out["terms"])
        else:
            out_terms = list(out["constants"])
            sec[F_Z] = [float(out["constants"][t]) for t in out_terms]
        self.output_terms = tuple(out_terms)
        # rules: the antecedents' mu indices (first antecedent first, -1 padded), the output term
        n_in = len(self.input_names)
        rules = _rules(defn)
        ant = np.full((len(rules), n_in), -1, dtype=np.int64)
        for r, (ants, _t) in enumerate(rules):
            ant[r, :len(ants)] = [flat[a] for a in ants]
        sec[I_ANT] = ant
        sec[I_OUT] = [out_terms.index(t) for _a, t in rules]
        if self.kind == "mamdani":
            sec.update(self._centroid_tables(out))
            self.output_range = (float(sec[F_UOUT][0]), float(sec[F_UOUT][-1]))
        else:
            self.output_range = (min(sec[F_Z]), max(sec[F_Z]))
        self.fb, self.ib = _pack(sec)
        self.ib[[_KIND, _N_IN, _N_MU, _N_RULES, _N_OUT]] = (
            _MAMDANI if self.kind == "mamdani" else _SUGENO, n_in, len(flat), len(rules), len(out_terms))
        self.tables = (self.fb, self.ib)

    @staticmethod
    def _centroid_tables(out):
        if out.get("defuzzify", "centroid") != "centroid":
            raise ValueError("compiled evaluator supports centroid defuzzification only")
        u = universe(out["universe"])
        m = np.array([membership(u, mf) for mf in out["terms"].values()])
        dx = np.diff(u)
        # area = w.y, moment = v.y for the linear interpolant of y on u (exact integrals)
        w = np.zeros_like(u)
        v = np.zeros_like(u)
        w[:-1] += 0.5 * dx
        w[1:] += 0.5 * dx
        v[:-1] += dx * dx / 6.0 + 0.5 * u[:-1] * dx
        v[1:] += dx * dx / 3.0 + 0.5 * u[:-1] * dx
        nz = [np.flatnonzero(row) for row in m]
        supp = [(int(i[0]), int(i[-1]) + 1) if len(i) else (0, 0) for i in nz]
        edges = [_unimodal_edges(u, row) for row in m]
        return {F_UOUT: u, F_M: m, F_W: w, F_V: v,
                I_SUPP_LO: [s for s, _ in supp], I_SUPP_HI: [e for _, e in supp],
                F_RM: np.concatenate([e[0] for e in edges]), F_RX: np.concatenate([e[1] for e in edges]),
                F_FNM: np.concatenate([e[2] for e in edges]), F_FX: np.concatenate([e[3] for e in edges]),
                I_ROFF: np.cumsum([0] + [len(e[0]) for e in edges]),
                I_FOFF: np.cumsum([0] + [len(e[2]) for e in edges])}

    def evaluate(self, *x):
        """Crisp output and flags for crisp inputs ``x`` (definition order)."""
        return evaluate_tables(self.fb, self.ib, np.array(x, dtype=np.float64))


def pack_tables(systems):
    """The tables of several compiled systems in two arrays ``(FF, FI)``, for a compiled ECU tick
    that evaluates them (one argument pair whatever their number): :func:`system_tables` gives
    back system ``k``'s."""
    n = len(systems)
    head = np.zeros(1 + 4 * n, dtype=np.int64)
    head[0] = n
    f_at, i_at = 0, head.size
    for k, fis in enumerate(systems):
        head[1 + 4 * k:5 + 4 * k] = f_at, f_at + fis.fb.size, i_at, i_at + fis.ib.size
        f_at, i_at = f_at + fis.fb.size, i_at + fis.ib.size
    ff = np.concatenate([np.zeros(0)] + [fis.fb for fis in systems])
    fi = np.concatenate([head] + [fis.ib for fis in systems])
    return ff, fi


@njit(cache=True)
def system_tables(FF, FI, k):
    """System ``k``'s ``(fb, ib)`` in tables packed by :func:`pack_tables` (views)."""
    o = 1 + 4 * k
    return FF[FI[o]:FI[o + 1]], FI[FI[o + 2]:FI[o + 3]]


def compile_fis(defn):
    """Compiled evaluator of a definition (see :class:`CompiledFis`)."""
    return CompiledFis(defn)


def load_definitions(path):
    """Dict of fuzzy definitions from a YAML file's ``fuzzy:`` section."""
    from .config import read_yaml
    return read_yaml(path)["fuzzy"]
