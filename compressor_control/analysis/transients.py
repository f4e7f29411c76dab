"""The ring-down of a decaying oscillation: its period and logarithmic decrements.

For a line's transient after a flow step (:meth:`~compressor_control.TransmissionLine.simulate`,
:func:`~compressor_control.moc.simulate_line`) or any response that settles by oscillating.
"""

from dataclasses import dataclass

import numpy as np

from .. import _checks
from ..errors import ConvergenceError
from .features import _crossings, _output, _window

__all__ = ["RingDown", "ring_down"]


@dataclass(frozen=True, eq=False)
class RingDown:
    """The period and damping of a decaying oscillation, cycle by cycle.

    Parameters
    ----------
    crossings : numpy.ndarray
        Times in s at which the deviation from the final value crosses zero upwards; cycle k
        runs from ``crossings[k]`` to ``crossings[k + 1]``.
    amplitudes : numpy.ndarray
        The amplitude of each cycle's fundamental (its Fourier component at the cycle's own
        period), in the output's unit: robust to the square waves of a line with little
        dispersion, where the peaks are the wave fronts.
    """

    crossings: np.ndarray
    amplitudes: np.ndarray

    @property
    def period(self) -> float:
        """The mean period of the cycles, in s."""
        return float(np.mean(np.diff(self.crossings)))

    def decrement(self, cycles: int = 1) -> float:
        """The mean logarithmic decrement ln(A_0/A_n)/n over the first ``cycles`` cycles.

        Parameters
        ----------
        cycles : int, default 1
            n, at most one less than the cycles found.
        """
        n = _checks.integer("cycles", cycles, 1)
        if n >= self.amplitudes.size:
            raise ConvergenceError(f"cycles: only {self.amplitudes.size} cycles were found")
        return float(np.log(self.amplitudes[0] / self.amplitudes[n]) / n)


def ring_down(response, output: str, *, final: float, cycles: int = 6,
              t_start=None) -> RingDown:
    """The first ``cycles`` cycles of ``output`` about its ``final`` value.

    Parameters
    ----------
    response : control.TimeResponseData
        The response.
    output : str
        The output's name.
    final : float
        The value the output settles to (for a line after a flow step, p_j + R q).
    cycles : int, default 6
        How many cycles, counted from the first upward crossing of ``final``.
    t_start : float, optional
        Ignore the response before this time (s).

    Raises
    ------
    ConvergenceError
        If fewer than ``cycles`` cycles are found.
    """
    t, y = _window(*_output(response, output), t_start)
    deviation = y - _checks.real("final", final)
    cycles = _checks.integer("cycles", cycles, 1)
    crossings = _crossings(t, deviation, True)
    if crossings.size < cycles + 1:
        raise ConvergenceError(f"cycles: only {max(crossings.size - 1, 0)} cycles of "
                               f"{output!r} about {final:g} were found")
    crossings = crossings[:cycles + 1]
    amplitudes = np.empty(cycles)
    for k in range(cycles):
        inside = (t > crossings[k]) & (t < crossings[k + 1])
        # The window's ends are the crossings themselves, where the deviation is zero.
        ti = np.concatenate([[crossings[k]], t[inside], [crossings[k + 1]]])
        di = np.concatenate([[0.0], deviation[inside], [0.0]])
        phase = np.exp(-2j * np.pi * (ti - crossings[k]) / (crossings[k + 1] - crossings[k]))
        amplitudes[k] = 2.0 * abs(np.trapezoid(di * phase, ti)) / (ti[-1] - ti[0])
    return RingDown(crossings, amplitudes)
