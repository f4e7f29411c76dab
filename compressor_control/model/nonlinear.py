"""The compression system as a nonlinear python-control I/O system.

The Greitzer block is a ``control.NonlinearIOSystem`` whose right-hand side and outputs are
the compiled :func:`~compressor_control.components.greitzer.greitzer_rates`, the very law the
simulator's kernel integrates; the piping (the paper's one line as any chain) is its
linear blocks with Padé delays (:mod:`~compressor_control.model.chains`) and the valves'
actuators are the compiled actuator law. ``ct.interconnect`` joins them by signal name.
States are named and ordered as in :mod:`compressor_control.signals`.
"""

import control as ct
import numpy as np

from .. import _checks
from ..components import interconnect
from ..components.delay import checked_order
from ..components.greitzer import (
    CONVERGED,
    PLENUM_OUTLET,
    OutletEnd,
    ValvePositions,
    greitzer_rates,
    outlet_junction,
    valve_junction,
)
from ..components.map_law import map_weights
from ..components.rotor import rotor_rate
from ..errors import ConvergenceError
from ..signals import ROTOR_STATE, greitzer_states
from . import chains
from .operating_point import OperatingPoint

__all__ = ["greitzer_block", "nonlinear_system", "rotor_block", "steady_state"]


def greitzer_block(system, inlet_impedance: float | None = None) -> ct.NonlinearIOSystem:
    """The nonlinear Greitzer block (Eqs. 1-2) as a ``control.NonlinearIOSystem``.

    States ``['m_c', 'p_2']`` (kg/s, Pa); inputs ``speed`` and the valve
    positions ``<valve>_actual``. Without a line the outputs are
    :attr:`~compressor_control.CompressionSystem.outputs`. With a line the block also takes
    ``psi_i`` (the line's inlet pressure less its instantaneous part Z q_i,
    Z = ``inlet_impedance``) and ``m_p`` (flow delivered into the plenum), and outputs
    ``q_i`` for the line as well; it solves the outlet junction with the bleed valve itself.
    Without a plenum (a chain ending in the throttle) its state is ``m_c`` alone and it takes
    ``psi_t``, the chain's pressure at the throttle less its instantaneous part, instead of
    ``m_p``: it solves the throttle junction too (see :func:`nonlinear_system`).

    Parameters
    ----------
    system : CompressionSystem
        The model.
    inlet_impedance : float, optional
        Z in Pa·s/m³ of the line's inlet feedthrough moved into the block (with a line).

    Raises
    ------
    ConvergenceError
        During a simulation, if the outlet junction with the bleed valve does not converge.
    """
    if system.single_line:
        rho = system.pipeline.density
        return _greitzer(system, _checks.positive("inlet_impedance", inlet_impedance) / rho,
                         "q_i", 1.0 / rho)
    return _greitzer(system, 0.0, "m_in", 1.0)


def _greitzer(system, k, flow_output, flow_scale, feedthrough=None):
    """The Greitzer block; with a discharge chain it takes ``psi_i`` and ``m_p`` and gives
    ``flow_output`` = ``flow_scale`` (ṁ_c - ṁ_b), the outlet junction solved with the
    chain's instantaneous k (Pa per kg/s); with a suction chain it takes ``p_s`` (and with a
    recycle valve gives its flow ``m_r`` from the plenum into the suction volume). Without a
    plenum it takes ``psi_t`` instead of ``m_p`` and solves the throttle junction at the
    chain's end too, with the chain's instantaneous ``feedthrough`` from (ṁ_in, ṁ_t) to
    (p_c, p_2) (:func:`_end_junctions`)."""
    law = system.law()
    plenum = system.has_plenum
    d = np.zeros((2, 2)) if feedthrough is None else feedthrough
    cmap = system.compressor
    coupled, suction = bool(system.discharge), bool(system.suction)
    valves = system.valve_inputs
    slot = {name: 1 + i for i, name in enumerate(valves)}
    n_in = 1 + len(valves)
    weights = np.empty((2, len(cmap.lines)))
    bleed, recycle = system.bleed_valve is not None, system.recycle_valve is not None

    # The outputs do not depend on the speed, only the rates do: they are evaluated at a
    # measured speed, for python-control iterates the outputs with internal signals (a
    # rotor's speed) at zero before it knows them.
    reference_speed = cmap.lines[0].speed

    def evaluate(x, u, *, rates=True):
        speed = cmap._check_speed(float(u[0])) if rates else reference_speed
        map_weights(law.compressor, speed, weights[0], weights[1])
        y_b = u[slot["bleed_opening"]] if "bleed_opening" in slot else 0.0
        y_c = u[slot["ccv_opening"]] if "ccv_opening" in slot else 1.0
        y_r = u[slot["recycle_opening"]] if recycle else 0.0
        psi, m_p = (float(u[n_in]), float(u[n_in + 1])) if coupled else (0.0, 0.0)
        p_s = u[-1] if suction else law.p_ambient
        if plenum:
            p_2 = float(x[1])
        else:  # the second input is the chain's ψ at the throttle, not ṁ_p
            p_2, m_p, psi = _end_junctions(law, psi, m_p, d, float(x[0]), y_b, float(u[1]))
        valves = ValvePositions(throttle=float(u[1]), bleed=float(y_b), ccv=float(y_c),
                                recycle=float(y_r))
        outlet = OutletEnd(coupled=True, psi=psi, k=k, line_inflow=m_p) if coupled \
            else PLENUM_OUTLET
        result = greitzer_rates(law, float(x[0]), p_2, speed, weights, valves, outlet,
                                float(p_s))
        if result.status != CONVERGED:
            raise ConvergenceError("the compressor-outlet junction (bleed valve) did not "
                                   "converge")
        return result, p_2

    def rhs(t, x, u, params):
        result = evaluate(x, u)[0]
        return np.array([result.d_m, result.d_p][:2 if plenum else 1])

    def out(t, x, u, params):
        result, p_2 = evaluate(x, u, rates=False)
        p_c, m_b, m_t = result.p_c, result.m_b, result.m_t
        values = [x[0], p_c, p_2, m_t, *([m_b] if bleed else []), *([result.m_r] if recycle
                                                                   else [])]
        if coupled:
            values.append((x[0] - m_b) * flow_scale)
        return np.array(values)

    inputs = ["speed", *(f"{name}_actual" for name in valves)]
    outputs = ["m_c", "p_c", "p_2", "m_t", *(["m_b"] if bleed else []),
               *(["m_r"] if recycle else [])]
    if coupled:
        inputs += ["psi_i", "m_p" if plenum else "psi_t"]
        outputs.append(flow_output)
    if suction:
        inputs.append("p_s")
    return ct.nlsys(rhs, out, inputs=inputs, outputs=outputs,
                    states=list(greitzer_states(plenum)), name="greitzer")


def _end_junctions(law, psi_c, psi_t, d, m_c, bleed_opening, throttle_opening):
    """(p_2, ṁ_t, ψ for the outlet junction) at the ends of a discharge chain without a
    plenum: p_c = ψ_c + d₀₀ ṁ_in + d₀₁ ṁ_t and p_2 = ψ_t + d₁₀ ṁ_in + d₁₁ ṁ_t with
    ṁ_in = ṁ_c - ṁ_b(p_c) and ṁ_t(p_2), each junction solved exactly by its compiled law.
    The cross terms d₀₁, d₁₀ are the Padé delays' feedthrough (nonzero for lines without a
    low-pass); with a bleed valve they couple the two: the secant method on ṁ_t, to 1e-12."""
    def through(m_t):  # both junctions for a guess of the throttle flow: (p_2, ṁ_t)
        _, m_b, status = outlet_junction(law, psi_c + d[0, 1] * m_t, d[0, 0], m_c,
                                         bleed_opening)
        p_2, m_next, status_t = valve_junction(law.throttle, law.p_ambient,
                                               psi_t + d[1, 0] * (m_c - m_b), -d[1, 1], 0.0,
                                               throttle_opening)
        if status != CONVERGED or status_t != CONVERGED:
            raise ConvergenceError("a valve junction (bleed valve, or the throttle at the "
                                   "line's end) did not converge")
        return p_2, m_next

    guess, f_guess = 0.0, through(0.0)[1]
    m_t = f_guess  # one pass: exact without a bleed valve (ṁ_in does not depend on ṁ_t)
    for _ in range(100):
        p_2, m_next = through(m_t)
        f = m_next - m_t
        if abs(f) <= 1e-12 * max(abs(m_t), 1e-6):
            return p_2, m_next, psi_c + d[0, 1] * m_next
        step = f * (m_t - guess) / (f - f_guess) if f != f_guess else -f  # (else: a pass)
        guess, m_t, f_guess = m_t, m_t - step, f
    raise ConvergenceError("the junctions at the ends of the discharge line (bleed valve, "
                           "throttle) did not converge")


def rotor_block(system) -> ct.NonlinearIOSystem:
    """The rotor's spool equation as a ``control.NonlinearIOSystem``: state and output
    ``speed`` (rev/min), inputs ``m_c`` (kg/s) and ``drive_torque`` (N·m); the compiled
    :func:`~compressor_control.components.rotor.rotor_rate`.

    Parameters
    ----------
    system : CompressionSystem
        A model with a rotor.
    """
    law = system.rotor_law()

    def rhs(t, x, u, params):
        return np.array([rotor_rate(law, float(u[0]), float(x[0]), float(u[1]))[0]])

    return ct.nlsys(rhs, lambda t, x, u, params: np.array([x[0]]), inputs=["m_c", "drive_torque"],
                    outputs=[ROTOR_STATE], states=[ROTOR_STATE], name="rotor")


def nonlinear_system(system, pade_order: int = 8):
    """The whole system as a python-control I/O system.

    Inputs :attr:`~compressor_control.CompressionSystem.inputs` (``speed`` in rev/min, then
    the valve openings), outputs :attr:`~compressor_control.CompressionSystem.outputs`
    (``m_c``, ``p_c``, ``p_2``, ``m_t`` and ``m_b`` with a bleed valve; kg/s and Pa).
    ``ct.interconnect`` of the actuators, the Greitzer block and — with piping — the chain's
    blocks with Padé delays of ``pade_order``, whose instantaneous part at the compressor
    outlet is moved into the Greitzer block so that the bleed junction has no algebraic
    loop. States as
    :meth:`~compressor_control.CompressionSystem.states` with ``pade_order``;
    :func:`steady_state` gives the consistent initial state.

    Parameters
    ----------
    system : CompressionSystem
        The model.
    pade_order : int, default 8
        Padé order of the line's delays.
    """
    valves = system.valve_inputs
    actuators = [system.actuator(name).nonlinear_block(name) for name in valves]
    connections = []
    piped = {name: "piping" for name in system.chain_signals}
    if system.discharge or system.suction:  # the piping, the paper's one line included
        checked_order(pade_order)
        chain, d = _chain_block(system, pade_order)
        blocks = [_greitzer(system, d[0, 0], "m_in", 1.0, d), chain]
        if system.discharge and system.has_plenum:
            connections = [["piping.m_in", "greitzer.m_in"], ["piping.p_2", "greitzer.p_2"],
                           ["greitzer.psi_i", "piping.psi_c"], ["greitzer.m_p", "piping.m_p"]]
        elif system.discharge:  # the throttle at the chain's end
            connections = [["piping.m_in", "greitzer.m_in"], ["piping.m_t", "greitzer.m_t"],
                           ["greitzer.psi_i", "piping.psi_c"], ["greitzer.psi_t", "piping.psi_t"]]
        if system.suction:
            p_1 = float(system.p_ambient)
            blocks.append(ct.nlsys(None, lambda t, x, u, params: np.array([p_1]), inputs=0,
                                   outputs=["p_1"], name="reservoir"))
            connections += [["piping.m_c", "greitzer.m_c"], ["piping.p_1", "reservoir.p_1"],
                            ["greitzer.p_s", "piping.p_s"]]
            if system.recycle_valve is not None:  # its flow into the suction volume
                connections.append(["piping.m_r", "greitzer.m_r"])
    else:
        blocks = [greitzer_block(system)]
    connections += [[f"greitzer.{name}_actual", f"{name}_actuator.{name}_actual"]
                    for name in valves]
    first_input = "greitzer.speed"
    if system.rotor is not None:
        blocks.append(rotor_block(system))
        connections += [["greitzer.speed", "rotor.speed"], ["rotor.m_c", "greitzer.m_c"]]
        first_input = "rotor.drive_torque"
    return ct.interconnect(
        [*blocks, *actuators], connections=connections,
        inplist=[first_input, *(f"{name}_actuator.{name}" for name in valves)],
        inputs=system.inputs, outlist=[f"rotor.{name}" if name == ROTOR_STATE else
                                       f"{piped.get(name, 'greitzer')}.{name}"
                                       for name in system.outputs],
        outputs=system.outputs,
        states=system.states(pade_order if system.discharge or system.suction else None),
        name="compression_system")


def _chain_block(system, pade_order):
    """(the piping as one ``control.StateSpace`` named ``piping``, with Padé delays, and its
    feedthrough d, 2 x 2): inputs ``m_in``, ``p_2`` (with a discharge chain; ``m_t`` without
    a plenum), ``m_c``, ``p_1`` (with a suction chain), ``m_r`` (with a recycle valve);
    outputs ``psi_c`` (p_c less its instantaneous part d₀₀ ṁ_in, moved into the Greitzer
    block), ``m_p`` (without a plenum ``psi_t``: p_2 less its instantaneous part from ṁ_in
    and ṁ_t, moved there too), ``p_s`` and the chain's signals."""
    inputs, outputs = [], []
    if system.discharge:
        inputs, outputs = ["m_in", "p_2"], ["p_c", "m_p"]
        if not system.has_plenum:
            inputs[1], outputs[1] = "m_t", "p_2"
    if system.suction:
        inputs += ["m_c", "p_1", *(["m_r"] if system.recycle_valve is not None else [])]
        outputs.append("p_s")
    outputs += system.chain_signals
    sys = interconnect.state_space(chains.chain_blocks(system, reservoir=True), inputs,
                                   outputs, pade_order=pade_order, name="piping")
    D = sys.D.copy()
    d = np.zeros((2, 2))
    if system.discharge:
        ends = 1 if system.has_plenum else 2
        d[:ends, :ends] = D[:ends, :ends]
        D[:ends, :ends] = 0.0
        outputs[:ends] = ["psi_c", "psi_t"][:ends]
    return ct.ss(sys.A, sys.B, sys.C, D, inputs=inputs, outputs=outputs,
                 states=sys.state_labels, name="piping"), d


def steady_state(system, op, pade_order: int = 8) -> np.ndarray:
    """State vector of :func:`nonlinear_system` at the equilibrium ``op``.

    The line's Padé states are set to their steady values for the constant
    inputs q_i = (ṁ - ṁ_b)/ρ_2, p_j = p_2, a rotor to ``op.speed`` (held by the input
    ``op.drive_torque``) and dynamic actuators to their openings, so no start-up transient
    appears.

    Parameters
    ----------
    system : CompressionSystem
        The model.
    op : OperatingPoint
        The equilibrium.
    pade_order : int, default 8
        Padé order of the line's delays.
    """
    _checks.instance("op", op, OperatingPoint)
    parts = [np.array([op.m_dot, op.p_2] if system.has_plenum else [op.m_dot])]
    if system.discharge or system.suction:
        chain, d = _chain_block(system, checked_order(pade_order))
        u = []
        if system.discharge:
            m_in = op.m_dot - op.m_bleed  # and p_2, or without a plenum ṁ_t = ṁ_in
            u += [m_in, op.p_2 if system.has_plenum else m_in]
        if system.suction:
            u += [op.m_dot, system.p_ambient,
                  *([op.m_recycle] if system.recycle_valve is not None else [])]
        parts.append(_chain_steady(system, op, chain, d, np.array(u)))
    if system.rotor is not None:
        parts.append(np.array([op.speed]))
    positions = {"throttle_opening": op.throttle_opening, "bleed_opening": op.bleed_opening,
                 "ccv_opening": op.ccv_opening, "recycle_opening": op.recycle_opening}
    parts += [np.array([positions[name]]) for name in system.valve_inputs
              if system.actuator(name).is_dynamic]
    return np.concatenate(parts)


def _chain_steady(system, op, chain, d, u):
    """The chain's steady state for the inputs ``u``. Without a plenum both ends of the
    discharge chain take flows: its pressure level (the gas it holds) is an integrator, A is
    singular, and the level is the one that gives ``op.p_2`` at the throttle."""
    if system.has_plenum:
        return -np.linalg.solve(chain.A, chain.B @ u)
    psi_t = op.p_2 - chain.D[1] @ u - d[1] @ u[:2]  # the chain's part of p_2: C x
    x, *_ = np.linalg.lstsq(np.vstack([chain.A, chain.C[1]]),
                            np.concatenate([-chain.B @ u, [psi_t]]), rcond=None)
    return x

