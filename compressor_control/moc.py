"""The method-of-characteristics reference solver for lines (:mod:`.simulation.moc`) and its
friction laws (:mod:`.components.friction`), under one name.

``simulate_line`` runs a line alone; ``compressor_control.simulate(..., line_model="moc")``
runs the whole compression system with its line solved this way.
"""

from .components.friction import (
    BlasiusFriction,
    LinearFriction,
    QuadraticFriction,
    VardyBrownFriction,
    ZielkeFriction,
)
from .simulation.moc import Boundary, simulate_line

__all__ = ["BlasiusFriction", "Boundary", "LinearFriction", "QuadraticFriction",
           "VardyBrownFriction", "ZielkeFriction", "simulate_line"]
