"""Steady friction laws of a pipe: the pressure gradient that a volume flow Q costs.

Each law gives the gradient j(Q) in Pa/m (Δp/L in steady flow, odd in Q) through its secant
j(Q)/Q in Pa·s/m⁴, finite at Q = 0, which is what the method of characteristics
(:mod:`compressor_control.moc`) integrates by the trapezoidal rule. Small signals see the
tangent ∂j/∂Q: equal to the secant for the linear law, twice it for the quadratic law and
1.75 times it for Blasius' law.
"""

from dataclasses import dataclass

import numpy as np

from .. import _checks

__all__ = ["KINDS", "BlasiusFriction", "LinearFriction", "QuadraticFriction", "secant"]


@dataclass(frozen=True)
class LinearFriction:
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

    def secant(self, q, length: float):
        """j(Q)/Q in Pa·s/m⁴ for a line of ``length`` m.

        Parameters
        ----------
        q : array_like
            Volume flow in m³/s.
        length : float
            The line's length in m.
        """
        return np.full(np.shape(q), self.resistance / length)


@dataclass(frozen=True)
class QuadraticFriction:
    """Darcy–Weisbach friction j = f ρ Q abs(Q) / (2 D A²) with a constant friction factor.

    Parameters
    ----------
    friction_factor : float
        Darcy's f (dimensionless).
    diameter : float
        Pipe diameter D in m.
    """

    friction_factor: float
    diameter: float

    def __post_init__(self):
        _checks.nonnegative("friction_factor", self.friction_factor)
        _checks.positive("diameter", self.diameter)

    def secant(self, q, density: float, area: float):
        """j(Q)/Q = f ρ abs(Q) / (2 D A²) in Pa·s/m⁴.

        Parameters
        ----------
        q : array_like
            Volume flow in m³/s.
        density, area : float
            ρ in kg/m³ and the cross-section A in m².
        """
        return self.friction_factor * density * np.abs(q) / (2.0 * self.diameter * area**2)


@dataclass(frozen=True)
class BlasiusFriction:
    """Blasius' smooth-pipe turbulent friction, f = 0.316 Re^(-1/4) (roughly 4e3 < Re < 1e5):
    j = 0.158 Re^(3/4) μ V / D² (the paper's Eq. 15) with V = Q/A and Re = ρ abs(V) D / μ.

    Parameters
    ----------
    viscosity : float
        Dynamic viscosity μ in Pa·s.
    diameter : float
        Pipe diameter D in m.
    """

    viscosity: float
    diameter: float

    def __post_init__(self):
        _checks.positive("viscosity", self.viscosity)
        _checks.positive("diameter", self.diameter)

    def secant(self, q, density: float, area: float):
        """j(Q)/Q = 0.158 Re^(3/4) μ / (D² A) in Pa·s/m⁴ (zero at Q = 0).

        Parameters
        ----------
        q : array_like
            Volume flow in m³/s.
        density, area : float
            ρ in kg/m³ and the cross-section A in m².
        """
        reynolds = density * np.abs(np.asarray(q, dtype=float)) / area * self.diameter \
            / self.viscosity
        return 0.158 * reynolds**0.75 * self.viscosity / (self.diameter**2 * area)


def secant(friction, q, *, density: float, area: float, length: float):
    """j(Q)/Q of any of the laws above, in Pa·s/m⁴.

    Parameters
    ----------
    friction : LinearFriction, QuadraticFriction or BlasiusFriction
        The law.
    q : array_like
        Volume flow in m³/s.
    density, area, length : float
        The line's ρ (kg/m³), cross-section (m²) and length (m).
    """
    if isinstance(friction, LinearFriction):
        return friction.secant(q, length)
    return friction.secant(q, density, area)


#: The laws by kind, for error messages.
KINDS = (LinearFriction, QuadraticFriction, BlasiusFriction)
