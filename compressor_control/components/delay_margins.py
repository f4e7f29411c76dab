"""Stability margins of a loop with exact delays (issue #25 item 2): the delay margin and the
gain and phase margins of a SISO loop transfer L (a
:class:`~compressor_control.delays.DelayStateSpace` or a python-control system) closed by
negative unity feedback, each crossing located by root finding on the exact L(iω).

:func:`crossing_gains` are the gains k at which the loop closed as u = k y (1 - k L(s) = 0)
has a root on the imaginary axis: the ends of every interval of stabilising gains.

The delay margin is the smallest added common delay δ that destabilises the closed loop
1 + L(s) e^{-sδ}: roots cross the imaginary axis where abs(L(iω)) = 1, at
δ(ω) = (π + arg L(iω) mod 2π) / ω; the margin is the least of them (the closed loop is checked
stable at δ = 0 by its exact roots).
"""

import math

import numpy as np
from scipy.optimize import brentq

from .. import _checks
from ..errors import ConvergenceError, ParameterError
from .delay_systems import as_delay_system, feedback

__all__ = ["crossing_gains", "delay_margin", "stability_margins"]


def _loop(L):
    L = as_delay_system(L)
    if L.ninputs != 1 or L.noutputs != 1:
        raise ParameterError("L", f"must be a loop with one input and one output, got "
                             f"{L.ninputs} inputs and {L.noutputs} outputs")
    return L


def _grid(L, omega):
    if omega is not None:
        return _checks.frequencies("omega", omega)
    tau = float(L.tau.max()) if L.tau.size else 1.0
    top = max(1e3 / tau, 10.0 * float(np.max(np.abs(np.linalg.eigvals(
        np.asarray(L.P.A))))) if L.nstates else 1.0)
    low = np.logspace(-4, math.log10(top), 4000)
    return np.unique(np.concatenate([low, np.arange(0.0, top, 0.05 / tau)[1:]]))


def _crossings(g, omega, values):
    """Roots of g (``values`` on ``omega``): the grid's own zeros, and sign changes refined
    by Brent's method."""
    out = [float(w) for w in omega[values == 0.0]]
    for i in np.flatnonzero(np.sign(values[:-1]) * np.sign(values[1:]) < 0):
        out.append(brentq(g, omega[i], omega[i + 1], xtol=1e-14, rtol=1e-15))
    return sorted(out)


def _response(L, omega):
    return L(1j * omega)[0, 0]


def _unit_gain(L, grid, response):
    """The ω where abs(L(iω)) = 1."""
    return _crossings(lambda w: math.log(abs(_response(L, w))), grid,
                      np.log(np.abs(response)))


def _real_axis(L, grid, response):
    """The ω where L(iω) is real (Im L = 0)."""
    return _crossings(lambda w: _response(L, w).imag, grid, response.imag)


def _phase_lead(L, w):
    """π + arg L(iω), in [0, 2π): the phase a unit loop has to spare at ω."""
    return (math.pi + np.angle(_response(L, w))) % (2.0 * math.pi)


def delay_margin(L, *, omega=None) -> float:
    """The smallest extra delay in the loop (s) at which the closed loop 1 / (1 + L) loses
    stability: inf if abs(L(iω)) never crosses 1, 0 if the loop is unstable already.

    Parameters
    ----------
    L : DelayStateSpace or control LTI system
        The loop transfer (SISO), negative unity feedback.
    omega : array_like, optional
        The frequencies (rad/s) searched for abs(L(iω)) = 1 (default: dense up to 1000/τ_max).

    Returns
    -------
    float
        The delay margin in s.

    Examples
    --------
    >>> from compressor_control.delays import delay, delay_margin
    >>> import control as ct
    >>> L = ct.tf([2.0], [1.0, 0.0]) * delay(0.1)        # crossover at 2 rad/s
    >>> print(f"{delay_margin(L):.9f}")                  # (π/2 - 0.2) / 2
    0.685398163
    """
    L = _loop(L)
    grid = _grid(L, omega)
    if not feedback(L, 1.0).is_stable():
        return 0.0
    margins = [_phase_lead(L, w) / w for w in _unit_gain(L, grid, _response(L, grid))]
    return min(margins) if margins else math.inf


def stability_margins(L, *, omega=None):
    """(gain margin, phase margin in degrees, phase crossover ω, gain crossover ω) of the
    loop with the delays exact: the least abs(1/L) where arg L = -180° and the least
    180° + arg L where abs(L) = 1 (inf and nan where there is no crossing).

    Parameters
    ----------
    L : DelayStateSpace or control LTI system
        The loop transfer (SISO), negative unity feedback.
    omega : array_like, optional
        The frequencies (rad/s) searched (default as :func:`delay_margin`).

    Returns
    -------
    tuple of float
        gm, pm (deg), wg (rad/s, phase crossover), wp (rad/s, gain crossover).
    """
    L = _loop(L)
    grid = _grid(L, omega)
    response = _response(L, grid)
    gm, wg = math.inf, math.nan
    for w in _real_axis(L, grid, response):  # arg L = ±180° where Im L = 0 and Re L < 0
        value = _response(L, w)
        if value.real < 0 and 1.0 / abs(value) < gm:
            gm, wg = 1.0 / abs(value), w
    pm, wp = math.inf, math.nan
    for w in _unit_gain(L, grid, response):
        margin = math.degrees(_phase_lead(L, w))
        margin = margin - 360.0 if margin > 180.0 else margin
        if abs(margin) < abs(pm):
            pm, wp = margin, w
    return gm, pm, wg, wp


def crossing_gains(L, *, omega=None):
    """The real gains k at which 1 - k L(s) has a root on the imaginary axis: k = 1/L(iω) at
    the ω >= 0 where L(iω) is real (s = 0 included where L is finite there), sorted. Between
    two neighbours the number of closed-loop roots in the right half plane of a retarded
    loop is constant, so the ends of every stable gain interval are among them.

    Parameters
    ----------
    L : DelayStateSpace or control LTI system
        The loop (SISO) closed by u = k y.
    omega : array_like, optional
        The frequencies (rad/s) searched for Im L(iω) = 0 (default as :func:`delay_margin`).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        The gains and the crossing frequencies in rad/s.
    """
    L = _loop(L)
    grid = _grid(L, omega)
    grid = grid[grid > 0]
    response = _response(L, grid)
    tiny = 1e-12 * np.max(np.abs(response))  # a zero of L on the axis: no finite k
    found = [(1.0 / value.real, w) for w in _real_axis(L, grid, response)
             if abs(value := _response(L, w)) > tiny]
    try:
        at_zero = L(0.0)[0, 0]
    except (ParameterError, ConvergenceError):  # a pole at s = 0 (integral action): k = 0
        at_zero = math.inf
    if at_zero != 0.0:
        found.append((0.0 if math.isinf(abs(at_zero)) else 1.0 / at_zero.real, 0.0))
    found.sort()
    return np.array([k for k, _ in found]), np.array([w for _, w in found])
