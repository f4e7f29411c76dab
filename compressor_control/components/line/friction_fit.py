"""A friction law in the line's small-signal model: F(s) of Eq. 8, and the Krus line's
first-order filters fitted to its frequency-dependent part."""

import math

import numpy as np
from scipy.optimize import nnls
from scipy.special import jve

from ..friction import LinearFriction, ZielkeFriction, diameter_of

__all__ = ["FIT_BAND", "FIT_RATES", "friction_factor", "unsteady_filters"]


def friction_factor(friction, s, *, length: float, area: float, density: float,
                    z0: float, tau: float):
    """F(s) of Eq. 8 for small signals: the line's series impedance per unit length over its
    inertance, and the resistance it tends to at s = 0.

    Linear friction gives the paper's uniform F = 1 + R/(Z0 τ s) (Eq. 9); Zielke's laminar
    friction the exact laminar line, F = 1/(1 - 2 J1(α)/(α J0(α))), α² = -s r²/ν; Vardy–Brown's
    turbulent friction F = 1 + R_t/(Z0 τ s) + 2/√(B* + s D²/(4ν)) about its mean flow, R_t the
    tangent of Blasius' law there (1.75 times its secant).

    Parameters
    ----------
    friction : LinearFriction, ZielkeFriction or VardyBrownFriction
        The law (the nonlinear steady laws need a mean flow: use a LinearFriction of their
        tangent resistance).
    s : array_like
        Complex frequencies in rad/s, non-zero.
    length, area, density, z0, tau : float
        The line's L (m), A (m²), ρ (kg/m³), Z0 (Pa·s/m³) and τ (s).

    Returns
    -------
    (numpy.ndarray, float)
        F(s), and the steady resistance R in Pa·s/m³ (the limit of (F - 1) Z0 τ s).
    """
    s = np.asarray(s, dtype=complex)
    r = friction.steady_resistance(length=length, area=area, density=density)
    if isinstance(friction, LinearFriction):
        return 1.0 + r / (z0 * tau * s), r
    nu, d = friction.viscosity / density, diameter_of(friction, area)
    if isinstance(friction, ZielkeFriction):
        alpha = np.sqrt(-s * d**2 / (4.0 * nu))
        # J1/J0 scaled by e^{-|Im α|} (jve): the ratio without the overflow of a wide pipe.
        return 1.0 / (1.0 - 2.0 * jve(1, alpha) / (alpha * jve(0, alpha))), r
    return (1.0 + r / (z0 * tau * s)
            + 2.0 / np.sqrt(friction.decay_rate + s * d**2 / (4.0 * nu))), r


#: The band of the fitted unsteady filters, in units of the first quarter-wave frequency
#: π/(2τ): the fit covers (0.05, 12), past the fifth resonance at 9, with rates from 1/3 of the
#: band's bottom to 3 times its top at 3 per decade. Measured on a laminar and a turbulent
#: water line and the paper's gas line: the first five peaks of abs(p_i/q_i) of the Krus line
#: within 0.03 % in frequency and 1.5 % in height of the exact F(s) response
#: (tests/test_friction.py).
FIT_BAND = (0.05, 12.0)
FIT_RATES = (FIT_BAND[0] / 3.0, 3.0 * FIT_BAND[1], 3)


def unsteady_filters(friction, *, length: float, area: float, density: float,
                     z0: float, tau: float):
    """First-order filters for the frequency-dependent part of a law's friction.

    The series impedance per unit length of a line is (ρ s/A) F(s); beyond its inertance
    and steady resistance R, the whole line's unsteady resistance R_u(s) = Z0 τ s (F(s) - 1)
    - R is fitted, over :data:`FIT_BAND`, as Σ_k β_k s/(s + a_k) with β_k >= 0 (non-negative
    least squares, relative error): the first-order filters of Krus et al. (1994). Each adds
    to G the lead-lag (e^{-β_k/(2 Z0)} s + a_k)/(s + a_k), DC gain one and high-frequency
    gain the attenuation e^{-β_k/(2 Z0)} of a wave that term causes, as the steady
    resistance's lead-lag does.

    Parameters
    ----------
    friction : LinearFriction, ZielkeFriction or VardyBrownFriction
        The law; linear friction has no unsteady part (empty arrays).
    length, area, density, z0, tau : float
        The line's L (m), A (m²), ρ (kg/m³), Z0 (Pa·s/m³) and τ (s).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        The rates a_k in rad/s and the resistances β_k in Pa·s/m³ of the filters kept
        (β_k > 0), rates increasing.
    """
    if isinstance(friction, LinearFriction):
        return np.zeros(0), np.zeros(0)
    first = math.pi / (2.0 * tau)
    s = 1j * first * np.geomspace(*FIT_BAND, 400)
    f, r = friction_factor(friction, s, length=length, area=area, density=density, z0=z0,
                           tau=tau)
    target = z0 * tau * s * (f - 1.0) - r
    bottom, top, per_decade = FIT_RATES
    rates = first * np.geomspace(bottom, top, round(per_decade * math.log10(top / bottom)) + 1)
    basis = s[:, None] / (s[:, None] + rates) / np.abs(target)[:, None]
    scaled = target / np.abs(target)
    weights, _ = nnls(np.vstack([basis.real, basis.imag]),
                      np.concatenate([scaled.real, scaled.imag]))
    keep = weights > 0.0
    return rates[keep], weights[keep]
