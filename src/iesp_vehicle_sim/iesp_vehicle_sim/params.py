"""Vehicle parameters: load one YAML file per car, validate every field, return frozen dataclasses.

The file is read by ``iesp_common.config.read_yaml`` (size, UTF-8 and alias limits) and checked
by the pydantic models below (:class:`CarFile`, one model per YAML section, built with
``iesp_common.schema`` like the scenario files; ``python -m iesp_vehicle_sim.params --schema``
prints their JSON Schema). Unknown keys are errors (a typo must not pass silently). A mistake
raises :class:`ParameterError` whose message names the file, the field (``section.name``, e.g.
``tyre.roads.wet.mu_slide_long``) and the value, one line per problem; nothing is silently clipped
or defaulted except the fields marked optional (``name``, ``tyre.pacejka``). SI units
throughout; angles in the YAML are in degrees (``*_deg``) and are stored in radians.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Literal, Optional

from pydantic import Field, ValidationError, model_validator

from iesp_common import limits
from iesp_common.config import read_yaml
from iesp_common.limits import Range
from iesp_common.schema import StrictModel, check_files_main, error_text, number, optional_number, problem

from .tyre import MagicCurve

ROAD_CONDITIONS = ("dry", "wet", "snow", "ice")
DRIVEN_AXLES = ("FWD", "RWD", "AWD")


class ParameterError(ValueError):
    """A parameter file is missing a field or holds a non-numeric, NaN or non-physical value."""


@dataclass(frozen=True)
class RoadCurves:
    """Pure-slip curve parameters of the undamaged tyre on one road condition (paper Figs. 2-3)."""
    mu_peak_long: float      # peak of mu_long(sigma) (-)
    sigma_peak: float        # slip at that peak (-)
    mu_slide_long: float     # mu_long at sigma = 1 (locked wheel) (-)
    mu_peak_trasv: float     # peak of mu_trasv(alpha) (-)
    alpha_peak: float        # slip angle at that peak, at the nominal load (rad)
    mu_slide_trasv: float    # mu_trasv at alpha = 90 deg (-)


@dataclass(frozen=True)
class PacejkaCoefficients:
    """Magic Formula coefficients of the ``pacejka`` inflated-tyre model (``tyre.PacejkaTyre``), all
    dimensionless, ISO 8855 signs (p_ky1 < 0). YAML block ``tyre.pacejka``, same names."""
    p_cx1: float     # shape factor C of Fx0
    p_dx1: float     # longitudinal peak mu at the nominal load
    p_ex1: float     # curvature factor E of Fx0 (<= 1)
    p_kx1: float     # longitudinal slip stiffness Kx/Fz
    p_cy1: float     # shape factor C of Fy0
    p_dy1: float     # lateral peak mu
    p_ey1: float     # curvature factor E of Fy0 (<= 1)
    p_ky1: float     # cornering stiffness Ky/Fz (1/rad, < 0)
    r_bx1: float     # slope factor of the combined-slip Fx reduction Gxa
    r_bx2: float     # variation of that slope with sigma
    r_cx1: float     # shape factor of Gxa
    r_ex1: float     # curvature factor of Gxa (<= 1)
    r_by1: float     # slope factor of the combined-slip Fy reduction Gyk
    r_by2: float     # variation of that slope with alpha
    r_cy1: float     # shape factor of Gyk
    r_ey1: float     # curvature factor of Gyk (<= 1)


@dataclass(frozen=True)
class VehicleParams:
    name: str
    source: Path
    # body
    mass: float
    inertia_roll: float
    inertia_pitch: float
    inertia_yaw: float
    lf: float
    lr: float
    cg_height: float
    track_front: float
    track_rear: float
    drag_area: float
    air_density: float
    # suspension (per wheel; wheel rates)
    spring_front: float
    spring_rear: float
    damper_front: float
    damper_rear: float
    antiroll_front: float
    antiroll_rear: float
    tyre_vertical_stiffness: float
    # wheels and tyres
    wheel_radius: float
    wheel_inertia: float
    rolling_resistance: float
    tyre_width: float
    lateral_stiffness_load_sensitivity: float
    nominal_load: float
    low_speed_velocity: float
    deflated_sliding_velocity: float
    # powertrain
    driven_axle: str
    max_engine_torque: float
    max_power: float
    max_overall_ratio: float
    driveline_efficiency: float
    awd_front_share: float
    # brakes
    brake_max_torque_front: float
    brake_max_torque_rear: float
    brake_time_constant: float
    brake_max_rate_front: float
    brake_max_rate_rear: float
    # burst (deflated tyre)
    deflated_radius_drop: float
    deflated_rolling_resistance_factor: float
    deflation_duration: float
    # road condition -> RoadCurves
    roads: dict = field(hash=False, compare=True)
    # optional tyre.pacejka block (None: absent; needed only by tyre model 'pacejka')
    pacejka: Optional[PacejkaCoefficients] = None
    # optional steering.ratio: steering-wheel angle / road-wheel angle (None: absent; needed only by
    # the steering robot, whose profiles are steering-wheel angles)
    steering_ratio: Optional[float] = None
    # optional body outline (None: absent; needed only by the ISO 3888 lane changes' cone check)
    body_width: Optional[float] = None       # m, b of ISO 3888 (without mirrors)
    body_length: Optional[float] = None      # m, bumper to bumper
    front_overhang: Optional[float] = None   # m, front bumper ahead of the front axle

    @property
    def wheelbase(self):
        return self.lf + self.lr

    @property
    def half_width(self):
        """[m] half the width over the tyres' outer edges, (max track + tyre width) / 2: the
        road-departure metric's car edge (the outer edge of the tyre on the lane marking is the
        lane-departure reference of Euro NCAP's lane support tests; the body's own width is not in
        the car file)."""
        return 0.5 * (max(self.track_front, self.track_rear) + self.tyre_width)

    def body_outline(self):
        """(front, rear, half width) [m] of the body rectangle from the GC (front bumper lf +
        front_overhang ahead, rear bumper body_length - that behind, half of body_width to each
        side); a ValueError naming the car file and the missing field when the file has none."""
        for name, key in (("body_width", "body.width"), ("body_length", "body.length"),
                          ("front_overhang", "body.front_overhang")):
            if getattr(self, name) is None:
                raise ValueError(f"{self.source}: field '{key}' = None: missing; the body outline "
                                 f"(body.width, body.length, body.front_overhang, m) is needed here")
        front = self.lf + self.front_overhang
        return front, self.body_length - front, 0.5 * self.body_width

    def roll_stiffness(self):
        """(K_rollF, K_rollR) in N m/rad: spring + anti-roll bar in series with the tyre (eq. 7).

        Per axle with half-track a: K = 2 a^2 k, k = (k_s + 2 k_arb) k_t / (k_s + 2 k_arb + k_t).
        """
        kt = self.tyre_vertical_stiffness
        out = []
        for ks, karb, track in ((self.spring_front, self.antiroll_front, self.track_front),
                                (self.spring_rear, self.antiroll_rear, self.track_rear)):
            kw = ks + 2.0 * karb
            out.append(0.5 * track * track * kw * kt / (kw + kt))
        return tuple(out)


# ---------------------------------------------------------------------- the schema (pydantic)

# the rules (units are the fields' own, given with each field)
POSITIVE = Range(0.0, math.inf, lo_open=True)
NON_NEGATIVE = Range(0.0, math.inf)
FRACTION = Range(0.0, 1.0)
OPEN_FRACTION = Range(0.0, 1.0, lo_open=True, hi_open=True)
EFFICIENCY = Range(0.0, 1.0, lo_open=True)
AT_LEAST_ONE = Range(1.0, math.inf)
PEAK_SLIP_ANGLE = Range(0.0, 45.0, "deg", lo_open=True, hi_open=True)
SHAPE = Range(0.0, 2.0, lo_open=True, hi_open=True)
CURVATURE_FACTOR = Range(-math.inf, 1.0)
NEGATIVE = Range(-math.inf, 0.0, hi_open=True)
FINITE = Range(-math.inf, math.inf)
POSITIVE_M = Range(0.0, math.inf, "m", lo_open=True)
NON_NEGATIVE_M = Range(0.0, math.inf, "m")
#: |wheelbase - (lf + lr)| allowed [m]
WHEELBASE_TOLERANCE = 1e-3


class Body(StrictModel):
    """The sprung body: mass, inertias, geometry and drag."""
    mass: number(POSITIVE, "total mass", "kg")
    inertia_roll: number(POSITIVE, "roll moment of inertia about the GC", "kg m^2")
    inertia_pitch: number(POSITIVE, "pitch moment of inertia about the GC", "kg m^2")
    inertia_yaw: number(POSITIVE, "yaw moment of inertia about the GC", "kg m^2")
    lf: number(POSITIVE, "GC to front axle", "m")
    lr: number(POSITIVE, "GC to rear axle", "m")
    wheelbase: number(POSITIVE, "wheelbase, lf + lr within 1 mm (a check of the two)", "m")
    cg_height: number(POSITIVE, "GC height above the road, below the track width", "m")
    track_front: number(POSITIVE, "front track width", "m")
    track_rear: number(POSITIVE, "rear track width", "m")
    drag_area: number(NON_NEGATIVE, "drag coefficient times frontal area, Cd A", "m^2")
    air_density: number(NON_NEGATIVE, "air density", "kg/m^3")
    width: optional_number(POSITIVE_M, "body width without mirrors (b of ISO 3888); only the ISO 3888 lane "
                           "changes need the body outline (width, length, front_overhang)") = None
    length: optional_number(POSITIVE_M, "body length, bumper to bumper, more than wheelbase + front_overhang") = None
    front_overhang: optional_number(NON_NEGATIVE_M, "front bumper ahead of the front axle") = None

    @model_validator(mode="after")
    def _geometry(self):
        if abs(self.lf + self.lr - self.wheelbase) > WHEELBASE_TOLERANCE:
            raise problem(f"must equal lf + lr = {self.lf + self.lr:.4f} m within 1 mm", self.wheelbase, "wheelbase")
        if self.cg_height >= min(self.track_front, self.track_rear):
            raise problem("must be below the track width (static stability factor t/2h > 0.5)", self.cg_height,
                          "cg_height")
        outline = (self.width, self.length, self.front_overhang)
        if any(v is not None for v in outline) and any(v is None for v in outline):
            name = ("width", "length", "front_overhang")[outline.index(None)]
            raise problem("missing: give the body outline whole (width, length, front_overhang) or none of it",
                          None, name)
        if self.length is not None and not self.length > self.wheelbase + self.front_overhang:
            raise problem(f"must exceed wheelbase + front_overhang = {self.wheelbase + self.front_overhang:g} m",
                          self.length, "length")
        return self


class Suspension(StrictModel):
    """Springs, dampers and anti-roll bars as wheel rates, per wheel; the tyre's vertical stiffness."""
    spring_front: number(POSITIVE, "front spring wheel rate", "N/m")
    spring_rear: number(POSITIVE, "rear spring wheel rate", "N/m")
    damper_front: number(POSITIVE, "front damper wheel rate", "N s/m")
    damper_rear: number(POSITIVE, "rear damper wheel rate", "N s/m")
    antiroll_front: number(NON_NEGATIVE, "front anti-roll bar, per unit left/right travel difference", "N/m")
    antiroll_rear: number(NON_NEGATIVE, "rear anti-roll bar, per unit left/right travel difference", "N/m")
    tyre_vertical_stiffness: number(POSITIVE, "tyre vertical stiffness", "N/m")


class Wheel(StrictModel):
    """A wheel with its (inflated) tyre."""
    radius: number(POSITIVE, "rolling radius of the inflated tyre", "m")
    spin_inertia: number(POSITIVE, "spin moment of inertia of wheel and tyre", "kg m^2")
    rolling_resistance: number(NON_NEGATIVE, "rolling resistance coefficient", "1")
    tyre_width: number(POSITIVE, "tyre section width (the car's half width is (max track + tyre width) / 2)", "m")


class RoadCurvesModel(StrictModel):
    """The undamaged tyre's pure-slip curves on one road condition (paper Figs. 2-3)."""
    mu_peak_long: number(POSITIVE, "peak of mu_long(sigma)", "1")
    sigma_peak: number(OPEN_FRACTION, "slip ratio at that peak", "1")
    mu_slide_long: number(POSITIVE, "mu_long at sigma = 1 (locked wheel), below the peak", "1")
    mu_peak_trasv: number(POSITIVE, "peak of mu_trasv(alpha)", "1")
    alpha_peak_deg: number(PEAK_SLIP_ANGLE, "slip angle at that peak, at the nominal load (stored in rad)")
    mu_slide_trasv: number(POSITIVE, "mu_trasv at alpha = 90 deg, below the peak", "1")

    @model_validator(mode="after")
    def _curves(self):
        for pk, x_peak, sk, x_slide in (("mu_peak_long", self.sigma_peak, "mu_slide_long", 1.0),
                                        ("mu_peak_trasv", math.radians(self.alpha_peak_deg), "mu_slide_trasv",
                                         0.5 * math.pi)):
            peak, slide = getattr(self, pk), getattr(self, sk)
            if not slide < peak:
                raise problem(f"must be < {pk} = {peak}", slide, sk)
            try:
                MagicCurve(peak, x_peak, slide, x_slide)
            except ValueError as exc:
                raise problem(f"gives no valid tyre curve: {exc}", slide, sk) from None
        return self

    def curves(self) -> RoadCurves:
        return RoadCurves(mu_peak_long=self.mu_peak_long, sigma_peak=self.sigma_peak,
                          mu_slide_long=self.mu_slide_long, mu_peak_trasv=self.mu_peak_trasv,
                          alpha_peak=math.radians(self.alpha_peak_deg), mu_slide_trasv=self.mu_slide_trasv)


class Roads(StrictModel):
    """The undamaged tyre's curves on every road condition."""
    dry: RoadCurvesModel
    wet: RoadCurvesModel
    snow: RoadCurvesModel
    ice: RoadCurvesModel


assert tuple(Roads.model_fields) == ROAD_CONDITIONS


def _coefficient(r: Range, description: str, note: str = ""):
    return number(r, description, "1", note)


class Pacejka(StrictModel):
    """Magic Formula coefficients of the ``pacejka`` inflated-tyre model (dimensionless, ISO 8855)."""
    p_cx1: _coefficient(SHAPE, "shape factor C of Fx0")
    p_dx1: _coefficient(POSITIVE, "longitudinal peak mu at the nominal load")
    p_ex1: _coefficient(CURVATURE_FACTOR, "curvature factor E of Fx0")
    p_kx1: _coefficient(POSITIVE, "longitudinal slip stiffness Kx/Fz")
    p_cy1: _coefficient(SHAPE, "shape factor C of Fy0")
    p_dy1: _coefficient(POSITIVE, "lateral peak mu")
    p_ey1: _coefficient(CURVATURE_FACTOR, "curvature factor E of Fy0")
    p_ky1: _coefficient(NEGATIVE, "cornering stiffness Ky/Fz (1/rad)",
                        "ISO 8855: the side force opposes the slip angle")
    r_bx1: _coefficient(POSITIVE, "slope factor of the combined-slip Fx reduction Gxa")
    r_bx2: _coefficient(FINITE, "variation of that slope with sigma")
    r_cx1: _coefficient(SHAPE, "shape factor of Gxa")
    r_ex1: _coefficient(CURVATURE_FACTOR, "curvature factor of Gxa")
    r_by1: _coefficient(POSITIVE, "slope factor of the combined-slip Fy reduction Gyk")
    r_by2: _coefficient(FINITE, "variation of that slope with alpha")
    r_cy1: _coefficient(SHAPE, "shape factor of Gyk")
    r_ey1: _coefficient(CURVATURE_FACTOR, "curvature factor of Gyk")


assert set(Pacejka.model_fields) == {f.name for f in fields(PacejkaCoefficients)}


class Tyre(StrictModel):
    """The tyre model's parameters."""
    lateral_stiffness_load_sensitivity: number(POSITIVE, "cornering stiffness load sensitivity p_Ky2", "1")
    nominal_load: number(POSITIVE, "nominal vertical load Fz0", "N")
    low_speed_velocity: number(POSITIVE, "speed below which the tyre force is viscous (slip regularisation)", "m/s")
    deflated_sliding_velocity: number(POSITIVE, "the same for the deflated tyre's Coulomb friction", "m/s")
    roads: Roads = Field(description="the undamaged tyre's curves per road condition")
    pacejka: Optional[Pacejka] = Field(None, description="coefficients of the inflated-tyre model 'pacejka' "
                                       "(null: absent; only that model needs them)")


class Powertrain(StrictModel):
    """Engine, gearing and driven axle."""
    driven_axle: Literal[DRIVEN_AXLES] = Field(description="the driven axle(s)")
    max_engine_torque: number(NON_NEGATIVE, "maximum engine torque", "N m")
    max_power: number(NON_NEGATIVE, "maximum engine power", "W")
    max_overall_ratio: number(POSITIVE, "first gear times final drive (an ideal gearbox above)", "1")
    driveline_efficiency: number(EFFICIENCY, "driveline efficiency", "1")
    awd_front_share: number(FRACTION, "front share of the drive torque when driven_axle is AWD", "1")


class Brakes(StrictModel):
    """Brake torques and the hydraulics' lag and rate limits, per wheel."""
    max_torque_front: number(NON_NEGATIVE, "maximum brake torque of a front wheel", "N m")
    max_torque_rear: number(NON_NEGATIVE, "maximum brake torque of a rear wheel", "N m")
    time_constant: number(POSITIVE, "first-order lag of the hydraulics", "s")
    max_rate_front: number(POSITIVE, "largest rate of a front wheel's brake torque", "N m/s")
    max_rate_rear: number(POSITIVE, "largest rate of a rear wheel's brake torque", "N m/s")


class BurstParams(StrictModel):
    """The fully deflated tyre."""
    radius_drop: number(NON_NEGATIVE, "loss of rolling radius", "m")
    rolling_resistance_factor: number(AT_LEAST_ONE, "rolling resistance relative to the inflated tyre", "1")
    deflation_duration: number(NON_NEGATIVE, "time to the fully deflated tyre", "s")


class SteeringGear(StrictModel):
    """The steering gear."""
    ratio: number(limits.STEERING_RATIO, "overall steering ratio: steering-wheel angle / road-wheel angle", "1")


class CarFile(StrictModel):
    """An IESP car parameter file (SI units; angles in degrees where the key ends in _deg)."""
    name: Optional[str] = Field(None, strict=True, description="the car's name (default: the file's stem)")
    body: Body
    suspension: Suspension
    wheel: Wheel
    tyre: Tyre
    powertrain: Powertrain
    brakes: Brakes
    burst: BurstParams
    steering: Optional[SteeringGear] = Field(None, description="the steering gear (null: absent; the steering "
                                             "robot needs its ratio)")

    def params(self, source: Path) -> VehicleParams:
        b, s, w, t, pt, br, bu = self.body, self.suspension, self.wheel, self.tyre, self.powertrain, self.brakes, \
            self.burst
        return VehicleParams(
            name=self.name if self.name is not None else source.stem, source=source,
            mass=b.mass, inertia_roll=b.inertia_roll, inertia_pitch=b.inertia_pitch, inertia_yaw=b.inertia_yaw,
            lf=b.lf, lr=b.lr, cg_height=b.cg_height, track_front=b.track_front, track_rear=b.track_rear,
            drag_area=b.drag_area, air_density=b.air_density,
            spring_front=s.spring_front, spring_rear=s.spring_rear, damper_front=s.damper_front,
            damper_rear=s.damper_rear, antiroll_front=s.antiroll_front, antiroll_rear=s.antiroll_rear,
            tyre_vertical_stiffness=s.tyre_vertical_stiffness,
            wheel_radius=w.radius, wheel_inertia=w.spin_inertia, rolling_resistance=w.rolling_resistance,
            tyre_width=w.tyre_width,
            lateral_stiffness_load_sensitivity=t.lateral_stiffness_load_sensitivity, nominal_load=t.nominal_load,
            low_speed_velocity=t.low_speed_velocity, deflated_sliding_velocity=t.deflated_sliding_velocity,
            driven_axle=pt.driven_axle, max_engine_torque=pt.max_engine_torque, max_power=pt.max_power,
            max_overall_ratio=pt.max_overall_ratio, driveline_efficiency=pt.driveline_efficiency,
            awd_front_share=pt.awd_front_share,
            brake_max_torque_front=br.max_torque_front, brake_max_torque_rear=br.max_torque_rear,
            brake_time_constant=br.time_constant, brake_max_rate_front=br.max_rate_front,
            brake_max_rate_rear=br.max_rate_rear,
            deflated_radius_drop=bu.radius_drop, deflated_rolling_resistance_factor=bu.rolling_resistance_factor,
            deflation_duration=bu.deflation_duration,
            roads={road: getattr(t.roads, road).curves() for road in ROAD_CONDITIONS},
            pacejka=None if t.pacejka is None else PacejkaCoefficients(**t.pacejka.model_dump()),
            steering_ratio=None if self.steering is None else self.steering.ratio,
            body_width=b.width, body_length=b.length, front_overhang=b.front_overhang)


def schema() -> dict:
    """The JSON Schema of a car parameter file."""
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", **CarFile.model_json_schema()}


# ---------------------------------------------------------------------- entry points

def load_vehicle_params(path) -> VehicleParams:
    """Read and validate a vehicle YAML file; raises ParameterError naming file, field and value."""
    path = Path(path)
    data = read_yaml(path, ParameterError)
    try:
        return CarFile.model_validate(data).params(path)
    except ValidationError as e:
        raise ParameterError(error_text(path, e)) from None


def main(argv=None) -> int:
    return check_files_main(argv, "python -m iesp_vehicle_sim.params", "car parameter file", schema,
                            load_vehicle_params, ParameterError)


if __name__ == "__main__":
    raise SystemExit(main())
