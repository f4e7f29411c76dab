"""Actuator dynamics of the valve inputs: first-order lag, rate limits, saturation.

Every valve input of a :class:`~compressor_control.CompressionSystem`
(``throttle_opening``, ``bleed_opening``, ``ccv_opening``) can be given an
:class:`Actuator`: the commanded opening is saturated to the valve travel
[0, 1] and followed by the valve position through

    dx/dt = clip((clip(u, 0, 1) - x)/T, -closing_rate, opening_rate).

Linearisations keep the lag 1/(T s + 1) and drop saturation and rate limits
(they are inactive for small signals around an operating point inside the
travel); nonlinear models and simulations keep all three.
"""

import math
from dataclasses import dataclass

import control as ct
import numpy as np

from .. import _checks
from ..errors import ParameterError

__all__ = ["VALVE_INPUTS", "Actuator"]

#: Valve inputs in the order of the simulator's actuator slots.
VALVE_INPUTS = ("throttle_opening", "bleed_opening", "ccv_opening")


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

    def derivative(self, command, position):
        """dx/dt of the position for a command (saturated to [0, 1])."""
        target = np.clip(command, 0.0, 1.0)
        return np.clip((target - position) / self.time_constant, -self.closing_rate,
                       self.opening_rate)

    def linear_block(self, name: str) -> ct.StateSpace:
        """The lag 1/(T s + 1) from ``name`` to ``name + '_actual'`` (identity if T = 0)."""
        if not self.is_dynamic:
            return ct.ss([], [], [], [[1.0]], inputs=name, outputs=f"{name}_actual",
                         name=f"{name}_actuator")
        a = 1.0 / self.time_constant
        return ct.ss([[-a]], [[a]], [[1.0]], [[0.0]], inputs=name, outputs=f"{name}_actual",
                     states="position", name=f"{name}_actuator")

    def nonlinear_block(self, name: str) -> ct.NonlinearIOSystem:
        """Lag, rate limits and saturation from ``name`` to ``name + '_actual'``."""
        if not self.is_dynamic:
            return ct.nlsys(None, lambda t, x, u, params: np.clip(u, 0.0, 1.0), inputs=name,
                            outputs=f"{name}_actual", name=f"{name}_actuator")
        # The position is clipped on output too: integrators may overshoot the travel by ~1e-8.
        return ct.nlsys(lambda t, x, u, params: self.derivative(u, x),
                        lambda t, x, u, params: np.clip(x, 0.0, 1.0), inputs=name,
                        outputs=f"{name}_actual",
                        states="position", name=f"{name}_actuator")
