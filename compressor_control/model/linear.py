"""The linearised compression system: analytic, from the compiled laws, joined exactly.

The Greitzer core (Eqs. 1-2, linear in the compressor rise, p_c, ṁ_p and ṁ_t) is the
compiled :func:`~compressor_control.components.greitzer.greitzer_core` at unit vectors; the
compressor, throttle and bleed enter as static gains equal to the partial derivatives their
compiled laws return; the line is its own law-built blocks with the delays. The blocks are
joined by signal name with the static loop solved exactly
(:mod:`compressor_control.components.interconnect`), as a Padé ``StateSpace`` or as an
exact-delay frequency response.
"""

import math
import warnings

import control as ct
import numpy as np

from .. import _checks
from ..components import interconnect
from ..components.delay import checked_order, pade_bandwidth
from ..components.delay_systems import from_blocks
from ..components.greitzer import compressor_rise, greitzer_core
from ..components.map_law import map_weights
from ..components.rotor import compressor_torque
from ..components.valves import valve_flow
from ..errors import ApproximationWarning, ParameterError
from ..signals import ROTOR_STATE, greitzer_states
from . import chains
from .operating_point import OperatingPoint

__all__ = ["frequency_response", "linear_blocks", "linearize", "transfer_matrix"]


def linear_blocks(system, op):
    """The named linear blocks of ``system`` around the equilibrium ``op``.

    Parameters
    ----------
    system : CompressionSystem
        The model.
    op : OperatingPoint
        The equilibrium to linearise at.
    """
    _checks.instance("op", op, OperatingPoint)
    law = system.law()
    p1 = law.p_ambient
    speed = system.compressor._check_speed(op.speed)
    c, dc = np.empty((2, len(system.compressor.lines)))
    map_weights(law.compressor, speed, c, dc)
    _, rise_m, rise_n, rise_y = compressor_rise(law, op.m_dot, speed, c, dc, op.ccv_opening)
    _, g, _, g_y = valve_flow(law.throttle, op.p_2, p1, op.throttle_opening)
    if not math.isfinite(g):
        raise ParameterError("op", "the throttle has no finite slope at zero pressure drop")
    valves = system.valve_inputs
    ccv = ["ccv_opening_actual"] if "ccv_opening" in valves else []
    suction, plenum = bool(system.suction), system.has_plenum
    recycle = system.recycle_valve is not None
    throttle = _static([[g, g_y]], ["p_2", "throttle_opening_actual"], ["m_t"], "throttle")
    parts = [_core(law._replace(p_ambient=0.0), suction, plenum, recycle),  # deviations
             _static([[rise_m, rise_n, *([rise_y] if ccv else [])]], ["m_c", "speed", *ccv],
                     ["rise"], "compressor"), *([throttle] if plenum else [])]
    # The Greitzer block with its own dynamics (finite at s = 0, unlike the bare core);
    # without a plenum the throttle is the chain end's (its p_2 from the end node).
    inputs = ["speed", *(["throttle_opening_actual"] if plenum else []), *ccv, "p_c",
              *(["m_p"] if plenum else []), *(["m_r"] if recycle else []),
              *(["p_s"] if suction else [])]
    blocks = [interconnect.state_space(parts, inputs, ["m_c", "p_2", "m_t"] if plenum else
                                       ["m_c"], pade_order=1, name="greitzer"),
              *([] if plenum else [throttle])]
    bleed = []
    if system.bleed_valve is not None:
        _, b_p, _, b_u = valve_flow(law.bleed, op.p_c, p1, op.bleed_opening)
        if not math.isfinite(b_p):
            raise ParameterError("op", "the bleed valve has no finite slope at zero drop")
        blocks.append(_static([[b_p, b_u]], ["p_c", "bleed_opening_actual"], ["m_b"], "bleed"))
        bleed = ["m_b"]
    if recycle:
        blocks.append(_recycle(system, law, op))
    if not system.discharge:
        blocks += [_static([[1.0]], ["p_2"], ["p_c"], "compressor_end"),
                   _static([[1.0, *(-1.0 for _ in bleed)]], ["m_c", *bleed], ["m_p"],
                           "plenum_inflow")]
    if system.discharge or system.suction:  # the piping, the paper's one line included
        blocks += [*chains.chain_blocks(system),
                   _static([[1.0, *(-1.0 for _ in bleed)]], ["m_c", *bleed], ["m_in"],
                           "outlet_flow")]
    if system.rotor is not None:
        blocks.append(_rotor(system.rotor_law(), op))
    return blocks + [system.actuator(name).linear_block(name) for name in valves]


def _recycle(system, law, op):
    """The recycle valve's flow ṁ_r(p_2, p_s, y_r) linearised, its partials from the
    compiled valve law at the plenum and suction-volume pressures of ``op``."""
    p_s = op.p_1 - float(system.suction_drop(op.m_dot - op.m_recycle))
    _, r_2, r_s, r_y = valve_flow(law.recycle, op.p_2, p_s, op.recycle_opening)
    if not math.isfinite(r_2):
        raise ParameterError("op", "the recycle valve has no finite slope at zero drop")
    return _static([[r_2, r_s, r_y]], ["p_2", "p_s", "recycle_opening_actual"], ["m_r"],
                   "recycle")


def _rotor(law, op):
    """The spool equation linearised: dN/dt = a (τ_d - ∂τ_c/∂ṁ ṁ - ∂τ_c/∂N N), a = 60/(2π J)."""
    _, tau_m, tau_n = compressor_torque(law, op.m_dot, op.speed)
    a = law.acceleration
    return ct.ss([[-a * tau_n]], [[-a * tau_m, a]], [[1.0]], [[0.0, 0.0]],
                 inputs=["m_c", "drive_torque"], outputs=[ROTOR_STATE], states=[ROTOR_STATE],
                 name="rotor")


def _core(law, suction=False, plenum=True, recycle=False):
    """Eqs. 1-2 as a block: states m_c, p_2 (m_c alone without a plenum); inputs rise, p_c,
    m_p, m_t (without a plenum rise, p_c), m_r with a recycle valve and p_s with a suction
    chain (else p_s = p_1, a deviation of zero); outputs the states."""
    states = list(greitzer_states(plenum))

    def core(x, u):
        m_out = (u[3] + (u[4] if recycle else 0.0)) if plenum else 0.0  # out of the plenum
        rates = greitzer_core(law, u[0], u[1], u[-1] if suction else 0.0,
                              u[2] if plenum else 0.0, m_out)
        return np.array(rates[:len(states)]), x

    inputs = ["rise", "p_c", *(["m_p", "m_t"] if plenum else []), *(["m_r"] if recycle else []),
              *(["p_s"] if suction else [])]
    A, B, C, D = interconnect.linear_law_matrices(core, len(states), len(inputs))
    return ct.ss(A, B, C, D, inputs=inputs, outputs=states, states=states, name="greitzer")


def _static(gain, inputs, outputs, name):
    return ct.ss([], [], [], np.asarray(gain, dtype=float), inputs=inputs, outputs=outputs,
                 name=name)


def linearize(system, op, pade_order: int = 8, *, delay: str = "pade"):
    """Linearisation of ``system`` around ``op``: a ``control.StateSpace`` with the line's
    delays as Padé approximants, or with ``delay="exact"`` a
    :class:`~compressor_control.delays.DelayStateSpace` with them exact.

    Inputs :attr:`~compressor_control.CompressionSystem.inputs`, outputs
    :attr:`~compressor_control.CompressionSystem.outputs`, all deviations from ``op``;
    states as :meth:`~compressor_control.CompressionSystem.states` with ``pade_order``
    (without the Padé states for ``delay="exact"``).

    Parameters
    ----------
    system : CompressionSystem
        The model.
    op : OperatingPoint
        The equilibrium to linearise at.
    pade_order : int, default 8
        Padé order of the line's delays.
    delay : {"pade", "exact"}, default "pade"
        The delays by Padé approximants, or exact.
    """
    blocks = linear_blocks(system, op)
    if _checks.choice("delay", delay, {"pade", "exact"}) == "exact":
        return from_blocks(blocks, system.inputs, system.outputs, name="linearized")
    checked_order(pade_order)
    return interconnect.state_space(blocks, system.inputs, system.outputs,
                                    pade_order=pade_order, name="linearized")


def frequency_response(system, op, omega, *, delay: str = "exact",
                       pade_order: int = 8) -> ct.FrequencyResponseData:
    """Frequency response of the linearisation of ``system`` around ``op``.

    Parameters
    ----------
    system : CompressionSystem
    op : OperatingPoint
        Linearisation point.
    omega : array_like
        Angular frequencies in rad/s.
    delay : {"exact", "pade"}
        Evaluate the line's delays exactly, or through the Padé model of :func:`linearize`.
    pade_order : int, default 8
        Padé order for ``delay="pade"``.

    Returns
    -------
    control.FrequencyResponseData
        From :attr:`~compressor_control.CompressionSystem.inputs` to
        :attr:`~compressor_control.CompressionSystem.outputs`.
    """
    omega = _checks.frequencies("omega", omega)
    _checks.choice("delay", delay, {"exact", "pade"})
    if delay == "pade":
        sys = linearize(system, op, pade_order=pade_order)
        _warn_if_pade_too_short(system, pade_order, omega)
        return ct.frd(sys(1j * omega, squeeze=False), omega, inputs=system.inputs,
                      outputs=system.outputs, name="linearized")
    return linearize(system, op, delay="exact").frequency_response(omega, name="linearized")


def _warn_if_pade_too_short(system, pade_order, omega):
    """An ApproximationWarning when ``omega`` reaches beyond where the Padé delays are within
    1 % of e^{-jωτ}."""
    if not system.delays:
        return
    top = pade_bandwidth(pade_order) / max(system.delays)  # the longest delay is the worst
    if omega[-1] > top:
        warnings.warn(ApproximationWarning(
            f"pade_order={pade_order}: the line's Padé delays are within 1 % of e^(-jωτ) up "
            f"to ω = {top:.4g} rad/s only, and omega reaches {omega[-1]:.4g} rad/s (raise "
            "pade_order or use delay='exact')"), stacklevel=4)


def transfer_matrix(system, op, s) -> np.ndarray:
    """The linearisation's transfer matrix at complex frequencies ``s`` (rad/s), the line's
    delays exact: shape (outputs, inputs, len(s)), in the order of
    :attr:`~compressor_control.CompressionSystem.outputs` and ``inputs``. Off the imaginary
    axis it serves contours that avoid poles on it (the Nyquist indentation).

    Parameters
    ----------
    system : CompressionSystem
        The model.
    op : OperatingPoint
        The equilibrium to linearise at.
    s : array_like
        Complex frequencies in rad/s.
    """
    s = np.asarray(s, dtype=complex).reshape(-1)
    if not np.all(np.isfinite(s)):
        raise ParameterError("s", "must be finite complex frequencies")
    return linearize(system, op, delay="exact")(s)
