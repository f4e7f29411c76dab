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

from numba import njit

from .._jit import INNER, INNER_INLINE, KERNEL
from ..components.actuators import ActuatorLaw, actuator_rate, actuator_switching
from ..components.feedback import feedback, feedback_errors, measured
from ..components.greitzer import (
    CONVERGED,
    GreitzerRates,
    OutletEnd,
    ValvePositions,
    greitzer_rates,
)
from ..components.map_law import map_weights
from ..components.rotor import rotor_rate
from ..signals import (
    DRIVE_TORQUE_SLOT,
    OUT_COMMAND,
    OUT_DRIVE,
    OUT_M_B,
    OUT_M_C,
    OUT_M_P,
    OUT_M_R,
    OUT_M_T,
    OUT_OMEGA_L,
    OUT_P_2,
    OUT_P_C,
    OUT_POSITION,
    OUT_SPEED,
    OUT_TORQUE,
)
from . import kinks, sampler
from .chain_rhs import (
    INV_RHO,
    P_I,
    PSI_I,
    Q_I,
    Q_J,
    RHO,
    Z0,
    arriving_waves,
    chain_rates,
    first_state,
    node_flows,
    state_of,
)
from .history import MIN_GAP, interpolate, locate, stencil
from .sampler import AT_INSTANT
from .structures import (
    BAD_PRESSURE,
    BLEED_SLOT,
    CACHED_LAST,
    CCV_SLOT,
    CONTROLLER_INSTANT,
    EVENTS_PER_SLOT,
    GRID_FULL,
    JUNCTION,
    K1_VALID,
    KEEP_DELAYS,
    KEEP_MARGIN,
    KINKS,
    LAST,
    LINE_CURSORS,
    LINE_PRESSURE,
    MODE,
    N_INPUTS,
    N_SLOTS,
    NEXT_ROW,
    NONFINITE,
    OK,
    QUEUE_FULL,
    RECYCLE_SLOT,
    RELAY_EVENT,
    ROW_CURSOR,
    SAMPLE_DUE,
    SAMPLES,
    SPEED_RANGE,
    THROTTLE_SLOT,
    WAVE_I,
)


@njit(**INNER_INLINE)
def _row_to(dst, M, r):
    """dst[:] = M[r] without a view (the kernel keeps no references)."""
    for c in range(dst.size):
        dst[c] = M[r, c]


@njit(**INNER_INLINE)
def _copy(dst, src):
    for c in range(src.size):
        dst[c] = src[c]


@njit(**INNER_INLINE)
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


@njit(**INNER_INLINE)
def _actuator_law(table, a):
    """The :class:`ActuatorLaw` of slot a."""
    return ActuatorLaw(time_constant=table.time_constant[a], opening_rate=table.opening_rate[a],
                       closing_rate=table.closing_rate[a])


@njit(**INNER)
def _actuate(table, a, command, x, dx, events, full):
    """The position rate of slot a's actuator and, with ``full``, its switching functions."""
    law = _actuator_law(table, a)
    i = table.state[a]
    dx[i] = actuator_rate(law, command, x[i])
    if full:
        j = RELAY_EVENT + 1 + EVENTS_PER_SLOT * a
        events[j], events[j + 1], events[j + 2], events[j + 3] = actuator_switching(
            law, command, x[i])


@njit(**INNER_INLINE)
def _filter_rates(m, x, dx, work, p_c, p_2, m_t, m_b):
    """The rates of a sampled controller's anti-alias low-pass, one state per measurement:
    dy_f/dt = (y - y_f) / time constant."""
    f = m.feedback
    signals, values = work.signals, work.errors
    signals[0], signals[1], signals[2], signals[3], signals[4] = x[0], p_c, p_2, m_t, m_b
    measured(f, signals, p_c - m.greitzer.p_ambient, values)
    for j in range(f.measurements.size):
        i = m.first_controller_state + j
        dx[i] = (values[j] - x[i]) / f.filter_time_constant


@njit(**INNER_INLINE)
def rhs(m, inputs, grid, last, u, regime, p, x, dx, row, work, full):
    """Derivatives ``dx`` at step time u and, with ``full``, the outputs and waves into sample
    row ``row`` of ``grid.Y`` and the event functions into ``work.events`` (only a step's end
    needs them). ``regime`` is the step time that decides discrete choices (the controller's
    start); the relay's mode and a sampled controller's held command are read from ``p``.
    Returns a status code."""
    mode = p.ints[MODE]
    plenum = m.plenum_state >= 0
    p_2 = x[m.plenum_state] if plenum else 0.0  # without a plenum: the throttle junction's
    if plenum and not p_2 > 0.0:
        return BAD_PRESSURE
    g = m.greitzer
    values = work.inputs  # speed (drive torque), the valve commands; constants set once
    for n in range(inputs.varying.size):  # one copy of _read
        a = inputs.varying[n]
        values[a] = _read(inputs, a, u, work)
    speed = values[0]
    if m.rotor_state >= 0:
        speed = x[m.rotor_state]
        if not m.speed_range[0] <= speed <= m.speed_range[1]:
            return SPEED_RANGE
    if speed != work.speed[0]:
        map_weights(g.compressor, speed, work.weights[0], work.weights[1])
        work.speed[0] = speed
    # Valve commands and positions, by slot.
    states, commands, positions = m.actuators.state, work.commands, work.positions
    for a in range(N_SLOTS):
        commands[a] = values[1 + a]
        positions[a] = min(max(x[states[a]], 0.0), 1.0) if states[a] >= 0 else commands[a]
    c = m.chains
    ends = work.ends
    psi = k = m_p = 0.0
    p_s = g.p_ambient
    result = GreitzerRates(d_m=0.0, d_p=0.0, p_c=p_2, m_b=0.0, m_t=0.0, m_p=0.0, m_r=0.0,
                           status=CONVERGED)
    # A line that follows the pressure has its parameters at p_c, which its waves set: a
    # fixed point, iterated from the last sample's p_c until it is still to 1e-12.
    iterations = 30 if c.n_lines == 1 and c.laws[0].pressure_dependent else 1
    p_c = grid.Y[last, OUT_P_C]
    st0 = m.chains.states[0]
    for iteration in range(iterations):
        st0 = first_state(m, p_c, mode)
        status = arriving_waves(m, grid, last, u, work, x, st0)
        if status != OK:
            return status
        p_s, p_t, status = node_flows(m, work, x, g.p_ambient, positions[THROTTLE_SLOT])
        if status != OK:
            return status
        if not plenum:
            p_2 = p_t
            if not p_2 > 0.0:
                return BAD_PRESSURE
        if m.coupled:
            o = c.outlet
            first = c.downstream[o]
            if c.volume[o] >= 0:  # a volume at the outlet sets p_c
                psi, k = x[c.volume[o]], 0.0
            else:
                psi, k = ends[first, PSI_I], ends[first, Z0] * ends[first, INV_RHO]
            last_line = c.upstream[c.plenum]
            m_p = -ends[last_line, RHO] * ends[last_line, Q_J]
        result = greitzer_rates(g, x[0], p_2, speed, work.weights,
                                ValvePositions(throttle=positions[THROTTLE_SLOT],
                                               bleed=positions[BLEED_SLOT],
                                               ccv=positions[CCV_SLOT],
                                               recycle=positions[RECYCLE_SLOT]),
                                OutletEnd(coupled=m.coupled, psi=psi, k=k, line_inflow=m_p), p_s)
        settled = abs(result.p_c - p_c) <= 1e-12 * abs(p_c)
        p_c = result.p_c
        if iterations > 1 and settled:
            break
        if iteration == iterations - 1 and iterations > 1:
            return LINE_PRESSURE
    p_c, m_b, m_t, m_p, m_r = result.p_c, result.m_b, result.m_t, result.m_p, result.m_r
    if result.status != CONVERGED:
        return JUNCTION
    dx[0] = result.d_m
    if plenum:
        dx[m.plenum_state] = result.d_p
    if m.coupled and c.volume[c.outlet] < 0:  # the outlet junction's flow into the line
        first = c.downstream[c.outlet]
        ends[first, Q_I] = (x[0] - m_b) * ends[first, INV_RHO]
        ends[first, P_I] = p_c
    Y = grid.Y
    chain_rates(m, work, x, dx, x[0], m_b, m_r, st0, row, Y, full)
    torque = drive = 0.0
    if m.rotor_state >= 0:
        drive = values[0]
        f = m.feedback  # a sampled controller on the drive torque holds its command
        if f.slot == DRIVE_TORQUE_SLOT and not math.isnan(p.held[0]):
            drive = p.held[0]
        dx[m.rotor_state], torque = rotor_rate(m.rotor, x[0], speed, drive)
    if full:
        Y[row, OUT_M_C], Y[row, OUT_P_C], Y[row, OUT_P_2], Y[row, OUT_M_T] = x[0], p_c, p_2, m_t
        Y[row, OUT_M_P], Y[row, OUT_M_B], Y[row, OUT_M_R] = m_p, m_b, m_r
        Y[row, OUT_OMEGA_L] = state_of(m, c.downstream[c.outlet], st0).omega_l \
            if m.coupled else 0.0
        Y[row, OUT_SPEED], Y[row, OUT_TORQUE], Y[row, OUT_DRIVE] = speed, torque, drive
    f = m.feedback
    if f.start_time < math.inf:  # a controller overrides its valve's command
        if f.sample_time > 0.0:  # sampled: the command it holds (none before its first)
            command = p.held[0]
            active = not math.isnan(command)
            if f.filter_time_constant > 0.0:  # its anti-alias low-pass, always on
                _filter_rates(m, x, dx, work, p_c, p_2, m_t, m_b)
        else:
            signals = work.signals
            signals[0], signals[1], signals[2], signals[3], signals[4] = (x[0], p_c, p_2, m_t,
                                                                          m_b)
            feedback_errors(f, signals, p_c - g.p_ambient, work.errors)
            command, active = feedback(f, regime * m.h, x, m.first_controller_state,
                                       work.errors, dx)
        if active and f.slot >= 0:  # (a sampled law on the drive torque holds p.held)
            commands[f.slot] = command
    if full:
        for a in range(N_SLOTS):
            Y[row, OUT_POSITION + a], Y[row, OUT_COMMAND + a] = positions[a], commands[a]
        work.events[RELAY_EVENT] = (x[0] + m.relay.hysteresis if mode > 0
                                    else x[0] - m.relay.hysteresis)
    for a in range(N_SLOTS):
        if states[a] >= 0:
            _actuate(m.actuators, a, commands[a], x, dx, work.events, full)
    return OK


@njit(**INNER)
def _hold_history(grid, last, n_lines):
    """Give the constant history before the first sample that sample's outputs and end
    signals (its waves are set already): the records' stencils near t = 0 reach into it."""
    Y = grid.Y
    for r in range(last):
        for c in range(Y.shape[1]):
            if c < WAVE_I or c >= WAVE_I + 2 * n_lines:
                Y[r, c] = Y[last, c]


@njit(**INNER_INLINE)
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


@njit(**INNER_INLINE)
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


@njit(**INNER)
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
    for line in range(m.chains.n_lines):  # the wave histories' (inputs keep theirs)
        work.cursors[LINE_CURSORS + line] = max(work.cursors[LINE_CURSORS + line] - d, 0)
        work.delay_cache[line, CACHED_LAST] = -1.0  # the cached look-up indexed the old window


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
    events = kinks.live(m)
    for a in range(N_INPUTS):  # constant inputs, read once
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
            _row_to(x, grid.X, last)
        if phase == START and p.ints[K1_VALID] != 0:  # (else: the first sample's outputs)
            done = u >= u_stop
            # The rows whose stencils are complete (all of them at the very end).
            _emit(grid, p, work, record, math.inf if done and final else u - 4.0)
            if done:
                return OK
            if last + 2 >= grid.T.size:
                _slide(m, grid, p, work)
                last = p.ints[LAST]
                _row_to(x, grid.X, last)
                if last + 2 >= grid.T.size:  # the kept history fills the window
                    return GRID_FULL
            # The next end of step: the next grid point, or the next kink before it.
            nxt = math.floor(u) + 1.0
            if nxt - u < MIN_GAP:
                nxt += 1.0
            t_kink, order, source = kinks.next_kink(m, p)
            # Room in the queue for the echoes of every kink this step lands on: one call of
            # echo (n_lines echoes) at its end, and one per kink at this very sample.
            lines = m.chains.n_lines
            if not kinks.room(p, lines):
                return QUEUE_FULL
            while source >= 0 and t_kink <= u + AT_INSTANT:  # a kink at this very sample
                if source == CONTROLLER_INSTANT:  # sample; a new command is a kink here
                    action = sampler.act(m, p, grid, last, x, work, u)
                    if action == sampler.CALLER_SAMPLES:
                        return SAMPLE_DUE
                    if action == sampler.UNCHANGED:
                        t_kink, order, source = kinks.next_kink(m, p)
                        continue
                    p.ints[K1_VALID] = 0  # its right limit is evaluated again
                if not kinks.room(p, 2 * lines):
                    return QUEUE_FULL
                if grid.K[last] == 0:
                    grid.K[last] = 1
                    p.ints[KINKS] += 1
                kinks.pop(p, source)
                status = kinks.echo(m, p, u, order)
                if status != OK:
                    return status
                t_kink, order, source = kinks.next_kink(m, p)
            if p.ints[K1_VALID] == 0:
                continue
            at_kink = source >= 0 and (t_kink <= nxt or t_kink - nxt < MIN_GAP)
            target = t_kink if at_kink else nxt
            if final and target > u_stop:  # the last step ends on the end of the run
                target, at_kink = u_stop, False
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
            status = rhs(m, inputs, grid, last, u_e, regime, p, st.xs, dst, row, work, e == 3)
            if status != OK:
                return status
        if phase == START:  # the first sample's outputs (in its row) and derivative
            _copy(p.k1, st.f_new)
            kinks.accept_events(p, work.events, -1)
            p.ints[K1_VALID] = 1
            if p.ints[SAMPLES] == 0:  # the very first sample (not a command's right limit)
                _hold_history(grid, last, m.chains.n_lines)
                if sampler.start_filter(m, grid, last, work):
                    p.ints[K1_VALID] = 0  # its low-pass starts at the measurements: again
            continue
        if phase == STEP:
            crossed = kinks.crossing(m, p, work.events) if events else -1
            if crossed < 0:
                if events:
                    kinks.accept_events(p, work.events, -1)
                if source == CONTROLLER_INSTANT:  # the next START acts there (and flags
                    at_kink = False               # the sample a kink if the command changes)
                _store(grid, p, target, st.x_new, at_kink)
                if at_kink:
                    kinks.pop(p, source)
                    status = kinks.echo(m, p, target, order)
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
            kinks.hermite(x, p.k1, st.x_end, st.f_end, du * m.h, theta, st.x_h)
            phase = LOCATE
            continue
        if phase == LOCATE:
            f = work.events[crossed]
            iterations += 1
            if f != 0.0 and iterations < 100:
                lo, hi, f_lo, f_hi, side, nxt = kinks.illinois(lo, hi, f_lo, f_hi, side, theta, f,
                                                          p.events[crossed] < 0.0)
                if hi - lo > 1e-13:
                    theta = nxt
                    kinks.hermite(x, p.k1, st.x_end, st.f_end, du * m.h, theta, st.x_h)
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
        kinks.accept_events(p, work.events, crossed if crossed > 0 else -1)
        _store(grid, p, target, st.x_new, True)
        status = kinks.echo(m, p, target, 1)
        if status != OK:
            return status
        _copy(p.k1, st.f_new)
        phase = START
