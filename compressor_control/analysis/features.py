"""Surge analysis of time responses: PSD, surge frequency, flow reversals, limit cycles.

Computation only; every result object has a ``.plot()`` that draws it (see
:mod:`compressor_control.plotting`). Inputs are ``control.TimeResponseData``
from :meth:`CompressionSystem.simulate` or ``control.input_output_response``
with outputs named ``m_c`` and ``p_c``.
"""

from dataclasses import dataclass

import numpy as np
from scipy import integrate, signal

from .. import _checks, _figures
from .._blas import one_blas_thread
from ..errors import ConvergenceError, ParameterError
from ..signals import UNITS

__all__ = [
    "FlowReversals",
    "LimitCycle",
    "PowerSpectrum",
    "SurgeFeatures",
    "flow_reversals",
    "limit_cycle",
    "power_spectrum",
    "surge_features",
    "surge_frequency",
    "surge_periods",
]


def _output(response, name):
    labels = list(response.output_labels)
    if name not in labels:
        raise ParameterError("output", f"{name!r} is not an output of the response ({labels})")
    outputs = np.asarray(response.outputs)
    outputs = outputs[None, :] if outputs.ndim == 1 else outputs  # a SISO response
    t = _checks.numbers_array("response.time", response.time)
    y = _checks.numbers_array(f"response output {name!r}", outputs[labels.index(name)])
    for label, values in (("time", t), (name, y)):  # a NaN would give NaN features
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise ParameterError("response", f"{label} holds a NaN or infinite sample "
                                 f"(sample {bad[0]}, t = {t[bad[0]]:g} s)")
    return t, y


def _window(t, y, t_start):
    if t_start is None:
        return t, y
    keep = t >= _checks.real("t_start", t_start)
    if keep.sum() < 8:
        raise ParameterError("t_start", f"leaves fewer than 8 samples (t ends at {t[-1]:g} s)")
    return t[keep], y[keep]


@dataclass(frozen=True, eq=False)
class PowerSpectrum:
    """Welch power spectral density of one output.

    Parameters
    ----------
    frequency : numpy.ndarray
        Hz.
    density : numpy.ndarray
        PSD in (unit of the output)²/Hz.
    output : str
        The output's name.
    """

    frequency: np.ndarray
    density: np.ndarray

    def __post_init__(self):
        _checks.freeze(self, "frequency", "density")
    output: str

    def peak_frequency(self, f_min: float = 0.0) -> float:
        """Frequency of the largest PSD value above ``f_min`` Hz.

        Parameters
        ----------
        f_min : float, default 0.0
            Lowest frequency considered, in Hz.
        """
        keep = self.frequency > f_min
        return float(self.frequency[keep][np.argmax(self.density[keep])])

    def band_power(self, f_low: float, f_high: float) -> float:
        """Power in [f_low, f_high] Hz: the PSD integrated by the trapezoidal rule.

        Parameters
        ----------
        f_low, f_high : float
            The band's edges in Hz.
        """
        keep = (self.frequency >= f_low) & (self.frequency <= f_high)
        if keep.sum() < 2:
            raise ParameterError("f_low", f"the band {f_low:g}-{f_high:g} Hz holds fewer than "
                                 "two frequencies")
        return float(integrate.trapezoid(self.density[keep], self.frequency[keep]))

    def plot(self, ax=None, *, f_max: float = 20.0, **kwargs):
        """Draw the PSD in dB up to ``f_max`` Hz; returns the axes.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; a new figure otherwise.
        f_max : float, default 20.0
            Highest frequency drawn, in Hz.
        **kwargs
            Passed to ``Axes.plot``.
        """
        ax = _figures.axes(ax, figsize=(7.0, 3.5))
        keep = (self.frequency > 0) & (self.frequency <= f_max)
        ax.plot(self.frequency[keep], 10 * np.log10(self.density[keep]), **kwargs)
        ax.set_xlabel("frequency (Hz)")
        unit = UNITS.get(self.output, "unit")
        ax.set_ylabel(f"PSD of {self.output} (dB re 1 {unit}²/Hz)")
        ax.set_xlim(0, f_max)
        return ax


def power_spectrum(response, output: str = "p_c", *, t_start=None,
                   segment: float = 16.0) -> PowerSpectrum:
    """Welch PSD of ``output`` at the response's sampling rate.

    Parameters
    ----------
    response : control.TimeResponseData
        Uniformly sampled response.
    output : str, default "p_c"
        Output name.
    t_start : float, optional
        Discard samples before this time (s), e.g. the drive into surge.
    segment : float, default 16.0
        Welch segment length in s (Hann window, 50 % overlap); frequency
        resolution 1/segment Hz.
    """
    t, y = _window(*_output(response, output), t_start)
    fs = 1.0 / _checks.uniform_step("response", t)
    nperseg = min(len(y), round(_checks.positive("segment", segment) * fs))
    f, pxx = signal.welch(y - y.mean(), fs=fs, nperseg=nperseg)
    return PowerSpectrum(f, pxx, output)


@dataclass(frozen=True, eq=False)
class FlowReversals:
    """Instants where the compressor flow changes sign, and the line's transients after them.

    Parameters
    ----------
    to_reverse, to_forward : numpy.ndarray
        Times (s) of the downward (ṁ_c to < 0) and upward zero crossings.
    transient_period : numpy.ndarray
        Per downward reversal, the period (s) of the pressure transients that
        follow it (median spacing of the maxima of high-pass filtered p_c in
        the window after the reversal); NaN where fewer than two maxima exist.
        A quick estimate: the high-pass and the maxima pick up surge harmonics
        when the transient lasts one or two cycles;
        :func:`~compressor_control.analysis.reversal_transients` fits the
        transient's frequency and damping ratio, by direction.
    """

    to_reverse: np.ndarray
    to_forward: np.ndarray
    transient_period: np.ndarray

    def __post_init__(self):
        _checks.freeze(self, "to_reverse", "to_forward", "transient_period")

    @property
    def mean_transient_period(self) -> float:
        """Mean transient period in s over the reversals where one was found."""
        finite = self.transient_period[np.isfinite(self.transient_period)]
        if finite.size == 0:
            raise ConvergenceError("no pipeline transients were found after the reversals")
        return float(finite.mean())


def _crossings(t, y, upward):
    s = np.signbit(y)
    idx = np.flatnonzero(s[:-1] & ~s[1:]) if upward else np.flatnonzero(~s[:-1] & s[1:])
    # Linear interpolation between the bracketing samples.
    return t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])


def flow_reversals(response, *, t_start=None, window: float = 0.8,
                   high_pass: float = 1.5) -> FlowReversals:
    """Flow-reversal instants of ``m_c`` and the period of the p_c transients after each.

    Parameters
    ----------
    response : control.TimeResponseData
        With outputs ``m_c`` and ``p_c``, uniformly sampled.
    t_start : float, optional
        Ignore the response before this time (s).
    window : float, default 0.8
        Length in s after each downward reversal searched for transients.
    high_pass : float, default 1.5
        Cut-off (Hz) of the zero-phase Butterworth high-pass that removes the
        slow surge oscillation from p_c before the maxima are located.
    """
    t, m = _window(*_output(response, "m_c"), t_start)
    _, p = _window(*_output(response, "p_c"), t_start)
    fs = 1.0 / _checks.uniform_step("response", t)  # the high-pass needs one rate
    down, up = _crossings(t, m, upward=False), _crossings(t, m, upward=True)
    sos = signal.butter(4, _checks.positive("high_pass", high_pass), "highpass", fs=fs,
                        output="sos")
    fast = signal.sosfiltfilt(sos, p - p.mean())
    periods = []
    for t0 in down:
        sel = (t > t0) & (t < t0 + _checks.positive("window", window))
        y, ts = fast[sel], t[sel]
        peaks, _ = signal.find_peaks(y, prominence=0.05 * np.ptp(y) + 1e-12)
        peaks = peaks[(peaks > 0) & (peaks < y.size - 1)]
        # Parabolic vertex through each maximum and its neighbours: sub-sample timing.
        a, b, c = y[peaks - 1], y[peaks], y[peaks + 1]
        curvature = a - 2 * b + c
        shift = np.divide(0.5 * (a - c), curvature, out=np.zeros_like(b), where=curvature != 0)
        times = ts[peaks] + shift * (ts[1] - ts[0])
        periods.append(float(np.median(np.diff(times))) if times.size >= 2 else np.nan)
    return FlowReversals(down, up, np.array(periods))


def surge_periods(response, *, t_start=None) -> np.ndarray:
    """Surge cycle periods in s: spacings of successive downward zero crossings of ``m_c``.

    Parameters
    ----------
    response : control.TimeResponseData
        With the output ``m_c``.
    t_start : float, optional
        Discard samples before this time (s), e.g. the drive into surge.

    Raises
    ------
    ConvergenceError
        If fewer than two reversals occur (no surge in the window).
    """
    t, m = _window(*_output(response, "m_c"), t_start)
    down = _crossings(t, m, upward=False)
    if down.size < 2:
        raise ConvergenceError("fewer than two flow reversals: the response is not in surge")
    return np.diff(down)


def surge_frequency(response, *, t_start=None) -> float:
    """Surge frequency in Hz: the inverse of the mean cycle period of :func:`surge_periods`.

    Parameters
    ----------
    response : control.TimeResponseData
        With the output ``m_c``.
    t_start : float, optional
        Discard samples before this time (s).
    """
    return float(1.0 / np.mean(surge_periods(response, t_start=t_start)))


@dataclass(frozen=True, eq=False)
class SurgeFeatures:
    """What a record of surge shows, for comparing a model with a measurement.

    Parameters
    ----------
    frequency : float
        Surge frequency in Hz (:func:`surge_frequency`).
    mean, peak_to_peak : float
        Of the output over the whole surge cycles in the window, in its unit.
    harmonics : numpy.ndarray
        Amplitudes of the output's first harmonics of the surge frequency (1, 2, ...), in its
        unit: a least-squares fit of their sines and cosines over the whole cycles.
    output : str
        The output's name.
    """

    frequency: float
    mean: float
    peak_to_peak: float
    harmonics: np.ndarray
    output: str

    def __post_init__(self):
        _checks.freeze(self, "harmonics")


@one_blas_thread()
def surge_features(response, output: str = "p_c", *, t_start=None,
                   harmonics: int = 5) -> SurgeFeatures:
    """Surge frequency, and the mean, peak-to-peak and harmonic amplitudes of ``output``.

    The window is cut to whole surge cycles (between the first and the last downward flow
    reversal after ``t_start``), so the mean and the harmonics carry no leakage of a partial
    cycle.

    Parameters
    ----------
    response : control.TimeResponseData
        With outputs ``m_c`` and ``output``.
    output : str, default "p_c"
        The signal described.
    t_start : float, optional
        Ignore the response before this time (s), e.g. the drive into surge.
    harmonics : int, default 5
        How many harmonics of the surge frequency.

    Returns
    -------
    SurgeFeatures

    Raises
    ------
    ConvergenceError
        If fewer than two flow reversals occur (no surge in the window).
    """
    harmonics = _checks.integer("harmonics", harmonics, 1)
    t, m = _window(*_output(response, "m_c"), t_start)
    _, y = _window(*_output(response, output), t_start)
    down = _crossings(t, m, upward=False)
    if down.size < 2:
        raise ConvergenceError("fewer than two flow reversals: the response is not in surge")
    frequency = float(1.0 / np.mean(np.diff(down)))
    cycles = (t >= down[0]) & (t < down[-1])
    tc, yc = t[cycles], y[cycles]
    phase = 2 * np.pi * frequency * (tc - down[0])
    basis = [np.ones_like(tc)]
    for k in range(1, harmonics + 1):
        basis += [np.cos(k * phase), np.sin(k * phase)]
    coefficients = np.linalg.lstsq(np.column_stack(basis), yc, rcond=None)[0]
    amplitudes = np.hypot(coefficients[1::2], coefficients[2::2])
    return SurgeFeatures(frequency, float(coefficients[0]), float(np.ptp(yc)), amplitudes,
                         output)


@dataclass(frozen=True, eq=False)
class LimitCycle:
    """One or more surge cycles in the (ṁ_c, Δp_c) plane.

    Parameters
    ----------
    m_dot : numpy.ndarray
        Compressor mass flow in kg/s.
    pressure_rise : numpy.ndarray
        p_c - p_1 in Pa.
    period : float
        Mean period of the cycles in s.
    label : str
        Legend label.
    """

    m_dot: np.ndarray
    pressure_rise: np.ndarray
    period: float
    label: str = ""

    def __post_init__(self):
        _checks.freeze(self, "m_dot", "pressure_rise")

    def plot(self, ax=None, **kwargs):
        """Draw the cycle in the (ṁ, Δp_c) plane; returns the axes.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; a new figure otherwise.
        **kwargs
            Passed to ``Axes.plot`` (``label`` defaults to the cycle's).
        """
        ax = _figures.axes(ax, figsize=(6.0, 4.5))
        kwargs.setdefault("label", self.label or None)
        ax.plot(self.m_dot, self.pressure_rise / 1e3, **kwargs)
        ax.axvline(0.0, color="0.6", lw=0.8, zorder=0)
        ax.set_xlabel("mass flow ṁ_c (kg/s)")
        ax.set_ylabel("pressure rise p_c - p_1 (kPa)")
        return ax


def limit_cycle(response, p_ambient=None, *, cycles: int = 1, label: str = "") -> LimitCycle:
    """The last ``cycles`` complete surge cycles (between downward reversals) of ``response``.

    Parameters
    ----------
    response : control.TimeResponseData
        With outputs ``m_c`` and ``p_c``.
    p_ambient : float or CompressionSystem, optional
        The suction pressure p_1 in Pa (the pressure rise is p_c - p_1), or the system
        simulated; default: the ``p_ambient`` that :func:`~compressor_control.simulate`
        records in ``response.params``.
    cycles : int, default 1
        How many cycles.
    label : str, optional
        Legend label for :meth:`LimitCycle.plot`.
    """
    cycles = _checks.integer("cycles", cycles, 1)
    p_ambient = _ambient(response, p_ambient)
    t, m = _output(response, "m_c")
    _, p = _output(response, "p_c")
    down = _crossings(t, m, upward=False)
    if down.size < cycles + 1:
        raise ConvergenceError(f"cycles: only {max(down.size - 1, 0)} complete surge cycles")
    # From the last sample before the first reversal to the first after the last one, then
    # back to the start: a closed curve.
    first = max(int(np.searchsorted(t, down[-cycles - 1])) - 1, 0)
    last = min(int(np.searchsorted(t, down[-1])) + 1, t.size)
    idx = np.append(np.arange(first, last), first)
    return LimitCycle(m[idx], p[idx] - p_ambient,
                      float(np.mean(np.diff(down[-cycles - 1:]))), label)


def _ambient(response, p_ambient):
    """p_1 in Pa: given, of the system given, or recorded by simulate."""
    if p_ambient is None:
        p_ambient = (getattr(response, "params", None) or {}).get("p_ambient")
        if p_ambient is None:
            raise ParameterError("p_ambient", "the response does not record it (it is not "
                                 "from simulate): give p_1 in Pa or the system")
    elif hasattr(p_ambient, "p_ambient"):
        p_ambient = p_ambient.p_ambient
    return _checks.positive("p_ambient", p_ambient)
