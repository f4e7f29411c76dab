"""An equilibrium of a compression system, as the analyses take it, and its solve."""

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .. import _checks
from ..errors import ConvergenceError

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
        Compressor mass flow in kg/s (through line and throttle too, less ``m_bleed`` and,
        through the throttle, less ``m_recycle``).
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
    recycle_opening : float
        Opening of the recycle valve (where the system has one).
    m_recycle : float
        Recycle mass flow in kg/s, from the plenum back to the compressor inlet.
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
    recycle_opening: float = 0.0
    m_recycle: float = 0.0

    def __post_init__(self):
        # An operating point may be written by hand (to linearise at it): every field is
        # checked, so that a NaN cannot reach a state-space model.
        _checks.positive("speed", self.speed)
        for name in ("throttle_opening", "bleed_opening", "ccv_opening", "recycle_opening"):
            _checks.fraction(name, getattr(self, name))
        for name in ("p_c", "p_2", "p_1"):
            _checks.positive(name, getattr(self, name))
        for name in ("m_dot", "compressor_slope", "m_bleed", "drive_torque", "m_recycle"):
            _checks.real(name, getattr(self, name))
        _checks.nonnegative("throttle_slope", self.throttle_slope)

    @property
    def pressure_rise(self) -> float:
        """Δp_c = p_c - p_1 in Pa."""
        return self.p_c - self.p_1


def solve_equilibrium(system, speed, throttle_opening, bleed_opening, ccv_opening,
                      recycle_opening=0.0) -> OperatingPoint:
    """The equilibrium of :meth:`~compressor_control.CompressionSystem.equilibrium` (see
    there), without its warning beyond the measured map.

    Parameters
    ----------
    system : CompressionSystem
        The model.
    speed : float
        Rotor speed in rev/min.
    throttle_opening, bleed_opening, ccv_opening, recycle_opening : float
        The valves' openings in [0, 1].
    """
    speed = _checks.positive("speed", speed)
    y, y_b, y_c, y_r = (_checks.fraction(name, value) for name, value in (
        ("throttle_opening", throttle_opening), ("bleed_opening", bleed_opening),
        ("ccv_opening", ccv_opening), ("recycle_opening", recycle_opening)))
    system.check_valve_commands(bleed_opening=y_b, ccv_opening=y_c, recycle_opening=y_r)
    p1, compressor = system.p_ambient, system.compressor
    peak_flow, _ = compressor.peak(speed)
    flows = np.linspace(0.0, 4.0 * peak_flow, 801)
    dp_max = 1.01 * float(np.max(compressor.pressure_rise(flows, speed)))

    def state(p2):  # (ṁ_t, p_c, ṁ_c, ṁ_r)
        m_t = system.throttle.mass_flow(p2, p1, y)
        if system.recycle_valve is not None:
            return (m_t, *_recycling(system, p2, m_t, y_b, y_r))
        p_c = p2 + system.line_drop(m_t)
        return m_t, p_c, m_t + _bleed_flow(system, p_c, y_b), 0.0 * m_t

    def residual(p2):
        _, p_c, m_c, m_r = state(p2)
        return (compressor.pressure_rise(m_c, speed) - _ccv_drop(system, m_c, y_c)
                - (p_c - p1 + system.suction_drop(m_c - m_r)))

    grid = p1 + dp_max * np.linspace(1e-9, 1.0, 401)
    values = residual(grid)
    crossings = np.flatnonzero(np.sign(values[:-1]) != np.sign(values[1:]))
    if crossings.size == 0:
        raise ConvergenceError(
            f"no equilibrium at speed {speed:g} rev/min, throttle_opening {y:g}: the "
            "load line does not cross the compressor characteristic")
    k = crossings[-1]
    p2 = brentq(residual, grid[k], grid[k + 1], xtol=1e-10, rtol=1e-14)
    if abs(residual(p2)) > 1e-6 * dp_max:
        raise ConvergenceError(f"equilibrium solve did not converge at speed {speed:g}")
    m_t, p_c, m_c, m_r = (float(v) for v in state(p2))
    g = system.throttle.flow_derivatives(p2, p1, y)[0] if p2 > p1 else math.inf
    torque = 0.0 if system.rotor is None else system.compressor_torque(m_c, speed)
    return OperatingPoint(speed=speed, throttle_opening=y, m_dot=m_c, p_c=p_c, p_2=p2, p_1=p1,
                          compressor_slope=float(compressor.slope(m_c, speed)),
                          throttle_slope=float(g), bleed_opening=y_b, ccv_opening=y_c,
                          m_bleed=m_c - m_t - m_r, drive_torque=torque, recycle_opening=y_r,
                          m_recycle=m_r)


def _ccv_drop(system, m_dot, opening):
    if system.close_coupled_valve is None:
        return 0.0 * m_dot
    return system.close_coupled_valve.pressure_drop(m_dot, opening)


def _bleed_flow(system, p_c, opening):
    if system.bleed_valve is None:
        return 0.0 * p_c
    return system.bleed_valve.mass_flow(p_c, system.p_ambient, opening)


def _recycling(system, p2, m_t, bleed_opening, recycle_opening):
    """(p_c, ṁ_c, ṁ_r) at plenum pressures ``p2`` with throttle flows ``m_t`` and the
    recycle valve: the suction chain carries ṁ_t + ṁ_b to p_s, the recycle valve returns
    ṁ_r(p_2, p_s), the discharge chain carries ṁ_t + ṁ_r to p_c, where the bleed takes
    ṁ_b(p_c) (iterated on ṁ_b; without a bleed valve one pass is exact)."""
    m_b = 0.0 * m_t
    for _ in range(100):
        p_s = system.p_ambient - system.suction_drop(m_t + m_b)
        m_r = system.recycle_valve.mass_flow(p2, p_s, recycle_opening)
        p_c = p2 + system.line_drop(m_t + m_r)
        m_next = _bleed_flow(system, p_c, bleed_opening)
        if np.all(np.abs(m_next - m_b) <= 1e-13 * (np.abs(m_t) + np.abs(m_r) + 1e-9)):
            return p_c, m_t + m_next + m_r, m_r
        m_b = m_next
    raise ConvergenceError("the equilibrium's bleed and recycle flows did not converge")
