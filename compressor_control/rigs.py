"""Rig presets. First: the centrifugal compressor test rig of van Helvoirt & de Jager (2007)."""

from .gas import Gas
from .line import TransmissionLine

__all__ = ["DISCHARGE_TEMPERATURE", "van_helvoirt_2007_line"]

#: Discharge temperature in K chosen so that c0 = √(γ R T) = 348.7 m/s, which makes the
#: paper's reported ω_l = 1.4/τ equal 31.7 rad/s for L_p = 15.4 m (τ = 44.16 ms).
DISCHARGE_TEMPERATURE = 302.6

#: Mean discharge pressure in Pa (pressure ratio 1.5, mid-range at 15,723 rev/min).
DISCHARGE_PRESSURE = 1.5e5


def van_helvoirt_2007_line(*, p: float = DISCHARGE_PRESSURE, T: float = DISCHARGE_TEMPERATURE,
                           gas: Gas | None = None, **kwargs) -> TransmissionLine:
    """The discharge line of Table 2: L_p = 15.4 m, A_p = 0.0707 m², R' = 0.674, κ = 1.25.

    Parameters
    ----------
    p : float, default 1.5e5
        Mean line pressure in Pa (sets ρ0).
    T : float, default 302.6
        Mean line temperature in K (sets c0 and ρ0).
    gas : Gas, optional
        Working fluid; dry air by default.
    **kwargs
        Passed to :class:`TransmissionLine` (for example ``omega_l``).

    Examples
    --------
    >>> line = van_helvoirt_2007_line()
    >>> round(1.4 / line.tau, 1)
    31.7
    """
    gas = Gas() if gas is None else gas
    return TransmissionLine.from_blasius(
        length=15.4, area=0.0707, resistance_per_length=0.674, kappa=kwargs.pop("kappa", 1.25),
        density=gas.density(p, T), speed_of_sound=gas.speed_of_sound(T), **kwargs)
