"""Vehicle parameters: load one YAML file per car, validate every field, return frozen dataclasses.

Errors name the file, the field (``section.name``) and the value, and are raised as
:class:`ParameterError`; nothing is silently clipped or defaulted except the few fields marked
optional below. SI units throughout; angles in the YAML are in degrees (``*_deg``) and are stored
in radians.
"""
import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Optional

from iesp_common.config import excerpt, read_yaml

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

    @property
    def wheelbase(self):
        return self.lf + self.lr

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


# (yaml key, attribute, kind, check). kind: "pos" > 0, "nonneg" >= 0, "frac" in [0, 1],
# "frac_open" in (0, 1), "ge1" >= 1, "deg_pos" degrees > 0 (stored in rad).
_SPEC = {
    "body": [
        ("mass", "mass", "pos"),
        ("inertia_roll", "inertia_roll", "pos"),
        ("inertia_pitch", "inertia_pitch", "pos"),
        ("inertia_yaw", "inertia_yaw", "pos"),
        ("lf", "lf", "pos"),
        ("lr", "lr", "pos"),
        ("wheelbase", None, "pos"),
        ("cg_height", "cg_height", "pos"),
        ("track_front", "track_front", "pos"),
        ("track_rear", "track_rear", "pos"),
        ("drag_area", "drag_area", "nonneg"),
        ("air_density", "air_density", "nonneg"),
    ],
    "suspension": [
        ("spring_front", "spring_front", "pos"),
        ("spring_rear", "spring_rear", "pos"),
        ("damper_front", "damper_front", "pos"),
        ("damper_rear", "damper_rear", "pos"),
        ("antiroll_front", "antiroll_front", "nonneg"),
        ("antiroll_rear", "antiroll_rear", "nonneg"),
        ("tyre_vertical_stiffness", "tyre_vertical_stiffness", "pos"),
    ],
    "wheel": [
        ("radius", "wheel_radius", "pos"),
        ("spin_inertia", "wheel_inertia", "pos"),
        ("rolling_resistance", "rolling_resistance", "nonneg"),
    ],
    "tyre": [
        ("lateral_stiffness_load_sensitivity", "lateral_stiffness_load_sensitivity", "pos"),
        ("nominal_load", "nominal_load", "pos"),
        ("low_speed_velocity", "low_speed_velocity", "pos"),
        ("deflated_sliding_velocity", "deflated_sliding_velocity", "pos"),
    ],
    "powertrain": [
        ("max_engine_torque", "max_engine_torque", "nonneg"),
        ("max_power", "max_power", "nonneg"),
        ("max_overall_ratio", "max_overall_ratio", "pos"),
        ("driveline_efficiency", "driveline_efficiency", "frac_open1"),
        ("awd_front_share", "awd_front_share", "frac"),
    ],
    "brakes": [
        ("max_torque_front", "brake_max_torque_front", "nonneg"),
        ("max_torque_rear", "brake_max_torque_rear", "nonneg"),
        ("time_constant", "brake_time_constant", "pos"),
        ("max_rate_front", "brake_max_rate_front", "pos"),
        ("max_rate_rear", "brake_max_rate_rear", "pos"),
    ],
    "burst": [
        ("radius_drop", "deflated_radius_drop", "nonneg"),
        ("rolling_resistance_factor", "deflated_rolling_resistance_factor", "ge1"),
        ("deflation_duration", "deflation_duration", "nonneg"),
    ],
}

_ROAD_SPEC = [
    ("mu_peak_long", "pos"), ("sigma_peak", "frac_open"), ("mu_slide_long", "pos"),
    ("mu_peak_trasv", "pos"), ("alpha_peak_deg", "deg_pos"), ("mu_slide_trasv", "pos"),
]

# tyre.pacejka (optional block): kind per coefficient. "shape" in (0, 2), "le1" <= 1, "neg" < 0, "any" finite.
_PACEJKA_SPEC = {
    "p_cx1": "shape", "p_dx1": "pos", "p_ex1": "le1", "p_kx1": "pos",
    "p_cy1": "shape", "p_dy1": "pos", "p_ey1": "le1", "p_ky1": "neg",
    "r_bx1": "pos", "r_bx2": "any", "r_cx1": "shape", "r_ex1": "le1",
    "r_by1": "pos", "r_by2": "any", "r_cy1": "shape", "r_ey1": "le1",
}
assert set(_PACEJKA_SPEC) == {f.name for f in fields(PacejkaCoefficients)}

_KIND_TEXT = {
    "pos": "must be > 0", "nonneg": "must be >= 0", "frac": "must be in [0, 1]",
    "frac_open": "must be in (0, 1)", "frac_open1": "must be in (0, 1]", "ge1": "must be >= 1",
    "deg_pos": "must be in (0, 45) deg", "shape": "must be in (0, 2)", "le1": "must be <= 1",
    "neg": "must be < 0 (ISO 8855: the side force opposes the slip angle)", "any": "must be finite",
}


def _ok(kind, x):
    return {
        "pos": x > 0.0, "nonneg": x >= 0.0, "frac": 0.0 <= x <= 1.0, "frac_open": 0.0 < x < 1.0,
        "frac_open1": 0.0 < x <= 1.0, "ge1": x >= 1.0, "deg_pos": 0.0 < x < 45.0,
        "shape": 0.0 < x < 2.0, "le1": x <= 1.0, "neg": x < 0.0, "any": True,
    }[kind]


class _Reader:
    def __init__(self, path, data):
        self.path = path
        self.data = data

    def fail(self, key, msg, value=None, show_value=True):
        shown = f" (got {excerpt(value)})" if show_value else ""
        raise ParameterError(f"{self.path}: field '{key}' {msg}{shown}")

    def section(self, name):
        sec = self.data.get(name)
        if sec is None:
            self.fail(name, "is missing", show_value=False)
        if not isinstance(sec, dict):
            self.fail(name, "must be a mapping", sec)
        return sec

    def number(self, sec, secname, key, kind):
        full = f"{secname}.{key}"
        if key not in sec:
            self.fail(full, "is missing", show_value=False)
        raw = sec[key]
        if isinstance(raw, bool) or not isinstance(raw, (int, float)):
            self.fail(full, "must be a number", raw)
        x = float(raw)
        if not math.isfinite(x):
            self.fail(full, "must be finite", raw)
        if not _ok(kind, x):
            self.fail(full, _KIND_TEXT[kind], raw)
        return math.radians(x) if kind == "deg_pos" else x


def load_vehicle_params(path):
    """Read and validate a vehicle YAML file; raises ParameterError naming file, field and value."""
    path = Path(path)
    data = read_yaml(path, ParameterError)
    rd = _Reader(path, data)
    kw = {"source": path, "name": str(data.get("name", path.stem))}
    for secname, spec in _SPEC.items():
        sec = rd.section(secname)
        for key, attr, kind in spec:
            x = rd.number(sec, secname, key, kind)
            if attr is not None:
                kw[attr] = x
        if secname == "body":
            wb = rd.number(sec, secname, "wheelbase", "pos")
            if abs(kw["lf"] + kw["lr"] - wb) > 1e-3:
                rd.fail("body.wheelbase", f"must equal lf + lr = {kw['lf'] + kw['lr']:.4f} m within 1 mm", wb)
            if kw["cg_height"] >= min(kw["track_front"], kw["track_rear"]):
                rd.fail("body.cg_height", "must be below the track width (static stability factor t/2h > 0.5)",
                        kw["cg_height"])
        if secname == "powertrain":
            axle = sec.get("driven_axle")
            if axle not in DRIVEN_AXLES:
                rd.fail("powertrain.driven_axle", f"must be one of {', '.join(DRIVEN_AXLES)}", axle)
            kw["driven_axle"] = axle
    roads_sec = rd.section("tyre").get("roads")
    if not isinstance(roads_sec, dict):
        rd.fail("tyre.roads", "must be a mapping with the road conditions " + ", ".join(ROAD_CONDITIONS),
                roads_sec)
    roads = {}
    for road in ROAD_CONDITIONS:
        secname = f"tyre.roads.{road}"
        sec = roads_sec.get(road)
        if not isinstance(sec, dict):
            rd.fail(secname, "is missing or not a mapping", sec, show_value=sec is not None)
        vals = {key: rd.number(sec, secname, key, kind) for key, kind in _ROAD_SPEC}
        for pk, xk, sk, x_slide in (("mu_peak_long", "sigma_peak", "mu_slide_long", 1.0),
                                    ("mu_peak_trasv", "alpha_peak_deg", "mu_slide_trasv", 0.5 * math.pi)):
            if not vals[sk] < vals[pk]:
                rd.fail(f"{secname}.{sk}", f"must be < {pk} = {vals[pk]}", vals[sk])
            try:
                MagicCurve(vals[pk], vals[xk], vals[sk], x_slide)
            except ValueError as exc:
                rd.fail(f"{secname}.{sk}", f"gives no valid tyre curve: {exc}", vals[sk])
        roads[road] = RoadCurves(
            mu_peak_long=vals["mu_peak_long"], sigma_peak=vals["sigma_peak"], mu_slide_long=vals["mu_slide_long"],
            mu_peak_trasv=vals["mu_peak_trasv"], alpha_peak=vals["alpha_peak_deg"],
            mu_slide_trasv=vals["mu_slide_trasv"])
    kw["roads"] = roads
    pac = rd.section("tyre").get("pacejka")
    if pac is not None:
        if not isinstance(pac, dict):
            rd.fail("tyre.pacejka", "must be a mapping of Magic Formula coefficients", pac)
        unknown = sorted(set(pac) - set(_PACEJKA_SPEC))
        if unknown:
            rd.fail(f"tyre.pacejka.{unknown[0]}", f"is not a coefficient (known: {', '.join(_PACEJKA_SPEC)})",
                    pac[unknown[0]])
        kw["pacejka"] = PacejkaCoefficients(**{key: rd.number(pac, "tyre.pacejka", key, kind)
                                               for key, kind in _PACEJKA_SPEC.items()})
    return VehicleParams(**kw)
