"""Tyre-road contact: the paper's inflated (section 2.1) and deflated (2.1.1) models.

Pure Python scalar ``math`` code: the plant calls these functions four times per 1 ms step, and
small numpy arrays would cost more than the arithmetic.

Inflated tyre
    Pure-slip curves mu_long(sigma) and mu_trasv(alpha) with the shape of Pacejka's Magic Formula
    (E = 0), ``mu(x) = D sin(C atan(B x))``, parametrised by the three numbers the paper uses per
    road condition (its Figures 2-3): the peak ``D = mu_p``, the slip at the peak ``x_p`` (B = tan(pi/2C)/x_p,
    Pacejka, Tire and Vehicle Dynamics, 3rd ed., 2012, sec. 4.3.2) and the sliding value
    ``mu_s = mu(x_s)`` at full sliding (``x_s`` = 1 for sigma: a locked wheel; pi/2 for alpha: a
    wheel sliding sideways), which fixes C in (1, 2).

    Combined slip (eq. 1 and its correction, see ``inflated_mu``): with the normalised slips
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

Low speed
    Both models divide by a regularised speed ``max(|v|, v_min)`` (Rill 2011 sec. 3.4, the
    "numerical velocity" v_N of TMeasy), so below v_min the forces become viscous
    (proportional to the slip velocity) instead of Coulomb: a car braked to rest stops without
    chatter. The plant integrates the wheel spin linearly implicitly with the secant stiffness
    returned here, which keeps the stiff spin/slip mode stable at any speed.
"""
import math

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


def lateral_load_factor(fz, fz_nom, p_ky2):
    """(K_y/Fz)(Fz) / (K_y/Fz)(Fz_nom): cornering stiffness per unit load relative to nominal.

    Pacejka 2012 eq. 4.E25 with p_Ky4 = 2. Finite at Fz -> 0 (limit 2 fz_nom/(p_ky2 sin(2 atan(1/p_ky2)))).
    """
    ref = math.sin(2.0 * math.atan(1.0 / p_ky2))
    q = fz / fz_nom
    if q < 1e-9:
        return 2.0 / (p_ky2 * ref)
    return math.sin(2.0 * math.atan(q / p_ky2)) / (q * ref)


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


def inflated_mu(sigma, alpha, cx_mu, cx_t, cx_C, sigma_p, cy_mu, cy_t, cy_C, alpha_p):
    """Combined-slip friction coefficients of the inflated tyre (see module doc).

    Returns (mu_long, mu_trasv, g_x) with mu_long along +x (same sign as sigma), mu_trasv the
    coefficient of the lateral force along +y (opposite sign to alpha), and g_x = f_x(s)/s, so that
    d mu_long/d sigma (secant) = g_x/sigma_p.
    """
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
