"""The linear feedback law u = bias + C x + D e, dx/dt = A x + B e, with anti-windup; sampled,
x[k+1] = A x[k] + B e[k] at the sample instants and u held between them (zero-order hold).

Compiled once; the simulator's kernel and the python-control block of
:meth:`~compressor_control.surge_control.FeedbackController.io_system` call it.
:class:`~compressor_control.surge_control.FeedbackController` fills a :class:`FeedbackLaw`.
The errors e are the measured signals (named in
:data:`compressor_control.signals.MEASUREMENTS`) less their set-points; the measurement
``scl_deviation`` is ṁ_SCL(Δp_c) - ṁ_c, the distance of the compressor flow from a surge
control line tabulated as (Δp_c, ṁ_SCL).
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .._jit import INLINE, INNER_INLINE, LAW
from ..signals import SCL_DEVIATION


class FeedbackLaw(NamedTuple):
    """A controller's parameters as the compiled law takes them (SI units)."""

    start_time: float        #: s; before it the valve follows its open-loop command
    slot: int                #: actuator slot of the valve commanded (signals.VALVE_INPUTS)
    bias: float              #: command at zero error
    anti_windup: bool        #: stop integrating while saturated and pushing further
    sample_time: float       #: s; 0 for a continuous controller, else the sample period
    computation_delay: float  #: s from a sample to its command reaching the valve
    external: bool           #: sampled by the caller (a controller in Python): the kernel
    #                          stops at each sample instant and is handed the command
    filter_time_constant: float  #: s of a sampled controller's anti-alias low-pass (0: none)
    A: np.ndarray            #: continuous: dx/dt = A x + B e; sampled: x[k+1] = A x[k] + B e[k]
    B: np.ndarray
    C: np.ndarray            #: shape (1, n)
    D: np.ndarray            #: shape (1, m)
    measurements: np.ndarray  #: int codes into signals.MEASUREMENTS, one per input
    setpoint: np.ndarray
    quantum: np.ndarray       #: sampled: each measurement's resolution (0: none), SI units
    noise: np.ndarray         #: sampled: sensor noise added at sample k, (samples, inputs)
    scl_pressure: np.ndarray  #: surge control line: Δp_c in Pa, increasing
    scl_flow: np.ndarray      #: ... and ṁ_SCL in kg/s


def no_feedback() -> FeedbackLaw:
    """The law of a system without a controller (never active)."""
    return control_line_law(np.array([0.0, 1.0]), np.zeros(2))


def control_line_law(pressure_rise, flow) -> FeedbackLaw:
    """A law that is never active and carries only a surge control line (Δp_c in Pa,
    increasing; ṁ_SCL in kg/s): for its compiled look-up."""
    return FeedbackLaw(start_time=math.inf, slot=0, bias=0.0, anti_windup=False,
                       sample_time=0.0, computation_delay=0.0, external=False,
                       filter_time_constant=0.0, A=np.zeros((0, 0)),
                       B=np.zeros((0, 1)), C=np.zeros((1, 0)), D=np.zeros((1, 1)),
                       measurements=np.zeros(1, dtype=np.int64), setpoint=np.zeros(1),
                       quantum=np.zeros(1), noise=np.zeros((0, 1)),
                       scl_pressure=np.ascontiguousarray(pressure_rise, dtype=float),
                       scl_flow=np.ascontiguousarray(flow, dtype=float))


@njit(**INNER_INLINE)
def control_line_flow(f, pressure_rise):
    """ṁ_SCL in kg/s at the compressor pressure rise ``pressure_rise`` (Pa): linear in the
    table, constant beyond its ends."""
    xs, ys = f.scl_pressure, f.scl_flow
    n = xs.size
    if pressure_rise <= xs[0]:
        return ys[0]
    if pressure_rise >= xs[n - 1]:
        return ys[n - 1]
    lo, hi = 0, n - 1  # bisection: xs[lo] <= Δp < xs[hi]
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xs[mid] <= pressure_rise:
            lo = mid
        else:
            hi = mid
    k = lo
    s = (pressure_rise - xs[k]) / (xs[k + 1] - xs[k])
    return ys[k] + s * (ys[k + 1] - ys[k])


@njit(**INLINE)
def measured(f, signals, pressure_rise, out):
    """Fill ``out`` with the controller's measurements; ``signals`` in MEASUREMENTS order
    (its ``scl_deviation`` entry is computed here from Δp_c = ``pressure_rise``)."""
    for j in range(f.measurements.size):
        code = f.measurements[j]
        if code == SCL_DEVIATION:
            out[j] = control_line_flow(f, pressure_rise) - signals[0]
        else:
            out[j] = signals[code]


@njit(**INLINE)
def feedback_errors(f, signals, pressure_rise, errors):
    """Fill ``errors`` with measurement minus set-point (see :func:`measured`)."""
    measured(f, signals, pressure_rise, errors)
    for j in range(f.measurements.size):
        errors[j] -= f.setpoint[j]


@njit(**INNER_INLINE)
def sensed(f, k, values, errors):
    """The errors a sampled controller sees at sample k from the measurements ``values``:
    plus its sensor noise, rounded to its resolution, less the set-points."""
    for j in range(f.measurements.size):
        value = values[j]
        if k < f.noise.shape[0]:
            value += f.noise[k, j]
        q = f.quantum[j]
        if q > 0.0:
            value = math.floor(value / q + 0.5) * q
        errors[j] = value - f.setpoint[j]


@njit(**INLINE)
def _output(f, x, first, errors):
    """u = bias + C x + D e, the controller's state ``x[first:]``."""
    u = f.bias
    for i in range(f.A.shape[0]):
        u += f.C[0, i] * x[first + i]
    for j in range(errors.size):
        u += f.D[0, j] * errors[j]
    return u


@njit(**INNER_INLINE)
def _state_row(f, x, first, errors, i):
    """Row i of A x + B e (the state's rate, or its next sample)."""
    d = 0.0
    for m in range(f.A.shape[0]):
        d += f.A[i, m] * x[first + m]
    for j in range(errors.size):
        d += f.B[i, j] * errors[j]
    return d


@njit(**INNER_INLINE)
def _winding_up(f, u, push):
    """Anti-windup: the command is beyond the travel [0, 1] and ``push`` drives it further."""
    return f.anti_windup and ((u > 1.0 and push > 0.0) or (u < 0.0 and push < 0.0))


@njit(**INLINE)
def feedback(f, t, x, first, errors, dx):
    """(command, active): the controller's output and, into ``dx[first:]``, its state rates.

    Inactive before ``start_time`` (states frozen). Anti-windup by clamping: while the
    command is beyond the travel [0, 1] and the integration pushes it further, the states
    stop.
    """
    n = f.A.shape[0]
    active = t >= f.start_time
    u = _output(f, x, first, errors)
    push = 0.0
    for i in range(n):
        dx[first + i] = _state_row(f, x, first, errors, i) if active else 0.0
        push += f.C[0, i] * dx[first + i]
    if _winding_up(f, u, push):
        for i in range(n):
            dx[first + i] = 0.0
    return u, active


@njit(**INLINE)
def sample(f, state, scratch, errors):
    """A sampled controller at a sample instant: returns its command u[k] = bias + C x[k] +
    D e[k] and advances ``state`` in place to x[k+1] = A x[k] + B e[k] (``scratch``: n
    floats). Anti-windup by conditional update: while the command is beyond the travel
    [0, 1] and the update pushes it further, the state is kept."""
    n = f.A.shape[0]
    u = _output(f, state, 0, errors)
    push = 0.0
    for i in range(n):
        scratch[i] = _state_row(f, state, 0, errors, i)
        push += f.C[0, i] * (scratch[i] - state[i])
    if not _winding_up(f, u, push):
        for i in range(n):
            state[i] = scratch[i]
    return u


@njit(**LAW)
def _control_line_flows(f, pressure_rise, out):
    for i in range(pressure_rise.size):
        out[i] = control_line_flow(f, pressure_rise[i])
