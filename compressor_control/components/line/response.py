"""A line's responses: alone in time with its delays exact (:meth:`TransmissionLine.simulate`),
and the exact two-port of a uniform line (the paper's Eq. 8) in frequency.

In time: the classical Runge–Kutta method (RK4) on the line's filter states, with the step
h = τ/N so that the delayed waves at a step's ends are samples of the history; at its
midpoint they are taken by cubic (four-point Lagrange) interpolation, fourth order like the
method. The law is the compiled :func:`~.law.line_body`, the one the coupled simulator
steps. In frequency: Eq. 8 with the F(s) of a friction law (:func:`exact_two_port`).
"""

import math

import control as ct
import numpy as np
from numba import njit
from scipy.optimize import minimize_scalar

from ... import _checks
from ..._jit import ALLOCATING, INNER
from ...errors import ConvergenceError, ParameterError
from ..friction import LinearFriction
from .friction_fit import friction_factor
from .law import line_body


@njit(**INNER)
def _delayed(history, k):
    """The wave at (half-)step ``k`` (in half steps) of ``history`` (full steps; constant
    before 0)."""
    if k % 2 == 0:
        return history[max(k // 2, 0)]
    m = (k - 1) // 2  # between steps m and m + 1: Lagrange weights at the midpoint
    a, b = history[max(m - 1, 0)], history[max(m, 0)]
    c, d = history[max(m + 1, 0)], history[max(m + 2, 0)]
    return (-a + 9.0 * b + 9.0 * c - d) / 16.0


@njit(**ALLOCATING)
def _march(st, n_delay, h, q_i, p_j, x, c_i, c_j, p_i, q_j):
    """Step the filter states ``x`` over ``q_i.size // 2`` steps; ``q_i`` and ``p_j`` are the
    inputs at every half step; fills the outputs and the waves at every step (``c_i[0]`` and
    ``c_j[0]`` hold the steady waves on entry)."""
    n_steps = q_i.size // 2
    k1, k2, k3, k4, trial = (np.zeros(x.size), np.zeros(x.size), np.zeros(x.size),
                             np.zeros(x.size), np.zeros(x.size))
    for n in range(n_steps + 1):
        half = 2 * n
        past = half - 2 * n_delay  # the delayed time, in half steps
        y = line_body(st, x, q_i[half], p_j[half], _delayed(c_j, past), _delayed(c_i, past), k1)
        p_i[n], q_j[n], c_i[n], c_j[n] = y
        if n == n_steps:
            break
        for k_in, k_out, weight, offset in ((k1, k2, 0.5, 1), (k2, k3, 0.5, 1),
                                            (k3, k4, 1.0, 2)):
            for i in range(x.size):
                trial[i] = x[i] + weight * h * k_in[i]
            line_body(st, trial, q_i[half + offset], p_j[half + offset],
                      _delayed(c_j, past + offset), _delayed(c_i, past + offset), k_out)
        for i in range(x.size):
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return x


def _samples(name, value, times, timepts, t_final):
    """An input as its values at ``times``: a constant, a function of time, or an array at
    ``timepts`` (piecewise linear)."""
    if callable(value):
        samples = np.array([float(value(t)) for t in times])
    elif np.ndim(value) == 0:
        samples = np.full(times.size, _checks.real(name, value))
    else:
        if timepts is None:
            raise ParameterError(name, "samples need their times: give T (an array of times "
                                 "in s) as t_final, or a constant or a function of time")
        values = _checks.numbers_array(name, value)
        if values.shape != timepts.shape:
            raise ParameterError(name, f"has {values.size} samples for {timepts.size} times")
        if t_final > timepts[-1] * (1 + 1e-12):
            raise ParameterError("timepts", f"end at {timepts[-1]:g} s, before t_final")
        samples = np.interp(times, timepts, values)
    if not np.all(np.isfinite(samples)):
        raise ParameterError(name, "must be finite at every time")
    return samples


def line_response(line, t_final, q_i, p_j, *, timepts=None, steps_per_delay=64):
    """:meth:`TransmissionLine.simulate` (see there)."""
    T = _checks.time_grid("t_final", t_final)
    if T is not None:
        if timepts is not None:
            raise ParameterError("timepts", "give the times T as t_final, not timepts too")
        t_final, timepts = float(T[-1]), T
    t_final = _checks.positive("t_final", t_final)
    n_delay = _checks.integer("steps_per_delay", steps_per_delay, 4)
    if n_delay < line.min_steps_per_delay:
        raise ParameterError("steps_per_delay", f"{n_delay} steps per delay leave the line's "
                             f"fastest filter unstable: at least {line.min_steps_per_delay}")
    if timepts is not None:
        timepts = _checks.numbers_array("timepts", timepts)
        if timepts.ndim != 1 or timepts.size < 2 or not np.all(np.diff(timepts) > 0):
            raise ParameterError("timepts", "must be increasing times, at least two")
    h = line.tau / n_delay
    n_steps = math.ceil(t_final / h - 1e-9)
    # half-step times and inputs, four waves and the outputs: about 80 bytes a step
    _checks.within_memory("t_final", 80.0 * n_steps, f"{n_steps:.3g} steps of the line")
    halves = 0.5 * h * np.arange(2 * n_steps + 1)
    q = _samples("q_i", q_i, halves, timepts, t_final)
    p = _samples("p_j", p_j, halves, timepts, t_final)
    x, c_i0, c_j0, _ = line.steady_state(q[0], p[0])
    waves = np.zeros((4, n_steps + 1))
    waves[0, 0], waves[1, 0] = c_i0, c_j0
    x = _march(line.state, n_delay, h, q, p, np.array(x), waves[0], waves[1], waves[2],
               waves[3])
    time, outputs, inputs = halves[::2], waves[2:], np.vstack([q[::2], p[::2]])
    if T is not None:  # reported at T, as simulate reports (linear between the steps)
        outputs = np.array([np.interp(T, time, row) for row in outputs])
        inputs = np.vstack([_samples("q_i", q_i, T, T, t_final),
                            _samples("p_j", p_j, T, T, t_final)])
        time = T
    return ct.TimeResponseData(time, outputs, inputs=inputs, output_labels=["p_i", "q_j"],
                               input_labels=["q_i", "p_j"], sysname="line",
                               params={"step": h})


def resonances(line, count, model):
    """:meth:`TransmissionLine.resonances` (see there)."""
    count = _checks.integer("count", count, 1)
    _checks.choice("model", model, {"krus", "exact"})
    if 800 * count + 401 > _checks.MAX_FREQUENCIES:  # the search grid's points
        raise ParameterError("count", f"{count} peaks need more grid points than "
                             f"MAX_FREQUENCIES = {_checks.MAX_FREQUENCIES:.0e}")
    omega = np.linspace(0.0, (2 * count + 1) * np.pi / line.tau, 800 * count + 401)
    mag = np.abs(line.input_impedance(omega, model))
    peaks = np.flatnonzero((mag[1:-1] > mag[:-2]) & (mag[1:-1] >= mag[2:])) + 1
    if peaks.size < count:
        raise ConvergenceError(
            f"count: only {peaks.size} impedance peaks below {omega[-1]:.4g} rad/s")
    found = []
    for k in peaks[:count]:
        result = minimize_scalar(
            lambda w: 1.0 / abs(line.input_impedance([w], model)[0]),
            bounds=(omega[k - 1], omega[k + 1]), method="bounded",
            options={"xatol": 1e-10 * omega[k]})
        found.append(result.x)
    return np.array(found)


def exact_two_port(line, omega, friction=None):
    """Eq. 8 solved for (p_i, q_j): [[Zc tanh Γ, 1/cosh Γ], [-1/cosh Γ, tanh Γ/Zc]], with
    Γ = τ s √F and Zc = Z0 √F, as a complex array of shape (2, 2, len(omega)).

    Parameters
    ----------
    line : TransmissionLine
        The line (L, A, ρ, Z0, τ; its own friction law or resistance by default).
    omega : numpy.ndarray
        Angular frequencies in rad/s, >= 0 (at 0 the DC gain [[R, 1], [-1, 0]]).
    friction : LinearFriction, ZielkeFriction or VardyBrownFriction, optional
        The law whose F(s) to take instead of the line's.
    """
    law = friction or line.friction or LinearFriction(line.resistance)
    resp = np.empty((2, 2, omega.size), dtype=complex)
    s = 1j * omega[omega > 0]
    f, resistance = friction_factor(law, s, length=line.length, area=line.area,
                                    density=line.density, z0=line.Z0, tau=line.tau)
    resp[:, :, omega == 0] = np.array([[resistance, 1.0], [-1.0, 0.0]])[:, :, None]
    sqrt_f = np.sqrt(f)
    gamma = line.tau * s * sqrt_f
    zc = line.Z0 * sqrt_f
    tanh, sech = np.tanh(gamma), 1.0 / np.cosh(gamma)
    resp[:, :, omega > 0] = np.array([[zc * tanh, sech], [-sech, tanh / zc]])
    return resp
