"""A periodic signal's frequency and waveform from one output alone (no flow record needed).

A measured surge record often holds pressures only, so the surge frequency cannot come from
the flow reversals. Here it is the frequency whose first K harmonics (and a mean) explain the
most of the signal in a least-squares fit over the whole window, found from the spectrum's
peak and refined by bounded minimisation; the harmonics' complex amplitudes are then turned
to the fundamental's phase (c_k e^{-ik φ_1}), which makes them independent of where in the
cycle the record starts.
"""

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from .. import _checks
from ..errors import ConvergenceError
from .features import _output, _window

__all__ = ["PeriodicFeatures", "periodic_features"]


@dataclass(frozen=True, eq=False)
class PeriodicFeatures:
    """The frequency, mean and waveform of a periodic output.

    Parameters
    ----------
    frequency : float
        The fundamental frequency in Hz.
    mean : float
        In the output's unit.
    harmonics : numpy.ndarray
        Complex amplitudes of harmonics 1..K, turned to the fundamental's phase: the signal
        is mean + Re Σ_k c_k e^{ik(ωt + φ_1)}; ``abs`` gives the amplitudes.
    residual : float
        The RMS of what the harmonics leave unexplained, in the output's unit (noise and
        the non-periodic part).
    output : str
        The output's name.
    """

    frequency: float
    mean: float
    harmonics: np.ndarray
    residual: float
    output: str

    def __post_init__(self):
        _checks.freeze(self, "harmonics")


def _fit(t, y, frequency, count):
    """Least-squares mean and harmonics at ``frequency``: (coefficients, residual sum).

    By the normal equations: over whole windows of many periods the basis is nearly
    orthogonal (its Gram matrix nearly diagonal), and they cost a tenth of an SVD."""
    phase = 2.0 * np.pi * frequency * (t - t[0])
    waves = np.exp(1j * np.outer(phase, np.arange(1, count + 1)))
    basis = np.empty((t.size, 2 * count + 1))
    basis[:, 0] = 1.0
    basis[:, 1::2] = waves.real
    basis[:, 2::2] = waves.imag
    coefficients = np.linalg.solve(basis.T @ basis, basis.T @ y)
    return coefficients, float(np.sum((y - basis @ coefficients) ** 2))


def periodic_features(response, output: str = "p_c", *, harmonics: int = 16,
                      t_start=None) -> PeriodicFeatures:
    """The fundamental frequency, mean and turned harmonics of ``output``.

    Parameters
    ----------
    response : control.TimeResponseData
        Uniformly sampled.
    output : str, default "p_c"
        The output's name.
    harmonics : int, default 16
        K, the harmonics fitted (16 reach 10 Hz at a 0.6 Hz surge: the line's 3-6 Hz band).
    t_start : float, optional
        Ignore the response before this time (s).

    Raises
    ------
    ConvergenceError
        If the window holds fewer than two periods of its strongest component.
    """
    count = _checks.integer("harmonics", harmonics, 1)
    t, y = _window(*_output(response, output), t_start)
    span = t[-1] - t[0]
    spectrum = np.abs(np.fft.rfft((y - y.mean()) * np.hanning(y.size)))
    frequencies = np.fft.rfftfreq(y.size, span / (y.size - 1))
    peak = frequencies[1 + int(np.argmax(spectrum[1:]))]
    if peak * span < 2.0:
        raise ConvergenceError(f"t_start: the window of {span:.3g} s holds fewer than two "
                               f"periods of {output!r} (strongest at {peak:.3g} Hz)")
    # The fundamental may be weaker than a harmonic: try the subharmonics of the peak whose
    # spectrum holds at least 1 % of the peak's amplitude.
    best = None
    for divisor in (1, 2, 3):
        guess = peak / divisor
        if guess * span < 2.0:
            break
        near = np.abs(frequencies - guess) <= 1.5 / span
        if divisor > 1 and np.max(spectrum[near]) < 0.01 * np.max(spectrum[1:]):
            continue
        found = minimize_scalar(lambda f: _fit(t, y, f, count)[1],
                                bounds=(guess - 1.5 / span, guess + 1.5 / span),
                                method="bounded", options={"xatol": 1e-10 * guess})
        if best is None or found.fun < 0.999 * best.fun:
            best = found
    coefficients, rest = _fit(t, y, best.x, count)
    c = coefficients[1::2] - 1j * coefficients[2::2]
    turned = c * np.exp(-1j * np.arange(1, count + 1) * np.angle(c[0]))
    return PeriodicFeatures(float(best.x), float(coefficients[0]), turned,
                            float(np.sqrt(rest / y.size)), output)
