"""The simulator's right-hand side at one state, for checking the kernel against the model.

:func:`derivatives` packs a system exactly as :func:`~compressor_control.simulate` does and
evaluates the kernel once: at a chosen state, inputs and delayed waves (the line's history is
held at them). The tests tie every path of the kernel to the python-control model with it.
"""

import math

import numpy as np

from ..components import piping
from ..components.line import SwitchedCutoff
from ..errors import ConvergenceError, ParameterError
from ..signals import ROTOR_STATE, SIMULATION_OUTPUTS, VALVE_INPUTS
from . import kernel, pack
from .structures import END_SIGNALS, OK, WAVE_I, WAVE_J

__all__ = ["derivatives"]


def derivatives(system, state, *, speed, throttle_opening, bleed_opening=0.0, ccv_opening=1.0,
                recycle_opening=0.0, controller=None, time=0.0, delayed_waves=None,
                pressure_dependent=False, switched_cutoff=None, reverse_mode=False,
                p_c_guess=None, drive_torque=0.0, p_2=None):
    """The kernel's state derivative, outputs and event functions at one state.

    Parameters
    ----------
    system : CompressionSystem
    state : array_like
        The kernel's state vector, in the order of the names returned.
    speed, throttle_opening, bleed_opening, ccv_opening, recycle_opening : float
        Inputs (rev/min; valve commands in [0, 1]). With a rotor the speed is the state's
        and ``speed`` is not read.
    controller : FeedbackController, optional
    time : float
        Time in s (decides whether the controller has started).
    delayed_waves : (float, float) or sequence of them, optional
        The waves (c_i, c_j) in Pa that left the line's ends τ earlier (per line, suction
        first, for chains); default the waves of the line in steady flow at ``state``.
    pressure_dependent : bool
        The line follows p_c (the guess ``p_c_guess``, default p_2, starts its iteration).
    switched_cutoff : SwitchedCutoff, optional
    reverse_mode : bool
        With ``switched_cutoff``, the relay in its reverse-flow state.
    p_c_guess : float, optional
        Start of the pressure-following line's iteration for p_c, in Pa (default p_2).
    drive_torque : float, default 0.0
        With a rotor: the drive torque in N·m.
    p_2 : float, optional
        Without a plenum (no p_2 state): the pressure in Pa at the line's end that the
        default waves' steady flow ends at. With a plenum the state's p_2 is taken.

    Returns
    -------
    (numpy.ndarray, dict, numpy.ndarray, list)
        dx/dt, the outputs by name (signals.SIMULATION_OUTPUTS plus ``c_i``, ``c_j`` of the
        first line, and per line ``<line>_c_i``, ``<line>_c_j`` and its end signals
        ``<line>_p_i``, ``_m_i``, ``_p_j``, ``_m_j``), the event functions, and the state
        names.
    """
    if switched_cutoff is not None and not isinstance(switched_cutoff, SwitchedCutoff):
        raise ParameterError("switched_cutoff", "must be a SwitchedCutoff or None")
    feedback = controller.law(system) if controller is not None else None
    n_controller = pack.controller_states(feedback)
    names, actuators, first = pack.state_layout(system, n_controller)
    x = np.asarray(state, dtype=float)
    if x.shape != (len(names),):
        raise ParameterError("state", f"must have {len(names)} entries: {names}")
    if system.has_plenum:
        p_2 = x[1]
    elif p_2 is None:
        raise ParameterError("p_2", "the system has no plenum (no p_2 state): give the "
                             "pressure at the line's end")
    chain_lines = system.piping_nodes[0]
    tau = min((line.tau for _, line in chain_lines), default=1.0)
    h = tau / 23.0
    rotor_state = names.index(ROTOR_STATE) if system.rotor is not None else -1
    model = pack.model(system, h=h, pressure_dependent=pressure_dependent,
                       switched_cutoff=switched_cutoff, feedback=feedback, actuators=actuators,
                       first_controller=first, rotor_state=rotor_state)
    values = {"speed": speed if system.rotor is None else drive_torque,
              "throttle_opening": throttle_opening, "bleed_opening": bleed_opening,
              "ccv_opening": ccv_opening, "recycle_opening": recycle_opening}
    tables = [pack.table(name, float(values[name]), np.zeros(1), h, np.zeros(0))
              for name in ("speed", *VALVE_INPUTS)]
    # History before the sample: the longest delay and the stencils' reach (16 steps).
    longest = max((line.tau for _, line in chain_lines), default=0.0)
    pre = max(64, math.ceil(longest / h) + 16)
    lines = system.piping_nodes[0]
    grid = pack.grid(pre + 2, len(names), len(lines))
    grid.T[: pre + 1] = np.arange(-pre, 1, dtype=float) + time / h
    grid.X[: pre + 1] = x
    if lines:
        if delayed_waves is None:
            steady = piping.steady_flow(system.suction, system.discharge, m_c=x[0], m_bleed=0.0,
                                        p_1=system.p_ambient, p_2=p_2)
            delayed_waves = [line.steady_state(q_i, p_j)[1:3]
                             for (_, line), (q_i, p_j) in zip(lines, steady.lines, strict=True)]
        waves = np.asarray(delayed_waves, dtype=float).reshape(len(lines), 2)
        for k, (c_i, c_j) in enumerate(waves):
            grid.Y[: pre + 1, WAVE_I + 2 * k], grid.Y[: pre + 1, WAVE_J + 2 * k] = c_i, c_j
    grid.Y[: pre + 1, SIMULATION_OUTPUTS.index("p_c")] = p_2 if p_c_guess is None else p_c_guess
    work = pack.work(system, feedback)
    state = pack.progress(len(names), pre, -1 if reverse_mode else 1, np.zeros(0),
                          np.zeros(0, dtype=np.int64))
    # The kernel's first act, the outputs and derivative at its first sample, and no step.
    status = kernel.run(model, pack.inputs(tables), grid, state, work,
                        pack.stages(len(names)), pack.record(np.zeros(0), [], []),
                        grid.T[pre], False)
    if status != OK:
        raise ConvergenceError(f"the kernel's right-hand side failed with status {status}")
    dx = state.k1.copy()
    row = grid.Y[pre]
    outputs = {name: float(row[k]) for k, name in enumerate(SIMULATION_OUTPUTS)}
    outputs.update(c_i=float(row[WAVE_I]), c_j=float(row[WAVE_J]))
    for k, (name, _) in enumerate(lines):
        outputs[f"{name}_c_i"], outputs[f"{name}_c_j"] = row[WAVE_I + 2 * k], row[WAVE_J + 2 * k]
        e = model.chains.end_columns + END_SIGNALS * k
        for j, end in enumerate(("p_i", "m_i", "p_j", "m_j")):
            outputs[f"{name}_{end}"] = float(row[e + j])
    return dx, outputs, work.events.copy(), names
