"""Sampled histories with kinks: the one interpolation of the simulator, compiled.

The kernel stores its samples (states, outputs and the waves leaving both line ends) on a
time grid in step units, u = t/h: the integers, plus the instants of the kinks it lands on
(the start, input corners, relay switches, actuator saturation, and their echoes τ later).
Inputs are tabulated the same way at half steps. A sample flagged as a kink is where a
derivative of the history jumps; :func:`interpolate` reads any history at any u by 4-point
Lagrange interpolation on a stencil that never straddles a kink (it may end at one), nor
takes two nodes closer than :data:`MIN_GAP` unless they bracket u. On an unflagged,
uniform stretch that is the classical cubic stencil, exact at the samples.
"""

from numba import njit

from .._jit import INLINE, INNER, INNER_INLINE

#: Nodes closer than this (in steps) are not both used unless they bracket the point read.
MIN_GAP = 0.1


@njit(**INNER_INLINE)
def locate(T, first, last, q, cursor):
    """Index k in first..last with T[k] <= q < T[k + 1] (the ends where q lies beyond them),
    searched from ``cursor``."""
    k = min(max(cursor, first), last)
    while k < last and T[k + 1] <= q:
        k += 1
    while k > first and T[k] > q:
        k -= 1
    return k


@njit(**INNER_INLINE)
def _lagrange(T, nodes, count, q, w):
    for a in range(count):
        wa = 1.0
        ta = T[nodes[a]]
        for b in range(count):
            if b != a:
                tb = T[nodes[b]]
                wa *= (q - tb) / (ta - tb)
        w[a] = wa


@njit(**INNER_INLINE)
def _grow(T, K, first, last, end, step, gap):
    """The next node beyond ``end`` in direction ``step`` (±1), or -1 if the side is closed:
    nodes closer than ``gap`` to ``end`` are skipped, a kink is never crossed."""
    if K[end] != 0:
        return -1
    j = end + step
    while first <= j <= last:
        if abs(T[j] - T[end]) >= gap:
            return j
        if K[j] != 0:
            return -1
        j += step
    return -1


@njit(**INLINE)
def stencil(T, K, first, last, spacing, q, k, nodes, w):
    """Fill ``nodes`` and weights ``w`` to read a history at q in [T[k], T[k+1]]; returns the
    node count (1 when q is a sample, else 2 to 4). Only samples first..last are used.

    ``spacing`` is the nominal sample spacing (1 for the step grid, 0.5 for input tables).
    """
    if q == T[k] or k >= last:
        nodes[0], w[0] = k, 1.0
        return 1
    if (k - 1 >= first and k + 2 <= last and K[k] == 0 and K[k + 1] == 0
            and T[k] - T[k - 1] == spacing and T[k + 1] - T[k] == spacing
            and T[k + 2] - T[k + 1] == spacing):
        # An unflagged interval inside a uniform stretch: the classical cubic stencil.
        s = (q - T[k]) / spacing
        nodes[0], nodes[1], nodes[2], nodes[3] = k - 1, k, k + 1, k + 2
        w[0] = -s * (s - 1.0) * (s - 2.0) / 6.0
        w[1] = (s + 1.0) * (s - 1.0) * (s - 2.0) / 2.0
        w[2] = -(s + 1.0) * s * (s - 2.0) / 2.0
        w[3] = (s + 1.0) * s * (s - 1.0) / 6.0
        return 4
    return _stencil_near_kinks(T, K, first, last, spacing, q, k, nodes, w)


@njit(**INNER)
def _stencil_near_kinks(T, K, first, last, spacing, q, k, nodes, w):
    """The stencil beside a kink or on a non-uniform stretch (a function of its own: rare)."""
    # Grow [k, k+1] outwards, a node on the left first, then alternating.
    gap = MIN_GAP * spacing
    left1 = _grow(T, K, first, last, k, -1, gap)
    right1 = _grow(T, K, first, last, k + 1, 1, gap)
    if left1 >= 0 and right1 >= 0:
        lo, hi = left1, right1
    elif left1 >= 0:
        lo = _grow(T, K, first, last, left1, -1, gap)
        lo, hi = (lo, -2) if lo >= 0 else (left1, -1)
    elif right1 >= 0:
        hi = _grow(T, K, first, last, right1, 1, gap)
        lo, hi = (-2, hi) if hi >= 0 else (-1, right1)
    else:
        lo, hi = -1, -1
    count = 0
    if lo == -2:  # two nodes to the right
        nodes[0], nodes[1], nodes[2], nodes[3] = k, k + 1, right1, hi
        count = 4
    elif hi == -2:  # two nodes to the left
        nodes[0], nodes[1], nodes[2], nodes[3] = lo, left1, k, k + 1
        count = 4
    else:
        if lo >= 0:
            nodes[count] = lo
            count += 1
        nodes[count], nodes[count + 1] = k, k + 1
        count += 2
        if hi >= 0:
            nodes[count] = hi
            count += 1
    _lagrange(T, nodes, count, q, w)
    return count


@njit(**INNER_INLINE)
def interpolate(Y, column, nodes, w, count):
    """Σ w_a Y[nodes[a], column]: a history column read with a :func:`stencil`."""
    value = 0.0
    for a in range(count):
        value += w[a] * Y[nodes[a], column]
    return value
