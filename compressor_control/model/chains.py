"""The piping chains as named linear blocks (:mod:`compressor_control.components.piping`).

Each line is its body between its delays, in the characteristic form that takes either end
condition (inputs: the volume flows into both ends and the delayed far waves; outputs ψ at
both ends and the waves leaving them), built from the compiled line law at unit vectors;
each node is a static block (or, with a volume, a one-state block) built from the compiled
node laws. Signal names carry the element's name (``pipeline1_q_i``, ``pipeline1_psi_j``,
...); the chains' external signals are ``m_in`` (ṁ_c less the bleed, into the discharge
chain), ``p_2`` (or, without a plenum, ``m_t`` out through the throttle), ``m_c``, ``p_1``
(when ``reservoir`` is a signal), ``m_r`` (a recycle valve's flow into the suction volume),
and they give ``p_c``, ``m_p`` (into the plenum; ``p_2`` and ``m_p`` = ``m_t`` without one),
``p_s`` (at the compressor inlet), the pressures and mass flows at every element end
(``<element>_p_i``, ``_m_i`` into the line, ``_p_j``, ``_m_j`` out of it) and the volumes'
pressures (``<element>_p``).
"""

import control as ct
import numpy as np

from ..components import interconnect, piping
from ..components.delay import Delay
from ..components.line.law import arriving, end_rates, end_size, leaving
from ..signals import line_states

__all__ = ["chain_blocks", "line_end_blocks"]


def line_end_blocks(name, line):
    """A line's body in characteristic form and its two delays, signals named ``<name>_...``.

    Parameters
    ----------
    name : str
        The element's name.
    line : TransmissionLine
        The line.
    """
    st = line._state
    n = end_size(st)
    active = line._active_states()

    def body(x, u):  # u: q_i, q_j, c_j delayed, c_i delayed
        full, dx = np.zeros(2 * n), np.zeros(2 * n)
        full[active] = x
        psi_i = arriving(st, full, 0, u[2])[0]
        psi_j = arriving(st, full, n, u[3])[0]
        end_rates(st, full, 0, u[2], u[0], dx)
        end_rates(st, full, n, u[3], u[1], dx)
        c_i = leaving(st, piping.end_pressure(psi_i, st.z0, u[0]), u[0])
        c_j = leaving(st, piping.end_pressure(psi_j, st.z0, u[1]), u[1])
        return dx[active], np.array([psi_i, psi_j, c_i, c_j])

    A, B, C, D = interconnect.linear_law_matrices(body, len(active), 4)
    signal = [f"{name}_{s}" for s in ("q_i", "q_j", "c_j_delayed", "c_i_delayed", "psi_i",
                                      "psi_j", "c_i", "c_j")]
    states = list(line_states(name, lowpass=line.omega_l < np.inf, friction=line.friction_count))
    return [ct.ss(A, B, C, D, inputs=signal[:4], outputs=signal[4:], states=states, name=name),
            Delay(line.tau, signal[6], signal[3], f"{name}_delay_ij"),
            Delay(line.tau, signal[7], signal[2], f"{name}_delay_ji")]


def _static(law, inputs, outputs, name):
    """A static block of the linear law ``law(u) -> y`` (evaluated at unit vectors)."""
    _, _, _, D = interconnect.linear_law_matrices(lambda x, u: (np.zeros(0), law(u)), 0,
                                                  len(inputs))
    return ct.ss([], [], [], D, inputs=list(inputs), outputs=list(outputs), name=name)


def _volume(point, up, down, states, name, outputs, recycle):
    """A volume node, its mass balance the compiled :func:`~compressor_control.components.
    piping.volume_rate`: state ``<name>_p``, its pressure out under ``outputs``; inputs the
    volume flows into the lines' ends there and the compressor's flow at its outlet
    (``m_in``, ṁ_c less the bleed) or inlet (``m_c``, and with a ``recycle`` valve its flow
    ``m_r``)."""
    at_inlet = ["m_c", *(["m_r"] if recycle else [])]
    inputs = [*([f"{up}_q_j"] if up else []), *([f"{down}_q_i"] if down else []),
              *({piping.OUTLET: ["m_in"], piping.INLET: at_inlet}.get(point.kind, []))]

    def law(x, u):
        value = dict(zip(inputs, u, strict=True))
        arriving = -states[up].density * value[f"{up}_q_j"] if up else 0.0
        leaving = states[down].density * value[f"{down}_q_i"] if down else 0.0
        m_c = value.get("m_in", value.get("m_c", 0.0))
        rate = piping.volume_rate(point.capacitance, point.kind, arriving, leaving, m_c, 0.0,
                                  value.get("m_r", 0.0))
        return np.array([rate]), np.full(len(outputs), x[0])

    A, B, C, D = interconnect.linear_law_matrices(law, 1, len(inputs))
    return ct.ss(A, B, C, D, inputs=inputs, outputs=list(outputs), states=[f"{name}_p"],
                 name=name)


def chain_blocks(system, *, reservoir: bool = False):
    """The named linear blocks of ``system``'s piping (see the module notes).

    Parameters
    ----------
    system : CompressionSystem
        The model.
    reservoir : bool, default False
        Take the reservoir pressure as the signal ``p_1`` (the nonlinear model); otherwise it
        is held (a deviation of zero, the linearisation).
    """
    lines, points = system.piping_nodes
    names = [name for name, _ in lines]
    states = {name: line._state for name, line in lines}
    blocks = []
    for name, line in lines:
        blocks += line_end_blocks(name, line)
        st = states[name]
        blocks.append(_static(lambda u, st=st: np.array([st.density * u[0], -st.density * u[1]]),
                              [f"{name}_q_i", f"{name}_q_j"], [f"{name}_m_i", f"{name}_m_j"],
                              f"{name}_flows"))
    recycle = system.recycle_valve is not None
    for k, point in enumerate(points):
        blocks += _node(point, names, states, reservoir, f"node{k}", recycle)
    return blocks


def _node(point, names, states, reservoir, label, recycle):
    """The blocks of one node."""
    up = names[point.upstream] if point.upstream >= 0 else None
    down = names[point.downstream] if point.downstream >= 0 else None
    a, b = (states[up] if up else None), (states[down] if down else None)
    kind, out = point.kind, []
    if point.volume is not None:  # a pressure state: the line ends see it
        pressure = [*([f"{up}_p_j"] if up else []), *([f"{down}_p_i"] if down else []),
                    *({piping.OUTLET: ["p_c"], piping.INLET: ["p_s"]}.get(kind, []))]
        out.append(_volume(point, up, down, states, point.volume,
                           [f"{point.volume}_p", *pressure], recycle))
        for line, st, end in ((up, a, "j"), (down, b, "i")):
            if line:
                out.append(_static(lambda u, st=st: np.array([piping.end_flow(
                    u[0], u[1], st.inverse_z0)]), [f"{line}_p_{end}", f"{line}_psi_{end}"],
                    [f"{line}_q_{end}"], f"{label}_{line}_{end}"))
        return out
    if kind == piping.OUTLET:  # the compressor's flow into the first line
        def outlet(u):
            q = u[0] * b.inverse_density
            p = piping.end_pressure(u[1], b.z0, q)
            return np.array([q, p, p])
        return [_static(outlet, ["m_in", f"{down}_psi_i"], [f"{down}_q_i", f"{down}_p_i", "p_c"],
                        label)]
    if kind == piping.INLET:  # the compressor draws ṁ_c from the last suction line
        def inlet(u):
            q = -u[0] * a.inverse_density
            p = piping.end_pressure(u[1], a.z0, q)
            return np.array([q, p, p])
        return [_static(inlet, ["m_c", f"{up}_psi_j"], [f"{up}_q_j", f"{up}_p_j", "p_s"],
                        label)]
    if kind == piping.JUNCTION:
        def junction(u):
            p = piping.junction_pressure(u[0], a.density * a.inverse_z0, u[1],
                                         b.density * b.inverse_z0)
            return np.array([p, p, piping.end_flow(p, u[0], a.inverse_z0),
                             piping.end_flow(p, u[1], b.inverse_z0)])
        return [_static(junction, [f"{up}_psi_j", f"{down}_psi_i"],
                        [f"{up}_p_j", f"{down}_p_i", f"{up}_q_j", f"{down}_q_i"], label)]
    if kind == piping.THROTTLE:  # the throttle's flow ṁ_t out of the last line, no plenum
        def throttle(u):
            q = -u[0] * a.inverse_density
            p = piping.end_pressure(u[1], a.z0, q)
            return np.array([q, p, p, u[0]])
        return [_static(throttle, ["m_t", f"{up}_psi_j"],
                        [f"{up}_q_j", f"{up}_p_j", "p_2", "m_p"], label)]
    if kind == piping.PLENUM:
        def plenum(u):
            q = piping.end_flow(u[0], u[1], a.inverse_z0)
            return np.array([q, u[0], -a.density * q])
        return [_static(plenum, ["p_2", f"{up}_psi_j"], [f"{up}_q_j", f"{up}_p_j", "m_p"],
                        label)]
    # The reservoir: p_1 at the first suction line's end.
    def held(u):
        p = u[0] if reservoir else 0.0
        return np.array([piping.end_flow(p, u[-1], b.inverse_z0), p])
    return [_static(held, [*(["p_1"] if reservoir else []), f"{down}_psi_i"],
                    [f"{down}_q_i", f"{down}_p_i"], label)]
