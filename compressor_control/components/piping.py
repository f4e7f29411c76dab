"""Piping chains: transmission lines and volumes in series, on either side of the compressor.

A chain is a sequence of :class:`~compressor_control.TransmissionLine` and :class:`Volume`
elements: the discharge chain (``pipeline=``) from the compressor outlet to the plenum, the
suction chain (``suction_line=``) from the inlet reservoir (p_1) to the compressor inlet.

How the elements are joined. Every end of a Krus line is characteristic, p = ψ + k ṁ with
k = Z0/ρ and ṁ the mass flow into the line there, ψ set by the line's filter states and the
wave that left its far end τ earlier; so each end takes either causality. The points between
elements are *nodes*:

* a volume is a node with a pressure state, (V/c²) dp/dt = Σ ṁ in; the line ends on it see
  that pressure (pressure prescribed);
* two lines joined directly meet at a node without capacitance: one pressure, mass conserved,
  p = (ψ_a/k_a + ψ_b/k_b)/(1/k_a + 1/k_b) — solved exactly, no state;
* the compressor outlet prescribes the flow into the first discharge element (the duct's
  ṁ_c less the bleed), the plenum the pressure at the last; the reservoir prescribes p_1 at
  the suction chain's start and the compressor inlet the flow ṁ_c out of its end (a volume
  there also receives a recycle valve's flow from the plenum);
* without a plenum (``plenum_volume=None``, the paper's Sect. 3.3) the discharge chain's last
  line ends in the throttle to the reservoir: a node without capacitance where
  p = ψ_j - k ṁ_t(p, p_1, y), solved exactly like the bleed valve's outlet junction
  (:func:`~compressor_control.components.greitzer.valve_junction`), no state.

A chain cannot be closed where two capacitances would meet with nothing between them: two
volumes in a row, a volume next to the plenum (it is part of the plenum: add it to
``plenum_volume``), before the throttle of a chain without a plenum (it would be the plenum)
or at the reservoir (it holds p_1). Those, an empty chain and elements of
other kinds are refused by name (``pipeline[2]``).

The node kinds and their order are laid out here once; the kernel and the python-control
models take them from :func:`nodes`.
"""

from dataclasses import dataclass
from typing import NamedTuple

from numba import njit

from .. import _checks
from .._jit import INLINE
from ..errors import ParameterError
from .line import TransmissionLine
from .line.law import end_flow, end_pressure  # a line end's relation, p = ψ + Z0 q

__all__ = ["NODE_KINDS", "Node", "SteadyFlow", "Volume", "chain", "element_names", "end_flow",
           "end_pressure", "end_signals", "junction_pressure", "nodes", "steady_drop",
           "steady_flow", "volume_rate"]

# Node kinds, in the kernel's codes (their names: NODE_KINDS).
RESERVOIR, OUTLET, JUNCTION, VOLUME, PLENUM, INLET, THROTTLE = range(7)
#: The node kinds' names, indexed by their codes (``NODE_KINDS[OUTLET] == "outlet"``).
NODE_KINDS = ("reservoir", "outlet", "junction", "volume", "plenum", "inlet", "throttle")


@dataclass(frozen=True)
class Volume:
    """A lumped capacitance in a piping chain: (V/c²) dp/dt = Σ ṁ in.

    Parameters
    ----------
    volume : float
        V in m³.
    sound_speed : float
        c in m/s, of the gas in it.

    Examples
    --------
    >>> round(Volume(2.0, 348.7).capacitance, 3)  # c²/V in m⁻¹ s⁻²: dp/dt per kg/s
    60795.845
    """

    volume: float
    sound_speed: float

    def __post_init__(self):
        for name in ("volume", "sound_speed"):
            object.__setattr__(self, name, _checks.positive(name, getattr(self, name)))

    @property
    def capacitance(self) -> float:
        """c²/V in m⁻¹ s⁻² (Pa/s per kg/s)."""
        return self.sound_speed**2 / self.volume


@njit(**INLINE)
def junction_pressure(psi_a, w_a, psi_b, w_b):
    """The pressure (Pa) where two line ends meet without a volume: one pressure, mass
    conserved.

    Parameters
    ----------
    psi_a, psi_b : float
        ψ of each end in Pa.
    w_a, w_b : float
        Each end's w = ρ/Z0 = 1/k in kg/(s·Pa).
    """
    return (w_a * psi_a + w_b * psi_b) / (w_a + w_b)


@njit(**INLINE)
def volume_rate(capacitance, kind, m_arriving, m_leaving, m_c, m_b, m_r):
    """dp/dt (Pa/s) of a volume node: (c²/V) Σ ṁ in, the mass balance of :class:`Volume`.

    Parameters
    ----------
    capacitance : float
        c²/V in m⁻¹ s⁻².
    kind : int
        The node's kind (:data:`NODE_KINDS`): at the compressor outlet the duct's flow less
        the bleed comes in; at its inlet the duct's flow goes out and the recycle valve's
        comes in.
    m_arriving : float
        The mass flow in kg/s out of the line that ends at the node, into it (0: none).
    m_leaving : float
        The mass flow in kg/s out of the node into the line that starts there (0: none).
    m_c, m_b, m_r : float
        The compressor's, the bleed valve's and the recycle valve's mass flows in kg/s.
    """
    inflow = m_arriving - m_leaving
    if kind == OUTLET:
        inflow += m_c - m_b
    elif kind == INLET:
        inflow += m_r - m_c
    return capacitance * inflow


def chain(name: str, value, *, plenum: bool = True) -> tuple:
    """The elements of a chain given as ``value`` (None, a line, or a sequence of lines and
    volumes), checked: a ParameterError names ``name`` or ``name[k]`` for a chain that
    cannot be closed.

    Parameters
    ----------
    name : {"pipeline", "suction_line"}
        The argument the chain was given as: the discharge or the suction side.
    value : None, TransmissionLine or sequence
        The chain.
    plenum : bool, default True
        Whether the discharge chain ends in a plenum (else in the throttle).
    """
    if value is None:
        return ()
    if isinstance(value, TransmissionLine):
        return (value,)
    if isinstance(value, Volume):
        value = (value,)
    try:
        if isinstance(value, str | bytes):
            raise TypeError
        elements = tuple(value)
    except TypeError:
        raise ParameterError(name, f"must be a TransmissionLine, a sequence of TransmissionLine "
                             f"and Volume elements, or None; got {value!r}") from None
    if not elements:
        raise ParameterError(name, "is an empty chain: give None for no piping")
    for k, element in enumerate(elements):
        if not isinstance(element, TransmissionLine | Volume):
            raise ParameterError(f"{name}[{k}]", f"must be a TransmissionLine or a Volume, got "
                                 f"{type(element).__name__}")
        if k and isinstance(element, Volume) and isinstance(elements[k - 1], Volume):
            raise ParameterError(f"{name}[{k}]", "two volumes in a row are one capacitance: "
                                 "merge them (the chain cannot be closed between them)")
    if name == "pipeline" and isinstance(elements[-1], Volume):
        raise ParameterError(f"{name}[{len(elements) - 1}]", "a volume next to the plenum is "
                             "part of it: add it to plenum_volume" if plenum else "a volume "
                             "before the throttle is a plenum: give it as plenum_volume")
    if name == "suction_line" and isinstance(elements[0], Volume):
        raise ParameterError(f"{name}[0]", "a volume at the reservoir holds p_1: it does nothing")
    return elements


def element_names(side: str, elements: tuple) -> tuple:
    """The elements' names: ``line`` for a discharge chain of one line (the Greitzer + line
    model's), else ``pipeline0``, ``pipeline1``, ... and ``suction0``, ...

    Parameters
    ----------
    side : {"pipeline", "suction"}
        Which chain.
    elements : tuple
        Its elements, from :func:`chain`.
    """
    if side == "pipeline" and len(elements) == 1:
        return ("line",)
    return tuple(f"{side}{k}" for k in range(len(elements)))


class Node(NamedTuple):
    """A point between elements.

    Parameters
    ----------
    kind : int
        One of :data:`NODE_KINDS` (by index).
    upstream, downstream : int
        The lines on either side (indices into the system's lines, suction first; -1: none).
    volume : str or None
        The volume element there, by name.
    capacitance : float
        Its c²/V in m⁻¹ s⁻² (0 without one).
    """

    kind: int
    upstream: int
    downstream: int
    volume: str | None
    capacitance: float


def nodes(suction: tuple, discharge: tuple, *, plenum: bool = True) -> tuple:
    """(lines, nodes): the lines in order (suction first, each as (name, line)) and the nodes
    of both chains, reservoir to inlet, then outlet to plenum (or throttle).

    Parameters
    ----------
    suction, discharge : tuple
        The chains' elements, from :func:`chain`.
    plenum : bool, default True
        Whether the discharge chain ends in a plenum (else in the throttle).
    """
    lines, out = [], []
    for side, elements, start, end in (("suction", suction, RESERVOIR, INLET),
                                       ("pipeline", discharge, OUTLET,
                                        PLENUM if plenum else THROTTLE)):
        if not elements and side == "suction":
            continue
        names = element_names(side, elements)
        kind, upstream, volume, cap = start, -1, None, 0.0
        for element, name in zip(elements, names, strict=True):
            if isinstance(element, Volume):
                kind = kind if kind in (OUTLET, INLET) else VOLUME
                volume, cap = name, element.capacitance
                continue
            lines.append((name, element))
            out.append(Node(kind=kind, upstream=upstream, downstream=len(lines) - 1,
                            volume=volume, capacitance=cap))
            kind, upstream, volume, cap = JUNCTION, len(lines) - 1, None, 0.0
        if volume is not None and side == "suction":  # a volume at the compressor inlet
            out.append(Node(kind=end, upstream=upstream, downstream=-1, volume=volume,
                            capacitance=cap))
        elif elements:
            out.append(Node(kind=end, upstream=upstream, downstream=-1, volume=None,
                            capacitance=0.0))
    return tuple(lines), tuple(out)


def end_signals(suction: tuple, discharge: tuple) -> list:
    """The names of the signals at every element end, ``<element>_p_i``, ``_m_i``, ``_p_j``,
    ``_m_j`` per line, then ``<element>_p`` per volume.

    Parameters
    ----------
    suction, discharge : tuple
        The chains' elements, from :func:`chain`.
    """
    lines, points = nodes(suction, discharge)
    names = [f"{name}_{end}" for name, _ in lines for end in ("p_i", "m_i", "p_j", "m_j")]
    return names + [f"{p.volume}_p" for p in points if p.volume is not None]


def steady_drop(elements: tuple, m_dot):
    """Σ R ṁ/ρ over the chain's lines in Pa at mass flow ``m_dot`` (kg/s), an array of its
    shape (zeros without lines).

    Parameters
    ----------
    elements : tuple
        A chain's elements.
    m_dot : float or array_like
        The mass flow through it in kg/s.
    """
    m_dot = _checks.finite_values("m_dot", m_dot)
    total = 0.0 * m_dot
    for element in elements:
        if isinstance(element, TransmissionLine):
            total = total + element.resistance * m_dot / element.density
    return total


class SteadyFlow(NamedTuple):
    """The chains in steady flow.

    Parameters
    ----------
    lines : tuple
        Per line (suction first): its inflow q_i in m³/s and end pressure p_j in Pa.
    volumes : dict
        The volumes' pressures in Pa, by element name.
    p_c, p_s : float
        The compressor outlet and inlet pressures in Pa.
    """

    lines: tuple
    volumes: dict
    p_c: float
    p_s: float


def steady_flow(suction: tuple, discharge: tuple, *, m_c: float, m_bleed: float, p_1: float,
                p_2: float, m_recycle: float = 0.0) -> SteadyFlow:
    """Steady flow ``m_c - m_recycle`` through the suction chain from p_1 and
    ``m_c - m_bleed`` through the discharge chain to p_2 (kg/s, Pa): each line drops R ṁ/ρ,
    a volume none.

    Parameters
    ----------
    suction, discharge : tuple
        The chains' elements, from :func:`chain`.
    m_c, m_bleed : float
        Compressor and bleed mass flows in kg/s.
    p_1, p_2 : float
        Reservoir and plenum pressures in Pa (without a plenum p_2 is the throttle's
        upstream pressure, at the discharge chain's end).
    m_recycle : float, default 0.0
        The recycle valve's mass flow in kg/s, from the plenum into the suction volume at
        the compressor inlet: the suction lines carry the rest of ``m_c``.
    """
    volumes, ahead = {}, []
    p = p_1
    m_in = m_c - m_recycle
    for element, name in zip(suction, element_names("suction", suction), strict=True):
        if isinstance(element, Volume):
            volumes[name] = p
            continue
        p_j = p - element.resistance * m_in / element.density
        ahead.append((m_in / element.density, p_j))
        p = p_j
    p_s, p, behind = p, p_2, []
    m_dot = m_c - m_bleed
    for element, name in reversed(tuple(zip(discharge, element_names("pipeline", discharge),
                                            strict=True))):
        if isinstance(element, Volume):
            volumes[name] = p
            continue
        behind.append((m_dot / element.density, p))
        p = p + element.resistance * m_dot / element.density
    return SteadyFlow(lines=tuple(ahead + behind[::-1]), volumes=volumes, p_c=p, p_s=p_s)

