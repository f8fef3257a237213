# One parametric piece of the required path (see Trajectory). Curvature varies linearly
# with arc length from curvature_start to curvature_end (a clothoid; equal values give a
# straight line or a circular arc).

uint8 STRAIGHT=0
uint8 ARC=1
uint8 CLOTHOID=2

# one of STRAIGHT, ARC, CLOTHOID
uint8 kind
# [m] arc length, > 0
float64 length
# [1/m] curvature at the start, positive = bend to the left
float64 curvature_start
# [1/m] curvature at the end
float64 curvature_end
