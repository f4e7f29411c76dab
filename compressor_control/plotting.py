"""Figures drawn from the package's models and result objects (matplotlib).

Each function draws on the given axes (or a new figure) and returns the axes;
nothing here computes what the models do not already provide.
"""

from collections.abc import Mapping

import matplotlib.pyplot as plt
import numpy as np

from .line import TransmissionLine

__all__ = ["input_impedance_plot"]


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
