"""Exact-delay time simulation of a :class:`~compressor_control.CompressionSystem`.

Method
------
A fixed step h = τ/N (N >= 8 steps per delay, h <= ``max_step``) and the
classical Runge–Kutta method for the Greitzer states and the line's filter
states (the two first-order sections of G and the state of H at each end),
as transmission-line codes do: the waves leaving each end,
c_i = p_i + Z0 q_i and c_j = p_j + Z0 q_j, are stored at every step and read
back τ later — exactly at full steps, by cubic Lagrange interpolation at the
Runge–Kutta half steps (and at any τ(t) when the line follows the pressure).
No Padé approximation enters. Outputs are resampled from the step grid to
``output_rate`` by cubic Lagrange interpolation.

The kernel is compiled with numba (``compressor_control._kernel``); see
``docs/performance.md`` for the measured speed-up that justifies the dependency.

Paper §4 variants
-----------------
``pressure_dependent=True`` makes ρ0, c0 — and with them Z0, τ, R and the
ω's — functions of the momentary p_c(t) (isentropic from the line's reference
state, R ∝ ρ^{3/4}; see :meth:`TransmissionLine.at_pressure`).
``switched_cutoff=SwitchedCutoff(positive=1.4, negative=4.0)`` switches
ω_l·τ between two values by the sign of the line flow, through a relay with
hysteresis.
"""

import math
import sys
from dataclasses import replace

import control as ct
import numpy as np

from .. import _checks
from ..components.actuators import VALVE_INPUTS
from ..components.line import SwitchedCutoff
from ..components.valves import IECValve, SquareRootThrottle
from ..errors import ConvergenceError, ParameterError
from ..model.system import CompressionSystem, OperatingPoint
from . import kernel as _kernel

__all__ = ["simulate"]

OUTPUTS = ["m_c", "p_c", "p_2", "m_t", "m_p", "omega_l", "m_b"]
LINE_STATES = ["G_ji_lowpass", "G_ji_leadlag", "H_i", "G_ij_lowpass", "G_ij_leadlag", "H_j"]
_STATUS = {
    _kernel.NONFINITE: "the state became non-finite",
    _kernel.BAD_PRESSURE: "the plenum pressure p_2 fell to zero or below",
    _kernel.SHORT_DELAY: "the line's delay fell below 4 steps (lower max_step)",
}


def simulate(system: CompressionSystem, t_final, speed, throttle_opening, *, bleed_opening=0.0,
             ccv_opening=1.0, controller=None, initial_state=None, output_rate=256.0,
             max_step=2e-3, pressure_dependent=False, switched_cutoff=None,
             progress=None) -> ct.TimeResponseData:
    """Time simulation of ``system`` with the line's delays exact (no Padé).

    Parameters
    ----------
    system : CompressionSystem
        The model; its throttle and bleed valve must be ``SquareRootThrottle``
        or ``IECValve``.
    t_final : float
        End time in s.
    speed, throttle_opening, bleed_opening, ccv_opening : float or callable
        Constants, or functions of time t (s) returning rev/min and openings in
        [0, 1] (the valve commands; ``bleed_opening``/``ccv_opening`` where the
        system has those valves).
    controller : FeedbackController, optional
        Feedback from measured outputs to one valve command, active from its
        ``start_time`` (see :mod:`compressor_control.surge_control`); the valve it
        drives needs an :class:`Actuator` with a lag.
    initial_state : OperatingPoint or array_like, optional
        Default: the equilibrium at the inputs' values at t = 0, with every line
        state, wave history and actuator position consistent, so no start-up
        transient appears. ``[m_c, p_2]`` starts there with the line in steady
        flow m_c.
    output_rate : float, default 256.0
        Output sampling rate in Hz (the paper's acquisition rate).
    max_step : float, default 2e-3
        Largest integration step in s; the step is τ/N, N >= 8, so that it
        divides the line's delay.
    pressure_dependent : bool, default False
        Paper §4: ρ0, c0 (and Z0, τ, R, the ω's) follow p_c(t).
    switched_cutoff : SwitchedCutoff, optional
        Paper §4: ω_l switched by the sign of the line flow, with hysteresis.
    progress : bool, optional
        Show a progress bar on stderr; default only for runs over 2e6 steps on
        a terminal.

    Returns
    -------
    control.TimeResponseData
        Outputs ``m_c`` (kg/s), ``p_c``, ``p_2`` (Pa), ``m_t`` (throttle
        flow), ``m_p`` (flow into the plenum), with a line ``omega_l``
        (rad/s), with a bleed valve ``m_b``, and ``<valve>_position`` for
        valves with a dynamic actuator; states ``m_c``, ``p_2``, the line
        filter states, actuator positions and controller states; inputs
        ``speed`` and the valve commands. ``params`` records the step.
    """
    t_final = _checks.positive("t_final", t_final)
    output_rate = _checks.positive("output_rate", output_rate)
    max_step = _checks.positive("max_step", max_step)
    if switched_cutoff is not None and not isinstance(switched_cutoff, SwitchedCutoff):
        raise ParameterError("switched_cutoff", "must be a SwitchedCutoff or None")
    coupled = system.pipeline is not None
    if (pressure_dependent or switched_cutoff is not None) and not coupled:
        raise ParameterError("pressure_dependent" if pressure_dependent else "switched_cutoff",
                             "needs a system with a pipeline")
    if coupled:
        steps_per_delay = max(8, math.ceil(system.pipeline.tau / max_step))
        h = system.pipeline.tau / steps_per_delay
    else:
        steps_per_delay, h = 0, max_step
    n_steps = math.ceil(t_final / h - 1e-9)
    t_half = 0.5 * h * np.arange(2 * n_steps + 1)
    speeds = _sample("speed", speed, t_half)
    if np.any(speeds <= 0):
        raise ParameterError("speed", "must be > 0 rev/min")
    commands = {"throttle_opening": throttle_opening, "bleed_opening": bleed_opening,
                "ccv_opening": ccv_opening}
    for name in ("bleed_opening", "ccv_opening"):
        default = 0.0 if name == "bleed_opening" else 1.0
        if name not in system.valve_inputs and (callable(commands[name])
                                                or commands[name] != default):
            raise ParameterError(name, "the system has no such valve")
    sched = np.vstack([_sample(name, commands[name], t_half) for name in VALVE_INPUTS])
    for name, row in zip(VALVE_INPUTS, sched, strict=True):
        if np.any((row < 0) | (row > 1)):
            raise ParameterError(name, "must lie in [0, 1]")
    weights = _weights(system, speeds)
    op, x0_greitzer = _initial(system, initial_state, float(speeds[0]), sched[:, 0],
                               pressure_dependent)
    line = system.pipeline
    if coupled and pressure_dependent:
        line = line.at_pressure(op.p_c, gamma=system.gas.gamma)
    act, n_state = _actuator_layout(system, 8 if coupled else 2)
    spec = _controller_arrays(system, controller, act)
    X = np.zeros((n_steps + 1, n_state + spec[1].shape[0]))
    OUT = np.zeros((n_steps + 1, _kernel.N_OUT))
    offset = 2 * steps_per_delay + 8 if coupled else 2
    hist_i = np.zeros(offset + n_steps + 1)
    hist_j = np.zeros(offset + n_steps + 1)
    X[0, :2] = x0_greitzer
    OUT[0, :3] = x0_greitzer[0], x0_greitzer[1], x0_greitzer[1]
    if coupled:  # line states and the whole wave history at their steady values
        X[0, 2:8], c_i, c_j, p_c = _line_steady_state(line, x0_greitzer[0] - op.m_bleed,
                                                      x0_greitzer[1])
        hist_i[: offset + 1], hist_j[: offset + 1] = c_i, c_j
        OUT[0, 1] = p_c
    for a in range(3):
        if act[a, 0] >= 0:
            X[0, int(act[a, 0])] = sched[a, 0]
    lp, wl_tau = _line_vector(system, pressure_dependent)
    switch = np.zeros(4)
    if switched_cutoff is not None:
        switch[:] = (switched_cutoff.positive, switched_cutoff.negative,
                     switched_cutoff.hysteresis, 1.0)
        wl_tau = switched_cutoff.positive if x0_greitzer[0] >= 0 else switched_cutoff.negative
    has_lowpass = bool(math.isfinite(wl_tau) or switched_cutoff is not None)
    mode = np.array([1 if x0_greitzer[0] >= 0 else -1])
    g = np.array([system.duct_area / system.duct_length,
                  system.sound_speed**2 / system.plenum_volume, system.p_ambient])
    varying = np.ptp(speeds) > 0
    model = (g, _map_arrays(system), _valve_rows(system),
             0.0 if system.close_coupled_valve is None else system.close_coupled_valve.gain,
             lp, wl_tau, has_lowpass, coupled, switch, mode, act, *spec, n_state)
    # Constant inputs are passed as length-1 arrays; all contiguous, so that the kernel is
    # compiled for one signature only.
    _run(n_steps, h, X, OUT, hist_i, hist_j, offset,
         np.ascontiguousarray(speeds if varying else speeds[:1]),
         np.ascontiguousarray(weights if varying else weights[:1]),
         np.ascontiguousarray(sched if np.ptp(sched, axis=1).any() else sched[:, :1]), model,
         progress)
    return _response(system, X, OUT, h, t_final, output_rate, speeds, sched, coupled,
                     steps_per_delay, act, spec[1].shape[0])


def _actuator_layout(system, first):
    """Kernel actuator rows [state index or -1, T, opening rate, closing rate] per valve slot.

    Dynamic actuators of the system's valves get consecutive states from ``first``;
    returns the rows and the index after the last actuator state.
    """
    act = np.full((3, 4), -1.0)
    n_state = first
    for a, name in enumerate(VALVE_INPUTS):
        actuator = system.actuator(name)
        act[a, 1:] = (actuator.time_constant, actuator.opening_rate, actuator.closing_rate)
        if name in system.valve_inputs and actuator.is_dynamic:
            act[a, 0] = n_state
            n_state += 1
    return act, n_state


def _sample(name, value, t):
    """A constant or a function of time, sampled at ``t`` as a float array."""
    if callable(value):
        try:
            samples = np.asarray(value(t), dtype=float)
        except (TypeError, ValueError):
            samples = None
        if samples is None or samples.shape != t.shape:
            samples = np.array([float(value(ti)) for ti in t])
    else:
        samples = np.full(t.shape, _checks.real(name, value))
    if not np.all(np.isfinite(samples)):
        raise ParameterError(name, "must be finite at every time")
    return samples


def _weights(system, speeds):
    """Map interpolation weights per half-step speed (the map validates the speeds)."""
    cmap = system.compressor
    unique, inverse = np.unique(speeds, return_inverse=True)
    rows = []
    for value in unique:
        cmap._check_speed(float(value))
        rows.append(cmap._weights(float(value))[0])
    return np.asarray(rows)[inverse]


def _initial(system, initial_state, speed, openings, pressure_dependent):
    """(OperatingPoint, [m_c, p_2]) of the start; the line is started in its steady state."""
    if initial_state is None or isinstance(initial_state, OperatingPoint):
        op = initial_state
        if op is None:
            kwargs = {"bleed_opening": openings[1], "ccv_opening": openings[2]}
            op = system.equilibrium(speed, openings[0], **kwargs)
            if pressure_dependent:  # the line's steady drop depends on p_c: iterate
                for _ in range(20):
                    shifted = replace(system, pipeline=system.pipeline.at_pressure(
                        op.p_c, gamma=system.gas.gamma))
                    new = shifted.equilibrium(speed, openings[0], **kwargs)
                    done = abs(new.p_c - op.p_c) < 1e-9 * op.p_c
                    op = new
                    if done:
                        break
        return op, np.array([op.m_dot, op.p_2])
    x = np.asarray(initial_state, dtype=float)
    if x.shape != (2,) or not np.all(np.isfinite(x)) or x[1] <= 0:
        raise ParameterError("initial_state", "must be None, an OperatingPoint or [m_c (kg/s), "
                             "p_2 (Pa > 0)]")
    op = OperatingPoint(speed, float(openings[0]), float(x[0]), float(x[1]), float(x[1]),
                        system.p_ambient, 0.0, 0.0)
    return op, x


def _line_steady_state(line, m_c, p_2):
    """Line filter states, outgoing waves and p_c in steady flow q_i = m_c/ρ, p_j = p_2."""
    q_i = m_c / line.density
    p_i = p_2 + line.resistance * q_i
    c_i = p_i + line.Z0 * q_i          # leaves i, arrives at j
    c_j = p_2 - line.Z0 * q_i          # leaves j (q_j = -q_i), arrives at i
    states = [c_j, c_j, line.resistance * q_i, c_i, c_i, -line.resistance * q_i]
    return np.array(states), c_i, c_j, p_i


def _line_vector(system, pressure_dependent):
    """Kernel line parameters [ρ0, c0, A, L, R0, κ, γ, p0, dependent] and ω_l·τ."""
    line = system.pipeline
    if line is None:
        return np.zeros(9), math.inf
    gamma = system.gas.gamma
    p0 = line.density * line.speed_of_sound**2 / gamma
    lp = np.array([line.density, line.speed_of_sound, line.area, line.length, line.resistance,
                   line.kappa, gamma, p0, 1.0 if pressure_dependent else 0.0])
    return lp, line.omega_l * line.tau


def _map_arrays(system):
    """The speed lines as padded arrays for the kernel."""
    lines = system.compressor.lines
    width = max(len(line.stable) for line in lines)
    coeffs = np.zeros((len(lines), width))
    for k, line in enumerate(lines):
        coeffs[k, width - len(line.stable):] = line.stable
    return (np.array([line.speed for line in lines]), coeffs,
            np.array([line.peak_flow for line in lines]),
            np.array([line.peak_pressure for line in lines]),
            np.array([line.shutoff_pressure for line in lines]),
            np.array([line.max_flow for line in lines]),
            np.array([line.reverse_coefficient for line in lines]),
            np.array([line.cubic_stable for line in lines]))


def _valve_rows(system):
    """Kernel rows [kind, gain or Kv, F_γ x_T, R T, trim, rangeability] of throttle and bleed."""
    rows = np.full((2, 6), -1.0)
    for k, (name, valve) in enumerate((("throttle", system.throttle),
                                       ("bleed_valve", system.bleed_valve))):
        if valve is None:
            continue
        if isinstance(valve, SquareRootThrottle):
            rows[k] = [0.0, valve.gain, 0.0, 0.0, 0.0, 0.0]
        elif isinstance(valve, IECValve):
            rows[k] = [1.0, valve.kv, valve.choked_ratio,
                       valve.gas.gas_constant * valve.temperature,
                       0.0 if valve.characteristic == "linear" else 1.0, valve.rangeability]
        else:
            raise ParameterError(name, f"simulate() supports SquareRootThrottle and IECValve, "
                                 f"not {type(valve).__name__}; use nonlinear_system() with "
                                 "control.input_output_response for others")
    return rows


def _controller_arrays(system, controller, act):
    """(ctrl, KA, KB, KC, KD, meas, setpoint, scl_dp, scl_m) for the kernel."""
    if controller is None:
        return (np.array([np.inf, 0.0, 0.0, 0.0]), np.zeros((0, 0)), np.zeros((0, 1)),
                np.zeros((1, 0)), np.zeros((1, 1)), np.zeros(1, dtype=np.int64), np.zeros(1),
                np.array([0.0, 1.0]), np.zeros(2))
    from ..surge_control.controllers import FeedbackController

    if not isinstance(controller, FeedbackController):
        raise ParameterError("controller", "must be a FeedbackController (see "
                             "compressor_control.surge_control)")
    return controller.kernel_arrays(system, act)


def _run(n_steps, h, X, OUT, hist_i, hist_j, offset, speeds, weights, sched, model, progress):
    """Call the kernel, in chunks with a progress bar on stderr for long runs."""
    show = progress if progress is not None else (n_steps > 2_000_000 and sys.stderr.isatty())
    chunks = 40 if show else 1
    bounds = np.linspace(0, n_steps, chunks + 1).astype(int)
    for k in range(chunks):
        status, reached = _kernel.run(bounds[k], bounds[k + 1], h, X, OUT, hist_i, hist_j,
                                      offset, speeds, weights, sched, *model)
        if status != _kernel.OK:
            raise ConvergenceError(f"simulation failed at t = {reached * h:.6g} s: "
                                   f"{_STATUS[status]}")
        if show:
            done = (k + 1) / chunks
            sys.stderr.write(f"\rsimulating [{'#' * int(30 * done):<30}] {100 * done:5.1f} %")
            sys.stderr.flush()
    if show:
        sys.stderr.write("\n")


def _resample(Y, h, t):
    """Cubic Lagrange interpolation of rows Y[n] (at n h) to times t (vectorised)."""
    n = Y.shape[0]
    q = t / h
    i = np.clip(np.floor(q).astype(int), 1, n - 3)
    s = (q - i)[:, None]
    a, b, c, d = Y[i - 1], Y[i], Y[i + 1], Y[i + 2]
    return (-s * (s - 1) * (s - 2) / 6 * a + (s + 1) * (s - 1) * (s - 2) / 2 * b
            - (s + 1) * s * (s - 2) / 2 * c + (s + 1) * s * (s - 1) / 6 * d)


def _response(system, X, OUT, h, t_final, output_rate, speeds, sched, coupled, steps_per_delay,
              act, n_controller):
    t = np.arange(0.0, t_final + 0.5 / output_rate, 1.0 / output_rate)
    t = t[t <= t_final * (1 + 1e-12)]
    if X.shape[0] < 4:
        raise ParameterError("t_final", "must span at least 3 simulation steps")
    states = _resample(X, h, t)
    outputs = _resample(OUT, h, t)
    # ω_l is piecewise constant: sample-and-hold, not interpolation.
    outputs[:, 5] = OUT[np.minimum(np.floor(t / h + 1e-9).astype(int), OUT.shape[0] - 1), 5]
    columns = [0, 1, 2, 3, 4] + ([5] if coupled else []) + (
        [6] if system.bleed_valve is not None else [])
    labels = [OUTPUTS[c] for c in columns]
    state_labels = ["m_c", "p_2", *(LINE_STATES if coupled else [])]
    for a, name in enumerate(VALVE_INPUTS):
        if act[a, 0] >= 0:
            columns.append(7 + a)
            labels.append(name.replace("_opening", "_position"))
            state_labels.append(name.replace("_opening", "_position"))
    state_labels += [f"controller_x{k}" for k in range(n_controller)]
    half = np.minimum(np.round(2 * t / h).astype(int), speeds.size - 1)
    names = ["speed", *system.valve_inputs]
    rows = [speeds[half], *(sched[VALVE_INPUTS.index(n)][half] for n in system.valve_inputs)]
    return ct.TimeResponseData(
        t, outputs[:, columns].T, states.T, np.vstack(rows), output_labels=labels,
        state_labels=state_labels, input_labels=names, title="compressor_control.simulate",
        sysname="compression_system",
        params={"step": h, "steps_per_delay": steps_per_delay, "output_rate": output_rate})
