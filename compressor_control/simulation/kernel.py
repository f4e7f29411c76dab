"""The compiled stepping kernel of :func:`~compressor_control.simulate` (numba, no GIL).

Classical Runge–Kutta (RK4) for the Greitzer, line-filter, actuator and controller states,
with the line's delays exact: the waves leaving both ends are samples of the history
(:mod:`~compressor_control.simulation.history`) and are read back τ later, exactly at
samples and by kink-aware cubic interpolation between them. The physics is the compiled
laws of :mod:`compressor_control.components`; this module only steps them.

Time runs in step units u = t/h on the grid of integers. Kinks — derivative jumps of the
solution: the start, declared input corners, the controller's start, relay switches and
actuator saturation — are steps' ends: a declared kink is stepped to, an event is located
inside the step that crossed it (cubic Hermite of the states, Illinois iteration) and the
step is redone to end there. Each kink is flagged in the history and echoed τ later, where
the delayed waves carry it: for ever without a low-pass (the line is then a neutral delay
equation, a jump stays a jump), otherwise while the jump is in the first to third derivative
(each pass through the low-pass smooths it by one; a jump in the fourth costs RK4 nothing).

Speed (``docs/performance.md``): the functions here are compiled without reference counting
and inline the laws they call (:mod:`compressor_control._jit`); the right-hand side is
called at one place, so that it is compiled once.
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .._jit import KERNEL, KERNEL_INLINE
from ..components.actuators import ActuatorLaw, actuator_rate, actuator_switching
from ..components.feedback import FeedbackLaw, feedback, feedback_errors
from ..components.greitzer import CONVERGED, GreitzerLaw, greitzer_rates
from ..components.line_law import (
    LineLaw,
    LineState,
    leaving,
    line_ends,
    line_rates,
    line_state,
    with_cutoff,
)
from ..components.map_law import map_weights
from ..signals import (
    N_OUTPUTS,
    OUT_M_B,
    OUT_M_C,
    OUT_M_P,
    OUT_M_T,
    OUT_OMEGA_L,
    OUT_P_2,
    OUT_P_C,
    OUT_POSITION,
)
from .history import MIN_GAP, interpolate, locate, stencil

# Status codes returned by run().
OK, NONFINITE, BAD_PRESSURE, SHORT_DELAY, JUNCTION, LONG_DELAY, TOO_MANY_KINKS = range(7)

#: Columns of the sample rows: the outputs, then the waves leaving ends i and j.
WAVE_I, WAVE_J = N_OUTPUTS, N_OUTPUTS + 1
N_COLUMNS = N_OUTPUTS + 2
#: Event functions: the relay, then four per actuator slot.
N_EVENTS = 13
#: Kinks are echoed while their order (the derivative that jumps) is at most this.
MAX_KINK_ORDER = 3
#: Fields of Progress.ints.
LAST, HEAD, TAIL, MODE, DECLARED, K1_VALID, NEXT_ROW, ROW_CURSOR, SAMPLES, KINKS = range(10)
#: Steps of history kept behind the last sample (twice the delay, for a line that follows the
#: pressure, and the stencils' reach).
KEEP_DELAYS, KEEP_MARGIN = 2.0, 16.0


class Relay(NamedTuple):
    """ω_l·τ switched by the sign of the compressor flow, with hysteresis (paper §4)."""

    enabled: bool
    positive: float
    negative: float
    hysteresis: float


class Actuators(NamedTuple):
    """The valves' actuators by slot (signals.VALVE_INPUTS): each slot's state index (-1 when
    the valve acts at once) and the fields of its :class:`ActuatorLaw`."""

    state: np.ndarray
    time_constant: np.ndarray
    opening_rate: np.ndarray
    closing_rate: np.ndarray


class Model(NamedTuple):
    """Everything the kernel steps, by name."""

    greitzer: GreitzerLaw
    coupled: bool
    line: LineLaw
    line_state: LineState      #: at the reference state, for a line that does not follow p
    relay: Relay
    actuators: Actuators
    feedback: FeedbackLaw
    first_controller_state: int
    delay_steps: float         #: τ/h of the reference line
    h: float                   #: the step in s


class Inputs(NamedTuple):
    """The inputs tabulated in step units — speed, then the valve commands — concatenated:
    input a is samples first[a] to first[a + 1] - 1, constant when that is one sample."""

    times: np.ndarray
    values: np.ndarray
    kinks: np.ndarray
    first: np.ndarray
    varying: np.ndarray  #: the inputs that are not constant (the others are read once)


class Grid(NamedTuple):
    """The recent samples (a window that slides): times (step units), kink flags, states and
    output rows (the outputs, then the waves leaving both ends)."""

    T: np.ndarray
    K: np.ndarray
    X: np.ndarray
    Y: np.ndarray


class Record(NamedTuple):
    """The result, filled as the run goes: the chosen states and outputs at the output times,
    one row per signal (the layout of ``control.TimeResponseData``)."""

    times: np.ndarray           #: step units
    states: np.ndarray          #: (chosen states, times)
    outputs: np.ndarray         #: (chosen outputs, times)
    state_columns: np.ndarray   #: the kernel's state index of each row of ``states``
    output_columns: np.ndarray  #: the output slot of each row of ``outputs``


class Progress(NamedTuple):
    """The kernel's resumable state between calls."""

    ints: np.ndarray          #: LAST ... KINKS (see the constants)
    k1: np.ndarray            #: derivative at the last sample (right limit)
    events: np.ndarray        #: event functions at the last sample
    signs: np.ndarray         #: the side each event function is on (±1; 0: none yet)
    fifo_time: np.ndarray     #: echoes of kinks to come (step units), sorted
    fifo_order: np.ndarray
    declared_time: np.ndarray  #: declared kinks (step units), sorted
    declared_order: np.ndarray


class Work(NamedTuple):
    """Scratch space (no allocation while stepping)."""

    weights: np.ndarray    #: map weights c (row 0) and dc/dN (row 1)
    speed: np.ndarray      #: the speed the weights were computed for
    cursors: np.ndarray    #: search cursors: 4 schedules, the wave history
    nodes: np.ndarray
    w: np.ndarray
    errors: np.ndarray
    inputs: np.ndarray     #: the inputs read: speed and the three valve commands
    delay_cache: np.ndarray  #: the last delayed look-up: q, c_i, c_j, sample count
    signals: np.ndarray    #: measured signals, in signals.MEASUREMENTS order
    events: np.ndarray


@njit(**KERNEL_INLINE)
def _row_to(dst, M, r):
    """dst[:] = M[r] without a view (the kernel keeps no references)."""
    for c in range(dst.size):
        dst[c] = M[r, c]


@njit(**KERNEL_INLINE)
def _copy(dst, src):
    for c in range(src.size):
        dst[c] = src[c]


@njit(**KERNEL_INLINE)
def _read(inputs, a, u, work):
    """Input a at step time u."""
    times, values = inputs.times, inputs.values
    lo, hi = inputs.first[a], inputs.first[a + 1] - 1
    if lo == hi:
        return values[lo]
    k = locate(times, lo, hi, u, work.cursors[a])
    work.cursors[a] = k
    count = stencil(times, inputs.kinks, lo, hi, 0.5, u, k, work.nodes, work.w)
    value = 0.0
    for n in range(count):
        value += work.w[n] * values[work.nodes[n]]
    return value


@njit(**KERNEL_INLINE)
def _delayed(grid, last, q, work):
    """(c_i, c_j) leaving the ends at step time q (in the stored history); the last look-up
    is kept, for the two mid-step stages read the same time."""
    cache = work.delay_cache
    if q == cache[0] and last == cache[3]:
        return cache[1], cache[2]
    if q < grid.T[0]:
        return math.nan, math.nan  # beyond the kept history: caught as LONG_DELAY
    k = locate(grid.T, 0, last, q, work.cursors[4])
    work.cursors[4] = k
    count = stencil(grid.T, grid.K, 0, last, 1.0, q, k, work.nodes, work.w)
    c_i = interpolate(grid.Y, WAVE_I, work.nodes, work.w, count)
    c_j = interpolate(grid.Y, WAVE_J, work.nodes, work.w, count)
    cache[0], cache[1], cache[2], cache[3] = q, c_i, c_j, last
    return c_i, c_j


@njit(**KERNEL_INLINE)
def _actuator_law(table, a):
    """The :class:`ActuatorLaw` of slot a."""
    return ActuatorLaw(table.time_constant[a], table.opening_rate[a], table.closing_rate[a])


@njit(**KERNEL)
def _actuate(table, a, command, x, dx, events, full):
    """The position rate of slot a's actuator and, with ``full``, its switching functions."""
    law = _actuator_law(table, a)
    i = table.state[a]
    dx[i] = actuator_rate(law, command, x[i])
    if full:
        j = 1 + 4 * a
        events[j], events[j + 1], events[j + 2], events[j + 3] = actuator_switching(
            law, command, x[i])


@njit(**KERNEL_INLINE)
def rhs(m, inputs, grid, last, u, regime, mode, x, dx, row, work, full):
    """Derivatives ``dx`` at step time u and, with ``full``, the outputs and waves into sample
    row ``row`` of ``grid.Y`` and the event functions into ``work.events`` (only a step's end
    needs them). ``regime``
    is the step time that decides discrete choices (the controller's start); ``mode`` the
    relay state. Returns a status code."""
    p_2 = x[1]
    if not p_2 > 0.0:
        return BAD_PRESSURE
    g = m.greitzer
    values = work.inputs  # speed, then the valve commands (open loop); constants set once
    for n in range(inputs.varying.size):  # one copy of _read
        a = inputs.varying[n]
        values[a] = _read(inputs, a, u, work)
    speed = values[0]
    if speed != work.speed[0]:
        map_weights(g.compressor, speed, work.weights[0], work.weights[1])
        work.speed[0] = speed
    # Valve commands and positions, by slot.
    states = m.actuators.state
    u_0, u_1, u_2 = values[1], values[2], values[3]
    y_0 = min(max(x[states[0]], 0.0), 1.0) if states[0] >= 0 else u_0
    y_1 = min(max(x[states[1]], 0.0), 1.0) if states[1] >= 0 else u_1
    y_2 = min(max(x[states[2]], 0.0), 1.0) if states[2] >= 0 else u_2
    st = m.line_state
    if m.relay.enabled:  # the relay sets ω_l τ
        omega_l_tau = m.relay.positive if mode > 0 else m.relay.negative
        st = with_cutoff(st, omega_l_tau)
    delay = m.delay_steps
    psi = k = m_p = c_i_del = c_j_del = y_i = y_j = q_j = 0.0
    result = (0.0, 0.0, p_2, 0.0, 0.0, 0.0, CONVERGED)
    iterations = (3 if m.line.pressure_dependent else 1) if m.coupled else 1
    p_c = grid.Y[last, OUT_P_C]  # the last sample's: the guess for a line following p
    for _ in range(iterations):
        if m.coupled:
            if m.line.pressure_dependent:
                st = line_state(m.line, p_c, st.omega_l * st.tau)
                delay = st.tau / m.h
                if delay < 4.0:
                    return SHORT_DELAY
            c_i_del, c_j_del = _delayed(grid, last, u - delay, work)
            if not math.isfinite(c_i_del):
                return LONG_DELAY
            psi, y_i, q_j, y_j = line_ends(st, x, 2, c_j_del, c_i_del, p_2)
            k, m_p = st.z0 * st.inverse_density, -st.density * q_j
        result = greitzer_rates(g, x[0], p_2, speed, work.weights[0], work.weights[1],
                                y_0, y_1, y_2, m.coupled, psi, k, m_p)
        p_c = result[2]
    d_m, d_p, p_c, m_b, m_t, m_p, status = result
    if status != CONVERGED:
        return JUNCTION
    dx[0], dx[1] = d_m, d_p
    Y = grid.Y
    if full:
        Y[row, OUT_M_C], Y[row, OUT_P_C], Y[row, OUT_P_2], Y[row, OUT_M_T] = x[0], p_c, p_2, m_t
        Y[row, OUT_M_P], Y[row, OUT_M_B] = m_p, m_b
        Y[row, OUT_OMEGA_L] = st.omega_l if m.coupled else 0.0
        Y[row, OUT_POSITION], Y[row, OUT_POSITION + 1] = y_0, y_1
        Y[row, OUT_POSITION + 2] = y_2
    if m.coupled:
        q_i = (x[0] - m_b) * st.inverse_density
        line_rates(st, x, 2, c_j_del, c_i_del, y_i, y_j, q_i, q_j, dx)
        if full:
            Y[row, WAVE_I], Y[row, WAVE_J] = leaving(st, p_c, q_i), leaving(st, p_2, q_j)
    f = m.feedback
    if f.start_time < math.inf:  # a controller overrides its valve's command
        signals = work.signals
        signals[0], signals[1], signals[2], signals[3], signals[4] = x[0], p_c, p_2, m_t, m_b
        feedback_errors(f, signals, p_c - g.p_ambient, work.errors)
        command, active = feedback(f, regime * m.h, x, m.first_controller_state, work.errors,
                                   dx)
        if active:
            if f.slot == 0:
                u_0 = command
            elif f.slot == 1:
                u_1 = command
            else:
                u_2 = command
    if full:
        work.events[0] = x[0] + m.relay.hysteresis if mode > 0 else x[0] - m.relay.hysteresis
    if states[0] >= 0:
        _actuate(m.actuators, 0, u_0, x, dx, work.events, full)
    if states[1] >= 0:
        _actuate(m.actuators, 1, u_1, x, dx, work.events, full)
    if states[2] >= 0:
        _actuate(m.actuators, 2, u_2, x, dx, work.events, full)
    return OK


class Stages(NamedTuple):
    """RK4 stage arrays."""

    x: np.ndarray
    k2: np.ndarray
    k3: np.ndarray
    k4: np.ndarray
    xs: np.ndarray
    x_new: np.ndarray
    f_new: np.ndarray
    x_end: np.ndarray      #: the tentative step's end while an event is located
    f_end: np.ndarray
    x_h: np.ndarray        #: a state on the step's Hermite interpolant


@njit(**KERNEL_INLINE)
def _hermite(x0, f0, x1, f1, h, theta, out):
    """Cubic Hermite interpolant of a step (values and derivatives at both ends) at θ."""
    t2, t3 = theta * theta, theta * theta * theta
    a, b = 2 * t3 - 3 * t2 + 1, t3 - 2 * t2 + theta
    c, d = -2 * t3 + 3 * t2, t3 - t2
    for i in range(x0.size):
        out[i] = a * x0[i] + b * h * f0[i] + c * x1[i] + d * h * f1[i]


@njit(**KERNEL_INLINE)
def _watched(m, j):
    """Whether event function j is live: the relay's, or one of a dynamic actuator's."""
    if j == 0:
        return m.relay.enabled
    return m.actuators.state[(j - 1) // 4] >= 0


@njit(**KERNEL_INLINE)
def _live(m):
    """Whether any event function is watched (the relay, or a dynamic actuator)."""
    states = m.actuators.state
    return m.relay.enabled or states[0] >= 0 or states[1] >= 0 or states[2] >= 0


@njit(**KERNEL)
def _crossing(m, p, events):
    """The first live event function to change side at a tentative step end (-1: none)."""
    for j in range(N_EVENTS):
        if _watched(m, j) and p.signs[j] != 0.0 and p.signs[j] * events[j] < 0.0:
            return j
    return -1


@njit(**KERNEL)
def _illinois(lo, hi, f_lo, f_hi, side, theta, f, rising):
    """One Illinois (modified regula falsi) update of the bracket [lo, hi] with f(θ); returns
    (lo, hi, f_lo, f_hi, side, next θ). ``rising``: f goes from < 0 to > 0 over the bracket."""
    if (f < 0.0) == rising:
        lo, f_lo = theta, f
        if side == 1:
            f_hi *= 0.5
        side = 1
    else:
        hi, f_hi = theta, f
        if side == -1:
            f_lo *= 0.5
        side = -1
    nxt = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
    if not lo < nxt < hi:
        nxt = 0.5 * (lo + hi)
    return lo, hi, f_lo, f_hi, side, nxt


@njit(**KERNEL_INLINE)
def _store(grid, p, u, x, kink):
    """Append a sample (its output row was written by the step's last evaluation)."""
    s = p.ints[LAST] + 1
    grid.T[s] = u
    grid.K[s] = 1 if kink else 0
    for i in range(x.size):
        grid.X[s, i] = x[i]
    p.ints[LAST] = s
    p.ints[SAMPLES] += 1
    if kink:
        p.ints[KINKS] += 1
    return s


@njit(**KERNEL_INLINE)
def _emit(grid, p, work, record, through):
    """Write the record's rows up to step time ``through`` from the samples (their kink-aware
    cubic interpolation; ω_l, piecewise constant, is held)."""
    T, K, X, Y = grid.T, grid.K, grid.X, grid.Y
    last = p.ints[LAST]
    times, states, outputs = record.times, record.states, record.outputs
    state_columns, output_columns = record.state_columns, record.output_columns
    nodes, w = work.nodes, work.w
    r, k = p.ints[NEXT_ROW], p.ints[ROW_CURSOR]
    while r < times.size and times[r] <= through:
        q = min(times[r], T[last])
        k = locate(T, 0, last, q, k)
        count = stencil(T, K, 0, last, 1.0, q, k, nodes, w)
        if count == 4:  # the common case, unrolled
            a, b, c, d = nodes[0], nodes[1], nodes[2], nodes[3]
            wa, wb, wc, wd = w[0], w[1], w[2], w[3]
            for j in range(state_columns.size):
                i = state_columns[j]
                states[j, r] = wa * X[a, i] + wb * X[b, i] + wc * X[c, i] + wd * X[d, i]
            for j in range(output_columns.size):
                i = output_columns[j]
                outputs[j, r] = wa * Y[a, i] + wb * Y[b, i] + wc * Y[c, i] + wd * Y[d, i]
        else:
            for j in range(state_columns.size):
                states[j, r] = interpolate(X, state_columns[j], nodes, w, count)
            for j in range(output_columns.size):
                outputs[j, r] = interpolate(Y, output_columns[j], nodes, w, count)
        for j in range(output_columns.size):  # ω_l is piecewise constant: held
            if output_columns[j] == OUT_OMEGA_L:
                outputs[j, r] = Y[k, OUT_OMEGA_L]
        r += 1
    p.ints[NEXT_ROW], p.ints[ROW_CURSOR] = r, k


@njit(**KERNEL)
def _slide(m, grid, p, work):
    """Drop the samples older than the history still read (twice the delay and the
    stencils' reach): move the rest to the window's start."""
    T, last = grid.T, p.ints[LAST]
    span = KEEP_DELAYS * m.delay_steps + KEEP_MARGIN
    d = 0
    while d < last and T[d] < T[last] - span:
        d += 1
    d = max(d - 4, 0)
    if d == 0:
        return
    for s in range(d, last + 1):
        T[s - d] = T[s]
        grid.K[s - d] = grid.K[s]
        for i in range(grid.X.shape[1]):
            grid.X[s - d, i] = grid.X[s, i]
        for c in range(grid.Y.shape[1]):
            grid.Y[s - d, c] = grid.Y[s, c]
    p.ints[LAST] = last - d
    p.ints[ROW_CURSOR] = max(p.ints[ROW_CURSOR] - d, 0)
    work.cursors[4] = max(work.cursors[4] - d, 0)  # the wave history's (inputs keep theirs)
    work.delay_cache[3] = -1.0  # the cached look-up indexed the old window


@njit(**KERNEL)
def _echo(m, p, u, order):
    """Queue the echo τ later of a kink of ``order`` at u (while it matters)."""
    if not m.coupled:
        return OK
    echo = order if math.isinf(m.line_state.omega_l) and not m.relay.enabled else order + 1
    if echo > MAX_KINK_ORDER:
        return OK
    tail = p.ints[TAIL]
    if tail >= p.fifo_time.size:
        # Compact the queue; refuse only if it is full of pending echoes.
        head = p.ints[HEAD]
        if head == 0:
            return TOO_MANY_KINKS
        for i in range(head, tail):
            p.fifo_time[i - head] = p.fifo_time[i]
            p.fifo_order[i - head] = p.fifo_order[i]
        p.ints[HEAD], tail = 0, tail - head
    p.fifo_time[tail] = u + m.delay_steps
    p.fifo_order[tail] = echo
    p.ints[TAIL] = tail + 1
    return OK


@njit(**KERNEL_INLINE)
def _next_kink(p):
    """(time, order, source) of the next kink: source 0 declared, 1 echo, -1 none."""
    t, order, source = math.inf, 0, -1
    d = p.ints[DECLARED]
    if d < p.declared_time.size:
        t, order, source = p.declared_time[d], p.declared_order[d], 0
    head = p.ints[HEAD]
    if head < p.ints[TAIL] and p.fifo_time[head] < t:
        t, order, source = p.fifo_time[head], p.fifo_order[head], 1
    return t, order, source


@njit(**KERNEL_INLINE)
def _pop(p, source):
    if source == 0:
        p.ints[DECLARED] += 1
    else:
        p.ints[HEAD] += 1


@njit(**KERNEL)
def _accept_events(p, events, crossed):
    """Record the event functions at a new sample; ``crossed`` has just changed side."""
    for j in range(events.size):
        p.events[j] = events[j]
        if j == crossed:
            p.signs[j] = -p.signs[j]
        elif events[j] != 0.0:
            p.signs[j] = 1.0 if events[j] > 0.0 else -1.0


# Phases of run(): what the one evaluation site computes next.
STEP, LOCATE, REDO, SWITCHED, START = range(5)


@njit(**KERNEL)
def run(m, inputs, grid, p, work, st, record, u_stop, final):
    """Step until the last sample reaches ``u_stop`` (step units), filling the ``record``
    (all of it, when ``final``); returns a status.

    Resumable: everything that carries over between calls lives in ``grid`` and ``p``.
    Every evaluation of the right-hand side goes through the one RK4 step below (a step of
    du = 0 evaluates the outputs at its start: the first sample, the trials that locate an
    event, the relay's new mode), so that :func:`rhs` is compiled once.
    """
    x = st.x
    n = x.size
    events = _live(m)
    for a in range(4):  # constant inputs, read once
        if inputs.first[a + 1] - inputs.first[a] == 1:
            work.inputs[a] = inputs.values[inputs.first[a]]
    phase = START
    u = du = target = theta = lo = hi = f_lo = f_hi = 0.0
    side = crossed = order = source = iterations = 0
    at_kink = False
    while True:
        last = p.ints[LAST]
        mode = p.ints[MODE]
        if phase == START:
            u = grid.T[last]
            done = u >= u_stop
            # The rows whose stencils are complete (all of them at the very end).
            _emit(grid, p, work, record, math.inf if done and final else u - 4.0)
            if done:
                return OK
            if last + 2 >= grid.T.size:
                _slide(m, grid, p, work)
                last = p.ints[LAST]
            _row_to(x, grid.X, last)
            if p.ints[K1_VALID] != 0:
                # The next end of step: the next grid point, or the next kink before it.
                nxt = math.floor(u) + 1.0
                if nxt - u < MIN_GAP:
                    nxt += 1.0
                t_kink, order, source = _next_kink(p)
                while source >= 0 and t_kink <= u + 1e-9:  # a kink at this very sample
                    if grid.K[last] == 0:
                        grid.K[last] = 1
                        p.ints[KINKS] += 1
                    _pop(p, source)
                    status = _echo(m, p, u, order)
                    if status != OK:
                        return status
                    t_kink, order, source = _next_kink(p)
                at_kink = source >= 0 and (t_kink <= nxt or t_kink - nxt < MIN_GAP)
                target = t_kink if at_kink else nxt
                du = target - u
                phase = STEP
        # The one evaluation site: from ``start`` at time u_from over du_eval steps.
        if phase == LOCATE or phase == SWITCHED:
            start, du_eval = st.x_h, 0.0
            u_from = u + theta * du if phase == LOCATE else target
        else:
            start, u_from, du_eval = x, u, (0.0 if phase == START else du)
        # One RK4 step of du_eval steps from (u_from, start) with k1 = p.k1, then the outputs
        # and derivative at its end (the right limit, the next step's k1) into st.x_new, the
        # next sample row of grid.Y (the first sample's own row at the start), st.f_new and
        # work.events. One call of rhs, so that it is compiled once.
        row = last if phase == START else last + 1
        h = du_eval * m.h
        k1 = p.k1
        mid, end = u_from + 0.5 * du_eval, u_from + du_eval
        status = OK
        for e in range(4):  # k2, k3, k4, then the end of the step
            if e == 0:
                for i in range(n):
                    st.xs[i] = start[i] + 0.5 * h * k1[i]
                u_e, regime, dst = mid, mid, st.k2
            elif e == 1:
                for i in range(n):
                    st.xs[i] = start[i] + 0.5 * h * st.k2[i]
                u_e, regime, dst = mid, mid, st.k3
            elif e == 2:
                for i in range(n):
                    st.xs[i] = start[i] + h * st.k3[i]
                u_e, regime, dst = end, mid, st.k4
            else:
                for i in range(n):
                    value = start[i] + h / 6.0 * (k1[i] + 2.0 * st.k2[i] + 2.0 * st.k3[i]
                                                  + st.k4[i])
                    if not math.isfinite(value):
                        status = NONFINITE
                    st.x_new[i] = value
                    st.xs[i] = value
                u_e, regime, dst = end, end + 1e-9, st.f_new  # the right limit
            if status != OK:
                return status
            status = rhs(m, inputs, grid, last, u_e, regime, mode, st.xs, dst, row, work, e == 3)
            if status != OK:
                return status
        if phase == START:  # the first sample's outputs (in its row) and derivative
            _copy(p.k1, st.f_new)
            _accept_events(p, work.events, -1)
            p.ints[K1_VALID] = 1
            continue
        if phase == STEP:
            crossed = _crossing(m, p, work.events) if events else -1
            if crossed < 0:
                if events:
                    _accept_events(p, work.events, -1)
                _store(grid, p, target, st.x_new, at_kink)
                if at_kink:
                    _pop(p, source)
                    status = _echo(m, p, target, order)
                    if status != OK:
                        return status
                _copy(p.k1, st.f_new)
                phase = START
                continue
            # An event inside the step: locate it on the step's cubic Hermite interpolant.
            _copy(st.x_end, st.x_new)
            _copy(st.f_end, st.f_new)
            lo, hi, f_lo, f_hi = 0.0, 1.0, p.events[crossed], work.events[crossed]
            side, iterations = 0, 0
            theta = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
            _hermite(x, p.k1, st.x_end, st.f_end, du * m.h, theta, st.x_h)
            phase = LOCATE
            continue
        if phase == LOCATE:
            f = work.events[crossed]
            iterations += 1
            if f != 0.0 and iterations < 100:
                lo, hi, f_lo, f_hi, side, nxt = _illinois(lo, hi, f_lo, f_hi, side, theta, f,
                                                          p.events[crossed] < 0.0)
                if hi - lo > 1e-13:
                    theta = nxt
                    _hermite(x, p.k1, st.x_end, st.f_end, du * m.h, theta, st.x_h)
                    continue
                theta = hi
            du *= theta
            target = u + du
            phase = REDO  # the step again, ending at the event
            continue
        if phase == REDO and crossed == 0:  # the relay switches: re-evaluate in its new mode
            p.ints[MODE] = -mode
            _copy(st.x_h, st.x_new)
            phase = SWITCHED
            continue
        _accept_events(p, work.events, crossed if crossed > 0 else -1)
        _store(grid, p, target, st.x_new, True)
        status = _echo(m, p, target, 1)
        if status != OK:
            return status
        _copy(p.k1, st.f_new)
        phase = START
