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
the orthogonality condition, started from the previous call's s (local search, a few
microseconds); a coarse global search over knots every ``GLOBAL_STEP`` m is used on the first call,
after ``reset_projection()``, or when Newton does not converge / jumps more than
``MAX_LOCAL_JUMP`` m. lateral_error > 0: the point is LEFT of the path. A projection is a pure
function of (x, y, starting s), so the last ``PROJECTION_MEMO_SIZE`` results are remembered, in a
memo that ``twin()`` copies share: a driver projecting, with its reaction delay, the very points
that the run's metrics projected before gets the same results without computing them again.
"""
from __future__ import annotations

import copy
import math
from bisect import bisect_right
from dataclasses import dataclass, field
from typing import List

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
PROJECTION_MEMO_SIZE = 256  # projections remembered (oldest forgotten first)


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


def _clothoid_delta(psi, k0, c, d):
    """Displacement (dx, dy) after arc length d from heading psi, curvature k0, sharpness c."""
    h = 0.5 * d
    sx = sy = 0.0
    for xi, wi in zip(_GL_X, _GL_W):
        u = h * (xi + 1.0)
        a = psi + u * (k0 + 0.5 * c * u)
        sx += wi * math.cos(a)
        sy += wi * math.sin(a)
    return h * sx, h * sy


class _Piece:
    """A segment placed at its start pose (x, y, psi) and arc length s0."""
    __slots__ = ("kind", "s0", "s1", "L", "x", "y", "psi", "cos_psi", "sin_psi", "k0", "c", "knots")

    def __init__(self, seg, s0, x, y, psi):
        self.kind, self.s0, self.L = seg.kind, s0, seg.length
        self.s1 = s0 + seg.length
        self.x, self.y, self.psi = x, y, psi
        self.cos_psi, self.sin_psi = math.cos(psi), math.sin(psi)
        self.k0 = seg.curvature_start
        self.c = (seg.curvature_end - seg.curvature_start) / seg.length
        self.knots = None
        if self.kind == CLOTHOID:
            n = max(1, int(math.ceil(self.L / KNOT_STEP)))
            knots = [(0.0, x, y)]
            xk, yk = x, y
            for i in range(n):
                u0, u1 = self.L * i / n, self.L * (i + 1) / n
                dx, dy = _clothoid_delta(self.heading(u0), self.curv(u0), self.c, u1 - u0)
                xk, yk = xk + dx, yk + dy
                knots.append((u1, xk, yk))
            self.knots = knots

    def curv(self, u):
        return self.k0 + self.c * u

    def heading(self, u):
        return self.psi + u * (self.k0 + 0.5 * self.c * u)

    def point(self, u):
        """(x, y) at local arc length u in [0, L] (also fine slightly outside)."""
        if self.kind == STRAIGHT:
            return self.x + u * self.cos_psi, self.y + u * self.sin_psi
        if self.kind == ARC:
            k = self.k0
            if abs(k * u) < 1e-6:   # series: avoids cancellation for tiny angles
                a = self.psi + 0.5 * k * u
                return self.x + u * math.cos(a), self.y + u * math.sin(a)
            p1 = self.psi + k * u
            return (self.x + (math.sin(p1) - self.sin_psi) / k,
                    self.y - (math.cos(p1) - self.cos_psi) / k)
        knots = self.knots
        n = len(knots) - 1
        step = self.L / n
        i = min(n, max(0, int(round(u / step))))
        u0, xk, yk = knots[i]
        dx, dy = _clothoid_delta(self.heading(u0), self.curv(u0), self.c, u - u0)
        return xk + dx, yk + dy

    def end_pose(self):
        x, y = self.point(self.L)
        if self.kind == CLOTHOID:
            _, x, y = self.knots[-1]
        return x, y, self.heading(self.L)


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
        pieces, s, x, y, psi = [], 0.0, float(self.x0), float(self.y0), float(self.psi0)
        for seg in self.segments:
            p = _Piece(seg, s, x, y, psi)
            pieces.append(p)
            x, y, psi = p.end_pose()
            s = p.s1
        self._pieces = pieces
        self._starts = [p.s0 for p in pieces]
        self.length = s
        self.end_pose = (x, y, psi)
        # coarse table for the global search
        n = max(2, int(math.ceil(self.length / GLOBAL_STEP)) + 1)
        self._coarse = [(self.length * i / (n - 1),) + self.pose(self.length * i / (n - 1))[:2]
                        for i in range(n)]
        self._s_prev = None
        self._projections = {}  # (x, y, starting s) -> (s, lateral_error, heading, curvature)

    # ------------------------------------------------------------------ evaluation
    def _piece(self, s):
        i = bisect_right(self._starts, s) - 1     # <= len - 1 always
        return self._pieces[i if i > 0 else 0]

    def pose(self, s):
        """(x, y, heading, curvature) at arc length s; straight extensions outside [0, length]."""
        if s < 0.0:
            return (self.x0 + s * math.cos(self.psi0), self.y0 + s * math.sin(self.psi0), self.psi0, 0.0)
        if s > self.length:
            x, y, psi = self.end_pose
            d = s - self.length
            return x + d * math.cos(psi), y + d * math.sin(psi), psi, 0.0
        p = self._piece(s)
        u = s - p.s0
        x, y = p.point(u)
        return x, y, p.heading(u), p.curv(u)

    def curvature(self, s):
        if s < 0.0 or s > self.length:
            return 0.0
        p = self._piece(s)
        return p.curv(s - p.s0)

    def heading(self, s):
        return self.pose(s)[2]

    # ------------------------------------------------------------------ projection
    def reset_projection(self):
        self._s_prev = None

    def twin(self):
        """The same path for a second user: its own projection state, the memo of projections shared."""
        t = copy.copy(self)
        t.reset_projection()
        return t

    def _newton(self, px, py, s):
        for _ in range(12):
            x, y, psi, k = self.pose(s)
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
                x, y, psi, k = self.pose(s)
                c, sn = math.cos(psi), math.sin(psi)
                return s, -(px - x) * sn + (py - y) * c, psi, k, True
        x, y, psi, k = self.pose(s)
        c, sn = math.cos(psi), math.sin(psi)
        return s, -(px - x) * sn + (py - y) * c, psi, k, False

    def _global(self, px, py):
        best, d2 = 0.0, math.inf
        for s, x, y in self._coarse:
            e = (px - x) ** 2 + (py - y) ** 2
            if e < d2:
                best, d2 = s, e
        # beyond the ends: the straight extensions
        for s_end, (x, y, psi) in ((0.0, (self.x0, self.y0, self.psi0)), (self.length, self.end_pose)):
            along = (px - x) * math.cos(psi) + (py - y) * math.sin(psi)
            if (s_end == 0.0 and along < 0.0) or (s_end > 0.0 and along > 0.0):
                lat = -(px - x) * math.sin(psi) + (py - y) * math.cos(psi)
                if lat * lat < d2:
                    best, d2 = s_end + along, lat * lat
        return best

    def project(self, x, y, s_hint=None):
        """(s, lateral_error, heading, curvature) of the closest path point to (x, y).

        Local search from ``s_hint`` or the previous call's s; global search when there is none,
        when Newton fails, or when the local result jumps more than MAX_LOCAL_JUMP."""
        s0 = self._s_prev if s_hint is None else s_hint
        # memo key: not for signed zeros (0.0 == -0.0 as keys, but not necessarily as inputs)
        key = (x, y, s0) if x and y and s0 != 0.0 else None
        out = self._projections.get(key)
        if out is None:
            res = None
            if s0 is not None:
                res = self._newton(x, y, s0)
                if not res[4] or abs(res[0] - s0) > MAX_LOCAL_JUMP:
                    res = None
            if res is None:
                res = self._newton(x, y, self._global(x, y))
            out = res[0], res[1], res[2], res[3]
            if key is not None:
                memo = self._projections
                if len(memo) >= PROJECTION_MEMO_SIZE:
                    del memo[next(iter(memo))]
                memo[key] = out
        self._s_prev = out[0]
        return out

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
