"""Kinks and events of the simulation: where the steps must end.

A kink is an instant where a derivative of the solution jumps. Those known before the run
(the start from a given state, declared input corners, the controller's start) and their
echoes τ later are queued and stepped onto (:func:`next_kink`); events — relay switches,
actuator saturation and rate limits — are detected as sign changes of their switching
functions over a step (:func:`crossing`) and located on the step's cubic Hermite interpolant
by Illinois iteration (:func:`hermite`, :func:`illinois`). Used by
:mod:`~compressor_control.simulation.kernel`; the Hermite interpolant (and its slope) is also
the dense output of :mod:`~compressor_control.simulation.delay_response`.
"""

import math

from numba import njit

from .._jit import INNER, INNER_INLINE
from . import sampler
from .structures import (
    CONTROLLER_INSTANT,
    DECLARED,
    DECLARED_KINK,
    ECHO,
    EVENTS_PER_SLOT,
    HEAD,
    MAX_KINK_ORDER,
    N_EVENTS,
    N_SLOTS,
    NO_KINK,
    OK,
    RELAY_EVENT,
    TAIL,
    TOO_MANY_KINKS,
)


@njit(**INNER_INLINE)
def hermite(x0, f0, x1, f1, h, theta, out):
    """Cubic Hermite interpolant of a step (values and derivatives at both ends) at θ."""
    t2, t3 = theta * theta, theta * theta * theta
    a, b = 2 * t3 - 3 * t2 + 1, t3 - 2 * t2 + theta
    c, d = -2 * t3 + 3 * t2, t3 - t2
    for i in range(x0.size):
        out[i] = a * x0[i] + b * h * f0[i] + c * x1[i] + d * h * f1[i]


@njit(**INNER_INLINE)
def hermite_slope(x0, f0, x1, f1, h, theta, out):
    """The time derivative of :func:`hermite`'s interpolant at θ."""
    t2 = theta * theta
    a, b = (6 * t2 - 6 * theta) / h, 3 * t2 - 4 * theta + 1
    c, d = (-6 * t2 + 6 * theta) / h, 3 * t2 - 2 * theta
    for i in range(x0.size):
        out[i] = a * x0[i] + b * f0[i] + c * x1[i] + d * f1[i]


@njit(**INNER_INLINE)
def watched(m, j):
    """Whether event function j is live: the relay's, or one of a dynamic actuator's."""
    if j == RELAY_EVENT:
        return m.relay.enabled
    return m.actuators.state[(j - RELAY_EVENT - 1) // EVENTS_PER_SLOT] >= 0


@njit(**INNER_INLINE)
def live(m):
    """Whether any event function is watched (the relay, or a dynamic actuator)."""
    if m.relay.enabled:
        return True
    for a in range(N_SLOTS):
        if m.actuators.state[a] >= 0:
            return True
    return False


@njit(**INNER)
def crossing(m, p, events):
    """The first live event function to change side at a tentative step end (-1: none)."""
    for j in range(N_EVENTS):
        if watched(m, j) and p.signs[j] != 0.0 and p.signs[j] * events[j] < 0.0:
            return j
    return -1


@njit(**INNER)
def illinois(lo, hi, f_lo, f_hi, side, theta, f, rising):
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


@njit(**INNER)
def echo(m, p, u, order):
    """Queue the echoes of a kink of ``order`` at u, a delay later for each line (while they
    matter): a single line without a low-pass carries a jump for ever; otherwise each pass
    smooths it by one order (through several lines, a jump is followed for three passes)."""
    c = m.chains
    for line in range(c.n_lines):
        lasting = c.n_lines == 1 and math.isinf(c.states[0].omega_l) and not m.relay.enabled
        status = _queue(p, u + c.delay[line], order if lasting else order + 1)
        if status != OK:
            return status
    return OK


@njit(**INNER_INLINE)
def room(p, n):
    """Whether the echo queue takes ``n`` more echoes (compacted first if need be). The
    kernel asks before every kink it echoes and returns QUEUE_FULL if not, so that the
    caller grows the queue: any number of pending echoes fits."""
    tail = p.ints[TAIL]
    if tail + n <= p.fifo_time.size:
        return True
    head = p.ints[HEAD]
    for i in range(head, tail):
        p.fifo_time[i - head] = p.fifo_time[i]
        p.fifo_order[i - head] = p.fifo_order[i]
    p.ints[HEAD], p.ints[TAIL] = 0, tail - head
    return tail - head + n <= p.fifo_time.size


@njit(**INNER)
def _queue(p, t, order):
    """Insert an echo at step time t into the queue, kept sorted by time."""
    if order > MAX_KINK_ORDER:
        return OK
    tail = p.ints[TAIL]
    if tail >= p.fifo_time.size:  # (the kernel asked for room: a guard, not a path)
        return TOO_MANY_KINKS
    i = tail  # the queue is sorted: shift the later echoes up by one
    while i > p.ints[HEAD] and p.fifo_time[i - 1] > t:
        p.fifo_time[i] = p.fifo_time[i - 1]
        p.fifo_order[i] = p.fifo_order[i - 1]
        i -= 1
    p.fifo_time[i] = t
    p.fifo_order[i] = order
    p.ints[TAIL] = tail + 1
    return OK


@njit(**INNER_INLINE)
def next_kink(m, p):
    """(time, order, source) of the next step end that is or may be a kink: a declared
    kink, an echo or a sampled controller's instant (which wins a tie: the others at the
    same time are taken at the sample it ends on), or (inf, 0, NO_KINK)."""
    t, order, source = math.inf, 0, NO_KINK
    d = p.ints[DECLARED]
    if d < p.declared_time.size:
        t, order, source = p.declared_time[d], p.declared_order[d], DECLARED_KINK
    head = p.ints[HEAD]
    if head < p.ints[TAIL] and p.fifo_time[head] < t:
        t, order, source = p.fifo_time[head], p.fifo_order[head], ECHO
    instant = sampler.next_instant(m, p)
    if instant <= t:
        t, order, source = instant, 1, CONTROLLER_INSTANT  # a new command: a jump in the
    return t, order, source                               # actuator's rate


@njit(**INNER_INLINE)
def pop(p, source):
    """Take a declared kink or an echo off its list (a controller's instants are taken by
    sampler.act)."""
    if source == DECLARED_KINK:
        p.ints[DECLARED] += 1
    elif source == ECHO:
        p.ints[HEAD] += 1


@njit(**INNER)
def accept_events(p, events, crossed):
    """Record the event functions at a new sample; ``crossed`` has just changed side."""
    for j in range(events.size):
        p.events[j] = events[j]
        if j == crossed:
            p.signs[j] = -p.signs[j]
        elif events[j] != 0.0:
            p.signs[j] = 1.0 if events[j] > 0.0 else -1.0
