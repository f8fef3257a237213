"""Tyre-road contact: the paper's inflated (section 2.1) and deflated (2.1.1) models.

The functions the plant calls per wheel and substep (``slips``, ``deflated_mu``,
``lateral_load_factor`` and each inflated model's ``KERNEL``) are numba ``njit`` kernels (scalar
``math``, no fastmath: the same IEEE operations, in the same order, as the pure-Python code they
replaced, so the results are bit-identical); called from Python they behave as the functions they
were. The model classes stay Python: they validate, precompute their constants and hand them to the
compiled plant as a float array (``coeffs``).

Inflated tyre
    Pure-slip curves mu_long(sigma) and mu_trasv(alpha) with the shape of Pacejka's Magic Formula
    (E = 0), ``mu(x) = D sin(C atan(B x))``, parametrised by the three numbers the paper uses per
    road condition (its Figures 2-3): the peak ``D = mu_p``, the slip at the peak ``x_p`` (B = tan(pi/2C)/x_p,
    Pacejka, Tire and Vehicle Dynamics, 3rd ed., 2012, sec. 4.3.2) and the sliding value
    ``mu_s = mu(x_s)`` at full sliding (``x_s`` = 1 for sigma: a locked wheel; pi/2 for alpha: a
    wheel sliding sideways), which fixes C in (1, 2).

    Combined slip (eq. 1 and its correction, see ``PaperTyre.mu``): with the normalised slips
    ``s_x = sigma/sigma_p``, ``s_y = alpha/alpha_p`` and ``s = hypot(s_x, s_y)``,
    ``mu_long = f_x(s) s_x/s``, ``mu_trasv = f_y(s) s_y/s`` where ``f_x(s) = mu_long(s sigma_p)``,
    ``f_y(s) = mu_trasv(s alpha_p)``. For s < 1 (sigma below sigma_p on the pure axis) the point
    lies on the ellipse (mu_long/mu_long,max)^2 + (mu_trasv/mu_trasv,max)^2 = 1 of eq. (1), the
    semi-axes being the pure-slip values at the same slip level. For s >= 1 both curves are on their
    falling branch, so mu_trasv saturates and then falls with sigma (at a locked wheel it is only
    the sliding value times sin of the slip direction); the naive ellipse
    mu_trasv = mu_trasv0 sqrt(1 - (mu_long/mu_long,max)^2) would instead let mu_trasv grow back as
    mu_long drops past its peak, the flaw the paper corrects. This is the normalised-slip
    combination of Rill (Road Vehicle Dynamics, 2011, sec. 3.6, "TMeasy") and Pacejka (2012,
    sec. 4.3.3).

    Lateral cornering-stiffness load sensitivity (Pacejka 2012 eq. 4.E25, MF 5.2/6.1 with
    p_Ky4 = 2): K_y(Fz) ~ sin(2 atan(Fz/(p_Ky2 Fz0))); the peak mu is load independent (T = mu N, as
    the paper), so the peak slip angle alpha_p scales with load as 1/(K_y/Fz).

Deflated tyre (eq. 2)
    T = mu(theta) |N| opposite to the sliding velocity of the contact patch, with the elliptic
    polar mu(theta) = 1/sqrt(cos^2 theta/mu_L^2 + sin^2 theta/mu_T^2) of Figure 6 built from the
    burst's mu_long and mu_trasv; theta is the direction of the sliding velocity in the wheel plane
    (equal to the slip angle alpha for a non-rotating, fully sliding contact).

Pluggable inflated tyre
    The plant sees the inflated tyre only through ``InflatedTyre`` (``mu(sigma, alpha, fz)``), chosen
    by name from ``TYRE_MODELS``: ``paper`` (``PaperTyre``, above, the default) or ``pacejka``
    (``PacejkaTyre``: Magic Formula with combined slip, PAC2002 coefficients of CommonRoad). The
    deflated tyre below is the burst's physics and stays as it is for every inflated model.

Low speed
    All models divide by a regularised speed ``max(|v|, v_min)`` (Rill 2011 sec. 3.4, the
    "numerical velocity" v_N of TMeasy), so below v_min the forces become viscous
    (proportional to the slip velocity) instead of Coulomb: a car braked to rest stops without
    chatter. The plant integrates the wheel spin linearly implicitly with the secant stiffness
    returned here, which keeps the stiff spin/slip mode stable at any speed.
"""
import math

import numpy as np
from numba import literal_unroll, njit

_HALF_PI = 0.5 * math.pi


class MagicCurve:
    """One pure-slip curve mu(x) = D sin(C atan(B x)) with a peak and a sliding value.

    ``t = B x_p = tan(pi/(2C))`` is the curve's normalised stiffness: in the normalised slip
    s = x/x_p the curve is ``D sin(C atan(t s))``, independent of x_p.
    """

    __slots__ = ("mu_peak", "x_peak", "mu_slide", "x_slide", "C", "t")

    def __init__(self, mu_peak, x_peak, mu_slide, x_slide):
        if not 0.0 < mu_slide < mu_peak:
            raise ValueError(f"need 0 < mu_slide < mu_peak, got mu_slide={mu_slide}, mu_peak={mu_peak}")
        if not 0.0 < x_peak < x_slide:
            raise ValueError(f"need 0 < x_peak < x_slide, got x_peak={x_peak}, x_slide={x_slide}")
        self.mu_peak = float(mu_peak)
        self.x_peak = float(x_peak)
        self.mu_slide = float(mu_slide)
        self.x_slide = float(x_slide)
        self.C = self._solve_shape()
        self.t = math.tan(_HALF_PI / self.C)

    def _value_at_slide(self, C):
        t = math.tan(_HALF_PI / C)
        return self.mu_peak * math.sin(C * math.atan(t * self.x_slide / self.x_peak))

    def _solve_shape(self):
        # mu(x_slide) decreases monotonically from mu_peak (C -> 1) as C grows; bisection on (1, 2).
        lo, hi = 1.0 + 1e-9, 2.0 - 1e-9
        if self._value_at_slide(hi) > self.mu_slide:
            raise ValueError(
                f"sliding value {self.mu_slide} too low for peak {self.mu_peak} at x_peak={self.x_peak}: "
                f"the Magic-Formula shape reaches at least {self._value_at_slide(hi):.4f}")
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            if self._value_at_slide(mid) > self.mu_slide:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)

    @property
    def B(self):
        return self.t / self.x_peak

    @property
    def stiffness(self):
        """Initial slope d mu / d x at x = 0 (per unit slip or per rad)."""
        return self.mu_peak * self.C * self.t / self.x_peak

    def __call__(self, x):
        """Pure-slip value (odd in x)."""
        return self.mu_peak * math.sin(self.C * math.atan(self.t * x / self.x_peak))

    def scaled(self, factor):
        """Same shape (C, x_peak) with peak and sliding values multiplied by ``factor``."""
        return MagicCurve(self.mu_peak * factor, self.x_peak, self.mu_slide * factor, self.x_slide)


@njit(cache=True)
def lateral_load_factor(fz, fz_nom, p_ky2):
    """(K_y/Fz)(Fz) / (K_y/Fz)(Fz_nom): cornering stiffness per unit load relative to nominal.

    Pacejka 2012 eq. 4.E25 with p_Ky4 = 2. Finite at Fz -> 0 (limit 2 fz_nom/(p_ky2 sin(2 atan(1/p_ky2)))).
    """
    return _load_factor(fz, fz_nom, p_ky2, _load_factor_ref(p_ky2))


@njit(cache=True)
def _load_factor_ref(p_ky2):
    """sin(2 atan(1/p_ky2)): the nominal-load term of ``lateral_load_factor`` (a constant per tyre)."""
    return math.sin(2.0 * math.atan(1.0 / p_ky2))


@njit(cache=True)
def _load_factor(fz, fz_nom, p_ky2, ref):
    """``lateral_load_factor`` with its nominal-load term ``ref`` = ``_load_factor_ref(p_ky2)`` given."""
    q = fz / fz_nom
    if q < 1e-9:
        return 2.0 / (p_ky2 * ref)
    return math.sin(2.0 * math.atan(q / p_ky2)) / (q * ref)


@njit(cache=True)
def slips(vx, vy, omega, radius, v_min):
    """Regularised longitudinal slip sigma in [-1, 1] and slip angle alpha (ISO 8855 signs).

    vx, vy: contact-patch velocity in the wheel frame (m/s); omega: spin (rad/s).
    sigma = (omega r - vx)/max(|vx|, |omega r|, v_min); alpha = atan(vy/max(|vx|, v_min)).
    Returns (sigma, alpha, den) where den is the sigma denominator (for d sigma/d omega = r/den).
    """
    vr = omega * radius
    avx = abs(vx)
    den = avx if avx > v_min else v_min
    alpha = math.atan(vy / den)
    avr = abs(vr)
    if avr > den:
        den = avr
    return (vr - vx) / den, alpha, den


class InflatedTyre:
    """Interface of an inflated-tyre model (the burst's deflated tyre, eq. 2, is not pluggable).

    A model is built once per plant by ``from_params(params, road, road_mu)`` (car parameters,
    road condition, peak mu or None: the road's own peaks) and precomputes its constants into
    ``coeffs`` (a float64 array); the compiled plant then calls the class's ``KERNEL``, an njit
    function ``KERNEL(coeffs, sigma, alpha, fz) -> (mu_long, mu_trasv, g)``, once per wheel and
    substep (``mu`` is the same kernel called from Python).

    ``mu(sigma, alpha, fz) -> (mu_long, mu_trasv, g)``
        sigma: regularised longitudinal slip in [-1, 1] (``slips``), alpha: slip angle (rad,
        ISO 8855), fz: vertical load (N, >= 0). mu_long is the force per unit load along +x (same
        sign as sigma), mu_trasv along +y (opposite sign to alpha). ``g / self.secant_scale`` is the
        secant slope mu_long/sigma (d mu_long/d sigma at sigma -> 0: finite, >= 0), what the
        linearly implicit wheel-spin update needs: ``dFx/domega = iota Fz g r/(secant_scale den)``.
        The slope is handed over as the pair (g, secant_scale) only so that the plant's arithmetic
        is, to the last bit, that of the paper model before the interface existed (scale sigma_p
        there, 1 for a model that returns the secant itself).

    Attributes every model sets: ``name`` (its registry key), ``KERNEL`` (class attribute),
    ``coeffs``, ``secant_scale``, ``road_mu`` (the longitudinal peak used, reported by
    ``Vehicle.road_mu``) and ``max_slope``: the largest initial slope d mu/d slip (per unit slip or
    per rad) at any load, for the plant's low-speed regularisation stability check.
    """

    __slots__ = ()
    name = ""
    KERNEL = None

    @classmethod
    def from_params(cls, params, road, road_mu):
        raise NotImplementedError

    def mu(self, sigma, alpha, fz):
        return type(self).KERNEL(self.coeffs, sigma, alpha, fz)


# indices into PaperTyre.coeffs
_PX_MU, _PX_T, _PX_C, _PX_XP, _PY_MU, _PY_T, _PY_C, _PY_XP, _P_KY2, _P_FZ0, _P_REF = range(11)


@njit(cache=True)
def paper_mu(c, sigma, alpha, fz):
    """``PaperTyre.mu`` (its docstring) over the coefficient array ``c`` (``PaperTyre.coeffs``)."""
    sigma_p = c[_PX_XP]
    cx_mu, cx_t, cx_C = c[_PX_MU], c[_PX_T], c[_PX_C]
    cy_mu, cy_t, cy_C = c[_PY_MU], c[_PY_T], c[_PY_C]
    alpha_p = c[_PY_XP] / _load_factor(fz, c[_P_FZ0], c[_P_KY2], c[_P_REF])
    sx = sigma / sigma_p
    sy = alpha / alpha_p
    s = math.sqrt(sx * sx + sy * sy)
    if s < 1e-9:
        gx = cx_mu * cx_C * cx_t
        gy = cy_mu * cy_C * cy_t
    else:
        gx = cx_mu * math.sin(cx_C * math.atan(cx_t * s)) / s
        gy = cy_mu * math.sin(cy_C * math.atan(cy_t * s)) / s
    return gx * sx, -gy * sy, gx


class PaperTyre(InflatedTyre):
    """The paper's inflated tyre (module doc): two MagicCurves combined with normalised slips, the
    lateral peak slip angle scaled by the cornering-stiffness load sensitivity.

    ``mu`` returns g = f_x(s)/s and ``secant_scale`` = sigma_p (d mu_long/d sigma secant = g/sigma_p).
    """

    __slots__ = ("curve_long", "curve_trasv", "load_sensitivity", "nominal_load", "road_mu", "max_slope",
                 "secant_scale", "coeffs")
    name = "paper"
    KERNEL = paper_mu

    def __init__(self, curve_long, curve_trasv, load_sensitivity, nominal_load):
        self.curve_long, self.curve_trasv = curve_long, curve_trasv
        self.load_sensitivity, self.nominal_load = float(load_sensitivity), float(nominal_load)
        self.road_mu = curve_long.mu_peak
        self.secant_scale = curve_long.x_peak
        self.max_slope = max(curve_long.stiffness,
                             curve_trasv.stiffness * lateral_load_factor(0.0, 1.0, self.load_sensitivity))
        cx, cy = curve_long, curve_trasv
        self.coeffs = np.array((cx.mu_peak, cx.t, cx.C, cx.x_peak, cy.mu_peak, cy.t, cy.C, cy.x_peak,
                                self.load_sensitivity, self.nominal_load, _load_factor_ref(self.load_sensitivity)),
                               dtype=np.float64)

    @classmethod
    def from_params(cls, params, road, road_mu):
        """The curves of ``params.roads[road]``, both peaks scaled to ``road_mu`` (None: the road's own)."""
        rc = params.roads[road]
        curve_x = MagicCurve(rc.mu_peak_long, rc.sigma_peak, rc.mu_slide_long, 1.0)
        curve_y = MagicCurve(rc.mu_peak_trasv, rc.alpha_peak, rc.mu_slide_trasv, 0.5 * math.pi)
        if road_mu is not None:
            curve_x = curve_x.scaled(road_mu / rc.mu_peak_long)
            curve_y = curve_y.scaled(road_mu / rc.mu_peak_trasv)
        return cls(curve_x, curve_y, params.lateral_stiffness_load_sensitivity, params.nominal_load)

    def mu(self, sigma, alpha, fz):
        """Combined-slip coefficients (module doc): with s_x = sigma/sigma_p, s_y = alpha/alpha_p(fz),
        s = hypot(s_x, s_y): mu_long = f_x(s) s_x/s, mu_trasv = -f_y(s) s_y/s; returns
        (mu_long, mu_trasv, g = f_x(s)/s)."""
        return paper_mu(self.coeffs, sigma, alpha, fz)


# indices into PacejkaTyre.coeffs
(_BX, _CX, _DX, _EX, _BY, _CY, _DY, _EY, _RBX1, _RBX2, _RCX1, _REX1, _RBY1, _RBY2, _RCY1, _REY1,
 _SLOPE0) = range(17)


@njit(cache=True)
def _magic(b, c, d, e, x):
    """Magic Formula d sin(c atan(b x - e (b x - atan(b x))))."""
    u = b * x
    return d * math.sin(c * math.atan(u - e * (u - math.atan(u))))


@njit(cache=True)
def _weight(b1, b2, c, e, x, other):
    """Combined-slip weight cos(c atan(B x - e (B x - atan(B x)))), B = b1 cos(atan(b2 other)),
    clamped at 0 (cos(atan(y)) = 1/sqrt(1 + y^2))."""
    q = b2 * other
    a = b1 / math.sqrt(1.0 + q * q) * x
    g = math.cos(c * math.atan(a - e * (a - math.atan(a))))
    return 0.0 if g < 0.0 else g


@njit(cache=True)
def pacejka_pure(c, sigma, alpha):
    """``PacejkaTyre.pure`` over the coefficient array ``c`` (``PacejkaTyre.coeffs``)."""
    return (_magic(c[_BX], c[_CX], c[_DX], c[_EX], sigma),
            _magic(c[_BY], c[_CY], c[_DY], c[_EY], alpha))


@njit(cache=True)
def pacejka_mu(c, sigma, alpha, fz):
    """``PacejkaTyre.mu`` (its docstring) over the coefficient array ``c``; fz unused."""
    fx0, fy0 = pacejka_pure(c, sigma, alpha)
    gxa = _weight(c[_RBX1], c[_RBX2], c[_RCX1], c[_REX1], alpha, sigma)
    gyk = _weight(c[_RBY1], c[_RBY2], c[_RCY1], c[_REY1], sigma, alpha)
    mux = gxa * fx0
    if -1e-9 < sigma < 1e-9:
        secant = gxa * c[_SLOPE0]
    else:
        secant = mux / sigma
    return mux, gyk * fy0, secant


class PacejkaTyre(InflatedTyre):
    """Magic Formula with combined slip (MF 5.2 / PAC2002 structure; Pacejka 2012 sec. 4.3.2,
    pure slip eqs. 4.E9-4.E30, combined slip 4.E50-4.E67; as coded in CommonRoad's vehicle models,
    ``vehiclemodels/utils/tireModel.py``), per unit load, at zero camber, no turn slip, all scaling
    factors lambda = 1:

        Fx0/Fz = Dx sin(Cx atan(Bx k - Ex (Bx k - atan(Bx k)))),    k = sigma,  Bx = Kx/(Cx Dx)
        Fy0/Fz = Dy sin(Cy atan(By a - Ey (By a - atan(By a)))),    a = alpha,  By = Ky/(Cy Dy)
        Gxa = cos(Cxa atan(Bxa a - Exa (Bxa a - atan(Bxa a)))),     Bxa = rBx1 cos(atan(rBx2 k))
        Gyk = cos(Cyk atan(Byk k - Eyk (Byk k - atan(Byk k)))),     Byk = rBy1 cos(atan(rBy2 a))
        mu_long = Gxa Fx0/Fz,   mu_trasv = Gyk Fy0/Fz

    with Cx = pCx1, Dx = pDx1, Ex = pEx1, Kx = pKx1 (slip stiffness per unit load), Cy = pCy1,
    Dy = pDy1, Ey = pEy1, Ky = pKy1 (< 0: ISO 8855, the side force opposes alpha), Cxa = rCx1,
    Exa = rEx1, Cyk = rCy1, Eyk = rEy1. Left out, so that the tyre is odd in (sigma, alpha) and a
    left bend mirrors a right one: the horizontal/vertical shifts (pHx1, pVx1, pHy1, pVy1,
    rHx1, rHy1, rBy3) and the kappa-induced side force SVyk (rVy*), all small for this set; and the
    load dependence (pDx2, pKx2, ...: the coefficient set is the simplified one of CommonRoad,
    Kx = pKx1 Fz, Ky = pKy1 Fz), so mu does not depend on fz. G is clamped at 0: with C > 1 the
    cosine turns negative at large slip (Gxa beyond about 26 deg at sigma = 0 for this set), which
    would reverse the force, and a spinning car reaches such slip angles.

    Road: the peaks Dx, Dy are multiplied by road_mu/pDx1 and road_mu/pDy1 (None: the road
    condition's own peaks mu_peak_long, mu_peak_trasv of ``tyre.roads``), keeping B, C, E: the
    shape and the slip at the peak stay, the slip stiffness scales with the peak, as
    ``MagicCurve.scaled`` does for the paper model. The combined-slip weights are not scaled.

    ``mu`` returns the secant slope mu_long/sigma itself (``secant_scale`` = 1); at |sigma| < 1e-9
    its limit Gxa(alpha) Bx Cx Dx.
    """

    __slots__ = ("coefficients", "road_mu", "max_slope", "secant_scale", "coeffs")
    name = "pacejka"
    KERNEL = pacejka_mu

    def __init__(self, coefficients, mu_peak_long, mu_peak_trasv):
        c = self.coefficients = coefficients
        dx, dy = float(mu_peak_long), float(mu_peak_trasv)   # D = pD1 * (mu_peak/pD1)
        bx = c.p_kx1 / (c.p_cx1 * c.p_dx1)
        by = c.p_ky1 / (c.p_cy1 * c.p_dy1)
        self.road_mu = dx
        self.secant_scale = 1.0
        slope0 = bx * c.p_cx1 * dx
        self.max_slope = max(slope0, abs(by * c.p_cy1 * dy))
        self.coeffs = np.array((bx, c.p_cx1, dx, c.p_ex1, by, c.p_cy1, dy, c.p_ey1,
                                c.r_bx1, c.r_bx2, c.r_cx1, c.r_ex1, c.r_by1, c.r_by2, c.r_cy1, c.r_ey1,
                                slope0), dtype=np.float64)

    @classmethod
    def from_params(cls, params, road, road_mu):
        if params.pacejka is None:
            from .params import ParameterError
            raise ParameterError(f"{params.source}: field 'tyre.pacejka' is missing "
                                 f"(the coefficients of tyre model 'pacejka')")
        rc = params.roads[road]
        return cls(params.pacejka, rc.mu_peak_long if road_mu is None else road_mu,
                   rc.mu_peak_trasv if road_mu is None else road_mu)

    def pure(self, sigma, alpha):
        """Pure-slip (Fx0/Fz at sigma, Fy0/Fz at alpha), the Magic Formula without combined-slip weights."""
        return pacejka_pure(self.coeffs, sigma, alpha)

    def mu(self, sigma, alpha, fz):
        """(mu_long, mu_trasv, mu_long/sigma); fz unused (no load dependence in this set)."""
        return pacejka_mu(self.coeffs, sigma, alpha, fz)


#: The inflated-tyre models by name: adding one = one InflatedTyre subclass + one entry here.
TYRE_MODELS = {"paper": PaperTyre, "pacejka": PacejkaTyre}
DEFAULT_TYRE_MODEL = "paper"
#: their kernels, indexed by ``model_index`` (read by ``inflated_mu`` when it is compiled)
TYRE_KERNELS = tuple(cls.KERNEL for cls in TYRE_MODELS.values())


def model_index(name):
    """The index of tyre model ``name`` in ``TYRE_MODELS`` (the compiled plant's model code)."""
    return list(TYRE_MODELS).index(name)


@njit
def inflated_mu(model, c, sigma, alpha, fz):
    """``KERNEL(c, sigma, alpha, fz)`` of the model at index ``model`` of ``TYRE_KERNELS``: the
    compiled plant's call of the inflated tyre (direct calls, one branch per registered model)."""
    res = (0.0, 0.0, 0.0)
    j = 0
    for kernel in literal_unroll(TYRE_KERNELS):
        if j == model:
            res = kernel(c, sigma, alpha, fz)
        j += 1
    return res


def tyre_model_problem(name):
    """Why ``name`` is no registered tyre model (None: it is one)."""
    if isinstance(name, str) and name in TYRE_MODELS:
        return None
    return f"must be a registered tyre model: one of {', '.join(TYRE_MODELS)}"


def make_tyre(name, params, road, road_mu):
    """The inflated-tyre model ``name`` of the registry for a car (``VehicleParams``), road condition
    and peak mu (None: the road's own). ValueError naming the known models for an unknown name."""
    why = tyre_model_problem(name)
    if why:
        raise ValueError(f"tyre model {name!r}: {why}")
    return TYRE_MODELS[name].from_params(params, road, road_mu)


@njit(cache=True)
def deflated_mu(vsx, vsy, mu_long, mu_trasv, v_min):
    """Friction coefficient vector of the deflated tyre (eq. 2, Figure 6).

    vsx, vsy: sliding velocity of the contact patch in the wheel frame (patch velocity minus
    omega*r along x). Returns (mu_x, mu_y, k) with the force per unit load (mu_x, mu_y) opposite
    to the sliding velocity and k = mu(theta)/max(|v_s|, v_min), so that
    d mu_x/d omega = k r (secant).
    """
    vs = math.sqrt(vsx * vsx + vsy * vsy)
    if vs < 1e-12:
        mu = mu_long
    else:
        c = vsx / vs
        s = vsy / vs
        mu = 1.0 / math.sqrt(c * c / (mu_long * mu_long) + s * s / (mu_trasv * mu_trasv))
    k = mu / (vs if vs > v_min else v_min)
    return -k * vsx, -k * vsy, k
