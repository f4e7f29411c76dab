"""Throttles: static mass-flow laws ṁ(p_up, p_down, opening) in kg/s.

Each throttle offers :meth:`mass_flow`, its partial derivatives
:meth:`flow_derivatives` (for the analytic linearisation) and the inverse
:meth:`upstream_pressure` (for equilibria). Flow from ``p_up`` to ``p_down``
is positive; reverse flow is handled symmetrically.
"""

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from scipy.optimize import brentq

from .. import _checks
from ..errors import ParameterError
from .gas import Gas

__all__ = ["IECValve", "SquareRootThrottle"]

#: N6 of IEC 60534-2-1 for Kv, kg/h, kPa and kg/m³, converted to kg/s and Pa.
N6_SI = 3.16 / 3600.0 / math.sqrt(1000.0)


def _opening(opening):
    """Validate a valve opening in [0, 1] (scalar or array)."""
    y = np.asarray(opening, dtype=float)
    if not np.all(np.isfinite(y)) or np.any(y < 0.0) or np.any(y > 1.0):
        raise ParameterError("opening", f"must lie in [0, 1], got {opening!r}")
    return y


def _pressures(p_up, p_down):
    up, down = np.asarray(p_up, dtype=float), np.asarray(p_down, dtype=float)
    if not (np.all(np.isfinite(up)) and np.all(up > 0)):
        raise ParameterError("p_up", f"must be finite and > 0 Pa, got {p_up!r}")
    if not (np.all(np.isfinite(down)) and np.all(down > 0)):
        raise ParameterError("p_down", f"must be finite and > 0 Pa, got {p_down!r}")
    return up, down


def _scalar_or_array(x):
    return float(x) if np.ndim(x) == 0 else x


@dataclass(frozen=True)
class SquareRootThrottle:
    """The square-root law ṁ = k·y·sign(Δp)·√|Δp|, Δp = p_up - p_down.

    Parameters
    ----------
    gain : float
        k in kg/(s·√Pa): the mass flow at full opening and 1 Pa drop.

    Notes
    -----
    ∂ṁ/∂p_up = k y / (2 √|Δp|) is unbounded at Δp = 0; linearise only at a
    non-zero pressure drop.
    """

    gain: float

    def __post_init__(self):
        _checks.positive("gain", self.gain)

    def mass_flow(self, p_up, p_down, opening):
        """Mass flow in kg/s from ``p_up`` to ``p_down`` (Pa) at ``opening`` in [0, 1]."""
        up, down = _pressures(p_up, p_down)
        dp = up - down
        return _scalar_or_array(self.gain * _opening(opening) * np.sign(dp) * np.sqrt(np.abs(dp)))

    def flow_derivatives(self, p_up, p_down, opening):
        """(∂ṁ/∂p_up, ∂ṁ/∂p_down, ∂ṁ/∂opening) in kg/(s Pa), kg/(s Pa), kg/s."""
        up, down = _pressures(p_up, p_down)
        y = _opening(opening)
        dp = up - down
        if np.any(dp == 0.0):
            raise ParameterError("p_up", "the square-root law has no derivative at zero drop")
        d_up = self.gain * y / (2.0 * np.sqrt(np.abs(dp)))
        return (_scalar_or_array(d_up), _scalar_or_array(-d_up),
                _scalar_or_array(self.gain * np.sign(dp) * np.sqrt(np.abs(dp))))

    def pressure_drop(self, m_dot, opening):
        """Δp = sign(ṁ) (ṁ/(k y))² in Pa that passes ``m_dot`` (kg/s): the valve as a loss.

        Used for a close-coupled valve in series with the compressor; the opening
        must be > 0 (a closed valve in series blocks the flow).
        """
        y = _opening(opening)
        if np.any(y <= 0.0):
            raise ParameterError("opening", "a valve in series needs an opening > 0")
        m = np.asarray(m_dot, dtype=float)
        return _scalar_or_array(np.sign(m) * (m / (self.gain * y)) ** 2)

    def pressure_drop_derivatives(self, m_dot, opening):
        """(∂Δp/∂ṁ, ∂Δp/∂opening) of :meth:`pressure_drop`: 2|ṁ|/(k y)², -2 ṁ|ṁ|/(k² y³)."""
        y = _opening(opening)
        if np.any(y <= 0.0):
            raise ParameterError("opening", "a valve in series needs an opening > 0")
        m = np.asarray(m_dot, dtype=float)
        return (_scalar_or_array(2.0 * np.abs(m) / (self.gain * y) ** 2),
                _scalar_or_array(-2.0 * m * np.abs(m) / (self.gain**2 * y**3)))

    def upstream_pressure(self, m_dot, p_down, opening):
        """p_up in Pa that passes ``m_dot`` (kg/s) at ``opening`` into ``p_down``."""
        y = float(_opening(opening))
        m = _checks.real("m_dot", m_dot)
        if y == 0.0:
            if m != 0.0:
                raise ParameterError("opening", "a closed throttle passes no flow")
            return float(p_down)
        return float(p_down) + math.copysign((m / (self.gain * y)) ** 2, m)


@dataclass(frozen=True)
class IECValve:
    """A control valve for compressible flow after IEC 60534-2-1.

    ṁ = N6 · Kv(y) · Y · √(x · p_up · ρ_up) with N6 = 3.16 (ṁ in kg/h, p in
    kPa, ρ in kg/m³), x = Δp/p_up, expansion factor Y = 1 - x/(3 F_γ x_T),
    F_γ = γ/1.40; choked at x >= F_γ x_T (x = F_γ x_T, Y = 2/3). Reverse flow
    (p_down > p_up) is the same law with the ends exchanged.

    Parameters
    ----------
    kv : float
        Rated flow coefficient Kv at full opening in m³/h.
    x_t : float, default 0.7
        Pressure differential ratio factor x_T at choked flow (0, 1].
    temperature : float, default 293.15
        Inlet temperature in K (the same in either flow direction).
    characteristic : {"linear", "equal_percentage"}
        Inherent trim: Kv(y) = Kv·y, or Kv·R^(y - 1), which leaks Kv/R at y = 0.
    rangeability : float, default 50
        R of the equal-percentage trim, > 1.
    gas : Gas, optional
        Working fluid (air by default).
    """

    kv: float
    x_t: float = 0.7
    temperature: float = 293.15
    characteristic: Literal["linear", "equal_percentage"] = "linear"
    rangeability: float = 50.0
    gas: Gas = field(default_factory=Gas)


    def __post_init__(self):
        _checks.positive("kv", self.kv)
        if not 0.0 < _checks.real("x_t", self.x_t) <= 1.0:
            raise ParameterError("x_t", f"must lie in (0, 1], got {self.x_t!r}")
        _checks.positive("temperature", self.temperature)
        _checks.choice("characteristic", self.characteristic, {"linear", "equal_percentage"})
        if _checks.real("rangeability", self.rangeability) <= 1.0:
            raise ParameterError("rangeability", f"must be > 1, got {self.rangeability!r}")

    @property
    def choked_ratio(self) -> float:
        """F_γ x_T: the pressure-drop ratio x at which the flow chokes."""
        return self.gas.gamma / 1.4 * self.x_t

    def flow_coefficient(self, opening):
        """Kv(y) in m³/h of the inherent trim."""
        y = _opening(opening)
        if self.characteristic == "linear":
            return self.kv * y
        return self.kv * self.rangeability ** (y - 1.0)

    def mass_flow(self, p_up, p_down, opening):
        """Mass flow in kg/s from ``p_up`` to ``p_down`` (Pa) at ``opening`` in [0, 1]."""
        up, down = _pressures(p_up, p_down)
        kv = self.flow_coefficient(opening)
        hi, lo = np.maximum(up, down), np.minimum(up, down)
        x = np.minimum((hi - lo) / hi, self.choked_ratio)
        y_exp = 1.0 - x / (3.0 * self.choked_ratio)
        rho = hi / (self.gas.gas_constant * self.temperature)
        flow = N6_SI * kv * y_exp * np.sqrt(x * hi * rho)
        return _scalar_or_array(np.where(up >= down, flow, -flow))

    def flow_derivatives(self, p_up, p_down, opening):
        """(∂ṁ/∂p_up, ∂ṁ/∂p_down, ∂ṁ/∂opening), analytic, for forward flow p_up > p_down.

        Sub-critical: ṁ = c Kv Y(x) p_up √x with c = N6/√(R T) and x = 1 - p_down/p_up.
        Choked: ṁ = c Kv (2/3) p_up √(F_γ x_T), independent of p_down.
        """
        up, down = _pressures(p_up, p_down)
        if np.any(up <= down):
            raise ParameterError("p_up", "derivatives are given for forward flow p_up > p_down")
        y = _opening(opening)
        c = N6_SI / math.sqrt(self.gas.gas_constant * self.temperature)
        kv = self.flow_coefficient(y)
        if self.characteristic == "linear":
            dkv = self.kv * np.ones_like(y)
        else:
            dkv = kv * math.log(self.rangeability)
        fx = self.choked_ratio
        x = 1.0 - down / up
        choked = x >= fx
        xs = np.minimum(x, fx)
        y_exp = 1.0 - xs / (3.0 * fx)
        # g(x) = Y(x) √x and its derivative, zero once choked.
        g = y_exp * np.sqrt(xs)
        dg = np.where(choked, 0.0, 1.0 / (2.0 * np.sqrt(xs)) - np.sqrt(xs) / (2.0 * fx))
        # ṁ = c Kv p_up g(x), ∂x/∂p_up = p_down/p_up², ∂x/∂p_down = -1/p_up.
        d_up = c * kv * (g + up * dg * down / up**2)
        d_down = -c * kv * dg
        d_y = c * dkv * up * g
        return _scalar_or_array(d_up), _scalar_or_array(d_down), _scalar_or_array(d_y)

    def upstream_pressure(self, m_dot, p_down, opening):
        """p_up in Pa that passes ``m_dot`` >= 0 (kg/s) at ``opening`` into ``p_down``."""
        m = _checks.nonnegative("m_dot", m_dot)
        down = _checks.positive("p_down", p_down)
        if m == 0.0:
            return down
        if float(self.flow_coefficient(opening)) == 0.0:
            raise ParameterError("opening", "a closed valve passes no flow")
        # ṁ grows without bound in p_up (linearly once choked): expand the bracket.
        hi = 2.0 * down
        while self.mass_flow(hi, down, opening) < m:
            hi *= 2.0
        return brentq(lambda p: self.mass_flow(p, down, opening) - m, down, hi,
                      xtol=1e-12 * hi, rtol=1e-14)
