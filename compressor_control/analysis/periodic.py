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
from .._blas import one_blas_thread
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


def _harmonic_sums(theta, n, top):
    """(Σ_k cos(m θ k), Σ_k sin(m θ k)) over k = 0..n-1 for m = 0..top: the geometric series
    in Dirichlet's form e^{i m θ (n-1)/2} sin(m θ n/2)/sin(m θ/2) (its limit ±n where
    sin(m θ/2) vanishes)."""
    half = 0.5 * theta * np.arange(top + 1)
    denominator = np.sin(half)
    small = np.abs(denominator) < 1e-12
    ratio = np.where(small, n * np.cos(half * (n - 1)), np.sin(n * half)
                     / np.where(small, 1.0, denominator))
    return ratio * np.cos(half * (n - 1)), ratio * np.sin(half * (n - 1))


def _fit(y, theta, count):
    """Least-squares mean and harmonics of uniformly sampled ``y`` whose fundamental turns
    ``theta`` radians per sample: (coefficients of [1, cos θk, sin θk, ..., sin Kθk],
    residual sum).

    By the normal equations: over whole windows of many periods the basis is nearly
    orthogonal. Its Gram matrix is written out from sums of cos and sin of mθk (m <= 2K,
    closed form for uniform samples) and the harmonics come by the angle-addition
    recurrence, so a call costs a few vector operations and two matrix-vector products (no
    matrix-matrix product, no complex exponentials)."""
    n = y.size
    phase = theta * np.arange(n)
    basis = np.empty((n, 2 * count + 1), order="F")
    basis[:, 0] = 1.0
    c1, s1 = np.cos(phase), np.sin(phase)
    basis[:, 1], basis[:, 2] = c1, s1
    scratch = np.empty(n)
    for k in range(2, count + 1):  # cos kθ = cos (k-1)θ cos θ - sin (k-1)θ sin θ, and sin
        c, s = basis[:, 2 * k - 3], basis[:, 2 * k - 2]
        ck, sk = basis[:, 2 * k - 1], basis[:, 2 * k]
        np.multiply(c, c1, out=ck)
        ck -= np.multiply(s, s1, out=scratch)
        np.multiply(s, c1, out=sk)
        sk += np.multiply(c, s1, out=scratch)
    C, S = _harmonic_sums(theta, n, 2 * count)
    k = np.arange(1, count + 1)
    plus, minus = k[:, None] + k[None, :], np.abs(k[:, None] - k[None, :])
    sign = np.sign(k[:, None] - k[None, :])
    gram = np.empty((2 * count + 1, 2 * count + 1))
    gram[0, 0] = n
    gram[0, 1::2] = gram[1::2, 0] = C[k]
    gram[0, 2::2] = gram[2::2, 0] = S[k]
    gram[1::2, 1::2] = 0.5 * (C[minus] + C[plus])
    gram[2::2, 2::2] = 0.5 * (C[minus] - C[plus])
    gram[1::2, 2::2] = 0.5 * (S[plus] - sign * S[minus])   # cos kθ · sin lθ
    gram[2::2, 1::2] = gram[1::2, 2::2].T
    coefficients = np.linalg.solve(gram, basis.T @ y)
    return coefficients, float(np.sum((y - basis @ coefficients) ** 2))


@one_blas_thread()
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
    step = _checks.uniform_step("response", t)
    span = step * (t.size - 1)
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
        found = minimize_scalar(lambda f: _fit(y, 2.0 * np.pi * f * step, count)[1],
                                bounds=(guess - 1.5 / span, guess + 1.5 / span),
                                method="bounded", options={"xatol": 1e-10 * guess})
        if best is None or found.fun < 0.999 * best.fun:
            best = found
    coefficients, rest = _fit(y, 2.0 * np.pi * best.x * step, count)
    c = coefficients[1::2] - 1j * coefficients[2::2]
    turned = c * np.exp(-1j * np.arange(1, count + 1) * np.angle(c[0]))
    return PeriodicFeatures(float(best.x), float(coefficients[0]), turned,
                            float(np.sqrt(rest / y.size)), output)
