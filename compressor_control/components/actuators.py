"""Actuator dynamics of the valve inputs: first-order lag, rate limits, saturation.

Every valve input of a :class:`~compressor_control.CompressionSystem`
(``throttle_opening``, ``bleed_opening``, ``ccv_opening``) can be given an
:class:`Actuator`: the commanded opening is saturated to the valve travel
[0, 1] and followed by the valve position through

    dx/dt = clip((clip(u, 0, 1) - x)/T, -closing_rate, opening_rate).

The law is the compiled :func:`actuator_rate`, which the simulator's kernel and the
python-control block of :meth:`Actuator.nonlinear_block` both call. Linearisations keep the
lag 1/(T s + 1) and drop saturation and rate limits (they are inactive for small signals
around an operating point inside the travel); nonlinear models and simulations keep all
three.
"""

import math
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import control as ct
import numpy as np
from numba import njit

from .. import _checks
from .._jit import INLINE, INNER_INLINE, LAW
from ..errors import ParameterError
from ..signals import POSITIONS, VALVE_INPUTS
from .rig_form import RigForm, RigKey

__all__ = ["VALVE_INPUTS", "Actuator"]


class ActuatorLaw(NamedTuple):
    """An actuator's parameters as the compiled law takes them (rates in 1/s, T in s)."""

    time_constant: float
    opening_rate: float
    closing_rate: float


@njit(**INLINE)
def actuator_rate(a, command, position):
    """dx/dt of the valve position: the lag towards the saturated command, rate limited."""
    target = min(max(command, 0.0), 1.0)
    return min(max((target - position) / a.time_constant, -a.closing_rate), a.opening_rate)


@njit(**INNER_INLINE)
def actuator_switching(a, command, position):
    """The four functions whose sign changes are the kinks of :func:`actuator_rate`:
    the command leaving the travel at 0 and at 1, and each rate limit taking hold."""
    target = min(max(command, 0.0), 1.0)
    rate = (target - position) / a.time_constant
    return command, command - 1.0, rate - a.opening_rate, rate + a.closing_rate


@njit(**LAW)
def _actuator_rates(a, command, position, out):
    for i in range(command.size):
        out[i] = actuator_rate(a, command[i], position[i])


@dataclass(frozen=True, kw_only=True)
class Actuator:
    """A valve actuator.

    Parameters
    ----------
    time_constant : float, default 0.0
        T in s of the first-order lag; 0 makes the position follow the
        (saturated) command at once.
    opening_rate, closing_rate : float, default inf
        Largest opening and closing speeds in 1/s (full travel per second);
        quick-open/slow-close anti-surge valves have opening_rate ≫ closing_rate.
        Finite rates need ``time_constant > 0``.
    """

    time_constant: float = 0.0
    opening_rate: float = math.inf
    closing_rate: float = math.inf
    rig_form: ClassVar[RigForm] = RigForm(kind="actuator", doc="a valve's actuator", keys=(
        RigKey(name="time_constant", check="nonnegative", unit="s", doc="first-order lag"),
        RigKey(name="opening_rate", check="positive_or_inf", unit="1/s",
               doc="largest opening speed"),
        RigKey(name="closing_rate", check="positive_or_inf", unit="1/s",
               doc="largest closing speed")))

    def __post_init__(self):
        _checks.nonnegative("time_constant", self.time_constant)
        _checks.positive_or_inf("opening_rate", self.opening_rate)
        _checks.positive_or_inf("closing_rate", self.closing_rate)
        if self.time_constant == 0.0 and not (math.isinf(self.opening_rate)
                                              and math.isinf(self.closing_rate)):
            raise ParameterError("time_constant", "rate limits need a lag: give "
                                 "time_constant > 0 (for example 0.02 s)")

    @property
    def is_dynamic(self) -> bool:
        """True when the actuator has a state (a lag)."""
        return self.time_constant > 0.0

    def law(self) -> ActuatorLaw:
        """The parameters of the compiled law (a dynamic actuator's)."""
        return ActuatorLaw(time_constant=float(self.time_constant),
                           opening_rate=float(self.opening_rate),
                           closing_rate=float(self.closing_rate))

    def derivative(self, command, position):
        """dx/dt of the position in 1/s for a command (saturated to [0, 1]), vectorised.

        Parameters
        ----------
        command : float or array_like
            Commanded opening (saturated to [0, 1]).
        position : float or array_like
            Valve position in [0, 1].
        """
        if not self.is_dynamic:
            raise ParameterError("time_constant", "an instantaneous actuator has no state")
        u, x = np.broadcast_arrays(_checks.finite_values("command", command),
                                   _checks.finite_values("position", position))
        out = np.empty(u.size)
        _actuator_rates(self.law(), np.ascontiguousarray(u).ravel(),
                        np.ascontiguousarray(x).ravel(), out)
        return float(out[0]) if u.ndim == 0 else out.reshape(u.shape)

    def linear_block(self, name: str) -> ct.StateSpace:
        """The lag 1/(T s + 1) from ``name`` to ``name + '_actual'`` (identity if T = 0).

        Its state is the valve position, named as in :mod:`compressor_control.signals`.

        Parameters
        ----------
        name : str
            The valve input (``"bleed_opening"``, ...): the block's input signal.
        """
        if not self.is_dynamic:
            return ct.ss([], [], [], [[1.0]], inputs=name, outputs=f"{name}_actual",
                         name=f"{name}_actuator")
        a = 1.0 / self.time_constant
        return ct.ss([[-a]], [[a]], [[1.0]], [[0.0]], inputs=name, outputs=f"{name}_actual",
                     states=position_state(name), name=f"{name}_actuator")

    def nonlinear_block(self, name: str) -> ct.NonlinearIOSystem:
        """Lag, rate limits and saturation from ``name`` to ``name + '_actual'``.

        Parameters
        ----------
        name : str
            The valve input (``"bleed_opening"``, ...): the block's input signal.
        """
        if not self.is_dynamic:
            return ct.nlsys(None, lambda t, x, u, params: np.clip(u, 0.0, 1.0), inputs=name,
                            outputs=f"{name}_actual", name=f"{name}_actuator")
        law = self.law()

        def rhs(t, x, u, params):
            return np.array([actuator_rate(law, float(u[0]), float(x[0]))])

        # The position is clipped on output too: integrators may overshoot the travel by ~1e-8.
        return ct.nlsys(rhs, lambda t, x, u, params: np.clip(x, 0.0, 1.0), inputs=name,
                        outputs=f"{name}_actual", states=position_state(name),
                        name=f"{name}_actuator")


def position_state(valve_input: str) -> str:
    """The state name of the position of valve input ``valve_input`` (``bleed_position``)."""
    return POSITIONS[VALVE_INPUTS.index(valve_input)]
