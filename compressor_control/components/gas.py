"""Ideal-gas properties of the working fluid (air by default)."""

import math
from dataclasses import dataclass

from .. import _checks
from ..errors import ParameterError

__all__ = ["Gas"]


@dataclass(frozen=True)
class Gas:
    """An ideal gas with constant specific heats.

    Parameters
    ----------
    gas_constant : float, default 287.05
        Specific gas constant R in J/(kg K) (dry air), in (0, 1e4] (hydrogen: 4124).
    gamma : float, default 1.4
        Ratio of specific heats cp/cv (dimensionless), in (1, 2] (monatomic gases: 5/3).

    Examples
    --------
    >>> air = Gas()
    >>> round(air.speed_of_sound(293.15), 2)
    343.23
    >>> round(air.density(101325.0, 293.15), 4)
    1.2041
    """

    gas_constant: float = 287.05
    gamma: float = 1.4

    def __post_init__(self):
        if not 0.0 < _checks.real("gas_constant", self.gas_constant) <= 1e4:  # H2: 4124
            raise ParameterError("gas_constant", f"must lie in (0, 1e4] J/(kg·K), got "
                                 f"{self.gas_constant!r}")
        if not 1.0 < _checks.real("gamma", self.gamma) <= 2.0:  # monatomic gases: 5/3
            raise ParameterError("gamma", f"must lie in (1, 2], got {self.gamma!r}")

    def density(self, p, T):
        """Density ρ = p / (R T) in kg/m³ from pressure ``p`` (Pa) and temperature ``T`` (K).

        Parameters
        ----------
        p : float
            Pressure in Pa.
        T : float
            Temperature in K.
        """
        return _checks.positive("p", p) / (self.gas_constant * _checks.positive("T", T))

    def speed_of_sound(self, T):
        """Isentropic speed of sound c = √(γ R T) in m/s at temperature ``T`` (K).

        Parameters
        ----------
        T : float
            Temperature in K.
        """
        return math.sqrt(self.gamma * self.gas_constant * _checks.positive("T", T))

    def temperature_for_speed_of_sound(self, c):
        """Temperature in K at which the speed of sound equals ``c`` (m/s).

        Parameters
        ----------
        c : float
            Speed of sound in m/s.
        """
        return _checks.positive("c", c) ** 2 / (self.gamma * self.gas_constant)
