"""A sampled controller in the kernel: its clock, its samples and its held command.

A sampled controller (:class:`~compressor_control.components.feedback.FeedbackLaw` with
``sample_time`` > 0) samples its measurements at t_k = start_time + k T and its command
u[k] reaches the valve at t_k + computation_delay, held until the next one (zero-order
hold). Those instants are steps' ends (:func:`next_instant`, a source of
:func:`~compressor_control.simulation.kinks.next_kink`); at each the kernel calls
:func:`act`, which samples the left limits (the outputs before the command changes there)
and applies the commands due. A new command is a kink: the kernel flags it, echoes it and
evaluates the right limit again. The controller's state, its commands on their way and the
held command live in :class:`~compressor_control.simulation.structures.Progress` (a run
resumes).
"""

import math
import numbers

from numba import njit

from .._jit import INNER, INNER_INLINE
from ..components.feedback import measured, sample, sensed
from ..errors import ParameterError
from ..signals import OUT_M_B, OUT_M_T, OUT_P_2, OUT_P_C, SIMULATION_OUTPUTS
from .structures import APPLIED, LAST, SAMPLED

#: Instants this close (step units) to a step's end are at it.
AT_INSTANT = 1e-9
#: What act() did: nothing new held, a new command held, or a sample for the caller to take.
UNCHANGED, CHANGED, CALLER_SAMPLES = 0, 1, 2


@njit(**INNER_INLINE)
def is_sampled(m):
    """Whether the system has a sampled controller."""
    return m.feedback.sample_time > 0.0 and m.feedback.start_time < math.inf


@njit(**INNER_INLINE)
def _sample_instant(m, k):
    """Sample k's time in step units."""
    f = m.feedback
    return (f.start_time + k * f.sample_time) / m.h


@njit(**INNER_INLINE)
def next_instant(m, p):
    """The next sample or command instant in step units (inf: none)."""
    if not is_sampled(m):
        return math.inf
    t = _sample_instant(m, p.ints[SAMPLED])
    if p.ints[APPLIED] < p.ints[SAMPLED]:
        t = min(t, _sample_instant(m, p.ints[APPLIED]) + m.feedback.computation_delay / m.h)
    return t


@njit(**INNER_INLINE)
def _measure(m, grid, row, m_c, work, out):
    """The controller's measurements from the compressor flow ``m_c`` and the outputs in
    sample row ``row``."""
    Y, signals = grid.Y, work.signals
    signals[0], signals[1], signals[2] = m_c, Y[row, OUT_P_C], Y[row, OUT_P_2]
    signals[3], signals[4] = Y[row, OUT_M_T], Y[row, OUT_M_B]
    measured(m.feedback, signals, Y[row, OUT_P_C] - m.greitzer.p_ambient, out)


@njit(**INNER)
def start_filter(m, grid, last, work):
    """Start an anti-alias low-pass's states at the measurements of the first sample (as if
    the sensor had been on for ever); returns whether they changed (then the first sample
    is evaluated again)."""
    f = m.feedback
    if not (is_sampled(m) and f.filter_time_constant > 0.0):
        return False
    values = work.errors
    X = grid.X
    for j in range(f.measurements.size):  # (the row's outputs do not depend on them)
        values[j] = 0.0
    _measure(m, grid, last, X[last, 0], work, values)
    changed = False
    for j in range(f.measurements.size):
        i = m.first_controller_state + j
        changed = changed or X[last, i] != values[j]
        for r in range(last + 1):  # the constant history before the first sample too
            X[r, i] = values[j]
    return changed


@njit(**INNER)
def act(m, p, grid, row, x, work, u):
    """At step time u: take the samples due (the measurements from state ``x`` and the
    outputs in sample row ``row``, evaluated with the command held so far) and apply the
    commands due. Returns CHANGED if the held command changed, else UNCHANGED; an external
    law's sample is left to the caller (CALLER_SAMPLES, before any command is applied)."""
    f = m.feedback
    ring = p.pending.size
    while _sample_instant(m, p.ints[SAMPLED]) <= u + AT_INSTANT:
        if f.external:
            return CALLER_SAMPLES
        values = work.errors  # the measurements, then (in place) the errors seen
        if f.filter_time_constant > 0.0:  # through the anti-alias low-pass: its states
            for j in range(f.measurements.size):
                values[j] = x[m.first_controller_state + j]
        else:
            _measure(m, grid, row, x[0], work, values)
        sensed(f, p.ints[SAMPLED], values, work.errors)
        p.pending[p.ints[SAMPLED] % ring] = sample(f, p.discrete, work.scratch, work.errors)
        p.ints[SAMPLED] += 1
    changed = UNCHANGED
    delay = f.computation_delay / m.h
    while (p.ints[APPLIED] < p.ints[SAMPLED]
           and _sample_instant(m, p.ints[APPLIED]) + delay <= u + AT_INSTANT):
        command = p.pending[p.ints[APPLIED] % ring]
        if command != p.held[0]:
            changed = CHANGED
        p.held[0] = command
        p.ints[APPLIED] += 1
    return changed


def queue_command(law, progress, command):
    """The caller's command for the sample the kernel stopped at (SAMPLE_DUE); returns that
    sample's time in s."""
    k = int(progress.ints[SAMPLED])
    progress.pending[k % progress.pending.size] = command
    progress.ints[SAMPLED] = k + 1
    return law.start_time + k * law.sample_time


def due_sample_time(law, progress):
    """The time in s of the sample the kernel stopped at (SAMPLE_DUE)."""
    return law.start_time + int(progress.ints[SAMPLED]) * law.sample_time


def ring_size(law) -> int:
    """The pending commands a sampled controller's ring must hold: those of the samples
    within one computation delay, and one."""
    if law is None or law.sample_time <= 0.0:
        return 1
    return int(law.computation_delay // law.sample_time) + 2


def caller(controller, law):
    """The kernel's callback at each sample of a controller computed in Python (a
    :class:`~compressor_control.surge_control.SampledController`): its ``update(t, outputs)``
    with the outputs at the sample instant (left limits) by name; None for the others."""
    if law is None or not law.external:
        return None
    controller.reset()

    def on_sample(grid, state):
        last = state.ints[LAST]
        row = grid.Y[last]
        outputs = {name: float(row[k]) for k, name in enumerate(SIMULATION_OUTPUTS)}
        t = due_sample_time(law, state)
        command = controller.update(t, outputs)
        if not (isinstance(command, numbers.Real) and math.isfinite(command)):
            raise ParameterError("controller", f"update() returned {command!r} at t = {t:g} "
                                 "s: it must return a finite valve command")
        queue_command(law, state, float(command))

    return on_sample
