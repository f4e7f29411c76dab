"""The piping's part of the kernel's right-hand side (see the kernel module).

For every line of the chains (:mod:`compressor_control.components.piping`): the waves that
left its far ends a delay ago, read from the sample history, and ψ at both ends; the
pressures and flows at every node by the compiled node laws; the lines' filter rates, the
volumes' pressure rates and the waves leaving each end. Compiled without reference counting
and inlined into the kernel (:mod:`compressor_control._jit`).
"""

import math

from numba import njit

from .._jit import INNER_INLINE
from ..components.greitzer import CONVERGED, valve_junction
from ..components.line.law import arriving, end_rates, end_size, leaving, line_state, with_cutoff
from ..components.piping import (
    INLET,
    OUTLET,
    PLENUM,
    RESERVOIR,
    THROTTLE,
    end_flow,
    end_pressure,
    junction_pressure,
    volume_rate,
)
from .history import interpolate, locate, stencil
from .structures import (
    CACHED_C_I,
    CACHED_C_J,
    CACHED_LAST,
    CACHED_Q,
    END_SIGNALS,
    JUNCTION,
    LINE_CURSORS,
    LONG_DELAY,
    OK,
    SHORT_DELAY,
    WAVE_I,
    WAVE_J,
)


@njit(**INNER_INLINE)
def _delayed(grid, last, q, work, line):
    """(c_i, c_j) leaving the ends of ``line`` at step time q (in the stored history); each
    line's last look-up is kept, for the two mid-step stages read the same time."""
    cache = work.delay_cache
    if q == cache[line, CACHED_Q] and last == cache[line, CACHED_LAST]:
        return cache[line, CACHED_C_I], cache[line, CACHED_C_J]
    if q < grid.T[0]:
        return math.nan, math.nan  # beyond the kept history: caught as LONG_DELAY
    k = locate(grid.T, 0, last, q, work.cursors[LINE_CURSORS + line])
    work.cursors[LINE_CURSORS + line] = k
    count = stencil(grid.T, grid.K, 0, last, 1.0, q, k, work.nodes, work.w)
    c_i = interpolate(grid.Y, WAVE_I + 2 * line, work.nodes, work.w, count)
    c_j = interpolate(grid.Y, WAVE_J + 2 * line, work.nodes, work.w, count)
    cache[line, CACHED_Q], cache[line, CACHED_C_I], cache[line, CACHED_C_J] = q, c_i, c_j
    cache[line, CACHED_LAST] = last
    return c_i, c_j


# Columns of Work.ends, per line: ψ at both ends, the waves that arrive there (delayed), the
# volume flows into the line at both ends, the end pressures, and its Z0, 1/Z0, ρ and 1/ρ.
PSI_I, PSI_J, C_I, C_J, Q_I, Q_J, P_I, P_J, Z0, INV_Z0, RHO, INV_RHO = range(12)


@njit(**INNER_INLINE)
def first_state(m, p_c, mode):
    """The first line's state: at p_c if it follows the pressure, with the relay's ω_l τ (both
    only for a system of one line)."""
    st = m.chains.states[0]
    if m.chains.laws[0].pressure_dependent:
        st = line_state(m.chains.laws[0], p_c, st.omega_l * st.tau)
    if m.relay.enabled:
        st = with_cutoff(st, m.relay.positive if mode > 0 else m.relay.negative)
    return st


@njit(**INNER_INLINE)
def state_of(m, line, st0):
    """Line ``line``'s state (``st0``: the first line's, from :func:`first_state`)."""
    return st0 if line == 0 else m.chains.states[line]


@njit(**INNER_INLINE)
def arriving_waves(m, grid, last, u, work, x, st0):
    """ψ at both ends of every line from its states and the waves that left the far ends a
    delay ago (into ``work.ends``); returns a status."""
    c = m.chains
    ends = work.ends
    for line in range(c.n_lines):
        st = state_of(m, line, st0)
        delay = st.tau / m.h if c.laws[line].pressure_dependent else c.delay[line]
        if delay < 4.0:
            return SHORT_DELAY
        c_i, c_j = _delayed(grid, last, u - delay, work, line)
        if not math.isfinite(c_i):
            return LONG_DELAY
        first = c.first[line]
        ends[line, PSI_I] = arriving(st, x, first, c_j)[0]
        ends[line, PSI_J] = arriving(st, x, first + end_size(st), c_i)[0]
        ends[line, C_I], ends[line, C_J] = c_i, c_j
        ends[line, Z0], ends[line, INV_Z0] = st.z0, st.inverse_z0
        ends[line, RHO], ends[line, INV_RHO] = st.density, st.inverse_density
    return OK


@njit(**INNER_INLINE)
def node_flows(m, work, x, p_1, throttle_opening):
    """Pressures and end flows at every node but the compressor outlet without a volume
    (which the outlet junction solves), into ``work.ends``; returns (the suction pressure at
    the compressor inlet (p_1 without a suction chain), the pressure at the throttle ending
    a discharge chain without a plenum (0 with one), status)."""
    c = m.chains
    ends = work.ends
    p_s, p_t = p_1, 0.0
    for n in range(c.kind.size):
        kind, up, down, v = c.kind[n], c.upstream[n], c.downstream[n], c.volume[n]
        if kind == OUTLET and v < 0:
            continue
        if kind == INLET and v < 0:  # the compressor draws ṁ_c out of the line's end
            ends[up, Q_J] = -x[0] * ends[up, INV_RHO]
            p = end_pressure(ends[up, PSI_J], ends[up, Z0], ends[up, Q_J])
        else:
            if v >= 0:
                p = x[v]
            elif kind == RESERVOIR:
                p = p_1
            elif kind == PLENUM:
                p = x[m.plenum_state]
            elif kind == THROTTLE:  # the line's end flows out through the throttle to p_1
                p, _, status = valve_junction(c.end_valve, p_1, ends[up, PSI_J],
                                              ends[up, Z0] * ends[up, INV_RHO], 0.0,
                                              throttle_opening)
                if status != CONVERGED:
                    return p_s, p, JUNCTION
                p_t = p
            else:  # two lines joined directly: one pressure, mass conserved
                p = junction_pressure(ends[up, PSI_J], ends[up, RHO] * ends[up, INV_Z0],
                                      ends[down, PSI_I], ends[down, RHO] * ends[down, INV_Z0])
            if up >= 0:
                ends[up, Q_J] = end_flow(p, ends[up, PSI_J], ends[up, INV_Z0])
            if down >= 0:
                ends[down, Q_I] = end_flow(p, ends[down, PSI_I], ends[down, INV_Z0])
        if kind == INLET:
            p_s = p
        if up >= 0:
            ends[up, P_J] = p
        if down >= 0:
            ends[down, P_I] = p
    return p_s, p_t, OK


@njit(**INNER_INLINE)
def chain_rates(m, work, x, dx, m_c, m_b, m_r, st0, row, Y, full):
    """The lines' filter rates, the volumes' pressure rates (``m_c``, ``m_b``, ``m_r``: the
    compressor's, bleed's and recycle flows in kg/s) and, with ``full``, the waves and end
    signals (p_i, ṁ_i into the line, p_j, ṁ_j out of it) into sample row ``row``."""
    c = m.chains
    ends = work.ends
    for n in range(c.kind.size):
        v = c.volume[n]
        if v < 0:
            continue
        up, down = c.upstream[n], c.downstream[n]
        into = -ends[up, RHO] * ends[up, Q_J] if up >= 0 else 0.0  # from the line ending here
        out = ends[down, RHO] * ends[down, Q_I] if down >= 0 else 0.0  # into the next line
        dx[v] = volume_rate(c.capacitance[n], c.kind[n], into, out, m_c, m_b, m_r)
    for line in range(c.n_lines):
        st = state_of(m, line, st0)
        first = c.first[line]
        q_i, q_j = ends[line, Q_I], ends[line, Q_J]
        end_rates(st, x, first, ends[line, C_J], q_i, dx)
        end_rates(st, x, first + end_size(st), ends[line, C_I], q_j, dx)
        if full:
            Y[row, WAVE_I + 2 * line] = leaving(st, ends[line, P_I], q_i)
            Y[row, WAVE_J + 2 * line] = leaving(st, ends[line, P_J], q_j)
            e = c.end_columns + END_SIGNALS * line
            Y[row, e], Y[row, e + 1] = ends[line, P_I], st.density * q_i
            Y[row, e + 2], Y[row, e + 3] = ends[line, P_J], -st.density * q_j
