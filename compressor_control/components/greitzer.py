"""The compressor duct and plenum (Greitzer's Eqs. 1-2) and the compressor-outlet junction.

Compiled laws, written once; the simulator's kernel, the python-control block of
:meth:`~compressor_control.CompressionSystem.nonlinear_system` and the linearisation call
them. In full dimensions::

    (L_c/A_c) dṁ_c/dt = Δp_c(ṁ_c, N) - Δp_ccv(ṁ_c, u_ccv) - (p_c - p_s)
    (V_2/c_2²) dp_2/dt = ṁ_p - ṁ_t(p_2, p_1, y) - ṁ_r(p_2, p_s, y_r)

p_s is the suction pressure at the compressor inlet: p_1, or the end of a suction chain.
ṁ_r is the optional recycle valve from the plenum back to the suction volume at the
compressor inlet (its flow enters that volume's balance,
:func:`~compressor_control.components.piping.volume_rate`).
Without a line p_c = p_2 and ṁ_p = ṁ_c - ṁ_b(p_2). With a line the compressor outlet is the
line's flow-prescribed end: p_c = ψ_i + (Z0/ρ) (ṁ_c - ṁ_b(p_c)), solved by
:func:`outlet_junction`, and ṁ_p comes from the line's far end. Without a plenum (a
discharge chain ending in the throttle, Sect. 3.3) there is no p_2 state: ``plenum`` is 0 and
p_2 is the pressure the throttle junction at the chain's end sets (:func:`valve_junction`).
"""

from typing import NamedTuple

from numba import njit

from .._jit import INLINE
from .map_law import MapTable, map_point
from .valves import series_loss, valve_flow, valve_present

#: Status of :func:`outlet_junction`.
CONVERGED, NOT_CONVERGED = 0, 1


class GreitzerLaw(NamedTuple):
    """The Greitzer block's parameters as the compiled laws take them (SI units)."""

    duct: float           #: A_c/L_c in m
    plenum: float         #: c_2²/V_2 in m⁻¹ s⁻² (dp_2/dt = plenum · Δṁ); 0 without a plenum
    p_ambient: float      #: p_1 in Pa
    compressor: MapTable  #: the map
    throttle: tuple       #: plenum to ambient: a ValveLaw (square-root or IEC kind)
    bleed: tuple          #: compressor outlet to ambient: a ValveLaw, NO_VALVE if none
    ccv_gain: float       #: k of the close-coupled valve in series; 0 if none
    recycle: tuple        #: plenum to the suction volume: a ValveLaw, NO_VALVE if none


class ValvePositions(NamedTuple):
    """The valves' actual positions, in [0, 1] (the close-coupled valve's in (0, 1])."""

    throttle: float
    bleed: float
    ccv: float
    recycle: float


class OutletEnd(NamedTuple):
    """What the compressor outlet is joined to: a discharge line's characteristic end, or
    (``coupled`` False) the plenum directly."""

    coupled: bool       #: a discharge chain starts at the outlet
    psi: float          #: its ψ in Pa (p_c = ψ + k ṁ into it)
    k: float            #: its instantaneous k = Z0/ρ in Pa per kg/s
    line_inflow: float  #: ṁ_p in kg/s, the flow the chain delivers into the plenum


#: The compressor outlet on the plenum (no discharge line).
PLENUM_OUTLET = OutletEnd(coupled=False, psi=0.0, k=0.0, line_inflow=0.0)


class GreitzerRates(NamedTuple):
    """What :func:`greitzer_rates` gives, by name."""

    d_m: float    #: dṁ_c/dt in kg/s²
    d_p: float    #: dp_2/dt in Pa/s (0 without a plenum)
    p_c: float    #: compressor-outlet pressure in Pa
    m_b: float    #: bleed flow in kg/s
    m_t: float    #: throttle flow in kg/s
    m_p: float    #: flow into the plenum in kg/s
    m_r: float    #: recycle flow in kg/s, plenum to the suction volume
    status: int   #: CONVERGED, or NOT_CONVERGED where the outlet junction failed


@njit(**INLINE)
def greitzer_core(g, rise, p_c, p_s, m_p, m_out):
    """(dṁ_c/dt, dp_2/dt) of Eqs. 1-2 from the compressor rise, outlet and inlet pressures,
    plenum inflow and outflow (the throttle's and the recycle valve's); linear in its
    arguments."""
    return g.duct * (rise - (p_c - p_s)), g.plenum * (m_p - m_out)


@njit(**INLINE)
def compressor_rise(g, m_c, speed, c, dc, ccv_opening):
    """(Δp_c - Δp_ccv, its ∂/∂ṁ, ∂/∂N and ∂/∂u_ccv) with the map weights ``c``, ``dc``."""
    rise, d_m, d_n = map_point(g.compressor, m_c, speed, c, dc)
    if g.ccv_gain > 0.0:
        loss, loss_m, loss_y = series_loss(g.ccv_gain, m_c, ccv_opening)
        return rise - loss, d_m - loss_m, d_n, -loss_y
    return rise, d_m, d_n, 0.0


@njit(**INLINE)
def valve_junction(valve, p_1, psi, k, m_in, opening):
    """(p, ṁ_v, status): the pressure p = ψ + k (ṁ_in - ṁ_v(p)) at a characteristic line end
    (ψ, k = Z0/ρ) where the flow ``m_in`` arrives and the valve ``valve`` to p_1 takes ṁ_v.

    F(p) = p - ψ - k (ṁ_in - ṁ_v(p)) increases with p and changes sign between the
    valve-free pressure ψ + k ṁ_in and p_1 (where ṁ_v = 0): Newton's method with the valve's
    analytic slope, kept inside that bracket by bisection. The compressor outlet with its
    bleed valve (:func:`outlet_junction`) and a discharge line ending in the throttle
    without a plenum (ṁ_in = 0) are both this junction.
    """
    p = psi + k * m_in
    lo, hi = min(p, p_1), max(p, p_1)
    for _ in range(100):
        m_v, slope, _, _ = valve_flow(valve, p, p_1, opening)
        f = p - psi - k * (m_in - m_v)
        if f == 0.0:
            return p, m_v, CONVERGED
        if f > 0.0:
            hi = p
        else:
            lo = p
        step = f / (1.0 + k * slope)
        nxt = p - step
        if step == 0.0 or not lo <= nxt <= hi:  # infinite slope at p_1, or out of bracket
            nxt = 0.5 * (lo + hi)
        step, p = p - nxt, nxt
        if abs(step) <= 1e-10 * abs(p):
            return p, valve_flow(valve, p, p_1, opening)[0], CONVERGED
    return p, valve_flow(valve, p, p_1, opening)[0], NOT_CONVERGED


@njit(**INLINE)
def outlet_junction(g, psi, k, m_c, bleed_opening):
    """(p_c, ṁ_b, status): p_c = ψ + k (ṁ_c - ṁ_b(p_c)) with the bleed valve to ambient
    (:func:`valve_junction`; without a bleed valve p_c = ψ + k ṁ_c)."""
    if not valve_present(g.bleed):
        return psi + k * m_c, 0.0, CONVERGED
    return valve_junction(g.bleed, g.p_ambient, psi, k, m_c, bleed_opening)


@njit(**INLINE)
def greitzer_rates(g, m_c, p_2, speed, weights, valves, outlet, p_s):
    """The Greitzer block's rates and signals, a :class:`GreitzerRates`.

    ``m_c`` (kg/s), ``p_2`` (Pa) and ``speed`` (rev/min); ``weights`` the map's interpolation
    weights at that speed and their speed derivatives (two rows, :func:`~.map_law.map_weights`);
    ``valves`` the :class:`ValvePositions`; ``outlet`` an :class:`OutletEnd`: with a discharge
    line the outlet junction is solved with its ψ and k and the plenum receives its inflow,
    otherwise p_c = p_2 and the plenum receives ṁ_c - ṁ_b; ``p_s`` the suction pressure (Pa),
    into which the recycle valve returns its flow from the plenum.
    """
    m_t = valve_flow(g.throttle, p_2, g.p_ambient, valves.throttle)[0]
    m_r = valve_flow(g.recycle, p_2, p_s, valves.recycle)[0]  # (0 without a recycle valve)
    if outlet.coupled:
        p_c, m_b, status = outlet_junction(g, outlet.psi, outlet.k, m_c, valves.bleed)
        m_p = outlet.line_inflow
    else:
        p_c, status = p_2, CONVERGED
        m_b = valve_flow(g.bleed, p_2, g.p_ambient, valves.bleed)[0]
        m_p = m_c - m_b
    rise = compressor_rise(g, m_c, speed, weights[0], weights[1], valves.ccv)[0]
    d_m, d_p = greitzer_core(g, rise, p_c, p_s, m_p, m_t + m_r)
    return GreitzerRates(d_m=d_m, d_p=d_p, p_c=p_c, m_b=m_b, m_t=m_t, m_p=m_p, m_r=m_r,
                         status=status)
