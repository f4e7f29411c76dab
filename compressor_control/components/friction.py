"""Steady friction laws of a pipe: the pressure gradient that a volume flow Q costs.

Each law gives the gradient j(Q) in Pa/m (Δp/L in steady flow, odd in Q) through its secant
j(Q)/Q in Pa·s/m⁴, finite at Q = 0, which is what the method of characteristics
(:mod:`compressor_control.moc`) integrates by the trapezoidal rule. Small signals see the
tangent ∂j/∂Q: equal to the secant for the linear law, twice it for the quadratic law and
1.75 times it for Blasius' law.
"""

import math
import warnings
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit
from scipy.special import jn_zeros, polygamma

from .. import _checks
from .._jit import INLINE
from ..errors import ApproximationWarning, ParameterError
from .rig_form import RigForm, RigKey

#: Blasius' smooth-pipe law, the paper's Eq. 15: R' = BLASIUS_COEFFICIENT Re^BLASIUS_EXPONENT
#: μ / D², the resistance per unit length for the mean velocity (Darcy's f = 0.3164 Re^(-1/4)).
BLASIUS_COEFFICIENT = 0.1582
BLASIUS_EXPONENT = 0.75
#: Blasius' tangent over its secant: Δp ∝ Q^(1 + 3/4), so ∂Δp/∂Q = 1.75 Δp/Q.
BLASIUS_TANGENT = 1.0 + BLASIUS_EXPONENT
#: The Reynolds number of a pipe flow's laminar-turbulent transition.
CRITICAL_REYNOLDS = 2300.0

__all__ = ["BLASIUS_COEFFICIENT", "BLASIUS_EXPONENT", "BLASIUS_TANGENT", "CRITICAL_REYNOLDS",
           "KINDS", "RIG_FRICTION_LAWS", "BlasiusFriction",
           "LinearFriction", "QuadraticFriction", "VardyBrownFriction", "ZielkeFriction",
           "blasius_resistance", "diameter_of", "power_secant", "secant", "secant_power"]


@njit(**INLINE)
def power_secant(q, coefficient, exponent, out):
    """j(Q)/Q = ``coefficient`` abs(Q)^``exponent`` at each flow of ``q`` into ``out``:
    every steady law's secant has this form (its ``secant_power``); the method of
    characteristics' compiled march evaluates it at the nodes.

    Parameters
    ----------
    q : numpy.ndarray
        Volume flows in m³/s (1-D).
    coefficient, exponent : float
        c in Pa·s/m⁴ per (m³/s)^e, and e.
    out : numpy.ndarray
        The secants in Pa·s/m⁴, as ``q``.
    """
    for k in range(q.size):
        out[k] = coefficient if exponent == 0.0 else coefficient * abs(q[k]) ** exponent
    return out


def _secant(q, form):
    """The secant of the power ``form`` (coefficient, exponent) at the flows ``q``, in q's
    shape."""
    q = np.asarray(q, dtype=float)
    out = np.empty(q.shape)
    power_secant(np.ascontiguousarray(q).reshape(-1), float(form[0]), float(form[1]),
                 out.reshape(-1))
    return out


class _FrictionLaw:
    """What a friction law tells about itself; a law overrides what differs from these
    defaults (those of a steady nonlinear law)."""

    def steady_resistance(self, *, length: float, area: float, density: float) -> float:
        """The small-signal steady resistance R of a line in Pa·s/m³: the tangent ∂Δp/∂Q of
        the law's steady part (a nonlinear law needs a mean flow for it).

        Parameters
        ----------
        length, area, density : float
            The line's L (m), A (m²) and ρ (kg/m³).
        """
        raise ParameterError("friction", f"{type(self).__name__} is nonlinear without a mean "
                             "flow: give LinearFriction(resistance=its tangent), ZielkeFriction "
                             "or VardyBrownFriction")

    def check_regime(self, q, *, density: float, area: float, where: str) -> None:
        """Warn (:class:`~compressor_control.ApproximationWarning`) where a flow leaves the
        law's regime (a law without one checks nothing).

        Parameters
        ----------
        q : array_like
            Volume flows in m³/s (the largest magnitude is checked).
        density, area : float
            ρ in kg/m³ and the cross-section A in m².
        where : str
            What ran, for the message.
        """


class _PowerSecant(_FrictionLaw):
    """The secant of a law given by its ``secant_power(density, area)``."""

    def secant(self, q, density: float, area: float):
        """j(Q)/Q = c abs(Q)^e in Pa·s/m⁴, (c, e) the law's :meth:`secant_power`.

        Parameters
        ----------
        q : array_like
            Volume flow in m³/s.
        density, area : float
            ρ in kg/m³ and the cross-section A in m².
        """
        return _secant(q, self.secant_power(density, area))


@dataclass(frozen=True)
class LinearFriction(_FrictionLaw):
    """Laminar-like friction j = r Q, with the line's total resistance R = r L.

    Parameters
    ----------
    resistance : float
        R in Pa·s/m³: the steady Δp over the whole line per unit volume flow (the paper's
        Eq. 9 resistance).
    """

    resistance: float

    def __post_init__(self):
        _checks.nonnegative("resistance", self.resistance)

    def secant_power(self, length: float):
        """(c, e) of j(Q)/Q = c abs(Q)^e: R/L in Pa·s/m⁴, and 0.

        Parameters
        ----------
        length : float
            The line's length in m.
        """
        return self.resistance / length, 0.0

    def secant(self, q, length: float):
        """j(Q)/Q in Pa·s/m⁴ for a line of ``length`` m.

        Parameters
        ----------
        q : array_like
            Volume flow in m³/s.
        length : float
            The line's length in m.
        """
        return _secant(q, self.secant_power(length))

    def steady_resistance(self, *, length: float, area: float, density: float) -> float:
        """R itself: the linear law is its own tangent.

        Parameters
        ----------
        length, area, density : float
            The line's L (m), A (m²) and ρ (kg/m³).
        """
        return float(self.resistance)


@dataclass(frozen=True)
class QuadraticFriction(_PowerSecant):
    """Darcy–Weisbach friction j = f ρ Q abs(Q) / (2 D A²) with a constant friction factor.

    Parameters
    ----------
    friction_factor : float
        Darcy's f (dimensionless).
    diameter : float, optional
        Pipe diameter D in m; default that of the line's cross-section, √(4A/π).
    """

    friction_factor: float
    diameter: float | None = None

    def __post_init__(self):
        _checks.nonnegative("friction_factor", self.friction_factor)
        _optional_diameter(self)

    def secant_power(self, density: float, area: float):
        """(c, e) of j(Q)/Q = c abs(Q)^e: f ρ / (2 D A²), and 1.

        Parameters
        ----------
        density, area : float
            ρ in kg/m³ and the cross-section A in m².
        """
        return self.friction_factor * density / (2.0 * diameter_of(self, area) * area**2), 1.0


@dataclass(frozen=True)
class BlasiusFriction(_PowerSecant):
    """Blasius' smooth-pipe turbulent friction, f = 0.316 Re^(-1/4) (roughly 4e3 < Re < 1e5):
    j = 0.1582 Re^(3/4) μ V / D² (the paper's Eq. 15) with V = Q/A and Re = ρ abs(V) D / μ.

    Parameters
    ----------
    viscosity : float
        Dynamic viscosity μ in Pa·s.
    diameter : float, optional
        Pipe diameter D in m; default that of the line's cross-section, √(4A/π).
    """

    viscosity: float
    diameter: float | None = None

    def __post_init__(self):
        _checks.positive("viscosity", self.viscosity)
        _optional_diameter(self)

    def secant_power(self, density: float, area: float):
        """(c, e) of j(Q)/Q = c abs(Q)^e: 0.1582 (ρ D / (A μ))^(3/4) μ / (D² A), and 3/4
        (Re = ρ abs(Q) D / (A μ)).

        Parameters
        ----------
        density, area : float
            ρ in kg/m³ and the cross-section A in m².
        """
        d = diameter_of(self, area)
        per_flow = density * d / (area * self.viscosity)  # Re per m³/s
        return (BLASIUS_COEFFICIENT * per_flow**BLASIUS_EXPONENT * self.viscosity
                / (d**2 * area)), BLASIUS_EXPONENT


#: The keys the frequency-dependent laws share in a rig file.
_VISCOSITY = RigKey(name="viscosity", check="positive", unit="Pa·s", doc="dynamic viscosity μ",
                    required=True)
_DIAMETER = RigKey(name="diameter", check="positive", unit="m",
                   doc="the friction law's pipe diameter, default √(4A/π)")


@dataclass(frozen=True)
class ZielkeFriction(_PowerSecant):
    """Laminar friction with its frequency dependence (Zielke 1968): Poiseuille's steady part
    j_s = 32 μ V / D², and the unsteady part (16 μ / D²) ∫ W(τ - τ') ∂V/∂t' dt' with
    Zielke's weighting function of the dimensionless time τ = 4 ν t / D².

    W(τ) = Σ_k exp(-λ_k² τ) exactly, λ_k the zeros of the Bessel function J_2 (its
    small-τ series, 0.282095 τ^(-1/2) - 1.25 + ..., and Zielke's five terms for τ > 0.02 are
    approximations of this sum): an exponential sum, so the convolution runs recursively
    (Trikha 1975; Vítkovský et al. 2004), one state per term. In the Laplace domain it gives
    the exact laminar F(s) = 1 + 8ν/(r² s) + 4 Σ_k 1/(λ_k² + s r²/ν) (r = D/2), which tends to
    Poiseuille's resistance plus the momentum factor 4/3 at low frequency.

    Parameters
    ----------
    viscosity : float
        Dynamic viscosity μ in Pa·s.
    diameter : float, optional
        Pipe diameter D in m; default that of the line's cross-section, √(4A/π).
    """

    viscosity: float
    diameter: float | None = None
    rig_form: ClassVar[RigForm] = RigForm(kind="zielke", doc="laminar, frequency-dependent",
                                          keys=(_VISCOSITY, _DIAMETER))

    def __post_init__(self):
        _checks.positive("viscosity", self.viscosity)
        _optional_diameter(self)

    def secant_power(self, density: float, area: float):
        """(c, e) of the steady part's j_s/Q = c abs(Q)^e: Poiseuille's 32 μ / (D² A), and 0.

        Parameters
        ----------
        density, area : float
            ρ in kg/m³ and the cross-section A in m².
        """
        return 32.0 * self.viscosity / (diameter_of(self, area)**2 * area), 0.0

    def steady_resistance(self, *, length: float, area: float, density: float) -> float:
        """Poiseuille's 32 μ L/(D² A) in Pa·s/m³.

        Parameters
        ----------
        length, area, density : float
            The line's L (m), A (m²) and ρ (kg/m³).
        """
        return float(self.secant(0.0, density, area)) * length

    def check_regime(self, q, *, density: float, area: float, where: str) -> None:
        """Warn (:class:`~compressor_control.ApproximationWarning`) where a flow is turbulent
        (Re above :data:`CRITICAL_REYNOLDS`), where the laminar law does not hold.

        Parameters
        ----------
        q : array_like
            Volume flows in m³/s (the largest magnitude is checked).
        density, area : float
            ρ in kg/m³ and the cross-section A in m².
        where : str
            What ran, for the message.
        """
        if np.size(q) == 0:
            return
        reynolds = density * float(np.max(np.abs(q))) / area * diameter_of(self, area) \
            / self.viscosity
        if reynolds > CRITICAL_REYNOLDS:
            warnings.warn(ApproximationWarning(
                f"friction: {where} reached Re = {reynolds:.3g}, turbulent, where Zielke's "
                "laminar friction does not hold (VardyBrownFriction is the turbulent model)"),
                stacklevel=3)

    def recursion(self, step: float, density: float, area: float, cutoff: float = 50.0):
        """The convolution's recursion over time steps of ``step`` s.

        With ∂Q/∂t constant within each step, each term's state advances as
        y_k ← e^(-λ_k² Δτ) y_k + (1 - e^(-λ_k² Δτ))/(λ_k² Δτ) ΔQ; the terms with λ_k² Δτ
        beyond ``cutoff`` decay within a step, and their sum enters as one weight on the last
        step's ΔQ. The unsteady gradient is ``coefficient`` × (Σ y_k + tail ΔQ).

        Parameters
        ----------
        step : float
            Δt in s.
        density, area : float
            ρ in kg/m³ and the cross-section A in m².
        cutoff : float, default 50.0
            The λ² Δτ beyond which terms are lumped into the tail.

        Returns
        -------
        (numpy.ndarray, numpy.ndarray, float, float)
            Per-step decay factors, increment weights, the tail weight and the coefficient
            16 μ/(D² A) in Pa·s/m⁴.
        """
        nu, d = self.viscosity / density, diameter_of(self, area)
        dtau = 4.0 * nu * step / d**2
        count = max(8, math.ceil(math.sqrt(cutoff / dtau) / math.pi))
        lam2 = jn_zeros(2, count) ** 2
        # Σ_{k > K} 1/(λ_k² Δτ), from λ_k ≈ (k + 3/4) π for large k.
        tail = float(polygamma(1, count + 1.75)) / (math.pi**2 * dtau)
        return _recursion(lam2, np.ones(count), tail, dtau, self.viscosity, d, area)


@dataclass(frozen=True)
class VardyBrownFriction(_PowerSecant):
    """Turbulent smooth-pipe friction with its frequency dependence (Vardy & Brown 2003):
    Blasius' steady part, and the unsteady part (16 μ / D²) ∫ W(τ - τ') ∂V/∂t' dt' with the
    weighting function W(τ) = A* e^(-B* τ)/√τ, A* = 1/(2√π), B* = Re^κ/12.86,
    κ = log10(15.29/Re^0.0567), τ = 4 ν t / D², for the mean flow's Reynolds number (the
    "approximate" form Vítkovský et al. 2004 fit; it assumes a frozen turbulent viscosity
    profile, so it holds for perturbations about that flow).

    W is run as an exponential sum: 1/√(π τ) = (2/π) ∫_0^∞ e^(-λ² τ) dλ, taken by the
    trapezoidal rule in ln λ (20 nodes per decade: 6e-6 relative, tested), gives
    W = Σ_k m_k e^(-(λ_k² + B*) τ). In the Laplace domain its F(s) gains 2/√(B* + s D²/(4ν)).

    Parameters
    ----------
    viscosity : float
        Dynamic viscosity μ in Pa·s.
    diameter : float, optional
        Pipe diameter D in m; default that of the line's cross-section, √(4A/π).
    reynolds : float
        The mean flow's Reynolds number (> 0; below 2300, laminar, an
        :class:`~compressor_control.ApproximationWarning`).
    """

    viscosity: float
    reynolds: float
    diameter: float | None = None
    rig_form: ClassVar[RigForm] = RigForm(
        kind="vardy_brown", doc="turbulent about reynolds, frequency-dependent",
        keys=(_VISCOSITY, RigKey(name="reynolds", check="positive", unit="1",
                                 doc="the mean flow's Reynolds number", required=True),
              _DIAMETER))

    def __post_init__(self):
        _checks.positive("viscosity", self.viscosity)
        _optional_diameter(self)
        if _checks.positive("reynolds", self.reynolds) <= CRITICAL_REYNOLDS:
            warnings.warn(ApproximationWarning(
                f"reynolds: {self.reynolds:g} is laminar, where Vardy–Brown's turbulent "
                "weighting function does not hold (ZielkeFriction is the laminar model)"),
                stacklevel=3)

    @property
    def decay_rate(self) -> float:
        """B*, the weighting function's decay rate in the dimensionless time τ."""
        kappa = math.log10(15.29 / self.reynolds**0.0567)
        return self.reynolds**kappa / 12.86

    def secant_power(self, density: float, area: float):
        """(c, e) of Blasius' steady j_s/Q = c abs(Q)^e (see :class:`BlasiusFriction`).

        Parameters
        ----------
        density, area : float
            ρ in kg/m³ and the cross-section A in m².
        """
        return BlasiusFriction(self.viscosity, self.diameter).secant_power(density, area)

    def mean_flow(self, density: float, area: float) -> float:
        """The mean volume flow of :attr:`reynolds` in m³/s.

        Parameters
        ----------
        density, area : float
            ρ in kg/m³ and the cross-section A in m².
        """
        return self.reynolds * self.viscosity / (density * diameter_of(self, area)) * area

    def steady_resistance(self, *, length: float, area: float, density: float) -> float:
        """Blasius' tangent at the mean flow: 1.75 times its secant, in Pa·s/m³.

        Parameters
        ----------
        length, area, density : float
            The line's L (m), A (m²) and ρ (kg/m³).
        """
        mean = self.mean_flow(density, area)
        return BLASIUS_TANGENT * float(self.secant(mean, density, area)) * length

    def weighting(self, tau):
        """W(τ) = A* e^(-B* τ)/√τ.

        Parameters
        ----------
        tau : array_like
            Dimensionless time 4 ν t / D² (> 0).
        """
        tau = np.asarray(tau, dtype=float)
        return np.exp(-self.decay_rate * tau) / (2.0 * np.sqrt(math.pi * tau))

    def exponential_sum(self, dtau: float, cutoff: float = 50.0):
        """(rates n_k, weights m_k, tail) with W(τ) ≈ Σ m_k e^(-n_k τ) for τ >= ``dtau``; the
        tail is Σ m_k/(n_k Δτ) of the nodes beyond λ² Δτ = ``cutoff``, which decay within a
        step.

        Parameters
        ----------
        dtau : float
            The step in τ.
        cutoff : float, default 50.0
            The λ² Δτ beyond which nodes are lumped into the tail.
        """
        b = self.decay_rate
        top = math.sqrt(cutoff / dtau)
        bottom = min(1e-3 * math.sqrt(b), 1e-3 / math.sqrt(dtau))
        u = np.linspace(math.log(bottom), math.log(top), int(20 * math.log10(top / bottom)) + 2)
        lam = np.exp(u)
        m = lam * (u[1] - u[0]) / math.pi  # (1/π) ∫ e^(-λ² τ) dλ: 1/(2√(πτ))
        m[[0, -1]] *= 0.5
        m[0] += bottom / math.pi  # ∫_0^bottom, where e^(-λ² τ) ≈ 1
        rates = lam**2 + b
        # (1/π) ∫_top^∞ dλ / ((λ² + B*) Δτ), the nodes that decay within a step.
        tail = (math.pi / 2 - math.atan(top / math.sqrt(b))) / (math.pi * math.sqrt(b) * dtau)
        return rates, m, tail

    def recursion(self, step: float, density: float, area: float, cutoff: float = 50.0):
        """The convolution's recursion over time steps, as for
        :meth:`ZielkeFriction.recursion`.

        Parameters
        ----------
        step : float
            Δt in s.
        density, area : float
            ρ in kg/m³ and the cross-section A in m².
        cutoff : float, default 50.0
            The n_k Δτ beyond which terms are lumped into the tail.

        Returns
        -------
        (numpy.ndarray, numpy.ndarray, float, float)
            Per-step decay factors, increment weights, the tail weight and the coefficient
            16 μ/(D² A) in Pa·s/m⁴.
        """
        d = diameter_of(self, area)
        dtau = 4.0 * self.viscosity / density * step / d**2
        rates, m, tail = self.exponential_sum(dtau, cutoff)
        return _recursion(rates, m, tail, dtau, self.viscosity, d, area)


def _recursion(rates, weights, tail, dtau, viscosity, diameter, area):
    """The recursion of W(τ) = Σ m_k e^(-n_k τ) over steps of Δτ with ∂Q/∂t constant within
    each: decay factors e^(-n_k Δτ), increment weights m_k (1 - e^(-n_k Δτ))/(n_k Δτ), the tail
    weight, and the coefficient 16 μ/(D² A) of the unsteady gradient in Pa·s/m⁴."""
    x = rates * dtau
    return np.exp(-x), weights * -np.expm1(-x) / x, tail, 16.0 * viscosity / (diameter**2 * area)


def blasius_resistance(*, density: float, velocity: float, diameter: float,
                       viscosity: float = 1.81e-5) -> float:
    """Blasius' turbulent resistance per unit length for velocity, Eq. 15.

    R' = 0.1582 Re^{3/4} μ / D², with Re = ρ ``|u|`` D / μ, so that Δp/L = R' u.
    Blasius' law holds for smooth pipes at roughly 4e3 < Re < 1e5.

    Parameters
    ----------
    density : float
        ρ0 in kg/m³.
    velocity : float
        Mean flow velocity u0 in m/s (its magnitude is used).
    diameter : float
        Pipe diameter D in m.
    viscosity : float, default 1.81e-5
        Dynamic viscosity μ in kg/(m s) (air at 20 °C).

    Returns
    -------
    float
        R' in kg/(m³ s). Convert to the total line resistance with R = R'·L/A.

    Examples
    --------
    Air at 5 m/s in a 0.3 m pipe (Re = 9.9e4, inside the law's range): the same as the
    Darcy form f ρ u/(2D) with Blasius' f = 0.316 Re^(-1/4).

    >>> round(blasius_resistance(density=1.2, velocity=5.0, diameter=0.3), 4)
    0.1782
    """
    rho = _checks.positive("density", density)
    u = abs(_checks.real("velocity", velocity))
    d = _checks.positive("diameter", diameter)
    mu = _checks.positive("viscosity", viscosity)
    area = math.pi * d**2 / 4.0  # the secant per volume flow, times A: per velocity
    return float(BlasiusFriction(mu, d).secant(u * area, rho, area)) * area


def secant(friction, q, *, density: float, area: float, length: float):
    """j(Q)/Q of any of the laws above, in Pa·s/m⁴.

    Parameters
    ----------
    friction : one of :data:`KINDS`
        The law (of an unsteady law, its steady part).
    q : array_like
        Volume flow in m³/s.
    density, area, length : float
        The line's ρ (kg/m³), cross-section (m²) and length (m).
    """
    return _secant(q, secant_power(friction, density=density, area=area, length=length))


def secant_power(friction, *, density: float, area: float, length: float):
    """(c, e) of j(Q)/Q = c abs(Q)^e (Pa·s/m⁴ at Q in m³/s) of any of the laws above.

    Parameters
    ----------
    friction : one of :data:`KINDS`
        The law (of an unsteady law, its steady part).
    density, area, length : float
        The line's ρ (kg/m³), cross-section (m²) and length (m).
    """
    if isinstance(friction, LinearFriction):
        return friction.secant_power(length)
    return friction.secant_power(density, area)


def diameter_of(friction, area: float) -> float:
    """The law's pipe diameter in m, or that of the cross-section ``area`` (m²) if it has none.

    Parameters
    ----------
    friction : a friction law with a ``diameter``
        The law.
    area : float
        The line's cross-section A in m².
    """
    if friction.diameter is None:
        return math.sqrt(4.0 * area / math.pi)
    return float(friction.diameter)


def _optional_diameter(friction):
    if friction.diameter is not None:
        _checks.positive("diameter", friction.diameter)


#: The laws by kind, for error messages.
KINDS = (LinearFriction, QuadraticFriction, BlasiusFriction, ZielkeFriction,
         VardyBrownFriction)
#: The laws a rig file's line may name (``friction = ...``; "steady" is R alone), each with
#: its :class:`~compressor_control.components.rig_form.RigForm`.
RIG_FRICTION_LAWS = (ZielkeFriction, VardyBrownFriction)
