"""The difference operator of a neutral delay system (issue #25 item 2): w(t) = D22 w(t - τ),
channel by channel, whose roots det(I - Δ(s) D22) = 0 are the essential spectrum of a
:class:`~compressor_control.delays.DelayStateSpace` with D22 != 0. A neutral loop is
*strongly* stable (stable for every small change of the delays' ratios; Hale & Verduyn Lunel,
*Introduction to Functional Differential Equations*, 1993, Sect. 9.6) iff
γ0 = max over the phases θ of ρ(diag(e^{iθ_k}) D22) < 1.
"""

import math

import numpy as np
import scipy.optimize

from ..errors import ParameterError

__all__ = ["essential_abscissa", "strong_stability_radius"]


def strong_stability_radius(D22, tau, *, grid=64):
    """γ0 = max over the phases θ of ρ(diag(e^{iθ_k}) D22): the difference equation
    w(t) = D22 w(t - tau) (channel by channel) is stable for every ratio of the delays iff
    γ0 < 1 (Hale's strong stability). Channels with equal delays share a phase; up to three
    distinct delays (a grid of ``grid`` phases per extra delay, then the best refined).

    Parameters
    ----------
    D22 : numpy.ndarray
        The delay loop's direct feedthrough (m x m).
    tau : numpy.ndarray
        The m delays in s.
    grid : int, default 64
        Phases per distinct delay beyond the first.

    Returns
    -------
    float
        γ0 (0 for a retarded system).
    """
    D22 = np.asarray(D22, dtype=float)
    if D22.size == 0 or not np.any(D22):
        return 0.0
    groups = np.unique(tau, return_inverse=True)[1]
    d = groups.max() + 1
    if d == 1:
        return float(np.max(np.abs(np.linalg.eigvals(D22))))
    if d > 3:
        raise ParameterError("tau", f"strong stability is computed for up to 3 distinct "
                             f"delays, got {d}")

    def radius(phases):
        theta = np.concatenate([[0.0], phases])[groups]
        return np.max(np.abs(np.linalg.eigvals(np.exp(1j * theta)[:, None] * D22)))

    axes = [np.linspace(0.0, 2 * np.pi, grid, endpoint=False)] * (d - 1)
    points = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, d - 1)
    values = [radius(p) for p in points]
    best = points[int(np.argmax(values))]
    result = scipy.optimize.minimize(lambda p: -radius(p), best, method="Nelder-Mead",
                                     options={"xatol": 1e-10, "fatol": 1e-14})
    return float(max(max(values), -result.fun))


def essential_abscissa(D22, tau):
    """The supremum of Re s over the roots of the difference equation det(I - Δ(s) D22) = 0
    for every ratio of the delays: the c with γ0(D22 e^{-c tau}) = 1 (for one delay
    ln ρ(D22)/tau); -inf for a retarded system.

    Parameters
    ----------
    D22 : numpy.ndarray
        The delay loop's direct feedthrough (m x m).
    tau : numpy.ndarray
        The m delays in s.

    Returns
    -------
    float
        In 1/s.
    """
    D22 = np.asarray(D22, dtype=float)
    if D22.size == 0 or not np.any(D22):
        return -math.inf
    if np.unique(tau).size == 1:
        rho = strong_stability_radius(D22, tau)
        return math.log(rho) / tau[0] if rho > 0 else -math.inf

    def excess(c):
        return strong_stability_radius(np.exp(-c * tau)[:, None] * D22, tau) - 1.0

    lo, hi = -1.0, 1.0
    while excess(lo) < 0:
        lo *= 2.0
        if lo < -1e6:
            return -math.inf
    while excess(hi) > 0:
        hi *= 2.0
    return float(scipy.optimize.brentq(excess, lo, hi, xtol=1e-12))
