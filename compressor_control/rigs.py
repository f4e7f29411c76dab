"""Rig presets. First: the centrifugal compressor test rig of van Helvoirt & de Jager (2007).

The paper gives the rig's geometry (Tables 1 and 2) but shows its compressor
map only as a figure (Fig. 3). :func:`van_helvoirt_2007_map_points` is a
**reconstruction**, not the measured data: a plausible map at the paper's five
measured speeds from stated assumptions (below). Replace it with your own
measured points through :meth:`CompressorMap.from_points`.

Reconstruction assumptions
--------------------------
* Impeller tip diameter D = 0.3 m, 17 blades, a 1 MW drive; tip speed U = π D N/60.
* Flow coefficient φ = ṁ/(ρ_1 U D²) (ṁ ∝ N, the fan law), with the stable
  branch between φ_peak = 0.12 (peak of the speed line) and φ_choke = 0.24.
* Isentropic head coefficient ψ(φ) = ψ_p - (ψ_p - ψ_c)((φ - φ_p)/(φ_c - φ_p))²
  with ψ_p = 0.694 and ψ_c = 0.488, and pressure ratio
  PR = (1 + ψ U²/(c_p T_1))^{γ/(γ-1)}: PR 1.60 to 1.40 at 15,723 rev/min and
  2.01 to 1.66 at 19,512 rev/min, flows of 3-8.5 kg/s, shaft power below
  0.6 MW at 80 % efficiency.
* Six "measured" points per speed line from just right of the peak
  (1.1 φ_peak) to φ_choke; shut-off head Δp_0 = 0.75 Δp_peak (the paper tuned
  this "valley point"; it is not in the paper).
"""

import math

import numpy as np

from .components.characteristic import CompressorMap
from .components.gas import Gas
from .components.line import TransmissionLine
from .components.valves import IECValve
from .model.system import CompressionSystem

__all__ = [
    "DISCHARGE_PRESSURE",
    "DISCHARGE_TEMPERATURE",
    "MEASURED_SPEEDS",
    "butterfly_valve",
    "van_helvoirt_2007",
    "van_helvoirt_2007_line",
    "van_helvoirt_2007_map",
    "van_helvoirt_2007_map_points",
]

#: Discharge temperature in K chosen so that c0 = √(γ R T) = 348.7 m/s, which makes the
#: paper's reported ω_l = 1.4/τ equal 31.7 rad/s for L_p = 15.4 m (τ = 44.16 ms).
DISCHARGE_TEMPERATURE = 302.6

#: Mean discharge pressure in Pa (pressure ratio 1.5, mid-range at 15,723 rev/min).
DISCHARGE_PRESSURE = 1.5e5

#: Ambient (suction and throttle-exit) state.
AMBIENT_PRESSURE = 101325.0
AMBIENT_TEMPERATURE = 293.15

#: Speeds of the measured speed lines of Fig. 3, rev/min.
MEASURED_SPEEDS = (13783.0, 15723.0, 17636.0, 19512.0, 20855.0)

IMPELLER_DIAMETER = 0.3
_PHI_PEAK, _PHI_CHOKE = 0.12, 0.24
_PSI_PEAK, _PSI_CHOKE = 0.694, 0.488
_SHUTOFF_RATIO = 0.75


def _pressure_rise(phi, speed, gas):
    """Reconstructed Δp in Pa at flow coefficient ``phi`` and ``speed`` (rev/min)."""
    tip = math.pi * IMPELLER_DIAMETER * speed / 60.0
    psi = _PSI_PEAK - (_PSI_PEAK - _PSI_CHOKE) * ((phi - _PHI_PEAK) / (_PHI_CHOKE - _PHI_PEAK))**2
    cp = gas.gamma * gas.gas_constant / (gas.gamma - 1.0)
    ratio = (1.0 + psi * tip**2 / (cp * AMBIENT_TEMPERATURE)) ** (gas.gamma / (gas.gamma - 1.0))
    return AMBIENT_PRESSURE * (ratio - 1.0)


def van_helvoirt_2007_map_points(gas: Gas | None = None) -> np.ndarray:
    """Reconstructed stable operating points at the paper's five speeds (see module notes).

    Parameters
    ----------
    gas : Gas, optional
        The gas (air by default).

    Returns
    -------
    numpy.ndarray, shape (30, 3)
        Rows (speed in rev/min, mass flow in kg/s, pressure rise in Pa).
    """
    gas = Gas() if gas is None else gas
    rho1 = gas.density(AMBIENT_PRESSURE, AMBIENT_TEMPERATURE)
    rows = []
    for speed in MEASURED_SPEEDS:
        tip = math.pi * IMPELLER_DIAMETER * speed / 60.0
        for phi in np.linspace(1.1 * _PHI_PEAK, _PHI_CHOKE, 6):
            rows.append((speed, phi * rho1 * tip * IMPELLER_DIAMETER**2,
                         _pressure_rise(phi, speed, gas)))
    return np.array(rows)


def van_helvoirt_2007_map(gas: Gas | None = None) -> CompressorMap:
    """The reconstructed compressor map: cubic fits of the points, shut-off at 0.75 of the peak.

    Parameters
    ----------
    gas : Gas, optional
        The gas (air by default).
    """
    gas = Gas() if gas is None else gas
    shutoff = {speed: _SHUTOFF_RATIO * _pressure_rise(_PHI_PEAK, speed, gas)
               for speed in MEASURED_SPEEDS}
    return CompressorMap.from_points(van_helvoirt_2007_map_points(gas), shutoff_pressure=shutoff)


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


def butterfly_valve(gas: Gas | None = None) -> IECValve:
    """The throttle at the end of the discharge line: a butterfly valve, IEC 60534-2-1.

    Kv = 1500 m³/h at full opening, x_T = 0.4 (a butterfly's low pressure
    recovery factor), linear trim, inlet at the discharge temperature.

    Parameters
    ----------
    gas : Gas, optional
        The gas (air by default).
    """
    gas = Gas() if gas is None else gas
    return IECValve(kv=1500.0, x_t=0.4, temperature=DISCHARGE_TEMPERATURE, gas=gas)


def van_helvoirt_2007(pipeline: bool = True, *, discharge_pressure: float = DISCHARGE_PRESSURE,
                      discharge_temperature: float = DISCHARGE_TEMPERATURE,
                      gas: Gas | None = None, **line_options) -> CompressionSystem:
    """The test rig of van Helvoirt & de Jager (2007) as a :class:`CompressionSystem`.

    Parameters
    ----------
    pipeline : bool, default True
        ``False``: the Greitzer model of Table 1 (L_c = 10.6 m, A_c = 0.0255 m²,
        V_2 = 9.82 m³). ``True``: the combined model of Table 2 (V_2 = 7.62 m³
        and the 15.4 m discharge line, ω_l = 2/τ by default).
    discharge_pressure, discharge_temperature : float
        Mean discharge state in Pa and K: sets the plenum's speed of sound c_2
        and the line's ρ0, c0. The default temperature makes c0 = 348.7 m/s so
        that 1.4/τ = 31.7 rad/s, as the paper reports.
    gas : Gas, optional
        Working fluid; dry air by default.
    **line_options
        Passed to :class:`TransmissionLine` (``omega_l``, ``kappa``).

    Examples
    --------
    >>> rig = van_helvoirt_2007(pipeline=False)
    >>> round(rig.helmholtz_frequency, 2)
    5.46
    """
    gas = Gas() if gas is None else gas
    line = None
    if pipeline:
        line = van_helvoirt_2007_line(p=discharge_pressure, T=discharge_temperature, gas=gas,
                                      **line_options)
    elif line_options:
        raise TypeError(f"line options {sorted(line_options)} need pipeline=True")
    return CompressionSystem(
        duct_length=10.6, duct_area=0.0255, plenum_volume=7.62 if pipeline else 9.82,
        sound_speed=gas.speed_of_sound(discharge_temperature), p_ambient=AMBIENT_PRESSURE,
        compressor=van_helvoirt_2007_map(gas), throttle=butterfly_valve(gas), pipeline=line,
        impeller_diameter=IMPELLER_DIAMETER, gas=gas)
