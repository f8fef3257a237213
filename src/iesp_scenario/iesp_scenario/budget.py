"""The friction budget of a burst scenario: can the remaining grip hold the path at all?

A physical-limit check for the runs that no controller holds even with the true states (the
estimation-vs-control diagnostic, ``iesp_tools.inprocess --truth``). In steady cornering at the
speed V the burst comes at, on the path's tightest curvature kappa (for a bend its arc; for the
straight preset the stop aside's peak, 8 d / L^2), the path asks the lateral force

    F_demand = m V^2 kappa                 (the front axle m V^2 kappa l_r / l, the rear l_f / l)

and the tyres can give at most

    F_grip = sum_i mu_i Fz_i,  mu_i = road mu (peak) for a sound tyre, mu_trasv_burst for the burst one,

with the steady loads Fz_i at that lateral acceleration (static axle shares, lateral transfer
m a_y h_G split by the roll stiffness ratio, eq. 6-8; the outer wheels of the bend gain it; on a
straight, whose pull-over curves both ways, the burst wheel is taken as the outer one: the worse
case). A fully deflated tyre (after ``deflation_duration``) carries its whole load on its sliding
friction (the plant's eq. 2). ``ratio = F_demand / F_grip`` > 1: no controller can hold that path
at that speed (it has to slow down or leave the path); an axle's ratio > 1: that axle slides
(the rear: the car oversteers into a spin unless the yaw moment is held by braking, which spends
friction too).

Limits: steady state (no transients, no longitudinal force: braking to slow down spends the
same friction); loads without the deflated tyre's radius drop; V is the speed the preset holds
until the burst (``scenario.initial_speed``; the straight presets above the car's top speed
coast down a little before it: pass ``speed``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from iesp_common.constants import G
from iesp_common.wheels import FL, FR, RL, RR

from .scenario import Scenario, ScenarioError


@dataclass(frozen=True)
class Budget:
    speed: float              # m/s, V at the burst
    curvature: float          # 1/m, the path's tightest (signed: + left)
    lateral_acceleration: float   # m/s^2, V^2 |kappa|
    loads: tuple              # N, steady Fz per wheel (FL FR RL RR) at that a_y
    mu: tuple                 # 1, each tyre's friction coefficient (the burst tyre's mu_trasv_burst)
    demand: float             # N, m V^2 |kappa|
    grip: float               # N, sum mu_i Fz_i
    demand_front: float       # N
    grip_front: float         # N
    demand_rear: float        # N
    grip_rear: float          # N

    @property
    def ratio(self) -> float:
        """Lateral demand / available grip of the four tyres (> 1: the path cannot be held)."""
        return self.demand / self.grip if self.grip > 0.0 else math.inf

    @property
    def ratio_front(self) -> float:
        return self.demand_front / self.grip_front if self.grip_front > 0.0 else math.inf

    @property
    def ratio_rear(self) -> float:
        return self.demand_rear / self.grip_rear if self.grip_rear > 0.0 else math.inf


def tightest_curvature(scenario: Scenario) -> float:
    """The path's curvature of largest magnitude (signed, 1/m; 0 for a straight path)."""
    k = 0.0
    for piece in scenario.trajectory_spec["segments"]:   # after expansion: a lateral shift is its clothoids
        for c in (piece["curvature_start"], piece["curvature_end"]):
            if abs(c) > abs(k):
                k = c
    return k


def steady_loads(p, ay: float, outer_left: bool) -> tuple:
    """Fz per wheel (N, FL FR RL RR) in steady cornering at |a_y| = ``ay`` (car ``p``:
    VehicleParams): static axle shares, the lateral transfer m a_y h_G split by the roll
    stiffness ratio onto each axle's track; the outer side gains it. A wheel that would lift is 0."""
    l = p.wheelbase
    kf, kr = p.roll_stiffness()
    axle = (p.mass * G * p.lr / l, p.mass * G * p.lf / l)
    moment = p.mass * ay * p.cg_height
    transfer = (moment * kf / (kf + kr) / p.track_front, moment * kr / (kf + kr) / p.track_rear)
    fz = [0.0] * 4
    for (left, right), w, d in (((FL, FR), axle[0], transfer[0]), ((RL, RR), axle[1], transfer[1])):
        outer, inner = (left, right) if outer_left else (right, left)
        fz[outer], fz[inner] = 0.5 * w + d, max(0.5 * w - d, 0.0)
    return tuple(fz)


def friction_budget(scenario: Scenario, speed: float | None = None) -> Budget:
    """The lateral demand of ``scenario``'s path at the burst speed against the grip of its tyres
    with the burst tyre fully deflated (module doc). ``speed`` (m/s): V at the burst (default: the
    scenario's initial speed, held by the presets until the burst). ScenarioError without a burst."""
    bursts = scenario.events_of("burst")
    if not bursts:
        raise ScenarioError(f"{scenario.source}: field 'burst' = None: the friction budget is that of a burst")
    burst = bursts[0]
    wheel = burst.wheels.index(True)
    mu_burst = burst.param("mu_trasv_burst")
    p = scenario.vehicle_params()
    v = scenario.initial_speed if speed is None else float(speed)
    k = tightest_curvature(scenario)
    ay = v * v * abs(k)
    # a right bend (k < 0) loads the left wheels; a straight: the burst wheel outer (the worse case)
    outer_left = k < 0.0 if k != 0.0 else wheel in (FL, RL)
    fz = steady_loads(p, ay, outer_left)
    mu = tuple(mu_burst if i == wheel else scenario.road_mu for i in range(4))
    grip = [mu[i] * fz[i] for i in range(4)]
    l = p.wheelbase
    demand = p.mass * ay
    return Budget(speed=v, curvature=k, lateral_acceleration=ay, loads=fz, mu=mu, demand=demand, grip=sum(grip),
                  demand_front=demand * p.lr / l, grip_front=grip[FL] + grip[FR],
                  demand_rear=demand * p.lf / l, grip_rear=grip[RL] + grip[RR])


#: the highest speed holdable_speed looks at [m/s] (430 km/h: the scenario's bound on speeds)
MAX_SPEED = 120.0


def holdable_speed(scenario: Scenario, tol: float = 1e-3) -> float:
    """The highest speed (m/s, within ``tol``) at which the burst scenario's path is within the
    friction budget in total and on each axle (every ratio <= 1): how far the car has to slow down
    to hold its path after the burst. MAX_SPEED when even that is within it."""
    ok = lambda v: max((b := friction_budget(scenario, v)).ratio, b.ratio_front, b.ratio_rear) <= 1.0
    if ok(MAX_SPEED):
        return MAX_SPEED
    lo, hi = 0.0, MAX_SPEED
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo
