"""The method-of-characteristics reference solver for lines (:mod:`.simulation.moc`) under
one name.

``simulate_line`` runs a line alone; ``compressor_control.simulate(..., line_model="moc")``
runs the whole compression system with its line solved this way. The friction laws both
take (``friction=``) have one home, :mod:`compressor_control.components.friction`, with the
line they belong to.
"""

import warnings

from .components import friction as _friction
from .simulation.moc import Boundary, simulate_line

__all__ = ["Boundary", "simulate_line"]

#: Names this module once re-exported: now read from their home, with a DeprecationWarning.
_MOVED = ("BlasiusFriction", "LinearFriction", "QuadraticFriction", "VardyBrownFriction",
          "ZielkeFriction")


def __getattr__(name):
    if name in _MOVED:
        warnings.warn(f"compressor_control.moc.{name} is deprecated: import it from "
                      f"compressor_control.components.friction", DeprecationWarning,
                      stacklevel=2)
        return getattr(_friction, name)
    raise AttributeError(f"module 'compressor_control.moc' has no attribute {name!r}")
