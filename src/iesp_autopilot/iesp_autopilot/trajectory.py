"""Required path: a sequence of parametric pieces (straight, arc, clothoid) from a start pose.

Mirrors ``iesp_msgs/Trajectory`` (x0, y0, psi0, segments[]) and ``iesp_msgs/TrajectorySegment``
(kind STRAIGHT=0 / ARC=1 / CLOTHOID=2, length, curvature_start, curvature_end) field for field,
so a node maps the message 1:1 onto :class:`Trajectory`.

Geometry (ISO 8855 / REP-103: x forward, y left, heading CCW positive; curvature > 0 = bend to
the left, a RIGHT bend has negative curvature):

* straight and arc: closed form;
* clothoid (curvature linear in arc length): the heading is the exact quadratic
  psi(u) = psi_s + k0 u + c u^2 / 2; the position is integrated with 8-point Gauss-Legendre
  quadrature on 2 m panels for a table of knots every 2 m (error ~1e-14 m), and between knots
  with the same rule on the sub-interval from the nearest knot (at most 1 m): machine precision,
  no scipy at run time (the tests compare with ``scipy.special.fresnel``).

The path is G1 (position and heading continuous) by construction. Outside [0, length] it is
extended by straight lines along the end headings (curvature 0), so a projection never fails.

``project(x, y)`` returns (s, lateral_error, heading, curvature) of the closest point: Newton on
the orthogonality condition, started from the previous call's s (local search); a coarse global
search over knots every ``GLOBAL_STEP`` m is used on the first call, after ``reset_projection()``,
or when Newton does not converge / jumps more than ``MAX_LOCAL_JUMP`` m. lateral_error > 0: the
point is LEFT of the path. A projection is a pure function of (x, y, starting s), so the last
``PROJECTION_MEMO_SIZE`` results are remembered (a set-associative memo: a hash of (x, y) picks a
set of ``MEMO_WAYS`` rows, its oldest row replaced), in a memo that ``twin()`` copies share: a
driver projecting, with its reaction delay, the very points that the run's metrics projected
before gets the same results without computing them again. Being a pure function, a result never
depends on whether it came from the memo.

Compiled with numba (``njit``, ``cache=True``): the path is one flat float64 array (header,
pieces, clothoid knots, coarse table, memo, the twins' projection states; layout below), built
by ``_build`` and read by ``_pose`` / ``_curvature`` / ``project_point``, which the pilot and the
run metrics call from their own compiled code. The Python methods are thin wrappers. A NaN
point projects to NaNs (the pure-Python code raised on a clothoid or a zero-curvature arc).
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from typing import List

import numpy as np
from numba import njit

STRAIGHT, ARC, CLOTHOID = 0, 1, 2          # = iesp_msgs/TrajectorySegment constants
KIND_NAMES = {STRAIGHT: "straight", ARC: "arc", CLOTHOID: "clothoid"}
KIND_OF_NAME = {v: k for k, v in KIND_NAMES.items()}

# 8-point Gauss-Legendre nodes/weights on [-1, 1]
_GL_X = (-0.9602898564975363, -0.7966664774136267, -0.5255324099163290, -0.1834346424956498,
         0.1834346424956498, 0.5255324099163290, 0.7966664774136267, 0.9602898564975363)
_GL_W = (0.1012285362903763, 0.2223810344533745, 0.3137066458778873, 0.3626837833783620,
         0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763)
KNOT_STEP = 2.0        # m, clothoid knot spacing
GLOBAL_STEP = 1.0      # m, coarse search spacing
MAX_LOCAL_JUMP = 25.0  # m, a local projection moving further than this is re-checked globally
PROJECTION_MEMO_SIZE = 256  # projections remembered (per hash set of MEMO_WAYS rows, the oldest forgotten first)


@dataclass(frozen=True)
class Segment:
    """One piece: kind (STRAIGHT/ARC/CLOTHOID), length > 0 (m), curvatures (1/m, + = left)."""
    kind: int
    length: float
    curvature_start: float = 0.0
    curvature_end: float = 0.0

    def __post_init__(self):
        if self.kind not in KIND_NAMES:
            raise ValueError(f"segment kind must be one of {sorted(KIND_NAMES)}, got {self.kind!r}")
        for name in ("length", "curvature_start", "curvature_end"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ValueError(f"segment {name} must be a finite number, got {v!r}")
        if self.length <= 0.0:
            raise ValueError(f"segment length must be > 0, got {self.length!r}")
        if self.kind == STRAIGHT and (self.curvature_start != 0.0 or self.curvature_end != 0.0):
            raise ValueError("a straight segment has zero curvature")
        if self.kind == ARC and self.curvature_start != self.curvature_end:
            raise ValueError("an arc has curvature_start == curvature_end")

    @staticmethod
    def straight(length):
        return Segment(STRAIGHT, float(length), 0.0, 0.0)

    @staticmethod
    def arc(length, curvature):
        return Segment(ARC, float(length), float(curvature), float(curvature))

    @staticmethod
    def clothoid(length, curvature_start, curvature_end):
        return Segment(CLOTHOID, float(length), float(curvature_start), float(curvature_end))


# ---------------------------------------------------------------------- compiled geometry
# The whole path lives in ONE flat float64 array ``g`` (one array = one cheap argument for the
# compiled calls), laid out as: a header, then the pieces, the clothoid knots, the coarse table,
# the memo of projections and the projection states of the twins sharing the memo.
_H_N, _H_LEN, _H_X0, _H_Y0, _H_PSI0, _H_XE, _H_YE, _H_PSIE = 0, 1, 2, 3, 4, 5, 6, 7
_H_PIECES, _H_NCOARSE, _H_COARSE, _H_MEMO, _H_WAYS, _H_SCRATCH, _H_SLOTS, _H_NSLOTS = 8, 9, 10, 11, 12, 13, 14, 15
_HEADER = 16
# a piece: kind, s0, L, x, y, psi, cos psi, sin psi, k0, c (sharpness), first knot (offset in g), knots - 1
_P_KIND, _P_S0, _P_L, _P_X, _P_Y, _P_PSI, _P_COS, _P_SIN, _P_K0, _P_C, _P_KNOT, _P_NK = range(12)
_PIECE = 12
_KNOT = 3              # u, x, y
_COARSE = 3            # s, x, y
_MEMO = 8              # key x, y, has_s0, s0; value s, lateral_error, heading, curvature
MEMO_WAYS = 4          # the memo is set-associative: a hash of (x, y) picks a set of MEMO_WAYS rows
_MEMO_SETS = PROJECTION_MEMO_SIZE // MEMO_WAYS
_SLOT = 2              # has_s_prev, s_prev
TWIN_SLOTS = 16        # twins sharing one memo (a further twin gets a memo of its own)


@njit(cache=True)
def _clothoid_delta(psi, k0, c, d):
    """Displacement (dx, dy) after arc length d from heading psi, curvature k0, sharpness c."""
    h = 0.5 * d
    sx = sy = 0.0
    for j in range(8):
        u = h * (_GL_X[j] + 1.0)
        a = psi + u * (k0 + 0.5 * c * u)
        sx += _GL_W[j] * math.cos(a)
        sy += _GL_W[j] * math.sin(a)
    return h * sx, h * sy


@njit(cache=True)
def _heading_at(g, p, u):
    """Heading of piece p (its offset in g) at local arc length u."""
    return g[p + _P_PSI] + u * (g[p + _P_K0] + 0.5 * g[p + _P_C] * u)


@njit(cache=True)
def _curv_at(g, p, u):
    return g[p + _P_K0] + g[p + _P_C] * u


@njit(cache=True)
def _point(g, p, u):
    """(x, y) of piece p at local arc length u in [0, L] (also fine slightly outside)."""
    kind = g[p + _P_KIND]
    if kind == STRAIGHT:
        return g[p + _P_X] + u * g[p + _P_COS], g[p + _P_Y] + u * g[p + _P_SIN]
    if kind == ARC:
        k = g[p + _P_K0]
        if not abs(k * u) >= 1e-6:   # series: avoids cancellation for tiny angles (and k = 0 for a NaN u)
            a = g[p + _P_PSI] + 0.5 * k * u
            return g[p + _P_X] + u * math.cos(a), g[p + _P_Y] + u * math.sin(a)
        p1 = g[p + _P_PSI] + k * u
        return (g[p + _P_X] + (math.sin(p1) - g[p + _P_SIN]) / k,
                g[p + _P_Y] - (math.cos(p1) - g[p + _P_COS]) / k)
    n = int(g[p + _P_NK])
    r = u / (g[p + _P_L] / n)
    if not r > 0.0:           # also NaN: knot 0 (the result is NaN anyway)
        i = 0
    elif r >= n:
        i = n
    else:
        i = int(round(r))     # the nearest knot (round half to even, as Python's round)
    q = int(g[p + _P_KNOT]) + _KNOT * i
    u0 = g[q]
    dx, dy = _clothoid_delta(_heading_at(g, p, u0), _curv_at(g, p, u0), g[p + _P_C], u - u0)
    return g[q + 1] + dx, g[q + 2] + dy


@njit(cache=True)
def _piece(g, s):
    """Offset in g of the piece holding s (bisect_right over the starts, first piece below 0)."""
    p0 = int(g[_H_PIECES])
    lo, hi = 0, int(g[_H_N])
    while lo < hi:
        mid = (lo + hi) // 2
        if s < g[p0 + _PIECE * mid + _P_S0]:
            hi = mid
        else:
            lo = mid + 1
    i = lo - 1
    return p0 + _PIECE * (i if i > 0 else 0)


@njit(cache=True)
def _pose(g, s):
    """(x, y, heading, curvature) at arc length s; straight extensions outside [0, length]."""
    if s < 0.0:
        psi = g[_H_PSI0]
        return g[_H_X0] + s * math.cos(psi), g[_H_Y0] + s * math.sin(psi), psi, 0.0
    if s > g[_H_LEN]:
        psi = g[_H_PSIE]
        d = s - g[_H_LEN]
        return g[_H_XE] + d * math.cos(psi), g[_H_YE] + d * math.sin(psi), psi, 0.0
    p = _piece(g, s)
    u = s - g[p + _P_S0]
    x, y = _point(g, p, u)
    return x, y, _heading_at(g, p, u), _curv_at(g, p, u)


@njit(cache=True)
def _curvature(g, s):
    if s < 0.0 or s > g[_H_LEN]:
        return 0.0
    p = _piece(g, s)
    return _curv_at(g, p, s - g[p + _P_S0])


@njit(cache=True)
def _build(kinds, lengths, k_start, k_end, x0, y0, psi0):
    """The flat array g of a path (see the layout above): pieces placed end to end from the start
    pose, clothoid knots every KNOT_STEP m, coarse table every GLOBAL_STEP m, empty memo, no twin."""
    n_seg = len(kinds)
    n_knots = 0
    for j in range(n_seg):
        if kinds[j] == CLOTHOID:
            n_knots += max(1, int(math.ceil(lengths[j] / KNOT_STEP))) + 1
    total = 0.0
    for j in range(n_seg):
        total += lengths[j]
    n_coarse = max(2, int(math.ceil(total / GLOBAL_STEP)) + 1)
    p0 = _HEADER
    k_off = p0 + _PIECE * n_seg
    c_off = k_off + _KNOT * n_knots
    g = np.zeros(c_off + _COARSE * n_coarse + _MEMO * PROJECTION_MEMO_SIZE + _MEMO_SETS + _SLOT * TWIN_SLOTS)
    g[_H_N] = n_seg
    g[_H_PIECES] = p0
    g[_H_X0], g[_H_Y0], g[_H_PSI0] = x0, y0, psi0
    s, x, y, psi = 0.0, x0, y0, psi0
    q = k_off
    for j in range(n_seg):
        p = p0 + _PIECE * j
        L = lengths[j]
        g[p + _P_KIND], g[p + _P_S0], g[p + _P_L] = kinds[j], s, L
        g[p + _P_X], g[p + _P_Y], g[p + _P_PSI] = x, y, psi
        g[p + _P_COS], g[p + _P_SIN] = math.cos(psi), math.sin(psi)
        g[p + _P_K0] = k_start[j]
        g[p + _P_C] = (k_end[j] - k_start[j]) / L
        if kinds[j] == CLOTHOID:
            n = max(1, int(math.ceil(L / KNOT_STEP)))
            g[p + _P_KNOT], g[p + _P_NK] = q, n
            g[q], g[q + 1], g[q + 2] = 0.0, x, y
            xk, yk = x, y
            for i in range(n):
                u0, u1 = L * i / n, L * (i + 1) / n
                dx, dy = _clothoid_delta(_heading_at(g, p, u0), _curv_at(g, p, u0), g[p + _P_C], u1 - u0)
                xk, yk = xk + dx, yk + dy
                q += _KNOT
                g[q], g[q + 1], g[q + 2] = u1, xk, yk
            q += _KNOT
            x, y = xk, yk
        else:
            x, y = _point(g, p, L)
        psi = _heading_at(g, p, L)
        s = s + L
    g[_H_LEN] = s
    g[_H_XE], g[_H_YE], g[_H_PSIE] = x, y, psi
    n = n_coarse           # total == s: the same sum in the same order
    g[_H_NCOARSE], g[_H_COARSE] = n, c_off
    for i in range(n):
        si = s * i / (n - 1)
        xi, yi, _, _ = _pose(g, si)
        r = c_off + _COARSE * i
        g[r], g[r + 1], g[r + 2] = si, xi, yi
    g[_H_MEMO] = c_off + _COARSE * n_coarse
    g[_H_WAYS] = g[_H_MEMO] + _MEMO * PROJECTION_MEMO_SIZE
    g[_H_SLOTS] = g[_H_WAYS] + _MEMO_SETS
    _memo_clear(g)
    return g


# ---------------------------------------------------------------------- compiled projection

@njit(cache=True)
def _newton(g, px, py, s):
    """Newton on the orthogonality condition from s: (s, lateral_error, heading, curvature, converged)."""
    for _ in range(12):
        x, y, psi, k = _pose(g, s)
        c, sn = math.cos(psi), math.sin(psi)
        dx, dy = px - x, py - y
        along = dx * c + dy * sn
        lat = -dx * sn + dy * c
        den = 1.0 - k * lat
        if den < 0.2:
            den = 0.2  # far inside a tight bend: damped step
        step = along / den
        if step > 10.0:
            step = 10.0
        elif step < -10.0:
            step = -10.0
        s += step
        if abs(step) < 1e-10:
            x, y, psi, k = _pose(g, s)
            c, sn = math.cos(psi), math.sin(psi)
            return s, -(px - x) * sn + (py - y) * c, psi, k, True
    x, y, psi, k = _pose(g, s)
    c, sn = math.cos(psi), math.sin(psi)
    return s, -(px - x) * sn + (py - y) * c, psi, k, False


@njit(cache=True)
def _global(g, px, py):
    """Coarse search: the knot nearest to (px, py), or a point on a straight extension."""
    best, d2 = 0.0, math.inf
    c0 = int(g[_H_COARSE])
    for i in range(int(g[_H_NCOARSE])):
        r = c0 + _COARSE * i
        e = (px - g[r + 1]) ** 2 + (py - g[r + 2]) ** 2
        if e < d2:
            best, d2 = g[r], e
    # beyond the ends: the straight extensions
    for end in range(2):
        if end == 0:
            s_end, x, y, psi = 0.0, g[_H_X0], g[_H_Y0], g[_H_PSI0]
        else:
            s_end, x, y, psi = g[_H_LEN], g[_H_XE], g[_H_YE], g[_H_PSIE]
        along = (px - x) * math.cos(psi) + (py - y) * math.sin(psi)
        if (s_end == 0.0 and along < 0.0) or (s_end > 0.0 and along > 0.0):
            lat = -(px - x) * math.sin(psi) + (py - y) * math.cos(psi)
            if lat * lat < d2:
                best, d2 = s_end + along, lat * lat
    return best


@njit(cache=True)
def _memo_clear(g):
    """Empty memo: keys x = NaN (equal to nothing), every set's next row to replace = 0."""
    m0, w0 = int(g[_H_MEMO]), int(g[_H_WAYS])
    for i in range(PROJECTION_MEMO_SIZE):
        g[m0 + _MEMO * i] = math.nan
    for i in range(_MEMO_SETS):
        g[w0 + i] = 0.0


@njit(cache=True)
def _memo_set(g, x, y):
    """The memo set of (x, y): a multiplicative hash of the two floats' bits."""
    g[_H_SCRATCH] = x
    bits = g.view(np.int64)
    h = bits[_H_SCRATCH] * 0x1E3779B97F4A7C15
    g[_H_SCRATCH] = y
    h ^= bits[_H_SCRATCH] * 0x42B2AE3D27D4EB4F
    return (h >> 40) & (_MEMO_SETS - 1)


@njit(cache=True)
def _memo_find(g, k, x, y, has_s0, s0):
    """Offset of the row keyed (x, y, s0) in memo set k, or -1."""
    r = int(g[_H_MEMO]) + _MEMO * MEMO_WAYS * k
    for _ in range(MEMO_WAYS):
        if g[r] == x and g[r + 1] == y and g[r + 2] == has_s0 and (not has_s0 or g[r + 3] == s0):
            return r
        r += _MEMO
    return -1


@njit(cache=True)
def _memo_add(g, k, x, y, has_s0, s0, s, e, psi, k_path):
    """Remember a projection in memo set k (replacing the set's oldest row)."""
    w = int(g[_H_WAYS]) + k
    way = int(g[w])
    g[w] = (way + 1) % MEMO_WAYS
    r = int(g[_H_MEMO]) + _MEMO * (MEMO_WAYS * k + way)
    g[r], g[r + 1], g[r + 2], g[r + 3] = x, y, has_s0, s0
    g[r + 4], g[r + 5], g[r + 6], g[r + 7] = s, e, psi, k_path


@njit(cache=True)
def project_point(g, slot, x, y, has_hint, s_hint):
    """(s, lateral_error, heading, curvature) of the closest path point to (x, y), from s_hint
    (has_hint) or twin ``slot``'s previous s; the slot's s is updated (see Trajectory.project).

    The compiled form of ``Trajectory.project`` for other compiled code (the pilot, the metrics):
    ``g, slot = trajectory._geo, trajectory._slot``."""
    st = int(g[_H_SLOTS]) + _SLOT * slot
    if has_hint:
        has_s0, s0 = 1.0, s_hint
    else:
        has_s0, s0 = g[st], g[st + 1]
    # memo key: not for signed zeros (0.0 == -0.0 as keys, but not necessarily as inputs)
    keyed = x != 0.0 and y != 0.0 and (not has_s0 or s0 != 0.0)
    m = _memo_set(g, x, y) if keyed else 0
    r = _memo_find(g, m, x, y, has_s0, s0) if keyed else -1
    if r >= 0:
        s, e, psi, k = g[r + 4], g[r + 5], g[r + 6], g[r + 7]
    else:
        ok = False
        if has_s0:
            s, e, psi, k, ok = _newton(g, x, y, s0)
            if ok and abs(s - s0) > MAX_LOCAL_JUMP:
                ok = False
        if not ok:
            s, e, psi, k, _ = _newton(g, x, y, _global(g, x, y))
        if keyed:
            _memo_add(g, m, x, y, has_s0, s0, s, e, psi, k)
    g[st], g[st + 1] = 1.0, s
    return s, e, psi, k


@dataclass
class Trajectory:
    """Start pose (x0, y0 m, psi0 rad) and pieces in driving order (see module docstring)."""
    x0: float = 0.0
    y0: float = 0.0
    psi0: float = 0.0
    segments: List[Segment] = field(default_factory=list)

    def __post_init__(self):
        for name in ("x0", "y0", "psi0"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"trajectory {name} must be finite")
        if not self.segments:
            raise ValueError("a trajectory needs at least one segment")
        self.segments = list(self.segments)
        col = [np.array([getattr(sg, f) for sg in self.segments], dtype=float)
               for f in ("length", "curvature_start", "curvature_end")]
        kinds = np.array([sg.kind for sg in self.segments], dtype=np.int64)
        self._geo = _build(kinds, *col, float(self.x0), float(self.y0), float(self.psi0))
        self._geo[_H_NSLOTS] = 1
        self._slot = 0
        g = self._geo
        self.length = float(g[_H_LEN])
        self.end_pose = (float(g[_H_XE]), float(g[_H_YE]), float(g[_H_PSIE]))

    # ------------------------------------------------------------------ evaluation
    def pose(self, s):
        """(x, y, heading, curvature) at arc length s; straight extensions outside [0, length]."""
        return _pose(self._geo, float(s))

    def curvature(self, s):
        return _curvature(self._geo, float(s))

    def heading(self, s):
        return self.pose(s)[2]

    # ------------------------------------------------------------------ projection
    def reset_projection(self):
        g = self._geo
        g[int(g[_H_SLOTS]) + _SLOT * self._slot] = 0.0

    def twin(self):
        """The same path for a second user: its own projection state, the memo of projections shared
        (with up to TWIN_SLOTS - 1 twins; further twins start a memo of their own)."""
        t = copy.copy(self)
        g = self._geo
        if g[_H_NSLOTS] >= TWIN_SLOTS:
            g = t._geo = g.copy()
            g[_H_NSLOTS] = 0.0
            _memo_clear(g)
        t._slot = int(g[_H_NSLOTS])
        g[_H_NSLOTS] += 1.0
        t.reset_projection()
        return t

    def project(self, x, y, s_hint=None):
        """(s, lateral_error, heading, curvature) of the closest path point to (x, y).

        Local search from ``s_hint`` or the previous call's s; global search when there is none,
        when Newton fails, or when the local result jumps more than MAX_LOCAL_JUMP."""
        if s_hint is None:
            return project_point(self._geo, self._slot, float(x), float(y), False, 0.0)
        return project_point(self._geo, self._slot, float(x), float(y), True, float(s_hint))

    # ------------------------------------------------------------------ messages / dicts
    def to_dict(self):
        return {"x0": self.x0, "y0": self.y0, "psi0": self.psi0,
                "segments": [{"kind": s.kind, "length": s.length, "curvature_start": s.curvature_start,
                              "curvature_end": s.curvature_end} for s in self.segments]}

    @classmethod
    def from_msg(cls, msg):
        """From an ``iesp_msgs/Trajectory`` (or anything with the same attributes)."""
        return cls(float(msg.x0), float(msg.y0), float(msg.psi0),
                   [Segment(int(s.kind), float(s.length), float(s.curvature_start), float(s.curvature_end))
                    for s in msg.segments])


# ---------------------------------------------------------------------- builders

def lateral_shift(offset, length):
    """Four clothoids (0 -> k -> 0 -> -k -> 0, each ``length``/4) that move the path sideways by
    ``offset`` m (+ = left) over ``length`` m of arc, ending parallel to the start heading.
    k is solved on the exact geometry (secant on the clothoid integral)."""
    if not (math.isfinite(offset) and math.isfinite(length) and length > 0.0):
        raise ValueError("lateral_shift needs a finite offset and a length > 0")
    if offset == 0.0:
        return [Segment.straight(length)]
    q = length / 4.0

    def lateral(k):
        segs = [Segment.clothoid(q, 0.0, k), Segment.clothoid(q, k, 0.0),
                Segment.clothoid(q, 0.0, -k), Segment.clothoid(q, -k, 0.0)]
        return Trajectory(0.0, 0.0, 0.0, segs).end_pose[1], segs

    k1 = offset / (q * q * 4.0)          # small-angle estimate: offset = 4 k q^2
    k0 = 0.9 * k1
    f0, f1 = lateral(k0)[0] - offset, lateral(k1)[0] - offset
    for _ in range(30):
        if f1 == f0:
            break
        k2 = k1 - f1 * (k1 - k0) / (f1 - f0)
        k0, f0 = k1, f1
        k1 = k2
        f1 = lateral(k1)[0] - offset
        if abs(f1) < 1e-12:
            break
    if abs(f1) > 1e-6 or abs(k1) * q > 0.5 * math.pi:
        raise ValueError(f"lateral_shift: no clothoid S-curve for offset {offset} m over {length} m")
    return lateral(k1)[1]


def bend(radius, arc_length, entry_length=0.0, exit_length=0.0):
    """Clothoid entry (0 -> 1/radius), arc, clothoid exit (1/radius -> 0). radius < 0 = right."""
    k = 1.0 / radius
    segs = []
    if entry_length > 0.0:
        segs.append(Segment.clothoid(entry_length, 0.0, k))
    segs.append(Segment.arc(arc_length, k))
    if exit_length > 0.0:
        segs.append(Segment.clothoid(exit_length, k, 0.0))
    return segs
