"""Figures drawn from the package's models and result objects (matplotlib).

Each function draws on the given axes (or a new figure) and returns the axes;
nothing here computes what the models do not already provide.
"""

import re
from collections.abc import Mapping

import matplotlib.pyplot as plt
import numpy as np

from .. import _checks
from ..components.line import TransmissionLine
from ..errors import ParameterError
from ..signals import unit
from .features import LimitCycle, limit_cycle, power_spectrum

__all__ = [
    "compressor_map_plot",
    "input_impedance_plot",
    "label_bode_axes",
    "limit_cycle_plot",
    "piping_pressures_plot",
    "power_spectrum_plot",
    "surge_figure",
    "surge_line_plot",
    "throttle_lines_plot",
]


def input_impedance_plot(lines: Mapping[str, TransmissionLine], omega=None, *,
                         exact: TransmissionLine | None = None, ax=None):
    """Plot ``|p_i/q_i|/Z0`` of transmission lines with the far end at constant pressure.

    Parameters
    ----------
    lines : mapping of str to TransmissionLine
        Krus models (exact delays) to draw, by legend label.
    omega : array_like, optional
        Angular frequencies in rad/s; default 0 to 8/τ of the first line.
    exact : TransmissionLine, optional
        Also draw Eq. 8 (uniform friction) for this line, dashed.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure otherwise.

    Returns
    -------
    matplotlib.axes.Axes
    """
    if not lines:
        raise ValueError("lines: give at least one TransmissionLine")
    first = next(iter(lines.values()))
    if omega is None:
        omega = np.linspace(0.0, 8.0 / first.tau, 2000)
    omega = np.asarray(omega, dtype=float)
    if ax is None:
        _, ax = plt.subplots(figsize=(9.0, 4.0), layout="constrained")
    hz = omega / (2 * np.pi)
    for label, line in lines.items():
        ax.semilogy(hz, np.abs(line.input_impedance(omega)) / line.Z0, label=label)
    if exact is not None:
        ax.semilogy(hz, np.abs(exact.input_impedance(omega, "exact")) / exact.Z0, "k--",
                    label="Eq. 8 (exact, uniform friction)")
    for k in range(1, 6, 2):
        ax.axvline(k / (4 * first.tau), color="0.8", lw=0.8, zorder=0)
    ax.set_xlabel("frequency (Hz); grey: lossless quarter-wave (2k+1)/(4τ)")
    ax.set_ylabel(r"$|p_i/q_i| / Z_0$ with $p_j$ constant")
    ax.set_xlim(hz[0], hz[-1])
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    return ax


def compressor_map_plot(cmap, *, speeds=None, m_range=None, ax=None, show_points=True):
    """Plot the speed lines Δp_c(ṁ) of a :class:`~compressor_control.CompressorMap`.

    Parameters
    ----------
    cmap : CompressorMap
        The map.
    speeds : sequence of float, optional
        Speeds in rev/min; default the map's own speed lines.
    m_range : (float, float), optional
        Mass-flow range in kg/s; default from -0.3 to 1.1 times the largest
        measured flow.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on.
    show_points : bool, default True
        Mark the points each line was fitted to.

    Returns
    -------
    matplotlib.axes.Axes
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(8.0, 5.0), layout="constrained")
    speeds = cmap.speeds if speeds is None else _checks.numbers_array("speeds", speeds)
    finite = [line.max_flow for line in cmap.lines if np.isfinite(line.max_flow)]
    top = max(finite) if finite else 2.0 * max(line.peak_flow for line in cmap.lines)
    lo, hi = (-0.3 * top, 1.1 * top) if m_range is None else m_range
    m = np.linspace(lo, hi, 600)
    for speed in speeds:
        (curve,) = ax.plot(m, cmap.pressure_rise(m, speed) / 1e3, lw=1.2,
                           label=f"{speed:,.0f} rev/min")
        line = next((line for line in cmap.lines if line.speed == speed), None)
        if show_points and line is not None and line.points.size:
            ax.plot(line.points[:, 0], line.points[:, 1] / 1e3, "o", ms=3.5,
                    color=curve.get_color())
    ax.axvline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("mass flow ṁ (kg/s)")
    ax.set_ylabel("pressure rise Δp_c (kPa)")
    ax.set_xlim(lo, hi)
    return ax


def throttle_lines_plot(system, openings, *, m_max=None, ax=None):
    """Plot the load lines the compressor sees: Δp needed to pass ṁ at each opening.

    Δp = p_2(ṁ) - p_1 + Σ R ṁ/ρ, with p_2 from the throttle law and the steady drops of the
    piping's lines (discharge and suction). Returns the axes.

    Parameters
    ----------
    system : CompressionSystem
        Its throttle (and line) give the load lines.
    openings : sequence of float
        Throttle openings in [0, 1].
    m_max : float, optional
        Largest mass flow drawn in kg/s (default: the axes' limit, or 10).
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure otherwise.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(8.0, 5.0), layout="constrained")
    had_data = ax.has_data()
    xlim, ylim = ax.get_xlim(), ax.get_ylim()
    if m_max is None:
        m_max = xlim[1] if had_data else 10.0
    p1 = system.p_ambient
    for y in openings:
        # Drawn through the pressures (the flow law is vectorised; its inverse is one root
        # solve per point): p_2 up to what passes m_max, and the flow each passes.
        p2 = np.linspace(p1, system.throttle.upstream_pressure(m_max, p1, y), 200)
        m = np.asarray(system.throttle.mass_flow(p2, p1, y))
        dp = (p2 - p1 + np.asarray(system.line_drop(m)) + np.asarray(system.suction_drop(m))
              ) / 1e3
        ax.plot(m, dp, color="0.45", lw=0.8, ls=":")
        top = ylim[1] if had_data else dp[-1]
        k = max(int(np.searchsorted(dp, 0.92 * top)) - 1, 0)
        ax.annotate(f"y = {y:g}", (m[k], dp[k]), fontsize="x-small", color="0.35",
                    xytext=(2, 0), textcoords="offset points")
    if had_data:  # load lines should not rescale the map they are drawn on
        ax.set_xlim(xlim)
        ax.set_ylim(ylim)
    return ax


def surge_line_plot(surge_line, *, ax=None, **kwargs):
    """Plot a :class:`~compressor_control.SurgeLine` in the (ṁ, Δp_c) plane (its ``.plot``).

    Parameters
    ----------
    surge_line : SurgeLine
        From :meth:`CompressionSystem.surge_line`.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure otherwise.
    **kwargs
        Passed to ``Axes.plot``.
    """
    return surge_line.plot(ax=ax, **kwargs)


def power_spectrum_plot(spectrum, *, ax=None, f_max: float = 20.0, **kwargs):
    """Plot a :class:`~compressor_control.analysis.PowerSpectrum` in dB up to ``f_max`` Hz.

    Parameters
    ----------
    spectrum : PowerSpectrum
        From :func:`~compressor_control.analysis.power_spectrum`.
    f_max : float, default 20.0
        Highest frequency drawn, in Hz.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure otherwise.
    **kwargs
        Passed to ``Axes.plot``.
    """
    return spectrum.plot(ax=ax, f_max=f_max, **kwargs)


def limit_cycle_plot(data, p_ambient=None, *, cycles: int = 1, ax=None, **kwargs):
    """Plot a surge limit cycle in the (ṁ, Δp_c) plane.

    Parameters
    ----------
    data : LimitCycle or control.TimeResponseData
        A :class:`~compressor_control.analysis.LimitCycle`, or a simulated response whose
        last ``cycles`` cycles :func:`~compressor_control.analysis.limit_cycle` takes (with
        ``p_ambient`` as it takes it).
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure otherwise.
    **kwargs
        Passed to ``Axes.plot`` (``label`` replaces the cycle's own).
    p_ambient : float or CompressionSystem, optional
        For a response: p_1 in Pa, or the system (default: what simulate recorded).
    cycles : int, default 1
        For a response: how many of its last cycles.

    Returns
    -------
    matplotlib.axes.Axes
    """
    if isinstance(data, LimitCycle):
        if p_ambient is not None or cycles != 1:
            raise ParameterError("p_ambient" if p_ambient is not None else "cycles",
                                 "applies to a response; a LimitCycle is already taken")
        cycle = data
    else:
        cycle = limit_cycle(data, p_ambient, cycles=cycles)
    return cycle.plot(ax=ax, **kwargs)


def surge_figure(responses, *, t_window=(20.0, 30.0), t_start=None, output="p_c"):
    """Time series and PSD in the style of the paper's Figs. 14-17.

    Parameters
    ----------
    responses : mapping of str to control.TimeResponseData
        Simulations by legend label.
    t_window : (float, float)
        Time span of the time-series panel in s.
    t_start : float, optional
        Start of the PSD window (default: the start of ``t_window``).
    output : str, default "p_c"
        Output to show.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (ax_t, ax_f) = plt.subplots(2, 1, figsize=(8.0, 6.0), layout="constrained")
    start = t_window[0] if t_start is None else t_start
    for label, response in responses.items():
        labels = list(response.output_labels)
        y = np.asarray(response.outputs)[labels.index(output)]
        sel = (response.time >= t_window[0]) & (response.time <= t_window[1])
        scale = 1e3 if output.startswith("p") else 1.0
        ax_t.plot(response.time[sel], y[sel] / scale, label=label, lw=1.0)
        power_spectrum(response, output, t_start=start).plot(ax=ax_f, label=label, lw=1.0)
    ax_t.set_xlabel("time (s)")
    ax_t.set_ylabel(f"{output} ({'kPa' if output.startswith('p') else 'kg/s'})")
    ax_t.set_title("(a) time series")
    ax_f.set_title("(b) power spectral density")
    ax_f.legend(*ax_t.get_legend_handles_labels(), fontsize="small", loc="upper right")
    return fig


def piping_pressures_plot(response, *, t_window=None, ax=None):
    """Plot the pressure at every node of a piping chain over time: each line's ends
    (``<element>_p_i``, and the last one's ``_p_j``) and the volumes (``<element>_p``), from
    the outputs of :func:`~compressor_control.simulate` for a system with a chain.

    Parameters
    ----------
    response : control.TimeResponseData
        A simulation of a system with a chain.
    t_window : (float, float), optional
        The times shown in s (default all).
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure otherwise.

    Returns
    -------
    matplotlib.axes.Axes
    """
    labels = list(response.output_labels)
    element = r"(line|pipeline\d+|suction\d+)"
    nodes = [name for name in labels if re.fullmatch(element + "_p(_i)?", name)]
    if not nodes:
        raise ValueError("response: it has no piping chain's node pressures (<element>_p_i)")
    last = [name for name in labels if re.fullmatch(element + "_p_j", name)]
    nodes += last[-1:]
    t = np.asarray(response.time)
    shown = np.ones(t.size, dtype=bool) if t_window is None else (
        (t >= t_window[0]) & (t <= t_window[1]))
    if ax is None:
        _, ax = plt.subplots(figsize=(9.0, 4.0), layout="constrained")
    for name in nodes:
        ax.plot(t[shown], np.asarray(response.outputs[labels.index(name)])[shown] / 1e5,
                label=name, lw=1.0)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("p (bar)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    return ax


def label_bode_axes(cplt, output: str, input: str, *, dB: bool = False):
    """Label the axes of a ``ct.bode_plot`` of ``output`` against ``input`` with their units:
    magnitude ``|p_c / throttle_opening| (Pa per unit)``, phase in degrees, ω in rad/s.

    Parameters
    ----------
    cplt : control.ControlPlot
        What ``ct.bode_plot`` returned (one input, one output).
    output, input : str
        Signal names (their units from :data:`compressor_control.signals.UNITS`).
    dB : bool, default False
        The magnitude is in dB (``dB=True`` of ``ct.bode_plot``).

    Returns
    -------
    control.ControlPlot
    """
    per = "unit" if unit(input) == "1" else unit(input)
    magnitude = f"{unit(output)} per {per}"
    if dB:
        magnitude = f"dB re 1 {magnitude}"
    axes = np.asarray(cplt.axes).reshape(-1)
    axes[0].set_ylabel(f"|{output} / {input}| ({magnitude})")
    axes[-1].set_ylabel("phase (deg)")
    axes[-1].set_xlabel("ω (rad/s)")
    return cplt
