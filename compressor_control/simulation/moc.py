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

import control as ct
import numpy as np
from scipy.optimize import brentq

from .. import _checks
from ..components.friction import KINDS, LinearFriction, check_regime, secant
from ..components.greitzer import CONVERGED, OutletEnd, ValvePositions, greitzer_rates
from ..components.line import TransmissionLine
from ..components.map_law import map_weights
from ..errors import ConvergenceError, ParameterError

__all__ = ["Boundary", "simulate_line", "simulate_system"]

#: The most steps a run may take.
MAX_STEPS = 50_000_000
#: The most node updates (steps x nodes) a run may take: each costs about 35 ns on a 2-core
#: machine (numpy over the nodes, plus about 80 µs per step), so this is a few minutes' run.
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
            memory, j_u = _unsteady(memory, q_new - q, *unsteady)
        p, q = p_new, q_new
        out[:, n] = p[0], q[0], p[-1], -q[-1]
        q_peak = max(q_peak, float(np.max(np.abs(q))))
    if not np.all(np.isfinite(out)):
        raise ParameterError("friction", "the solution became non-finite")
    check_regime(friction, q_peak, density=line.density, area=line.area, where="simulate_line")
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


def _characteristics(p, q, s, j_u, z, dx):
    """One step's characteristics: (C+, B+) arriving at nodes 1..N from upstream, (C-, B-)
    arriving at nodes 0..N-1 from downstream (p = C+ - B+ Q, p = C- + B- Q there), and the
    interior nodes' new p and Q (the ends left for their boundaries). Steady friction by the
    trapezoid on its secant ``s``, the unsteady gradient ``j_u`` at the foot; ``dx`` is a Δt
    (the reach at Courant number 1). Each field is an array over the nodes (the feet are the
    neighbouring nodes) or, off the nodes, a pair of arrays: its values at the feet of C+
    (entries 0..N-1 for nodes 1..N) and of C- (entries 1..N for nodes 0..N-1)."""
    (p_p, p_m), (q_p, q_m), (s_p, s_m), (j_p, j_m) = (
        v if isinstance(v, tuple) else (v, v) for v in (p, q, s, j_u))
    half = 0.5 * dx
    cp = p_p[:-1] + (z - half * s_p[:-1]) * q_p[:-1] - dx * j_p[:-1]
    bp = z + half * s_p[:-1]
    cm = p_m[1:] - (z - half * s_m[1:]) * q_m[1:] + dx * j_m[1:]
    bm = z + half * s_m[1:]
    q_new, p_new = np.empty_like(q_p), np.empty_like(p_p)
    q_new[1:-1] = (cp[:-1] - cm[1:]) / (bp[:-1] + bm[1:])
    p_new[1:-1] = cp[:-1] - bp[:-1] * q_new[1:-1]
    return cp, bp, cm, bm, p_new, q_new


def _friction(friction, line):
    """The friction law, checked; default the line's own (its steady resistance without
    one)."""
    if friction is None:
        friction = line.friction or LinearFriction(line.resistance)
    if not isinstance(friction, KINDS):
        raise ParameterError("friction", f"must be one of {[k.__name__ for k in KINDS]}, got "
                             f"{friction!r}")
    return friction


def _unsteady_start(friction, dt, line, nodes):
    """(the recursion's constants or None, its states, the gradient) at the start: the past
    is steady, so the unsteady friction has no memory."""
    if not hasattr(friction, "recursion"):  # steady laws
        return None, None, np.zeros(nodes)
    constants = friction.recursion(dt, line.density, line.area)
    return constants, np.zeros((constants[0].size, nodes)), np.zeros(nodes)


def _unsteady(memory, dq, decay, weight, tail, coefficient):
    """Advance the unsteady friction's exponential-sum states by a step whose flow change is
    ``dq``: (states, gradient in Pa/m)."""
    memory = decay[:, None] * memory + weight[:, None] * dq
    return memory, coefficient * (memory.sum(axis=0) + tail * dq)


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
    plenum. The Greitzer laws are the compiled ones the kernel and the Python model use.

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
    rho, z = line.density, line.Z0
    dx = line.length / reaches
    law = system.law()
    weights = np.empty((2, len(system.compressor.lines)))
    held = [None]
    recent = {}  # an RK4 step asks at 3 times, 5 times over: the commands of the last ones

    def commands(t):  # (speed, ValvePositions) at t
        if t not in recent:
            if len(recent) > 3:
                recent.clear()
            speed, y_t, y_b, y_c = (float(v(t)) if callable(v) else float(v) for v in (
                values["speed"], values["throttle_opening"], values["bleed_opening"],
                values["ccv_opening"]))
            recent[t] = speed, ValvePositions(throttle=y_t, bleed=y_b, ccv=y_c, recycle=0.0)
        speed = recent[t][0]
        if speed != held[0]:
            map_weights(law.compressor, speed, weights[0], weights[1])
            held[0] = speed
        return recent[t]

    def slope(q):
        return secant(friction, q, density=rho, area=line.area, length=line.length)

    def rates(t, m_c, p_2, c_minus, b_minus, c_plus, b_plus):
        if not p_2 > 0.0:
            raise ConvergenceError(f"simulation (MOC line) failed at t = {t:.6g} s: the plenum "
                                   "pressure p_2 fell to zero or below")
        speed, valves = commands(t)
        m_p = rho * (c_plus - p_2) / b_plus
        result = greitzer_rates(law, m_c, p_2, speed, weights, valves,
                                OutletEnd(coupled=True, psi=c_minus, k=b_minus / rho,
                                          line_inflow=m_p), law.p_ambient)
        if result.status != CONVERGED:
            raise ConvergenceError(f"simulation (MOC line) failed at t = {t:.6g} s: the "
                                   "compressor-outlet junction did not converge")
        return result

    speed0, valves0 = commands(0.0)
    op = system._equilibrium(speed0, valves0.throttle, valves0.bleed, valves0.ccv)
    m_c, p_2 = op.m_dot, op.p_2
    x = np.linspace(0.0, line.length, reaches + 1)
    flow = (op.m_dot - op.m_bleed) / rho
    q = np.full(x.size, flow)
    p = p_2 + float(slope(np.array([flow]))[0]) * flow * (line.length - x)
    unsteady, memory, j_u = _unsteady_start(friction, dt, line, q.size)
    names = ["m_c", "p_c", "p_2", "m_t", "m_p", *(["m_b"] if system.bleed_valve else [])]
    record = np.empty((len(names), steps + 1))

    def row(m, pp, r):  # the outputs, in the order of ``names``
        return [m, r.p_c, pp, r.m_t, r.m_p, *([r.m_b] if system.bleed_valve else [])]

    cp, bp, cm, bm, _, _ = _characteristics(p, q, slope(q), j_u, z, dx)
    record[:, 0] = row(m_c, p_2, rates(0.0, m_c, p_2, cm[0], bm[0], cp[-1], bp[-1]))
    for n in range(1, steps + 1):
        t0 = (n - 1) * dt
        cp, bp, cm, bm, p_new, q_new = _characteristics(p, q, slope(q), j_u, z, dx)
        ends = (cm[0], bm[0], cp[-1], bp[-1])

        def f(t, m, pp, ends=ends):
            r = rates(t, m, pp, *ends)
            return r.d_m, r.d_p

        k1 = f(t0, m_c, p_2)
        k2 = f(t0 + dt / 2, m_c + dt / 2 * k1[0], p_2 + dt / 2 * k1[1])
        k3 = f(t0 + dt / 2, m_c + dt / 2 * k2[0], p_2 + dt / 2 * k2[1])
        k4 = f(t0 + dt, m_c + dt * k3[0], p_2 + dt * k3[1])
        m_c += dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        p_2 += dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        r = rates(t0 + dt, m_c, p_2, *ends)
        q_new[0] = (m_c - r.m_b) / rho
        p_new[0] = r.p_c
        q_new[-1] = (cp[-1] - p_2) / bp[-1]
        p_new[-1] = p_2
        if unsteady:
            memory, j_u = _unsteady(memory, q_new - q, *unsteady)
        p, q = p_new, q_new
        record[:, n] = row(m_c, p_2, r)
    grid = dt * np.arange(steps + 1)
    outputs = np.array([np.interp(times, grid, row) for row in record])
    return outputs, outputs[[0, 2]], names
