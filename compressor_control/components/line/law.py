"""The Krus line of Fig. 8 as compiled laws, written once, and the paper's §4 cut-off ω_l
switched by the sign of the flow (Fig. 18; :class:`SwitchedCutoff`, :func:`with_cutoff`).

:class:`~compressor_control.TransmissionLine` builds its LTI blocks from these functions
(their coefficients are the law evaluated at unit vectors, exact because the law is linear)
and the simulator's kernel calls them at every step. Sign convention and symbols as in
:mod:`compressor_control.components.line.model`: flows entering the line are positive; the wave
leaving an end is c = p + Z0 q; the wave arriving at an end passes G (a low-pass at ω_l,
then the lead-lag (s/ω_n + 1)/(s/ω_d + 1)) and adds to H q, giving

    ψ = G e^{-τs} c_far + H q,   p = Z0 q + ψ    (the end relation, either causality).

A line with frequency-dependent friction (:func:`~.friction_fit.unsteady_filters`) has more
lead-lags in G, one per term of its fitted unsteady resistance, between the low-pass and the
steady resistance's lead-lag.

States per end: the low-pass and lead-lag of G on the arriving wave, the state of H and the
friction lead-lags, all in Pa; their order is :func:`compressor_control.signals.line_states`.
"""

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from ... import _checks
from ..._jit import INLINE, INNER_INLINE, LAW
from ...errors import ParameterError

#: The largest R/Z0 of a transmission line: beyond it no wave crosses (e^(-R/2Z0) < 2e-22) and
#: the lead-lag's ω_n = ω_d e^(R/2Z0) is far beyond any step.
MAX_LOSS = 100.0


def checked_resistance(resistance, z0: float) -> float:
    """A line's total resistance, checked: >= 0 and R/Z0 <= :data:`MAX_LOSS`.

    Parameters
    ----------
    resistance : float
        R in Pa·s/m³.
    z0 : float
        The line's impedance Z0 in Pa·s/m³.
    """
    resistance = _checks.nonnegative("resistance", resistance)
    if resistance > MAX_LOSS * z0:
        raise ParameterError("resistance", f"R/Z0 = {resistance / z0:.3g} is over "
                             f"MAX_LOSS = {MAX_LOSS:g}: no wave crosses such a line "
                             "(e^(-R/2Z0) < 2e-22); model it as a resistance")
    return resistance


class LineLaw(NamedTuple):
    """A line's parameters as the compiled laws take them (SI units)."""

    density: float             #: ρ0 in kg/m³ at the reference pressure
    sound_speed: float         #: c0 in m/s
    area: float                #: A in m²
    length: float              #: L in m
    resistance: float          #: total R in Pa·s/m³
    kappa: float               #: κ of H and ω_d
    gamma: float               #: ratio of specific heats, for the pressure-dependent line
    pressure_dependent: bool   #: ρ0, c0 and R follow the pressure (paper §4)
    friction_rates: np.ndarray        #: a_k of the unsteady friction's lead-lags in rad/s
    friction_ratios: np.ndarray  #: their high-frequency gains e^{-β_k/(2 Z0)} (empty: steady)


class LineState(NamedTuple):
    """The line's derived parameters at one pressure (rad/s, s, Pa·s/m³)."""

    density: float
    z0: float          #: ρ c / A
    tau: float         #: L / c
    resistance: float
    omega_d: float     #: 1/(κ τ), also the pole of H
    ratio: float       #: ω_d/ω_n = e^{-R/(2 Z0)}, the high-frequency gain of G
    omega_l: float     #: low-pass cut-off (inf: none)
    inverse_z0: float  #: 1/Z0 and 1/ρ: the kernel multiplies rather than divides
    inverse_density: float
    friction_rates: np.ndarray   #: a_k in rad/s
    friction_ratios: np.ndarray  #: high-frequency gains e^{-β_k/(2 Z0)}


@njit(**INLINE)
def rescaled(law, p):
    """(ρ, c, R) at pressure ``p`` (Pa): isentropic from the reference p_ref = ρ0 c0²/γ,
    ρ ∝ p^{1/γ}, c ∝ p^{(γ-1)/(2γ)}, and R ∝ ρ^{3/4} (Blasius at fixed velocity)."""
    gamma = law.gamma
    ratio = max(p, 1.0) * gamma / (law.density * law.sound_speed**2)
    density = law.density * ratio ** (1.0 / gamma)
    speed = law.sound_speed * ratio ** ((gamma - 1.0) / (2.0 * gamma))
    return density, speed, law.resistance * (density / law.density) ** 0.75


@njit(**INLINE)
def line_state(law, p, omega_l_tau):
    """The :class:`LineState` at pressure ``p`` (only read when pressure-dependent) with the
    low-pass at ω_l = ``omega_l_tau``/τ."""
    density, speed, resistance = law.density, law.sound_speed, law.resistance
    if law.pressure_dependent:
        density, speed, resistance = rescaled(law, p)
    z0 = density * speed / law.area
    tau = law.length / speed
    return LineState(density=density, z0=z0, tau=tau, resistance=resistance,
                     omega_d=1.0 / (law.kappa * tau), ratio=math.exp(-resistance / (2.0 * z0)),
                     omega_l=omega_l_tau / tau, inverse_z0=1.0 / z0,
                     inverse_density=1.0 / density, friction_rates=law.friction_rates,
                     friction_ratios=law.friction_ratios)


@njit(**INNER_INLINE)
def with_cutoff(st, omega_l_tau):
    """The line state ``st`` with its low-pass at ω_l = ``omega_l_tau``/τ."""
    return LineState(density=st.density, z0=st.z0, tau=st.tau, resistance=st.resistance,
                     omega_d=st.omega_d, ratio=st.ratio, omega_l=omega_l_tau / st.tau,
                     inverse_z0=st.inverse_z0, inverse_density=st.inverse_density,
                     friction_rates=st.friction_rates, friction_ratios=st.friction_ratios)


@njit(**INLINE)
def end_size(st):
    """The number of filter states at one end: low-pass, lead-lag, H and the friction
    lead-lags."""
    return 3 + st.friction_rates.size


@njit(**INLINE)
def arriving(st, x, e, c_delayed):
    """(ψ, input of the steady lead-lag) at the end whose states start at ``x[e]``: G on the
    delayed far wave plus the state of H."""
    y = x[e] if st.omega_l < math.inf else c_delayed
    for k in range(st.friction_rates.size):
        r = st.friction_ratios[k]
        y = (1.0 - r) * x[e + 3 + k] + r * y
    return (1.0 - st.ratio) * x[e + 1] + st.ratio * y + x[e + 2], y


@njit(**INLINE)
def end_rates(st, x, e, c_delayed, q, dx):
    """Write the derivatives of one end's filter states ``x[e:e + end_size(st)]`` into
    ``dx``; ``q`` is the flow into the line there."""
    if st.omega_l < math.inf:
        dx[e] = st.omega_l * (c_delayed - x[e])
        y = x[e]
    else:
        dx[e] = 0.0
        y = c_delayed
    for k in range(st.friction_rates.size):
        x_k, r = x[e + 3 + k], st.friction_ratios[k]
        dx[e + 3 + k] = st.friction_rates[k] * (y - x_k)
        y = (1.0 - r) * x_k + r * y
    dx[e + 1] = st.omega_d * (y - x[e + 1])
    dx[e + 2] = st.omega_d * (st.resistance * q - x[e + 2])


@njit(**INLINE)
def end_flow(p, psi, inverse_z0):
    """The volume flow (m³/s) into a line end held at pressure ``p``: (p - ψ)/Z0.

    Parameters
    ----------
    p, psi : float
        The end's pressure and ψ in Pa.
    inverse_z0 : float
        1/Z0 in m³/(s·Pa).
    """
    return (p - psi) * inverse_z0


@njit(**INLINE)
def end_pressure(psi, z0, q):
    """The pressure (Pa) at a line end with volume flow ``q`` into it: ψ + Z0 q.

    Parameters
    ----------
    psi : float
        The end's ψ in Pa.
    z0 : float
        Z0 in Pa·s/m³.
    q : float
        The volume flow into the line in m³/s.
    """
    return psi + z0 * q


@njit(**INLINE)
def leaving(st, p, q):
    """The wave c = p + Z0 q leaving an end with pressure ``p`` and inflow ``q``."""
    return p + st.z0 * q


@njit(**INNER_INLINE)
def line_ends(st, x, first, c_j_delayed, c_i_delayed, p_j):
    """(ψ_i, q_j) from the filter states ``x[first:first + 2 end_size(st)]``, the delayed
    waves and the pressure ``p_j`` prescribed at j."""
    psi_i = arriving(st, x, first, c_j_delayed)[0]
    psi_j = arriving(st, x, first + end_size(st), c_i_delayed)[0]
    return psi_i, end_flow(p_j, psi_j, st.inverse_z0)


@njit(**INNER_INLINE)
def line_rates(st, x, first, c_j_delayed, c_i_delayed, q_i, q_j, dx):
    """Write the derivatives of the filter states ``x[first:first + 2 end_size(st)]`` into
    ``dx``."""
    end_rates(st, x, first, c_j_delayed, q_i, dx)
    end_rates(st, x, first + end_size(st), c_i_delayed, q_j, dx)


@njit(**LAW)
def line_body(st, x, q_i, p_j, c_j_delayed, c_i_delayed, dx):
    """The line between its delays, flow prescribed at i and pressure at j.

    Writes the derivatives of the filter states ``x`` into ``dx`` and returns
    (p_i, q_j, c_i, c_j): the end pressure and flow and the waves leaving each end.
    """
    psi_i, q_j = line_ends(st, x, 0, c_j_delayed, c_i_delayed, p_j)
    p_i = end_pressure(psi_i, st.z0, q_i)
    line_rates(st, x, 0, c_j_delayed, c_i_delayed, q_i, q_j, dx)
    return p_i, q_j, leaving(st, p_i, q_i), leaving(st, p_j, q_j)


@dataclass(frozen=True, kw_only=True)
class SwitchedCutoff:
    """ω_l switched by the sign of the line flow (paper §4, Fig. 18), with hysteresis.

    Parameters
    ----------
    positive : float
        ω_l·τ while the flow is positive (the paper: 1.4, i.e. 31.7 rad/s).
    negative : float
        ω_l·τ during reverse flow (the paper: 4.0).
    hysteresis : float, default 0.05
        Half-width of the relay's band in kg/s: switch to ``negative`` when
        ṁ_c < -hysteresis, back to ``positive`` when ṁ_c > +hysteresis, so
        the filter does not chatter around zero flow.
    """

    positive: float
    negative: float
    hysteresis: float = 0.05

    def __post_init__(self):
        _checks.positive("positive", self.positive)
        _checks.positive("negative", self.negative)
        _checks.nonnegative("hysteresis", self.hysteresis)
