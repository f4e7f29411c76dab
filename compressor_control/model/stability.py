"""Stability of compression systems: the surge line from the linearisation's poles.

The natural surge line is where the equilibrium on a speed line loses
stability as the throttle closes. For the Greitzer model (2 states) this is
the Hopf point where the trace of the Jacobian vanishes,
a = (L_c/A_c)(c_2²/V_2) g (a = ∂Δp_c/∂ṁ, g = ∂ṁ_t/∂p_2), just right of the
characteristic's peak. With a discharge line the boundary moves: the line adds
its resistance and its acoustics to what the compressor sees.
"""

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .. import _checks, _figures
from ..components.delay import checked_order
from ..errors import ConvergenceError, ParameterError

__all__ = ["SurgeLine", "spectral_abscissa", "surge_line"]


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity
class SurgeLine:
    """Stability boundary over speed.

    Parameters
    ----------
    speed : numpy.ndarray
        Rotor speeds in rev/min.
    throttle_opening : numpy.ndarray
        Throttle opening at the boundary.
    m_dot : numpy.ndarray
        Mass flow at the boundary in kg/s.
    pressure_rise : numpy.ndarray
        Compressor pressure rise Δp_c = p_c - p_1 at the boundary in Pa.
    frequency : numpy.ndarray
        Imaginary part of the pole pair that crosses, in rad/s (the frequency
        of the emerging oscillation; 0 where a real pole crosses).
    label : str
        Legend label ("Greitzer" or "Greitzer + line").
    """

    speed: np.ndarray
    throttle_opening: np.ndarray
    m_dot: np.ndarray
    pressure_rise: np.ndarray
    frequency: np.ndarray
    label: str

    def __post_init__(self):
        names = ("speed", "throttle_opening", "m_dot", "pressure_rise", "frequency")
        arrays = [_checks.frozen_array(name, getattr(self, name), ndim=1) for name in names]
        if len({a.size for a in arrays}) != 1:
            raise ParameterError("speed", "the surge line's arrays must have one length")
        for name, array in zip(names, arrays, strict=True):
            object.__setattr__(self, name, array)

    def plot(self, ax=None, **kwargs):
        """Draw the boundary in the (ṁ, Δp_c) plane; returns the axes.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; a new figure otherwise.
        **kwargs
            Passed to ``Axes.plot``.
        """
        ax = _figures.axes(ax)
        style = {"marker": "s", "lw": 2.0, "label": f"surge line, {self.label}", **kwargs}
        ax.plot(self.m_dot, self.pressure_rise / 1e3, **style)
        return ax


def spectral_abscissa(system, speed, throttle_opening, pade_order=8) -> float:
    """Largest real part of the linearisation's poles at the given operating condition, 1/s.

    Parameters
    ----------
    system : CompressionSystem
        The model.
    speed : float
        Rotor speed in rev/min.
    throttle_opening : float
        Throttle opening in [0, 1].
    pade_order : int, default 8
        Padé order of the line's delays.
    """
    op = system.equilibrium(speed, throttle_opening)
    return float(system.poles(op, pade_order=pade_order)[0].real)


def _scanned_abscissa(system, speed, throttle_opening, pade_order, recycle_opening=0.0):
    """:func:`spectral_abscissa` for the scan: its sign only, so without equilibrium()'s
    warning where the map is continued (the surge point itself is checked)."""
    op = system._equilibrium(speed, throttle_opening, 0.0, 1.0, recycle_opening)
    return float(system.poles(op, pade_order=pade_order)[0].real)


def surge_line(system, speeds, *, pade_order: int = 8, openings=None,
               recycle_opening: float = 0.0) -> SurgeLine:
    """Find, for each speed, the throttle opening where the equilibrium loses stability.

    The spectral abscissa α(y) of the linearisation is evaluated on a grid of
    openings from fully open downwards; the first sign change brackets the
    boundary, which is then solved for α(y) = 0 with Brent's method
    (``|Δy|`` < 1e-10).

    Parameters
    ----------
    system : CompressionSystem
        The model; with a line, its Padé model of ``pade_order`` is used (its
        error is below 1e-9 up to 4/τ, far above surge frequencies).
    speeds : array_like
        Rotor speeds in rev/min.
    pade_order : int, default 8
        Padé order of the line's delays.
    openings : array_like, optional
        Decreasing grid of openings for the bracketing scan; default 60 points
        from 1 to 0.02.
    recycle_opening : float, default 0.0
        With a recycle valve: its opening, held while the throttle is scanned (the
        compressor then passes the recycle flow too, so the boundary moves to smaller
        throttle openings; ``m_dot`` is the compressor's flow).

    Raises
    ------
    ConvergenceError
        If the equilibrium is unstable already at the largest opening, or
        stays stable down to the smallest.
    """
    speeds = np.atleast_1d(_checks.numbers_array("speeds", speeds))
    if speeds.ndim != 1 or speeds.size == 0:
        raise ParameterError("speeds", "must be a non-empty 1-D array of speeds in rev/min")
    checked_order(pade_order)
    recycle_opening = _checks.fraction("recycle_opening", recycle_opening)
    system.check_valve_commands(recycle_opening=recycle_opening)
    grid = (np.linspace(1.0, 0.02, 60) if openings is None
            else _checks.numbers_array("openings", openings))
    if grid.ndim != 1 or grid.size < 2 or np.any(np.diff(grid) >= 0):
        raise ParameterError("openings", "must be a strictly decreasing 1-D grid")
    rows = []
    for speed in speeds:
        def alpha(y, speed=speed):
            return _scanned_abscissa(system, speed, y, pade_order, recycle_opening)

        values = []
        for y in grid:
            values.append(alpha(y))
            if values[-1] > 0:
                break
        if values[0] > 0:
            raise ConvergenceError(f"speed {speed:g}: unstable already at opening {grid[0]:g}")
        if values[-1] <= 0:
            raise ConvergenceError(f"speed {speed:g}: stable down to opening {grid[-1]:g}; "
                                   "no surge line found on the grid")
        k = len(values) - 1
        y_star = brentq(alpha, grid[k], grid[k - 1], xtol=1e-10)
        op = system.equilibrium(speed, y_star, recycle_opening=recycle_opening)
        crossing = system.poles(op, pade_order=pade_order)[0]
        rows.append((speed, y_star, op.m_dot, op.pressure_rise, abs(crossing.imag)))
    speed, opening, m_dot, rise, frequency = np.array(rows).T
    label = "Greitzer" if system.pipeline is None else "Greitzer + line"
    return SurgeLine(speed=speed, throttle_opening=opening, m_dot=m_dot, pressure_rise=rise,
                     frequency=frequency, label=label)
