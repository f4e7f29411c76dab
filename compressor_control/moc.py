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
exponential sum of its weighting function. The convective terms are not included.

Each end prescribes its flow or its pressure, constant or a function of time; flows are
reported as the two-port does, positive *into* the line (``q_i = Q(0)``, ``q_j = -Q(L)``).
"""

from dataclasses import dataclass

import control as ct
import numpy as np
from scipy.optimize import brentq

from . import _checks
from .components.friction import KINDS, LinearFriction, secant
from .components.line import TransmissionLine
from .errors import ParameterError

__all__ = ["Boundary", "simulate_line"]

#: The most steps a run may take.
MAX_STEPS = 50_000_000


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
                  initial_state=None) -> ct.TimeResponseData:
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
        ``LinearFriction(line.resistance)``, the line's own steady resistance.
    initial_state : (array_like, array_like), optional
        p (Pa) and Q (m³/s, towards x = L) at the N + 1 nodes; default the steady flow that
        the boundaries give at t = 0 (which needs at least one pressure end).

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
    friction = LinearFriction(line.resistance) if friction is None else friction
    if not isinstance(friction, KINDS):
        raise ParameterError("friction", f"must be one of {[k.__name__ for k in KINDS]}, got "
                             f"{friction!r}")
    dx = line.length / reaches
    dt = dx / line.speed_of_sound
    steps = int(np.ceil(t_final / dt - 1e-9))
    if steps > MAX_STEPS:
        raise ParameterError("reaches", f"{steps:.3g} steps of {dt:.3g} s, more than "
                             f"MAX_STEPS = {MAX_STEPS:.0e}: fewer reaches or a shorter run")
    z = line.Z0

    def slope(q):
        return secant(friction, q, density=line.density, area=line.area, length=line.length)

    p, q = _initial(line, inlet, outlet, reaches, initial_state, slope)
    out = np.empty((4, steps + 1))
    out[:, 0] = p[0], q[0], p[-1], -q[-1]
    half = 0.5 * dx
    unsteady = hasattr(friction, "recursion")  # Zielke, Vardy–Brown
    j_u = np.zeros_like(q)  # the unsteady friction gradient (Pa/m): the past was steady
    if unsteady:
        decay, weight, tail, coefficient = friction.recursion(dt, line.density, line.area)
        memory = np.zeros((decay.size, q.size))
    for n in range(1, steps + 1):
        t = n * dt
        s = slope(q)
        # C+ from the node upstream, C- from the node downstream; steady friction by the
        # trapezoid, the unsteady part at the foot.
        cp = p[:-1] + (z - half * s[:-1]) * q[:-1] - dx * j_u[:-1]
        bp = z + half * s[:-1]
        cm = p[1:] - (z - half * s[1:]) * q[1:] + dx * j_u[1:]
        bm = z + half * s[1:]
        q_new, p_new = np.empty_like(q), np.empty_like(p)
        q_new[1:-1] = (cp[:-1] - cm[1:]) / (bp[:-1] + bm[1:])
        p_new[1:-1] = cp[:-1] - bp[:-1] * q_new[1:-1]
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
            dq = q_new - q
            memory = decay[:, None] * memory + weight[:, None] * dq
            j_u = coefficient * (memory.sum(axis=0) + tail * dq)
        p, q = p_new, q_new
        out[:, n] = p[0], q[0], p[-1], -q[-1]
    if not np.all(np.isfinite(out)):
        raise ParameterError("friction", "the solution became non-finite")
    time = dt * np.arange(steps + 1)
    return ct.TimeResponseData(time, out, output_labels=["p_i", "q_i", "p_j", "q_j"],
                               title="compressor_control.moc", sysname="line", issiso=False,
                               params={"step": dt, "reaches": reaches,
                                       "x": np.linspace(0.0, line.length, reaches + 1),
                                       "p": p, "Q": q})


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
