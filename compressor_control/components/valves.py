"""Valves: static mass-flow laws ṁ(p_up, p_down, opening) in kg/s, written once.

The laws are compiled functions (:func:`valve_flow`, :func:`series_loss`) that the
simulator's kernel calls; the classes below validate their arguments and call the same
functions for the Python model (equilibria, linearisation, plots). Each valve offers
:meth:`mass_flow`, its partial derivatives :meth:`flow_derivatives` (for the analytic
linearisation) and the inverse :meth:`upstream_pressure` (for equilibria). Flow from
``p_up`` to ``p_down`` is positive; reverse flow is the same law with the ends exchanged.
"""

import math
from dataclasses import dataclass, field
from typing import ClassVar, Literal, NamedTuple

import numpy as np
from numba import njit
from scipy.optimize import brentq

from .. import _checks
from .._jit import INLINE, INNER, INNER_INLINE, LAW
from ..errors import ParameterError
from .gas import Gas
from .rig_form import RigForm, RigKey

__all__ = ["VALVE_LAWS", "IECValve", "SquareRootThrottle"]

#: N6 of IEC 60534-2-1 for Kv, kg/h, kPa and kg/m³, converted to kg/s and Pa.
N6_SI = 3.16 / 3600.0 / math.sqrt(1000.0)

#: The kinds of valve law, told apart at run time, so that one compiled kernel serves every
#: valve: none (a valve the system does not have: no flow), the square-root law, IEC 60534-2-1.
NO_VALVE_KIND, SQUARE_ROOT_KIND, IEC_KIND = 0, 1, 2


class ValveLaw(NamedTuple):
    """A valve's parameters as the compiled law takes them: its kind, then the fields that
    kind reads (the others 0). One type for every valve, so the kernel is compiled once."""

    kind: int                       #: NO_VALVE_KIND, SQUARE_ROOT_KIND or IEC_KIND
    gain: float = 0.0               #: square root: k in kg/(s √Pa)
    kv: float = 0.0                 #: IEC: rated Kv in m³/h
    choked_ratio: float = 0.0       #: IEC: F_γ x_T
    flow_constant: float = 0.0      #: IEC: N6/√(R T) of the inlet gas, kg/s per (m³/h · Pa)
    equal_percentage: bool = False  #: IEC: trim Kv R^(y - 1) instead of Kv y
    log_rangeability: float = 0.0   #: IEC: ln R of the equal-percentage trim


#: The law of a valve a system does not have.
NO_VALVE = ValveLaw(NO_VALVE_KIND)


@njit(**INNER)
def _square_root_flow(v, p_up, p_down, opening):
    dp = p_up - p_down
    root = math.sqrt(abs(dp))
    slope = v.gain * opening / (2.0 * root) if root > 0.0 else math.inf
    return (v.gain * opening * math.copysign(root, dp), slope, -slope,
            v.gain * math.copysign(root, dp))


@njit(**INNER)
def _trim(v, opening):
    """(Kv(y)/Kv, its derivative in y) of an IEC valve's inherent trim: y (linear) or
    R^(y - 1) (equal percentage)."""
    if v.equal_percentage:
        trim = math.exp((opening - 1.0) * v.log_rangeability)
        return trim, trim * v.log_rangeability
    return opening, 1.0


@njit(**LAW)
def _trims(v, openings, out):
    for i in range(openings.size):
        out[i] = _trim(v, openings[i])[0]


@njit(**INNER)
def _iec_flow(v, p_up, p_down, opening):
    """IEC 60534-2-1: ṁ = c Kv(y) p_hi g(x), g = Y(x) √x, x = 1 - p_lo/p_hi, c = N6/√(R T)."""
    trim, dtrim = _trim(v, opening)
    kv = v.kv * trim
    dkv = v.kv * dtrim
    direction = 1.0 if p_up >= p_down else -1.0
    hi = max(p_up, p_down)
    lo = min(p_up, p_down)
    fx = v.choked_ratio
    xs = min((hi - lo) / hi, fx)
    root = math.sqrt(xs)
    g = (1.0 - xs / (3.0 * fx)) * root
    # g'(x), zero once choked; infinite at zero drop.
    dg = 0.0 if xs >= fx else (1.0 / (2.0 * root) - root / (2.0 * fx) if root > 0.0
                               else math.inf)
    c = v.flow_constant
    d_hi = c * kv * (g + dg * lo / hi)  # ∂x/∂p_hi = p_lo/p_hi², ∂x/∂p_lo = -1/p_hi
    d_lo = -c * kv * dg
    d_up = d_hi if direction > 0.0 else -d_lo
    d_down = d_lo if direction > 0.0 else -d_hi
    return direction * c * kv * hi * g, d_up, d_down, direction * c * dkv * hi * g


@njit(**INLINE)
def valve_flow(v, p_up, p_down, opening):
    """(ṁ, ∂ṁ/∂p_up, ∂ṁ/∂p_down, ∂ṁ/∂opening) of the valve with law ``v`` (kg/s,
    kg/(s Pa), kg/s), in either flow direction. The pressure derivatives are infinite at
    zero drop (both laws go as √Δp there).

    The laws are functions of their own (scalar arguments: the call is cheap), so the branch
    on the kind selects one call; inlined, each law would be evaluated speculatively.
    """
    if v.kind == SQUARE_ROOT_KIND:
        return _square_root_flow(v, p_up, p_down, opening)
    if v.kind == IEC_KIND:
        return _iec_flow(v, p_up, p_down, opening)
    return 0.0, 0.0, 0.0, 0.0


@njit(**INNER_INLINE)
def valve_present(v):
    """Whether ``v`` is the law of an actual valve."""
    return v.kind != NO_VALVE_KIND


@njit(**INNER_INLINE)
def series_loss(gain, m_dot, opening):
    """(Δp, ∂Δp/∂ṁ, ∂Δp/∂opening) of a square-root valve passing ``m_dot`` (kg/s): the loss
    sign(ṁ) (ṁ/(k y))² in Pa, and its inverse flow law."""
    ky = gain * opening
    dp = math.copysign((m_dot / ky) ** 2, m_dot)
    return dp, 2.0 * abs(m_dot) / ky**2, -2.0 * dp / opening


@njit(**LAW)
def _valve_flows(v, p_up, p_down, opening, out):
    for i in range(p_up.size):
        out[0, i], out[1, i], out[2, i], out[3, i] = valve_flow(v, p_up[i], p_down[i],
                                                                opening[i])


@njit(**LAW)
def _series_losses(gain, m_dot, opening, out):
    for i in range(m_dot.size):
        out[0, i], out[1, i], out[2, i] = series_loss(gain, m_dot[i], opening[i])


def _opening(opening):
    """Validate a valve opening in [0, 1] (scalar or array)."""
    y = _checks.numbers_array("opening", opening)
    if not np.all(np.isfinite(y)) or np.any(y < 0.0) or np.any(y > 1.0):
        raise ParameterError("opening", f"must lie in [0, 1], got {opening!r}")
    return y


def _pressures(p_up, p_down):
    up, down = _checks.numbers_array("p_up", p_up), _checks.numbers_array("p_down", p_down)
    if not (np.all(np.isfinite(up)) and np.all(up > 0)):
        raise ParameterError("p_up", f"must be finite and > 0 Pa, got {p_up!r}")
    if not (np.all(np.isfinite(down)) and np.all(down > 0)):
        raise ParameterError("p_down", f"must be finite and > 0 Pa, got {p_down!r}")
    return up, down


def _apply(kernel, rows, first, **args):
    """Run a compiled array law over the broadcast arguments (in the kernel's order, named
    for messages); floats for scalar arguments."""
    arrays = _checks.broadcast(**args)
    shape = arrays[0].shape
    out = np.empty((rows, arrays[0].size))
    kernel(first, *(np.ascontiguousarray(a).ravel() for a in arrays), out)
    return tuple(float(r[0]) if not shape else r.reshape(shape) for r in out)


class _Valve:
    """The flow law of a valve from its :class:`ValveLaw` (shared by both kinds)."""

    def law(self):
        """The parameters of the compiled flow law (a :class:`ValveLaw`)."""
        raise NotImplementedError

    def _flow(self, p_up, p_down, opening):
        up, down = _pressures(p_up, p_down)
        return _apply(_valve_flows, 4, self.law(), p_up=up, p_down=down,
                      opening=_opening(opening))

    def mass_flow(self, p_up, p_down, opening):
        """Mass flow in kg/s from ``p_up`` to ``p_down`` (Pa) at ``opening`` in [0, 1].

        Parameters
        ----------
        p_up, p_down : float or array_like
            Upstream and downstream pressures in Pa.
        opening : float or array_like
            Valve opening in [0, 1].
        """
        return self._flow(p_up, p_down, opening)[0]

    def flow_derivatives(self, p_up, p_down, opening):
        """(∂ṁ/∂p_up, ∂ṁ/∂p_down, ∂ṁ/∂opening) in kg/(s Pa), kg/(s Pa), kg/s.

        Analytic, from the same law as :meth:`mass_flow`, in either flow direction; the
        pressure derivatives are infinite at zero drop, so that is refused.

        Parameters
        ----------
        p_up, p_down : float or array_like
            Upstream and downstream pressures in Pa.
        opening : float or array_like
            Valve opening in [0, 1].
        """
        if np.any(np.asarray(p_up, dtype=float) == np.asarray(p_down, dtype=float)):
            raise ParameterError("p_up", "the flow law has no derivative at zero drop")
        return self._flow(p_up, p_down, opening)[1:]


@dataclass(frozen=True)
class SquareRootThrottle(_Valve):
    """The square-root law ṁ = k·y·sign(Δp)·√|Δp|, Δp = p_up - p_down.

    Parameters
    ----------
    gain : float
        k in kg/(s·√Pa): the mass flow at full opening and 1 Pa drop.

    Notes
    -----
    ∂ṁ/∂p_up = k y / (2 √|Δp|) is unbounded at Δp = 0; linearise only at a
    non-zero pressure drop.
    """

    gain: float
    rig_form: ClassVar[RigForm] = RigForm(kind="square_root", doc="ṁ = k u √Δp", keys=(
        RigKey(name="gain", check="positive", unit="kg/(s·√Pa)", doc="k of ṁ = k u √Δp",
               required=True),))

    def __post_init__(self):
        _checks.positive("gain", self.gain)

    def law(self):
        """The parameters of the compiled flow law: a :class:`ValveLaw` of the square-root
        kind."""
        return ValveLaw(SQUARE_ROOT_KIND, gain=float(self.gain))

    def _loss(self, m_dot, opening):
        y = _opening(opening)
        if np.any(y <= 0.0):
            raise ParameterError("opening", "a valve in series needs an opening > 0")
        return _apply(_series_losses, 3, float(self.gain),
                      m_dot=_checks.finite_values("m_dot", m_dot), opening=y)

    def pressure_drop(self, m_dot, opening):
        """Δp = sign(ṁ) (ṁ/(k y))² in Pa that passes ``m_dot`` (kg/s): the valve as a loss.

        Used for a close-coupled valve in series with the compressor; the opening
        must be > 0 (a closed valve in series blocks the flow).

        Parameters
        ----------
        m_dot : float or array_like
            Mass flow in kg/s.
        opening : float or array_like
            Valve opening in [0, 1].
        """
        return self._loss(m_dot, opening)[0]

    def pressure_drop_derivatives(self, m_dot, opening):
        """(∂Δp/∂ṁ, ∂Δp/∂opening) of :meth:`pressure_drop`: 2|ṁ|/(k y)², -2 ṁ|ṁ|/(k² y³).

        Parameters
        ----------
        m_dot : float or array_like
            Mass flow in kg/s.
        opening : float or array_like
            Valve opening in [0, 1].
        """
        return self._loss(m_dot, opening)[1:]

    def upstream_pressure(self, m_dot, p_down, opening):
        """p_up in Pa that passes ``m_dot`` (kg/s) at ``opening`` into ``p_down``.

        Parameters
        ----------
        m_dot : float
            Mass flow in kg/s.
        p_down : float
            Downstream pressure in Pa.
        opening : float
            Valve opening in [0, 1].
        """
        y = float(_opening(opening))
        m = _checks.real("m_dot", m_dot)
        if y == 0.0:
            if m != 0.0:
                raise ParameterError("opening", "a closed throttle passes no flow")
            return float(p_down)
        return float(p_down) + self.pressure_drop(m, y)


@dataclass(frozen=True)
class IECValve(_Valve):
    """A control valve for compressible flow after IEC 60534-2-1.

    ṁ = N6 · Kv(y) · Y · √(x · p_up · ρ_up) with N6 = 3.16 (ṁ in kg/h, p in
    kPa, ρ in kg/m³), x = Δp/p_up, expansion factor Y = 1 - x/(3 F_γ x_T),
    F_γ = γ/1.40; choked at x >= F_γ x_T (x = F_γ x_T, Y = 2/3). Reverse flow
    (p_down > p_up) is the same law with the ends exchanged.

    Parameters
    ----------
    kv : float
        Rated flow coefficient Kv at full opening in m³/h.
    x_t : float, default 0.7
        Pressure differential ratio factor x_T at choked flow (0, 1].
    temperature : float, default 293.15
        Inlet temperature in K (the same in either flow direction).
    characteristic : {"linear", "equal_percentage"}
        Inherent trim: Kv(y) = Kv·y, or Kv·R^(y - 1), which leaks Kv/R at y = 0.
    rangeability : float, default 50
        R of the equal-percentage trim, > 1.
    gas : Gas, optional
        Working fluid (air by default).
    """

    kv: float
    x_t: float = 0.7
    temperature: float = 293.15
    characteristic: Literal["linear", "equal_percentage"] = "linear"
    rangeability: float = 50.0
    gas: Gas = field(default_factory=Gas)  # a rig file's [gas]
    rig_form: ClassVar[RigForm] = RigForm(kind="iec", doc="IEC 60534-2-1, compressible", keys=(
        RigKey(name="kv", check="positive", unit="m³/h", doc="rated flow coefficient",
               required=True),
        RigKey(name="x_t", check="positive", unit="1", doc="pressure-ratio factor at choking"),
        RigKey(name="temperature", check="positive", unit="K", doc="inlet temperature"),
        RigKey(name="characteristic", check="choice", unit="", doc="trim",
               choices=("linear", "equal_percentage")),
        RigKey(name="rangeability", check="positive", unit="1",
               doc="rangeability of the equal-percentage trim")))

    def __post_init__(self):
        _checks.positive("kv", self.kv)
        if not 0.0 < _checks.real("x_t", self.x_t) <= 1.0:
            raise ParameterError("x_t", f"must lie in (0, 1], got {self.x_t!r}")
        _checks.positive("temperature", self.temperature)
        _checks.choice("characteristic", self.characteristic, {"linear", "equal_percentage"})
        _checks.instance("gas", self.gas, Gas)
        if _checks.real("rangeability", self.rangeability) <= 1.0:
            raise ParameterError("rangeability", f"must be > 1, got {self.rangeability!r}")

    @property
    def choked_ratio(self) -> float:
        """F_γ x_T: the pressure-drop ratio x at which the flow chokes."""
        return self.gas.gamma / 1.4 * self.x_t

    def law(self):
        """The parameters of the compiled flow law: a :class:`ValveLaw` of the IEC kind."""
        return ValveLaw(IEC_KIND, kv=float(self.kv), choked_ratio=float(self.choked_ratio),
                        flow_constant=N6_SI / math.sqrt(self.gas.gas_constant
                                                        * self.temperature),
                        equal_percentage=self.characteristic == "equal_percentage",
                        log_rangeability=math.log(self.rangeability))

    def flow_coefficient(self, opening):
        """Kv(y) in m³/h of the inherent trim.

        Parameters
        ----------
        opening : float or array_like
            Valve opening in [0, 1].
        """
        y = _opening(opening)
        out = np.empty(y.size)
        _trims(self.law(), np.ascontiguousarray(y, dtype=float).reshape(-1), out)
        return self.kv * out.reshape(y.shape)

    def upstream_pressure(self, m_dot, p_down, opening):
        """p_up in Pa that passes ``m_dot`` >= 0 (kg/s) at ``opening`` into ``p_down``.

        Parameters
        ----------
        m_dot : float
            Mass flow in kg/s (>= 0).
        p_down : float
            Downstream pressure in Pa.
        opening : float
            Valve opening in [0, 1].
        """
        m = _checks.nonnegative("m_dot", m_dot)
        down = _checks.positive("p_down", p_down)
        if m == 0.0:
            return down
        if float(self.flow_coefficient(opening)) == 0.0:
            raise ParameterError("opening", "a closed valve passes no flow")
        # ṁ grows without bound in p_up (linearly once choked): expand the bracket.
        hi = 2.0 * down
        while self.mass_flow(hi, down, opening) < m:
            hi *= 2.0
        return brentq(lambda p: self.mass_flow(p, down, opening) - m, down, hi,
                      xtol=1e-12 * hi, rtol=1e-14)


#: The valve laws: those every analysis supports (the compiled valve law's kinds) and a rig
#: file's valve sections may name (``type = ...``), each with its
#: :class:`~compressor_control.components.rig_form.RigForm`.
VALVE_LAWS = (IECValve, SquareRootThrottle)
