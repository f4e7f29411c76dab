"""Exact-delay time simulation of a compression system: checks, start, kernel, result.

Method
------
A step h = τ/N (N >= 8 steps per delay, h <= ``max_step``) and the classical Runge–Kutta
method for every state (Greitzer, the line's filters, actuators, controller), as
transmission-line codes do: the waves leaving each end, c_i = p_i + Z0 q_i and
c_j = p_j + Z0 q_j, are kept as a sampled history and read back τ later — exactly at the
samples, by cubic Lagrange interpolation in between (and at any τ(t) when the line follows
the pressure). No Padé approximation enters.

Kinks — where a derivative of the solution jumps — are tracked (see
:mod:`~compressor_control.simulation.kernel`): the start from a given state, the corners of
inputs that declare ``breakpoints`` (:func:`piecewise_linear`), the controller's start,
relay switches and actuator saturation and rate limits. Steps land on them and on their
echoes τ later, and no interpolation stencil straddles one, so the method keeps its fourth
order. An input that is a plain function of time declares nothing: a corner in it costs
second order locally, at it and at its echoes.

The kernel is compiled with numba and releases the GIL, so simulations run in parallel
threads; ``docs/performance.md`` records its speed.
"""

import math
import sys
from dataclasses import replace
from typing import NamedTuple

import control as ct
import numpy as np

from .. import _checks
from ..components import piping
from ..errors import ConvergenceError, ParameterError
from ..signals import (
    COMMANDS,
    DRIVE_TORQUE_SLOT,
    OUT_P_C,
    POSITIONS,
    ROTOR_STATE,
    SIMULATION_OUTPUTS,
    VALVE_INPUTS,
    line_states,
)
from . import kernel, moc, pack, sampler, structures
from .run import DEFAULT_MAX_STEP, DEFAULT_OUTPUT_RATE, describe

__all__ = ["RunPlan", "simulate"]

#: The most memory a run may take for its tabulated inputs, or for its records with
#: python-control's copy of them (one limit for the package: ``_checks.MAX_BYTES``).
MAX_BYTES = _checks.MAX_BYTES
#: The most steps a run may take (minutes of computing).
MAX_STEPS = 1_000_000_000
#: The most steps per delay a line's filters may need (1e6 steps per 44 ms delay is 2e7
#: steps per second of a run).
MAX_STEPS_PER_DELAY = 1_000_000

_STATUS = {
    structures.NONFINITE: "the state became non-finite",
    structures.BAD_PRESSURE: "p_2 (plenum or throttle pressure) fell to zero or below",
    structures.SHORT_DELAY: "the line's delay fell below 4 steps (lower max_step)",
    structures.JUNCTION: "a valve junction (bleed, or throttle at a line) did not converge",
    structures.TOO_MANY_KINKS: "too many discontinuities within one delay to track",
    structures.LONG_DELAY: "the line's delay grew beyond twice its reference value",
    structures.LINE_PRESSURE: "the pressure-dependent line's parameters did not converge",
    structures.SPEED_RANGE: "the rotor's speed left the compressor map's speeds "
                            "(CompressorMap(..., extrapolate=True) scales the nearest line)",
}


class RunPlan(NamedTuple):
    """What a run would take, from ``simulate(..., dry_run=True)``.

    Parameters
    ----------
    steps : int
        Integration steps.
    step : float
        The step in s.
    samples : int
        Output samples.
    """

    steps: int
    step: float
    samples: int


def simulate(system, t_final, speed, throttle_opening, *, bleed_opening=0.0, ccv_opening=1.0,
             recycle_opening=0.0, controller=None, initial_state=None, output_rate=None,
             max_step=DEFAULT_MAX_STEP,
             pressure_dependent=False, switched_cutoff=None,
             progress=None, line_model="krus", reaches=None,
             friction=None, drive_torque=None, dry_run=False) -> ct.TimeResponseData:
    """Time simulation of ``system`` with the line's delays exact (no Padé).

    Parameters
    ----------
    system : CompressionSystem
        The model.
    t_final : float or array_like
        End time in s; or, as python-control's ``T``, the times in s (increasing, from
        t >= 0) at which the outputs are reported and array inputs are given (the run
        starts at t = 0 and ends at the last).
    speed, throttle_opening : float, callable or array_like
        Constants, functions of time t (s), or samples at the times ``T`` (python-control's
        ``U``, read linearly between them) of rev/min and openings in [0, 1] (the valve
        commands). A function with a ``breakpoints`` attribute (times in s where it has
        corners, as :func:`piecewise_linear` gives) has its corners tracked; so have the
        samples.
    bleed_opening, ccv_opening, recycle_opening : float, callable or array_like
        The other valves' commands, as ``throttle_opening``, where the system has those
        valves (the defaults, 0, 1 and 0, stand for an absent one).
    controller : FeedbackController, optional
        Feedback from measured outputs to one valve command, active from its
        ``start_time`` (see :mod:`compressor_control.surge_control`); the valve it
        drives needs an :class:`Actuator` with a lag.
    initial_state : OperatingPoint or array_like, optional
        Default: the equilibrium at the inputs' values at t = 0, with every line
        state, wave history and actuator position consistent, so no start-up
        transient appears. ``[m_c, p_2]`` starts there with the line in steady
        flow m_c (a kink at t = 0, which is tracked); without a plenum p_2 is the
        pressure at the line's end that this steady flow starts from.
    output_rate : float, optional
        Output sampling rate in Hz; default 256.0 (the paper's acquisition rate) unless the
        times ``T`` are given.
    max_step : float, default 2e-3
        Largest integration step in s; the step is τ/N, N >= 8, so that it
        divides the line's delay.
    pressure_dependent : bool, default False
        Paper §4: ρ0, c0 (and Z0, τ, R, the ω's) follow p_c(t).
    switched_cutoff : SwitchedCutoff, optional
        Paper §4: ω_l switched by the sign of the compressor flow, with hysteresis.
    progress : bool, optional
        Show a progress bar on stderr; default only for runs over 2e6 steps on
        a terminal.
    line_model : {"krus", "moc"}
        The paper's Krus line with exact delays (the compiled kernel), or the line solved by
        the method of characteristics (:mod:`compressor_control.moc`), a reference for any
        line model; the latter runs without actuators, controllers and the §4 variants.
    reaches : int, optional
        With ``line_model="moc"``: the line's reaches N (default 32); the step is τ/N.
    friction : friction law, optional
        With ``line_model="moc"``: one of :data:`compressor_control.components.friction.KINDS`
        (default the line's own law, or its steady resistance).
    drive_torque : float, callable or array_like, optional
        With a :class:`~compressor_control.components.rotor.Rotor`: the drive torque τ_d in
        N·m (as the other inputs); default the torque that holds ``speed`` at the starting
        equilibrium (``equilibrium(speed, ...).drive_torque``), held constant. ``speed`` is
        then the speed at t = 0 (a number), and the speed a state.
    dry_run : bool, default False
        Check every argument and the run's size as the run would, find its starting state,
        and return a :class:`RunPlan` instead of stepping (``compressor-control check``).

    Returns
    -------
    control.TimeResponseData
        Outputs ``m_c`` (kg/s), ``p_c``, ``p_2`` (Pa), ``m_t`` (throttle
        flow), ``m_p`` (flow into the plenum), with a line ``omega_l``
        (rad/s), with a bleed valve ``m_b``, with a recycle valve ``m_r`` (plenum back to
        the compressor inlet), and ``<valve>_position`` for
        valves with a dynamic actuator, with a controller ``<valve>_command`` for every
        valve (the command its actuator receives: the controller's from its start), with a
        rotor ``speed`` (rev/min) and ``compressor_torque`` (N·m); states
        as :meth:`~compressor_control.CompressionSystem.states`, then the controller's
        ``controller_x0``, ...; inputs ``speed`` (with a rotor ``drive_torque``) and the
        open-loop valve commands, as given.
        ``params`` records the step, the steps per delay, the number of kinks the steps
        landed on and the system's ``p_ambient`` (Pa). With ``dry_run``: a :class:`RunPlan`.

    Raises
    ------
    ParameterError
        Naming the argument, for an invalid one; and before it starts, for a run of more
        than :data:`MAX_STEPS` steps or whose records or tabulated inputs would take more
        than :data:`MAX_BYTES` (the argument named is ``max_step`` or ``output_rate`` when
        it is finer than its default, else ``t_final``).
    ConvergenceError
        If the run fails (with the time and the reason).
    """
    run = describe(system, t_final, speed, throttle_opening, bleed_opening=bleed_opening,
                   ccv_opening=ccv_opening, recycle_opening=recycle_opening,
                   controller=controller, initial_state=initial_state,
                   output_rate=output_rate, max_step=max_step,
                   pressure_dependent=pressure_dependent, switched_cutoff=switched_cutoff,
                   progress=progress, line_model=line_model, reaches=reaches,
                   friction=friction, drive_torque=drive_torque, dry_run=dry_run)
    return (_simulate_moc if run.line_model == "moc" else _simulate_krus)(run)


def _simulate_krus(run):
    """``simulate`` with the paper's Krus line: the compiled exact-delay kernel."""
    system, values, t_final = run.system, dict(run.values), run.t_final
    steps_per_delay, h, longest = _step(system, run.max_step)
    n_grid = math.ceil(t_final / h - 1e-9)
    if n_grid < 3:
        raise ParameterError("t_final", "must span at least 3 simulation steps")
    _check_steps(n_grid, sum(callable(v) and not isinstance(v, pack.PiecewiseLinear)
                             for v in values.values()), run.max_step)
    first = system.inputs[0]
    if values[first] is None:  # a rotor held by the torque of the starting equilibrium
        values[first] = _start_equilibrium(system, run.start_speed, values,
                                           run.pressure_dependent).drive_torque
    corners = {name: pack.breakpoints(name, value, t_final) for name, value in values.items()}
    tables = [pack.table(name, values[name], n_grid, h, corners[name])
              for name in (first, *VALVE_INPUTS)]
    _check_ranges(system, {name: table[1] for name, table in zip(
        (first, *VALVE_INPUTS), tables, strict=True)})
    feedback = _feedback(system, run.controller, t_final)
    names, actuators, first_controller = pack.state_layout(system,
                                                           pack.controller_states(feedback))
    rotor_state = names.index(ROTOR_STATE) if system.rotor is not None else -1
    model = pack.model(system, h=h, pressure_dependent=run.pressure_dependent,
                       switched_cutoff=run.switched_cutoff, feedback=feedback,
                       actuators=actuators, first_controller=first_controller,
                       rotor_state=rotor_state)
    start_speed = run.start_speed if system.rotor is not None else float(tables[0][1][0])
    op, x0, p_2 = _initial(system, run.initial_state, start_speed, tables,
                           run.pressure_dependent, len(names), actuators)
    if rotor_state >= 0:
        x0[rotor_state] = start_speed
    declared = pack.declared_kinks(corners, feedback, run.initial_state is not None, t_final,
                                   h)
    pre = 2 * longest + 8 if longest else 2
    grid = pack.grid(2 * pre + 1024, len(names), model.chains.n_lines)  # a window that
    #                                                     slides (small: no page faults)
    _fill_start(system, grid, pre, x0, p_2, op, run.pressure_dependent)
    wanted, columns, keep = _chosen(system, names, run.switched_cutoff, feedback,
                                    model.chains.end_columns)
    t = _output_times(run.T, t_final, run.output_rate,
                      len(wanted) + len(keep) + 1 + len(system.inputs))
    result = pack.record(t / h, keep, columns)
    state = pack.progress(len(names), pre, 1 if x0[0] >= 0 else -1, *declared,
                          feedback=feedback)
    if run.dry_run:
        return RunPlan(steps=n_grid, step=h, samples=t.size)
    state = _run(model, pack.inputs(tables), grid, state,
                 pack.work(system, feedback), pack.stages(len(names)), result, n_grid,
                 h, run.progress, sampler.caller(run.controller, feedback))
    response = _response(system, result, state, h, t, values, wanted,
                         [names[k] for k in keep], steps_per_delay, run.output_rate)
    _warn_beyond_measured(system, response)
    _warn_regime(system, response)
    return response


def _feedback(system, controller, t_final):
    """The compiled law of ``controller`` on ``system`` (with its sensor noise), or None."""
    if controller is None:
        return None
    law = getattr(controller, "law", None)
    if not callable(law):
        raise ParameterError("controller", "must be a FeedbackController (see "
                             "compressor_control.surge_control)")
    return pack.with_sensor_noise(law(system), controller, t_final)


def _step(system, max_step):
    """(steps per delay of the shortest line, the step h in s, the longest line's delay in
    steps): h divides the shortest line's delay (its waves are read at samples) and meets
    every line's need (8 steps per delay, its fastest friction lead-lag) and ``max_step``."""
    lines = system.piping_nodes[0]
    if not lines:
        return 0, max_step, 0
    shortest = min(line.tau for _, line in lines)
    steps = max(8, math.ceil(shortest / max_step))
    for name, line in lines:
        need = line.min_steps_per_delay if line.tau == shortest else math.ceil(
            line.min_steps_per_delay * shortest / line.tau)
        if need > MAX_STEPS_PER_DELAY:  # ω_l = 1e30 ran into a misleading p_2 failure
            raise ParameterError(name, f"its fastest filter needs {need:.3g} RK4 steps per "
                                 f"delay, more than {MAX_STEPS_PER_DELAY:.0e} (a low-pass or "
                                 f"lead-lag far faster than 1/τ: omega_l = inf for none)")
        steps = max(steps, need)
    h = shortest / steps
    longest = max(math.ceil(line.tau / h) for _, line in lines)
    if longest > MAX_STEPS:  # its history would not fit
        raise ParameterError(name, f"the longest line's delay is {longest:.3g} steps of "
                             f"{h:.3g} s, more than MAX_STEPS = {MAX_STEPS:.0e}")
    return steps, h, longest


def _warn_regime(system, response):
    """An ApproximationWarning when a line's flow left its friction law's regime (checked at
    the compressor flow: in steady flow every line carries it)."""
    for line in (*system.suction, *system.discharge):
        if getattr(line, "friction", None) is not None:
            line.friction.check_regime(np.asarray(response.outputs[0]) / line.density,
                                       density=line.density, area=line.area, where="simulate")


def _simulate_moc(run):
    """``simulate`` with the line solved by the method of characteristics."""
    system, values = run.system, run.values
    t = _output_times(run.T, run.t_final, run.output_rate,
                      6 + 2 + len(system.inputs) + 1)  # rows
    samples = {name: pack._evaluate(name, value, t) if callable(value) else np.full(
        1, _checks.real(name, value)) for name, value in values.items()}
    _check_ranges(system, samples)
    reaches = 32 if run.reaches is None else run.reaches
    steps, step = moc.system_run_size(system.pipeline, t[-1], reaches)
    if run.dry_run:
        return RunPlan(steps=steps, step=step, samples=t.size)
    outputs, states, names = moc.simulate_system(system, t, values, reaches=reaches,
                                                 friction=run.friction)
    response = ct.TimeResponseData(
        t, outputs, states, _input_rows(system, values, t), output_labels=names,
        state_labels=["m_c", "p_2"], input_labels=["speed", *system.valve_inputs],
        title="compressor_control.simulate (MOC line)", sysname="compression_system",
        params={"line_model": "moc", "reaches": reaches, "step": system.pipeline.tau / reaches,
                "output_rate": run.output_rate, "p_ambient": system.p_ambient})
    _warn_beyond_measured(system, response)
    _warn_regime(system, response)
    return response


def _check_steps(n_grid, n_tabulated, max_step):
    """Refuse a run of too many steps, or whose inputs tabulated at every half step (times,
    values, kink flags: 17 bytes a sample) would not fit."""
    name = "max_step" if max_step < DEFAULT_MAX_STEP else "t_final"
    if n_grid > MAX_STEPS:
        raise ParameterError(name, f"the run would take {n_grid:.3g} steps, more than "
                                   f"MAX_STEPS = {MAX_STEPS:.0e}")
    _checks.within_memory(name, n_tabulated * (2 * n_grid + 1) * 17,
                          f"the inputs given as functions, tabulated at {2 * n_grid:.3g} "
                          f"half steps,")


def _check_record(n_samples, n_rows, name):
    """Refuse a record that would not fit: the kernel's rows and python-control's copy."""
    _checks.within_memory(name, 2 * n_samples * n_rows * 8,
                          f"{n_samples:.3g} samples of {n_rows} signals")


def _output_times(T, t_final, output_rate, n_rows):
    """The times the response reports: ``T`` as given, or every 1/``output_rate`` s; a
    record of ``n_rows`` signals too big for memory is refused before they are made."""
    if T is not None:
        _check_record(T.size, n_rows, "t_final")
        return T
    _check_record(math.floor(t_final * output_rate * (1 + 1e-12)) + 1, n_rows,
                  "output_rate" if output_rate > DEFAULT_OUTPUT_RATE else "t_final")
    t = np.arange(0.0, t_final + 0.5 / output_rate, 1.0 / output_rate)
    return t[t <= t_final * (1 + 1e-12)]


def _input_rows(system, values, t):
    """The inputs (speed or drive torque, then the valve commands, as given) at the times
    ``t``."""
    return np.array([pack._evaluate(name, values[name], t) if callable(values[name])
                     else np.full(t.size, float(values[name])) for name in system.inputs])


def _check_ranges(system, samples):
    """Refuse inputs out of range: ``samples`` maps each input to its values (tabulated or
    sampled); a rotor's drive torque may take any finite value (it was checked finite)."""
    if system.rotor is None:
        speeds = samples["speed"]
        if np.any(speeds <= 0):
            raise ParameterError("speed", "must be > 0 rev/min")
        for value in (speeds.min(), speeds.max()):
            system.compressor._check_speed(float(value))
    for name in VALVE_INPUTS:
        if np.any((samples[name] < 0) | (samples[name] > 1)):
            raise ParameterError(name, "must lie in [0, 1]")


def _start_equilibrium(system, speed, values, pressure_dependent):
    """The equilibrium at ``speed`` and the valve commands at t = 0."""
    openings = [pack._evaluate(name, values[name], np.zeros(1))[0] if callable(values[name])
                else _checks.real(name, values[name]) for name in VALVE_INPUTS]
    return _equilibrium(system, speed, openings, pressure_dependent)


def _initial(system, initial_state, speed, tables, pressure_dependent, n_states, actuators):
    """(operating point or None, state vector at t = 0, p_2) at the start ``speed``."""
    openings = [float(values[0]) for _, values, _ in tables[1:]]
    x0 = np.zeros(n_states)
    if initial_state is None or hasattr(initial_state, "m_dot"):
        op = initial_state
        if op is None:
            op = _equilibrium(system, speed, openings, pressure_dependent)
        x = np.array([op.m_dot, op.p_2])
    else:
        try:
            x = _checks.numbers_array("initial_state", initial_state)
        except ParameterError:  # 'eq', a dict
            x = np.zeros(0)
        if x.shape != (2,) or not np.all(np.isfinite(x)) or x[1] <= 0:
            raise ParameterError("initial_state", f"must be None, an OperatingPoint or "
                                 f"[m_c (kg/s), p_2 (Pa > 0)], got {initial_state!r:.80}")
        op = None
    x0[0] = x[0]
    if system.has_plenum:  # (else p_2 sets the line's steady start only)
        x0[1] = x[1]
    for a, state in enumerate(actuators.state):
        if state >= 0:
            x0[state] = openings[a]
    return op, x0, float(x[1])


def _equilibrium(system, speed, openings, pressure_dependent):
    # Without equilibrium()'s warning beyond the measured map: the run's end checks it all.
    op = system._equilibrium(speed, *openings)
    if pressure_dependent:  # the line's steady drop depends on p_c: iterate
        for _ in range(20):
            shifted = replace(system, pipeline=system.pipeline.at_pressure(
                op.p_c, gamma=system.gas.gamma))
            new = shifted._equilibrium(speed, *openings)
            done = abs(new.p_c - op.p_c) < 1e-9 * op.p_c
            op = new
            if done:
                break
    return op


def _fill_start(system, grid, pre, x0, p_2, op, pressure_dependent):
    """The state at t = 0 and the constant history before it (the piping in steady flow to
    the plenum or throttle pressure ``p_2``)."""
    grid.T[: pre + 1] = np.arange(-pre, 1, dtype=float)
    grid.X[: pre + 1] = x0
    if not system.discharge and not system.suction:
        grid.Y[: pre + 1, OUT_P_C] = p_2
        return
    names = pack.state_layout(system, 0)[0]
    m_bleed, m_recycle = (0.0, 0.0) if op is None else (op.m_bleed, op.m_recycle)
    lines, _ = system.piping_nodes
    steady = piping.steady_flow(system.suction, system.discharge, m_c=x0[0], m_bleed=m_bleed,
                                p_1=system.p_ambient, p_2=p_2, m_recycle=m_recycle)
    p_c = steady.p_c
    for k, ((name, line), (q_i, p_j)) in enumerate(zip(lines, steady.lines, strict=True)):
        if pressure_dependent:  # the single line, at the starting p_c: its own steady drop
            at = line.at_pressure(p_2 if op is None else op.p_c, gamma=system.gas.gamma)
            line, q_i = at, q_i * line.density / at.density
        states, c_i, c_j, p_i = line.steady_state(q_i, p_j)
        if pressure_dependent:
            p_c = p_i
        first = names.index(line_states(name, friction=line.friction_count)[0])
        grid.X[: pre + 1, first:first + states.size] = states
        grid.Y[: pre + 1, structures.WAVE_I + 2 * k] = c_i
        grid.Y[: pre + 1, structures.WAVE_J + 2 * k] = c_j
    for volume, p in steady.volumes.items():
        grid.X[: pre + 1, names.index(f"{volume}_p")] = p
    grid.Y[: pre + 1, OUT_P_C] = p_c


#: Steps per call of the kernel (0.1 s at 465 ns a step, 0.4 s on a machine 3.3 times
#: slower): between calls Python sees a Ctrl-C. Chunks do not change the steps.
CHUNK_STEPS = 250_000


def _run(model, inputs, grid, state, work, stages, result, n_grid, h, progress,
         on_sample=None):
    """Call the kernel in chunks of at most CHUNK_STEPS steps (Python sees a Ctrl-C between
    them), with a progress bar on stderr for long runs; grow the sample window or the echo
    queue when the kernel asks (inputs with many corners per step), and hand a controller
    computed in Python (``on_sample(grid, state)``) each of its samples. Returns the final
    :class:`~compressor_control.simulation.structures.Progress`."""
    show = progress if progress is not None else (n_grid > 2_000_000 and sys.stderr.isatty())
    chunks = max(40 if show else 1, math.ceil(n_grid / CHUNK_STEPS))
    for k in range(chunks):
        u_stop = n_grid * (k + 1) / chunks if k + 1 < chunks else float(n_grid)
        status = structures.GRID_FULL
        while status in (structures.GRID_FULL, structures.QUEUE_FULL, structures.SAMPLE_DUE):
            status = kernel.run(model, inputs, grid, state, work, stages, result, u_stop,
                                k + 1 == chunks)
            if status == structures.GRID_FULL:
                grid = pack.grown_grid(grid)
            elif status == structures.QUEUE_FULL:
                state = pack.grown_queue(state)
            elif status == structures.SAMPLE_DUE:
                on_sample(grid, state)
        if status != structures.OK:
            reached = grid.T[state.ints[structures.LAST]] * h
            raise ConvergenceError(f"simulation failed at t = {reached:.6g} s: "
                                   f"{_STATUS[status]}")
        if show:
            done = (k + 1) / chunks
            sys.stderr.write(f"\rsimulating [{'#' * int(30 * done):<30}] {100 * done:5.1f} %")
            sys.stderr.flush()
    if show:
        sys.stderr.write("\n")
    return state


def _chosen(system, names, switched_cutoff, feedback, end_columns):
    """(output names, their kernel columns, indices of the kernel states) the response
    reports: the outputs that apply to the system (with a controller's law ``feedback``,
    every valve's command, and the drive torque applied if it commands that;
    with a chain, the pressures and flows at every element end and the volumes' pressures, a
    volume's from its state), and the states but the low-pass states of lines without one."""
    coupled = bool(system.discharge)
    wanted = ["m_c", "p_c", "p_2", "m_t", "m_p", *(["omega_l"] if coupled else []),
              *(["m_b"] if system.bleed_valve is not None else []),
              *(["m_r"] if system.recycle_valve is not None else [])]
    wanted += [name for name in POSITIONS if name in names]
    if feedback is not None:
        wanted += [COMMANDS[VALVE_INPUTS.index(name)] for name in system.valve_inputs]
    if system.rotor is not None:
        wanted += [ROTOR_STATE, "compressor_torque"]
        if feedback is not None and feedback.slot == DRIVE_TORQUE_SLOT:
            wanted.append("torque_command")
    columns = [SIMULATION_OUTPUTS.index(name) for name in wanted]
    lines = system.piping_nodes[0]
    ends = ("p_i", "m_i", "p_j", "m_j")
    for signal in system.chain_signals:
        element, end = signal[:-4], signal[-3:]
        if signal[-4] != "_" or end not in ends:  # a volume's pressure: its state
            continue
        line = next(k for k, (name, _) in enumerate(lines) if name == element)
        wanted.append(signal)
        columns.append(end_columns + structures.END_SIGNALS * line + ends.index(end))
    lowpass = {name: math.isfinite(line.omega_l) or switched_cutoff is not None
               for name, line in lines}
    keep = [k for k, name in enumerate(names) if not name.endswith("_lowpass")
            or lowpass[name[: -len("_G_ji_lowpass")]]]
    return wanted, columns, keep


def _warn_beyond_measured(system, response):
    """An ApproximationWarning when the run's compressor flow went beyond the map's largest
    measured flow: checked at each speed the run held where the flow passed a bound below
    it (the smallest measured flow per rev/min of the speed lines)."""
    speeds = np.asarray(response.inputs[0] if system.rotor is None else
                        response.outputs[response.output_labels.index(ROTOR_STATE)])
    if system.rotor is not None:  # a speed that varies: checked at the samples' speeds
        speeds = np.round(speeds, 0)
    flows = np.asarray(response.outputs[0])
    per_rpm = min(line.max_flow / line.speed for line in system.compressor.lines)
    candidates = flows > speeds * per_rpm
    for speed in np.unique(speeds[candidates]):
        at = candidates & (speeds == speed)
        k = np.flatnonzero(at)[np.argmax(flows[at])]
        if flows[k] > system.compressor.measured_flow(float(speed)):
            system.compressor.warn_beyond_measured(float(flows[k]), float(speed),
                                                   f"simulate, at t = {response.time[k]:.4g} s",
                                                   stacklevel=5)
            return


def _response(system, result, state, h, t, values, wanted, state_names, steps_per_delay,
              output_rate):
    inputs = system.inputs
    volumes = [name for name in system.chain_signals if name in state_names]
    outputs = np.vstack([result.outputs, *(result.states[state_names.index(name)]
                                           for name in volumes)])
    return ct.TimeResponseData(
        t, outputs, result.states, _input_rows(system, values, t),
        output_labels=[*wanted, *volumes],
        state_labels=state_names, input_labels=inputs, title="compressor_control.simulate",
        sysname="compression_system",
        params={"step": h, "steps_per_delay": steps_per_delay, "output_rate": output_rate,
                "samples": int(state.ints[structures.SAMPLES]) + 1,
                "kinks": int(state.ints[structures.KINKS]), "p_ambient": system.p_ambient})
