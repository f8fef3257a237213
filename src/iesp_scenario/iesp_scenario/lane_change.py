"""ISO 3888 double lane changes: the cone lanes for a car's width, and the cone-touch check.

ROS-free and numpy-only: the procedures (``iesp_tools.lane_change``) build the path and run the
car; this module only says where the cones are and whether the car's body touched a lane boundary.

Course frame: x forward from the entry gate (the start of section 1), y to the left (ISO 8855),
y = 0 on the centreline of lane 1; the change is to the left (``side`` = -1 mirrors it).

The tracks (``shared/reference/anchors.md``, "Regulatory ESC test"; b = the car's width without
mirrors, ``body.width`` of the car file):

==========  ==========================  =====================================================
standard    sections (m)                gated lanes (sections 1, 3, 5): width; placement
==========  ==========================  =====================================================
ISO 3888-1  15 / 30 / 25 / 25 / 15      1.1 b + 0.25, 1.2 b + 0.25, 1.3 b + 0.25; lane 3's
                                        near-side boundary 3.5 m beyond lane 1's
ISO 3888-2  12 / 13.5 / 11 / 12.5 / 12  1.1 b + 0.25, b + 1, 3 m; lane 3's near-side boundary
                                        1 m beyond lane 1's far-side boundary
==========  ==========================  =====================================================

Sections 2 and 4 are free (no cones). Lane 5's near-side boundary is in line with lane 1's (the
car comes back to its lane). "Near side" is the side the car leaves from (the right for a change
to the left). The ISO 3888-2 widths and the placement of both tracks follow the implementation of
Project Chrono (``src/demos/vehicle/controllers/demo_VEH_Controller_DLC.cpp``, ISO3888_Wrapper:
lane 3 of -2 ``b + 1`` wide at ``w1/2 + 1 + w3/2`` from lane 1's centre, lane 5 ``3.0`` m, lanes 1
and 5 aligned on the near side); the one difference: Chrono places -1's lane 3 with its near-side
boundary 3.5 m from lane 1's *centreline*, this module 3.5 m from lane 1's near-side *boundary*
(the lateral offset between the same-side cone lines; the standard's text is not at hand, which
reading it draws is an open question). For ISO 3888-2's lane 5 another reading is
1.3 b + 0.25 "but not less than 3 m": for b up to 2.115 m it is the same 3 m.

The track limits are the lines tangent to the cones' bases (ISO 3888-2, 4.2); a cone is touched
when the car's body crosses one: :func:`cone_touches` clips the body rectangle (its corners from
the GC pose and the car file's length, width and front overhang) to each gated lane's x span and
compares its y extent with the lane's boundaries, at every sample of the run.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: sections of each track [m]: 1 (gated), 2 (free), 3 (gated), 4 (free), 5 (gated)
SECTIONS = {"iso3888-1": (15.0, 30.0, 25.0, 25.0, 15.0),
            "iso3888-2": (12.0, 13.5, 11.0, 12.5, 12.0)}
#: width of lanes 1, 3, 5 as (factor, constant) [-, m]: factor b + constant
LANE_WIDTHS = {"iso3888-1": ((1.1, 0.25), (1.2, 0.25), (1.3, 0.25)),
               "iso3888-2": ((1.1, 0.25), (1.0, 1.0), (0.0, 3.0))}
#: lateral offset of lane 3 [m] and what it is measured from: "near" (lane 3's near-side boundary
#: from lane 1's near-side boundary) or "far" (from lane 1's far-side boundary: the gap between them)
OFFSETS = {"iso3888-1": (3.5, "near"), "iso3888-2": (1.0, "far")}
TITLES = {"iso3888-1": "ISO 3888-1 double lane change", "iso3888-2": "ISO 3888-2 obstacle avoidance"}
STANDARDS = tuple(SECTIONS)


@dataclass(frozen=True)
class Lane:
    """A gated lane of the course (course frame, m)."""
    section: int          # 1, 3 or 5
    x0: float             # entry of the lane
    x1: float             # exit of the lane
    y_right: float        # right boundary (the cone line tangent)
    y_left: float         # left boundary

    @property
    def width(self) -> float:
        return self.y_left - self.y_right

    @property
    def centre(self) -> float:
        return 0.5 * (self.y_left + self.y_right)


@dataclass(frozen=True)
class Course:
    """The cone lanes of one standard for a car of width b (course frame)."""
    standard: str
    b: float
    sections: tuple       # the five section lengths [m]
    lanes: tuple          # Lane of sections 1, 3, 5

    @property
    def length(self) -> float:
        """[m] entry gate to exit gate."""
        return float(sum(self.sections))

    @property
    def title(self) -> str:
        return TITLES[self.standard]

    def cones(self):
        """(x, y) of the cones [m] as the figures of the standards draw them: each gated lane's two
        boundaries at its entry, middle and exit (the lines are what is checked, not these points)."""
        pts = [(x, y) for ln in self.lanes for x in (ln.x0, 0.5 * (ln.x0 + ln.x1), ln.x1)
               for y in (ln.y_right, ln.y_left)]
        return np.array(pts)


def lane_widths(standard: str, b: float) -> tuple:
    """Widths of lanes 1, 3, 5 [m] for a car of width ``b`` [m]."""
    _check(standard, b)
    return tuple(f * b + c for f, c in LANE_WIDTHS[standard])


def course(standard: str, b: float, side: float = 1.0) -> Course:
    """The :class:`Course` of ``standard`` (``iso3888-1`` | ``iso3888-2``) for a car ``b`` m wide,
    the change to the left (``side`` = 1) or to the right (-1)."""
    if side not in (1.0, -1.0):
        raise ValueError(f"side must be 1 (left) or -1 (right), got {side!r}")
    w1, w3, w5 = lane_widths(standard, b)
    offset, origin = OFFSETS[standard]
    near1 = -0.5 * w1                                   # lane 1's near-side boundary (a change to the left)
    near3 = near1 + offset if origin == "near" else 0.5 * w1 + offset
    starts = np.concatenate(([0.0], np.cumsum(SECTIONS[standard])))
    lanes = []
    for i, (near, w) in enumerate(((near1, w1), (near3, w3), (near1, w5))):
        lo, hi = near, near + w                         # y of the right and left boundaries (to the left)
        if side < 0:
            lo, hi = -hi, -lo
        lanes.append(Lane(2 * i + 1, float(starts[2 * i]), float(starts[2 * i + 1]), float(lo), float(hi)))
    return Course(standard, float(b), SECTIONS[standard], tuple(lanes))


def _check(standard, b):
    if standard not in SECTIONS:
        raise ValueError(f"standard must be one of {', '.join(STANDARDS)}, got {standard!r}")
    if not (isinstance(b, (int, float)) and np.isfinite(b) and 0.5 < b < 3.0):
        raise ValueError(f"car width b must be in (0.5, 3.0) m, got {b!r}")


def body_corners(x, y, yaw, front, rear, half_width):
    """Corners of the body rectangle [m], arrays of shape (n, 4) (x and y): front left, front
    right, rear right, rear left, from the GC pose (x, y, yaw) and the outline (``front`` m ahead
    of the GC, ``rear`` m behind it, ``half_width`` m to each side)."""
    x, y, yaw = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (x, y, yaw))
    lx = np.array([front, front, -rear, -rear])
    ly = np.array([half_width, -half_width, -half_width, half_width])
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    return x[:, None] + c * lx - s * ly, y[:, None] + s * lx + c * ly


@dataclass(frozen=True)
class Touch:
    """A cone boundary crossed by the body: the first sample of the first crossing of a lane side."""
    section: int          # 1, 3, 5
    side: str             # "left" | "right"
    index: int            # sample of the run
    depth: float          # m beyond the boundary at that sample


def lateral_extent(cx, cy, x0, x1):
    """(y_min, y_max) [m] per sample of the body polygon (corners ``cx``, ``cy``, shape (n, 4), in
    order around it) clipped to the strip x0 <= x <= x1; NaN where the body is not over the strip.
    Exact for a convex polygon: the extremes of the clipped polygon are corners inside the strip or
    crossings of its edges with x = x0 and x = x1."""
    big = np.inf
    inside = (cx >= x0) & (cx <= x1)
    y_max = np.where(inside, cy, -big).max(axis=1)
    y_min = np.where(inside, cy, big).min(axis=1)
    qx, qy = np.roll(cx, -1, axis=1), np.roll(cy, -1, axis=1)
    dx = qx - cx
    for xb in (x0, x1):
        crosses = ((cx - xb) * (qx - xb) <= 0.0) & (dx != 0.0)
        yb = cy + (xb - cx) * (qy - cy) / np.where(dx != 0.0, dx, 1.0)
        y_max = np.maximum(y_max, np.where(crosses, yb, -big).max(axis=1))
        y_min = np.minimum(y_min, np.where(crosses, yb, big).min(axis=1))
    over = np.isfinite(y_max)
    return np.where(over, y_min, np.nan), np.where(over, y_max, np.nan)


def cone_touches(c: Course, x, y, yaw, outline) -> list:
    """Every lane side whose boundary the body crossed in the run (course frame poses of the GC,
    one per sample; ``outline`` = (front, rear, half width) m, ``VehicleParams.body_outline()``), as
    :class:`Touch` in the order of their first sample (empty: no cone touched)."""
    cx, cy = body_corners(x, y, yaw, *outline)
    found = []
    for ln in c.lanes:
        y_min, y_max = lateral_extent(cx, cy, ln.x0, ln.x1)
        with np.errstate(invalid="ignore"):
            for side, beyond in (("left", y_max - ln.y_left), ("right", ln.y_right - y_min)):
                hit = np.flatnonzero(beyond > 0.0)
                if hit.size:
                    found.append(Touch(ln.section, side, int(hit[0]), float(beyond[hit[0]])))
    return sorted(found, key=lambda t: t.index)


def clearance(c: Course, x, y, yaw, outline) -> float:
    """[m] the smallest distance of the body to a gated lane's boundary over the run (negative: the
    largest crossing), the same clipping as :func:`cone_touches`."""
    cx, cy = body_corners(x, y, yaw, *outline)
    gaps = []
    for ln in c.lanes:
        y_min, y_max = lateral_extent(cx, cy, ln.x0, ln.x1)
        over = np.isfinite(y_max)
        if over.any():
            gaps.append(min(np.min(ln.y_left - y_max[over]), np.min(y_min[over] - ln.y_right)))
    return float(min(gaps)) if gaps else float("inf")


def reached_exit(c: Course, x, outline) -> bool:
    """Whether the whole body passed the exit gate (the GC ``outline[1]`` m, the rear, beyond it)
    at some sample: a car that spun or stopped inside the course has not passed it."""
    return bool(np.any(np.asarray(x, dtype=float) - outline[1] >= c.length))
