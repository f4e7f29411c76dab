"""The loop analyses of :mod:`.loop` with the line's delays exact (issue #25 item 5).

The closed loop u = k K (y - y0) around the exact-delay plant G is a
:class:`~compressor_control.delays.DelayStateSpace`; its characteristic roots decide
stability (:mod:`~compressor_control.components.delay_roots`). A root crosses the imaginary
axis only at a gain k = 1/L(iω) where the loop L = K G is real
(:func:`~compressor_control.components.delay_margins.crossing_gains`), so between two such
gains the number of right-half-plane roots is constant: a scan needs one exact verdict per
interval it visits, and the ends of a stable interval are crossing gains, exact, with no
bisection.
"""

import control as ct
import numpy as np

from ..components.delay_locus import trace
from ..components.delay_margins import crossing_gains
from ..components.delay_roots import characteristic_roots, default_region, lft_parts
from ..components.delay_systems import DelayStateSpace, as_delay_system, feedback, series
from ..errors import ConvergenceError

__all__ = ["closed_loop", "gain_window", "locus", "open_loop"]


def open_loop(G, K):
    """L = K G: the loop u = k K y is 1 - k L(s) = 0.

    Parameters
    ----------
    G : DelayStateSpace
        The plant (SISO) with the delays exact.
    K : control.StateSpace
        The controller (SISO), scaled by the gain.

    Returns
    -------
    DelayStateSpace
    """
    return series(as_delay_system(K), G)


def closed_loop(G, K, k):
    """The loop u = k K y around G (positive feedback, as u = k K (y - y0) reads).

    Parameters
    ----------
    G : DelayStateSpace
        The plant (SISO) with the delays exact.
    K : control.StateSpace
        The controller (SISO), scaled by the gain.
    k : float
        The gain.

    Returns
    -------
    DelayStateSpace
    """
    return feedback(G, k * as_delay_system(K), sign=+1)


def _edge(crossings, outer, inner):
    """The crossing gain between grid gains ``outer`` and ``inner`` nearest ``inner``."""
    between = crossings[(crossings - outer) * (crossings - inner) <= 0]
    return float(between[np.argmin(np.abs(between - inner))])


def gain_window(G, K, grid):
    """The first run of stabilising gains along ``grid`` (in its order) and its ends.

    Parameters
    ----------
    G : DelayStateSpace
        The plant (SISO) with the delays exact.
    K : control.StateSpace
        The controller (SISO), scaled by the gain.
    grid : numpy.ndarray
        The gains, in the order of the scan.

    Returns
    -------
    tuple
        (lo, hi, unseen): lo at the run's start side, hi at its end side, each the crossing
        gain that bounds it, or 0 where the run's interval holds k = 0, or the grid's end
        where the scan stops inside it (that gain listed in ``unseen``).

    Raises
    ------
    ConvergenceError
        If no gain on the grid stabilises the loop.
    """
    crossings, _ = crossing_gains(open_loop(G, K))
    cell = np.searchsorted(crossings, grid)  # the interval between crossings of each gain
    verdicts = {}

    def stable(i):
        if cell[i] not in verdicts:
            verdicts[cell[i]] = closed_loop(G, K, grid[i]).is_stable()
        return verdicts[cell[i]]

    first = next((i for i in range(grid.size) if stable(i)), None)
    if first is None:
        raise ConvergenceError("no gain on the grid stabilises the loop")
    last = first
    while last + 1 < grid.size and stable(last + 1):
        last += 1
    unseen = []
    if first > 0:
        lo = _edge(crossings, grid[first - 1], grid[first])
    elif not np.any((crossings - 0.0) * (crossings - grid[0]) <= 0):  # k = 0 in it
        lo = 0.0
    else:
        lo = float(grid[0])
        unseen.append(lo)
    if last < grid.size - 1:
        hi = _edge(crossings, grid[last + 1], grid[last])
    else:
        hi = float(grid[-1])
        unseen.append(hi)
    return lo, hi, unseen


def _matrix(P):
    return np.block([[P.A, P.B], [P.C, P.D]])


def _family(G, K):
    """k -> the closed loop u = k K y around G. Where no direct path closes the loop (the
    static loop D_K D11 is zero: G's or K's feedthrough zero, the usual case) its rational
    part is affine in k, so it is formed at k = 0 and 1 and interpolated (a loop through
    ``feedback`` costs ~5 ms, the root locus hundreds of them); else by ``feedback`` at
    every gain."""
    D11 = np.asarray(G.P.D)[:G.noutputs, :G.ninputs]
    if np.any(np.asarray(K.D) @ D11 != 0):
        return lambda k: closed_loop(G, K, k)
    at = [closed_loop(G, K, k) for k in (0.0, 1.0)]
    P0, P1 = (_matrix(system.P) for system in at)
    slope, n, nu = P1 - P0, at[0].nstates, at[0].P.ninputs
    labels = {"inputs": at[0].P.input_labels, "outputs": at[0].P.output_labels,
              "states": at[0].P.state_labels}

    def system_at(k):
        M = P0 + k * slope
        return DelayStateSpace(ct.ss(M[:n, :n], M[:n, n:n + nu], M[n:, :n], M[n:, n:n + nu],
                                     **labels), at[0].tau)

    return system_at


def locus(G, K, gains):
    """The exact root locus over ``gains``.

    Parameters
    ----------
    G : DelayStateSpace
        The plant (SISO) with the delays exact.
    K : control.StateSpace
        The controller (SISO), scaled by the gain.
    gains : numpy.ndarray
        The path of gains.

    Returns
    -------
    control.PoleZeroData
        ``loci`` the closed loop's characteristic roots in a region that holds the default
        region of the closed loop at the first, the last and seven gains between (the
        whole plane without delays), NaN where a locus has left it; ``poles`` the open
        loop's roots in that region; ``zeros`` empty (a loop with delays has infinitely
        many zeros).
    """
    family = _family(G, K)
    # The region holds every gain's default one (a delay in series with the plant closes
    # its loop only with k != 0: the open loop's own region can be a sliver).
    regions = [default_region(*lft_parts(family(k)))
               for k in np.unique(gains[np.linspace(0, gains.size - 1, 9).round().astype(int)])]
    sigma_min = min(r[0] for r in regions)
    omega_max = max(r[1] for r in regions)
    loci = trace(family, gains, sigma_min=sigma_min, omega_max=omega_max)
    roots, multiplicity = characteristic_roots(*lft_parts(family(0.0)),
                                               sigma_min=sigma_min, omega_max=omega_max)
    poles = np.repeat(roots, multiplicity)
    return ct.PoleZeroData(poles, np.zeros(0, dtype=complex), gains, loci, sysname="L",
                           sort_loci=False)
