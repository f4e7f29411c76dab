"""Decaying oscillations: ring-downs, damped modes, and the line's transients in surge.

:func:`ring_down` measures a line's transient after a flow step
(:meth:`~compressor_control.TransmissionLine.simulate`,
:func:`~compressor_control.moc.simulate_line`) cycle by cycle. :func:`damped_modes` fits a sum
of damped exponentials to a short window (the matrix pencil method); :func:`reversal_transients`
uses it for the pipeline transient after each flow reversal of a surge record.
"""

from dataclasses import dataclass

import numpy as np

from .. import _checks
from .._blas import one_blas_thread
from ..errors import ConvergenceError, ParameterError
from .features import _crossings, _output, _window

__all__ = ["DampedModes", "ReversalTransients", "RingDown", "TransientFits",
           "damped_modes", "reversal_transients", "ring_down"]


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


@dataclass(frozen=True, eq=False)
class DampedModes:
    """A window's samples as a sum of damped exponentials, y(t) ≈ Σ Re(a_k e^{s_k (t - t_0)}).

    Parameters
    ----------
    poles : numpy.ndarray
        s_k in 1/s, complex; a real pole is a trend, a pair an oscillation.
    amplitudes : numpy.ndarray
        a_k (complex, at the window's first sample t_0), in the signal's unit.
    duration : float
        The window's length in s.
    """

    poles: np.ndarray
    amplitudes: np.ndarray
    duration: float

    def __post_init__(self):
        _checks.freeze(self, "poles", "amplitudes")

    @property
    def frequency(self) -> np.ndarray:
        """Damped frequencies Im(s)/2π in Hz."""
        return _frequency(self.poles)

    @property
    def damping_ratio(self) -> np.ndarray:
        """ζ = -Re(s)/abs(s) of each mode."""
        return _damping_ratio(self.poles)

    @property
    def energy(self) -> np.ndarray:
        """The integral of abs(a e^{st})² over the window: how much of it each mode carries."""
        two_sigma = 2 * self.poles.real
        length = self.duration
        growth = np.where(np.abs(two_sigma) * length > 1e-12,
                          np.expm1(two_sigma * length) / np.where(two_sigma == 0, 1, two_sigma),
                          length)
        return np.abs(self.amplitudes) ** 2 * growth


@one_blas_thread()
def damped_modes(time, values, order: int = 8) -> DampedModes:
    """Fit ``order`` damped exponentials to uniformly sampled ``values`` (the matrix pencil).

    Hua & Sarkar's (1990) matrix pencil: the samples' Hankel matrix H (pencil parameter N/3),
    its ``order`` dominant right singular vectors V and the eigenvalues of their shift (the
    least-squares solution of V₀ X = V₁ by its normal equations, well conditioned since V's
    columns are orthonormal) give the poles; a least-squares fit of the exponentials gives the
    amplitudes. Exact for a noise-free sum of
    at most ``order`` exponentials; a trend is fitted by its own real or slow modes, so no
    filter is needed (a high-pass would shift the mode it leaves).

    Parameters
    ----------
    time, values : array_like
        The window's sample times (s, uniform) and values.
    order : int, default 8
        The number of exponentials (count a pair per oscillation and one or two for a trend).

    Raises
    ------
    ParameterError
        For non-uniform times, non-finite values, or fewer than 3 ``order`` samples.
    """
    t = np.asarray(time, dtype=float)
    y = np.asarray(values, dtype=float)
    order = _checks.integer("order", order, 1)
    if t.shape != y.shape or t.ndim != 1:
        raise ParameterError("values", "must be one-dimensional and as long as time")
    if y.size < 3 * order:
        raise ParameterError("order", f"{order} modes need at least {3 * order} samples, "
                             f"the window holds {y.size}")
    if not np.all(np.isfinite(y)):
        raise ParameterError("values", "hold NaN or infinite samples")
    poles = _pencil_poles(t, y, order, _checks.uniform_step("time", t))
    return DampedModes(poles, _amplitudes(t - t[0], y, poles), float(t[-1] - t[0]))


def _pencil_poles(t, y, order, step):
    """The matrix pencil's poles of the samples ``y`` at the uniform times ``t``."""
    y = np.ascontiguousarray(y)
    columns = y.size // 3 + 1  # the Hankel matrix of y, as sliding_window_view, cheaper
    hankel = np.lib.stride_tricks.as_strided(y, (y.size - columns + 1, columns),
                                             (y.strides[0], y.strides[0]), writeable=False)
    basis = np.linalg.svd(hankel, full_matrices=False)[2][:order].T  # (HᵀH's eigenvectors
    # would be faster, but square the conditioning: 2e-6 off on exact synthetic modes)
    before, after = basis[:-1], basis[1:]
    z = np.linalg.eigvals(np.linalg.solve(before.T @ before, before.T @ after))
    # A zero eigenvalue is no mode (nothing of it survives one sample); a pole in the upper
    # half-plane stands for its conjugate pair, and one on the real axis for itself.
    z = z[(np.abs(z) > 0) & (z.imag >= -1e-9 * np.abs(z))]
    poles = np.log(z) / step
    poles = np.where(np.abs(poles.imag) * step < 1e-9, poles.real, poles)
    return poles[np.abs(poles.real) * float(t[-1] - t[0]) < _MAX_DECAY]


def _frequency(poles):
    return poles.imag / (2 * np.pi)


def _damping_ratio(poles):
    return -poles.real / np.abs(poles)


#: Modes that grow or decay by more than e^40 over the window fit single samples (noise),
#: and their columns would overflow.
_MAX_DECAY = 40.0


def _amplitudes(t, y, poles):
    """The amplitudes a_k of the least-squares fit y ≈ Σ Re(a_k e^{s_k t})."""
    pairs = poles.imag != 0
    envelope = np.exp(np.outer(t, poles.real))
    phase = np.outer(t, poles.imag)
    columns = np.hstack([envelope * np.cos(phase), (envelope * np.sin(phase))[:, pairs]])
    c = np.linalg.lstsq(columns, y, rcond=None)[0]
    amplitudes = c[:poles.size].astype(complex)
    amplitudes[pairs] -= 1j * c[poles.size:]  # Re(a e^{iωt}) = Re(a) cos ωt - Im(a) sin ωt
    return amplitudes


@dataclass(frozen=True, eq=False)
class TransientFits:
    """The line's transient after each flow reversal of one direction.

    Parameters
    ----------
    times : numpy.ndarray
        The reversals (s) where a mode was found in the band.
    frequency, damping_ratio : numpy.ndarray
        Its damped frequency (Hz) and damping ratio after each of them: the medians over the
        whole window's mode and the same mode followed into the window's first 70, 80 and
        90 %.
    window_scatter : numpy.ndarray
        Per reversal, the largest distance of those shorter windows' poles from the whole
        window's, over its magnitude (frequency and damping both count): how much the result
        depends on the window.
    missed : numpy.ndarray
        The reversals (s) whose windows held no ringing mode in the band, or whose mode moved
        with the window by more than the stability allows: reported, not dropped silently.
    """

    times: np.ndarray
    frequency: np.ndarray
    damping_ratio: np.ndarray
    window_scatter: np.ndarray
    missed: np.ndarray

    def __post_init__(self):
        _checks.freeze(self, "times", "frequency", "damping_ratio", "window_scatter", "missed")

    def _over_reversals(self, values, statistic):
        """``statistic`` of ``values`` over the reversals found (none: ConvergenceError)."""
        if self.times.size == 0:
            raise ConvergenceError(f"no transient was found after any of the {self.missed.size} "
                                   "reversals")
        return float(statistic(values))

    @property
    def mean_frequency(self) -> float:
        """Mean over the reversals, in Hz."""
        return self._over_reversals(self.frequency, np.mean)

    @property
    def frequency_spread(self) -> float:
        """Standard deviation over the reversals, in Hz."""
        return self._over_reversals(self.frequency, np.std)

    @property
    def mean_damping_ratio(self) -> float:
        """Mean over the reversals."""
        return self._over_reversals(self.damping_ratio, np.mean)

    @property
    def damping_spread(self) -> float:
        """Standard deviation of the damping ratio over the reversals."""
        return self._over_reversals(self.damping_ratio, np.std)


@dataclass(frozen=True, eq=False)
class ReversalTransients:
    """The pipeline transients of a surge record, by direction of the flow reversal.

    See :func:`reversal_transients`.

    The compressor end of the line sits on a different branch of the characteristic after
    each (reverse flow, then the forward branch), so the line need not ring the same way.

    Parameters
    ----------
    into_reverse : TransientFits
        After each reversal into reverse flow (ṁ_c falling through zero).
    recovery : TransientFits
        After each return to forward flow.
    window : float
        The fitted window's length in s.
    band : tuple of float
        The frequencies (Hz) a transient's mode was sought in.
    """

    into_reverse: TransientFits
    recovery: TransientFits
    window: float
    band: tuple


#: The shares of the window fitted after each reversal: a free ring-down's pole does not
#: depend on the window; a shape fitted to a response still forced by the flow's change does.
_WINDOW_SHARES = (0.7, 0.8, 0.9, 1.0)


@dataclass(frozen=True)
class _Search:
    """How a transient is sought in each window (the arguments of reversal_transients)."""

    window: float
    delay: float
    order: int
    band: tuple
    max_damping: float
    stability: float
    step: float  # the response's uniform sample step in s

    def pole(self, t, y, start, stop, near=None):
        """The ringing in-band mode of [start, stop] carrying the most energy, or the one
        nearest the pole ``near``; None if there is none."""
        first, end = np.searchsorted(t, start, "left"), np.searchsorted(t, stop, "right")
        if end - first < 3 * self.order:  # (t is increasing: the samples in [start, stop])
            return None
        window, values = t[first:end], y[first:end] - y[first:end].mean()
        if near is None:  # the energies need the amplitudes
            modes = damped_modes(window, values, self.order)
            poles = modes.poles
        else:  # the nearest pole needs the poles only
            poles = _pencil_poles(window, values, self.order, self.step)
        frequency = _frequency(poles)
        inside = ((frequency >= self.band[0]) & (frequency <= self.band[1])
                  & (np.abs(_damping_ratio(poles)) <= self.max_damping))
        if not inside.any():
            return None
        score = modes.energy[inside] if near is None else -np.abs(poles[inside] - near)
        return poles[np.flatnonzero(inside)[np.argmax(score)]]

    def after(self, t, y, events, ends):
        """TransientFits after each of ``events``, each window cut at the next of ``ends``."""
        found, missed = [], []
        for t0 in events:
            later = ends[ends > t0]  # a window never spans the next reversal
            start = t0 + self.delay
            length = min(self.window, (later[0] if later.size else t[-1]) - start)
            whole = self.pole(t, y, start, start + length)
            if whole is None:
                missed.append(t0)
                continue
            # The whole window's mode, followed into its shorter shares.
            poles = [self.pole(t, y, start, start + share * length, near=whole)
                     for share in _WINDOW_SHARES[:-1]]
            if any(pole is None for pole in poles):
                missed.append(t0)
                continue
            poles = np.array([*poles, whole])
            scatter = float(np.max(np.abs(poles - whole)) / abs(whole))
            if scatter > self.stability:
                missed.append(t0)
            else:
                found.append((t0, np.median(poles.imag) / (2 * np.pi),
                              np.median(-poles.real / np.abs(poles)), scatter))
        times, frequency, zeta, scatter = np.array(found, dtype=float).reshape(-1, 4).T
        return TransientFits(times=times, frequency=frequency, damping_ratio=zeta,
                             window_scatter=scatter, missed=np.array(missed, dtype=float))


@one_blas_thread()
def reversal_transients(response, output: str = "p_c", *, t_start=None, window=None,
                        delay: float = 0.0, order: int = 8, band=None,
                        max_damping: float = 0.5, stability: float = 0.1
                        ) -> ReversalTransients:
    """The frequency and damping ratio of the line's transient after each flow reversal.

    After each zero crossing of ``m_c`` (both directions, kept apart), ``order`` damped
    exponentials are fitted to ``output`` over ``window`` s (:func:`damped_modes`); the
    ringing mode (damping ratio at most ``max_damping``) in ``band`` that carries the most of
    the window is the transient, followed into fits of the window's first 70, 80 and 90 %.
    The surge cycle's own slow motion is fitted by the other modes, so no high-pass shifts
    it. A model without a line (Greitzer's) has no ringing mode: its reversals come back as
    missed.

    Parameters
    ----------
    response : control.TimeResponseData
        Uniformly sampled, with outputs ``m_c`` and ``output``.
    output : str, default "p_c"
        The pressure signal.
    t_start : float, optional
        Ignore the response before this time (s), e.g. the drive into surge.
    window : float, optional
        Fitted length in s after each reversal (cut at the next reversal); default 0.3 of the
        mean surge period: 0.52 s at the paper's 15,723 rev/min, about 2.3 periods of its line.
    delay : float, default 0.0
        Start of the window after the reversal, in s.
    order : int, default 8
        Exponentials fitted (the transient's pair, the last transient's tail, the surge
        cycle's motion).
    band : (float, float), optional
        The transient's frequencies in Hz; default from 3 times the surge frequency (above its
        harmonics that a window of a third of a cycle can resolve) to a quarter of the sampling
        rate.
    max_damping : float, default 0.5
        The largest damping ratio of a transient: a mode damped more than that decays by
        e^-3.6 within its first cycle and is the shape of the window's trend, not a ringing.
    stability : float, default 0.1
        The largest :attr:`TransientFits.window_scatter` of a reversal. A free ring-down's
        pole does not depend on the window; a response still forced by the flow's change (the
        compressor jumping between branches) gives window-dependent poles, and such a
        reversal is reported as missed. Measurement noise scatters the poles too: raise it
        to the scatter the noise alone gives (0.2 for noise of 1 % of p_c's swing).

    Raises
    ------
    ParameterError
        Naming ``response`` for NaN samples or uneven sampling, or the argument out of
        range (``output``, ``window``, ``delay``, ``order``, ``band``, ``max_damping``,
        ``stability``).
    ConvergenceError
        If fewer than two flow reversals occur (no surge in the window).
    """
    t, m = _window(*_output(response, "m_c"), t_start)
    _, y = _window(*_output(response, output), t_start)  # (finite: _output checks)
    step = _checks.uniform_step("response", t)
    down, up = _crossings(t, m, upward=False), _crossings(t, m, upward=True)
    if down.size < 2:
        raise ConvergenceError("fewer than two flow reversals: the response is not in surge")
    period = float(np.mean(np.diff(down)))
    window = 0.3 * period if window is None else _checks.positive("window", window)
    delay = _checks.real("delay", delay)
    order = _checks.integer("order", order, 2)
    fs = 1.0 / step
    if band is None:
        band = (3.0 / period, float(0.25 * fs))
    else:
        band = tuple(_checks.positive("band", f) for f in np.atleast_1d(band))
        if len(band) != 2 or band[0] >= band[1]:
            raise ParameterError("band", f"must be two increasing frequencies in Hz, not {band}")
    search = _Search(window, delay, order, band, _checks.positive("max_damping", max_damping),
                     _checks.positive("stability", stability), step)
    return ReversalTransients(search.after(t, y, down, up), search.after(t, y, up, down),
                              window, band)
