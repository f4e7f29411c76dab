"""The rotor: a free spool driven by a torque, loaded by the compressor (paper §2.3's remark).

The paper's first explanation of its remaining mismatch is rotor-speed variation: the
compressor was seen to slow down during the negative-flow phase of each surge cycle, and it
points to the free-spool models of Fink, Cumpsty & Greitzer (1992) and Gravdahl & Egeland
(1999). With a :class:`Rotor` the speed is a state::

    J dω/dt = τ_d - τ_c(ṁ_c, ω),      ω = 2π N/60

and the compressor torque is Gravdahl & Egeland's (IEEE Trans. Control Syst. Technol. 7
(1999) 567-579, their spool equation), from Euler's turbomachinery equation::

    τ_c = σ r_2² ω |ṁ_c|   (k_r σ r_2² ω |ṁ_c| in reverse flow)

Its assumptions: no swirl at the impeller inlet, the gas leaves the tip with the tangential
velocity σ U (slip factor σ, tip speed U = ω r_2), no mechanical losses; the absolute value
makes reverse flow absorb power too (the impeller still drives the gas it churns), at the
rate of the same flow forward. ``reverse_torque_ratio`` k_r (1 in their law) scales the
reverse-flow branch: the torque a recirculating impeller absorbs in reverse flow is not
known from the map, and the paper's observation asks for more than forward (see the docs
page "Rotor dynamics" for what it takes on the paper's rig).

The law is compiled once (:func:`compressor_torque`, :func:`rotor_rate`): the simulator's
kernel, the python-control block and the linearisation call it.
"""

import math
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np
from numba import njit

from .. import _checks
from .._jit import INLINE
from ..errors import ParameterError
from .rig_form import RigForm, RigKey

__all__ = ["RPM", "Rotor", "RotorLaw", "compressor_torque", "rotor_rate"]

#: rad/s per rev/min.
RPM = 2.0 * math.pi / 60.0


class RotorLaw(NamedTuple):
    """The rotor's parameters as the compiled laws take them (SI units).

    Parameters
    ----------
    torque_coefficient : float
        σ r_2² in m²: τ_c = torque_coefficient · ω ṁ in forward flow.
    reverse_ratio : float
        k_r, the reverse-flow branch's factor.
    acceleration : float
        (60/2π)/J in (rev/min)/s per N·m.
    """

    torque_coefficient: float
    reverse_ratio: float
    acceleration: float


#: The law of a system without a rotor (never evaluated: the speed is an input).
NO_ROTOR = RotorLaw(torque_coefficient=0.0, reverse_ratio=1.0, acceleration=0.0)


@njit(**INLINE)
def compressor_torque(law, m_c, speed):
    """(τ_c in N·m, ∂τ_c/∂ṁ in N·m/(kg/s), ∂τ_c/∂N in N·m/(rev/min)): the torque law.

    Parameters
    ----------
    law : RotorLaw
        The rotor's parameters.
    m_c : float
        Compressor mass flow in kg/s.
    speed : float
        Rotor speed in rev/min.
    """
    k = law.torque_coefficient * (1.0 if m_c >= 0.0 else law.reverse_ratio)
    omega = RPM * speed
    sign = 1.0 if m_c >= 0.0 else -1.0
    return k * omega * abs(m_c), k * omega * sign, k * RPM * abs(m_c)


@njit(**INLINE)
def rotor_rate(law, m_c, speed, drive_torque):
    """(dN/dt in (rev/min)/s, τ_c in N·m): the spool equation J dω/dt = τ_d - τ_c.

    Parameters
    ----------
    law : RotorLaw
        The rotor's parameters.
    m_c : float
        Compressor mass flow in kg/s.
    speed : float
        Rotor speed in rev/min.
    drive_torque : float
        τ_d in N·m.
    """
    torque = compressor_torque(law, m_c, speed)[0]
    return law.acceleration * (drive_torque - torque), torque


@dataclass(frozen=True)
class Rotor:
    """A free spool: the compressor's rotor, its drive's and the gearbox's inertia.

    Parameters
    ----------
    inertia : float
        J in kg·m², referred to the compressor shaft (everything that turns with it).
    tip_radius : float, optional
        Impeller tip radius r_2 in m; default half the system's ``impeller_diameter``.
    slip_factor : float, default 0.9
        σ in (0, 1]: the tip's tangential gas velocity over the tip speed (Gravdahl &
        Egeland use 0.9).
    reverse_torque_ratio : float, default 1.0
        k_r > 0: the reverse-flow torque per kg/s over the forward one (1: Gravdahl &
        Egeland's law, the same).

    Examples
    --------
    >>> rotor = Rotor(inertia=1.0, tip_radius=0.15)
    >>> round(rotor.torque(2.0, 15723.0), 2)  # N·m at 2 kg/s
    66.68
    """

    inertia: float
    tip_radius: float | None = None
    slip_factor: float = 0.9
    reverse_torque_ratio: float = 1.0
    rig_form: ClassVar[RigForm] = RigForm(kind="rotor", doc="a free spool", keys=(
        RigKey(name="inertia", check="positive", unit="kg·m²",
               doc="J, referred to the compressor shaft", required=True),
        RigKey(name="tip_radius", check="positive", unit="m", doc="impeller tip radius r_2 "
               "(default: half the compressor's impeller_diameter)"),
        RigKey(name="slip_factor", check="positive", unit="1", doc="σ in (0, 1]"),
        RigKey(name="reverse_torque_ratio", check="positive", unit="1",
               doc="k_r: reverse-flow torque per kg/s over the forward one")))

    def __post_init__(self):
        object.__setattr__(self, "inertia", _checks.positive("inertia", self.inertia))
        if self.tip_radius is not None:
            object.__setattr__(self, "tip_radius", _checks.positive("tip_radius",
                                                                    self.tip_radius))
        sigma = _checks.positive("slip_factor", self.slip_factor)
        if sigma > 1.0:
            raise ParameterError("slip_factor", f"must lie in (0, 1], got {sigma!r}")
        object.__setattr__(self, "slip_factor", sigma)
        object.__setattr__(self, "reverse_torque_ratio", _checks.positive(
            "reverse_torque_ratio", self.reverse_torque_ratio))

    def law(self, tip_radius: float | None = None) -> RotorLaw:
        """The compiled law's parameters.

        Parameters
        ----------
        tip_radius : float, optional
            r_2 in m where the rotor has none of its own (the system's impeller radius).
        """
        radius = self.tip_radius if self.tip_radius is not None else tip_radius
        if radius is None:
            raise ParameterError("tip_radius", "the rotor needs its tip radius, or a "
                                         "system with an impeller_diameter")
        radius = _checks.positive("tip_radius", radius)
        return RotorLaw(torque_coefficient=self.slip_factor * radius**2,
                        reverse_ratio=self.reverse_torque_ratio,
                        acceleration=1.0 / (RPM * self.inertia))

    def torque(self, m_dot, speed, tip_radius: float | None = None):
        """τ_c(ṁ, N) in N·m.

        Parameters
        ----------
        m_dot : float or array_like
            Compressor mass flow in kg/s.
        speed : float or array_like
            Rotor speed in rev/min.
        tip_radius : float, optional
            r_2 in m where the rotor has none of its own.
        """
        law = self.law(tip_radius)
        m, n = _checks.broadcast(m_dot=m_dot, speed=speed)
        if not (np.all(np.isfinite(m)) and np.all(np.isfinite(n))):
            raise ParameterError("m_dot", "flows and speeds must be finite")
        if np.any(n <= 0.0):
            raise ParameterError("speed", f"must be > 0 rev/min, got {speed!r}")
        out = np.array([compressor_torque(law, a, b)[0] for a, b in zip(m.ravel(), n.ravel(),
                                                                        strict=True)])
        return float(out[0]) if m.ndim == 0 else out.reshape(m.shape)
