"""An equilibrium of a compression system, as the analyses take it."""

from dataclasses import dataclass

from .. import _checks

__all__ = ["OperatingPoint"]


@dataclass(frozen=True)
class OperatingPoint:
    """An equilibrium of a :class:`CompressionSystem`.

    Parameters
    ----------
    speed : float
        Rotor speed N in rev/min.
    throttle_opening : float
        Throttle opening y in [0, 1].
    m_dot : float
        Compressor mass flow in kg/s (through line and throttle too, less ``m_bleed``).
    p_c, p_2, p_1 : float
        Compressor outlet, plenum and ambient pressures in Pa (without a plenum p_2 is the
        throttle's upstream pressure, at the discharge line's end).
    compressor_slope : float
        a = ∂Δp_c/∂ṁ in Pa/(kg/s).
    throttle_slope : float
        g = ∂ṁ_t/∂p_2 in kg/(s Pa).
    bleed_opening, ccv_opening : float
        Openings of the bleed and close-coupled valves (where the system has them).
    m_bleed : float
        Bleed mass flow in kg/s.
    drive_torque : float
        With a :class:`Rotor`, the drive torque τ_d in N·m that holds ``speed`` (the
        compressor's torque there); 0 without one (the speed is then an input).
    """

    speed: float
    throttle_opening: float
    m_dot: float
    p_c: float
    p_2: float
    p_1: float
    compressor_slope: float
    throttle_slope: float
    bleed_opening: float = 0.0
    ccv_opening: float = 1.0
    m_bleed: float = 0.0
    drive_torque: float = 0.0

    def __post_init__(self):
        # An operating point may be written by hand (to linearise at it): every field is
        # checked, so that a NaN cannot reach a state-space model.
        _checks.positive("speed", self.speed)
        for name in ("throttle_opening", "bleed_opening", "ccv_opening"):
            _checks.fraction(name, getattr(self, name))
        for name in ("p_c", "p_2", "p_1"):
            _checks.positive(name, getattr(self, name))
        for name in ("m_dot", "compressor_slope", "m_bleed", "drive_torque"):
            _checks.real(name, getattr(self, name))
        _checks.nonnegative("throttle_slope", self.throttle_slope)

    @property
    def pressure_rise(self) -> float:
        """Δp_c = p_c - p_1 in Pa."""
        return self.p_c - self.p_1
