"""The compressor map as a compiled law: Δp_c(ṁ, N) and its derivatives, written once.

:class:`~compressor_control.components.characteristic.CompressorMap` and
:class:`~compressor_control.components.characteristic.SpeedLine` describe and fit the map;
they evaluate it through the functions here, and so does the simulator's kernel. The map is
a :class:`MapTable`: one row per speed line (piecewise, see the characteristic module) and
the fan-law interpolation between them,
Δp_c(ṁ, N) = N² Σ_k c_k(N) F_k(ṁ/N), F_k(μ) = Δp_k(μ N_k)/N_k², with c_k(N) the weights of
a cubic Hermite interpolant in N (:func:`map_weights`). Units: kg/s, rev/min, Pa.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from .._jit import ALLOCATING, INLINE, INNER_INLINE, LAW


class MapTable(NamedTuple):
    """Speed lines as arrays, one row per line, sorted by speed (the compiled law's input)."""

    speeds: np.ndarray           #: N_k in rev/min
    coeffs: np.ndarray           #: stable-branch polynomials, highest power first, zero-padded
    peak_flow: np.ndarray        #: ṁ_peak in kg/s
    peak_pressure: np.ndarray    #: Δp_peak in Pa
    shutoff_pressure: np.ndarray  #: Δp_0 in Pa
    max_flow: np.ndarray         #: largest measured flow; linear beyond it
    reverse: np.ndarray          #: k_r of the reverse-flow branch in Pa/(kg/s)²
    cubic: np.ndarray            #: the polynomial holds for every flow (Moore–Greitzer)
    node_slopes: np.ndarray      #: D with dF/dN at node k = Σ_m D[k, m] F_m
    inverse_square_speed: np.ndarray  #: 1/N_k² (multiplied, not divided, at every call)


@njit(**INNER_INLINE)
def _polynomial(coeffs, k, x):
    """Row k of ``coeffs`` and its derivative at x (Horner, highest power first)."""
    if coeffs.shape[1] == 4:  # a cubic (every default fit), written out
        c3, c2, c1, c0 = coeffs[k, 0], coeffs[k, 1], coeffs[k, 2], coeffs[k, 3]
        return ((c3 * x + c2) * x + c1) * x + c0, (3.0 * c3 * x + 2.0 * c2) * x + c1
    value, slope = 0.0, 0.0
    for i in range(coeffs.shape[1]):
        slope = slope * x + value
        value = value * x + coeffs[k, i]
    return value, slope


@njit(**INNER_INLINE)
def speed_line(t, k, m):
    """(Δp, ∂Δp/∂ṁ) of speed line k of table ``t`` at mass flow ``m``."""
    coeffs, cubic, shutoff = t.coeffs, t.cubic, t.shutoff_pressure
    peak_flow, peak_pressure, top, reverse = t.peak_flow, t.peak_pressure, t.max_flow, t.reverse
    peak = peak_flow[k]
    if cubic[k] or peak <= m <= top[k]:  # the fitted polynomial (all flows for a cubic)
        value, slope = _polynomial(coeffs, k, m)
    elif m < 0.0:  # reverse flow: Δp_0 + k_r ṁ²
        value, slope = shutoff[k] + reverse[k] * m * m, 2.0 * reverse[k] * m
    elif m < peak:  # the Moore–Greitzer cubic from shut-off to the peak
        x = m / peak
        rise = peak_pressure[k] - shutoff[k]
        value = shutoff[k] + rise * x * x * (3.0 - 2.0 * x)
        slope = rise * 6.0 * x * (1.0 - x) / peak
    else:  # linear beyond the largest measured flow
        end, slope = _polynomial(coeffs, k, top[k])
        value = end + slope * (m - top[k])
    return value, slope


@njit(**INLINE)
def map_weights(t, speed, c, dc):
    """Fill the interpolation weights c_k(N) over the lines and their derivatives dc_k/dN.

    Outside the speed range (and for a single line) the nearest line is fan-law scaled.
    """
    nodes = t.speeds
    n = nodes.size
    for k in range(n):
        c[k] = dc[k] = 0.0
    if n == 1 or speed < nodes[0] or speed > nodes[n - 1]:
        c[0 if speed < nodes[0] else n - 1] = 1.0
        return
    j = 0
    while j < n - 2 and nodes[j + 1] <= speed:  # the interval [N_j, N_j+1] of the speed
        j += 1
    h = nodes[j + 1] - nodes[j]
    s = (speed - nodes[j]) / h
    # Cubic Hermite basis on [N_j, N_j+1] and its derivatives in s.
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    d00, d10 = 6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1
    d01, d11 = -6 * s**2 + 6 * s, 3 * s**2 - 2 * s
    for k in range(n):
        c[k] = h * (h10 * t.node_slopes[j, k] + h11 * t.node_slopes[j + 1, k])
        dc[k] = d10 * t.node_slopes[j, k] + d11 * t.node_slopes[j + 1, k]
    c[j] += h00
    c[j + 1] += h01
    dc[j] += d00 / h
    dc[j + 1] += d01 / h


@njit(**INNER_INLINE)
def map_point(t, m, speed, c, dc):
    """(Δp_c, ∂Δp_c/∂ṁ, ∂Δp_c/∂N) at ``m`` and ``speed`` with the weights of that speed."""
    speeds, scale = t.speeds, t.inverse_square_speed
    mu = m / speed
    f = fp = df = 0.0
    for k in range(speeds.size):
        if c[k] != 0.0 or dc[k] != 0.0:
            nk = speeds[k]
            # Fan-law variables of line k: F_k(μ) = Δp_k(μ N_k)/N_k², F_k' = Δp_k'(μ N_k)/N_k.
            value, slope = speed_line(t, k, mu * nk)
            fk = value * scale[k]
            f += c[k] * fk
            df += dc[k] * fk
            fp += c[k] * slope * nk * scale[k]
    # ∂/∂N of N² F(ṁ/N, N): 2 N F + N² ∂F/∂N - ṁ F'.
    return speed * speed * f, speed * fp, 2.0 * speed * f + speed * speed * df - m * fp


@njit(**ALLOCATING)
def map_points(t, m, speed, out):
    """Rows Δp_c, ∂Δp_c/∂ṁ, ∂Δp_c/∂N of ``out`` at paired flows and speeds."""
    c, dc = np.empty(t.speeds.size), np.empty(t.speeds.size)
    last = np.nan
    for i in range(m.size):
        if speed[i] != last:
            map_weights(t, speed[i], c, dc)
            last = speed[i]
        out[0, i], out[1, i], out[2, i] = map_point(t, m[i], speed[i], c, dc)


@njit(**LAW)
def speed_line_points(t, k, m, out):
    """Rows Δp, ∂Δp/∂ṁ of ``out`` on speed line k at flows ``m``."""
    for i in range(m.size):
        out[0, i], out[1, i] = speed_line(t, k, m[i])


def node_slopes(speeds):
    """Matrix D with dF/dN at node k = Σ_m D[k, m] F_m: parabolic three-point slopes."""
    x = np.asarray(speeds, dtype=float)
    n = len(x)
    D = np.zeros((n, n))
    if n == 1:
        return D
    D[0, :2] = [-1.0 / (x[1] - x[0]), 1.0 / (x[1] - x[0])]
    D[-1, -2:] = [-1.0 / (x[-1] - x[-2]), 1.0 / (x[-1] - x[-2])]
    for k in range(1, n - 1):
        h0, h1 = x[k] - x[k - 1], x[k + 1] - x[k]
        # Derivative at x_k of the parabola through the three nodes.
        D[k, k - 1] = -h1 / (h0 * (h0 + h1))
        D[k, k] = (h1 - h0) / (h0 * h1)
        D[k, k + 1] = h0 / (h1 * (h0 + h1))
    return D


def map_table(lines) -> MapTable:
    """The :class:`MapTable` of speed lines (sorted by speed). Its arrays are writable, as
    the simulator's copies of every law are (``simulation.pack.canonical``): the map's laws
    then compile once for the Python model and the kernel (a read-only array is another
    numba type: with a read-only table they were compiled twice)."""
    width = max(len(line.stable) for line in lines)
    coeffs = np.zeros((len(lines), width))
    for k, line in enumerate(lines):
        coeffs[k, width - len(line.stable):] = line.stable

    def column(name):
        return np.array([float(getattr(line, name)) for line in lines])

    table = MapTable(speeds=column("speed"), coeffs=coeffs, peak_flow=column("peak_flow"),
                     peak_pressure=column("peak_pressure"),
                     shutoff_pressure=column("shutoff_pressure"), max_flow=column("max_flow"),
                     reverse=column("reverse_coefficient"),
                     cubic=np.array([bool(line.cubic_stable) for line in lines]),
                     node_slopes=node_slopes([line.speed for line in lines]),
                     inverse_square_speed=1.0 / column("speed") ** 2)
    return table


def read_only(table: MapTable) -> MapTable:
    """``table`` with read-only views of its arrays (what a frozen map shows its users)."""
    def view(array):
        seen = array.view()
        seen.setflags(write=False)
        return seen

    return table._replace(**{name: view(getattr(table, name)) for name in table._fields})
