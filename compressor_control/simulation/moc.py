"""A reference solver for one line: the method of characteristics (MOC).

The 1-D water-hammer equations of a line of length L, cross-section A, mean density ρ and
wave speed a, in pressure p and volume flow Q (positive towards x = L)::

    ∂p/∂t + (ρ a²/A) ∂Q/∂x = 0,    ∂p/∂x + (ρ/A) ∂Q/∂t + j(Q) = 0,

with j the steady friction gradient (:mod:`compressor_control.components.friction`), hold along
the characteristics dx/dt = ±a as  dp ± Z dQ ± a j(Q) dt = 0  (Z = ρ a/A = Z0). On a grid of N
reaches and the step Δt = L/(N a) (Courant number 1) the characteristics run exactly from node
to node, so without friction the scheme is exact at the nodes; the friction term is integrated
along each characteristic by the trapezoidal rule on its secant j(Q)/Q taken at the foot, which
is second order for linear friction (tested: the telegraph equation's decay and frequency).
Laminar unsteady friction (:class:`~compressor_control.components.friction.ZielkeFriction`)
adds Zielke's convolution, run recursively term by term of its exponential sum and taken at
the foot of each characteristic (tested against the exact laminar line's input impedance).
Turbulent unsteady friction
(:class:`~compressor_control.components.friction.VardyBrownFriction`) runs the same way on an
exponential sum of its weighting function.

With ``convective=True`` the convective terms are kept: the characteristics run at
dx/dt = V ± a (V = Q/A), the compatibility equations stay dp ± Z dQ ± a j dt = 0, and their
feet, off the nodes now, are found by linear space-line interpolation (Wylie & Streeter's
method of specified time intervals) with the step shortened to Courant number
a Δt/Δx = ``courant`` < 1 so that every foot stays within its reach. A wave then takes L/(a + V)
downstream and L/(a - V) upstream (tested).

Each end prescribes its flow or its pressure, constant or a function of time; flows are
reported as the two-port does, positive *into* the line (``q_i = Q(0)``, ``q_j = -Q(L)``).
"""

from dataclasses import dataclass
from typing import NamedTuple

import control as ct
import numpy as np
from numba import njit
from scipy.optimize import brentq

from .. import _checks
from .._jit import INLINE, INNER_INLINE, KERNEL
from ..components.friction import (
    KINDS,
    LinearFriction,
    power_secant,
    secant,
    secant_power,
)
from ..components.greitzer import (
    CONVERGED,
    GreitzerRates,
    OutletEnd,
    ValvePositions,
    greitzer_rates,
)
from ..components.line import TransmissionLine
from ..components.map_law import map_weights
from ..errors import ConvergenceError, ParameterError
from . import pack

__all__ = ["Boundary", "simulate_line", "simulate_system"]

#: The most steps a run may take.
MAX_STEPS = 50_000_000
#: The most node updates (steps x nodes) a run may take: in :func:`simulate_line` each costs
#: about 35 ns on a 2-core machine (numpy over the nodes, plus about 80 µs per step), so this
#: is a few minutes' run (:func:`simulate_system`'s compiled march is faster).
MAX_NODE_STEPS = 2_000_000_000


def _refuse_too_big(steps, reaches, dt):
    """Refuse a run over MAX_STEPS or MAX_NODE_STEPS by name, before anything is allocated."""
    if steps > MAX_STEPS:
        raise ParameterError("reaches", f"{steps:.3g} steps of {dt:.3g} s, more than "
                             f"MAX_STEPS = {MAX_STEPS:.0e}: fewer reaches or a shorter run")
    if steps * (reaches + 1) > MAX_NODE_STEPS:
        raise ParameterError("reaches", f"{steps:.3g} steps of {reaches + 1} nodes, more "
                             f"than MAX_NODE_STEPS = {MAX_NODE_STEPS:.0e} node updates: "
                             "fewer reaches or a shorter run")


@dataclass(frozen=True)
class Boundary:
    """What one end of the line prescribes.

    Parameters
    ----------
    kind : {"flow", "pressure"}
        The end's flow into the line (m³/s) or its pressure (Pa) is given.
    value : float or callable
        A constant, or a function of time t (s).
    """

    kind: str
    value: object

    def __post_init__(self):
        _checks.choice("kind", self.kind, {"flow", "pressure"})
        if not callable(self.value):
            object.__setattr__(self, "value", _checks.real("value", self.value))

    def at(self, t: float) -> float:
        """The prescribed value at time ``t`` (s).

        Parameters
        ----------
        t : float
            Time in s.
        """
        value = float(self.value(t)) if callable(self.value) else self.value
        if not np.isfinite(value):
            raise ParameterError("value", f"the {self.kind} at t = {t:g} s is not finite")
        return value


def simulate_line(line: TransmissionLine, t_final: float, *, inlet: Boundary,
                  outlet: Boundary, reaches: int = 64, friction=None,
                  initial_state=None, convective: bool = False,
                  courant: float | None = None) -> ct.TimeResponseData:
    """Time response of ``line`` alone by the method of characteristics.

    Parameters
    ----------
    line : TransmissionLine
        Its length, area, density and speed of sound (the Krus model's filters play no part).
    t_final : float
        End time in s.
    inlet, outlet : Boundary
        What the ends i (x = 0) and j (x = L) prescribe. Flows are positive into the line.
    reaches : int, default 64
        N; the step is L/(N c0), Courant number 1.
    friction : friction law, optional
        One of :data:`compressor_control.components.friction.KINDS`; default
        the line's own law (``line.friction``), or ``LinearFriction(line.resistance)``.
    initial_state : (array_like, array_like), optional
        p (Pa) and Q (m³/s, towards x = L) at the N + 1 nodes; default the steady flow that
        the boundaries give at t = 0 (which needs at least one pressure end). The past is taken
        as steady: unsteady friction starts without memory.
    convective : bool, default False
        Keep the convective terms (characteristics at V ± a).
    courant : float, optional
        a Δt/Δx in (0, 1]; default 1 without the convective terms, 0.8 with them (the
        flow's Mach number may then reach 0.25). Below 1 the feet are interpolated.

    Returns
    -------
    control.TimeResponseData
        At every step: outputs ``p_i``, ``q_i``, ``p_j``, ``q_j`` (Pa, m³/s, flows into the
        line); ``params`` holds the step, the reaches, the nodes' positions ``x`` and the last
        profiles ``p`` and ``Q``.

    Raises
    ------
    ParameterError
        Naming the argument: a bad line, boundary, reach count, friction law or initial state,
        a run over :data:`MAX_STEPS` steps, or a non-finite result.
    """
    _checks.instance("line", line, TransmissionLine)
    _checks.instance("inlet", inlet, Boundary)
    _checks.instance("outlet", outlet, Boundary)
    t_final = _checks.positive("t_final", t_final)
    reaches = _checks.integer("reaches", reaches, 1)
    friction = _friction(friction, line)
    convective = _checks.boolean("convective", convective)
    courant = (0.8 if convective else 1.0) if courant is None else courant
    if not 0.0 < _checks.real("courant", courant) <= 1.0:
        raise ParameterError("courant", f"must be in (0, 1], got {courant!r}")
    dx = line.length / reaches
    dt = courant * dx / line.speed_of_sound
    steps = int(np.ceil(t_final / dt - 1e-9))
    _refuse_too_big(steps, reaches, dt)
    z = line.Z0

    def slope(q):
        return secant(friction, q, density=line.density, area=line.area, length=line.length)

    p, q = _initial(line, inlet, outlet, reaches, initial_state, slope)
    out = np.empty((4, steps + 1))
    out[:, 0] = p[0], q[0], p[-1], -q[-1]
    unsteady, memory, j_u = _unsteady_start(friction, dt, line, q.size)
    q_peak = float(np.max(np.abs(q)))
    for n in range(1, steps + 1):
        t = n * dt
        if convective or courant < 1.0:
            feet = _feet(p, q, slope(q), j_u, courant, q / (line.area * line.speed_of_sound)
                         if convective else np.zeros(q.size))
            cp, bp, cm, bm, p_new, q_new = _characteristics(*feet, z, courant * dx)
        else:
            cp, bp, cm, bm, p_new, q_new = _characteristics(p, q, slope(q), j_u, z, dx)
        if inlet.kind == "flow":
            q_new[0] = inlet.at(t)
            p_new[0] = cm[0] + bm[0] * q_new[0]
        else:
            p_new[0] = inlet.at(t)
            q_new[0] = (p_new[0] - cm[0]) / bm[0]
        if outlet.kind == "flow":
            q_new[-1] = -outlet.at(t)
            p_new[-1] = cp[-1] - bp[-1] * q_new[-1]
        else:
            p_new[-1] = outlet.at(t)
            q_new[-1] = (cp[-1] - p_new[-1]) / bp[-1]
        if unsteady:
            j_u = unsteady_step(memory, q_new, q, *unsteady, np.empty(q.size))
        p, q = p_new, q_new
        out[:, n] = p[0], q[0], p[-1], -q[-1]
        q_peak = max(q_peak, float(np.max(np.abs(q))))
    if not np.all(np.isfinite(out)):
        raise ParameterError("friction", "the solution became non-finite")
    friction.check_regime(q_peak, density=line.density, area=line.area, where="simulate_line")
    time = dt * np.arange(steps + 1)
    return ct.TimeResponseData(time, out, output_labels=["p_i", "q_i", "p_j", "q_j"],
                               title="compressor_control.moc", sysname="line", issiso=False,
                               params={"step": dt, "reaches": reaches,
                                       "x": np.linspace(0.0, line.length, reaches + 1),
                                       "p": p, "Q": q})


def _feet(p, q, s, j_u, courant, mach):
    """The values at the feet of the characteristics, by linear interpolation within each
    reach: for C+ (arriving at nodes 1..N) the foot lies θ (1 + M) of a reach upstream, for C-
    (at nodes 0..N-1) θ (1 - M) downstream, θ the Courant number and M = V/a, itself
    interpolated at the foot. Returns the four fields at the C+ feet and at the C- feet, each
    as one array over the nodes (the ends' unused entries zero), as
    :func:`_characteristics` takes them."""
    if np.any(courant * (1.0 + np.abs(mach)) > 1.0):
        raise ConvergenceError(f"courant: the flow reached Mach {np.max(np.abs(mach)):.3g}, "
                               "so a foot left its reach: a smaller courant")
    up = courant * (1.0 + mach[1:]) / (1.0 + courant * (mach[1:] - mach[:-1]))
    down = courant * (1.0 - mach[:-1]) / (1.0 + courant * (mach[1:] - mach[:-1]))
    fields = []
    for values in (p, q, s, j_u):
        plus, minus = np.zeros_like(values), np.zeros_like(values)
        plus[:-1] = values[1:] - up * (values[1:] - values[:-1])  # C+ arriving at node k + 1
        minus[1:] = values[:-1] + down * (values[1:] - values[:-1])  # C- arriving at node k
        fields.append((plus, minus))
    return fields


class Characteristics(NamedTuple):
    """One step's characteristics over a line of N reaches: C+ and B+ arriving at nodes
    1..N from upstream, C- and B- arriving at nodes 0..N-1 from downstream (p = C+ - B+ Q,
    p = C- + B- Q there; N entries each), and the new p and Q at the N + 1 nodes (the ends
    left for their boundaries)."""

    c_plus: np.ndarray
    b_plus: np.ndarray
    c_minus: np.ndarray
    b_minus: np.ndarray
    p: np.ndarray
    q: np.ndarray


def characteristics_for(nodes):
    """Empty :class:`Characteristics` of a line of ``nodes`` nodes."""
    reaches = nodes - 1
    return Characteristics(c_plus=np.empty(reaches), b_plus=np.empty(reaches),
                           c_minus=np.empty(reaches), b_minus=np.empty(reaches),
                           p=np.empty(nodes), q=np.empty(nodes))


@njit(**INLINE)
def characteristics(plus, minus, z, dx, out):
    """One step's :class:`Characteristics` into ``out``. ``plus`` and ``minus`` are the
    fields (p, Q, the steady friction's secant, the unsteady gradient; arrays over the nodes)
    at the feet of C+ (entries 0..N-1 for nodes 1..N) and of C- (entries 1..N for nodes
    0..N-1): on the grid at Courant number 1 the feet are the neighbouring nodes, and both
    are the nodes' own values. Steady friction by the trapezoid on its secant, the unsteady
    gradient at the foot; ``dx`` is a Δt (the reach at Courant number 1)."""
    (p_p, q_p, s_p, j_p), (p_m, q_m, s_m, j_m) = plus, minus
    half = 0.5 * dx
    n = out.c_plus.size
    for k in range(n):
        out.c_plus[k] = p_p[k] + (z - half * s_p[k]) * q_p[k] - dx * j_p[k]
        out.b_plus[k] = z + half * s_p[k]
        out.c_minus[k] = p_m[k + 1] - (z - half * s_m[k + 1]) * q_m[k + 1] + dx * j_m[k + 1]
        out.b_minus[k] = z + half * s_m[k + 1]
    for k in range(1, n):
        out.q[k] = (out.c_plus[k - 1] - out.c_minus[k]) / (out.b_plus[k - 1] + out.b_minus[k])
        out.p[k] = out.c_plus[k - 1] - out.b_plus[k - 1] * out.q[k]
    return out


def _characteristics(p, q, s, j_u, z, dx):
    """:func:`characteristics` of the nodes' fields (each an array over the nodes, or, off
    the nodes, the pair of its values at the feet of C+ and of C-), into new arrays."""
    fields = [v if isinstance(v, tuple) else (v, v) for v in (p, q, s, j_u)]
    plus, minus = (tuple(f[side] for f in fields) for side in (0, 1))
    return characteristics(plus, minus, z, dx, characteristics_for(np.shape(fields[0][0])[0]))


def _friction(friction, line):
    """The friction law, checked; default the line's own (its steady resistance without
    one)."""
    if friction is None:
        friction = line.friction or LinearFriction(line.resistance)
    if not isinstance(friction, KINDS):
        raise ParameterError("friction", f"must be one of {[k.__name__ for k in KINDS]}, got "
                             f"{friction!r}")
    return friction


def _recursion_of(friction, dt, line):
    """The unsteady friction's recursion at the step ``dt``: (decay factors, increment
    weights, tail weight, coefficient); no terms for a steady law."""
    if not hasattr(friction, "recursion"):  # steady laws
        return np.empty(0), np.empty(0), 0.0, 0.0
    return friction.recursion(dt, line.density, line.area)


def _unsteady_start(friction, dt, line, nodes):
    """(the recursion's constants or None, its states, the gradient) at the start: the past
    is steady, so the unsteady friction has no memory."""
    constants = _recursion_of(friction, dt, line)
    terms = constants[0].size
    return (constants if terms else None), np.zeros((terms, nodes)), np.zeros(nodes)


@njit(**INLINE)
def unsteady_step(memory, q_new, q, decay, weight, tail, coefficient, gradient):
    """Advance the unsteady friction's exponential-sum states (``memory``: terms x nodes) by
    a step from flows ``q`` to ``q_new``, in place; the unsteady gradient (Pa/m) at each node
    into ``gradient``."""
    for k in range(q.size):
        dq = q_new[k] - q[k]
        total = 0.0
        for i in range(decay.size):
            memory[i, k] = decay[i] * memory[i, k] + weight[i] * dq
            total += memory[i, k]
        gradient[k] = coefficient * (total + tail * dq)
    return gradient


def _initial(line, inlet, outlet, reaches, initial_state, slope):
    """(p, Q) at the nodes at t = 0: given, or the steady flow the boundaries set."""
    x = np.linspace(0.0, line.length, reaches + 1)
    if initial_state is not None:
        try:
            p, q = (np.array(v, dtype=float) for v in initial_state)
        except (TypeError, ValueError):
            raise ParameterError("initial_state", "must be (p, Q), two arrays of the nodes' "
                                 "values") from None
        if p.shape != x.shape or q.shape != x.shape or not (
                np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
            raise ParameterError("initial_state", f"needs finite p and Q at the {x.size} "
                                 "nodes")
        return p, q

    def drop(flow):  # steady p(0) - p(L) for a uniform flow
        return float(slope(np.array([flow]))[0]) * flow * line.length

    kinds = (inlet.kind, outlet.kind)
    if kinds == ("flow", "flow"):
        raise ParameterError("initial_state", "two flow ends fix no pressure level: give the "
                             "initial state")
    if kinds == ("pressure", "pressure"):
        dp = inlet.at(0.0) - outlet.at(0.0)
        flow, top = 0.0, float(np.sign(dp))
        if dp != 0.0:
            for _ in range(200):  # bracket the flow whose friction drop is dp
                if abs(drop(top)) >= abs(dp):
                    break
                top *= 2.0
            else:
                raise ParameterError("friction", f"no steady flow carries a drop of {dp:g} Pa "
                                     "(without friction none does): give the initial state")
            flow = brentq(lambda f: drop(f) - dp, 0.0, top, xtol=1e-300, rtol=1e-14)
        base = outlet.at(0.0)
    elif inlet.kind == "flow":
        flow, base = inlet.at(0.0), outlet.at(0.0)
    else:
        flow = -outlet.at(0.0)
        base = inlet.at(0.0) - drop(flow)
    q = np.full(x.size, flow)
    p = base + drop(flow) * (1.0 - x / line.length)
    return p, q


def system_run_size(line, t_final, reaches):
    """(steps, step in s) of :func:`simulate_system` on ``line`` to ``t_final`` (s), a run
    too big refused by name."""
    reaches = _checks.integer("reaches", reaches, 1)
    dt = line.length / reaches / line.speed_of_sound
    steps = int(np.ceil(t_final / dt - 1e-9))
    _refuse_too_big(steps, reaches, dt)
    return steps, dt


def simulate_system(system, times, values, *, reaches: int = 32, friction=None):
    """The compression system with its line solved by the method of characteristics.

    Called by :func:`~compressor_control.simulate` with ``line_model="moc"``. Each MOC step
    Δt = τ/N advances the line's interior along its characteristics, then the Greitzer states
    (ṁ_c, p_2) by the classical Runge–Kutta method with the line's ends closed by the
    characteristics arriving at them: p_i = C⁻ + B⁻ q_i at the compressor (the outlet junction,
    with a bleed valve, solved by the Greitzer block's own law) and q_j from p_j = p_2 at the
    plenum. The march is compiled (:func:`march`, :data:`MARCH_CHUNK` steps a call, the
    commands tabulated at each step's start, middle and end); its Greitzer laws are the ones
    the kernel and the Python model use, and its characteristics and unsteady friction the
    ones :func:`simulate_line` steps.

    Parameters
    ----------
    system : CompressionSystem
        With a pipeline; without actuators (valves follow their commands).
    times : numpy.ndarray
        Output times in s, from 0.
    values : mapping
        ``speed`` and the valve commands: constants or functions of time.
    reaches : int, default 32
        N reaches of the line.
    friction : friction law, optional
        As for :func:`simulate_line`; default the line's own.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray, list)
        Outputs (m_c, p_c, p_2, m_t, m_p and m_b with a bleed valve) and states (m_c, p_2) at
        ``times``, and the output names.

    Raises
    ------
    ConvergenceError
        If the outlet junction does not converge or p_2 falls to zero.
    """
    line = system.pipeline
    steps, dt = system_run_size(line, times[-1], reaches)
    friction = _friction(friction, line)
    march_line = _march_line(line, friction, dt, reaches)
    law = pack.canonical(system.law())  # the kernel's types: its compiled laws serve here
    op = system._equilibrium(*(float(v) for v in _commands(values, 1, 1, dt)[:, 0, 0]))
    nodes = reaches + 1
    flow = (op.m_dot - op.m_bleed) / line.density
    state = March(
        p=op.p_2 + float(secant(friction, flow, density=line.density, area=line.area,
                                length=line.length)) * flow * (
            line.length - np.linspace(0.0, line.length, nodes)),
        q=np.full(nodes, flow), slope=np.empty(nodes), gradient=np.zeros(nodes),
        memory=np.zeros((march_line.decay.size, nodes)), ends=characteristics_for(nodes),
        weights=np.empty((2, len(system.compressor.lines))),
        greitzer=np.array([op.m_dot, op.p_2, np.nan]))
    names = ["m_c", "p_c", "p_2", "m_t", "m_p", *(["m_b"] if system.bleed_valve else [])]
    record = np.empty((len(names), steps + 1))
    for first in range(1, steps + 1, MARCH_CHUNK):
        count = min(MARCH_CHUNK, steps + 1 - first)
        status, t = march(law, march_line, state, _commands(values, first, count, dt), first,
                          record)
        if status == P2_LOST:
            raise ConvergenceError(f"simulation (MOC line) failed at t = {t:.6g} s: the plenum "
                                   "pressure p_2 fell to zero or below")
        if status != CONVERGED:
            raise ConvergenceError(f"simulation (MOC line) failed at t = {t:.6g} s: the "
                                   "compressor-outlet junction did not converge")
    grid = dt * np.arange(steps + 1)
    outputs = np.array([np.interp(times, grid, row) for row in record])
    return outputs, outputs[[0, 2]], names


#: Steps per compiled call of :func:`march` (the commands of a chunk are tabulated at once).
MARCH_CHUNK = 4096
#: :func:`march`'s status when p_2 fell to zero or below (else CONVERGED, or the outlet
#: junction's NOT_CONVERGED).
P2_LOST = -1
#: The command rows of :func:`march`, in the order of ValvePositions less the recycle valve
#: (the MOC line takes no suction chain).
COMMANDS = ("speed", "throttle_opening", "bleed_opening", "ccv_opening")
_GREITZER_M, _GREITZER_P, _HELD_SPEED = 0, 1, 2


class MarchLine(NamedTuple):
    """The line's constants in :func:`march`."""

    density: float      #: ρ in kg/m³
    z: float            #: Z0 in Pa·s/m³
    dx: float           #: the reach in m (Courant number 1)
    dt: float           #: the step in s
    secant: float       #: the steady friction's j(Q)/Q = secant abs(Q)^exponent
    exponent: float
    decay: np.ndarray   #: the unsteady friction's recursion (no terms for a steady law)
    weight: np.ndarray
    tail: float
    coefficient: float


class March(NamedTuple):
    """What :func:`march` carries from step to step (updated in place)."""

    p: np.ndarray          #: the nodes' pressures in Pa
    q: np.ndarray          #: and volume flows in m³/s (towards the plenum)
    slope: np.ndarray      #: the steady friction's secant at the nodes
    gradient: np.ndarray   #: the unsteady friction's gradient at the nodes in Pa/m
    memory: np.ndarray     #: its exponential-sum states, terms x nodes
    ends: Characteristics  #: the step's characteristics
    weights: np.ndarray    #: the map's interpolation weights at the held speed
    greitzer: np.ndarray   #: ṁ_c (kg/s), p_2 (Pa) and the speed the weights hold


@njit(**KERNEL)
def march(law, line, state, commands, first, record):
    """Steps ``first`` .. of the system with its line by the method of characteristics (one
    per column of ``commands``, :func:`_commands`), the outputs of each step's end into its
    column of ``record`` (and the start's into column 0 with the first step); ``state`` (a
    :class:`March`) carries on. Returns (CONVERGED, 0), or the status and time of a
    failure (:data:`P2_LOST`, NOT_CONVERGED)."""
    dt, rho, g, ends = line.dt, line.density, state.greitzer, state.ends
    for i in range(commands.shape[1]):
        n = first + i
        t0 = (n - 1) * dt
        power_secant(state.q, line.secant, line.exponent, state.slope)
        nodes = (state.p, state.q, state.slope, state.gradient)
        characteristics(nodes, nodes, line.z, line.dx, ends)
        if n == 1:  # the start's outputs
            r = _system_rates(law, line, state, commands[:, i, 0], g[_GREITZER_M],
                              g[_GREITZER_P])
            if r.status != CONVERGED:
                return r.status, 0.0
            _record(record, 0, g[_GREITZER_M], g[_GREITZER_P], r)
        m_c, p_2 = g[_GREITZER_M], g[_GREITZER_P]
        start, middle, end = commands[:, i, 0], commands[:, i, 1], commands[:, i, 2]
        k1 = _system_rates(law, line, state, start, m_c, p_2)
        if k1.status != CONVERGED:
            return k1.status, t0
        k2 = _system_rates(law, line, state, middle, m_c + dt / 2 * k1.d_m,
                           p_2 + dt / 2 * k1.d_p)
        if k2.status != CONVERGED:
            return k2.status, t0 + dt / 2
        k3 = _system_rates(law, line, state, middle, m_c + dt / 2 * k2.d_m,
                           p_2 + dt / 2 * k2.d_p)
        if k3.status != CONVERGED:
            return k3.status, t0 + dt / 2
        k4 = _system_rates(law, line, state, end, m_c + dt * k3.d_m, p_2 + dt * k3.d_p)
        if k4.status != CONVERGED:
            return k4.status, t0 + dt
        m_c += dt / 6 * (k1.d_m + 2 * k2.d_m + 2 * k3.d_m + k4.d_m)
        p_2 += dt / 6 * (k1.d_p + 2 * k2.d_p + 2 * k3.d_p + k4.d_p)
        r = _system_rates(law, line, state, end, m_c, p_2)
        if r.status != CONVERGED:
            return r.status, t0 + dt
        g[_GREITZER_M], g[_GREITZER_P] = m_c, p_2
        last = ends.q.size - 1
        ends.q[0], ends.p[0] = (m_c - r.m_b) / rho, r.p_c
        ends.q[last], ends.p[last] = (ends.c_plus[-1] - p_2) / ends.b_plus[-1], p_2
        if line.decay.size:
            unsteady_step(state.memory, ends.q, state.q, line.decay, line.weight, line.tail,
                          line.coefficient, state.gradient)
        for j in range(state.p.size):
            state.p[j], state.q[j] = ends.p[j], ends.q[j]
        _record(record, n, m_c, p_2, r)
    return CONVERGED, 0.0


@njit(**INNER_INLINE)
def _system_rates(law, line, state, command, m_c, p_2):
    """The Greitzer block's rates with the line's ends closed by the step's characteristics
    (a :class:`GreitzerRates`; status P2_LOST where p_2 is not positive)."""
    if not p_2 > 0.0:
        return GreitzerRates(d_m=0.0, d_p=0.0, p_c=0.0, m_b=0.0, m_t=0.0, m_p=0.0, m_r=0.0,
                             status=P2_LOST)
    g, ends = state.greitzer, state.ends
    if command[0] != g[_HELD_SPEED]:
        map_weights(law.compressor, command[0], state.weights[0], state.weights[1])
        g[_HELD_SPEED] = command[0]
    m_p = line.density * (ends.c_plus[-1] - p_2) / ends.b_plus[-1]
    valves = ValvePositions(throttle=command[1], bleed=command[2], ccv=command[3], recycle=0.0)
    return greitzer_rates(law, m_c, p_2, command[0], state.weights, valves, OutletEnd(
        coupled=True, psi=ends.c_minus[0], k=ends.b_minus[0] / line.density, line_inflow=m_p),
        law.p_ambient)


@njit(**INNER_INLINE)
def _record(record, n, m_c, p_2, r):
    """The outputs (m_c, p_c, p_2, m_t, m_p, and m_b with a bleed valve) into column n."""
    record[0, n], record[1, n], record[2, n], record[3, n], record[4, n] = (
        m_c, r.p_c, p_2, r.m_t, r.m_p)
    if record.shape[0] > 5:
        record[5, n] = r.m_b


def _march_line(line, friction, dt, reaches):
    """:class:`MarchLine` of ``line`` with ``friction`` at the step ``dt``."""
    coefficient, exponent = secant_power(friction, density=line.density, area=line.area,
                                         length=line.length)
    decay, weight, tail, unsteady = _recursion_of(friction, dt, line)
    return pack.canonical(MarchLine(
        density=line.density, z=line.Z0, dx=line.length / reaches, dt=dt, secant=coefficient,
        exponent=exponent, decay=decay, weight=weight, tail=tail, coefficient=unsteady))


def _commands(values, first, count, dt):
    """The commands (rows of :data:`COMMANDS`) at the start, middle and end of the steps
    ``first`` .. ``first + count - 1`` (step n runs from (n - 1) dt to n dt): an array
    4 x count x 3."""
    start = dt * np.arange(first - 1, first - 1 + count, dtype=float)[:, None]
    t = np.hstack([start, start + dt / 2, start + dt]).reshape(-1)
    out = np.empty((len(COMMANDS), count, 3))
    for row, name in enumerate(COMMANDS):
        value = values[name]
        out[row] = (pack._evaluate(name, value, t).reshape(count, 3) if callable(value)
                    else float(value))
    return out
